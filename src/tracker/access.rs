//! The tracker's read-only views (configuration, points, model, timings, backend) and the
//! colour-statistics hint: no stage logic here, only what callers may see of the stages.

use super::{InitInfo, Tracker};
use crate::config::TrackerConfig;
use crate::features::FeatureParams;
use crate::geometry::Point;
use crate::model::llnf::Llnf;

impl Tracker {
    /// The colour statistics of the frame the next `update`/`prepare` gets, computed by the
    /// caller ([`ColourStats::of`](crate::colour::ColourStats::of) on that frame, e.g. on the
    /// thread that decoded it): saves the tracker reading the frame for them. Used once.
    pub fn hint_colour_stats(&mut self, stats: crate::colour::ColourStats) {
        self.colour.hint(stats);
    }

    /// The feature parameters for the current frame (the configuration's, with the
    /// frame's colour correction): what an external evaluator must use after `prepare`.
    pub fn feature_params(&self) -> &FeatureParams {
        self.colour.params()
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    /// The sample points of the last `prepare` (or `update`).
    pub fn points(&self) -> &[Point] {
        &self.samples.points
    }

    /// The learnt model (after `init`).
    pub fn model(&self) -> &Llnf {
        self.learner.model()
    }

    /// The confidence reported for the first frame, the box given to `init`: the
    /// estimator's, where its reported confidence has a value for it (1 with the found flag
    /// in it, `cf_flag_confidence`: the box given is the target), else the first frame's
    /// LLNF contrast.
    pub fn first_score(&self) -> f32 {
        self.estimator
            .first_confidence()
            .unwrap_or(self.stats.0.init_score)
    }

    /// What `init` learnt and how long it took.
    pub fn init_info(&self) -> &InitInfo {
        &self.stats.0
    }

    /// Seconds `update` has spent in the evaluator (features + LLNF outputs) so far.
    pub fn evaluate_secs(&self) -> f64 {
        self.stats.1
    }

    /// `"cpu"` or `"gpu"`.
    pub fn backend_name(&self) -> &'static str {
        self.eval.backend_name()
    }

    /// GPU only: buffers, bind groups and pipelines created so far.
    pub fn resource_creations(&self) -> Option<usize> {
        self.eval.resource_creations()
    }

    /// The GPU adapter's name, if any.
    pub fn adapter(&self) -> Option<String> {
        self.eval.adapter()
    }
}
