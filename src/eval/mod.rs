//! Evaluation: metrics, dataset formats, the synthetic sequence generator.

pub mod batch;
pub mod formats;
pub mod metrics;
pub mod render;
pub mod report;
pub mod runner;
pub mod synth;
pub mod video;
