//! The LLNF laid out for the CPU hot path (structure of arrays).

use super::*;

/// The model laid out rule-minor (structure of arrays) for the CPU hot path: the distance
/// loop runs over the rules innermost, which the compiler vectorises. Every rule's distance
/// adds the same terms in the same order as [`mahalanobis`], so [`LlnfSoa::eval`] returns
/// bit for bit what [`Llnf::eval`] returns (a test checks it).
#[derive(Debug, Clone, Default)]
pub struct LlnfSoa {
    /// Per dimension, the rules in blocks of [`LANES`] (padded with zero rules).
    c: [Vec<[f32; LANES]>; FEAT_DIM],
    iv: [Vec<[f32; LANES]>; FEAT_DIM],
    a: [Vec<[f32; LANES]>; FEAT_DIM],
    a0: Vec<[f32; LANES]>,
    /// Added to each distance: 0 for a rule, +∞ for the padding (so it is never near).
    pad: Vec<[f32; LANES]>,
    linear: bool,
    circular_hue: bool,
}

impl LlnfSoa {
    /// Lay out `m` (at most [`MAX_RULES`] rules are used, as in `eval`).
    pub fn new(m: &Llnf) -> LlnfSoa {
        let rules = &m.rules[..m.rules.len().min(MAX_RULES)];
        let blocks = rules.len().div_ceil(LANES);
        let col = |f: &dyn Fn(Option<&Rule>) -> f32| -> Vec<[f32; LANES]> {
            (0..blocks)
                .map(|b| std::array::from_fn(|k| f(rules.get(b * LANES + k))))
                .collect()
        };
        let or0 = |f: fn(&Rule) -> f32| move |r: Option<&Rule>| r.map_or(0.0, f);
        LlnfSoa {
            c: std::array::from_fn(|d| col(&|r| r.map_or(0.0, |r| r.centre[d]))),
            iv: std::array::from_fn(|d| col(&|r| r.map_or(0.0, |r| r.inv_var[d]))),
            a: std::array::from_fn(|d| col(&|r| r.map_or(0.0, |r| r.a[d]))),
            a0: col(&or0(|r| r.a0)),
            pad: col(&|r| if r.is_some() { 0.0 } else { f32::INFINITY }),
            linear: rules.iter().any(|r| r.a.iter().any(|&v| v != 0.0)),
            circular_hue: m.circular_hue,
        }
    }

    /// eq. 7–9, equal to [`Llnf::eval`]. Compiled for each number of rule blocks (so the
    /// distances stay in registers) and, where the CPU has AVX2, for it too (eight rules
    /// per instruction instead of four); IEEE operations in the same order, no fused
    /// multiply-add, so the same bits either way.
    pub fn eval(&self, x: &Feature) -> f32 {
        let m = self;
        crate::simd::dispatch!(fn(m: &LlnfSoa, x: &Feature) -> f32 { m.eval_body(x) })
    }

    #[inline(always)]
    pub(super) fn eval_body(&self, x: &Feature) -> f32 {
        match self.a0.len() {
            0 => 0.0,
            1 => self.eval_blocks::<1>(x),
            2 => self.eval_blocks::<2>(x),
            3 => self.eval_blocks::<3>(x),
            4 => self.eval_blocks::<4>(x),
            5 => self.eval_blocks::<5>(x),
            6 => self.eval_blocks::<6>(x),
            7 => self.eval_blocks::<7>(x),
            _ => self.eval_blocks::<8>(x),
        }
    }

    /// eq. 7–9 for `NB` blocks of rules.
    #[inline(always)]
    fn eval_blocks<const NB: usize>(&self, x: &Feature) -> f32 {
        // distances; the first dimension's term written, not added to a zero (0 + v is v:
        // same bits), the padding's made +∞
        let mut q = [[0.0f32; LANES]; NB];
        let (c, iv) = (&self.c[0][..NB], &self.iv[0][..NB]);
        for b in 0..NB {
            for k in 0..LANES {
                let t = x[0] - c[b][k];
                q[b][k] = t * t * iv[b][k];
            }
        }
        for d in 1..FEAT_DIM {
            let (c, iv) = (&self.c[d][..NB], &self.iv[d][..NB]);
            if self.circular_hue && d == HUE {
                for b in 0..NB {
                    for k in 0..LANES {
                        let t = wrap_hue(x[d] - c[b][k]);
                        q[b][k] += t * t * iv[b][k];
                    }
                }
                continue;
            }
            for b in 0..NB {
                for k in 0..LANES {
                    let t = x[d] - c[b][k];
                    q[b][k] += t * t * iv[b][k];
                }
            }
        }
        let pad = &self.pad[..NB];
        for b in 0..NB {
            for k in 0..LANES {
                q[b][k] += pad[b][k];
            }
        }
        // the minimum in lanes (a minimum has no rounding: the value a sequential fold
        // gives)
        let mut lanes = [f32::INFINITY; LANES];
        for qb in &q {
            for k in 0..LANES {
                lanes[k] = if qb[k] < lanes[k] { qb[k] } else { lanes[k] };
            }
        }
        let m = |a: f32, b: f32| if a < b { a } else { b };
        let q_min = m(
            m(m(lanes[0], lanes[1]), m(lanes[2], lanes[3])),
            m(m(lanes[4], lanes[5]), m(lanes[6], lanes[7])),
        );
        if q_min > Q_FAR {
            return 0.0;
        }
        // every rule's weight and consequent at once (a far rule's weight is an exact 0,
        // which adds nothing: the near rules' sum)
        let mut num = [0.0f32; LANES];
        let mut den = [0.0f32; LANES];
        let a0 = &self.a0[..NB];
        for b in 0..NB {
            let mut a = a0[b];
            // with zero slopes the six terms add exact zeros: skipped, same result
            if self.linear {
                for d in 0..FEAT_DIM {
                    let ad = &self.a[d][..NB];
                    for k in 0..LANES {
                        a[k] += ad[b][k] * x[d];
                    }
                }
            }
            for k in 0..LANES {
                let w = weight(q[b][k] - q_min);
                num[k] += w * a[k];
                den[k] += w;
            }
        }
        fold(&num) / fold(&den)
    }
}
