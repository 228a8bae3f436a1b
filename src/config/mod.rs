//! `TrackerConfig`: every knob of the method, its unit, range and the paper's value, with
//! the two presets and `validate()`.
//!
//! - [`Preset::Paper`] follows the paper as written; the open choices are filled in the
//!   simplest way (see each field): whole-frame sampling, PSO without inertia, Σ from the
//!   maximum deviation, plain hue mean, `y > 0.5`, `M = 1000` random samples in twice the
//!   predicted box, the box from the centroid and spread of the object samples, and the
//!   predictor swarm of eq. 10–11 as written.
//! - [`Preset::Default`] is built from the same parts with the changes that measured to
//!   pay (docs/method.md §7 and the README's ablation): balanced context sampling, k-means,
//!   32 rules, Σ from the 90 % quantile, the plain hue mean, a dense LLNF map over the search
//!   region, the box chosen by a search over positions and scales scored by inside-vs-ring
//!   contrast, loss detection with re-detection, a whole-frame re-check while a re-acquired
//!   track is on probation, a per-frame colour correction back to the first frame's light,
//!   and a predictor swarm that explores (mutation) and restarts at a re-detected box.

use crate::colour::ColourNorm;
use crate::error::{Error, Result};
use crate::features::{FeatureParams, HueMode};
use crate::model::ClustererKind;
use crate::model::fitness::FitnessWeights;
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::SigmaMode;
use crate::model::pso::Pso;
use crate::model::sampling::SamplingMode;
use crate::predictor::PredictorConfig;
use crate::tracker::CfConfig;

pub mod fields;

/// A named set of defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The paper's method as written.
    Paper,
    /// The product's default: the same parts, tuned by measurement.
    Default,
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Preset::Paper => "paper",
            Preset::Default => "default",
        })
    }
}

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
    /// times `scale^area_gamma`, minus a motion prior and a scale prior.
    Search,
}

