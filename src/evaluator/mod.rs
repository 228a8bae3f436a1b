//! The per-frame hot path behind one small trait: local features (eq. 3) at a list of
//! sample points, and the LLNF output (eq. 7–9) there. The points are just a list: random
//! points, a dense grid over the search region, or the whole frame all go the same way.
//!
//! [`cpu::CpuEvaluator`] is the reference (and the shipped CPU backend); the GPU evaluator
//! runs the same kernels as WGSL compute shaders.

pub mod cpu;
pub mod gpu;

use crate::error::Result;
use crate::features::{Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::Llnf;

/// Which evaluator runs the hot path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// A GPU when one is there, else the CPU (says why on stderr).
    Auto,
    /// The CPU reference evaluator.
    Cpu,
    /// Any wgpu adapter (lavapipe included); an error when none exists.
    Gpu,
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Backend::Auto => "auto",
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        })
    }
}

/// The hot path. One evaluator serves one tracker; `set_model` is called once after the
/// model is learnt (the GPU uploads it once), `evaluate` every frame.
pub trait Evaluator: Send {
    /// `"cpu"` or `"gpu"`.
    fn backend_name(&self) -> &'static str;
    /// The adapter's name, for the GPU.
    fn adapter(&self) -> Option<String>;
    /// eq. 3 at every point, into `out` (cleared first).
    fn features(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<Feature>,
    ) -> Result<()>;
    /// Use this model for the following `evaluate` calls.
    fn set_model(&mut self, model: &Llnf) -> Result<()>;
    /// eq. 3 then eq. 7–9 at every point, into `out` (cleared first).
    fn evaluate(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<f32>,
    ) -> Result<()>;
    /// GPU only: how many buffers, bind groups and pipelines were ever created.
    fn resource_creations(&self) -> Option<usize> {
        None
    }
}

/// Make the evaluator for a backend choice. `Auto` takes a GPU only when a real (discrete
/// or integrated) adapter exists, and says on stderr what it took and why.
pub fn create(backend: Backend, quiet: bool) -> Result<Box<dyn Evaluator>> {
    match backend {
        Backend::Cpu => Ok(Box::new(cpu::CpuEvaluator::default())),
        Backend::Gpu => Ok(Box::new(gpu::GpuEvaluator::new(gpu::AdapterChoice::Any)?)),
        Backend::Auto => match gpu::GpuEvaluator::new(gpu::AdapterChoice::HardwareOnly) {
            Ok(g) => {
                if !quiet {
                    eprintln!(
                        "llnf-track: backend auto: using GPU adapter {}",
                        g.adapter().unwrap_or_default()
                    );
                }
                Ok(Box::new(g))
            }
            Err(e) => {
                if !quiet {
                    eprintln!("llnf-track: backend auto: using the CPU ({e})");
                }
                Ok(Box::new(cpu::CpuEvaluator::default()))
            }
        },
    }
}
