//! # llnf-track
//!
//! A single-object video tracker after Saadian, "Object tracking in videos by evolutionary
//! clustering and locally linear neuro-fuzzy models": local colour features (eq. 3) of
//! labelled samples on the first frame are clustered by PSO / GA / k-means (eq. 5–6), the
//! clusters become the rules of an LLNF model (eq. 7–9), and every frame the model is
//! evaluated over thousands of points around the box predicted by a swarm of linear
//! predictors (eq. 10–11).
//!
//! Pipeline: frame → [`features`] → [`model::llnf`] (through an [`evaluator::Evaluator`],
//! CPU or GPU) → box estimate ([`tracker`]) → [`predictor`].
//!
//! ```no_run
//! use llnf_track::{BBox, Frame, Tracker, TrackerConfig};
//! # fn main() -> llnf_track::Result<()> {
//! let first = Frame::load("seq/img/0001.jpg".as_ref())?;
//! let mut tracker = Tracker::new(TrackerConfig::default())?;
//! tracker.init(&first, BBox::new(204.0, 150.0, 17.0, 50.0))?;
//! let next = Frame::load("seq/img/0002.jpg".as_ref())?;
//! let track = tracker.update(&next)?;
//! println!("{} found={} score={}", track.bbox, track.found, track.score);
//! # Ok(()) }
//! ```

pub mod cf;
pub mod config;
pub mod error;
pub mod eval;
pub mod evaluator;
pub mod features;
pub mod frame;
pub mod geometry;
pub mod model;
pub mod predictor;
pub mod rng;
pub mod simd;
pub mod tracker;
pub mod trax;

/// [`eval::multi`], also at the path `llnf_track::multi`.
pub use eval::multi;

pub use config::{Estimator, Preset, TrackerConfig};
pub use error::{Error, Result};
pub use evaluator::Backend;
pub use frame::Frame;
pub use geometry::BBox;
pub use multi::MultiTracker;
pub use rng::Rng;
pub use tracker::{Track, Tracker};
