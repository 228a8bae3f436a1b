//! The configuration slices of the tracker's stages: plain values, one struct per stage of
//! the `llnf-track config` listing. Each field's doc names its `--set` field and nothing
//! more: what it does, its range, unit and origin are written once, in [`super::table`]
//! (`llnf-track config` prints them), and its values in [`super::presets`].

use crate::model::ClustererKind;
use crate::model::fitness::FitnessWeights;
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::SigmaMode;
use crate::model::pso::Pso;
use crate::model::sampling::SamplingMode;

/// How the box of a frame is formed from the LLNF outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Estimator {
    /// `M` random samples in the search region; the box centre is the mean position of the
    /// object samples (`y > threshold`), its size `√12 ·` their standard deviation per axis
    /// (the width of a uniform spread). The simplest reading of the paper.
    Centroid,
    /// A dense grid of about `M` points over the search region; every grid position × every
    /// scale is scored by the mean output inside the box minus the mean in a ring around it,
    /// minus a motion prior and a scale prior; with the correlation filters ([`CfConfig`])
    /// the fused estimator on top of it.
    Search,
}

/// The first frame's samples and their clustering (eq. 4–6; stage `clustering`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClusteringConfig {
    /// `init_samples`.
    pub init_samples: usize,
    /// `sampling_factor`, `sampling_inside`.
    pub sampling: SamplingMode,
    /// `clusters`.
    pub clusters: usize,
    /// `clusterer`.
    pub clusterer: ClustererKind,
    /// `pso_*`.
    pub pso: Pso,
    /// `ga_*`.
    pub ga: Ga,
    /// `kmeans_*`.
    pub kmeans: KMeans,
    /// `fitness_*`, `separation_nonempty`.
    pub fitness: FitnessWeights,
}

/// The LLNF's rules (eq. 7–9; stage `llnf`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LlnfConfig {
    /// `sigma_quantile`.
    pub sigma: SigmaMode,
    /// `sigma_floor`.
    pub sigma_floor: f32,
    /// `threshold`.
    pub threshold: f32,
}

/// The search region and the box estimate (stage `search`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SearchConfig {
    /// `estimator`.
    pub estimator: Estimator,
    /// `frame_samples`.
    pub frame_samples: usize,
    /// `search_scale`.
    pub region_scale: f32,
    /// `search_margin`.
    pub region_margin: f32,
    /// `predict_size`.
    pub predict_size: bool,
    /// `scale_steps`.
    pub scale_steps: usize,
    /// `scale_min`.
    pub scale_min: f32,
    /// `scale_max`.
    pub scale_max: f32,
    /// `scale_prior`.
    pub scale_prior: f32,
    /// `ring_scale`.
    pub ring_scale: f32,
    /// `motion_prior`.
    pub motion_prior: f32,
    /// `motion_sigma`.
    pub motion_sigma: f32,
    /// `lost_inside`.
    pub lost_inside: f32,
}

impl SearchConfig {
    /// The scale factors the search estimator tries, geometric from `scale_min` to
    /// `scale_max`.
    pub fn scales(&self) -> Vec<f32> {
        let n = self.scale_steps.max(1);
        if n == 1 {
            return vec![1.0];
        }
        let (a, b) = (self.scale_min.ln(), self.scale_max.ln());
        (0..n)
            .map(|k| (a + (b - a) * k as f32 / (n - 1) as f32).exp())
            .collect()
    }
}

/// Loss detection (stage `loss`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LossConfig {
    /// `lost_ratio`.
    pub lost_ratio: f32,
    /// `reacquire_ratio`.
    pub reacquire_ratio: f32,
    /// `lost_growth`.
    pub growth: f32,
    /// `min_object_samples`.
    pub min_object_samples: usize,
    /// `restart_on_reacquire`.
    pub restart_on_reacquire: bool,
}

impl LossConfig {
    /// The share of the confidence level a box needs to be taken: higher once lost
    /// (hysteresis).
    pub fn ratio(&self, lost: bool) -> f32 {
        if lost {
            self.reacquire_ratio.max(self.lost_ratio)
        } else {
            self.lost_ratio
        }
    }
}

