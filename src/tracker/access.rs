//! The tracker's read-only views (configuration, points, model, timings, backend): no stage
//! logic here, only what callers may see of the stages.

use super::{InitInfo, Tracker};
use crate::config::TrackerConfig;
use crate::features::FeatureParams;
use crate::geometry::Point;
use crate::model::llnf::Llnf;

impl Tracker {
    /// The feature parameters (the configuration's): what an external evaluator must use
    /// after `prepare`.
    pub fn feature_params(&self) -> &FeatureParams {
        &self.cfg.features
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
