//! Tracking metrics as the field uses them (OTB; the README says how they are computed):
//!
//! - mean overlap: mean IoU over the frames where the target is visible;
//! - success AUC: mean over the 21 thresholds `t = 0, 0.05, …, 1` of the share of visible
//!   frames with `IoU > t`;
//! - precision@20: share of visible frames whose centre error is ≤ 20 px;
//! - failures: visible frames with IoU = 0;
//! - BoBoT overlap: as mean overlap, but a frame where exactly one of the two boxes is empty
//!   (target absent but reported, or present but not reported) scores 0 and counts, and a
//!   frame where both are empty scores 1.
//! - failure detection: `lost_recall`, the share of the visible frames with IoU = 0 that
//!   are reported not found, and `false_lost`, the share of the visible frames with
//!   IoU ≥ 0.5 that are (none where a sequence has no such frames).
//! - confidence AUC ([`confidence_auc`]): how well the per-frame score (`Track::score`)
//!   predicts IoU ≥ 0.5 — the area under its ROC curve over the visible frames, found and
//!   lost alike: the probability that a frame with IoU ≥ 0.5 scores higher than one below,
//!   ties counting ½ (1 a perfect predictor, 0.5 chance, 0 reversed).

use crate::geometry::BBox;
use serde::Serialize;

/// Scores of one sequence (fractions in [0, 1]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct Scores {
    pub mean_iou: f64,
    pub auc: f64,
    pub precision_20px: f64,
    pub failures: usize,
    pub bobot: f64,
    pub visible: usize,
    /// Of the visible frames with IoU 0, the share reported not found.
    pub lost_recall: Option<f64>,
    /// Of the visible frames with IoU ≥ 0.5, the share reported not found.
    pub false_lost: Option<f64>,
}

/// `num / den`, none for an empty denominator.
fn share(num: usize, den: usize) -> Option<f64> {
    (den > 0).then(|| num as f64 / den as f64)
}

