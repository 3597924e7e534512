//! The batched f32 kernel: B arms stepped in lockstep through one control period, in
//! structure-of-arrays form (SPEC §5), with collision and arrival detection after every
//! RK4 substep (SPEC §1.4). The scalar f64 twin is `reference.rs`.
//!
//! Arms are processed in chunks of [`W`] lanes. Every lane of a chunk runs the same
//! instructions for all T_c/h substeps; a lane whose event has happened is masked (its
//! state frozen at the event's substep), and a chunk stops early once all its lanes are
//! done. A lane's result depends only on its own inputs: it is bit-identical whatever its
//! position, the batch size, the thread count and the instruction set.
//!
//! Trigonometry is the bulk of the work, so each evaluation point gets one `sincos` per
//! joint (sin(θ1+θ2) and cos(θ1+θ2) follow from the sum formulas), and the values at the
//! end of a substep serve both its collision check and the first RK4 stage of the next.

use crate::multiversion;
use crate::simd::{F32s, Isa, Mask, W};

use super::{code, ArmParams, World};

/// The batch: one array per per-arm quantity, all of the same length B.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ArmBatch {
    /// θ1 (rad), in and out.
    pub th1: Vec<f32>,
    /// θ̇1 (rad/s), in and out.
    pub thd1: Vec<f32>,
    /// θ2 (rad), in and out.
    pub th2: Vec<f32>,
    /// θ̇2 (rad/s), in and out.
    pub thd2: Vec<f32>,
    /// Position-change command Δθ1 of this period (rad), in.
    pub cmd1: Vec<f32>,
    /// Position-change command Δθ2 of this period (rad), in.
    pub cmd2: Vec<f32>,
    /// Destinations whose arrival ends the period, bit k for destination k, in.
    pub arrival_mask: Vec<u8>,
    /// Event code of the period ([`super::code`]; [`super::Event::from_code`]), out.
    pub event: Vec<u8>,
    /// Substep at which the event happened (1 ..= T_c/h), or 0 without an event, out.
    pub substep: Vec<u8>,
}

impl ArmBatch {
    /// B arms, all at rest at θ = 0 with zero commands and no arrival checks.
    pub fn new(len: usize) -> Self {
        Self {
            th1: vec![0.0; len],
            thd1: vec![0.0; len],
            th2: vec![0.0; len],
            thd2: vec![0.0; len],
            cmd1: vec![0.0; len],
            cmd2: vec![0.0; len],
            arrival_mask: vec![0; len],
            event: vec![0; len],
            substep: vec![0; len],
        }
    }

    pub fn len(&self) -> usize {
        self.th1.len()
    }

    pub fn is_empty(&self) -> bool {
        self.th1.is_empty()
    }

    /// State [θ1, θ̇1, θ2, θ̇2] of arm i.
    pub fn state(&self, i: usize) -> [f32; 4] {
        [self.th1[i], self.thd1[i], self.th2[i], self.thd2[i]]
    }

    pub fn set_state(&mut self, i: usize, z: [f32; 4]) {
        [self.th1[i], self.thd1[i], self.th2[i], self.thd2[i]] = z;
    }

    fn view(&mut self) -> View<'_> {
        assert!(
            [self.thd1.len(), self.th2.len(), self.thd2.len(), self.cmd1.len(), self.cmd2.len()]
                .iter()
                .chain(&[self.arrival_mask.len(), self.event.len(), self.substep.len()])
                .all(|&n| n == self.th1.len()),
            "ArmBatch arrays must all have the same length"
        );
        View {
            th1: &mut self.th1,
            thd1: &mut self.thd1,
            th2: &mut self.th2,
            thd2: &mut self.thd2,
            cmd1: &self.cmd1,
            cmd2: &self.cmd2,
            arrival_mask: &self.arrival_mask,
            event: &mut self.event,
            substep: &mut self.substep,
        }
    }
}

