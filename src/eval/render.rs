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

/// Lays out a contact sheet: 4 thumbnails per row, each labelled with its frame number
/// (red with "lost" where the target was not found), and a legend strip below.
pub struct ContactSheet {
    frames: Vec<(Frame, String, bool)>,
}

/// Height of a tile's label band and of the legend strip, pixels.
const LABEL_H: u32 = 16;

impl ContactSheet {
    pub fn new() -> Self {
        ContactSheet { frames: Vec::new() }
    }

    /// Add an annotated frame (downscaled by `scale`, nearest neighbour) with its 1-based
    /// frame number and whether the target was found there.
    pub fn push(&mut self, f: &Frame, scale: u32, frame_number: usize, found: bool) {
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
        let label = if found {
            format!("frame {frame_number}")
        } else {
            format!("frame {frame_number}: lost")
        };
        self.frames.push((
            Frame {
                width: w,
                height: h,
                rgb,
            },
            label,
            found,
        ));
    }

    /// Write the sheet: 4 thumbnails per row under their labels, a 2-pixel dark gap between
    /// them, the legend below.
    pub fn save(&self, path: &Path) -> Result<()> {
        use plotters::prelude::*;
        let Some((first, _, _)) = self.frames.first() else {
            return Ok(());
        };
        let (tw, th, gap, cols) = (first.width, first.height + LABEL_H, 2u32, 4u32);
        let rows = (self.frames.len() as u32).div_ceil(cols);
        let (w, h) = (cols * (tw + gap) + gap, rows * (th + gap) + gap + LABEL_H);
        let mut sheet = Frame {
            width: w,
            height: h,
            rgb: vec![30; (3 * w * h) as usize],
        };
        let origin = |k: usize| {
            (
                gap + (k as u32 % cols) * (tw + gap),
                gap + (k as u32 / cols) * (th + gap),
            )
        };
        for (k, (t, _, _)) in self.frames.iter().enumerate() {
            let (ox, oy) = origin(k);
            for y in 0..t.height.min(th - LABEL_H) {
                for x in 0..t.width.min(tw) {
                    let i = 3 * ((oy + LABEL_H + y) * w + ox + x) as usize;
                    sheet.rgb[i..i + 3].copy_from_slice(&t.pixel(x, y));
                }
            }
        }
        crate::eval::report::register_font()?;
        let text_err = |e: &dyn std::fmt::Display| crate::error::Error::Frame {
            path: path.to_path_buf(),
            reason: format!("cannot draw the labels: {e}"),
        };
        {
            let root = BitMapBackend::with_buffer(&mut sheet.rgb, (w, h)).into_drawing_area();
            let style = |c: [u8; 3]| {
                ("sans-serif", 12)
                    .into_font()
                    .color(&RGBColor(c[0], c[1], c[2]))
            };
            for (k, (_, label, found)) in self.frames.iter().enumerate() {
                let (ox, oy) = origin(k);
                let c = if *found { [230, 230, 230] } else { LOST };
                root.draw(&Text::new(
                    label.as_str(),
                    (ox as i32 + 2, oy as i32 + 2),
                    style(c),
                ))
                .map_err(|e| text_err(&e))?;
            }
            let y = (h - LABEL_H + 2) as i32;
            let mut x = gap as i32 + 2;
            for (text, c) in [
                ("ours: found", FOUND),
                ("ours: lost (box held)", LOST),
                ("ground truth", TRUTH),
            ] {
                root.draw(&Rectangle::new(
                    [(x, y + 2), (x + 10, y + 10)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))
                .map_err(|e| text_err(&e))?;
                root.draw(&Text::new(text, (x + 14, y), style([230, 230, 230])))
                    .map_err(|e| text_err(&e))?;
                x += 14 + 8 * text.chars().count() as i32 + 10;
            }
            root.present().map_err(|e| text_err(&e))?;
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
        let big = Frame::from_rgb(160, 120, vec![0; 160 * 120 * 3]).unwrap();
        let mut s = ContactSheet::new();
        for k in 0..5 {
            s.push(&big, 2, k + 1, k != 3);
        }
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("sheet.png");
        s.save(&p).unwrap();
        let back = Frame::load(&p).unwrap();
        // 4 columns of 80-pixel tiles, 2 rows of (60 + label) pixels, the legend below
        assert_eq!(
            (back.width, back.height),
            (4 * 82 + 2, 2 * (76 + 2) + 2 + 16)
        );
        // each tile's label band carries text (light pixels on the dark band); the lost
        // tile's is red; the legend strip shows the three colours
        let band = |k: u32, pred: &dyn Fn([u8; 3]) -> bool| {
            let (ox, oy) = (2 + (k % 4) * 82, 2 + (k / 4) * 78);
            (oy..oy + 16).any(|y| (ox..ox + 80).any(|x| pred(back.pixel(x, y))))
        };
        for k in 0..5 {
            assert!(
                band(k, &|p| p.iter().any(|&c| c > 150)),
                "tile {k} has no label"
            );
        }
        let red = |p: [u8; 3]| p[0] > 150 && p[1] < 100;
        assert!(
            band(3, &red) && !band(0, &red),
            "the lost tile's label is red"
        );
        let legend = |c: [u8; 3]| (0..back.width).any(|x| back.pixel(x, back.height - 8) == c);
        assert!(legend(FOUND) && legend(LOST) && legend(TRUTH));
    }
}
