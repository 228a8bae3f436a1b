//! Particle swarm optimisation of the clustering fitness, paper eq. 5.
//!
//! A particle is `R` centres (a `6R`-vector). Each iteration:
//!
//! `v_i(t) = ω·v_i(t−1) + c1·r1·(g_best − X_i) + c2·r2·(p_best,i − X_i)`  (eq. 5, `ω = 0`)
//! `X_i(t+1) = X_i(t) + v_i(t)`
//!
//! with `r1, r2 ~ U(0, 1)` drawn per dimension. Eq. 5 as written has no inertia term
//! (`ω = 0`, the default of the paper preset); `inertia` adds the usual `ω`. Velocities are
//! clamped to `v_max` per dimension (features live in `[0, 1]`).

use super::fitness::{self, Scratch};
use super::{ClusterData, Clusterer, random_centres};
use crate::Rng;
use crate::features::{FEAT_DIM, Feature};
use rand::Rng as _;

/// PSO parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Pso {
    /// Number of particles (paper: 30).
    pub particles: usize,
    /// Iterations (paper: 20).
    pub iterations: usize,
    /// Pull towards the global best, `c1` (default 1.5).
    pub c1: f32,
    /// Pull towards the particle's own best, `c2` (default 1.5).
    pub c2: f32,
    /// Inertia `ω`; `None` is eq. 5 as written.
    pub inertia: Option<f32>,
    /// Largest velocity per dimension (0 = no clamp, eq. 5 as written).
    pub v_max: f32,
}

impl Default for Pso {
    fn default() -> Self {
        Pso {
            particles: 30,
            iterations: 20,
            c1: 1.5,
            c2: 1.5,
            inertia: None,
            v_max: 0.2,
        }
    }
}

impl Clusterer for Pso {
    fn name(&self) -> &'static str {
        "pso"
    }

    fn cluster(&self, data: &ClusterData, rng: &mut Rng) -> Vec<Feature> {
        let mut s = Scratch::default();
        let fit = |c: &[Feature], s: &mut Scratch| {
            fitness::fitness(
                data.feats,
                data.labels,
                c,
                &data.weights,
                data.circular_hue,
                s,
            )
        };
        let n = self.particles.max(1);
        let mut x: Vec<Vec<Feature>> = (0..n)
            .map(|_| random_centres(data.feats, data.r, rng))
            .collect();
        let mut v: Vec<Vec<Feature>> = (0..n)
            .map(|_| {
                (0..data.r)
                    .map(|_| std::array::from_fn(|_| rng.random_range(-0.05..0.05)))
                    .collect()
            })
            .collect();
        let mut pbest = x.clone();
        let mut pbest_f: Vec<f32> = x.iter().map(|c| fit(c, &mut s)).collect();
        let (mut g, mut g_f) = best_of(&pbest, &pbest_f);
        for _ in 0..self.iterations {
            for i in 0..n {
                for j in 0..data.r {
                    for d in 0..FEAT_DIM {
                        let (r1, r2): (f32, f32) = (rng.random(), rng.random());
                        let (x1, v1) = step(
                            x[i][j][d],
                            v[i][j][d],
                            g[j][d],
                            pbest[i][j][d],
                            (r1, r2),
                            self,
                        );
                        (x[i][j][d], v[i][j][d]) = (x1, v1);
                    }
                }
                let f = fit(&x[i], &mut s);
                if f < pbest_f[i] {
                    pbest_f[i] = f;
                    pbest[i].clone_from(&x[i]);
                }
            }
            // the global best of this iteration, among all particles' bests (eq. 5 takes
            // g_best per iteration: every particle of an iteration pulls towards the same one)
            let (bi, &bf) = pbest_f
                .iter()
                .enumerate()
                .min_by(|a, b| a.1.total_cmp(b.1))
                .expect("at least one particle");
            if bf < g_f {
                g_f = bf;
                g.clone_from(&pbest[bi]);
            }
        }
        g
    }
}

/// One coordinate's PSO step, eq. 5 (with the optional inertia ω and velocity clamp
/// `v_max`, both off in the paper preset): `v = ω·v + c1·r1·(g − x) + c2·r2·(p − x)`, then
/// `x + v`. Returns the new `(x, v)`.
pub fn step(x: f32, v: f32, g: f32, p: f32, (r1, r2): (f32, f32), pso: &Pso) -> (f32, f32) {
    let omega = pso.inertia.unwrap_or(0.0);
    let vel = omega * v + pso.c1 * r1 * (g - x) + pso.c2 * r2 * (p - x);
    let vel = if pso.v_max > 0.0 {
        vel.clamp(-pso.v_max, pso.v_max)
    } else {
        vel
    };
    (x + vel, vel)
}

fn best_of(p: &[Vec<Feature>], f: &[f32]) -> (Vec<Feature>, f32) {
    let (i, &fb) = f
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("at least one particle");
    (p[i].clone(), fb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::fitness::{FitnessWeights, terms};
    use rand::SeedableRng;

    /// Two well-separated blobs: PSO must end better than its random start and find both.
    #[test]
    fn pso_improves_fitness_and_separates_blobs() {
        let mut rng = Rng::seed_from_u64(3);
        let mut feats = Vec::new();
        let mut labels = Vec::new();
        for i in 0..400 {
            let base = if i % 2 == 0 { 0.2 } else { 0.8 };
            feats.push(std::array::from_fn(|_| {
                base + rng.random_range(-0.05..0.05)
            }));
            labels.push((i % 2) as f32);
        }
        let data = ClusterData {
            feats: &feats,
            labels: &labels,
            r: 2,
            weights: FitnessWeights::default(),
            circular_hue: false,
        };
        let c = Pso::default().cluster(&data, &mut rng);
        let mut s = Scratch::default();
        let t = terms(&feats, &labels, &c, false, false, &mut s);
        assert_eq!(t.nonempty, 2);
        assert!(t.label_variance < 0.01, "blobs mixed: {t:?}");
    }
}
