//! k-means (Lloyd's iterations, k-means++ seeding): the baseline the paper argues against.
//! It minimises the compactness term of eq. 6 (squared) and ignores the labels.

use super::fitness::{Scratch, dist2, nearest, nearest_all};
use super::{ClusterData, Clusterer};
use crate::Rng;
use crate::features::{FEAT_DIM, Feature, HUE};
use rand::Rng as _;

/// k-means parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct KMeans {
    /// Largest number of Lloyd iterations.
    pub max_iterations: usize,
    /// Runs from independent k-means++ seedings; the one of least within-cluster sum of
    /// squares is kept (1: a single run). More runs make the model depend less on the seed.
    pub restarts: usize,
}

impl Default for KMeans {
    fn default() -> Self {
        KMeans {
            max_iterations: 100,
            restarts: 1,
        }
    }
}

impl Clusterer for KMeans {
    fn name(&self) -> &'static str {
        "kmeans"
    }

    fn cluster(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature> {
        let mut best: Option<(f64, Vec<Feature>)> = None;
        for _ in 0..self.restarts.max(1) {
            let c = self.cluster_once(data, rng);
            let mut scratch = Scratch::default();
            let (_, d2) = nearest_all(data.feats, &c, data.circular_hue, &mut scratch);
            let sse: f64 = d2.iter().map(|&d| d as f64).sum();
            if best.as_ref().is_none_or(|(b, _)| sse < *b) {
                best = Some((sse, c));
            }
        }
        best.expect("at least one run").1
    }
}

impl KMeans {
    /// One k-means++ seeding and Lloyd's iterations from it.
    fn cluster_once(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature> {
        let feats = data.feats;
        // k-means++ seeding
        let mut centres = vec![feats[rng.random_range(0..feats.len())]];
        let mut d2: Vec<f32> = feats
            .iter()
            .map(|x| dist2(x, &centres[0], data.circular_hue))
            .collect();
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
                *d = d.min(dist2(x, &next, data.circular_hue));
            }
            centres.push(next);
        }
        lloyd(feats, &mut centres, self.max_iterations, data.circular_hue);
        centres
    }
}

/// Lloyd's iterations from the given centres (at most `iterations`, until no sample
/// changes cluster). Empty clusters move to the sample farthest from its centre.
pub fn lloyd(feats: &[Feature], centres: &mut [Feature], iterations: usize, circ: bool) {
    let r = centres.len();
    let mut assign = vec![usize::MAX; feats.len()];
    let mut sums = vec![[0.0f64; FEAT_DIM]; r];
    let mut counts = vec![0usize; r];
    let mut hue_cs = vec![(0.0f64, 0.0f64); r];
    let mut scratch = Scratch::default();
    for _ in 0..iterations {
        let mut changed = false;
        let (near, _) = nearest_all(feats, centres, circ, &mut scratch);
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
        hue_cs.iter_mut().for_each(|c| *c = (0.0, 0.0));
        for (&a, x) in assign.iter().zip(feats) {
            counts[a] += 1;
            for d in 0..FEAT_DIM {
                sums[a][d] += x[d] as f64;
            }
            if circ {
                // the circular mean of hue: the angle of the summed unit vectors
                let t = std::f64::consts::TAU * x[HUE] as f64;
                hue_cs[a].0 += t.cos();
                hue_cs[a].1 += t.sin();
            }
        }
        for j in 0..r {
            if counts[j] > 0 {
                centres[j] = std::array::from_fn(|d| (sums[j][d] / counts[j] as f64) as f32);
                if circ {
                    let (c, s) = hue_cs[j];
                    centres[j][HUE] = (s.atan2(c) / std::f64::consts::TAU).rem_euclid(1.0) as f32;
                }
            } else {
                // empty cluster: move it to the sample farthest from its centre
                let far = feats
                    .iter()
                    .enumerate()
                    .max_by(|a, b| {
                        nearest(a.1, &*centres, circ)
                            .1
                            .total_cmp(&nearest(b.1, &*centres, circ).1)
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

    /// With circular hue a cluster of reds on both sides of 0 keeps its centre at red (not
    /// at the cyan half-way along the line), and samples at 0.02 and 0.98 are one cluster.
    #[test]
    fn circular_hue_centres_and_assignment() {
        let reds: Vec<Feature> = [0.01f32, 0.03, 0.97, 0.99]
            .iter()
            .map(|&h| [0.5, 0.5, 0.5, h, 0.5, 0.5])
            .collect();
        let mut c = vec![[0.5, 0.5, 0.5, 0.02, 0.5, 0.5]];
        lloyd(&reds, &mut c, 5, true);
        let h = c[0][HUE];
        assert!(!(0.005..=0.995).contains(&h), "circular mean {h}");
        let mut line = vec![[0.5, 0.5, 0.5, 0.02, 0.5, 0.5]];
        lloyd(&reds, &mut line, 5, false);
        assert!(
            (line[0][HUE] - 0.5).abs() < 1e-6,
            "line mean {}",
            line[0][HUE]
        );
        let two = [
            [0.5, 0.5, 0.5, 0.02, 0.5, 0.5],
            [0.5, 0.5, 0.5, 0.6, 0.5, 0.5],
        ];
        let near_red = [0.5, 0.5, 0.5, 0.98, 0.5, 0.5];
        assert_eq!(nearest(&near_red, &two, true).0, 0);
        assert_eq!(nearest(&near_red, &two, false).0, 1);
    }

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
            circular_hue: false,
        };
        let mut c = KMeans::default().cluster(&data, &mut rng);
        c.sort_by(|a, b| a[0].total_cmp(&b[0]));
        for (j, cj) in c.iter().enumerate() {
            assert!((cj[0] - (j as f32 * 0.4 + 0.01)).abs() < 0.01, "{c:?}");
        }
    }
}
