//! The clustering fitness of paper eq. 6 (to be minimised):
//!
//! `F = w1 · Σ_j Σ_i |G_j − f_ji|  −  w2 · Σ_{j<k} |G_j − G_k|  +  w3 · Σ_j σ²_j`
//!
//! `G_j` the cluster centres, `f_ji` the features of the samples whose nearest centre is
//! `G_j`, `|·|` the Euclidean norm, `σ²_j` the variance of the labels in cluster `j`.
//! The weights bring the terms to one order of magnitude: `w1 = 1/N`,
//! `w2 = 1/(R(R−1)/2)`, `w3 = 1/R` by default (each a mean). Counting the separation term
//! over non-empty clusters only (`separation_nonempty`) stops it from pushing centres into
//! empty corners of colour space (docs/method.md §7).

use crate::features::{FEAT_DIM, Feature, HUE, wrap_hue};

/// Weights and options of eq. 6. A weight of `None` means "the count-normalised default".
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct FitnessWeights {
    /// Weight of the compactness term; default `1/N`.
    pub w1: Option<f32>,
    /// Weight of the separation term; default `1/(R'(R'−1)/2)` with `R'` the clusters counted.
    pub w2: Option<f32>,
    /// Weight of the label-variance term; default `1/R`.
    pub w3: Option<f32>,
    /// Count the separation term over non-empty clusters only.
    pub separation_nonempty: bool,
}

/// The three terms of eq. 6 before weighting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitnessTerms {
    /// `Σ_j Σ_i |G_j − f_ji|`
    pub compactness: f32,
    /// `Σ_{j<k} |G_j − G_k|` (over the clusters counted)
    pub separation: f32,
    /// `Σ_j σ²_j`
    pub label_variance: f32,
    /// Number of pairs in the separation sum.
    pub pairs: usize,
    /// Number of non-empty clusters.
    pub nonempty: usize,
}

/// Euclidean distance between feature vectors.
#[inline]
pub fn dist(a: &Feature, b: &Feature, circ: bool) -> f32 {
    dist2(a, b, circ).sqrt()
}

/// Squared Euclidean distance.
#[inline]
pub fn dist2(a: &Feature, b: &Feature, circ: bool) -> f32 {
    let mut s = 0.0;
    for i in 0..FEAT_DIM {
        let t = a[i] - b[i];
        let t = if circ && i == HUE { wrap_hue(t) } else { t };
        s += t * t;
    }
    s
}

/// Index of the nearest centre and the squared distance to it.
#[inline]
pub fn nearest(x: &Feature, centres: &[Feature], circ: bool) -> (usize, f32) {
    let mut best = (0, f32::INFINITY);
    for (j, c) in centres.iter().enumerate() {
        let d = dist2(x, c, circ);
        if d < best.1 {
            best = (j, d);
        }
    }
    best
}

/// Scratch space reused between fitness evaluations (no allocation per call).
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    count: Vec<u32>,
    sum_l: Vec<f32>,
    sum_l2: Vec<f32>,
    /// The features, one array per dimension (so the nearest-centre search runs over
    /// samples, which the compiler vectorises), and each sample's best (d², centre).
    soa: [Vec<f32>; FEAT_DIM],
    best_d2: Vec<f32>,
    best_j: Vec<u32>,
}

/// Nearest centre of every sample (its index and squared distance): the same result as
/// [`nearest`] per sample (same summation order, first centre wins ties), laid out centre
/// by centre over blocks of samples so that it vectorises.
pub fn nearest_all<'a>(
    feats: &[Feature],
    centres: &[Feature],
    circ: bool,
    s: &'a mut Scratch,
) -> (&'a [u32], &'a [f32]) {
    nearest_all_into(feats, centres, circ, s);
    (&s.best_j, &s.best_d2)
}

/// Compiled for AVX2 too (vectorised across samples, each sample's sum in the same order:
/// the same bits), used where the CPU has it.
fn nearest_all_into(feats: &[Feature], centres: &[Feature], circ: bool, s: &mut Scratch) {
    crate::simd::dispatch!(fn(
        feats: &[Feature],
        centres: &[Feature],
        circ: bool,
        s: &mut Scratch,
    ) -> () {
        nearest_all_body(feats, centres, circ, s)
    })
}

#[inline(always)]
fn nearest_all_body(feats: &[Feature], centres: &[Feature], circ: bool, s: &mut Scratch) {
    let n = feats.len();
    for d in 0..FEAT_DIM {
        let col = &mut s.soa[d];
        col.clear();
        col.extend(feats.iter().map(|x| x[d]));
    }
    s.best_d2.clear();
    s.best_d2.resize(n, f32::INFINITY);
    s.best_j.clear();
    s.best_j.resize(n, 0);
    // in blocks of samples that stay in the L1 cache across all centres
    const BLOCK: usize = 512;
    let mut acc = [0.0f32; BLOCK];
    for b0 in (0..n).step_by(BLOCK) {
        let b1 = (b0 + BLOCK).min(n);
        let len = b1 - b0;
        for (j, c) in centres.iter().enumerate() {
            let acc = &mut acc[..len];
            acc.fill(0.0);
            for d in 0..FEAT_DIM {
                let (col, cd) = (&s.soa[d][b0..b1], c[d]);
                if circ && d == HUE {
                    for (a, &x) in acc.iter_mut().zip(col) {
                        let t = wrap_hue(x - cd);
                        *a += t * t;
                    }
                } else {
                    for (a, &x) in acc.iter_mut().zip(col) {
                        let t = x - cd;
                        *a += t * t;
                    }
                }
            }
            // branch-free select (a mask), so this loop vectorises
            let ju = j as u32;
            let (bd, bj) = (&mut s.best_d2[b0..b1], &mut s.best_j[b0..b1]);
            for i in 0..len {
                let m = ((acc[i] < bd[i]) as u32).wrapping_neg();
                bj[i] = (ju & m) | (bj[i] & !m);
                bd[i] = f32::from_bits((acc[i].to_bits() & m) | (bd[i].to_bits() & !m));
            }
        }
    }
}

