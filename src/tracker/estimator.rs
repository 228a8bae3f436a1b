//! The box estimator stage: where a frame's sample points go (`lay_out`, in `prepare`), and
//! how the box, its confidence and found/lost come from their LLNF outputs (`estimate`, in
//! `finish`). Two kinds (`estimator`): the paper's [`Centroid`], and the [`Search`] over
//! positions × scales, with the correlation filters' fused estimate on top.
//!
//! A new cue of the fused estimate is a file in `src/tracker/fused/cues/` (its module doc
//! says what else it touches); what the rest of the tracker learns of a frame is the
//! [`Estimate`].

use super::centroid::Centroid;
use super::search::Search;
use crate::Rng;
use crate::config::{Estimator, TrackerConfig};
use crate::error::Result;
use crate::evaluator::Evaluator;
use crate::features::FeatureParams;
use crate::frame::Frame;
use crate::geometry::{BBox, Point};

/// What an estimator is given for one frame.
pub(super) struct Observation<'a> {
    pub frame: &'a Frame,
    /// The points `lay_out` gave, and their LLNF outputs (as many).
    pub points: &'a [Point],
    pub ys: &'a [f32],
    /// The predicted box (the search's centre, the motion prior's mean).
    pub pred: BBox,
    /// The last estimate (the size the search scales).
    pub last: BBox,
    /// Whether the target was lost in the frame before.
    pub lost: bool,
    pub width: u32,
    pub height: u32,
}

/// One frame's estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Estimate {
    pub bbox: BBox,
    /// What the found/lost decision read, on the estimator's own scale (the share of object
    /// samples, the LLNF contrast, the filter's peak over its reference).
    pub score: f32,
    /// What the frame reports (see [`crate::tracker::Track::score`]): `score`, except
    /// where the fused estimate reports the weaker of its two cues.
    pub confidence: f32,
    pub found: bool,
    /// Not found, but the box is the estimate's (it follows the evidence, still lost): the
    /// track moves there and the swarm observes it; nothing learns from it. Reported found
    /// when the peak it follows clears `cf_found_near` ([`Estimate::shown`]).
    pub follows: bool,
    /// What the frame reports ([`crate::tracker::Track::found`]): `found`, or a lost frame
    /// whose box reported holds the evidence (`cf_found_near`). The track's state reads
    /// `found` alone.
    pub shown: bool,
}

/// The first frame, for the estimator's own start.
pub(super) struct Start<'a> {
    pub frame: &'a Frame,
    pub bbox: BBox,
    /// The search region around `bbox`.
    pub region: BBox,
    pub eval: &'a mut dyn Evaluator,
    pub params: &'a FeatureParams,
    pub points: &'a mut Vec<Point>,
    pub ys: &'a mut Vec<f32>,
}

/// The estimator of a tracker.
pub(super) enum BoxEstimator {
    Centroid(Centroid),
    Search(Box<Search>),
}

impl BoxEstimator {
    pub(super) fn new(cfg: &TrackerConfig) -> BoxEstimator {
        match cfg.search.estimator {
            Estimator::Centroid => BoxEstimator::Centroid(Centroid::new(cfg)),
            Estimator::Search => BoxEstimator::Search(Box::new(Search::new(cfg))),
        }
    }

    /// Start on the first frame; returns the first frame's confidence at the box (0 where
    /// the estimator has none).
    pub(super) fn init(&mut self, s: Start) -> Result<f32> {
        match self {
            BoxEstimator::Centroid(_) => Ok(0.0),
            BoxEstimator::Search(e) => e.init(s),
        }
    }

    /// This frame's sample points for the search `region` (of a `width × height` frame).
    pub(super) fn lay_out(
        &mut self,
        region: &BBox,
        (width, height): (u32, u32),
        points: &mut Vec<Point>,
        rng: &mut Rng,
    ) {
        self.train_pending();
        match self {
            BoxEstimator::Centroid(e) => e.lay_out(region, (width, height), points, rng),
            BoxEstimator::Search(e) => e.lay_out(region, points),
        }
    }

    /// Training the last `estimate` left for later (the fused estimator's filters: what
    /// remains needs no frame); `lay_out` and `estimate` do it first when it is pending.
    pub(super) fn train_pending(&mut self) {
        if let BoxEstimator::Search(e) = self {
            e.train_pending();
        }
    }

    /// The confidence the estimator reports for the box given to `init`, where it has its
    /// own scale for it (the fused estimate's, [`Search::first_confidence`]).
    pub(super) fn first_confidence(&self) -> Option<f32> {
        match self {
            BoxEstimator::Centroid(_) => None,
            BoxEstimator::Search(e) => e.first_confidence(),
        }
    }

    pub(super) fn estimate(&mut self, o: &Observation) -> Estimate {
        match self {
            BoxEstimator::Centroid(e) => e.estimate(o),
            BoxEstimator::Search(e) => e.estimate(o),
        }
    }
}
