//! The configuration slices of the tracker's stages: plain values, one struct per stage of
//! the `llnf-track config` listing. Each field's `--set` name, range, unit and origin are in
//! [`super::fields`] (written once there; the docs below name the field, not its range).

use crate::colour::ColourNorm;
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
    /// times `scale^area_gamma`, minus a motion prior and a scale prior; with the
    /// correlation filters ([`CfConfig`]) the fused estimator on top of it.
    Search,
}

/// The first frame's samples and their clustering (eq. 4–6; stage `clustering`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ClusteringConfig {
    /// eq. 4: number of initial samples `N` (`init_samples`).
    pub init_samples: usize,
    /// eq. 4: where the initial samples are drawn (`sampling_factor`, `sampling_inside`).
    pub sampling: SamplingMode,
    /// Number of clusters / LLNF rules `R` (`clusters`).
    pub clusters: usize,
    /// Which clusterer (`clusterer`).
    pub clusterer: ClustererKind,
    /// eq. 5 parameters (`pso_*`).
    pub pso: Pso,
    /// GA parameters (`ga_*`).
    pub ga: Ga,
    /// k-means parameters (`kmeans_*`).
    pub kmeans: KMeans,
    /// eq. 6 weights (`fitness_*`, `separation_nonempty`).
    pub fitness: FitnessWeights,
}

/// The LLNF's rules (eq. 7–9; stage `llnf`, and the features' weights).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LlnfConfig {
    /// How Σ_r is set from the cluster spread (`sigma_quantile`).
    pub sigma: SigmaMode,
    /// Smallest standard deviation of a rule along any dimension (`sigma_floor`).
    pub sigma_floor: f32,
    /// Weight of each feature dimension (r, g, b, h, s, v) in the rules' distance: Σ⁻¹ is
    /// multiplied by it (`weight_rgb`, `weight_h`, `weight_s`, `weight_v`).
    pub feature_weights: [f32; 6],
    /// Decision threshold on `y` for "object" (`threshold`; the centroid estimator's).
    pub threshold: f32,
}

/// The search region and the box estimate (stage `search`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SearchConfig {
    /// How the box is formed (`estimator`).
    pub estimator: Estimator,
    /// Sample points per frame `M`; the search estimator's grid size (`frame_samples`).
    pub frame_samples: usize,
    /// The search region is the predicted box scaled by this (`search_scale`)…
    pub region_scale: f32,
    /// … plus this margin in pixels on every side (`search_margin`).
    pub region_margin: f32,
    /// The search region takes the swarm's predicted size (eq. 10 as written), or the last
    /// estimate's (`predict_size`).
    pub predict_size: bool,
    /// Centroid estimator: the size is kept within `1/c ..= c` of the last one, 0 = no
    /// clamp (`centroid_size_clamp`).
    pub centroid_size_clamp: f32,
    /// Search estimator: scales tried per frame, geometric from `scale_min` to `scale_max`
    /// (`scale_steps`).
    pub scale_steps: usize,
    /// Smallest scale change per frame (`scale_min`).
    pub scale_min: f32,
    /// Largest scale change per frame (`scale_max`).
    pub scale_max: f32,
    /// Weight `λ_s` of the log-scale prior `λ_s · (ln s)²` (`scale_prior`).
    pub scale_prior: f32,
    /// Score multiplier `s^area_gamma` against shrinking onto the most confident part
    /// (`area_gamma`).
    pub area_gamma: f32,
    /// The ring is the box scaled by this (`ring_scale`).
    pub ring_scale: f32,
    /// Weight `λ_m` of the motion prior `λ_m · d² / (2 σ²)` (`motion_prior`), with
    /// `σ = motion_sigma · √(w·h)` (pixels).
    pub motion_prior: f32,
    /// Width of the motion prior relative to the box size (`motion_sigma`).
    pub motion_sigma: f32,
    /// While lost, only boxes with at least this share of their width and of their height
    /// on the grid are scored (`lost_inside`; up to ½: all): a box cut by the frame's border has
    /// a clipped box and ring, whose contrast flatters it.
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
    /// Lost when the confidence falls below this share of its level (`lost_ratio`).
    pub lost_ratio: f32,
    /// While lost, found again only above this share (`reacquire_ratio`).
    pub reacquire_ratio: f32,
    /// Growth of the search region per lost frame, until it covers the frame
    /// (`lost_growth`).
    pub growth: f32,
    /// Centroid estimator: lost with fewer object samples than this (`min_object_samples`).
    pub min_object_samples: usize,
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

