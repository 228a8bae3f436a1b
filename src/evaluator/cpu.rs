//! The CPU evaluator: the reference implementation of the hot path, and the shipped CPU
//! backend. Features by [`crate::features::feature_at`] (twin of `shaders/features.wgsl`),
//! outputs by [`Llnf::eval`] (twin of `shaders/llnf.wgsl`), run through its bit-identical
//! structure-of-arrays layout [`LlnfSoa`].

use super::Evaluator;
use crate::error::Result;
use crate::features::lattice::{LatticeSums, lattice_prefix};
use crate::features::{CropTables, Feature, FeatureParams, feature_at_mapped};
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
        let lut = params.colour.lut();
        while !points.is_empty() {
            match lattice_prefix(points) {
                Some((cols, rows)) if cols > 1 && rows > 1 && cols * rows >= MIN_LATTICE => {
                    let n = cols * rows;
                    self.lattice.features(
                        frame,
                        &points[..n],
                        (cols, rows),
                        params,
                        lut.as_ref(),
                        &mut emit,
                    );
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
                            emit(feature_at_mapped(frame, p, params, lut.as_ref()));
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
        // the model is moved out for the loop (each_feature borrows the evaluator)
        let soa = std::mem::take(&mut self.soa);
        self.each_feature(frame, points, params, |f| out.push(soa.eval(&f)));
        self.soa = soa;
        Ok(())
    }
}
