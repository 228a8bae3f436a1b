//! The locally linear neuro-fuzzy model, paper §5–6, eq. 7–9 — CPU twin of
//! `shaders/llnf.wgsl`.
//!
//! One rule (neuron) per non-empty cluster `r`:
//!
//! - eq. 7, the rule's linear consequent: `A_r(x) = a_r · x + a_0r`
//! - eq. 8, its validity: `w_r(x) = exp(−(x − c_r)ᵀ Σ_r⁻¹ (x − c_r))`, `Σ_r` diagonal
//! - eq. 9, the output: `y(x) = Σ_r w_r A_r / Σ_r w_r`
//!
//! Built from a clustering (§6): `c_r` is the cluster centre; `Σ_r[i]` the square of the
//! largest distance along dimension `i` from the centre within the cluster (or of a
//! quantile of those distances, see [`SigmaMode`]), floored so that no entry is zero;
//! `a_r = 0` and `a_0r` the mean label of the cluster. Non-zero `a_r` (the paper's "it is
//! always possible to turn those coefficients on") are evaluated by both twins, but no
//! clusterer sets them: a least-squares fit was measured no better and removed.
//!
//! Guards: the sum is evaluated as `exp(−(q_r − q_min))` so that it never underflows, which
//! is eq. 9 exactly; and when even the nearest rule is far (`q_min >` [`Q_FAR`], i.e. every
//! `w_r < e^−Q_FAR`) the point is far from every centre and the output is 0 (background).

use crate::features::{FEAT_DIM, Feature, HUE, wrap_hue};

mod soa;
pub use soa::LlnfSoa;

/// Beyond this Mahalanobis distance of the nearest rule, `Σ w_r → 0`: the output is 0.
/// The same constant in `shaders/llnf.wgsl` (tests/shaders.rs compares the two).
pub const Q_FAR: f32 = 60.0;

/// A rule whose distance exceeds the nearest one's by more than this weighs less than
/// `e^−17 ≈ 4.1·10⁻⁸` of the nearest (weight 1): under half an ulp of the weight sum (≥ 1),
/// so leaving it out does not change that sum, and changes the output by at most
/// `R · 4.1·10⁻⁸`. Left out (the GPU skips its `exp`; the CPU, which computes every rule's
/// weight at once, gives it an exact 0). Keep in sync with `shaders/llnf.wgsl`.
pub const Q_SKIP: f32 = 17.0;

/// Most rules a model may have (the clusters' upper bound). The same as `MAX_RULES`
/// in `shaders/llnf.wgsl`.
pub const MAX_RULES: usize = 64;

/// How each rule's Σ is set from the cluster's spread.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum SigmaMode {
    /// The paper: square of the largest deviation in the cluster.
    Max,
    /// Square of the given quantile (0..1) of the absolute deviations.
    Quantile(f32),
}

/// One rule. Keep in sync with `struct Rule` in `shaders/llnf.wgsl` (see `evaluator::gpu`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rule {
    /// Centre `c_r`.
    pub centre: Feature,
    /// Diagonal of `Σ_r⁻¹`.
    pub inv_var: Feature,
    /// Slope `a_r`.
    pub a: Feature,
    /// Offset `a_0r`.
    pub a0: f32,
}

/// The model: its rules.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Llnf {
    pub rules: Vec<Rule>,
    /// Hue (dimension [`HUE`]) is circular: its differences from the centres are taken on
    /// the circle ([`wrap_hue`]), as the features' [`crate::features::HueMode::Circular`]
    /// mean is.
    pub circular_hue: bool,
}

impl Llnf {
    /// eq. 7–9 at one feature vector, with the guards of the module docs.
    /// Twin of `llnf_eval` in `shaders/llnf.wgsl`.
    pub fn eval(&self, x: &Feature) -> f32 {
        let mut q = [0.0f32; MAX_RULES];
        let mut q_min = f32::INFINITY;
        // Pass 1: Mahalanobis distances, nearest rule.
        for (k, r) in self.rules.iter().enumerate().take(MAX_RULES) {
            q[k] = mahalanobis(x, r, self.circular_hue);
            q_min = q_min.min(q[k]);
        }
        if self.rules.is_empty() || q_min > Q_FAR {
            return 0.0;
        }
        // Pass 2: normalised weighted sum (eq. 9). Rules with q − q_min > Q_SKIP weigh
        // below e^−17 of the nearest one: under f32 resolution of the sum, left out. The
        // sums run in LANES interleaved partial sums (rule k into lane k mod LANES), folded
        // in lane order: the order of the vectorised twin `LlnfSoa::eval`.
        let mut num = [0.0f32; LANES];
        let mut den = [0.0f32; LANES];
        for (k, r) in self.rules.iter().enumerate().take(MAX_RULES) {
            let w = weight(q[k] - q_min);
            let mut a = r.a0;
            for i in 0..FEAT_DIM {
                a += r.a[i] * x[i];
            }
            num[k % LANES] += w * a;
            den[k % LANES] += w;
        }
        fold(&num) / fold(&den)
    }