/// The whole-frame re-check of a re-acquired track (stage `recheck`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RecheckConfig {
    /// A track found again after a loss is on probation until its confidence reaches this
    /// share of the level (`recheck_ratio`; 0 ends probation at once).
    pub ratio: f32,
    /// Every this many frames of probation the next frame is also searched over the whole
    /// frame (`recheck_interval`; 0 = never).
    pub interval: usize,
    /// A box elsewhere replaces the local one when its confidence is this many times
    /// higher (`recheck_margin`)…
    pub margin: f32,
    /// … and at least this share of the first frame's (`recheck_accept`).
    pub accept: f32,
    /// Restart the predictor swarm's motion at a box found again after a loss (else the
    /// jump from the last box is learnt as a velocity; `restart_on_reacquire`).
    pub restart_on_reacquire: bool,
}

/// The cautious model refresh (stage `refresh`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RefreshConfig {
    /// At most every this many frames (`refresh_interval`; 0 = never).
    pub interval: usize,
    /// Share of the sample pool replaced by samples of the current frame
    /// (`refresh_share`).
    pub share: f32,
    /// Only on frames whose confidence is at least this share of the level
    /// (`refresh_min_ratio`).
    pub min_ratio: f32,
}

/// The per-frame colour correction back to the first frame's light (stage `colour`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ColourConfig {
    /// Which correction (`colour_norm`).
    pub norm: ColourNorm,
    /// Dead band: changes of a channel's mean up to this many levels (`colour_band_mean`),
    /// and of its spread up to `band_gain` (relative, `colour_band_gain`), are taken for a
    /// change of scene content, not of light, and left alone; only the excess is corrected.
    pub band_mean: f32,
    /// See `band_mean`.
    pub band_gain: f32,
}

/// The correlation filters on shape and texture fused with the LLNF contrast, and the
/// scale filter (stage `cf`; search estimator only).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CfConfig {
    /// Use the filters (`cf`; paper: no, the LLNF alone).
    pub enabled: bool,
    /// Window = target + `padding ×` its mean side, per axis (`cf_padding`).
    pub padding: f32,
    /// About `cells²` cells in the window (`cf_cells`).
    pub cells: f32,
    /// Regularisation λ (`cf_lambda`).
    pub lambda: f32,
    /// Learning rate of the translation filter (`cf_learning_rate`).
    pub learning_rate: f32,
    /// Label width: `sigma ×` the target's size in cells, geometric mean (`cf_sigma`).
    pub sigma: f32,
    /// Weight of the LLNF contrast in the fused score; 0: the filter alone (`cf_merge`).
    pub merge: f32,
    /// Scales of the scale filter, odd; 1 = no scale filter (`cf_scale_steps`).
    pub scale_steps: usize,
    /// Patches the scale filter observes (odd), its response interpolated to
    /// `scale_steps`; 0 or at least `scale_steps` = one per scale (`cf_scale_samples`).
    pub scale_samples: usize,
    /// Ratio between neighbouring scales (`cf_scale_step`).
    pub scale_step: f32,
    /// Learning rate of the scale filter (`cf_scale_learning_rate`).
    pub scale_learning_rate: f32,
    /// About this many cells in a scale sample (`cf_scale_cells`).
    pub scale_cells: f32,
    /// The filters learn only at confidence ≥ this share of the reference
    /// (`cf_update_ratio`).
    pub update_ratio: f32,
    /// The confidence against the target's reference response, the bounds on the extent
    /// and the gate on far candidates (stage `confidence`).
    pub confidence: ConfidenceConfig,
}

