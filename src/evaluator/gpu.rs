//! GPU evaluator (wgpu compute). Not built yet in this step.

use super::Evaluator;
use crate::error::{Error, Result};
use crate::features::{Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::Llnf;

/// Which adapters are acceptable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterChoice {
    Any,
    HardwareOnly,
}

pub struct GpuEvaluator;

impl GpuEvaluator {
    pub fn new(_choice: AdapterChoice) -> Result<Self> {
        Err(Error::Gpu("the GPU backend is not built yet; use --backend cpu".into()))
    }
}

impl Evaluator for GpuEvaluator {
    fn backend_name(&self) -> &'static str {
        "gpu"
    }
    fn adapter(&self) -> Option<String> {
        None
    }
    fn features(&mut self, _: &Frame, _: &[Point], _: &FeatureParams, _: &mut Vec<Feature>) -> Result<()> {
        Err(Error::Gpu("not built yet".into()))
    }
    fn set_model(&mut self, _: &Llnf) -> Result<()> {
        Err(Error::Gpu("not built yet".into()))
    }
    fn evaluate(&mut self, _: &Frame, _: &[Point], _: &FeatureParams, _: &mut Vec<f32>) -> Result<()> {
        Err(Error::Gpu("not built yet".into()))
    }
}
