//! Frames of the arm: one function draws an arm's state in its world into a pixel buffer —
//! the links and joints, the pedestal and the obstacles, the destinations with the current
//! one ringed, the end effector's trail, a few lines of text (task, stage, module), and,
//! for a learner, the Q-module in control in its colour.
//!
//! Deterministic and CPU-only: no GPU, no display and no system font (the text is a bitmap
//! font compiled in), so a frame is the same bytes in CI, in a wheel and on a cluster node.
//! A frame holds palette indices (every colour is one of the [`Style`]'s; nothing is
//! blended), so an animation's GIF palette is the style's and [`Frame::rgb`] expands it.
//! [`gif`] writes frames as an animated GIF.

pub mod gif;

use embedded_graphics::mono_font::{ascii::FONT_6X10, MonoTextStyle};
use embedded_graphics::pixelcolor::BinaryColor;
use embedded_graphics::prelude::{DrawTarget, OriginDimensions, Point, Size};
use embedded_graphics::text::{Baseline, Text};
use embedded_graphics::{Drawable, Pixel};

use crate::arm::world::forward_kinematics;
use crate::arm::{ArmParams, World};

/// An sRGB colour.
pub type Rgb = [u8; 3];

/// Size and colours of a frame. The defaults look right at 256 × 256.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// Width and height, pixels. Default 256 × 256.
    pub size: [u32; 2],
    /// Background. Default white.
    pub background: Rgb,
    /// The pedestal (the excluded range of θ1). Default grey.
    pub pedestal: Rgb,
    /// Obstacles. Default dark grey.
    pub obstacle: Rgb,
    /// The destinations D1, D2, D3 (the arrival tolerance's disc). Default the report's
    /// Figure 2 colours, lightened.
    pub destinations: [Rgb; 3],
    /// The ring around the current destination. Default black.
    pub target: Rgb,
    /// The links when no module is in control (a plain arm). Default dark blue.
    pub link: Rgb,
    /// Joints and base. Default black.
    pub joint: Rgb,
    /// The end effector's trail when no module is in control. Default grey-blue.
    pub trail: Rgb,
    /// Text. Default black.
    pub text: Rgb,
    /// The colour of Q-module k (cycled when there are more modules than colours).
    /// Default: orange, teal, purple, red, olive, pink, brown, grey.
    pub modules: Vec<Rgb>,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            size: [256, 256],
            background: [255, 255, 255],
            pedestal: [170, 170, 170],
            obstacle: [90, 90, 90],
            destinations: [[174, 199, 232], [152, 223, 138], [197, 176, 213]],
            target: [0, 0, 0],
            link: [31, 60, 120],
            joint: [0, 0, 0],
            trail: [120, 140, 170],
            text: [0, 0, 0],
            modules: vec![
                [230, 85, 13],
                [0, 140, 140],
                [117, 80, 177],
                [214, 39, 40],
                [140, 140, 20],
                [227, 119, 194],
                [140, 86, 75],
                [127, 127, 127],
            ],
        }
    }
}

/// Palette slots of the fixed colours; the modules' colours follow from [`MODULE_BASE`].
const BACKGROUND: u8 = 0;
const PEDESTAL: u8 = 1;
const OBSTACLE: u8 = 2;
const DESTINATION_BASE: u8 = 3;
const TARGET: u8 = 6;
const LINK: u8 = 7;
const JOINT: u8 = 8;
const TRAIL: u8 = 9;
const TEXT: u8 = 10;
const MODULE_BASE: u8 = 11;
/// The palette index that separates frames put side by side (the joints' colour).
pub const SEPARATOR: u8 = JOINT;

impl Style {
    /// Whether a painter can draw in this style: each side of the frame 16 to 4096 pixels.
    pub fn check(&self) -> Result<(), StyleError> {
        let [w, h] = self.size;
        if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
            return Err(StyleError::Size(w, h));
        }
        Ok(())
    }

    /// The palette a frame's indices refer to: the fixed colours, then the modules'.
    pub fn palette(&self) -> Vec<Rgb> {
        let mut p = vec![self.background, self.pedestal, self.obstacle];
        p.extend(self.destinations);
        p.extend([self.target, self.link, self.joint, self.trail, self.text]);
        p.extend(self.modules.iter().take(255 - MODULE_BASE as usize));
        p
    }

    fn module_index(&self, module: Option<usize>, otherwise: u8) -> u8 {
        match module {
            Some(m) if !self.modules.is_empty() => MODULE_BASE + (m % self.modules.len().min(255 - MODULE_BASE as usize)) as u8,
            _ => otherwise,
        }
    }
}

/// Why a style cannot draw.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StyleError {
    #[error("a frame of {0} × {1} pixels: each side must be 16 to 4096")]
    Size(u32, u32),
}