    /// Build the model from a clustering (§6).
    ///
    /// `centres`: cluster centres; `assign[i]`: cluster of sample `i`; `labels[i]` in {0, 1}.
    /// Empty clusters give no rule. `sigma_floor` is the smallest standard deviation allowed
    /// along any dimension.
    pub fn from_clusters(
        feats: &[Feature],
        labels: &[f32],
        centres: &[Feature],
        assign: &[usize],
        sigma: SigmaMode,
        sigma_floor: f32,
        circular_hue: bool,
    ) -> Llnf {
        let r_count = centres.len();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); r_count];
        for (i, &a) in assign.iter().enumerate() {
            members[a].push(i);
        }
        let mut rules = Vec::new();
        let mut devs: Vec<f32> = Vec::new();
        for (r, m) in members.iter().enumerate() {
            if m.is_empty() {
                continue;
            }
            let c = centres[r];
            let mut inv_var = [0.0; FEAT_DIM];
            for d in 0..FEAT_DIM {
                devs.clear();
                let circ = circular_hue && d == HUE;
                devs.extend(m.iter().map(|&i| {
                    let t = feats[i][d] - c[d];
                    (if circ { wrap_hue(t) } else { t }).abs()
                }));
                let spread = match sigma {
                    SigmaMode::Max => devs.iter().cloned().fold(0.0, f32::max),
                    SigmaMode::Quantile(q) => quantile(&mut devs, q),
                };
                let s = spread.max(sigma_floor);
                inv_var[d] = 1.0 / (s * s);
            }
            let a0 = m.iter().map(|&i| labels[i]).sum::<f32>() / m.len() as f32;
            rules.push(Rule {
                centre: c,
                inv_var,
                a: [0.0; FEAT_DIM],
                a0,
            });
        }
        Llnf {
            rules,
            circular_hue,
        }
    }
}

/// Partial sums per lane in the second pass of eq. 9 (a multiple of every vector width
/// used: the baseline's 4, AVX2's 8).
const LANES: usize = 8;

/// Lanes summed pairwise, `((v0 + v1) + (v2 + v3)) + ((v4 + v5) + (v6 + v7))`: a fixed
/// order (the reference's too) with a short dependency chain.
#[inline(always)]
fn fold(v: &[f32; LANES]) -> f32 {
    ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]))
}

/// eq. 8's validity relative to the nearest rule, `e^−(q − q_min)`, and an exact 0 beyond
/// [`Q_SKIP`]. Branch-free (it vectorises).
#[inline(always)]
fn weight(t: f32) -> f32 {
    let e = exp_neg(if t < Q_SKIP { t } else { Q_SKIP });
    if t <= Q_SKIP { e } else { 0.0 }
}

/// `e^−t` for `0 ≤ t ≤ Q_SKIP`, within 2 ulp (checked against f64 in a test), in plain
/// f32 operations that vectorise and give the same bits on every x86-64 and any vector
/// width: `t = n·ln 2 + r` with `n` rounded to nearest (Cody–Waite: `ln 2` in two parts,
/// the first exact in `n·C1`), `e^−r` by its Taylor series to degree 7 (`|r| ≤ ln 2 / 2`:
/// truncation under 6·10⁻⁹), times `2^−n` built in the exponent bits.
#[inline(always)]
pub fn exp_neg(t: f32) -> f32 {
    const ROUND: f32 = 12_582_912.0; // 1.5·2²³: adding and subtracting it rounds to integer
    const C1: f32 = f32::from_bits(0x3f31_8000); // 0.693359375, ln 2 to 9 bits: n·C1 exact
    const C2: f32 = -2.121_944_4e-4; // ln 2 − C1
    let big = t * std::f32::consts::LOG2_E + ROUND;
    let n = big - ROUND;
    // n's integer value is in `big`'s low mantissa bits: 2^−n's exponent field is
    // 127 − n = 127 + bits(ROUND) − bits(big) (no float-to-int conversion: it vectorises)
    let scale = f32::from_bits(
        (127u32 + ROUND.to_bits())
            .wrapping_sub(big.to_bits())
            .wrapping_shl(23),
    );
    let x = -((t - n * C1) - n * C2);
    let p = 1.0
        + x * (1.0
            + x * (0.5
                + x * (1.0 / 6.0
                    + x * (1.0 / 24.0
                        + x * (1.0 / 120.0 + x * (1.0 / 720.0 + x * (1.0 / 5040.0)))))));
    p * scale
}