/// Every parameter of the tracker. `Default` is [`Preset::Default`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrackerConfig {
    /// Which preset these values came from (informational).
    pub preset: Preset,
    /// Seed of the one RNG behind every random draw. Same seed, same boxes.
    pub seed: u64,
    /// eq. 3: neighbourhood half-width `d` (pixels, 0..=15; paper: unspecified, we use 2)
    /// and hue averaging (paper: plain mean).
    pub features: FeatureParams,
    /// eq. 4: number of initial samples `N` (16..=200 000; paper: 5000).
    pub init_samples: usize,
    /// eq. 4: where the initial samples are drawn (paper: whole frame).
    pub sampling: SamplingMode,
    /// Number of clusters / LLNF rules `R` (2..=64; paper: 10).
    pub clusters: usize,
    /// Which clusterer (paper: PSO).
    pub clusterer: ClustererKind,
    /// eq. 5 parameters (paper: 30 particles, 20 iterations, no inertia).
    pub pso: Pso,
    /// GA parameters (paper: not used in its results).
    pub ga: Ga,
    /// k-means parameters.
    pub kmeans: KMeans,
    /// eq. 6 weights (count-normalised by default).
    pub fitness: FitnessWeights,
    /// How Σ_r is set from the cluster spread (paper: the maximum deviation).
    pub sigma: SigmaMode,
    /// Smallest standard deviation of a rule along any dimension (feature units, > 0).
    pub sigma_floor: f32,
    /// Weight of each feature dimension (r, g, b, h, s, v) in the rules' distance: Σ⁻¹ is
    /// multiplied by it (0 ignores a dimension; paper: all 1).
    pub feature_weights: [f32; 6],
    /// Decision threshold on `y` for "object" (0..1; paper: 0.5).
    pub threshold: f32,
    /// Sample points per frame `M` (16..=1 000 000; paper: 1000). For the search estimator,
    /// the size of the dense grid.
    pub frame_samples: usize,
    /// The search region takes the swarm's predicted size (eq. 10 as written), or the last
    /// estimate's (a velocity on the size amplifies noise).
    pub predict_size: bool,
    /// Centroid estimator: the size is kept within `1/c ..= c` of the last one (0 = no clamp,
    /// the paper; else ≥ 1).
    pub centroid_size_clamp: f32,
    /// Search region: the predicted box scaled by this factor (≥ 1; paper: unspecified, 2).
    pub search_scale: f32,
    /// Extra margin of the search region, pixels (≥ 0), for fast motion.
    pub search_margin: f32,
    /// Growth of the search region per lost frame (≥ 1), until it covers the frame.
    pub lost_growth: f32,
    /// How the box is formed.
    pub estimator: Estimator,
    /// Search estimator: scales tried per frame (odd, 1..=31), geometric from
    /// `scale_min` to `scale_max`.
    pub scale_steps: usize,
    /// Smallest scale change per frame (0 < scale_min ≤ 1).
    pub scale_min: f32,
    /// Largest scale change per frame (≥ 1).
    pub scale_max: f32,
    /// Search estimator: weight of the log-scale prior `λ_s · (ln s)²` (≥ 0).
    pub scale_prior: f32,
    /// Search estimator: score multiplier `s^area_gamma` against shrinking onto the most
    /// confident part (0..=2).
    pub area_gamma: f32,
    /// Search estimator: the ring is the box scaled by this (> 1).
    pub ring_scale: f32,
    /// Search estimator: weight of the motion prior `λ_m · d² / (2 σ²)` (≥ 0), with
    /// `σ = motion_sigma · √(w·h)` (pixels).
    pub motion_prior: f32,
    /// Search estimator: width of the motion prior relative to the box size (> 0).
    pub motion_sigma: f32,
    /// Lost when the confidence falls below this share of the first frame's (0..1).
    pub lost_ratio: f32,
    /// While lost, found again only above this share of the first frame's confidence (0..1).
    pub reacquire_ratio: f32,
    /// Cautious model refresh: at most every this many frames (0 = never; paper: never).
    pub refresh_interval: usize,
    /// Refresh: share of the sample pool replaced by samples of the current frame (0..1).
    pub refresh_share: f32,
    /// Refresh only on frames whose confidence is at least this share of the first frame's.
    pub refresh_min_ratio: f32,
    /// Centroid estimator: lost with fewer object samples than this (≥ 1).
    pub min_object_samples: usize,
    /// eq. 10–11 swarm.
    pub predictor: PredictorConfig,
    /// Per-frame colour correction back to the first frame's light (crate::colour;
    /// paper: none).
    pub colour_norm: ColourNorm,
    /// Dead band of the colour correction: changes of a channel's mean up to this many
    /// levels (0..=255), and of its spread up to `colour_band_gain` (relative, 0..=1), are
    /// taken for a change of scene content, not of light, and left alone; only the excess
    /// is corrected.
    pub colour_band_mean: f32,
    /// See `colour_band_mean`.
    pub colour_band_gain: f32,
    /// Re-check: a track found again after a loss is on probation until its confidence
    /// reaches this share of the first frame's (0..=1; 0 ends probation at once).
    pub recheck_ratio: f32,
    /// Re-check: every this many frames of probation, the next frame is also searched over
    /// the whole frame (0 = never re-check).
    pub recheck_interval: usize,
    /// Re-check: a box elsewhere replaces the local one when its confidence is this many
    /// times higher (≥ 1) and at least `recheck_accept` of the first frame's.
    pub recheck_margin: f32,
    /// See `recheck_margin` (0..=2).
    pub recheck_accept: f32,
    /// Restart the predictor swarm's motion at a box found again after a loss (else the
    /// jump from the last box is learnt as a velocity).
    pub restart_on_reacquire: bool,
    /// The correlation filters on shape and texture fused with the LLNF contrast, and the
    /// scale filter (search estimator only; paper: none).
    pub cf: CfConfig,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig::preset(Preset::Default)
    }
}

