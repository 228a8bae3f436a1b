//! One description per field of [`TrackerConfig`]: its `--set` name, stage, type, range,
//! unit, where its value comes from (the paper, a resolution of what the paper leaves open,
//! or an addition), and how to read and write it. [`TrackerConfig::set`],
//! [`TrackerConfig::validate`], the `llnf-track config` listing and the unknown-field error
//! all come from this one table, so a field cannot be settable but unchecked, or checked
//! under another name than the one a user types.

use super::{Estimator, TrackerConfig};
use crate::colour::ColourNorm;
use crate::features::HueMode;
use crate::model::ClustererKind;
use crate::model::llnf::{MAX_RULES, SigmaMode};
use crate::model::sampling::SamplingMode;

/// A field's type and range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Kind {
    /// An integer in `min..=max`.
    Int(i64, i64),
    /// A finite number in `min..=max`.
    Float(f64, f64),
    /// `0`/`1`, `false`/`true`, `off`/`on`.
    Bool,
    /// One of the names (stored as its index).
    Choice(&'static [&'static str]),
}

impl Kind {
    /// `an integer in 0..=15`, `a number in 0..=1`, …
    pub fn describe(&self) -> String {
        match self {
            Kind::Int(a, b) => format!("an integer in {a}..={b}"),
            Kind::Float(a, b) => format!("a number in {}..={}", num(*a), num(*b)),
            Kind::Bool => "0 or 1 (false/true, off/on)".into(),
            Kind::Choice(c) => format!("one of {}", c.join(", ")),
        }
    }

    /// The range column of the listing.
    pub fn range(&self) -> String {
        match self {
            Kind::Int(a, b) => format!("{a}..={b}"),
            Kind::Float(a, b) => format!("{}..={}", num(*a), num(*b)),
            Kind::Bool => "0|1".into(),
            Kind::Choice(c) => c.join("|"),
        }
    }

    fn contains(&self, v: f64) -> bool {
        match *self {
            Kind::Int(a, b) => v.fract() == 0.0 && v >= a as f64 && v <= b as f64,
            Kind::Float(a, b) => v.is_finite() && v >= a && v <= b,
            Kind::Bool => v == 0.0 || v == 1.0,
            Kind::Choice(c) => v.fract() == 0.0 && v >= 0.0 && (v as usize) < c.len(),
        }
    }

    fn parse(&self, s: &str) -> Option<f64> {
        let s = s.trim();
        match self {
            Kind::Int(..) => s.parse::<i64>().ok().map(|v| v as f64),
            Kind::Float(..) => s.parse::<f64>().ok(),
            Kind::Bool => match s {
                "1" | "true" | "on" | "yes" => Some(1.0),
                "0" | "false" | "off" | "no" => Some(0.0),
                _ => None,
            },
            Kind::Choice(c) => c.iter().position(|n| *n == s).map(|i| i as f64),
        }
    }

    /// The value as a user writes it.
    pub fn show(&self, v: f64) -> String {
        match self {
            Kind::Int(..) => format!("{}", v as i64),
            Kind::Float(..) => num(v),
            Kind::Bool => (if v != 0.0 { "1" } else { "0" }).into(),
            Kind::Choice(c) => c.get(v as usize).unwrap_or(&"?").to_string(),
        }
    }
}

fn num(v: f64) -> String {
    if v == f64::MAX {
        "inf".into()
    } else {
        // shortest form that reads back as the f32 the config holds
        let s = format!("{}", v as f32);
        if s.contains('e') { format!("{v:e}") } else { s }
    }
}

/// Where a field's value in the paper preset comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Origin {
    /// The paper gives it (its value in the paper preset is the paper's).
    Paper,
    /// The paper leaves it open; resolved as `docs/method.md` says in this section.
    Resolved(&'static str),
    /// Not in the paper: an addition, off (or inert) in the paper preset.
    Added,
}

impl Origin {
    pub fn describe(&self) -> String {
        match self {
            Origin::Paper => "paper".into(),
            Origin::Resolved(s) => format!("resolved (see docs/method.md {s})"),
            Origin::Added => "added".into(),
        }
    }
}