/// A contiguous range of a batch's arms, split for threads.
struct View<'a> {
    th1: &'a mut [f32],
    thd1: &'a mut [f32],
    th2: &'a mut [f32],
    thd2: &'a mut [f32],
    cmd1: &'a [f32],
    cmd2: &'a [f32],
    arrival_mask: &'a [u8],
    event: &'a mut [u8],
    substep: &'a mut [u8],
}

impl<'a> View<'a> {
    fn len(&self) -> usize {
        self.th1.len()
    }

    fn split_at(self, mid: usize) -> (View<'a>, View<'a>) {
        let (th1a, th1b) = self.th1.split_at_mut(mid);
        let (thd1a, thd1b) = self.thd1.split_at_mut(mid);
        let (th2a, th2b) = self.th2.split_at_mut(mid);
        let (thd2a, thd2b) = self.thd2.split_at_mut(mid);
        let (cmd1a, cmd1b) = self.cmd1.split_at(mid);
        let (cmd2a, cmd2b) = self.cmd2.split_at(mid);
        let (maska, maskb) = self.arrival_mask.split_at(mid);
        let (eva, evb) = self.event.split_at_mut(mid);
        let (suba, subb) = self.substep.split_at_mut(mid);
        (
            View { th1: th1a, thd1: thd1a, th2: th2a, thd2: thd2a, cmd1: cmd1a, cmd2: cmd2a, arrival_mask: maska, event: eva, substep: suba },
            View { th1: th1b, thd1: thd1b, th2: th2b, thd2: thd2b, cmd1: cmd1b, cmd2: cmd2b, arrival_mask: maskb, event: evb, substep: subb },
        )
    }
}

/// The world's geometry in f32, as the kernel uses it.
#[derive(Clone, Debug)]
struct Geometry {
    theta1_range: [f32; 2],
    theta2_range: [f32; 2],
    /// (x, y, (radius + link radius)²) of each circle.
    circles: Vec<[f32; 3]>,
    /// (nx, ny, offset + link radius) of each half-plane: a link point p collides when n·p ≤ limit.
    half_planes: Vec<[f32; 3]>,
    destinations: [[f32; 2]; 3],
    tolerance_sq: f32,
}

/// The kernel's constants, precomputed in f32 from [`ArmParams`] and an optional [`World`].
#[derive(Clone, Debug)]
pub struct LaneKernel {
    /// M11 = a + 2 b cos θ2, M12 = d + b cos θ2, M22 = d, h = b sin θ2 (SPEC §1.2).
    a: f32,
    b: f32,
    d: f32,
    /// G1 = ga sin θ1 + gb sin(θ1+θ2), G2 = gb sin(θ1+θ2).
    ga: f32,
    gb: f32,
    k1: [f32; 2],
    k2: [f32; 2],
    h: f32,
    substeps: u32,
    l1: f32,
    l2: f32,
    geometry: Option<Geometry>,
    isa: Isa,
}

/// Smallest number of arms worth handing to another thread.
const MIN_SPLIT: usize = 4 * W;