/// One frame: `width × height` palette indices, row by row from the top left.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub palette: Vec<Rgb>,
}

impl Frame {
    /// The frame as `height × width × 3` RGB bytes (numpy's and gymnasium's `rgb_array`).
    pub fn rgb(&self) -> Vec<u8> {
        let mut out = vec![0; self.pixels.len() * 3];
        self.write_rgb(&mut out);
        out
    }

    /// Writes [`Frame::rgb`] into `out` (of `width · height · 3` bytes).
    pub fn write_rgb(&self, out: &mut [u8]) {
        assert_eq!(out.len(), self.pixels.len() * 3, "an RGB buffer of width × height × 3 bytes");
        for (o, &i) in out.chunks_exact_mut(3).zip(&self.pixels) {
            o.copy_from_slice(&self.palette[i as usize]);
        }
    }

    fn set(&mut self, x: i64, y: i64, index: u8) {
        if x >= 0 && y >= 0 && (x as u32) < self.width && (y as u32) < self.height {
            self.pixels[y as usize * self.width as usize + x as usize] = index;
        }
    }
}

/// A point of the end effector's trail (x, y, m) and the module that moved it there (`None`:
/// no learner, or the trial's start).
pub type TrailPoint = ([f64; 2], Option<usize>);

/// What one frame shows besides the world.
#[derive(Clone, Copy, Debug, Default)]
pub struct View<'a> {
    /// The arm's state (θ1, ω1, θ2, ω2).
    pub state: [f32; 4],
    /// The current destination (0, 1, 2 for D1–D3), ringed; `None` rings nothing.
    pub target: Option<usize>,
    /// The Q-module in control, whose colour the links take; `None` for a plain arm.
    pub module: Option<usize>,
    /// The end effector's positions so far (x, y, m), each with the module that moved it
    /// there, drawn as a path in those colours.
    pub trail: &'a [TrailPoint],
    /// Lines of text at the top left.
    pub lines: &'a [String],
    /// Lines of text at the bottom left.
    pub footer: &'a [String],
}

/// Draws frames of one arm in one world: the static scene is drawn once, each frame copies
/// it and draws the arm, the trail and the text over it.
pub struct Painter {
    style: Style,
    arm: ArmParams,
    palette: Vec<Rgb>,
    scene: Vec<u8>,
    /// Pixels per metre, and the pixel of the base.
    scale: f64,
    origin: [f64; 2],
    /// Each destination's centre and the tolerance's radius, in pixels.
    destinations: [[f64; 2]; 3],
    tolerance_px: f64,
    link_px: f64,
}

impl Painter {
    pub fn new(arm: &ArmParams, world: &World, style: Style) -> Result<Self, StyleError> {
        style.check()?;
        let [w, h] = style.size;
        let reach = (arm.l1 + arm.l2) * 1.08;
        let scale = w.min(h) as f64 / (2.0 * reach);
        let origin = [w as f64 / 2.0, h as f64 / 2.0];
        let mut p = Painter {
            palette: style.palette(),
            arm: arm.clone(),
            scene: Vec::new(),
            scale,
            origin,
            destinations: [[0.0; 2]; 3],
            tolerance_px: world.tolerance * scale,
            link_px: (world.link_radius * scale).max(1.5),
            style,
        };
        p.destinations = world.destinations.map(|d| p.pixel(d));
        p.scene = p.draw_scene(world);
        // The destinations' names, right of each.
        let mut scene = Frame { width: w, height: h, pixels: std::mem::take(&mut p.scene), palette: Vec::new() };
        for (k, d) in p.destinations.iter().enumerate() {
            let at = [(d[0] + p.tolerance_px + 5.0) as i32, (d[1] - 5.0) as i32];
            text(&mut scene, &format!("D{}", k + 1), at, TEXT);
        }
        p.scene = scene.pixels;
        Ok(p)
    }

    pub fn style(&self) -> &Style {
        &self.style
    }

    /// A frame of the scene alone, to draw into with [`Painter::draw`].
    pub fn blank(&self) -> Frame {
        let [width, height] = self.style.size;
        Frame { width, height, pixels: self.scene.clone(), palette: self.palette.clone() }
    }

    /// The pixel (x right, y down; the centre of pixel (i, j) is (i + ½, j + ½)) of a point in
    /// metres.
    fn pixel(&self, p: [f64; 2]) -> [f64; 2] {
        [self.origin[0] + p[0] * self.scale, self.origin[1] - p[1] * self.scale]
    }

    fn metres(&self, x: f64, y: f64) -> [f64; 2] {
        [(x - self.origin[0]) / self.scale, (self.origin[1] - y) / self.scale]
    }