/// One field of [`TrackerConfig`].
pub struct Field {
    /// The `--set` name.
    pub name: &'static str,
    /// The pipeline stage it belongs to.
    pub stage: &'static str,
    pub kind: Kind,
    pub unit: &'static str,
    pub origin: Origin,
    pub help: &'static str,
    /// Read, as a number (a choice's index, a bool's 0/1).
    pub get: fn(&TrackerConfig) -> f64,
    /// Write a value already checked against `kind`.
    pub put: fn(&mut TrackerConfig, f64),
}

macro_rules! field {
    ($name:literal, $stage:literal, $kind:expr, $unit:literal, $origin:expr, $help:literal,
     |$c:ident| $get:expr, |$m:ident, $v:ident| $put:expr) => {
        Field {
            name: $name,
            stage: $stage,
            kind: $kind,
            unit: $unit,
            origin: $origin,
            help: $help,
            get: |$c: &TrackerConfig| ($get) as f64,
            put: |$m: &mut TrackerConfig, $v: f64| {
                $put;
            },
        }
    };
}

const HUES: &[&str] = &["plain", "circular"];
const CLUSTERERS: &[&str] = &["pso", "ga", "kmeans"];
const ESTIMATORS: &[&str] = &["centroid", "search"];
const COLOUR_NORMS: &[&str] = &["off", "gain", "affine"];

fn sampling(c: &TrackerConfig) -> (f32, f32) {
    match c.sampling {
        SamplingMode::WholeFrame => (1.0, 0.0),
        SamplingMode::Context { factor } => (factor, 0.0),
        SamplingMode::Balanced { factor, inside } => (factor, inside),
    }
}

fn set_sampling(c: &mut TrackerConfig, factor: f32, inside: f32) {
    c.sampling = if inside > 0.0 {
        SamplingMode::Balanced { factor, inside }
    } else if factor > 1.0 {
        SamplingMode::Context { factor }
    } else {
        SamplingMode::WholeFrame
    };
}

