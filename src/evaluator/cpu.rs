//! The CPU evaluator: the reference implementation of the hot path, and the shipped CPU
//! backend. Features by [`crate::features::feature_at`] (twin of `shaders/features.wgsl`),
//! outputs by [`Llnf::eval`] (twin of `shaders/llnf.wgsl`), run through its bit-identical
//! structure-of-arrays layout [`LlnfSoa`].

use super::Evaluator;
use crate::error::Result;
use crate::features::{CropTables, Feature, FeatureParams, feature_at_mapped, features_at};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::{Llnf, LlnfSoa};

/// The CPU evaluator. Holds the model; allocation-free per frame once `out` has grown.
#[derive(Debug, Default, Clone)]
pub struct CpuEvaluator {
    model: Llnf,
    soa: LlnfSoa,
    tables: CropTables,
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
        match CropTables::pays(frame, points, params) {
            Some(crop) => {
                self.tables.build(frame, crop, params);
                out.clear();
                out.extend(
                    points
                        .iter()
                        .map(|&p| self.tables.feature(frame, p, params)),
                );
            }
            None => features_at(frame, points, params, out),
        }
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
        if let Some(crop) = CropTables::pays(frame, points, params) {
            // dense grid: each crop pixel converted once (summed-area tables)
            self.tables.build(frame, crop, params);
            let (t, m) = (&self.tables, &self.soa);
            out.extend(points.iter().map(|&p| m.eval(&t.feature(frame, p, params))));
        } else {
            // sparse points: window sums per point, the colour table built once
            let (m, lut) = (&self.soa, params.colour.lut());
            out.extend(
                points
                    .iter()
                    .map(|&p| m.eval(&feature_at_mapped(frame, p, params, lut.as_ref()))),
            );
        }
        Ok(())
    }
}
