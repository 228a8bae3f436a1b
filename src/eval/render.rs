//! Looking at a run: frames with our box drawn (green when found, red when lost), the
//! ground truth in yellow, and a contact sheet of a dozen frames per sequence.

use crate::error::Result;
use crate::frame::Frame;
use crate::geometry::BBox;
use std::path::Path;

/// Colour of our box when found / lost, and of the ground truth.
pub const FOUND: [u8; 3] = [40, 220, 40];
pub const LOST: [u8; 3] = [230, 40, 40];
pub const TRUTH: [u8; 3] = [250, 220, 30];

/// Draw a `thickness`-pixel outline of `b` (clipped to the frame).
pub fn draw_box(f: &mut Frame, b: &BBox, colour: [u8; 3], thickness: i64) {
    let (w, h) = (f.width as i64, f.height as i64);
    let x0 = b.x.round() as i64;
    let y0 = b.y.round() as i64;
    let x1 = (b.x + b.w).round() as i64 - 1;
    let y1 = (b.y + b.h).round() as i64 - 1;
    let mut put = |x: i64, y: i64| {
        if x >= 0 && y >= 0 && x < w && y < h {
            let i = 3 * (y * w + x) as usize;
            f.rgb[i..i + 3].copy_from_slice(&colour);
        }
    };
    for t in 0..thickness {
        for x in x0..=x1 {
            put(x, y0 + t);
            put(x, y1 - t);
        }
        for y in y0..=y1 {
            put(x0 + t, y);
            put(x1 - t, y);
        }
    }
}

/// A frame with the boxes drawn on it.
pub fn annotate(frame: &Frame, ours: &BBox, found: bool, truth: Option<&BBox>) -> Frame {
    let mut f = frame.clone();
    if let Some(g) = truth {
        draw_box(&mut f, g, TRUTH, 1);
    }
    draw_box(&mut f, ours, if found { FOUND } else { LOST }, 2);
    f
}

/// Lays out a contact sheet: `cols` thumbnails per row, each `1/scale` of the frame.
pub struct ContactSheet {
    frames: Vec<Frame>,
}

impl ContactSheet {
    pub fn new() -> Self {
        ContactSheet { frames: Vec::new() }
    }

    /// Add an annotated frame (downscaled by `scale`, nearest neighbour).
    pub fn push(&mut self, f: &Frame, scale: u32) {
        let s = scale.max(1);
        let (w, h) = ((f.width / s).max(1), (f.height / s).max(1));
        let mut rgb = Vec::with_capacity((3 * w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                rgb.extend_from_slice(
                    &f.pixel((x * s).min(f.width - 1), (y * s).min(f.height - 1)),
                );
            }
        }
        self.frames.push(Frame {
            width: w,
            height: h,
            rgb,
        });
    }

    /// Write the sheet, 4 thumbnails per row, a 2-pixel dark gap between them.
    pub fn save(&self, path: &Path) -> Result<()> {
        let Some(first) = self.frames.first() else {
            return Ok(());
        };
        let (tw, th, gap, cols) = (first.width, first.height, 2u32, 4u32);
        let rows = (self.frames.len() as u32).div_ceil(cols);
        let (w, h) = (cols * (tw + gap) + gap, rows * (th + gap) + gap);
        let mut sheet = Frame {
            width: w,
            height: h,
            rgb: vec![30; (3 * w * h) as usize],
        };
        for (k, t) in self.frames.iter().enumerate() {
            let (ox, oy) = (
                gap + (k as u32 % cols) * (tw + gap),
                gap + (k as u32 / cols) * (th + gap),
            );
            for y in 0..t.height.min(th) {
                for x in 0..t.width.min(tw) {
                    let i = 3 * ((oy + y) * w + ox + x) as usize;
                    sheet.rgb[i..i + 3].copy_from_slice(&t.pixel(x, y));
                }
            }
        }
        sheet.save(path)
    }
}

impl Default for ContactSheet {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_outline_and_sheet() {
        let mut f = Frame::from_rgb(10, 8, vec![0; 240]).unwrap();
        draw_box(&mut f, &BBox::new(2.0, 2.0, 4.0, 3.0), FOUND, 1);
        assert_eq!(f.pixel(2, 2), FOUND);
        assert_eq!(f.pixel(5, 4), FOUND);
        assert_eq!(f.pixel(3, 3), [0, 0, 0], "inside stays");
        assert_eq!(f.pixel(7, 2), [0, 0, 0], "outside stays");
        let mut s = ContactSheet::new();
        for _ in 0..5 {
            s.push(&f, 2);
        }
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sheet.png");
        s.save(&p).unwrap();
        let back = Frame::load(&p).unwrap();
        assert_eq!((back.width, back.height), (4 * 7 + 2, 2 * 6 + 2));
    }
}
