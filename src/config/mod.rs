//! `TrackerConfig`: every knob of the method, grouped by the tracker's stages (one slice
//! each, [`stages`]), the two presets ([`presets`]), and `set()` / `validate()` from the one
//! description per field ([`fields`]: `--set` name, range, unit, the paper's value).
//!
//! - [`Preset::Paper`] follows the paper as written; the open choices are filled in the
//!   simplest way (see each field): whole-frame sampling, PSO without inertia, Σ from the
//!   maximum deviation, plain hue mean, `y > 0.5`, `M = 1000` random samples in twice the
//!   predicted box, the box from the centroid and spread of the object samples, and the
//!   predictor swarm of eq. 10–11 as written.
//! - [`Preset::Default`] is built from the same parts with the changes that measured to
//!   pay (docs/method.md §7 and the README's ablation): balanced context sampling, k-means,
//!   32 rules, Σ from the 90 % quantile, the plain hue mean, a dense LLNF map over the search
//!   region, and the fused estimator: the LLNF's inside-vs-ring contrast map and a
//!   correlation filter on shape and texture scored together, the box's extent from a scale
//!   filter, the confidence from the fused peak against its running level; loss detection
//!   with re-detection, and a predictor swarm that explores (mutation) and restarts at a
//!   re-detected box.
//!
//! This module depends on no tracker stage: the slices are plain values, and the method
//! modules' own parameter types (`Pso`, `Ga`, `KMeans`, `PredictorConfig`, `FeatureParams`…)
//! come from modules that import no configuration.

use crate::error::{Error, Result};
use crate::features::FeatureParams;
use crate::predictor::PredictorConfig;

pub mod fields;
pub mod presets;
pub mod stages;
mod table;

pub use stages::{
    CfConfig, ClusteringConfig, ConfidenceConfig, CueConfigs, Estimator, LlnfConfig, LossConfig,
    SearchConfig,
};

/// A named set of defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// The paper's method as written.
    Paper,
    /// The product's default: the same parts, tuned by measurement.
    Default,
}

impl Preset {
    /// Every preset, in the order the command line lists them.
    pub const ALL: [Preset; 2] = [Preset::Paper, Preset::Default];

    /// The preset's name: the command line's and Python's value, `Display`, `FromStr`.
    pub fn name(&self) -> &'static str {
        match self {
            Preset::Paper => "paper",
            Preset::Default => "default",
        }
    }

    /// One line on what the preset is (the command line's help).
    pub fn about(&self) -> &'static str {
        match self {
            Preset::Paper => "The paper's method as written",
            Preset::Default => "The product's default: the same parts, tuned by measurement",
        }
    }
}

impl std::fmt::Display for Preset {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Preset {
    type Err = Error;

    /// One of the names of [`Preset::ALL`]; the error lists them.
    fn from_str(s: &str) -> Result<Preset> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Preset::ALL.iter().map(Preset::name).collect();
                Error::Config(format!(
                    "unknown preset {s:?}; the presets are: {}",
                    names.join(", ")
                ))
            })
    }
}

/// Every parameter of the tracker, one slice per stage. `Default` is [`Preset::Default`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrackerConfig {
    /// Which preset these values came from (informational).
    pub preset: Preset,
    /// Seed of the one RNG behind every random draw. Same seed, same boxes.
    pub seed: u64,
    /// eq. 3: neighbourhood half-width `d` and hue averaging (stage `features`).
    pub features: FeatureParams,
    /// eq. 4–6: the first frame's samples and their clustering.
    pub clustering: ClusteringConfig,
    /// eq. 7–9: the rules' widths and weights, the object threshold.
    pub llnf: LlnfConfig,
    /// The search region and the box estimate.
    pub search: SearchConfig,
    /// Loss detection.
    pub loss: LossConfig,
    /// eq. 10–11: the predictor swarm.
    pub predictor: PredictorConfig,
    /// The correlation filters fused with the LLNF contrast, and the scale filter.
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
        match p {
            Preset::Paper => presets::paper(),
            Preset::Default => presets::default(),
        }
    }

    /// The scale factors the search estimator tries (see [`SearchConfig::scales`]).
    pub fn scales(&self) -> Vec<f32> {
        self.search.scales()
    }

    /// Set one field by its `--set` name (see [`fields::FIELDS`]), for ablations without a
    /// rebuild. Integers are parsed as integers and every value is checked against the
    /// field's range; the error reads like `--set radius=-1: must be an integer in 0..=15`,
    /// an unknown name suggests the nearest ones, and a field an earlier version had says it
    /// was removed.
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
        let mut bad = TrackerConfig::default();
        bad.llnf.threshold = f32::NAN;
        assert!(
            bad.validate()
                .unwrap_err()
                .to_string()
                .contains("threshold")
        );
        let mut bad = TrackerConfig::default();
        bad.clustering.clusters = 1;
        assert!(bad.validate().unwrap_err().to_string().contains("clusters"));
        let mut c = TrackerConfig::default();
        (c.search.scale_steps, c.search.scale_min, c.search.scale_max) = (7, 0.85, 1.18);
        let s = c.scales();
        assert_eq!(s.len(), 7);
        assert!(
            (s[0] - 0.85).abs() < 1e-5 && (s[6] - 1.18).abs() < 1e-5 && (s[3] - 1.0).abs() < 0.01
        );
    }

    #[test]
    fn presets_parse_from_their_names_and_errors_list_the_choices() {
        for p in Preset::ALL {
            assert_eq!(p.to_string().parse::<Preset>().unwrap(), p);
        }
        let e = "papr".parse::<Preset>().unwrap_err().to_string();
        assert!(
            e.contains("\"papr\"") && e.contains("paper, default"),
            "{e}"
        );
    }
}