/// Every field, grouped by stage (one entry a field: a table, kept out of rustfmt).
#[rustfmt::skip]
pub static FIELDS: &[Field] = &[
    field!("seed", "run", Kind::Int(0, i64::MAX), "", Origin::Added,
        "seed of the one RNG behind every random draw: same seed, same boxes",
        |c| c.seed, |c, v| c.seed = v as u64),
    // features (eq. 3)
    field!("radius", "features", Kind::Int(0, 15), "px", Origin::Resolved("§1"),
        "half-width d of the neighbourhood D(x, y) of eq. 3 (window (2d+1)²)",
        |c| c.features.radius, |c, v| c.features.radius = v as u32),
    field!("hue", "features", Kind::Choice(HUES), "", Origin::Paper,
        "hue averaging over the window: the paper's plain mean, or a circular mean",
        |c| c.features.hue as u8, |c, v| c.features.hue = if v == 0.0 { HueMode::Plain } else { HueMode::Circular }),
    field!("weight_rgb", "features", Kind::Float(0.0, 100.0), "", Origin::Added,
        "weight of r, g, b in the rules' distances (Σ⁻¹ times it; 0 ignores them)",
        |c| c.feature_weights[0], |c, v| c.feature_weights[..3] .iter_mut() .for_each(|w| *w = v as f32)),
    field!("weight_h", "features", Kind::Float(0.0, 100.0), "", Origin::Added,
        "weight of hue in the rules' distances",
        |c| c.feature_weights[3], |c, v| c.feature_weights[3] = v as f32),
    field!("weight_s", "features", Kind::Float(0.0, 100.0), "", Origin::Added,
        "weight of saturation in the rules' distances",
        |c| c.feature_weights[4], |c, v| c.feature_weights[4] = v as f32),
    field!("weight_v", "features", Kind::Float(0.0, 100.0), "", Origin::Added,
        "weight of value in the rules' distances",
        |c| c.feature_weights[5], |c, v| c.feature_weights[5] = v as f32),
    // clustering (eq. 4-6)
    field!("init_samples", "clustering", Kind::Int(16, 200_000), "samples", Origin::Paper,
        "N labelled samples on the first frame (eq. 4)",
        |c| c.init_samples, |c, v| c.init_samples = v as usize),
    field!("sampling_factor", "clustering", Kind::Float(1.0, 100.0), "× box", Origin::Resolved("§2"),
        "where the N samples are drawn: 1 = the whole frame (paper), else a region this many times the box",
        |c| sampling(c).0, |c, v| { let s = sampling(c); set_sampling(c, v as f32, s.1) }),
    field!("sampling_inside", "clustering", Kind::Float(0.0, 0.99), "share", Origin::Added,
        "share of the samples drawn inside the box (0 = uniform over the region; needs sampling_factor ≥ 1.2)",
        |c| sampling(c).1, |c, v| { let s = sampling(c); set_sampling(c, s.0, v as f32) }),
    field!("clusters", "clustering", Kind::Int(2, MAX_RULES as i64), "rules", Origin::Paper,
        "R clusters = LLNF rules (at most init_samples)",
        |c| c.clusters, |c, v| c.clusters = v as usize),
    field!("clusterer", "clustering", Kind::Choice(CLUSTERERS), "", Origin::Paper,
        "the clusterer of eq. 6: PSO (eq. 5), GA, or the k-means baseline",
        |c| c.clusterer as u8, |c, v| c.clusterer = [ClustererKind::Pso, ClustererKind::Ga, ClustererKind::Kmeans][v as usize]),
    field!("pso_particles", "clustering", Kind::Int(1, 10_000), "", Origin::Paper,
        "PSO particles (eq. 5)",
        |c| c.pso.particles, |c, v| c.pso.particles = v as usize),
    field!("pso_iterations", "clustering", Kind::Int(0, 10_000), "", Origin::Paper,
        "PSO iterations",
        |c| c.pso.iterations, |c, v| c.pso.iterations = v as usize),
    field!("pso_c1", "clustering", Kind::Float(0.0, 10.0), "", Origin::Resolved("§3"),
        "pull c1 towards the global best (eq. 5)",
        |c| c.pso.c1, |c, v| c.pso.c1 = v as f32),
    field!("pso_c2", "clustering", Kind::Float(0.0, 10.0), "", Origin::Resolved("§3"),
        "pull c2 towards the particle's own best (eq. 5)",
        |c| c.pso.c2, |c, v| c.pso.c2 = v as f32),
    field!("pso_inertia", "clustering", Kind::Float(0.0, 2.0), "", Origin::Added,
        "inertia ω of the velocity (0 = none: eq. 5 as written)",
        |c| c.pso.inertia.unwrap_or(0.0), |c, v| c.pso.inertia = (v > 0.0).then_some(v as f32)),
    field!("pso_v_max", "clustering", Kind::Float(0.0, 10.0), "feature units", Origin::Added,
        "largest velocity per dimension (0 = no clamp: eq. 5 as written)",
        |c| c.pso.v_max, |c, v| c.pso.v_max = v as f32),
    field!("ga_population", "clustering", Kind::Int(2, 10_000), "", Origin::Added,
        "GA population",
        |c| c.ga.population, |c, v| c.ga.population = v as usize),
    field!("ga_generations", "clustering", Kind::Int(0, 10_000), "", Origin::Added,
        "GA generations",
        |c| c.ga.generations, |c, v| c.ga.generations = v as usize),
    field!("ga_crossover_rate", "clustering", Kind::Float(0.0, 1.0), "", Origin::Added,
        "GA crossover probability",
        |c| c.ga.crossover_rate, |c, v| c.ga.crossover_rate = v as f32),
    field!("ga_mutation_rate", "clustering", Kind::Float(0.0, 1.0), "", Origin::Added,
        "GA per-gene mutation probability",
        |c| c.ga.mutation_rate, |c, v| c.ga.mutation_rate = v as f32),
    field!("ga_mutation_sigma", "clustering", Kind::Float(0.0, 10.0), "feature units", Origin::Added,
        "GA mutation standard deviation",
        |c| c.ga.mutation_sigma, |c, v| c.ga.mutation_sigma = v as f32),
    field!("ga_tournament", "clustering", Kind::Int(1, 10_000), "", Origin::Added,
        "GA tournament size",
        |c| c.ga.tournament, |c, v| c.ga.tournament = v as usize),
    field!("kmeans_iterations", "clustering", Kind::Int(1, 10_000), "", Origin::Added,
        "k-means (Lloyd) iterations at most",
        |c| c.kmeans.max_iterations, |c, v| c.kmeans.max_iterations = v as usize),
    field!("fitness_w1", "clustering", Kind::Float(0.0, 1e9), "", Origin::Resolved("§3"),
        "weight w1 of eq. 6 (0 = 1/N, count-normalised)",
        |c| c.fitness.w1.unwrap_or(0.0), |c, v| c.fitness.w1 = (v > 0.0).then_some(v as f32)),
    field!("fitness_w2", "clustering", Kind::Float(0.0, 1e9), "", Origin::Resolved("§3"),
        "weight w2 of eq. 6 (0 = 1/(R(R−1)/2))",
        |c| c.fitness.w2.unwrap_or(0.0), |c, v| c.fitness.w2 = (v > 0.0).then_some(v as f32)),
    field!("fitness_w3", "clustering", Kind::Float(0.0, 1e9), "", Origin::Resolved("§3"),
        "weight w3 of eq. 6 (0 = 1/R)",
        |c| c.fitness.w3.unwrap_or(0.0), |c, v| c.fitness.w3 = (v > 0.0).then_some(v as f32)),
    field!("separation_nonempty", "clustering", Kind::Bool, "", Origin::Added,
        "count eq. 6's separation term over non-empty clusters only",
        |c| c.fitness.separation_nonempty as u8, |c, v| c.fitness.separation_nonempty = v != 0.0),
    // LLNF (eq. 7-9)
    field!("sigma_quantile", "llnf", Kind::Float(0.0, 1.0), "", Origin::Added,
        "Σ_r from this quantile of the deviations in the cluster (1 = the largest: the paper)",
        |c| match c.sigma { SigmaMode::Max => 1.0, SigmaMode::Quantile(q) => q, }, |c, v| c.sigma = if v >= 1.0 { SigmaMode::Max } else { SigmaMode::Quantile(v as f32) }),
    field!("sigma_floor", "llnf", Kind::Float(1e-6, 1.0), "feature units", Origin::Resolved("§4"),
        "smallest standard deviation of a rule along any dimension",
        |c| c.sigma_floor, |c, v| c.sigma_floor = v as f32),
    field!("threshold", "llnf", Kind::Float(0.0, 1.0), "", Origin::Paper,
        "y above this is \"object\" (centroid estimator)",
        |c| c.threshold, |c, v| c.threshold = v as f32),
    // search region and box
    field!("estimator", "search", Kind::Choice(ESTIMATORS), "", Origin::Resolved("§5"),
        "how the box is formed: the centroid of object samples, or a search over positions × scales",
        |c| c.estimator as u8, |c, v| c.estimator = if v == 0.0 { Estimator::Centroid } else { Estimator::Search }),
    field!("frame_samples", "search", Kind::Int(16, 1_000_000), "points", Origin::Paper,
        "M sample points per frame (the search estimator's grid size)",
        |c| c.frame_samples, |c, v| c.frame_samples = v as usize),
    field!("search_scale", "search", Kind::Float(1.0, 100.0), "× box", Origin::Resolved("§5"),
        "search region: the predicted box scaled by this",
        |c| c.search_scale, |c, v| c.search_scale = v as f32),
    field!("search_margin", "search", Kind::Float(0.0, 10_000.0), "px", Origin::Added,
        "extra margin of the search region, for fast motion",
        |c| c.search_margin, |c, v| c.search_margin = v as f32),
    field!("predict_size", "search", Kind::Bool, "", Origin::Paper,
        "the search region takes the swarm's predicted size (eq. 10); 0: the last estimate's",
        |c| c.predict_size as u8, |c, v| c.predict_size = v != 0.0),
    field!("centroid_size_clamp", "search", Kind::Float(0.0, 100.0), "×", Origin::Added,
        "centroid estimator: size kept within 1/c..c of the last (0 = no clamp: the paper)",
        |c| c.centroid_size_clamp, |c, v| c.centroid_size_clamp = v as f32),
    field!("scale_steps", "search", Kind::Int(1, 31), "", Origin::Added,
        "scales the LLNF search tries per frame (odd)",
        |c| c.scale_steps, |c, v| c.scale_steps = v as usize),
    field!("scale_min", "search", Kind::Float(0.1, 1.0), "×", Origin::Added,
        "smallest scale change per frame of the LLNF search",
        |c| c.scale_min, |c, v| c.scale_min = v as f32),
    field!("scale_max", "search", Kind::Float(1.0, 10.0), "×", Origin::Added,
        "largest scale change per frame of the LLNF search",
        |c| c.scale_max, |c, v| c.scale_max = v as f32),
    field!("scale_prior", "search", Kind::Float(0.0, 1e6), "", Origin::Added,
        "weight λ_s of the log-scale prior",
        |c| c.scale_prior, |c, v| c.scale_prior = v as f32),
    field!("area_gamma", "search", Kind::Float(0.0, 2.0), "", Origin::Added,
        "score multiplier s^area_gamma against shrinking",
        |c| c.area_gamma, |c, v| c.area_gamma = v as f32),
    field!("ring_scale", "search", Kind::Float(1.05, 10.0), "× box", Origin::Added,
        "the ring the box's contrast is taken against",
        |c| c.ring_scale, |c, v| c.ring_scale = v as f32),
    field!("motion_prior", "search", Kind::Float(0.0, 1e6), "", Origin::Added,
        "weight λ_m of the motion prior",
        |c| c.motion_prior, |c, v| c.motion_prior = v as f32),
    field!("motion_sigma", "search", Kind::Float(1e-3, 100.0), "× √(w·h)", Origin::Added,
        "width of the motion prior",
        |c| c.motion_sigma, |c, v| c.motion_sigma = v as f32),
    // loss
    field!("lost_ratio", "loss", Kind::Float(0.0, 1.0), "× level", Origin::Resolved("§5"),
        "lost below this share of the confidence level",
        |c| c.lost_ratio, |c, v| c.lost_ratio = v as f32),
    field!("reacquire_ratio", "loss", Kind::Float(0.0, 1.0), "× level", Origin::Added,
        "while lost, found again only above this share",
        |c| c.reacquire_ratio, |c, v| c.reacquire_ratio = v as f32),
    field!("lost_growth", "loss", Kind::Float(1.0, 10.0), "× per frame", Origin::Resolved("§5"),
        "growth of the search region per lost frame",
        |c| c.lost_growth, |c, v| c.lost_growth = v as f32),
    field!("min_object_samples", "loss", Kind::Int(1, 1_000_000), "samples", Origin::Resolved("§5"),
        "centroid estimator: lost with fewer object samples",
        |c| c.min_object_samples, |c, v| c.min_object_samples = v as usize),
    // re-check
    field!("recheck_ratio", "recheck", Kind::Float(0.0, 1.0), "× level", Origin::Added,
        "a re-acquired track is on probation until its confidence reaches this share",
        |c| c.recheck_ratio, |c, v| c.recheck_ratio = v as f32),
    field!("recheck_interval", "recheck", Kind::Int(0, 1_000_000), "frames", Origin::Added,
        "every this many frames of probation, search the whole frame (0 = never)",
        |c| c.recheck_interval, |c, v| c.recheck_interval = v as usize),
    field!("recheck_margin", "recheck", Kind::Float(1.0, 100.0), "×", Origin::Added,
        "a box elsewhere wins with this many times the local confidence",
        |c| c.recheck_margin, |c, v| c.recheck_margin = v as f32),
    field!("recheck_accept", "recheck", Kind::Float(0.0, 2.0), "× level", Origin::Added,
        "... and at least this share of the level",
        |c| c.recheck_accept, |c, v| c.recheck_accept = v as f32),
    field!("restart_on_reacquire", "recheck", Kind::Bool, "", Origin::Added,
        "restart the swarm's motion at a box found again after a loss",
        |c| c.restart_on_reacquire as u8, |c, v| c.restart_on_reacquire = v != 0.0),
    // refresh
    field!("refresh_interval", "refresh", Kind::Int(0, 1_000_000), "frames", Origin::Added,
        "cautious model refresh at most every this many frames (0 = never)",
        |c| c.refresh_interval, |c, v| c.refresh_interval = v as usize),
    field!("refresh_share", "refresh", Kind::Float(0.0, 1.0), "share", Origin::Added,
        "share of the sample pool a refresh replaces",
        |c| c.refresh_share, |c, v| c.refresh_share = v as f32),
    field!("refresh_min_ratio", "refresh", Kind::Float(0.0, 2.0), "× level", Origin::Added,
        "refresh only at confidence ≥ this share of the level",
        |c| c.refresh_min_ratio, |c, v| c.refresh_min_ratio = v as f32),
    // colour correction
    field!("colour_norm", "colour", Kind::Choice(COLOUR_NORMS), "", Origin::Added,
        "per-frame colour correction back to the first frame's light",
        |c| c.colour_norm as u8, |c, v| c.colour_norm = [ColourNorm::Off, ColourNorm::Gain, ColourNorm::Affine][v as usize]),
    field!("colour_band_mean", "colour", Kind::Float(0.0, 255.0), "levels", Origin::Added,
        "dead band of the correction: mean changes up to this are scene content",
        |c| c.colour_band_mean, |c, v| c.colour_band_mean = v as f32),
    field!("colour_band_gain", "colour", Kind::Float(0.0, 1.0), "relative", Origin::Added,
        "dead band of the correction: spread changes up to this are scene content",
        |c| c.colour_band_gain, |c, v| c.colour_band_gain = v as f32),
    // predictor swarm (eq. 10-11)
    field!("predictor_count", "predictor", Kind::Int(1, 256), "", Origin::Paper,
        "K linear predictors (eq. 10)",
        |c| c.predictor.count, |c, v| c.predictor.count = v as usize),
    field!("predictor_init_noise", "predictor", Kind::Float(0.0, 10.0), "", Origin::Resolved("§6"),
        "standard deviation of the predictors' initial noise on B1, B2",
        |c| c.predictor.init_noise, |c, v| c.predictor.init_noise = v as f32),
    field!("predictor_error_memory", "predictor", Kind::Float(0.0, 1.0), "", Origin::Resolved("§6"),
        "forgetting factor of each predictor's running error (its weight)",
        |c| c.predictor.error_memory, |c, v| c.predictor.error_memory = v as f32),
    field!("predictor_mutation", "predictor", Kind::Float(0.0, 10.0), "", Origin::Added,
        "mutation of the worst predictor each frame (0 = eq. 11 only)",
        |c| c.predictor.mutation, |c, v| c.predictor.mutation = v as f32),
    field!("predictor_velocity_gain", "predictor", Kind::Float(0.0, 10.0), "", Origin::Resolved("§6"),
        "damping α of the constant-velocity start B1 = (1+α)I, B2 = −αI",
        |c| c.predictor.velocity_gain, |c, v| c.predictor.velocity_gain = v as f32),
    field!("predictor_max_scale_step", "predictor", Kind::Float(0.0, 10.0), "×", Origin::Added,
        "largest size change of one prediction (0 = no clamp: eq. 10 as written; else ≥ 1)",
        |c| c.predictor.max_scale_step, |c, v| c.predictor.max_scale_step = v as f32),
    field!("predictor_coast", "predictor", Kind::Float(0.0, 1.0), "", Origin::Added,
        "while not observed, the position coasts on this share of the last velocity",
        |c| c.predictor.coast, |c, v| c.predictor.coast = v as f32),
    // correlation filters
    field!("cf", "cf", Kind::Bool, "", Origin::Added,
        "correlation filters fused with the LLNF, and the scale filter",
        |c| c.cf.enabled as u8, |c, v| c.cf.enabled = v != 0.0),
    field!("cf_padding", "cf", Kind::Float(0.2, 4.0), "× mean side", Origin::Added,
        "the filter's window: the target plus this times its mean side",
        |c| c.cf.padding, |c, v| c.cf.padding = v as f32),
    field!("cf_cells", "cf", Kind::Float(8.0, 64.0), "cells", Origin::Added,
        "about cells² cells in the window",
        |c| c.cf.cells, |c, v| c.cf.cells = v as f32),
    field!("cf_lambda", "cf", Kind::Float(1e-9, 10.0), "", Origin::Added,
        "regularisation λ of both filters",
        |c| c.cf.lambda, |c, v| c.cf.lambda = v as f32),
    field!("cf_learning_rate", "cf", Kind::Float(0.0, 1.0), "", Origin::Added,
        "learning rate of the translation filter",
        |c| c.cf.learning_rate, |c, v| c.cf.learning_rate = v as f32),
    field!("cf_sigma", "cf", Kind::Float(1e-3, 1.0), "× size in cells", Origin::Added,
        "width of the Gaussian label",
        |c| c.cf.sigma, |c, v| c.cf.sigma = v as f32),
    field!("cf_merge", "cf", Kind::Float(0.0, 1.0), "", Origin::Added,
        "weight of the LLNF contrast in the fused score",
        |c| c.cf.merge, |c, v| c.cf.merge = v as f32),
    field!("cf_scale_steps", "cf", Kind::Int(1, 33), "", Origin::Added,
        "scales of the scale filter (odd; 1 = none)",
        |c| c.cf.scale_steps, |c, v| c.cf.scale_steps = v as usize),
    field!("cf_scale_step", "cf", Kind::Float(1.0, 1.2), "×", Origin::Added,
        "ratio between neighbouring scales",
        |c| c.cf.scale_step, |c, v| c.cf.scale_step = v as f32),
    field!("cf_scale_learning_rate", "cf", Kind::Float(0.0, 1.0), "", Origin::Added,
        "learning rate of the scale filter",
        |c| c.cf.scale_learning_rate, |c, v| c.cf.scale_learning_rate = v as f32),
    field!("cf_scale_cells", "cf", Kind::Float(4.0, 256.0), "cells", Origin::Added,
        "about this many cells in a scale sample",
        |c| c.cf.scale_cells, |c, v| c.cf.scale_cells = v as f32),
    field!("cf_update_ratio", "cf", Kind::Float(0.0, 2.0), "× level", Origin::Added,
        "the filters learn only at confidence ≥ this share of the level",
        |c| c.cf.update_ratio, |c, v| c.cf.update_ratio = v as f32),
    field!("cf_level_rate", "cf", Kind::Float(0.0, 1.0), "", Origin::Added,
        "rate of the running confidence level",
        |c| c.cf.level_rate, |c, v| c.cf.level_rate = v as f32),
];

