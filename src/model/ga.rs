//! A genetic algorithm on the clustering fitness of eq. 6 (paper §4.3).
//!
//! Chromosome: `R` centres. Each generation: parents by tournament (fitness-based
//! selection), uniform crossover at the granularity of whole centres, Gaussian mutation of
//! single genes; the next population is the best of parents, offspring and mutants together
//! (the paper's wording), which keeps the elite.

use super::fitness::{self, Scratch};
use super::{ClusterData, Clusterer, random_centres};
use crate::Rng;
use crate::features::{FEAT_DIM, Feature};
use crate::rng::normal;
use rand::Rng as _;

/// GA parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Ga {
    /// Population size (default 30, as the PSO's particles).
    pub population: usize,
    /// Generations (default 20).
    pub generations: usize,
    /// Probability that a pair of parents is crossed (else copied).
    pub crossover_rate: f32,
    /// Probability that a gene (one coordinate of one centre) is mutated.
    pub mutation_rate: f32,
    /// Standard deviation of a mutation.
    pub mutation_sigma: f32,
    /// Tournament size of the selection.
    pub tournament: usize,
}

impl Default for Ga {
    fn default() -> Self {
        Ga {
            population: 30,
            generations: 20,
            crossover_rate: 0.9,
            mutation_rate: 0.05,
            mutation_sigma: 0.05,
            tournament: 3,
        }
    }
}

impl Clusterer for Ga {
    fn name(&self) -> &'static str {
        "ga"
    }

    fn cluster(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature> {
        let mut s = Scratch::default();
        let n = self.population.max(2);
        let mut pop: Vec<(Vec<Feature>, f32)> = (0..n)
            .map(|_| {
                let c = random_centres(data.feats, data.r, rng);
                let f = fitness::fitness(
                    data.feats,
                    data.labels,
                    &c,
                    &data.weights,
                    data.circular_hue,
                    &mut s,
                );
                (c, f)
            })
            .collect();
        for _ in 0..self.generations {
            let mut next: Vec<(Vec<Feature>, f32)> = Vec::with_capacity(2 * n);
            while next.len() < n {
                let a = self.select(&pop, rng);
                let b = self.select(&pop, rng);
                let mut child = pop[a].0.clone();
                if rng.random::<f32>() < self.crossover_rate {
                    for (j, c) in child.iter_mut().enumerate() {
                        if rng.random::<bool>() {
                            *c = pop[b].0[j];
                        }
                    }
                }
                for c in child.iter_mut() {
                    for d in 0..FEAT_DIM {
                        if rng.random::<f32>() < self.mutation_rate {
                            c[d] += self.mutation_sigma * normal(rng);
                        }
                    }
                }
                let f = fitness::fitness(
                    data.feats,
                    data.labels,
                    &child,
                    &data.weights,
                    data.circular_hue,
                    &mut s,
                );
                next.push((child, f));
            }
            pop.append(&mut next);
            pop.sort_by(|a, b| a.1.total_cmp(&b.1));
            pop.truncate(n);
        }
        pop.swap_remove(0).0
    }
}

impl Ga {
    fn select(&self, pop: &[(Vec<Feature>, f32)], rng: &mut Rng) -> usize {
        let mut best = rng.random_range(0..pop.len());
        for _ in 1..self.tournament.max(1) {
            let c = rng.random_range(0..pop.len());
            if pop[c].1 < pop[best].1 {
                best = c;
            }
        }
        best
    }
}

/// A standard normal draw (Box–Muller), so no extra crate is needed for one distribution.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fitness::FitnessWeights;
    use rand::SeedableRng;

    /// How far, in units of its fitness, the generations improve on the chromosome the GA
    /// returns without any (measured 4.2: -0.276 to -1.437).
    const GA_GAIN: f32 = 4.0;

    #[test]
    fn ga_is_elitist_and_beats_random_start() {
        let mut rng = Rng::seed_from_u64(5);
        let feats: Vec<Feature> = (0..300)
            .map(|i| [(i % 3) as f32 * 0.4 + rng.random_range(0.0..0.05); FEAT_DIM])
            .collect();
        let labels: Vec<f32> = (0..300)
            .map(|i| if i % 3 == 0 { 1.0 } else { 0.0 })
            .collect();
        let data = ClusterData {
            feats: &feats,
            labels: &labels,
            r: 3,
            weights: FitnessWeights::default(),
            circular_hue: false,
        };
        let mut s = Scratch::default();
        let mut r0 = Rng::seed_from_u64(5);
        let start = random_centres(&feats, 3, &mut r0);
        let f0 = fitness::fitness(
            &feats,
            &labels,
            &start,
            &data.weights,
            data.circular_hue,
            &mut s,
        );
        // the same draws with no generation: a chromosome of the initial population
        let initial = Ga {
            generations: 0,
            ..Ga::default()
        }
        .cluster(&data, &mut rng.clone());
        let best = Ga::default().cluster(&data, &mut rng);
        let mut fit = |c: &[Feature]| {
            fitness::fitness(&feats, &labels, c, &data.weights, data.circular_hue, &mut s)
        };
        let (fi, f1) = (fit(&initial), fit(&best));
        assert!(f1 <= f0, "{f1} > {f0}");
        // the generations improve on it (lower is better)
        assert!(
            f1 < fi - GA_GAIN * fi.abs(),
            "{f1} vs {fi}: the generations did nothing"
        );
        let t = fitness::terms(&feats, &labels, &best, false, false, &mut s);
        assert_eq!(t.nonempty, 3, "{t:?}");
    }
}
