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
        // the size within 1/c..c of the last (a guard the paper does not have: c = 0 is off)
        let c = self.cfg.centroid_size_clamp;
        let lim = |v: f32, last: f32| {
            if c >= 1.0 {
                v.clamp(last / c, last * c)
            } else {
                v
            }
        };
        let w = lim(12f32.sqrt() * sdx, self.bbox.w).max(1.0);
        let h = lim(12f32.sqrt() * sdy, self.bbox.h).max(1.0);
        (BBox::from_center(mx as f32, my as f32, w, h), score, true)
    }
}
