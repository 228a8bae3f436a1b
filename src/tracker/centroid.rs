//! The centroid estimator of the paper preset: the mean position and spread of the object samples.

use super::Tracker;
use crate::geometry::BBox;

impl Tracker {
    pub(super) fn estimate_centroid(&self, ys: &[f32]) -> (BBox, f32, bool) {
        let m = self.points.len().max(1);
        let (mut n, mut sx, mut sy, mut sxx, mut syy) = (0usize, 0f64, 0f64, 0f64, 0f64);
        for (p, &y) in self.points.iter().zip(ys) {
            if y > self.cfg.threshold {
                let (px, py) = (p[0] as f64 + 0.5, p[1] as f64 + 0.5);
                n += 1;
                sx += px;
                sy += py;
                sxx += px * px;
                syy += py * py;
            }
        }
        let score = n as f32 / m as f32;
        if n < self.cfg.min_object_samples {
            return (self.bbox, score, false);
        }
        let nf = n as f64;
        let (mx, my) = (sx / nf, sy / nf);
        let sdx = (sxx / nf - mx * mx).max(0.0).sqrt() as f32;
        let sdy = (syy / nf - my * my).max(0.0).sqrt() as f32;
        let w = (12f32.sqrt() * sdx)
            .clamp(0.5 * self.bbox.w, 2.0 * self.bbox.w)
            .max(1.0);
        let h = (12f32.sqrt() * sdy)
            .clamp(0.5 * self.bbox.h, 2.0 * self.bbox.h)
            .max(1.0);
        (BBox::from_center(mx as f32, my as f32, w, h), score, true)
    }
}
