//! The centroid estimator of the paper preset: `M` random points in the search region; the
//! object points are those with `y > threshold`, the centre is their mean position and the
//! size `√12 · std` per axis (the width of a uniform spread). Fewer than
//! `min_object_samples` object points: not found.
//! The confidence is the share of object points.

use super::estimator::{Estimate, Observation};
use crate::Rng;
use crate::config::TrackerConfig;
use crate::geometry::{BBox, Point};
use rand::Rng as _;

/// The centroid estimator and the slices of the configuration it reads.
#[derive(Debug, Clone)]
pub(super) struct Centroid {
    /// `M`.
    samples: usize,
    threshold: f32,
    min_object_samples: usize,
}

impl Centroid {
    pub(super) fn new(cfg: &TrackerConfig) -> Centroid {
        Centroid {
            samples: cfg.search.frame_samples,
            threshold: cfg.llnf.threshold,
            min_object_samples: cfg.loss.min_object_samples,
        }
    }

    /// `M` points drawn uniformly from the region's pixels.
    pub(super) fn lay_out(
        &self,
        region: &BBox,
        (width, height): (u32, u32),
        points: &mut Vec<Point>,
        rng: &mut Rng,
    ) {
        points.clear();
        let (x0, y0) = (region.x.floor() as u32, region.y.floor() as u32);
        let x1 = ((region.x + region.w).ceil() as u32).clamp(x0 + 1, width);
        let y1 = ((region.y + region.h).ceil() as u32).clamp(y0 + 1, height);
        for _ in 0..self.samples {
            points.push([rng.random_range(x0..x1), rng.random_range(y0..y1)]);
        }
    }

    pub(super) fn estimate(&self, o: &Observation) -> Estimate {
        let m = o.points.len().max(1);
        let (mut n, mut sx, mut sy, mut sxx, mut syy) = (0usize, 0f64, 0f64, 0f64, 0f64);
        for (p, &y) in o.points.iter().zip(o.ys) {
            if y > self.threshold {
                let (px, py) = (p[0] as f64 + 0.5, p[1] as f64 + 0.5);
                n += 1;
                sx += px;
                sy += py;
                sxx += px * px;
                syy += py * py;
            }
        }
        let score = n as f32 / m as f32;
        let mut e = Estimate {
            bbox: o.last,
            score,
            confidence: score,
            found: false,
            follows: false,
            shown: false,
        };
        if n < self.min_object_samples {
            return e;
        }
        let nf = n as f64;
        let (mx, my) = (sx / nf, sy / nf);
        let sdx = (sxx / nf - mx * mx).max(0.0).sqrt() as f32;
        let sdy = (syy / nf - my * my).max(0.0).sqrt() as f32;
        let w = (12f32.sqrt() * sdx).max(1.0);
        let h = (12f32.sqrt() * sdy).max(1.0);
        e.bbox = BBox::from_center(mx as f32, my as f32, w, h);
        (e.found, e.shown) = (true, true);
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;
    use crate::frame::Frame;

    fn paper() -> Centroid {
        Centroid::new(&TrackerConfig::preset(Preset::Paper))
    }

    fn observe<'a>(frame: &'a Frame, points: &'a [Point], ys: &'a [f32], last: BBox) -> Estimate {
        paper().estimate(&Observation {
            frame,
            points,
            ys,
            pred: last,
            last,
            lost: false,
            width: 100,
            height: 100,
        })
    }

    /// Worked by hand. The object points (y > 0.5) are the pixels x ∈ {10, 11, 12, 13},
    /// y ∈ {20, 21}: their centres are x + ½, so the mean is (12, 21) and the standard
    /// deviations √((0.25·(1.5² + 0.5²)·2)) = √1.25 and 0.5; the size is √12 times those,
    /// √15 ≈ 3.873 by √3 ≈ 1.732. The point at (50, 50) has y = 0.5, not above the
    /// threshold, and the one at (90, 5) is background. Confidence: 8 of 10 points.
    #[test]
    fn centre_is_the_mean_and_size_the_uniform_width_of_the_object_points() {
        let frame = Frame::from_rgb(100, 100, vec![0; 100 * 100 * 3]).unwrap();
        let mut points: Vec<Point> = Vec::new();
        for y in 20..22 {
            for x in 10..14 {
                points.push([x, y]);
            }
        }
        points.extend([[50, 50], [90, 5]]);
        let mut ys = vec![0.9f32; 8];
        ys.extend([0.5, 0.1]);
        let e = observe(&frame, &points, &ys, BBox::new(0.0, 0.0, 3.0, 2.0));
        assert!(e.found);
        assert_eq!(e.score, 0.8);
        assert!((e.bbox.cx() - 12.0).abs() < 1e-4, "{}", e.bbox);
        assert!((e.bbox.cy() - 21.0).abs() < 1e-4, "{}", e.bbox);
        assert!((e.bbox.w - 15f32.sqrt()).abs() < 1e-4, "{}", e.bbox);
        assert!((e.bbox.h - 3f32.sqrt()).abs() < 1e-4, "{}", e.bbox);
    }

    #[test]
    fn size_is_the_spreads_and_too_few_object_points_are_not_found() {
        let frame = Frame::from_rgb(100, 100, vec![0; 100 * 100 * 3]).unwrap();
        let points: Vec<Point> = (0..8).map(|k| [10 + k % 4, 20 + k / 4]).collect();
        let ys = vec![1.0f32; 8];
        // the size is the spread's, however far from the last (the height at least a pixel)
        let e = observe(&frame, &points, &ys, BBox::new(0.0, 0.0, 40.0, 40.0));
        assert!((e.bbox.w - 15f32.sqrt()).abs() < 1e-4, "{}", e.bbox);
        assert!((e.bbox.h - 3f32.sqrt()).abs() < 1e-4, "{}", e.bbox);
        let e = observe(&frame, &points, &ys, BBox::new(0.0, 0.0, 1.0, 0.5));
        assert!((e.bbox.w - 15f32.sqrt()).abs() < 1e-4, "{}", e.bbox);
        // 4 object points, fewer than the paper's 5: not found, the last box held
        let e = observe(
            &frame,
            &points[..4],
            &ys[..4],
            BBox::new(1.0, 2.0, 3.0, 4.0),
        );
        assert!(!e.found);
        assert_eq!(e.bbox, BBox::new(1.0, 2.0, 3.0, 4.0));
        assert_eq!(e.score, 1.0);
    }

    #[test]
    fn points_are_drawn_inside_the_region() {
        let mut rng = <Rng as rand::SeedableRng>::seed_from_u64(1);
        let mut pts = Vec::new();
        paper().lay_out(
            &BBox::new(10.5, 20.0, 5.0, 3.0),
            (100, 100),
            &mut pts,
            &mut rng,
        );
        assert_eq!(pts.len(), 1000);
        assert!(
            pts.iter()
                .all(|p| (10..16).contains(&p[0]) && (20..23).contains(&p[1]))
        );
        assert!(pts.iter().any(|p| p[0] == 15) && pts.iter().any(|p| p[0] == 10));
    }
}