    /// The static scene: background, pedestal, half-planes, circles, destinations. Each
    /// pixel takes the colour of what covers its centre.
    fn draw_scene(&self, world: &World) -> Vec<u8> {
        let [w, h] = self.style.size;
        let [lo1, hi1] = world.theta1_range;
        let pedestal_r = self.arm.l1 * 0.35;
        let mut out = vec![BACKGROUND; w as usize * h as usize];
        for j in 0..h {
            for i in 0..w {
                let p = self.metres(i as f64 + 0.5, j as f64 + 0.5);
                let r = p[0].hypot(p[1]);
                // θ1 is measured from straight down (forward kinematics: p1 = l1 (sin θ1, −cos θ1)).
                let a = p[0].atan2(-p[1]).rem_euclid(std::f64::consts::TAU);
                let index = if r < pedestal_r && !(lo1 < a && a < hi1) {
                    PEDESTAL
                } else if world.half_planes.iter().any(|hp| hp.normal[0] * p[0] + hp.normal[1] * p[1] <= hp.offset)
                    || world.circles.iter().any(|c| (p[0] - c.center[0]).hypot(p[1] - c.center[1]) <= c.radius)
                {
                    OBSTACLE
                } else if let Some(k) = world.destinations.iter().position(|d| (p[0] - d[0]).hypot(p[1] - d[1]) <= world.tolerance) {
                    DESTINATION_BASE + k as u8
                } else {
                    BACKGROUND
                };
                out[(j * w + i) as usize] = index;
            }
        }
        out
    }

    /// Draws `view` over `frame` (a copy of [`Painter::blank`], or a frame drawn before: its
    /// scene is copied back first).
    pub fn draw(&self, view: &View, frame: &mut Frame) {
        assert_eq!(frame.pixels.len(), self.scene.len(), "a frame of this painter's size");
        frame.pixels.copy_from_slice(&self.scene);
        if let Some(t) = view.target.filter(|&t| t < 3) {
            ring(frame, self.destinations[t], self.tolerance_px + 1.0, self.tolerance_px + 2.5, TARGET);
        }
        for pair in view.trail.windows(2) {
            let colour = self.style.module_index(pair[1].1, TRAIL);
            capsule(frame, self.pixel(pair[0].0), self.pixel(pair[1].0), 1.0, colour);
        }
        let (p1, p2) = forward_kinematics(&self.arm, view.state[0] as f64, view.state[2] as f64);
        let (base, elbow, hand) = (self.pixel([0.0, 0.0]), self.pixel(p1), self.pixel(p2));
        let colour = self.style.module_index(view.module, LINK);
        capsule(frame, base, elbow, self.link_px, colour);
        capsule(frame, elbow, hand, self.link_px, colour);
        disc(frame, base, self.link_px + 1.5, JOINT);
        disc(frame, elbow, self.link_px + 0.5, JOINT);
        disc(frame, hand, self.link_px, JOINT);
        let bottom = frame.height as i32 - 3 - 11 * view.footer.len() as i32;
        for (k, line) in view.lines.iter().enumerate() {
            text(frame, line, [4, 3 + 11 * k as i32], TEXT);
        }
        for (k, line) in view.footer.iter().enumerate() {
            text(frame, line, [4, bottom + 11 * k as i32], TEXT);
        }
    }
}

/// A line of the bitmap font, its top left at `at`.
fn text(frame: &mut Frame, line: &str, at: [i32; 2], index: u8) {
    let font = MonoTextStyle::new(&FONT_6X10, BinaryColor::On);
    // Drawing into a frame cannot fail (`Target::Error` is `Infallible`).
    let _ = Text::with_baseline(line, Point::new(at[0], at[1]), font, Baseline::Top).draw(&mut Target { frame, index });
}

/// The pixels whose centres lie within `r` of the segment a–b (pixel coordinates).
fn capsule(frame: &mut Frame, a: [f64; 2], b: [f64; 2], r: f64, index: u8) {
    let (x0, x1) = ((a[0].min(b[0]) - r).floor() as i64, (a[0].max(b[0]) + r).ceil() as i64);
    let (y0, y1) = ((a[1].min(b[1]) - r).floor() as i64, (a[1].max(b[1]) + r).ceil() as i64);
    let d = [b[0] - a[0], b[1] - a[1]];
    let len2 = d[0] * d[0] + d[1] * d[1];
    for y in y0.max(0)..=y1.min(frame.height as i64 - 1) {
        for x in x0.max(0)..=x1.min(frame.width as i64 - 1) {
            let p = [x as f64 + 0.5 - a[0], y as f64 + 0.5 - a[1]];
            let t = if len2 > 0.0 { ((p[0] * d[0] + p[1] * d[1]) / len2).clamp(0.0, 1.0) } else { 0.0 };
            let (ex, ey) = (p[0] - t * d[0], p[1] - t * d[1]);
            if ex * ex + ey * ey <= r * r {
                frame.set(x, y, index);
            }
        }
    }
}

