//! The swarm of linear motion predictors, paper §6, eq. 10–11.
//!
//! State `X = (cx, cy, w, h)`, normalised by the frame size (so that the swarm cannot blow
//! up). Each predictor `i` is a 36-vector `P_i = (B0, B1, B2)`:
//!
//! `X_{t+1} = B0 + B1·X_t + B2·X_{t−1}`  (eq. 10; B0 is 4×1, B1 and B2 are 4×4)
//!
//! Every predictor keeps a running error `E_i` of its one-step predictions against the
//! observed states; its weight is `w_i = exp(−E_i / Ē)` (`Ē` the mean error: scale-free).
//! The swarm's prediction is the weight-averaged prediction. Then every predictor is pulled
//! towards the best one (eq. 11):
//!
//! `P_i(t+1) = P_i(t) + δ · (|w_i − w_best| / Σ_i w_i) · (P_best − P_i(t))`, `δ ~ U(0, 1)`
//!
//! Eq. 11 only contracts the swarm, so no new predictor is ever explored (docs/method.md §7);
//! `mutation` (off in the paper preset) perturbs the worst predictor each frame so the swarm
//! keeps exploring. Predictors start near constant velocity (`B1 = 2I`, `B2 = −I`, `B0 = 0`)
//! plus seeded noise. The prediction is clamped: centre inside the frame, and (a guard the
//! paper does not have, off in its preset) size change per frame within
//! `[1/max_scale_step, max_scale_step]`.

use crate::Rng;
use crate::geometry::BBox;
use crate::rng::normal;
use rand::Rng as _;

/// A normalised state `(cx/W, cy/H, w/W, h/H)`.
pub type State = [f32; 4];

/// Parameters of the swarm.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PredictorConfig {
    /// Number of predictors `K` (paper: 8).
    pub count: usize,
    /// Standard deviation of the initial noise on `B1`, `B2` (relative).
    pub init_noise: f32,
    /// Forgetting factor of the running error, 0..1 (higher remembers longer).
    pub error_memory: f32,
    /// Standard deviation of the mutation of the worst predictor each frame (0 = eq. 11 only).
    pub mutation: f32,
    /// Damping of the constant-velocity start: `B1 = (1+α)I`, `B2 = −αI` (1 = constant velocity).
    pub velocity_gain: f32,
    /// Largest size change of one prediction step (factor ≥ 1; 0 = no clamp, eq. 10 as
    /// written).
    pub max_scale_step: f32,
    /// Largest move of a prediction from the last box's centre, in the box's mean sides per
    /// frame (0 = no clamp). Applied by the tracker's motion stage, not the swarm: the
    /// swarm's state keeps eq. 10's prediction.
    pub max_step: f32,
}

impl Default for PredictorConfig {
    fn default() -> Self {
        PredictorConfig {
            count: 8,
            init_noise: 0.05,
            error_memory: 0.7,
            mutation: 0.0,
            velocity_gain: 1.0,
            max_scale_step: 1.1,
            max_step: 0.0,
        }
    }
}

/// One linear predictor (eq. 10): `P = (B0, B1, B2)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linear {
    pub b0: [f32; 4],
    pub b1: [[f32; 4]; 4],
    pub b2: [[f32; 4]; 4],
}

impl Linear {
    /// eq. 10.
    pub fn predict(&self, xt: &State, xt1: &State) -> State {
        std::array::from_fn(|r| {
            let mut v = self.b0[r];
            for c in 0..4 {
                v += self.b1[r][c] * xt[c] + self.b2[r][c] * xt1[c];
            }
            v
        })
    }

    fn as_slice_mut(&mut self) -> impl Iterator<Item = &mut f32> {
        self.b0
            .iter_mut()
            .chain(self.b1.iter_mut().flatten())
            .chain(self.b2.iter_mut().flatten())
    }

    fn as_slice(&self) -> impl Iterator<Item = &f32> {
        self.b0
            .iter()
            .chain(self.b1.iter().flatten())
            .chain(self.b2.iter().flatten())
    }
}

/// The swarm.
#[derive(Debug, Clone)]
pub struct PredictorSwarm {
    cfg: PredictorConfig,
    preds: Vec<Linear>,
    err: Vec<f32>,
    weights: Vec<f32>,
    /// Each predictor's last one-step prediction (for scoring against the next observation).
    last: Vec<State>,
    xt: State,
    xt1: State,
    width: f32,
    height: f32,
}

