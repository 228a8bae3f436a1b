//! Running the tracker over sequences, and scoring it.
//!
//! - Sources and runs: [`source`] (frames decoded ahead), [`runner`] (one sequence; many on
//!   CPU threads; the stop request), [`batch`] (the one lockstep GPU batch driver),
//!   [`queue`] (the one work queue of both), [`multi`] (many targets in one video, on
//!   that driver).
//! - Data: [`formats`] (OTB, GOT-10k, BoBoT and VOT folders ([`vot`]), box and track files, targets files),
//!   [`video`] (video files through ffmpeg), [`synth`] (the synthetic set).
//! - Scores and output: [`metrics`], [`report`], [`render`].

pub mod batch;
pub mod formats;
pub mod metrics;
pub mod multi;
pub mod queue;
pub mod render;
pub mod report;
pub mod runner;
pub mod source;
pub mod synth;
pub mod video;
pub mod vot;
