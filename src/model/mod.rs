//! Learning the object model on the first frame: sampling (eq. 4), the clustering fitness
//! (eq. 6), the three clusterers behind [`Clusterer`] (PSO eq. 5, GA, k-means), and the
//! LLNF built from the clusters (eq. 7–9).

pub mod fitness;
pub mod ga;
pub mod kmeans;
pub mod llnf;
pub mod pso;
pub mod sampling;

use crate::Rng;
use crate::features::Feature;
use fitness::FitnessWeights;

/// The data a clusterer works on.
pub struct ClusterData<'a> {
    /// Sample features.
    pub feats: &'a [Feature],
    /// Sample labels (eq. 4), 0 or 1.
    pub labels: &'a [f32],
    /// Number of clusters `R`.
    pub r: usize,
    /// Weights of eq. 6 (used by the evolutionary clusterers).
    pub weights: FitnessWeights,
    /// Hue is circular ([`crate::features::HueMode::Circular`]): its differences are taken
    /// on the circle in every distance.
    pub circular_hue: bool,
}

/// One interface for the three clusterers, so an ablation compares them on equal terms.
pub trait Clusterer {
    /// Short name (`pso`, `ga`, `kmeans`).
    fn name(&self) -> &'static str;
    /// `R` cluster centres for the data; every random draw from `rng`.
    fn cluster(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature>;
}

/// Which clusterer, as chosen on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ClustererKind {
    /// Particle swarm optimisation of eq. 6 (paper eq. 5).
    Pso,
    /// Genetic algorithm on eq. 6.
    Ga,
    /// k-means (Lloyd, k-means++ seeding), the baseline the paper argues against.
    Kmeans,
}

impl std::fmt::Display for ClustererKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ClustererKind::Pso => "pso",
            ClustererKind::Ga => "ga",
            ClustererKind::Kmeans => "kmeans",
        })
    }
}

impl std::str::FromStr for ClustererKind {
    type Err = crate::Error;

    /// `pso`, `ga` or `kmeans`; the error lists the choices.
    fn from_str(s: &str) -> crate::Result<ClustererKind> {
        [ClustererKind::Pso, ClustererKind::Ga, ClustererKind::Kmeans]
            .into_iter()
            .find(|k| k.to_string() == s)
            .ok_or_else(|| {
                crate::Error::Config(format!(
                    "unknown clusterer {s:?}; the clusterers are: pso, ga, kmeans"
                ))
            })
    }
}

/// The features of `r` distinct random samples (drawn without replacement; all of them if
/// there are fewer): the starting point of the evolutionary clusterers.
pub(crate) fn random_centres(feats: &[Feature], r: usize, rng: &mut Rng) -> Vec<Feature> {
    rand::seq::index::sample(rng, feats.len(), r.min(feats.len()))
        .into_iter()
        .map(|i| feats[i])
        .collect()
}

/// The nearest-centre assignment of every sample.
pub fn assign(feats: &[Feature], centres: &[Feature], circ: bool) -> Vec<usize> {
    feats
        .iter()
        .map(|x| fitness::nearest(x, centres, circ).0)
        .collect()
}