impl PredictorSwarm {
    /// A swarm started at the box `b` on a `width × height` frame.
    pub fn new(cfg: PredictorConfig, b: &BBox, width: u32, height: u32, rng: &mut Rng) -> Self {
        let a = cfg.velocity_gain;
        let preds: Vec<Linear> = (0..cfg.count.max(1))
            .map(|k| {
                let mut p = Linear {
                    b0: [0.0; 4],
                    b1: [[0.0; 4]; 4],
                    b2: [[0.0; 4]; 4],
                };
                for i in 0..4 {
                    p.b1[i][i] = 1.0 + a;
                    p.b2[i][i] = -a;
                }
                if k > 0 {
                    // predictor 0 stays exactly constant-velocity; the rest are perturbed
                    for i in 0..4 {
                        let e = cfg.init_noise * normal(rng);
                        p.b1[i][i] += e;
                        p.b2[i][i] -= e;
                    }
                }
                p
            })
            .collect();
        let w = width as f32;
        let h = height as f32;
        let x0 = [b.cx() / w, b.cy() / h, b.w / w, b.h / h];
        let n = preds.len();
        PredictorSwarm {
            cfg,
            preds,
            err: vec![0.0; n],
            weights: vec![1.0; n],
            last: vec![x0; n],
            xt: x0,
            xt1: x0,
            width: w,
            height: h,
        }
    }

    /// The predictors' weights (for inspection and tests).
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The predictors (for inspection and tests).
    pub fn predictors(&self) -> &[Linear] {
        &self.preds
    }

    /// Predict the box of the next frame (weight-averaged eq. 10), clamped to the frame.
    /// Also remembers each predictor's own prediction to score it at the next observation.
    pub fn predict(&mut self) -> BBox {
        let mut sum = [0.0f32; 4];
        let mut wsum = 0.0;
        for (k, p) in self.preds.iter().enumerate() {
            let x = p.predict(&self.xt, &self.xt1);
            self.last[k] = x;
            for i in 0..4 {
                sum[i] += self.weights[k] * x[i];
            }
            wsum += self.weights[k];
        }
        let x: State = std::array::from_fn(|i| sum[i] / wsum);
        self.to_box(&x)
    }

    fn to_box(&self, x: &State) -> BBox {
        // the size change per step within [1/s, s] (s = 0: as predicted, but positive)
        let s = self.cfg.max_scale_step;
        let lim = |v: f32, last: f32| {
            if s >= 1.0 {
                (v / last).clamp(1.0 / s, s) * last
            } else {
                v.max(1e-4)
            }
        };
        let (w, h) = (lim(x[2], self.xt[2]), lim(x[3], self.xt[3]));
        let (cx, cy) = (x[0].clamp(0.0, 1.0), x[1].clamp(0.0, 1.0));
        let (cx, cy) = if cx.is_finite() && cy.is_finite() {
            (cx, cy)
        } else {
            (self.xt[0], self.xt[1])
        };
        BBox::from_center(
            cx * self.width,
            cy * self.height,
            w * self.width,
            h * self.height,
        )
    }

    /// Restart the motion at the box `b` (a re-detection far from the track): position and
    /// size become `b`'s, the velocity zero; the predictors and their weights are kept.
    pub fn jump_to(&mut self, b: &BBox) {
        let x = [
            b.cx() / self.width,
            b.cy() / self.height,
            b.w / self.width,
            b.h / self.height,
        ];
        self.xt = x;
        self.xt1 = x;
        self.last.iter_mut().for_each(|l| *l = x);
    }

    /// Feed the observed box of this frame (`None` when the target was not found: the
    /// swarm then holds the last state and does not learn). Updates the errors, weights and
    /// predictors (eq. 11).
    pub fn observe(&mut self, b: Option<&BBox>, rng: &mut Rng) {
        let Some(b) = b else {
            // the last state held, its centre kept in the frame, and no velocity
            let mut x = self.xt;
            x[0] = x[0].clamp(0.0, 1.0);
            x[1] = x[1].clamp(0.0, 1.0);
            (self.xt, self.xt1) = (x, x);
            return;
        };
        let x = [
            b.cx() / self.width,
            b.cy() / self.height,
            b.w / self.width,
            b.h / self.height,
        ];
        let m = self.cfg.error_memory;
        for k in 0..self.preds.len() {
            let e: f32 = (0..4)
                .map(|i| (self.last[k][i] - x[i]).powi(2))
                .sum::<f32>()
                .sqrt();
            self.err[k] = m * self.err[k] + (1.0 - m) * e;
        }
        let mean = self.err.iter().sum::<f32>() / self.err.len() as f32 + 1e-9;
        for k in 0..self.preds.len() {
            self.weights[k] = (-self.err[k] / mean).exp();
        }
        let best = pull_towards_best(&mut self.preds, &self.weights, || rng.random());
        let p_best = self.preds[best];
        if self.cfg.mutation > 0.0 && self.preds.len() > 1 {
            let worst = argmin(&self.weights);
            if worst != best {
                let sigma = self.cfg.mutation;
                let mut p = p_best;
                for i in 0..4 {
                    let e = sigma * normal(rng);
                    p.b1[i][i] += e;
                    p.b2[i][i] -= e;
                }
                self.preds[worst] = p;
                self.err[worst] = self.err[best];
            }
        }
        self.xt1 = self.xt;
        self.xt = x;
    }
}

