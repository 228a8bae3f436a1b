//! `TrackerConfig`: every knob of the method, its unit, range and the paper's value, with
//! the two presets and `validate()`.
//!
//! - [`Preset::Paper`] follows the paper as written; the open choices are filled in the
//!   simplest way (see each field): whole-frame sampling, PSO without inertia, Σ from the
//!   maximum deviation, plain hue mean, `y > 0.5`, `M = 1000` random samples in twice the
//!   predicted box, the box from the centroid and spread of the object samples, and the
//!   predictor swarm of eq. 10–11 as written.
//! - [`Preset::Default`] is built from the same parts with the changes that measured to
//!   pay (DESIGN.md §1b and the README's ablation): balanced context sampling, k-means,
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
use crate::model::llnf::{Consequents, SigmaMode};
use crate::model::pso::Pso;
use crate::model::sampling::SamplingMode;
use crate::predictor::PredictorConfig;
use crate::tracker::CfConfig;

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
    /// eq. 7 consequents (paper: constant `a_0r`).
    pub consequents: Consequents,
    /// Weight of each feature dimension (r, g, b, h, s, v) in the rules' distance: Σ⁻¹ is
    /// multiplied by it (0 ignores a dimension; paper: all 1).
    pub feature_weights: [f32; 6],
    /// Decision threshold on `y` for "object" (0..1; paper: 0.5).
    pub threshold: f32,
    /// Sample points per frame `M` (16..=1 000 000; paper: 1000). For the search estimator,
    /// the size of the dense grid.
    pub frame_samples: usize,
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
    /// Search estimator: scale width and height separately (every pair of the scales), so
    /// the aspect ratio can follow the target.
    pub anisotropic: bool,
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
            pso: Pso::default(),
            ga: Ga::default(),
            kmeans: KMeans::default(),
            fitness: FitnessWeights::default(),
            sigma: SigmaMode::Max,
            sigma_floor: 0.01,
            consequents: Consequents::Constant,
            feature_weights: [1.0; 6],
            threshold: 0.5,
            frame_samples: 1000,
            search_scale: 2.0,
            search_margin: 0.0,
            lost_growth: 1.5,
            estimator: Estimator::Centroid,
            scale_steps: 1,
            scale_min: 1.0,
            scale_max: 1.0,
            scale_prior: 0.0,
            anisotropic: false,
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
            predictor: PredictorConfig::default(),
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

    /// Set one numeric field by name (`--set name=value` on the command line), for
    /// ablations without a rebuild. The error names the field.
    pub fn set(&mut self, name: &str, value: &str) -> Result<()> {
        if name == "colour_norm" {
            self.colour_norm = match value.trim() {
                "off" | "0" => ColourNorm::Off,
                "gain" | "1" => ColourNorm::Gain,
                "affine" | "2" => ColourNorm::Affine,
                _ => {
                    return Err(Error::Config(format!(
                        "--set colour_norm={value}: expected off, gain or affine"
                    )));
                }
            };
            return Ok(());
        }
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| Error::Config(format!("--set {name}={value}: not a number")))?;
        let f = v as f32;
        let u = v as usize;
        match name {
            "seed" => self.seed = v as u64,
            "radius" => self.features.radius = v as u32,
            "init_samples" => self.init_samples = u,
            "clusters" => self.clusters = u,
            "sigma_floor" => self.sigma_floor = f,
            "sigma_quantile" => {
                self.sigma = if f >= 1.0 {
                    SigmaMode::Max
                } else {
                    SigmaMode::Quantile(f)
                }
            }
            "threshold" => self.threshold = f,
            "frame_samples" => self.frame_samples = u,
            "search_scale" => self.search_scale = f,
            "search_margin" => self.search_margin = f,
            "lost_growth" => self.lost_growth = f,
            "scale_steps" => self.scale_steps = u,
            "scale_min" => self.scale_min = f,
            "scale_max" => self.scale_max = f,
            "scale_prior" => self.scale_prior = f,
            "anisotropic" => self.anisotropic = f > 0.0,
            "area_gamma" => self.area_gamma = f,
            "ring_scale" => self.ring_scale = f,
            "motion_prior" => self.motion_prior = f,
            "motion_sigma" => self.motion_sigma = f,
            "lost_ratio" => self.lost_ratio = f,
            "reacquire_ratio" => self.reacquire_ratio = f,
            "refresh_interval" => self.refresh_interval = u,
            "colour_band_mean" => self.colour_band_mean = f,
            "colour_band_gain" => self.colour_band_gain = f,
            "recheck_ratio" => self.recheck_ratio = f,
            "recheck_interval" => self.recheck_interval = u,
            "recheck_margin" => self.recheck_margin = f,
            "recheck_accept" => self.recheck_accept = f,
            "restart_on_reacquire" => self.restart_on_reacquire = f > 0.0,
            "refresh_share" => self.refresh_share = f,
            "refresh_min_ratio" => self.refresh_min_ratio = f,
            "predictor_coast" => self.predictor.coast = f,
            "min_object_samples" => self.min_object_samples = u,
            "pso_inertia" => self.pso.inertia = if f > 0.0 { Some(f) } else { None },
            "pso_particles" => self.pso.particles = u,
            "pso_iterations" => self.pso.iterations = u,
            "predictor_mutation" => self.predictor.mutation = f,
            "predictor_velocity_gain" => self.predictor.velocity_gain = f,
            "predictor_count" => self.predictor.count = u,
            "cf" => self.cf.enabled = f > 0.0,
            "cf_padding" => self.cf.padding = f,
            "cf_cells" => self.cf.cells = f,
            "cf_lambda" => self.cf.lambda = f,
            "cf_learning_rate" => self.cf.learning_rate = f,
            "cf_sigma" => self.cf.sigma = f,
            "cf_merge" => self.cf.merge = f,
            "cf_scale_steps" => self.cf.scale_steps = u,
            "cf_scale_step" => self.cf.scale_step = f,
            "cf_scale_learning_rate" => self.cf.scale_learning_rate = f,
            "cf_scale_cells" => self.cf.scale_cells = f,
            "cf_update_ratio" => self.cf.update_ratio = f,
            "cf_level_rate" => self.cf.level_rate = f,
            "sampling_factor" | "sampling_inside" => {
                let (mut fac, mut ins) = match self.sampling {
                    SamplingMode::WholeFrame => (1.0, 0.0),
                    SamplingMode::Context { factor } => (factor, 0.0),
                    SamplingMode::Balanced { factor, inside } => (factor, inside),
                };
                if name == "sampling_factor" {
                    fac = f
                } else {
                    ins = f
                }
                self.sampling = if ins > 0.0 {
                    SamplingMode::Balanced {
                        factor: fac,
                        inside: ins,
                    }
                } else if fac > 1.0 {
                    SamplingMode::Context { factor: fac }
                } else {
                    SamplingMode::WholeFrame
                };
            }
            "weight_rgb" => self.feature_weights[..3].iter_mut().for_each(|w| *w = f),
            "weight_h" => self.feature_weights[3] = f,
            "weight_s" => self.feature_weights[4] = f,
            "weight_v" => self.feature_weights[5] = f,
            "linear_consequents" => {
                self.consequents = if f > 0.0 {
                    Consequents::Linear
                } else {
                    Consequents::Constant
                }
            }
            _ => {
                return Err(Error::Config(format!(
                    "--set {name}: unknown field (see TrackerConfig in the docs)"
                )));
            }
        }
        Ok(())
    }

    /// Check every field; the error names the field and its allowed range.
    pub fn validate(&self) -> Result<()> {
        fn check(ok: bool, msg: &str) -> Result<()> {
            if ok {
                Ok(())
            } else {
                Err(Error::Config(msg.to_string()))
            }
        }
        let finite_in = |v: f32, lo: f32, hi: f32| v.is_finite() && v >= lo && v <= hi;
        check(self.features.radius <= 15, "features.radius must be 0..=15")?;
        check(
            (16..=200_000).contains(&self.init_samples),
            "init_samples must be 16..=200000",
        )?;
        check((2..=64).contains(&self.clusters), "clusters must be 2..=64")?;
        check(
            self.clusters <= self.init_samples,
            "clusters must not exceed init_samples",
        )?;
        check(
            (16..=1_000_000).contains(&self.frame_samples),
            "frame_samples must be 16..=1000000",
        )?;
        check(
            finite_in(self.threshold, 0.0, 1.0),
            "threshold must be in 0..1",
        )?;
        check(
            finite_in(self.sigma_floor, 1e-6, 1.0),
            "sigma_floor must be in 1e-6..1",
        )?;
        if let SigmaMode::Quantile(q) = self.sigma {
            check(finite_in(q, 0.0, 1.0), "sigma quantile must be in 0..1")?;
        }
        match self.sampling {
            SamplingMode::WholeFrame => {}
            SamplingMode::Context { factor } => check(
                finite_in(factor, 1.0, 100.0),
                "sampling factor must be in 1..100",
            )?,
            SamplingMode::Balanced { factor, inside } => {
                check(
                    finite_in(factor, 1.2, 100.0),
                    "sampling factor must be in 1.2..100 for balanced sampling",
                )?;
                check(
                    finite_in(inside, 0.01, 0.99),
                    "sampling inside share must be in 0.01..0.99",
                )?;
            }
        }
        check(
            self.pso.particles >= 1 && self.pso.iterations <= 10_000,
            "pso.particles ≥ 1, pso.iterations ≤ 10000",
        )?;
        check(
            self.ga.population >= 2 && self.ga.generations <= 10_000,
            "ga.population ≥ 2, ga.generations ≤ 10000",
        )?;
        check(
            finite_in(self.search_scale, 1.0, 100.0),
            "search_scale must be in 1..100",
        )?;
        check(
            finite_in(self.search_margin, 0.0, 10_000.0),
            "search_margin must be ≥ 0",
        )?;
        check(
            finite_in(self.lost_growth, 1.0, 10.0),
            "lost_growth must be in 1..10",
        )?;
        check(
            self.scale_steps % 2 == 1 && self.scale_steps <= 31,
            "scale_steps must be odd, 1..=31",
        )?;
        check(
            finite_in(self.scale_min, 0.1, 1.0) && finite_in(self.scale_max, 1.0, 10.0),
            "scale_min in 0.1..1, scale_max in 1..10",
        )?;
        check(
            finite_in(self.scale_prior, 0.0, 1e6) && finite_in(self.motion_prior, 0.0, 1e6),
            "priors must be ≥ 0",
        )?;
        check(
            finite_in(self.area_gamma, 0.0, 2.0),
            "area_gamma must be in 0..2",
        )?;
        check(
            finite_in(self.ring_scale, 1.05, 10.0),
            "ring_scale must be in 1.05..10",
        )?;
        check(
            finite_in(self.motion_sigma, 1e-3, 100.0),
            "motion_sigma must be > 0",
        )?;
        check(
            finite_in(self.lost_ratio, 0.0, 1.0),
            "lost_ratio must be in 0..1",
        )?;
        check(
            finite_in(self.reacquire_ratio, 0.0, 1.0),
            "reacquire_ratio must be in 0..1",
        )?;
        check(
            finite_in(self.predictor.coast, 0.0, 1.0),
            "predictor.coast must be in 0..1",
        )?;
        check(
            self.min_object_samples >= 1,
            "min_object_samples must be ≥ 1",
        )?;
        check(
            (1..=256).contains(&self.predictor.count),
            "predictor.count must be 1..=256",
        )?;
        check(
            finite_in(self.predictor.error_memory, 0.0, 1.0),
            "predictor.error_memory must be in 0..1",
        )?;
        check(
            finite_in(self.predictor.max_scale_step, 1.0, 10.0),
            "predictor.max_scale_step must be in 1..10",
        )?;
        check(
            finite_in(self.colour_band_mean, 0.0, 255.0),
            "colour_band_mean must be in 0..=255",
        )?;
        check(
            finite_in(self.colour_band_gain, 0.0, 1.0),
            "colour_band_gain must be in 0..=1",
        )?;
        check(
            finite_in(self.recheck_ratio, 0.0, 1.0),
            "recheck_ratio must be in 0..=1",
        )?;
        check(
            finite_in(self.recheck_margin, 1.0, 100.0),
            "recheck_margin must be in 1..=100",
        )?;
        check(
            finite_in(self.recheck_accept, 0.0, 2.0),
            "recheck_accept must be in 0..=2",
        )?;
        Ok(())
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