/// A share as `0.123`, or `-` where it is undefined.
pub fn fmt_share(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

/// The mean of the defined values, none if none is.
pub fn mean_defined(v: impl Iterator<Item = Option<f64>>) -> Option<f64> {
    let d: Vec<f64> = v.flatten().collect();
    (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
}

/// The 21 OTB success thresholds.
pub fn thresholds() -> [f64; 21] {
    std::array::from_fn(|k| k as f64 * 0.05)
}

/// Score predictions against ground truth. `pred[i] = None` means "reported not found".
/// Frames beyond the shorter list are ignored.
pub fn score(gt: &[Option<BBox>], pred: &[Option<BBox>], pred_box_when_lost: &[BBox]) -> Scores {
    let n = gt.len().min(pred.len()).min(pred_box_when_lost.len());
    let mut ious = Vec::with_capacity(n);
    let mut prec = 0usize;
    let mut bobot = 0.0;
    let mut bobot_n = 0usize;
    // (IoU 0, of them not found), (IoU ≥ 0.5, of them not found)
    let (mut zero, mut zero_lost, mut good, mut good_lost) = (0usize, 0usize, 0usize, 0usize);
    for i in 0..n {
        let shown = pred_box_when_lost[i];
        match gt[i] {
            Some(g) => {
                let iou = g.iou(&shown) as f64;
                ious.push(iou);
                let lost = pred[i].is_none() as usize;
                if iou == 0.0 {
                    zero += 1;
                    zero_lost += lost;
                } else if iou >= 0.5 {
                    good += 1;
                    good_lost += lost;
                }
                if g.center_distance(&shown) <= 20.0 {
                    prec += 1;
                }
                bobot += if pred[i].is_some() { iou } else { 0.0 };
                bobot_n += 1;
            }
            None => {
                bobot += if pred[i].is_none() { 1.0 } else { 0.0 };
                bobot_n += 1;
            }
        }
    }
    let v = ious.len();
    if v == 0 {
        return Scores {
            bobot: if bobot_n > 0 {
                bobot / bobot_n as f64
            } else {
                0.0
            },
            ..Default::default()
        };
    }
    let auc = thresholds()
        .iter()
        .map(|&t| ious.iter().filter(|&&x| x > t).count() as f64 / v as f64)
        .sum::<f64>()
        / 21.0;
    Scores {
        mean_iou: ious.iter().sum::<f64>() / v as f64,
        auc,
        precision_20px: prec as f64 / v as f64,
        failures: ious.iter().filter(|&&x| x == 0.0).count(),
        bobot: bobot / bobot_n as f64,
        visible: v,
        lost_recall: share(zero_lost, zero),
        false_lost: share(good_lost, good),
    }
}

/// The ROC AUC of `score` as a predictor of `positive`, exactly: the Mann–Whitney rank
/// statistic `(#{(p, n): s_p > s_n} + ½ #{(p, n): s_p = s_n}) / (P · N)` over all pairs of a
/// positive `p` and a negative `n`, computed in one sort (ties grouped, counted in integers).
/// `None` when there is no positive or no negative. Scores are ordered by `f32::total_cmp`
/// (a NaN is a value of its own, above every number) after −0 is made 0: the two are
/// equal scores (a file's `-0.0000`, a score rounded from just below 0, ties with `0`).
pub fn roc_auc(pairs: &mut [(f32, bool)]) -> Option<f64> {
    for p in pairs.iter_mut() {
        if p.0 == 0.0 {
            p.0 = 0.0;
        }
    }
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut neg_below, mut twice_wins) = (0u128, 0u128);
    let (mut pos_all, mut neg_all) = (0u128, 0u128);
    let mut i = 0;
    while i < pairs.len() {
        // one group of equal scores (total order: NaNs' payloads apart)
        let mut j = i;
        let (mut p, mut n) = (0u128, 0u128);
        while j < pairs.len() && pairs[j].0.total_cmp(&pairs[i].0).is_eq() {
            if pairs[j].1 {
                p += 1;
            } else {
                n += 1;
            }
            j += 1;
        }
        twice_wins += 2 * p * neg_below + p * n;
        neg_below += n;
        pos_all += p;
        neg_all += n;
        i = j;
    }
    (pos_all > 0 && neg_all > 0).then(|| twice_wins as f64 / (2 * pos_all * neg_all) as f64)
}

/// The frames [`confidence_auc`] counts: `(score, IoU ≥ 0.5)` for every frame with a
/// visible ground truth (`boxes` as shown, held while lost), appended to `out`.
pub fn confidence_pairs(
    gt: &[Option<BBox>],
    boxes: &[BBox],
    scores: &[f32],
    out: &mut Vec<(f32, bool)>,
) {
    for ((g, b), &s) in gt.iter().zip(boxes).zip(scores) {
        if let Some(g) = g {
            out.push((s, g.iou(b) >= 0.5));
        }
    }
}

/// [`roc_auc`] of the per-frame scores as a predictor of IoU ≥ 0.5 on one run.
pub fn confidence_auc(gt: &[Option<BBox>], boxes: &[BBox], scores: &[f32]) -> Option<f64> {
    let mut pairs = Vec::new();
    confidence_pairs(gt, boxes, scores, &mut pairs);
    roc_auc(&mut pairs)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// −0 and 0 are one score: a positive at −0 and a negative at 0 tie (½), either way.
    #[test]
    fn negative_zero_ties_with_zero() {
        assert_eq!(roc_auc(&mut [(-0.0, true), (0.0, false)]), Some(0.5));
        assert_eq!(roc_auc(&mut [(0.0, true), (-0.0, false)]), Some(0.5));
    }

    /// Hand-made cases: a perfect predictor, a reversed one, all ties, one tie across.
    #[test]
    fn roc_auc_is_the_rank_statistic() {
        let auc = |v: &[(f32, bool)]| roc_auc(&mut v.to_vec());
        assert_eq!(
            auc(&[(0.9, true), (0.8, true), (0.1, false), (0.2, false)]),
            Some(1.0)
        );
        assert_eq!(
            auc(&[(0.1, true), (0.2, true), (0.9, false), (0.8, false)]),
            Some(0.0)
        );
        assert_eq!(
            auc(&[(0.5, true), (0.5, false), (0.5, true), (0.5, false)]),
            Some(0.5)
        );
        // positives 0.9, 0.5; negatives 0.5, 0.1: pairs (0.9>0.5) (0.9>0.1) (0.5=0.5: ½)
        // (0.5>0.1) → 3.5 / 4
        assert_eq!(
            auc(&[(0.5, false), (0.9, true), (0.1, false), (0.5, true)]),
            Some(0.875)
        );
        // one class only: undefined
        assert_eq!(auc(&[(0.5, true), (0.7, true)]), None);
        assert_eq!(auc(&[]), None);
        // the frames: visible only, IoU ≥ 0.5 positive (IoU 1 at 0.9; IoU 0 at 0.2)
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let far = BBox::new(50.0, 50.0, 10.0, 10.0);
        let c = confidence_auc(&[Some(a), Some(a), None], &[a, far, far], &[0.9, 0.2, 0.0]);
        assert_eq!(c, Some(1.0));
        let c = confidence_auc(&[Some(a), Some(a), None], &[a, far, far], &[0.1, 0.2, 0.0]);
        assert_eq!(c, Some(0.0));
    }

    #[test]
    fn perfect_disjoint_absent_and_auc() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let far = BBox::new(100.0, 100.0, 10.0, 10.0);
        let gt = [Some(a), Some(a), None];
        let s = score(&gt, &[Some(a), Some(a), None], &[a, a, a]);
        assert_eq!(s.mean_iou, 1.0);
        // IoU 1 > t for every t < 1; not for t = 1: 20/21
        assert!((s.auc - 20.0 / 21.0).abs() < 1e-12);
        assert_eq!(s.visible, 2);
        assert_eq!(s.bobot, 1.0);
        let s = score(&gt, &[Some(far), Some(a), Some(a)], &[far, a, a]);
        assert_eq!(s.failures, 1);
        assert_eq!(s.mean_iou, 0.5);
        assert_eq!(s.precision_20px, 0.5);
        // BoBoT: 0 + 1 + 0 (reported while absent) over 3
        assert!((s.bobot - 1.0 / 3.0).abs() < 1e-12);
        // the failed frame was reported found, the good one too
        assert_eq!((s.lost_recall, s.false_lost), (Some(0.0), Some(0.0)));
        // the failed frame reported lost (its held box still far), a good one lost too
        let s = score(&gt, &[None, None, None], &[far, a, a]);
        assert_eq!((s.lost_recall, s.false_lost), (Some(1.0), Some(1.0)));
        let s = score(&gt, &[None, Some(a), None], &[far, a, a]);
        assert_eq!((s.lost_recall, s.false_lost), (Some(1.0), Some(0.0)));
        // no failed frame: the recall is undefined
        let s = score(&gt, &[Some(a), Some(a), None], &[a, a, a]);
        assert_eq!(s.lost_recall, None);
    }

    /// A known curve: IoUs 0.5 on all frames → success 1 for t < 0.5 (t = 0..0.45: 10
    /// thresholds), 0 from t = 0.5: AUC = 10/21.
    #[test]
    fn auc_of_constant_half_overlap() {
        let g = BBox::new(0.0, 0.0, 10.0, 10.0);
        let p = BBox::new(0.0, 0.0, 20.0, 5.0); // inter 50, union 150 → 1/3
        let s = score(&[Some(g)], &[Some(p)], &[p]);
        assert!((s.mean_iou - 1.0 / 3.0).abs() < 1e-6);
        // 1/3 > t for t = 0, .05, ..., .30 → 7 thresholds
        assert!((s.auc - 7.0 / 21.0).abs() < 1e-12);
    }
}