impl LaneKernel {
    /// The kernel for this arm; without a world there are no events but [`code::NON_FINITE`].
    /// `arm` must be validated ([`ArmParams::validate`]).
    pub fn new(arm: &ArmParams, world: Option<&World>) -> Self {
        let p = arm;
        let geometry = world.map(|w| Geometry {
            theta1_range: w.theta1_range.map(|v| v as f32),
            theta2_range: w.theta2_range.map(|v| v as f32),
            circles: w
                .circles
                .iter()
                .map(|c| {
                    let reach = c.radius + w.link_radius;
                    [c.center[0] as f32, c.center[1] as f32, (reach * reach) as f32]
                })
                .collect(),
            half_planes: w.half_planes.iter().map(|hp| [hp.normal[0] as f32, hp.normal[1] as f32, (hp.offset + w.link_radius) as f32]).collect(),
            destinations: w.destinations.map(|d| d.map(|v| v as f32)),
            tolerance_sq: (w.tolerance * w.tolerance) as f32,
        });
        Self {
            a: (p.m1 * p.lc1 * p.lc1 + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2) + p.i1 + p.i2) as f32,
            b: (p.m2 * p.l1 * p.lc2) as f32,
            d: (p.m2 * p.lc2 * p.lc2 + p.i2) as f32,
            ga: ((p.m1 * p.lc1 + p.m2 * p.l1) * p.g) as f32,
            gb: (p.m2 * p.lc2 * p.g) as f32,
            k1: p.k1.map(|v| v as f32),
            k2: p.k2.map(|v| v as f32),
            h: p.substep as f32,
            substeps: p.substeps(),
            l1: p.l1 as f32,
            l2: p.l2 as f32,
            geometry,
            isa: Isa::detect(),
        }
    }

    /// The same kernel compiled for another instruction set (for tests and benchmarks);
    /// one the CPU lacks falls back to [`Isa::Generic`]. Results are bit-identical.
    pub fn with_isa(mut self, isa: Isa) -> Self {
        self.isa = isa;
        self
    }

    /// RK4 substeps per control period.
    pub fn substeps(&self) -> u32 {
        self.substeps
    }

    /// One control period for every arm of the batch, on the calling thread.
    pub fn step(&self, batch: &mut ArmBatch) {
        let view = batch.view();
        period_dispatch(self.isa, self, view);
    }

    /// One control period for every arm of the batch, split over rayon's current pool.
    pub fn step_par(&self, batch: &mut ArmBatch) {
        self.step_split(batch.view());
    }

    fn step_split(&self, view: View<'_>) {
        if view.len() < 2 * MIN_SPLIT {
            period_dispatch(self.isa, self, view);
        } else {
            // Split on a chunk boundary; the split points do not change any lane's result.
            let mid = (view.len() / 2).div_ceil(W) * W;
            let (left, right) = view.split_at(mid);
            rayon::join(|| self.step_split(left), || self.step_split(right));
        }
    }
}

