//! Helpers shared by the integration tests: GPU and data gates that print SKIP, or fail
//! when `LLNF_REQUIRE_GPU=1` / `LLNF_REQUIRE_DATA=1` (CI sets both).
#![allow(dead_code)]

use llnf_track::evaluator::gpu::{AdapterChoice, GpuEvaluator};
use std::path::PathBuf;

fn required(var: &str) -> bool {
    std::env::var(var).map(|v| v == "1").unwrap_or(false)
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
