//! Boxes in pixel coordinates, IoU, clamping, a polygon's bounding box.
//!
//! Inside the library a box is `(x, y, w, h)` with `(x, y)` the top-left corner in
//! **0-based** pixel coordinates (continuous: pixel `i` covers `[i, i+1)`). OTB files are
//! 1-based; the conversion happens only in [`crate::eval::formats`] and the CLI.

use serde::{Deserialize, Serialize};

/// An axis-aligned box: top-left corner and size, in pixels (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BBox {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

impl BBox {
    pub const fn new(x: f32, y: f32, w: f32, h: f32) -> Self {
        BBox { x, y, w, h }
    }

    /// Box of size `(w, h)` centred on `(cx, cy)`.
    pub fn from_center(cx: f32, cy: f32, w: f32, h: f32) -> Self {
        BBox {
            x: cx - 0.5 * w,
            y: cy - 0.5 * h,
            w,
            h,
        }
    }

    pub fn cx(&self) -> f32 {
        self.x + 0.5 * self.w
    }

    pub fn cy(&self) -> f32 {
        self.y + 0.5 * self.h
    }

    pub fn area(&self) -> f32 {
        self.w.max(0.0) * self.h.max(0.0)
    }

    /// True when every field is finite and both sides are positive.
    pub fn is_valid(&self) -> bool {
        [self.x, self.y, self.w, self.h]
            .iter()
            .all(|v| v.is_finite())
            && self.w > 0.0
            && self.h > 0.0
    }

    /// Intersection area with `other`.
    pub fn intersection(&self, other: &BBox) -> f32 {
        let ix = (self.x + self.w).min(other.x + other.w) - self.x.max(other.x);
        let iy = (self.y + self.h).min(other.y + other.h) - self.y.max(other.y);
        ix.max(0.0) * iy.max(0.0)
    }

    /// Intersection over union; 0 when either box is empty.
    pub fn iou(&self, other: &BBox) -> f32 {
        let i = self.intersection(other);
        let u = self.area() + other.area() - i;
        if u <= 0.0 { 0.0 } else { i / u }
    }

    /// Distance between the two centres, in pixels.
    pub fn center_distance(&self, other: &BBox) -> f32 {
        ((self.cx() - other.cx()).powi(2) + (self.cy() - other.cy()).powi(2)).sqrt()
    }

    /// The part of the box inside a `width × height` frame (may be empty).
    pub fn clip_to(&self, width: u32, height: u32) -> BBox {
        let x0 = self.x.max(0.0);
        let y0 = self.y.max(0.0);
        let x1 = (self.x + self.w).min(width as f32);
        let y1 = (self.y + self.h).min(height as f32);
        BBox {
            x: x0,
            y: y0,
            w: (x1 - x0).max(0.0),
            h: (y1 - y0).max(0.0),
        }
    }

    /// Shift the box (keeping its size, shrunk to the frame if larger) so that its centre
    /// lies inside the frame. Used to keep predictions on screen.
    pub fn keep_center_inside(&self, width: u32, height: u32) -> BBox {
        let w = self.w.min(width as f32).max(1.0);
        let h = self.h.min(height as f32).max(1.0);
        let cx = self.cx().clamp(0.0, width as f32);
        let cy = self.cy().clamp(0.0, height as f32);
        BBox::from_center(cx, cy, w, h)
    }

    /// The same centre, sides multiplied by `s`.
    pub fn scaled(&self, s: f32) -> BBox {
        BBox::from_center(self.cx(), self.cy(), self.w * s, self.h * s)
    }
}

impl std::fmt::Display for BBox {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{},{},{}", self.x, self.y, self.w, self.h)
    }
}

/// A sample position: integer pixel coordinates `(x, y)`, 0-based.
/// Keep in sync with `shaders/common.wgsl` (`vec2<u32>`).
pub type Point = [u32; 2];

/// The axis-aligned box of a polygon: x from the smallest to the largest x of its points,
/// y likewise (what the VOT toolkit's rectangle conversion of a polygon gives).
pub fn polygon_bbox(p: &[(f32, f32)]) -> BBox {
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for &(x, y) in p {
        x0 = x0.min(x);
        y0 = y0.min(y);
        x1 = x1.max(x);
        y1 = y1.max(y);
    }
    BBox::new(x0, y0, x1 - x0, y1 - y0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iou_identical_disjoint_nested() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        assert_eq!(a.iou(&a), 1.0);
        assert_eq!(a.iou(&BBox::new(20.0, 0.0, 10.0, 10.0)), 0.0);
        // touching edges: no overlap
        assert_eq!(a.iou(&BBox::new(10.0, 0.0, 10.0, 10.0)), 0.0);
        // nested 5x5 in 10x10: 25/100
        assert!((a.iou(&BBox::new(2.0, 2.0, 5.0, 5.0)) - 0.25).abs() < 1e-6);
        // half shifted: inter 50, union 150
        assert!((a.iou(&BBox::new(5.0, 0.0, 10.0, 10.0)) - 1.0 / 3.0).abs() < 1e-6);
        assert_eq!(a.iou(&BBox::new(0.0, 0.0, 0.0, 0.0)), 0.0);
    }

    #[test]
    fn clip_and_center() {
        let b = BBox::new(-5.0, -5.0, 10.0, 10.0).clip_to(100, 100);
        assert_eq!(b, BBox::new(0.0, 0.0, 5.0, 5.0));
        let c = BBox::new(200.0, 50.0, 10.0, 10.0).keep_center_inside(100, 100);
        assert_eq!(c.cx(), 100.0);
        assert!(!BBox::new(0.0, 0.0, f32::NAN, 3.0).is_valid());
        assert!(!BBox::new(0.0, 0.0, -1.0, 3.0).is_valid());
    }
}