/// The field called `name`.
pub fn field(name: &str) -> Option<&'static Field> {
    FIELDS.iter().find(|f| f.name == name)
}

/// The names of every field, for error messages.
pub fn names() -> String {
    FIELDS.iter().map(|f| f.name).collect::<Vec<_>>().join(", ")
}

/// `--set name=value`: parse, check, write. The error reads like
/// `--set radius=-1: must be an integer in 0..=15`.
pub fn set(cfg: &mut TrackerConfig, name: &str, value: &str) -> Result<(), String> {
    let f = field(name.trim())
        .ok_or_else(|| format!("--set {name}: unknown field; the fields are: {}", names()))?;
    let v = f
        .kind
        .parse(value)
        .filter(|v| f.kind.contains(*v))
        .ok_or_else(|| format!("--set {name}={value}: must be {}", f.kind.describe()))?;
    (f.put)(cfg, v);
    Ok(())
}

/// Every field in its range, then the checks that tie fields together.
pub fn validate(cfg: &TrackerConfig) -> Result<(), String> {
    for f in FIELDS {
        let v = (f.get)(cfg);
        if !f.kind.contains(v) {
            return Err(format!(
                "{} = {}: must be {}",
                f.name,
                f.kind.show(v),
                f.kind.describe()
            ));
        }
    }
    let odd = |n: usize, name: &str| {
        if n % 2 == 1 {
            Ok(())
        } else {
            Err(format!("{name} = {n}: must be odd"))
        }
    };
    odd(cfg.scale_steps, "scale_steps")?;
    odd(cfg.cf.scale_steps, "cf_scale_steps")?;
    if cfg.clusters > cfg.init_samples {
        return Err(format!(
            "clusters = {} must not exceed init_samples = {}",
            cfg.clusters, cfg.init_samples
        ));
    }
    if let SamplingMode::Balanced { factor, .. } = cfg.sampling {
        if factor < 1.2 {
            return Err(format!(
                "sampling_factor = {factor}: must be at least 1.2 when sampling_inside > 0"
            ));
        }
    }
    let s = cfg.predictor.max_scale_step;
    if s != 0.0 && s < 1.0 {
        return Err(format!(
            "predictor_max_scale_step = {s}: must be 0 (off) or at least 1"
        ));
    }
    let c = cfg.centroid_size_clamp;
    if c != 0.0 && c < 1.0 {
        return Err(format!(
            "centroid_size_clamp = {c}: must be 0 (off) or at least 1"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;

    /// Values outside a field's range, as a user might type them.
    fn bad_values(k: &Kind) -> Vec<String> {
        match *k {
            Kind::Int(a, b) => {
                let mut v = vec![format!("{}.5", a), "x".into()];
                v.extend(a.checked_sub(1).map(|x| x.to_string()));
                v.extend(b.checked_add(1).map(|x| x.to_string()));
                v
            }
            Kind::Float(a, b) => vec![
                format!("{}", a - 1.0),
                format!("{}", b * 2.0 + 1.0),
                "nan".into(),
                "inf".into(),
            ],
            Kind::Bool => vec!["2".into(), "maybe".into()],
            Kind::Choice(_) => vec!["nope".into(), "7".into()],
        }
    }

    #[test]
    fn every_field_is_checked_by_set_and_by_validate() {
        for preset in [Preset::Paper, Preset::Default] {
            let base = TrackerConfig::preset(preset);
            validate(&base).unwrap();
            for f in FIELDS {
                // set refuses every out-of-range value with one line naming flag and range
                for v in bad_values(&f.kind) {
                    let mut c = base.clone();
                    let e = set(&mut c, f.name, &v).unwrap_err();
                    assert_eq!(
                        e,
                        format!("--set {}={v}: must be {}", f.name, f.kind.describe())
                    );
                    assert_eq!(c, base, "{}: a refused value changed the config", f.name);
                }
                // the value the preset has reads back through set unchanged
                let mut c = base.clone();
                let shown = f.kind.show((f.get)(&base));
                set(&mut c, f.name, &shown).unwrap_or_else(|e| panic!("{}: {e}", f.name));
                assert_eq!(
                    (f.get)(&c),
                    (f.get)(&base),
                    "{}: {shown} does not read back",
                    f.name
                );
                // a value written past set is caught by validate, naming the field (unless
                // the field's type cannot hold it: then it must read back in range)
                let beyond = match f.kind {
                    Kind::Int(_, b) => b as f64 + 1.0,
                    Kind::Float(_, b) => b * 2.0 + 1.0,
                    Kind::Bool | Kind::Choice(_) => continue,
                };
                let mut c = base.clone();
                (f.put)(&mut c, beyond);
                match validate(&c) {
                    Err(e) => assert!(e.starts_with(&format!("{} = ", f.name)), "{}: {e}", f.name),
                    Ok(()) => assert!(f.kind.contains((f.get)(&c)), "{}", f.name),
                }
            }
        }
    }

    #[test]
    fn names_are_unique_and_unknown_names_list_them() {
        let mut n: Vec<&str> = FIELDS.iter().map(|f| f.name).collect();
        n.sort();
        let len = n.len();
        n.dedup();
        assert_eq!(n.len(), len, "duplicate field names");
        let e = set(&mut TrackerConfig::default(), "raduis", "2").unwrap_err();
        assert!(e.contains("unknown field") && e.contains("radius"), "{e}");
    }

    #[test]
    fn cross_field_checks() {
        let mut c = TrackerConfig::default();
        set(&mut c, "scale_steps", "4").unwrap();
        assert_eq!(validate(&c).unwrap_err(), "scale_steps = 4: must be odd");
        let mut c = TrackerConfig::default();
        set(&mut c, "init_samples", "20").unwrap();
        assert!(
            validate(&c)
                .unwrap_err()
                .starts_with("clusters = 32 must not exceed")
        );
    }
}
