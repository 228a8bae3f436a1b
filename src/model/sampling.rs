//! Initial sampling and labels, paper §4.2, eq. 4.
//!
//! `N` random positions on the first frame, each labelled
//! `f(x_i, y_i) = 1` if the pixel lies inside the user's box `O_0`, else `0` (eq. 4).
//! The paper samples the whole screen ([`SamplingMode::WholeFrame`]). Only 1–4 % of such
//! samples fall inside a typical box (docs/method.md §7), so the product also offers a context
//! region around the box and a balanced draw with a fixed share inside the box.

use crate::Rng;
use crate::geometry::{BBox, Point};
use rand::Rng as _;

/// Where the initial samples are drawn.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum SamplingMode {
    /// Uniform over the whole frame (the paper).
    WholeFrame,
    /// Uniform over the box scaled by `factor` (≥ 1) about its centre, clamped to the frame.
    Context { factor: f32 },
    /// A share `inside` (0..1) of the samples uniform inside the box, the rest uniform in the
    /// context region (box scaled by `factor`) outside the box.
    Balanced { factor: f32, inside: f32 },
}

/// True when pixel `p` (its centre `p + 0.5`) lies inside `b` (eq. 4's `(x, y) ∈ O_0`).
#[inline]
pub fn inside(b: &BBox, p: Point) -> bool {
    let (x, y) = (p[0] as f32 + 0.5, p[1] as f32 + 0.5);
    x >= b.x && x < b.x + b.w && y >= b.y && y < b.y + b.h
}

/// A uniform random pixel of the region `r` (clipped to the frame, non-empty).
fn uniform_in(r: &BBox, rng: &mut Rng) -> Point {
    let x0 = r.x.floor().max(0.0) as u32;
    let y0 = r.y.floor().max(0.0) as u32;
    let x1 = ((r.x + r.w).ceil() as u32).max(x0 + 1);
    let y1 = ((r.y + r.h).ceil() as u32).max(y0 + 1);
    [rng.random_range(x0..x1), rng.random_range(y0..y1)]
}

/// Draw `n` samples for the box `b` on a `width × height` frame and label them (eq. 4).
pub fn initial_samples(
    width: u32,
    height: u32,
    b: &BBox,
    n: usize,
    mode: SamplingMode,
    rng: &mut Rng,
) -> (Vec<Point>, Vec<f32>) {
    let frame = BBox::new(0.0, 0.0, width as f32, height as f32);
    let inner = b.clip_to(width, height);
    let mut pts = Vec::with_capacity(n);
    match mode {
        SamplingMode::WholeFrame => pts.extend((0..n).map(|_| uniform_in(&frame, rng))),
        SamplingMode::Context { factor } => {
            let ctx = b.scaled(factor).clip_to(width, height);
            pts.extend((0..n).map(|_| uniform_in(&ctx, rng)));
        }
        SamplingMode::Balanced {
            factor,
            inside: share,
        } => {
            let ctx = b.scaled(factor).clip_to(width, height);
            let n_in = ((n as f32) * share).round() as usize;
            pts.extend((0..n_in).map(|_| uniform_in(&inner, rng)));
            // rejection sampling outside the box; the context is at least 1.2x the box, so
            // this ends quickly; a bounded number of tries keeps it total.
            let mut tries = 0usize;
            while pts.len() < n && tries < 100 * n {
                tries += 1;
                let p = uniform_in(&ctx, rng);
                if !inside(b, p) {
                    pts.push(p);
                }
            }
            while pts.len() < n {
                pts.push(uniform_in(&frame, rng));
            }
        }
    }
    let labels = pts
        .iter()
        .map(|&p| if inside(b, p) { 1.0 } else { 0.0 })
        .collect();
    (pts, labels)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn labels_follow_eq4_and_modes_place_samples() {
        let b = BBox::new(40.0, 30.0, 20.0, 10.0);
        let mut rng = Rng::seed_from_u64(1);
        let (p, l) = initial_samples(200, 100, &b, 5000, SamplingMode::WholeFrame, &mut rng);
        assert_eq!(p.len(), 5000);
        for (pt, lab) in p.iter().zip(&l) {
            let want = pt[0] >= 40 && pt[0] < 60 && pt[1] >= 30 && pt[1] < 40;
            assert_eq!(*lab == 1.0, want, "{pt:?}");
            assert!(pt[0] < 200 && pt[1] < 100);
        }
        let frac = l.iter().sum::<f32>() / 5000.0;
        assert!(
            (frac - 0.01).abs() < 0.006,
            "whole-frame inside share {frac}"
        );
        let (_, lb) = initial_samples(
            200,
            100,
            &b,
            5000,
            SamplingMode::Balanced {
                factor: 3.0,
                inside: 0.5,
            },
            &mut rng,
        );
        assert!((lb.iter().sum::<f32>() / 5000.0 - 0.5).abs() < 1e-3);
        let (pc, _) = initial_samples(
            200,
            100,
            &b,
            1000,
            SamplingMode::Context { factor: 2.0 },
            &mut rng,
        );
        assert!(
            pc.iter()
                .all(|p| p[0] >= 30 && p[0] < 70 && p[1] >= 25 && p[1] < 45)
        );
    }
}
