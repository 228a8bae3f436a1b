//! Evaluation: metrics, dataset formats (OTB, GOT-10k, BoBoT, VOT), the synthetic sequence generator.

pub mod batch;
pub mod formats;
pub mod metrics;
pub mod render;
pub mod report;
pub mod runner;
pub mod synth;
pub mod video;
pub mod vot;