/// `(x − c)ᵀ Σ⁻¹ (x − c)` for a diagonal Σ.
#[inline]
pub fn mahalanobis(x: &Feature, r: &Rule, circular_hue: bool) -> f32 {
    let mut q = 0.0f32;
    for i in 0..FEAT_DIM {
        let t = x[i] - r.centre[i];
        let t = if circular_hue && i == HUE {
            wrap_hue(t)
        } else {
            t
        };
        q += t * t * r.inv_var[i];
    }
    q
}

/// The `q`-quantile (nearest rank) of `v`; reorders `v`.
fn quantile(v: &mut [f32], q: f32) -> f32 {
    if v.is_empty() {
        return 0.0;
    }
    let k = ((q.clamp(0.0, 1.0) * (v.len() - 1) as f32).round() as usize).min(v.len() - 1);
    let (_, kth, _) = v.select_nth_unstable_by(k, |a, b| a.total_cmp(b));
    *kth
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rule(c: f32, var: f32, a0: f32) -> Rule {
        Rule {
            centre: [c; FEAT_DIM],
            inv_var: [1.0 / var; FEAT_DIM],
            a: [0.0; FEAT_DIM],
            a0,
        }
    }

    /// eq. 8–9 by hand: two rules at 0 and 1 (var 1), labels 0 and 1, x = 0.25 in every
    /// dimension: q0 = 6·0.0625 = 0.375, q1 = 6·0.5625 = 3.375;
    /// y = e^−3.375 / (e^−0.375 + e^−3.375) = 1 / (1 + e^3).
    #[test]
    fn eq9_by_hand() {
        let m = Llnf {
            rules: vec![rule(0.0, 1.0, 0.0), rule(1.0, 1.0, 1.0)],
            ..Default::default()
        };
        let y = m.eval(&[0.25; FEAT_DIM]);
        let want = 1.0 / (1.0 + 3.0f32.exp());
        assert!((y - want).abs() < 1e-6, "{y} vs {want}");
        // midway: exactly 0.5
        assert!((m.eval(&[0.5; FEAT_DIM]) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn eq7_linear_consequent() {
        let mut r = rule(0.0, 1.0, 0.1);
        r.a[0] = 2.0;
        let m = Llnf {
            rules: vec![r],
            ..Default::default()
        };
        let mut x = [0.0; FEAT_DIM];
        x[0] = 0.2;
        assert!((m.eval(&x) - 0.5).abs() < 1e-6);
    }

    #[test]
    fn guards_far_point_and_empty_model() {
        let m = Llnf {
            rules: vec![rule(0.0, 1e-4, 1.0)],
            ..Default::default()
        };
        // q = 6 · 1 / 1e-4 = 60000 > Q_FAR: background, not NaN
        assert_eq!(m.eval(&[1.0; FEAT_DIM]), 0.0);
        assert_eq!(Llnf::default().eval(&[0.0; FEAT_DIM]), 0.0);
        // far from both, but one is nearer: without the q_min shift this would be 0/0
        let m2 = Llnf {
            rules: vec![rule(0.0, 0.01, 1.0), rule(0.2, 0.01, 0.0)],
            ..Default::default()
        };
        let y = m2.eval(&[0.07; FEAT_DIM]);
        assert!(y.is_finite() && y > 0.5);
    }

    #[test]
    fn from_clusters_sigma_and_labels() {
        // cluster 0: features 0.1, 0.3 (centre 0.2, max dev 0.1) labels 1, 1
        // cluster 1: features 0.8, 0.9, 1.0 (centre 0.9) labels 0, 0, 1; cluster 2 empty
        let feats: Vec<Feature> = [0.1, 0.3, 0.8, 0.9, 1.0]
            .iter()
            .map(|&v| [v; FEAT_DIM])
            .collect();
        let labels = [1.0, 1.0, 0.0, 0.0, 1.0];
        let centres = [[0.2; FEAT_DIM], [0.9; FEAT_DIM], [0.5; FEAT_DIM]];
        let assign = [0, 0, 1, 1, 1];
        let m = Llnf::from_clusters(
            &feats,
            &labels,
            &centres,
            &assign,
            SigmaMode::Max,
            0.01,
            false,
        );
        assert_eq!(m.rules.len(), 2, "empty cluster gives no rule");
        assert!((m.rules[0].a0 - 1.0).abs() < 1e-6);
        assert!((m.rules[1].a0 - 1.0 / 3.0).abs() < 1e-6);
        assert!(
            (m.rules[0].inv_var[0] - 100.0).abs() < 1e-2,
            "{:?}",
            m.rules[0].inv_var
        );
        // floor: a one-point cluster has zero spread → floored to sigma_floor
        let m1 = Llnf::from_clusters(
            &feats[..1],
            &labels[..1],
            &[[0.1; FEAT_DIM]],
            &[0],
            SigmaMode::Max,
            0.05,
            false,
        );
        assert!((m1.rules[0].inv_var[0] - 400.0).abs() < 1e-2);
    }

    #[test]
    fn circular_hue_distances_wrap_around_red() {
        assert!((wrap_hue(0.96) + 0.04).abs() < 1e-6 && (wrap_hue(-0.96) - 0.04).abs() < 1e-6);
        assert_eq!(wrap_hue(0.25), 0.25);
        // a rule centred at hue 0.98 and a point at hue 0.02: far as a line, near on the circle
        let r = Rule {
            centre: [0.5, 0.5, 0.5, 0.98, 0.5, 0.5],
            inv_var: [1.0, 1.0, 1.0, 100.0, 1.0, 1.0],
            a: [0.0; FEAT_DIM],
            a0: 1.0,
        };
        let x = [0.5, 0.5, 0.5, 0.02, 0.5, 0.5];
        assert!((mahalanobis(&x, &r, false) - 92.16).abs() < 1e-3); // 0.96² · 100
        assert!((mahalanobis(&x, &r, true) - 0.16).abs() < 1e-4); // 0.04² · 100
        // and Σ from a cluster straddling red: deviations of 0.03 and 0.03, not 0.47
        let feats = [
            [0.5, 0.5, 0.5, 0.01, 0.5, 0.5],
            [0.5, 0.5, 0.5, 0.97, 0.5, 0.5],
        ];
        let centre = [[0.5, 0.5, 0.5, 0.99, 0.5, 0.5]];
        let m = Llnf::from_clusters(
            &feats,
            &[1.0, 1.0],
            &centre,
            &[0, 0],
            SigmaMode::Max,
            1e-3,
            true,
        );
        assert!(
            (m.rules[0].inv_var[HUE] - 1.0 / (0.02f32 * 0.02)).abs() < 1.0,
            "{:?}",
            m.rules[0].inv_var
        );
    }

    /// The structure-of-arrays layout gives exactly `eval`'s outputs (plain and circular hue,
    /// with and without slopes).
    #[test]
    fn soa_layout_is_bit_identical() {
        use rand::{Rng as _, SeedableRng};
        let mut rng = crate::Rng::seed_from_u64(4);
        for (linear, circular_hue) in [(false, false), (true, false), (false, true)] {
            let m = Llnf {
                rules: (0..32)
                    .map(|_| Rule {
                        centre: std::array::from_fn(|_| rng.random()),
                        inv_var: std::array::from_fn(|_| {
                            1.0 / rng.random_range(0.02f32..0.4).powi(2)
                        }),
                        a: std::array::from_fn(|_| {
                            if linear {
                                rng.random_range(-0.3..0.3)
                            } else {
                                0.0
                            }
                        }),
                        a0: rng.random(),
                    })
                    .collect(),
                ..Default::default()
            };
            // rule counts that fill the vectors, and that leave padding
            for n in [32, 13, 1] {
                let m = Llnf {
                    rules: m.rules[..n].to_vec(),
                    circular_hue,
                };
                let soa = LlnfSoa::new(&m);
                for _ in 0..2000 {
                    let x: Feature = std::array::from_fn(|_| rng.random());
                    let want = m.eval(&x).to_bits();
                    assert_eq!(want, soa.eval(&x).to_bits(), "{n} rules at {x:?}");
                    // and the baseline build gives what the dispatched (AVX2 here) one does
                    assert_eq!(want, soa.eval_body(&x).to_bits(), "{n} rules at {x:?}");
                }
            }
        }
    }

    /// `exp_neg` against f64 over its range, and its exact 0 beyond `Q_SKIP`.
    #[test]
    fn exp_neg_within_two_ulp() {
        let mut worst = 0.0f64;
        for k in 0..=170_000 {
            let t = k as f32 * (Q_SKIP / 170_000.0);
            let want = (-(t as f64)).exp();
            let got = exp_neg(t) as f64;
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(
            worst < 2.0 * f32::EPSILON as f64,
            "relative error {worst:e}"
        );
        assert_eq!(weight(0.0), 1.0);
        assert_eq!(weight(Q_SKIP + 1e-3), 0.0);
        assert_eq!(weight(f32::INFINITY), 0.0);
        assert!(weight(Q_SKIP) > 0.0);
    }
}
