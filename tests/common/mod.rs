//! Helpers shared by the integration tests: GPU and data gates that print SKIP, or fail
//! when `LLNF_REQUIRE_GPU=1` / `LLNF_REQUIRE_DATA=1` (CI sets both).
#![allow(dead_code)]

use llnf_track::evaluator::gpu::{AdapterChoice, GpuEvaluator};
use std::path::{Path, PathBuf};

fn required(var: &str) -> bool {
    std::env::var(var).map(|v| v == "1").unwrap_or(false)
}

/// The `llnf-track` binary of this build, with `XDG_RUNTIME_DIR` set (the Vulkan loader's
/// warning would fill the logs).
pub fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_llnf-track"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// A GPU evaluator on any adapter (lavapipe included), or `None` after printing SKIP.
pub fn gpu(test: &str) -> Option<GpuEvaluator> {
    match GpuEvaluator::new(AdapterChoice::Any) {
        Ok(g) => Some(g),
        Err(e) if required("LLNF_REQUIRE_GPU") => panic!("LLNF_REQUIRE_GPU=1 but no GPU: {e}"),
        Err(e) => {
            eprintln!("SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

/// A GPU context on any adapter (for batches, `MultiTracker`), gated as [`gpu`].
pub fn gpu_context(test: &str) -> Option<llnf_track::evaluator::gpu::GpuContext> {
    match llnf_track::evaluator::gpu::GpuContext::new(AdapterChoice::Any) {
        Ok(c) => Some(c),
        Err(e) if required("LLNF_REQUIRE_GPU") => panic!("LLNF_REQUIRE_GPU=1 but no GPU: {e}"),
        Err(e) => {
            eprintln!("SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

/// `../shared/data/otb/Crossing`, or `None` after printing SKIP.
pub fn crossing(test: &str) -> Option<PathBuf> {
    otb("Crossing", test)
}

/// `../shared/data/otb/<name>`, or `None` after printing SKIP.
pub fn otb(name: &str, test: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/otb")
        .join(name);
    if p.join("img").is_dir() {
        Some(p)
    } else if required("LLNF_REQUIRE_DATA") {
        panic!("LLNF_REQUIRE_DATA=1 but {} is missing", p.display());
    } else {
        eprintln!("SKIP {test}: {} not found", p.display());
        None
    }
}

/// A small OTB sequence written from the synthetic generator (`frames` of the smooth scene, seed 1).
pub fn write_seq(dir: &Path, frames: usize) -> PathBuf {
    let s = llnf_track::eval::synth::generate("smooth", 1).unwrap();
    let seq = dir.join("seq");
    std::fs::create_dir_all(seq.join("img")).unwrap();
    let mut gt = String::new();
    for i in 0..frames {
        s.frames[i]
            .save(&seq.join("img").join(format!("{:04}.png", i + 1)))
            .unwrap();
        gt += &llnf_track::eval::formats::format_box(&s.groundtruth[i].unwrap());
        gt += "\n";
    }
    std::fs::write(seq.join("groundtruth_rect.txt"), gt).unwrap();
    seq
}