impl TrackerConfig {
    /// The values of a preset.
    pub fn preset(p: Preset) -> Self {
        let paper = TrackerConfig {
            preset: Preset::Paper,
            seed: 0,
            features: FeatureParams {
                radius: 2,
                hue: HueMode::Plain,
                ..FeatureParams::default()
            },
            init_samples: 5000,
            sampling: SamplingMode::WholeFrame,
            clusters: 10,
            clusterer: ClustererKind::Pso,
            pso: Pso {
                v_max: 0.0,
                ..Pso::default()
            },
            ga: Ga::default(),
            kmeans: KMeans::default(),
            fitness: FitnessWeights::default(),
            sigma: SigmaMode::Max,
            sigma_floor: 0.01,
            feature_weights: [1.0; 6],
            threshold: 0.5,
            frame_samples: 1000,
            search_scale: 2.0,
            search_margin: 0.0,
            lost_growth: 1.5,
            predict_size: true,
            centroid_size_clamp: 0.0,
            estimator: Estimator::Centroid,
            scale_steps: 1,
            scale_min: 1.0,
            scale_max: 1.0,
            scale_prior: 0.0,
            area_gamma: 0.0,
            ring_scale: 1.5,
            motion_prior: 0.0,
            motion_sigma: 1.0,
            lost_ratio: 0.0,
            reacquire_ratio: 0.0,
            refresh_interval: 0,
            refresh_share: 0.2,
            refresh_min_ratio: 0.8,
            min_object_samples: 5,
            predictor: PredictorConfig {
                max_scale_step: 0.0,
                ..PredictorConfig::default()
            },
            colour_norm: ColourNorm::Off,
            colour_band_mean: 0.0,
            colour_band_gain: 0.0,
            recheck_ratio: 0.0,
            recheck_interval: 0,
            recheck_margin: 1.3,
            recheck_accept: 0.9,
            restart_on_reacquire: false,
            cf: CfConfig {
                enabled: false,
                ..CfConfig::default()
            },
        };
        match p {
            Preset::Paper => paper,
            Preset::Default => TrackerConfig {
                preset: Preset::Default,
                features: FeatureParams {
                    radius: 2,
                    hue: HueMode::Plain,
                    ..FeatureParams::default()
                },
                sampling: SamplingMode::Balanced {
                    factor: 5.0,
                    inside: 0.5,
                },
                clusters: 32,
                clusterer: ClustererKind::Kmeans,
                fitness: FitnessWeights {
                    separation_nonempty: true,
                    ..FitnessWeights::default()
                },
                sigma: SigmaMode::Quantile(0.9),
                sigma_floor: 0.02,
                threshold: 0.5,
                frame_samples: 3000,
                search_scale: 2.0,
                search_margin: 24.0,
                estimator: Estimator::Search,
                scale_steps: 5,
                scale_min: 0.95,
                scale_max: 1.05,
                scale_prior: 1.0,
                area_gamma: 0.0,
                ring_scale: 1.4,
                motion_prior: 0.1,
                motion_sigma: 1.0,
                lost_ratio: 0.4,
                reacquire_ratio: 0.6,
                refresh_interval: 0,
                colour_norm: ColourNorm::Affine,
                colour_band_mean: 6.0,
                colour_band_gain: 0.05,
                recheck_ratio: 0.8,
                recheck_interval: 5,
                restart_on_reacquire: true,
                cf: CfConfig::default(),
                predictor: PredictorConfig {
                    mutation: 0.05,
                    velocity_gain: 0.7,
                    ..PredictorConfig::default()
                },
                pso: Pso::default(),
                predict_size: false,
                centroid_size_clamp: 2.0,
                ..paper
            },
        }
    }

    /// The scale factors the search estimator tries, geometric from `scale_min` to `scale_max`.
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

    /// Set one field by its `--set` name (see [`fields::FIELDS`]), for ablations without a
    /// rebuild. Integers are parsed as integers and every value is checked against the
    /// field's range; the error reads like `--set radius=-1: must be an integer in 0..=15`.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        fields::set(self, name, value).map_err(Error::Config)
    }

    /// Check every field against its description, and the checks that tie fields
    /// together; the error names the field as `--set` does.
    pub fn validate(&self) -> Result<()> {
        fields::validate(self).map_err(Error::Config)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate_and_bad_fields_are_named() {
        TrackerConfig::preset(Preset::Paper).validate().unwrap();
        TrackerConfig::default().validate().unwrap();
        let bad = TrackerConfig {
            threshold: f32::NAN,
            ..Default::default()
        };
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("threshold")
        );
        let bad = TrackerConfig {
            clusters: 1,
            ..Default::default()
        };
        assert!(bad.validate().unwrap_err().to_string().contains("clusters"));
        let c = TrackerConfig {
            scale_steps: 7,
            scale_min: 0.85,
            scale_max: 1.18,
            ..Default::default()
        };
        let s = c.scales();
        assert_eq!(s.len(), 7);
        assert!(
            (s[0] - 0.85).abs() < 1e-5 && (s[6] - 1.18).abs() < 1e-5 && (s[3] - 1.0).abs() < 0.01
        );
    }
}
