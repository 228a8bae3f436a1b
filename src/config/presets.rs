//! The two presets' values (see the module docs of [`crate::config`] for what each is).

use super::{
    CfConfig, ClusteringConfig, ConfidenceConfig, CueConfigs, Estimator, LlnfConfig, LossConfig,
    Preset, SearchConfig, TrackerConfig,
};
use crate::features::{FeatureParams, HueMode};
use crate::model::ClustererKind;
use crate::model::fitness::FitnessWeights;
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::SigmaMode;
use crate::model::pso::Pso;
use crate::model::sampling::SamplingMode;
use crate::predictor::PredictorConfig;

/// The paper as written, its open choices filled in the simplest way.
pub fn paper() -> TrackerConfig {
    TrackerConfig {
        preset: Preset::Paper,
        seed: 0,
        features: FeatureParams {
            radius: 2,
            hue: HueMode::Plain,
        },
        clustering: ClusteringConfig {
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
        },
        llnf: LlnfConfig {
            sigma: SigmaMode::Max,
            sigma_floor: 0.01,
            threshold: 0.5,
        },
        search: SearchConfig {
            estimator: Estimator::Centroid,
            frame_samples: 1000,
            region_scale: 2.0,
            region_margin: 0.0,
            predict_size: true,
            scale_steps: 1,
            scale_min: 1.0,
            scale_max: 1.0,
            scale_prior: 0.0,
            ring_scale: 1.5,
            motion_prior: 0.0,
            motion_sigma: 1.0,
            lost_inside: 0.0,
        },
        loss: LossConfig {
            lost_ratio: 0.0,
            reacquire_ratio: 0.0,
            growth: 1.5,
            min_object_samples: 5,
            restart_on_reacquire: false,
        },
        predictor: PredictorConfig {
            max_scale_step: 0.0,
            ..PredictorConfig::default()
        },
        cf: CfConfig {
            enabled: false,
            ..CfConfig::default()
        },
    }
}

/// The product's default: the paper's parts with the changes that measured to pay.
pub fn default() -> TrackerConfig {
    let paper = paper();
    TrackerConfig {
        preset: Preset::Default,
        features: FeatureParams {
            radius: 2,
            hue: HueMode::Plain,
        },
        clustering: ClusteringConfig {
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
            pso: Pso::default(),
            ..paper.clustering
        },
        llnf: LlnfConfig {
            sigma: SigmaMode::Quantile(0.9),
            sigma_floor: 0.02,
            threshold: 0.5,
        },
        search: SearchConfig {
            estimator: Estimator::Search,
            frame_samples: 3000,
            region_scale: 2.0,
            region_margin: 24.0,
            predict_size: false,
            scale_steps: 5,
            scale_min: 0.95,
            scale_max: 1.05,
            scale_prior: 1.0,
            ring_scale: 1.4,
            motion_prior: 0.1,
            motion_sigma: 1.0,
            lost_inside: 0.75,
        },
        loss: LossConfig {
            lost_ratio: 0.4,
            reacquire_ratio: 0.6,
            restart_on_reacquire: true,
            ..paper.loss
        },
        predictor: PredictorConfig {
            mutation: 0.05,
            velocity_gain: 0.7,
            max_step: 0.5,
            ..PredictorConfig::default()
        },
        cf: CfConfig::default(),
        ..paper
    }
}

/// The confidence stage's values of the default preset (the paper preset has the filters off).
impl Default for ConfidenceConfig {
    fn default() -> Self {
        ConfidenceConfig {
            ref_frames: 5,
            lost: 0.35,
            reacquire: 0.45,
            ref_rate: 0.02,
            ref_floor: 0.6,
            scale_max_step: 1.0,
            scale_min: 0.33,
            scale_max: 3.0,
            extent_tol: 0.06,
            reacquire_inside: 0.75,
            reacquire_scales: 3,
            reacquire_scale_range: 2.0,
            reacquire_scale_gain: 0.05,
            reacquire_scale_frames: 10,
            lost_scales: 3,
            coast_frames: 30,
            follow_lost: 10.0,
            found_near: 0.2,
            flag_confidence: true,
            refound_frames: 20.0,
        }
    }
}

/// The fused estimator's values of the default preset.
impl Default for CfConfig {
    fn default() -> Self {
        CfConfig {
            enabled: true,
            padding: 1.0,
            cells: 24.0,
            lambda: 1e-3,
            learning_rate: 0.015,
            sigma: 1.0 / 16.0,
            scale_steps: 15,
            scale_samples: 11,
            scale_step: 1.04,
            scale_learning_rate: 0.025,
            scale_cells: 32.0,
            update_ratio: 0.5,
            confidence: ConfidenceConfig::default(),
            cues: CueConfigs::default(),
        }
    }
}