/// Eq. 11 for every predictor but the best (the one of highest weight, whose index is
/// returned): `P_i += δ_i · (|w_i − w_best| / Σ w) · (P_best − P_i)`, with `δ_i` drawn by
/// `delta` in the predictors' order.
pub fn pull_towards_best(
    preds: &mut [Linear],
    weights: &[f32],
    mut delta: impl FnMut() -> f32,
) -> usize {
    let wsum: f32 = weights.iter().sum();
    let best = argmax(weights);
    let (w_best, p_best) = (weights[best], preds[best]);
    for k in 0..preds.len() {
        if k == best {
            continue;
        }
        let pull = delta() * (weights[k] - w_best).abs() / wsum;
        for (pk, pb) in preds[k].as_slice_mut().zip(p_best.as_slice()) {
            *pk += pull * (pb - *pk);
        }
    }
    best
}

fn argmax(v: &[f32]) -> usize {
    v.iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0)
}

fn argmin(v: &[f32]) -> usize {
    v.iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i)
        .unwrap_or(0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A restart at a far box predicts that box (zero velocity), where learning the jump
    /// as an observation would overshoot by the jump.
    #[test]
    fn jump_to_restarts_the_motion() {
        let mut rng = Rng::seed_from_u64(12);
        let b = BBox::new(50.0, 60.0, 20.0, 30.0);
        let far = BBox::new(250.0, 160.0, 20.0, 30.0);
        let mut a = PredictorSwarm::new(PredictorConfig::default(), &b, 640, 480, &mut rng);
        let mut o = a.clone();
        a.predict();
        a.jump_to(&far);
        let p = a.predict();
        assert!(p.center_distance(&far) < 0.5, "{p} vs {far}");
        o.predict();
        o.observe(Some(&far), &mut rng);
        let q = o.predict();
        assert!(
            q.center_distance(&far) > 50.0,
            "observe() learns the jump: {q}"
        );
    }

    /// Constant-velocity motion: after a few frames the swarm predicts within a pixel.
    #[test]
    fn converges_on_constant_velocity() {
        let mut rng = Rng::seed_from_u64(11);
        let mut b = BBox::new(50.0, 60.0, 20.0, 30.0);
        let cfg = PredictorConfig {
            init_noise: 0.2,
            ..Default::default()
        };
        let mut s = PredictorSwarm::new(cfg, &b, 640, 480, &mut rng);
        let mut last_err = f32::INFINITY;
        for t in 0..30 {
            let p = s.predict();
            b.x += 4.0;
            b.y += 2.0;
            last_err = p.center_distance(&b);
            if t == 0 {
                assert!(last_err > 3.0, "first step cannot know the velocity");
            }
            s.observe(Some(&b), &mut rng);
            if t == 2 {
                // the weights single out the good predictors: w = exp(−E/Ē), so the
                // predictor of least running error weighs most, and they are not all equal
                let (w, e) = (s.weights(), &s.err);
                let mean = e.iter().sum::<f32>() / e.len() as f32 + 1e-9;
                for k in 0..w.len() {
                    let want = (-e[k] / mean).exp();
                    assert!((w[k] - want).abs() < 1e-6, "w[{k}] = {} vs {want}", w[k]);
                }
                assert_eq!(argmax(w), argmin(e), "{w:?} {e:?}");
                let (lo, hi) = (
                    w.iter().cloned().fold(f32::INFINITY, f32::min),
                    w.iter().cloned().fold(0.0, f32::max),
                );
                assert!(
                    hi > WEIGHT_SPREAD * lo,
                    "weights after 3 frames: {w:?} (max/min {})",
                    hi / lo
                );
            }
        }
        assert!(last_err < 1.0, "error after 30 frames {last_err}");
    }

    /// The ratio of the largest to the smallest weight after 3 frames of constant velocity
    /// (measured 2.05).
    const WEIGHT_SPREAD: f32 = 1.9;

    /// eq. 11 pulls every predictor towards the best: the swarm's spread shrinks.
    #[test]
    fn eq11_contracts_towards_best() {
        let mut rng = Rng::seed_from_u64(2);
        let mut b = BBox::new(100.0, 100.0, 20.0, 20.0);
        let cfg = PredictorConfig {
            init_noise: 0.3,
            ..Default::default()
        };
        let mut s = PredictorSwarm::new(cfg, &b, 640, 480, &mut rng);
        let spread = |s: &PredictorSwarm| {
            let p = s.predictors();
            let m: f32 = p.iter().map(|q| q.b1[0][0]).sum::<f32>() / p.len() as f32;
            p.iter().map(|q| (q.b1[0][0] - m).powi(2)).sum::<f32>()
        };
        let s0 = spread(&s);
        for _ in 0..40 {
            s.predict();
            b.x += 3.0;
            s.observe(Some(&b), &mut rng);
        }
        assert!(spread(&s) < 0.5 * s0, "{} vs {s0}", spread(&s));
    }

    #[test]
    fn prediction_stays_in_frame() {
        let mut rng = Rng::seed_from_u64(4);
        let mut b = BBox::new(600.0, 10.0, 20.0, 20.0);
        let mut s = PredictorSwarm::new(PredictorConfig::default(), &b, 640, 480, &mut rng);
        for _ in 0..20 {
            b.x += 30.0;
            s.observe(Some(&b), &mut rng);
            let p = s.predict();
            assert!(p.cx() <= 640.0 && p.cx() >= 0.0);
        }
    }
}