/// The unweighted terms of eq. 6 for `centres`.
pub fn terms(
    feats: &[Feature],
    labels: &[f32],
    centres: &[Feature],
    sep_nonempty: bool,
    circ: bool,
    s: &mut Scratch,
) -> FitnessTerms {
    let r = centres.len();
    s.count.clear();
    s.count.resize(r, 0);
    s.sum_l.clear();
    s.sum_l.resize(r, 0.0);
    s.sum_l2.clear();
    s.sum_l2.resize(r, 0.0);
    let mut compactness = 0.0f32;
    if r > 0 {
        nearest_all_into(feats, centres, circ, s);
        for (i, &l) in labels.iter().enumerate().take(feats.len()) {
            let j = s.best_j[i] as usize;
            compactness += s.best_d2[i].sqrt();
            s.count[j] += 1;
            s.sum_l[j] += l;
            s.sum_l2[j] += l * l;
        }
    }
    let mut label_variance = 0.0;
    for j in 0..r {
        if s.count[j] > 0 {
            let n = s.count[j] as f32;
            let m = s.sum_l[j] / n;
            label_variance += (s.sum_l2[j] / n - m * m).max(0.0);
        }
    }
    let mut separation = 0.0;
    let mut pairs = 0;
    for j in 0..r {
        for k in j + 1..r {
            if sep_nonempty && (s.count[j] == 0 || s.count[k] == 0) {
                continue;
            }
            separation += dist(&centres[j], &centres[k], circ);
            pairs += 1;
        }
    }
    let nonempty = s.count.iter().filter(|&&c| c > 0).count();
    FitnessTerms {
        compactness,
        separation,
        label_variance,
        pairs,
        nonempty,
    }
}

/// eq. 6 for `centres` (lower is better).
pub fn fitness(
    feats: &[Feature],
    labels: &[f32],
    centres: &[Feature],
    w: &FitnessWeights,
    circ: bool,
    s: &mut Scratch,
) -> f32 {
    let t = terms(feats, labels, centres, w.separation_nonempty, circ, s);
    let r = centres.len().max(1) as f32;
    let w1 = w.w1.unwrap_or(1.0 / feats.len().max(1) as f32);
    let w2 = w.w2.unwrap_or(1.0 / t.pairs.max(1) as f32);
    let w3 = w.w3.unwrap_or(1.0 / r);
    w1 * t.compactness - w2 * t.separation + w3 * t.label_variance
}

#[cfg(test)]
mod tests {
    use super::*;

    fn f(v: f32) -> Feature {
        let mut x = [0.0; FEAT_DIM];
        x[0] = v;
        x
    }

    /// Hand-computed eq. 6: samples 0, 1 (labels 0, 1) and 10 (label 1); centres 0 and 10.
    /// Assignments: {0, 1} → G0, {10} → G1. Compactness = 0 + 1 + 0 = 1. Separation = 10.
    /// Label variances: cluster 0 labels {0, 1} → 0.25; cluster 1 → 0.
    #[test]
    fn eq6_terms_by_hand() {
        let feats = [f(0.0), f(1.0), f(10.0)];
        let labels = [0.0, 1.0, 1.0];
        let c = [f(0.0), f(10.0)];
        let mut s = Scratch::default();
        let t = terms(&feats, &labels, &c, false, false, &mut s);
        assert_eq!(t.compactness, 1.0);
        assert_eq!(t.separation, 10.0);
        assert_eq!(t.label_variance, 0.25);
        // default weights: w1 = 1/3, w2 = 1/1, w3 = 1/2
        let fit = fitness(
            &feats,
            &labels,
            &c,
            &FitnessWeights::default(),
            false,
            &mut s,
        );
        assert!((fit - (1.0 / 3.0 - 10.0 + 0.125)).abs() < 1e-6);
        let w = FitnessWeights {
            w1: Some(1.0),
            w2: Some(0.0),
            w3: Some(0.0),
            separation_nonempty: false,
        };
        assert_eq!(fitness(&feats, &labels, &c, &w, false, &mut s), 1.0);
    }

    /// An empty cluster far away inflates the separation unless only non-empty ones count.
    #[test]
    fn separation_over_nonempty_clusters() {
        let feats = [f(0.0), f(1.0)];
        let labels = [0.0, 1.0];
        let c = [f(0.0), f(1.0), f(100.0)];
        let mut s = Scratch::default();
        let all = terms(&feats, &labels, &c, false, false, &mut s);
        let ne = terms(&feats, &labels, &c, true, false, &mut s);
        assert_eq!(all.pairs, 3);
        assert_eq!(all.separation, 1.0 + 100.0 + 99.0);
        assert_eq!(ne.pairs, 1);
        assert_eq!(ne.separation, 1.0);
        assert_eq!(ne.nonempty, 2);
    }
}
