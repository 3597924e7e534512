//! Frames as an animated GIF: the style's palette is the global palette (a frame holds its
//! indices, so nothing is quantised), and each frame after the first stores only the
//! rectangle that changed, which keeps an episode of a few hundred frames small.

use std::io::Write;

use super::Frame;

/// Writes `frames` (all of one size and palette) as a GIF that loops, each frame shown for
/// `delay_cs` hundredths of a second.
pub fn write<W: Write>(out: W, frames: &[Frame], delay_cs: u16) -> Result<(), ::gif::EncodingError> {
    let first = frames.first().expect("an animation has a frame");
    let (w, h) = (first.width as u16, first.height as u16);
    // A GIF palette has a power-of-two size of 2 to 256 entries.
    let mut palette: Vec<u8> = first.palette.iter().flatten().copied().collect();
    let entries = first.palette.len().next_power_of_two().clamp(2, 256);
    palette.resize(entries * 3, 0);
    let mut encoder = ::gif::Encoder::new(out, w, h, &palette)?;
    encoder.set_repeat(::gif::Repeat::Infinite)?;
    let mut last: Option<&Frame> = None;
    for frame in frames {
        assert!(frame.width == first.width && frame.height == first.height && frame.palette == first.palette, "one size and palette");
        let [x0, y0, x1, y1] = match last {
            Some(prev) => changed(prev, frame).unwrap_or([0, 0, 1, 1]),
            None => [0, 0, frame.width, frame.height],
        };
        let mut pixels = Vec::with_capacity(((x1 - x0) * (y1 - y0)) as usize);
        for y in y0..y1 {
            let row = (y * frame.width) as usize;
            pixels.extend_from_slice(&frame.pixels[row + x0 as usize..row + x1 as usize]);
        }
        let mut f = ::gif::Frame::from_indexed_pixels((x1 - x0) as u16, (y1 - y0) as u16, &pixels, None);
        f.left = x0 as u16;
        f.top = y0 as u16;
        f.delay = delay_cs;
        f.dispose = ::gif::DisposalMethod::Keep;
        encoder.write_frame(&f)?;
        last = Some(frame);
    }
    Ok(())
}

/// The bounding rectangle [x0, y0, x1, y1) of the pixels that differ, or `None`.
fn changed(a: &Frame, b: &Frame) -> Option<[u32; 4]> {
    let w = a.width as usize;
    let mut r: Option<[u32; 4]> = None;
    for (k, (p, q)) in a.pixels.iter().zip(&b.pixels).enumerate() {
        if p != q {
            let (x, y) = ((k % w) as u32, (k / w) as u32);
            r = Some(match r {
                None => [x, y, x + 1, y + 1],
                Some([x0, y0, x1, y1]) => [x0.min(x), y0.min(y), x1.max(x + 1), y1.max(y + 1)],
            });
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::arm::{ArmParams, World};
    use crate::render::{Painter, Style, View};

    /// Property: the GIF decodes to the frames it was given, pixel for pixel (the changed
    /// rectangles composed over the frames before them).
    #[test]
    fn a_gif_decodes_to_its_frames() {
        let p = Painter::new(&ArmParams::default(), &World::default(), Style { size: [64, 48], ..Style::default() }).unwrap();
        let frames: Vec<Frame> = (0..5)
            .map(|k| {
                let mut f = p.blank();
                p.draw(
                    &View { state: [1.0 + 0.3 * k as f32, 0.0, 0.4, 0.0], module: Some(k % 3), target: Some(k % 3), ..View::default() },
                    &mut f,
                );
                f
            })
            .collect();
        let mut bytes = Vec::new();
        write(&mut bytes, &frames, 5).unwrap();
        let mut options = ::gif::DecodeOptions::new();
        options.set_color_output(::gif::ColorOutput::Indexed);
        let mut decoder = options.read_info(bytes.as_slice()).unwrap();
        let mut canvas = vec![0u8; 64 * 48];
        for want in &frames {
            let f = decoder.read_next_frame().unwrap().expect("a frame per frame");
            assert_eq!(f.delay, 5);
            for y in 0..f.height as usize {
                for x in 0..f.width as usize {
                    canvas[(f.top as usize + y) * 64 + f.left as usize + x] = f.buffer[y * f.width as usize + x];
                }
            }
            assert_eq!(canvas, want.pixels);
        }
        assert!(decoder.read_next_frame().unwrap().is_none());
    }
}