fn disc(frame: &mut Frame, c: [f64; 2], r: f64, index: u8) {
    capsule(frame, c, c, r, index);
}

/// The pixels whose centres lie between radii `inner` and `outer` of `c`.
fn ring(frame: &mut Frame, c: [f64; 2], inner: f64, outer: f64, index: u8) {
    let (x0, x1) = ((c[0] - outer).floor() as i64, (c[0] + outer).ceil() as i64);
    let (y0, y1) = ((c[1] - outer).floor() as i64, (c[1] + outer).ceil() as i64);
    for y in y0..=y1 {
        for x in x0..=x1 {
            let r = (x as f64 + 0.5 - c[0]).hypot(y as f64 + 0.5 - c[1]);
            if (inner..=outer).contains(&r) {
                frame.set(x, y, index);
            }
        }
    }
}

/// The bitmap font's pixels, written into a frame as one palette index.
struct Target<'a> {
    frame: &'a mut Frame,
    index: u8,
}

impl OriginDimensions for Target<'_> {
    fn size(&self) -> Size {
        Size::new(self.frame.width, self.frame.height)
    }
}

impl DrawTarget for Target<'_> {
    type Color = BinaryColor;
    type Error = std::convert::Infallible;

    fn draw_iter<I: IntoIterator<Item = Pixel<BinaryColor>>>(&mut self, pixels: I) -> Result<(), Self::Error> {
        for Pixel(p, c) in pixels {
            if c == BinaryColor::On {
                self.frame.set(p.x as i64, p.y as i64, self.index);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::ArmParams;

    fn painter() -> Painter {
        Painter::new(&ArmParams::default(), &World::default(), Style::default()).unwrap()
    }

    #[test]
    fn the_links_take_the_colour_of_the_module_in_control() {
        let p = painter();
        let mut f = p.blank();
        // θ1 = π/2: link 1 points along +x; the midpoint of link 1 is at x = l1/2.
        let view = View { state: [std::f32::consts::FRAC_PI_2, 0.0, 0.0, 0.0], module: Some(2), ..View::default() };
        p.draw(&view, &mut f);
        let mid = p.pixel([0.25, 0.0]);
        let at = |f: &Frame, q: [f64; 2]| f.pixels[q[1] as usize * f.width as usize + q[0] as usize];
        assert_eq!(at(&f, mid), MODULE_BASE + 2);
        p.draw(&View { module: None, ..view }, &mut f);
        assert_eq!(at(&f, mid), LINK);
        // Drawing again restores the scene under an arm that moved away.
        p.draw(&View { state: [std::f32::consts::PI, 0.0, 0.0, 0.0], ..view }, &mut f);
        assert_eq!(at(&f, mid), BACKGROUND);
    }

    #[test]
    fn the_scene_shows_the_obstacles_destinations_and_pedestal() {
        let p = painter();
        let f = p.blank();
        let at = |q: [f64; 2]| {
            let q = p.pixel(q);
            f.pixels[q[1] as usize * f.width as usize + q[0] as usize]
        };
        let world = World::default();
        assert_eq!(at(world.circles[0].center), OBSTACLE);
        for (k, d) in world.destinations.iter().enumerate() {
            assert_eq!(at(*d), DESTINATION_BASE + k as u8);
        }
        assert_eq!(at([0.0, -0.1]), PEDESTAL, "straight down is outside θ1's range");
        assert_eq!(at([0.0, 0.3]), BACKGROUND);
        assert_eq!(f.rgb().len(), 256 * 256 * 3);
        assert_eq!(&f.rgb()[..3], &Style::default().background);
    }

    #[test]
    fn a_frame_is_the_same_bytes_every_time() {
        let lines = vec!["C1 stage 2/3".to_string()];
        let trail = [([0.1, 0.5], Some(0)), ([0.2, 0.55], Some(1))];
        let view = View { state: [2.0, 0.0, 0.5, 0.0], target: Some(1), module: Some(1), trail: &trail, lines: &lines, footer: &lines };
        let (a, b) = (painter(), painter());
        let (mut fa, mut fb) = (a.blank(), b.blank());
        a.draw(&view, &mut fa);
        b.draw(&view, &mut fb);
        assert_eq!(fa, fb);
        assert!(fa.pixels.contains(&TEXT), "the text is drawn");
        assert!(fa.pixels.contains(&TARGET), "the current destination is ringed");
    }

    #[test]
    fn a_frame_too_small_or_too_large_is_refused() {
        for size in [[8, 256], [256, 5000]] {
            let e = Painter::new(&ArmParams::default(), &World::default(), Style { size, ..Style::default() }).err().unwrap();
            assert_eq!(e, StyleError::Size(size[0], size[1]));
        }
    }
}
