//! k-means (Lloyd's iterations, k-means++ seeding): the baseline the paper argues against.
//! It minimises the compactness term of eq. 6 (squared) and ignores the labels.

use super::fitness::{Scratch, dist2, nearest, nearest_all};
use super::{ClusterData, Clusterer};
use crate::Rng;
use crate::features::{FEAT_DIM, Feature};
use rand::Rng as _;

/// k-means parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KMeans {
    /// Largest number of Lloyd iterations.
    pub max_iterations: usize,
}

impl Default for KMeans {
    fn default() -> Self {
        KMeans { max_iterations: 30 }
    }
}

impl Clusterer for KMeans {
    fn name(&self) -> &'static str {
        "kmeans"
    }

    fn cluster(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature> {
        let feats = data.feats;
        // k-means++ seeding
        let mut centres = vec![feats[rng.random_range(0..feats.len())]];
        let mut d2: Vec<f32> = feats.iter().map(|x| dist2(x, &centres[0])).collect();
        while centres.len() < data.r {
            let total: f32 = d2.iter().sum();
            let next = if total <= 0.0 {
                feats[rng.random_range(0..feats.len())]
            } else {
                let mut t = rng.random::<f32>() * total;
                let mut pick = feats.len() - 1;
                for (i, &d) in d2.iter().enumerate() {
                    t -= d;
                    if t <= 0.0 {
                        pick = i;
                        break;
                    }
                }
                feats[pick]
            };
            for (d, x) in d2.iter_mut().zip(feats) {
                *d = d.min(dist2(x, &next));
            }
            centres.push(next);
        }
        lloyd(feats, &mut centres, self.max_iterations);
        centres
    }
}

/// Lloyd's iterations from the given centres (at most `iterations`, until no sample
/// changes cluster). Empty clusters move to the sample farthest from its centre.
pub fn lloyd(feats: &[Feature], centres: &mut [Feature], iterations: usize) {
    let r = centres.len();
    let mut assign = vec![usize::MAX; feats.len()];
    let mut sums = vec![[0.0f64; FEAT_DIM]; r];
    let mut counts = vec![0usize; r];
    let mut scratch = Scratch::default();
    for _ in 0..iterations {
        let mut changed = false;
        let (near, _) = nearest_all(feats, centres, &mut scratch);
        for (a, &j) in assign.iter_mut().zip(near) {
            let j = j as usize;
            if *a != j {
                *a = j;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        sums.iter_mut().for_each(|s| *s = [0.0; FEAT_DIM]);
        counts.iter_mut().for_each(|c| *c = 0);
        for (&a, x) in assign.iter().zip(feats) {
            counts[a] += 1;
            for d in 0..FEAT_DIM {
                sums[a][d] += x[d] as f64;
            }
        }
        for j in 0..r {
            if counts[j] > 0 {
                centres[j] = std::array::from_fn(|d| (sums[j][d] / counts[j] as f64) as f32);
            } else {
                // empty cluster: move it to the sample farthest from its centre
                let far = feats
                    .iter()
                    .enumerate()
                    .max_by(|a, b| {
                        nearest(a.1, &*centres)
                            .1
                            .total_cmp(&nearest(b.1, &*centres).1)
                    })
                    .map(|(i, _)| i)
                    .unwrap_or(0);
                centres[j] = feats[far];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fitness::FitnessWeights;
    use rand::SeedableRng;

    #[test]
    fn kmeans_finds_three_blobs() {
        let mut rng = Rng::seed_from_u64(9);
        let feats: Vec<Feature> = (0..300)
            .map(|i| [(i % 3) as f32 * 0.4 + rng.random_range(0.0..0.02); FEAT_DIM])
            .collect();
        let labels = vec![0.0; 300];
        let data = ClusterData {
            feats: &feats,
            labels: &labels,
            r: 3,
            weights: FitnessWeights::default(),
        };
        let mut c = KMeans::default().cluster(&data, &mut rng);
        c.sort_by(|a, b| a[0].total_cmp(&b[0]));
        for (j, cj) in c.iter().enumerate() {
            assert!((cj[0] - (j as f32 * 0.4 + 0.01)).abs() < 0.01, "{c:?}");
        }
    }
}
