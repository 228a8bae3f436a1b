//! The learnt model: the first frame's labelled samples (eq. 4) → features (eq. 3, through
//! the [`Evaluator`]) → clustering (eq. 5–6, PSO / GA / k-means) → one LLNF rule per
//! non-empty cluster (eq. 7–9).

use crate::Rng;
use crate::config::{ClusteringConfig, LlnfConfig, TrackerConfig};
use crate::error::Result;
use crate::evaluator::Evaluator;
use crate::features::{Feature, FeatureParams, HueMode};
use crate::frame::Frame;
use crate::geometry::BBox;
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::Llnf;
use crate::model::pso::Pso;
use crate::model::sampling::initial_samples;
use crate::model::{ClusterData, Clusterer, ClustererKind, assign};

/// What learning on the first frame took.
pub(super) struct Learnt {
    /// Share of the samples inside the box.
    pub inside_share: f32,
    /// Milliseconds spent on the features, then on the clustering.
    pub features_ms: f64,
    pub cluster_ms: f64,
}

pub(super) struct Learner {
    pub(super) clustering: ClusteringConfig,
    pub(super) llnf_cfg: LlnfConfig,
    /// Hue is averaged (and compared) on the circle.
    pub(super) circular: bool,
    pub(super) model: Llnf,
}

impl Learner {
    pub(super) fn new(cfg: &TrackerConfig) -> Learner {
        Learner {
            clustering: cfg.clustering,
            llnf_cfg: cfg.llnf,
            circular: cfg.features.hue == HueMode::Circular,
            model: Llnf::default(),
        }
    }

    /// The learnt model.
    pub(super) fn model(&self) -> &Llnf {
        &self.model
    }

    /// Learn the model from the first frame and the target's (clipped) box `b`, with
    /// feature parameters `params`; set it in `eval`.
    pub(super) fn learn(
        &mut self,
        frame: &Frame,
        b: &BBox,
        params: &FeatureParams,
        eval: &mut dyn Evaluator,
        rng: &mut Rng,
    ) -> Result<Learnt> {
        let t0 = std::time::Instant::now();
        let c = &self.clustering;
        let (pts, labels) = initial_samples(
            frame.width,
            frame.height,
            b,
            c.init_samples,
            c.sampling,
            rng,
        );
        let mut feats: Vec<Feature> = Vec::with_capacity(pts.len());
        eval.features(frame, &pts, params, &mut feats)?;
        let features_ms = t0.elapsed().as_secs_f64() * 1e3;
        let data = ClusterData {
            feats: &feats,
            labels: &labels,
            r: c.clusters,
            weights: c.fitness,
            circular_hue: self.circular,
        };
        let clusterer: &dyn Clusterer = match c.clusterer {
            ClustererKind::Pso => &c.pso as &Pso,
            ClustererKind::Ga => &c.ga as &Ga,
            ClustererKind::Kmeans => &c.kmeans as &KMeans,
        };
        let centres = clusterer.cluster(&data, rng);
        let cluster_ms = t0.elapsed().as_secs_f64() * 1e3 - features_ms;
        self.model = self.rules(&feats, &labels, &centres);
        eval.set_model(&self.model)?;
        let inside_share = labels.iter().sum::<f32>() / labels.len() as f32;
        Ok(Learnt {
            inside_share,
            features_ms,
            cluster_ms,
        })
    }

    /// The LLNF of the samples `feats` (labels `labels`) clustered around `centres`.
    pub(super) fn rules(&self, feats: &[Feature], labels: &[f32], centres: &[Feature]) -> Llnf {
        let asg = assign(feats, centres, self.circular);
        let l = &self.llnf_cfg;
        Llnf::from_clusters(
            feats,
            labels,
            centres,
            &asg,
            l.sigma,
            l.sigma_floor,
            self.circular,
        )
    }
}