/// The correlation filters on shape and texture fused with the LLNF contrast, and the
/// scale filter (stage `cf`; search estimator only).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CfConfig {
    /// `cf`.
    pub enabled: bool,
    /// `cf_padding`.
    pub padding: f32,
    /// `cf_cells`.
    pub cells: f32,
    /// `cf_lambda`.
    pub lambda: f32,
    /// `cf_learning_rate`.
    pub learning_rate: f32,
    /// `cf_sigma`.
    pub sigma: f32,
    /// `cf_scale_steps`.
    pub scale_steps: usize,
    /// `cf_scale_samples`.
    pub scale_samples: usize,
    /// `cf_scale_step`.
    pub scale_step: f32,
    /// `cf_scale_learning_rate`.
    pub scale_learning_rate: f32,
    /// `cf_scale_cells`.
    pub scale_cells: f32,
    /// `cf_update_ratio`.
    pub update_ratio: f32,
    /// The confidence against the target's reference response, the bounds on the extent
    /// and the gate on far candidates (stage `confidence`).
    pub confidence: ConfidenceConfig,
    /// The slices of the cues fused with the translation filter.
    pub cues: CueConfigs,
}

/// One slice per cue of the fused estimate beside the translation filter (its file under
/// `src/tracker/fused/cues/`). A slice carries its default beside it, so that a new cue is
/// its file, its slice here, its knobs in the table and one line in the cue list.
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct CueConfigs {
    /// The LLNF's colour contrast.
    pub colour: ColourCueConfig,
}

/// The LLNF colour cue (`src/tracker/fused/cues/colour.rs`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ColourCueConfig {
    /// `cf_merge`.
    pub weight: f32,
    /// `cf_weak_colour`.
    pub weak: f32,
    /// `cf_reacquire_scale_colour_gain`.
    pub size_gain: f32,
    /// `cf_distractor`.
    pub distractor: f32,
    /// `cf_distractor_margin`.
    pub distractor_margin: f32,
}

impl Default for ColourCueConfig {
    fn default() -> Self {
        ColourCueConfig {
            weight: 0.15,
            weak: 0.5,
            size_gain: 0.1,
            distractor: 4.0,
            distractor_margin: 0.3,
        }
    }
}

/// How sure the fused estimator is, and what follows from it (stage `confidence`): the
/// reference response, the loss and its end, the bounds on the size, the gates on peaks read
/// in other windows and at other sizes, and the confidence reported.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ConfidenceConfig {
    /// `cf_ref_frames`.
    pub ref_frames: usize,
    /// `cf_lost`.
    pub lost: f32,
    /// `cf_reacquire`.
    pub reacquire: f32,
    /// `cf_ref_rate`.
    pub ref_rate: f32,
    /// `cf_ref_floor`.
    pub ref_floor: f32,
    /// `cf_scale_max_step`.
    pub scale_max_step: f32,
    /// `cf_scale_min`.
    pub scale_min: f32,
    /// `cf_scale_max`.
    pub scale_max: f32,
    /// `cf_extent_tol`.
    pub extent_tol: f32,
    /// `cf_reacquire_inside`.
    pub reacquire_inside: f32,
    /// `cf_reacquire_scales`.
    pub reacquire_scales: usize,
    /// `cf_reacquire_scale_range`.
    pub reacquire_scale_range: f32,
    /// `cf_reacquire_scale_gain`.
    pub reacquire_scale_gain: f32,
    /// `cf_reacquire_scale_frames`.
    pub reacquire_scale_frames: u32,
    /// `cf_lost_scales`.
    pub lost_scales: usize,
    /// `cf_coast_frames`.
    pub coast_frames: u32,
    /// `cf_follow_lost`.
    pub follow_lost: f32,
    /// `cf_found_near`.
    pub found_near: f32,
    /// `cf_flag_confidence`.
    pub flag_confidence: bool,
    /// `cf_refound_frames`.
    pub refound_frames: f32,
}