multiversion!(fn period_dispatch(kernel: &LaneKernel, view: View<'_>) => period_all);

#[inline(always)]
fn period_all(kernel: &LaneKernel, mut view: View<'_>) {
    let n = view.len();
    let mut start = 0;
    while start < n {
        let lanes = (n - start).min(W);
        period_chunk(kernel, &mut view, start, lanes);
        start += lanes;
    }
}

/// Lane values of one RK4 evaluation point: the state and its trigonometry.
#[derive(Clone, Copy)]
struct Point {
    th1: F32s,
    thd1: F32s,
    th2: F32s,
    thd2: F32s,
    s1: F32s,
    c1: F32s,
    s2: F32s,
    c2: F32s,
}

impl Point {
    #[inline(always)]
    fn new(th1: F32s, thd1: F32s, th2: F32s, thd2: F32s) -> Point {
        let (s1, c1) = th1.sincos();
        let (s2, c2) = th2.sincos();
        Point { th1, thd1, th2, thd2, s1, c1, s2, c2 }
    }

    /// z + f·k for a derivative k = (θ̇1, θ̈1, θ̇2, θ̈2).
    #[inline(always)]
    fn shifted(&self, f: F32s, k: &Deriv) -> Point {
        Point::new(self.th1 + f * k.0, self.thd1 + f * k.1, self.th2 + f * k.2, self.thd2 + f * k.3)
    }

    #[inline(always)]
    fn select(m: Mask, a: &Point, b: &Point) -> Point {
        let s = |x: F32s, y: F32s| F32s::select(m, x, y);
        Point {
            th1: s(a.th1, b.th1),
            thd1: s(a.thd1, b.thd1),
            th2: s(a.th2, b.th2),
            thd2: s(a.thd2, b.thd2),
            s1: s(a.s1, b.s1),
            c1: s(a.c1, b.c1),
            s2: s(a.s2, b.s2),
            c2: s(a.c2, b.c2),
        }
    }

    /// sin and cos of θ1 + θ2.
    #[inline(always)]
    fn s12_c12(&self) -> (F32s, F32s) {
        (self.s1 * self.c2 + self.c1 * self.s2, self.c1 * self.c2 - self.s1 * self.s2)
    }
}

/// (θ̇1, θ̈1, θ̇2, θ̈2).
#[derive(Clone, Copy)]
struct Deriv(F32s, F32s, F32s, F32s);

/// dz/dt at a point, with the servo torque recomputed from that point (SPEC §1.2–§1.3).
#[inline(always)]
fn derivative(k: &LaneKernel, z: &Point, ref1: F32s, ref2: F32s) -> Deriv {
    let sp = F32s::splat;
    let (s12, _) = z.s12_c12();
    let m11 = sp(k.a) + sp(2.0 * k.b) * z.c2;
    let m12 = sp(k.d) + sp(k.b) * z.c2;
    let m22 = sp(k.d);
    let h = sp(k.b) * z.s2;
    let tau1 = sp(k.k1[0]) * (ref1 - z.th1) - sp(k.k2[0]) * z.thd1;
    let tau2 = sp(k.k1[1]) * (ref2 - z.th2) - sp(k.k2[1]) * z.thd2;
    let g2 = sp(k.gb) * s12;
    let g1 = sp(k.ga) * z.s1 + g2;
    // rhs = τ − c − G with c = [−h (2 θ̇1 θ̇2 + θ̇2²), h θ̇1²].
    let rhs1 = tau1 + h * (sp(2.0) * z.thd1 * z.thd2 + z.thd2 * z.thd2) - g1;
    let rhs2 = tau2 - h * z.thd1 * z.thd1 - g2;
    let inv_det = sp(1.0) / (m11 * m22 - m12 * m12);
    Deriv(z.thd1, (m22 * rhs1 - m12 * rhs2) * inv_det, z.thd2, (m11 * rhs2 - m12 * rhs1) * inv_det)
}

/// Event codes of a point: collisions (bits per link) before arrivals (first destination
/// in the mask).
#[inline(always)]
fn events(k: &LaneKernel, g: &Geometry, z: &Point, dest: &[Mask; 3]) -> [u32; W] {
    let sp = F32s::splat;
    let (s12, c12) = z.s12_c12();
    let (p1x, p1y) = (sp(k.l1) * z.s1, -(sp(k.l1) * z.c1));
    let (vx, vy) = (sp(k.l2) * s12, -(sp(k.l2) * c12));
    let (p2x, p2y) = (p1x + vx, p1y + vy);
    let mut link1 = z.th1.le(sp(g.theta1_range[0])) | z.th1.ge(sp(g.theta1_range[1]));
    let mut link2 = z.th2.le(sp(g.theta2_range[0])) | z.th2.ge(sp(g.theta2_range[1]));
    let (inv_l1_sq, inv_l2_sq) = (sp(1.0 / (k.l1 * k.l1)), sp(1.0 / (k.l2 * k.l2)));
    let (zero, one) = (sp(0.0), sp(1.0));
    for &[cx, cy, reach_sq] in &g.circles {
        let (cx, cy, reach_sq) = (sp(cx), sp(cy), sp(reach_sq));
        // Link 1: the segment from the shoulder (origin) to p1.
        let t = ((cx * p1x + cy * p1y) * inv_l1_sq).max(zero).min(one);
        let (dx, dy) = (t * p1x - cx, t * p1y - cy);
        link1 = link1 | (dx * dx + dy * dy).le(reach_sq);
        // Link 2: the segment from p1 to p2 = p1 + v.
        let t = (((cx - p1x) * vx + (cy - p1y) * vy) * inv_l2_sq).max(zero).min(one);
        let (dx, dy) = (p1x + t * vx - cx, p1y + t * vy - cy);
        link2 = link2 | (dx * dx + dy * dy).le(reach_sq);
    }
    for &[nx, ny, limit] in &g.half_planes {
        let (nx, ny, limit) = (sp(nx), sp(ny), sp(limit));
        // A segment's lowest point along n is an endpoint; the shoulder is known to be free.
        let d1 = nx * p1x + ny * p1y;
        let d2 = nx * p2x + ny * p2y;
        link1 = link1 | d1.le(limit);
        link2 = link2 | d1.min(d2).le(limit);
    }
    let mut arrived = [Mask::splat(false); 3];
    for (kk, d) in g.destinations.iter().enumerate() {
        let (dx, dy) = (p2x - sp(d[0]), p2y - sp(d[1]));
        arrived[kk] = dest[kk] & (dx * dx + dy * dy).le(sp(g.tolerance_sq));
    }
    let mut out = [0u32; W];
    for i in 0..W {
        let collision = (link1.0[i] & code::LINK1 as u32) | (link2.0[i] & code::LINK2 as u32);
        let mut arrival = 0;
        for kk in (0..3).rev() {
            arrival = if arrived[kk].lane(i) { (code::ARRIVAL as u32) | kk as u32 } else { arrival };
        }
        out[i] = if collision != 0 { collision } else { arrival };
    }
    out
}

/// One control period of lanes `start .. start + lanes` (lanes ≤ W) of the view.
#[inline(always)]
fn period_chunk(k: &LaneKernel, v: &mut View<'_>, start: usize, lanes: usize) {
    let end = start + lanes;
    // Padding lanes start done, so they never hold the chunk back; their values are unused.
    let mut done = Mask(std::array::from_fn(|i| if i < lanes { 0 } else { u32::MAX }));
    let load = |s: &[f32]| F32s::load_padded(&s[start..end], 0.0);
    let mut z = Point::new(load(v.th1), load(v.thd1), load(v.th2), load(v.thd2));
    let ref1 = z.th1 + load(v.cmd1);
    let ref2 = z.th2 + load(v.cmd2);
    let bits: [u32; W] = std::array::from_fn(|i| if i < lanes { v.arrival_mask[start + i] as u32 } else { 0 });
    let dest = [Mask::from_bit(bits, 0), Mask::from_bit(bits, 1), Mask::from_bit(bits, 2)];
    let mut event = [0u32; W];
    let mut substep = [0u32; W];
    let (hh, h, h6) = (F32s::splat(0.5 * k.h), F32s::splat(k.h), F32s::splat(k.h / 6.0));
    let two = F32s::splat(2.0);
    for s in 1..=k.substeps {
        if !(!done).any() {
            break;
        }
        let k1 = derivative(k, &z, ref1, ref2);
        let z2 = z.shifted(hh, &k1);
        let k2 = derivative(k, &z2, ref1, ref2);
        let z3 = z.shifted(hh, &k2);
        let k3 = derivative(k, &z3, ref1, ref2);
        let z4 = z.shifted(h, &k3);
        let k4 = derivative(k, &z4, ref1, ref2);
        let combine = |x: F32s, a: F32s, b: F32s, c: F32s, d: F32s| x + h6 * (a + two * b + two * c + d);
        let next = Point::new(
            combine(z.th1, k1.0, k2.0, k3.0, k4.0),
            combine(z.thd1, k1.1, k2.1, k3.1, k4.1),
            combine(z.th2, k1.2, k2.2, k3.2, k4.2),
            combine(z.thd2, k1.3, k2.3, k3.3, k4.3),
        );
        let finite = next.th1.is_finite() & next.thd1.is_finite() & next.th2.is_finite() & next.thd2.is_finite();
        let mut codes = match &k.geometry {
            Some(g) => events(k, g, &next, &dest),
            None => [0; W],
        };
        for i in 0..W {
            codes[i] = if finite.lane(i) { codes[i] } else { code::NON_FINITE as u32 };
        }
        // A non-finite lane keeps its last finite state; a lane with an event keeps this one.
        z = Point::select(!done & finite, &next, &z);
        for i in 0..W {
            let newly = !done.lane(i) && codes[i] != 0;
            event[i] = if newly { codes[i] } else { event[i] };
            substep[i] = if newly { s } else { substep[i] };
            done.0[i] |= if newly { u32::MAX } else { 0 };
        }
    }
    z.th1.store(&mut v.th1[start..end]);
    z.thd1.store(&mut v.thd1[start..end]);
    z.th2.store(&mut v.th2[start..end]);
    z.thd2.store(&mut v.thd2[start..end]);
    for i in 0..lanes {
        v.event[start + i] = event[i] as u8;
        v.substep[start + i] = substep[i] as u8;
    }
}
