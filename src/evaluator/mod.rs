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

/// Every sample point must lie inside the frame (both evaluators check it the same way: a
/// window wholly outside would be empty, its mean undefined).
pub fn check_points(frame: &Frame, points: &[Point]) -> Result<()> {
    if points
        .iter()
        .all(|p| p[0] < frame.width && p[1] < frame.height)
    {
        return Ok(());
    }
    let p = points
        .iter()
        .find(|p| p[0] >= frame.width || p[1] >= frame.height)
        .expect("one is outside");
    Err(crate::error::Error::Input(format!(
        "sample point ({}, {}) lies outside the {}x{} frame",
        p[0], p[1], frame.width, frame.height
    )))
}

/// Which evaluator runs the hot path.
///
/// Spelled `auto`, `cpu`, `gpu` ([`FromStr`](std::str::FromStr) and [`Display`](std::fmt::Display)
/// agree; the command line offers the same names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// A GPU when one is there, else the CPU (says why in an `info` log record).
    Auto,
    /// The CPU reference evaluator.
    Cpu,
    /// Any wgpu adapter (lavapipe included); an error when none exists.
    Gpu,
}

impl Backend {
    /// Every backend, in the order the command line lists them.
    pub const ALL: [Backend; 3] = [Backend::Auto, Backend::Cpu, Backend::Gpu];

    /// The name `FromStr` reads and `Display` writes.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Auto => "auto",
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
        }
    }
}

impl std::fmt::Display for Backend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Backend {
    type Err = String;
    /// `auto`, `cpu` or `gpu` (exactly, as the command line spells them).
    fn from_str(s: &str) -> std::result::Result<Backend, String> {
        Backend::ALL
            .into_iter()
            .find(|b| b.name() == s)
            .ok_or_else(|| format!("unknown backend {s:?}: expected auto, cpu or gpu"))
    }
}

/// The hot path. One evaluator serves one tracker; `set_model` is called once after the
/// model is learnt (the GPU uploads it once), `evaluate` every frame.
pub trait Evaluator: Send + Sync {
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
/// or integrated) adapter exists, and says what it took and why in an `info` log record
/// (unless `quiet`: the caller has said it already).
pub fn create(backend: Backend, quiet: bool) -> Result<Box<dyn Evaluator>> {
    match backend {
        Backend::Cpu => Ok(Box::new(cpu::CpuEvaluator::default())),
        Backend::Gpu => Ok(Box::new(gpu::GpuEvaluator::new(gpu::AdapterChoice::Any)?)),
        Backend::Auto => {
            // one probe at a time, so parallel runs starting together probe once
            static PROBING: std::sync::Mutex<()> = std::sync::Mutex::new(());
            let _one = PROBING.lock().unwrap_or_else(|e| e.into_inner());
            create_auto_cached(quiet)
        }
    }
}

fn create_auto_cached(quiet: bool) -> Result<Box<dyn Evaluator>> {
    match AUTO_FOUND_NONE.get() {
        // probed before in this process and nothing was there: do not probe again (each
        // probe costs an instance and an adapter enumeration, and the Vulkan loader
        // prints its warnings every time)
        Some(reason) => {
            if !quiet {
                log::info!("backend auto: using the CPU ({reason})");
            }
            Ok(Box::new(cpu::CpuEvaluator::default()))
        }
        None => create_auto(quiet),
    }
}

/// Why the last `Auto` probe found no hardware GPU (set once per process).
static AUTO_FOUND_NONE: std::sync::OnceLock<String> = std::sync::OnceLock::new();

/// Remember that an `Auto` probe (here or elsewhere, e.g. for a GPU batch context) found no
/// hardware GPU, so later `Auto` evaluators take the CPU without probing again.
pub fn remember_no_hardware_gpu(reason: String) {
    let _ = AUTO_FOUND_NONE.set(reason);
}

/// How many `Auto` probes this process made (tests).
static AUTO_PROBES: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

fn create_auto(quiet: bool) -> Result<Box<dyn Evaluator>> {
    AUTO_PROBES.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
    match gpu::GpuEvaluator::new(gpu::AdapterChoice::HardwareOnly) {
        Ok(g) => {
            if !quiet {
                log::info!(
                    "backend auto: using GPU adapter {}",
                    g.adapter().unwrap_or_default()
                );
            }
            Ok(Box::new(g))
        }
        Err(e) => {
            if !quiet {
                log::info!("backend auto: using the CPU ({e})");
            }
            remember_no_hardware_gpu(e.to_string());
            Ok(Box::new(cpu::CpuEvaluator::default()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without a hardware GPU (CI: lavapipe only, or none), `Auto` probes the adapters once
    /// per process: later calls, from any thread, take the CPU at once.
    #[test]
    fn auto_probes_once_when_there_is_no_hardware_gpu() {
        let threads: Vec<_> = (0..3)
            .map(|_| std::thread::spawn(|| create(Backend::Auto, true).unwrap().backend_name()))
            .collect();
        let names: Vec<&str> = threads.into_iter().map(|t| t.join().unwrap()).collect();
        // with a hardware GPU, Auto takes it each time: nothing is cached, nothing to check
        if names.iter().all(|&n| n == "cpu") {
            assert_eq!(create(Backend::Auto, true).unwrap().backend_name(), "cpu");
            assert_eq!(AUTO_PROBES.load(std::sync::atomic::Ordering::SeqCst), 1);
        } else {
            // a hardware GPU: every call takes it (none fell back to the CPU, as a cached
            // "no GPU" would make it), each after its own probe, and nothing is cached
            assert!(names.iter().all(|&n| n == "gpu"), "{names:?}");
            assert!(AUTO_FOUND_NONE.get().is_none());
            assert!(AUTO_PROBES.load(std::sync::atomic::Ordering::SeqCst) >= 3);
            assert_eq!(create(Backend::Auto, true).unwrap().backend_name(), "gpu");
        }
    }

    #[test]
    fn backend_names_round_trip() {
        for b in Backend::ALL {
            assert_eq!(b.to_string().parse::<Backend>(), Ok(b));
        }
        let e = "tpu".parse::<Backend>().unwrap_err();
        assert!(
            e.contains("\"tpu\"") && e.contains("auto, cpu or gpu"),
            "{e}"
        );
        assert!("CPU".parse::<Backend>().is_err());
    }
}