/// How sure the fused estimator is (stage `confidence`): the translation filter's response
/// at the fused peak against a reference — its mean over the first `ref_frames` frames,
/// then following confident frames at `ref_rate`, never below `ref_floor` of its first
/// value — not the fused peak against its own running level (which follows a slow decline
/// all the way down). The target is lost below `lost` of the reference and found
/// again at `reacquire`; the filters learn at `update_ratio` of it (`cf_update_ratio`);
/// the scale changes only then, by at most `scale_max_step` steps a frame, within
/// `scale_min`…`scale_max` of the first box; a window away from the prediction replaces
/// the window at the prediction only when that one is below `lost` and the far peak is at
/// least `reacquire` with a positive LLNF contrast.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ConfidenceConfig {
    /// Frames after the first that set the reference (`cf_ref_frames`).
    pub ref_frames: usize,
    /// Lost below this share of the reference (`cf_lost`).
    pub lost: f32,
    /// Found again, once lost, at this share (`cf_reacquire`).
    pub reacquire: f32,
    /// Rate at which the reference follows confident frames (`cf_ref_rate`).
    pub ref_rate: f32,
    /// The reference never falls below this share of its first value (`cf_ref_floor`).
    pub ref_floor: f32,
    /// Largest scale change a frame, in scale-filter steps (`cf_scale_max_step`).
    pub scale_max_step: f32,
    /// Smallest and largest size, as a factor of the first box (`cf_scale_min`,
    /// `cf_scale_max`).
    pub scale_min: f32,
    pub scale_max: f32,
    /// The extent check: a step of the scale filter is taken only when the LLNF's
    /// inside-vs-ring contrast of the box at the new size is no more than this below the
    /// contrast at the current size (the contrast is relative to the first frame's), so
    /// that the box does not grow over background or shrink inside the object; negative =
    /// no check (`cf_extent_tol`).
    pub extent_tol: f32,
    /// A peak replaces the near one, or ends a loss (near or far window), only when at
    /// least this share of its box lies inside the frame: a filter peak or a contrast read
    /// on a box mostly outside is computed from replicated border pixels (0: no check;
    /// `cf_reacquire_inside`).
    pub reacquire_inside: f32,
    /// The near window's peak is also weak (so a far candidate is looked at) when the
    /// LLNF's cue there, its contrast over the first frame's, is below this: either cue
    /// in doubt puts the peak in doubt (−1: the filter's cue alone; `cf_weak_colour`).
    pub weak_colour: f32,
    /// When a loss ends, the size is searched again: on each of the first
    /// `reacquire_scale_frames` found frames, the fused peak at the found centre is read at
    /// `reacquire_scales` sizes either side of the current one, spaced evenly in log scale
    /// up to `reacquire_scale_range ×` bigger and smaller. Another size is taken where its
    /// fused peak is the highest and both cues agree: the filter's peak at least
    /// `1 + reacquire_scale_gain` times the current size's, the LLNF's contrast at least
    /// `reacquire_scale_colour_gain` (of the first frame's) above it. While lost the size
    /// was not followed, and a target that shrank or grew meanwhile is beyond the reach of
    /// the scale filter's pyramid; a target coming back into view is first seen in part, so
    /// the search goes on for a few frames (0 sizes: no search; `cf_reacquire_scales`,
    /// `cf_reacquire_scale_range`, `cf_reacquire_scale_gain`,
    /// `cf_reacquire_scale_colour_gain`, `cf_reacquire_scale_frames`).
    pub reacquire_scales: usize,
    pub reacquire_scale_range: f32,
    pub reacquire_scale_gain: f32,
    pub reacquire_scale_colour_gain: f32,
    pub reacquire_scale_frames: u32,
    /// While lost, the loss can also end at another size: on a lost frame whose peaks at
    /// the current size do not end it, the size search above runs at the LLNF's best box
    /// over `lost_scales` sizes either side (the range of `reacquire_scale_range`, the same
    /// two margins over the current size), and its winner must also pass what ends any
    /// loss (the filter's peak at `reacquire`, the LLNF's at `weak_colour`); it ends the
    /// loss at its size (0: none; `cf_lost_scales`).
    pub lost_scales: usize,
    /// While lost, the fused peak is also read in a window where the track's smoothed
    /// motion would have taken the target, for this many frames after the last found one
    /// (a target walking on behind an occluder), held to what ends a loss (the filter's
    /// peak at `reacquire` of the reference, some LLNF contrast, the box in the frame); 0:
    /// none (`cf_coast_frames`).
    pub coast_frames: u32,
    /// A lost frame whose peak has the filter's response at least this share of the
    /// reference (and some LLNF contrast, the box in the frame) moves the box there and the
    /// swarm with it, still flagged lost and learning nothing: a target that turned or
    /// deformed is followed while the flag says it is not confirmed; below it the box is
    /// held, as where an occluder hides the target (≥ `reacquire`: never;
    /// `cf_follow_lost`).
    pub follow_lost: f32,
    /// The reported confidence says what the found flag says: the weaker cue `x` mapped
    /// from `[−1, 1.5]` onto `q ∈ [0, 1]`, reported as `½ + ½·q` on a found frame and `½·q`
    /// on a lost one, so a found frame always reports at least ½ and a lost one less; off,
    /// `x` itself (`cf_flag_confidence`). Only the number reported changes.
    pub flag_confidence: bool,
    /// With the flag: a track found again after a loss is not yet confirmed, so on the
    /// `k`-th found frame after a lost one `q` is weighted by `1 − e^(−(k+1)/τ)` (τ this many
    /// frames; 0 = no weight; `cf_refound_frames`). Only the number reported changes.
    pub refound_frames: f32,
}
