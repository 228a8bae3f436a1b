//! The CPU evaluator: the reference implementation of the hot path, and the shipped CPU
//! backend. Features by [`crate::features::feature_at`] (twin of `shaders/features.wgsl`)
//! — for the search grid by the separable window sums of [`crate::features::lattice`],
//! equal to it within f32 rounding — and outputs by [`Llnf::eval`] (twin of
//! `shaders/llnf.wgsl`), run through its bit-identical structure-of-arrays layout
//! [`LlnfSoa`].

use super::Evaluator;
use crate::error::Result;
use crate::features::lattice::{Lattice, LatticeSums, lattice_prefix};
use crate::features::{CropTables, Feature, FeatureParams, feature_at};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::{Llnf, LlnfSoa};

/// The CPU evaluator. Holds the model; allocation-free per frame once `out` has grown.
#[derive(Debug, Default, Clone)]
pub struct CpuEvaluator {
    model: Llnf,
    soa: LlnfSoa,
    tables: CropTables,
    lattice: LatticeSums,
}

/// The smallest lattice (points) worth the separable path.
const MIN_LATTICE: usize = 16;

impl CpuEvaluator {
    /// eq. 3 at every point, in order, each passed to `emit`: lattices of points (the
    /// search grid; [`lattice_prefix`]) by separable window sums, any other points by
    /// summed-area tables where their windows overlap enough, else window by window.
    fn each_feature(
        &mut self,
        frame: &Frame,
        mut points: &[Point],
        params: &FeatureParams,
        mut emit: impl FnMut(Feature),
    ) {
        while !points.is_empty() {
            match lattice_prefix(points) {
                Some((cols, rows)) if cols > 1 && rows > 1 && cols * rows >= MIN_LATTICE => {
                    let n = cols * rows;
                    let job = Lattice {
                        frame,
                        points: &points[..n],
                        shape: (cols, rows),
                        params,
                    };
                    self.lattice.features(&job, &mut emit);
                    points = &points[n..];
                }
                _ => {
                    if let Some(crop) = CropTables::pays(frame, points, params) {
                        self.tables.build(frame, crop, params);
                        for &p in points {
                            emit(self.tables.feature(frame, p, params));
                        }
                    } else {
                        for &p in points {
                            emit(feature_at(frame, p, params));
                        }
                    }
                    return;
                }
            }
        }
    }
}

impl Evaluator for CpuEvaluator {
    fn backend_name(&self) -> &'static str {
        "cpu"
    }

    fn adapter(&self) -> Option<String> {
        None
    }

    fn features(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<Feature>,
    ) -> Result<()> {
        out.clear();
        super::check_points(frame, points)?;
        self.each_feature(frame, points, params, |f| out.push(f));
        Ok(())
    }

    fn set_model(&mut self, model: &Llnf) -> Result<()> {
        self.model.clone_from(model);
        self.soa = LlnfSoa::new(model);
        Ok(())
    }

    fn evaluate(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<f32>,
    ) -> Result<()> {
        out.clear();
        super::check_points(frame, points)?;
        // the model is moved out for the loop (each_feature borrows the evaluator)
        let soa = std::mem::take(&mut self.soa);
        self.each_feature(frame, points, params, |f| out.push(soa.eval(&f)));
        self.soa = soa;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::feature_at;
    use crate::model::llnf::Rule;

    /// Lattices (a strided one clipped by the border, a second one after it) and loose
    /// points in one call: every output is the scalar feature through the model.
    #[test]
    fn lattices_and_loose_points_in_one_call() {
        let mut s = 12345u32;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s
        };
        let (w, h) = (90u32, 70u32);
        let frame = Frame::from_rgb(w, h, (0..w * h * 3).map(|_| next() as u8).collect()).unwrap();
        let model = Llnf {
            rules: (0..12)
                .map(|k| Rule {
                    centre: std::array::from_fn(|d| ((k * 7 + d * 3) % 10) as f32 / 10.0),
                    inv_var: [20.0; 6],
                    a: [0.0; 6],
                    a0: (k % 2) as f32,
                })
                .collect(),
            ..Default::default()
        };
        let mut points: Vec<Point> = Vec::new();
        for y in (40..70).step_by(3) {
            for x in (60..90).step_by(3) {
                points.push([x, y]);
            }
        }
        for y in (0..70).step_by(9) {
            for x in (0..90).step_by(9) {
                points.push([x, y]);
            }
        }
        points.extend((0..30).map(|_| [next() % w, next() % h]));
        let params = FeatureParams::default();
        let mut ev = CpuEvaluator::default();
        ev.set_model(&model).unwrap();
        let mut got = Vec::new();
        ev.evaluate(&frame, &points, &params, &mut got).unwrap();
        let mut feats = Vec::new();
        ev.features(&frame, &points, &params, &mut feats).unwrap();
        assert_eq!((got.len(), feats.len()), (points.len(), points.len()));
        let close = |a: f32, b: f32, tol: f32| (a - b).abs() < tol;
        for (i, p) in points.iter().enumerate() {
            let f = feature_at(&frame, *p, &params);
            for k in 0..6 {
                assert!(
                    close(feats[i][k], f[k], 2e-6),
                    "point {p:?}: {:?} vs {f:?}",
                    feats[i]
                );
            }
            let y = model.eval(&f);
            assert!(close(got[i], y, 1e-5), "point {p:?}: {} vs {y}", got[i]);
        }
    }

    /// A point outside the frame (here in a lattice reaching past the right edge, where the
    /// lattice path's windows would be empty) is an error naming it, as on the GPU.
    #[test]
    fn a_point_outside_the_frame_is_an_error() {
        let frame = Frame::from_rgb(40, 30, vec![100; 40 * 30 * 3]).unwrap();
        let points: Vec<Point> = (0..6)
            .flat_map(|y| (0..8).map(move |x| [30 + 2 * x, 5 * y]))
            .collect();
        let mut ev = CpuEvaluator::default();
        let mut out = Vec::new();
        let e = ev
            .evaluate(&frame, &points, &FeatureParams::default(), &mut out)
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "sample point (40, 0) lies outside the 40x30 frame"
        );
        let mut feats = Vec::new();
        assert!(
            ev.features(&frame, &points, &FeatureParams::default(), &mut feats)
                .is_err()
        );
        // inside, the same points are fine
        let inside: Vec<Point> = points.iter().map(|p| [p[0].min(39), p[1]]).collect();
        ev.evaluate(&frame, &inside, &FeatureParams::default(), &mut out)
            .unwrap();
        assert_eq!(out.len(), inside.len());
    }
}
