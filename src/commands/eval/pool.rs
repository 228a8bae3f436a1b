//! Frames pooled over runs: a TRE sequence's score is over the frames of its 20 segments and
//! an SRE sequence's over its 12 runs (as OTB's success plots count them), and the
//! confidence AUC and failure detection are over all frames of all runs of a sequence, a
//! protocol or an eval.

use llnf_track::eval::metrics::{Scores, confidence_pairs, roc_auc, score};
use llnf_track::eval::runner::RunResult;
use llnf_track::geometry::BBox;
use serde_json::{Value, json};

/// The frames of some runs, each with its ground truth, one after the other.
#[derive(Debug, Clone, Default)]
pub(super) struct Pool {
    pub gt: Vec<Option<BBox>>,
    pub reported: Vec<Option<BBox>>,
    pub boxes: Vec<BBox>,
    pub scores: Vec<f32>,
    pub runs: usize,
}

impl Pool {
    /// Add a run scored on `gt`, the ground truth of the frames it tracked (frames beyond
    /// the shorter of the two are left out, as [`score`] leaves them out).
    pub(super) fn add(&mut self, gt: &[Option<BBox>], res: &RunResult) {
        let n = gt.len().min(res.tracks.len());
        self.gt.extend_from_slice(&gt[..n]);
        for t in &res.tracks[..n] {
            self.reported.push(t.found.then_some(t.bbox));
            self.boxes.push(t.bbox);
            self.scores.push(t.score);
        }
        self.runs += 1;
    }

    pub(super) fn extend(&mut self, other: &Pool) {
        self.gt.extend_from_slice(&other.gt);
        self.reported.extend_from_slice(&other.reported);
        self.boxes.extend_from_slice(&other.boxes);
        self.scores.extend_from_slice(&other.scores);
        self.runs += other.runs;
    }

    /// The scores of all frames as if they were one run.
    pub(super) fn score(&self) -> Scores {
        score(&self.gt, &self.reported, &self.boxes)
    }

    /// ROC AUC of the per-frame score as a predictor of IoU ≥ 0.5, over the visible frames.
    pub(super) fn confidence_auc(&self) -> Option<f64> {
        let mut pairs = Vec::with_capacity(self.gt.len());
        confidence_pairs(&self.gt, &self.boxes, &self.scores, &mut pairs);
        roc_auc(&mut pairs)
    }

    /// Failure detection over all frames: counts and shares, with the confidence AUC.
    pub(super) fn detection(&self) -> Value {
        let (mut visible, mut zero, mut zero_lost, mut good, mut good_lost) = (0, 0, 0, 0, 0);
        for ((g, b), r) in self.gt.iter().zip(&self.boxes).zip(&self.reported) {
            let Some(g) = g else { continue };
            visible += 1;
            let iou = g.iou(b);
            let lost = r.is_none() as usize;
            if iou == 0.0 {
                zero += 1;
                zero_lost += lost;
            } else if iou >= 0.5 {
                good += 1;
                good_lost += lost;
            }
        }
        let share = |n: usize, d: usize| (d > 0).then(|| n as f64 / d as f64);
        json!({
            "runs": self.runs, "frames": visible,
            "iou0_frames": zero, "iou0_flagged_lost": zero_lost, "lost_recall": share(zero_lost, zero),
            "iou50_frames": good, "iou50_flagged_lost": good_lost, "false_lost": share(good_lost, good),
            "confidence_auc": self.confidence_auc(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use llnf_track::tracker::Track;

    fn run(boxes: &[(BBox, bool, f32)]) -> RunResult {
        RunResult {
            tracks: boxes
                .iter()
                .map(|&(bbox, found, score)| Track { bbox, found, score })
                .collect(),
            ..Default::default()
        }
    }

    /// Two runs pooled: the scores of their frames together, not the mean of their scores.
    #[test]
    fn pooled_frames_score_as_one_run() {
        let a = BBox::new(0.0, 0.0, 10.0, 10.0);
        let far = BBox::new(50.0, 50.0, 10.0, 10.0);
        let mut p = Pool::default();
        // 1 frame at IoU 1, then 3 frames at IoU 0 (one flagged lost); a run longer than
        // its ground truth is cut to it
        p.add(&[Some(a)], &run(&[(a, true, 0.9), (a, true, 0.9)]));
        p.add(
            &[Some(a), Some(a), Some(a)],
            &run(&[(far, true, 0.5), (far, false, 0.1), (far, true, 0.95)]),
        );
        assert_eq!((p.runs, p.gt.len()), (2, 4));
        let s = p.score();
        assert_eq!(s.mean_iou, 0.25);
        assert_eq!(s.lost_recall, Some(1.0 / 3.0));
        // positive 0.9 beats 0.5 and 0.1, loses to 0.95: 2/3
        assert_eq!(p.confidence_auc(), Some(2.0 / 3.0));
        let d = p.detection();
        assert_eq!(
            (d["iou0_frames"].as_u64(), d["iou0_flagged_lost"].as_u64()),
            (Some(3), Some(1))
        );
        assert_eq!(d["false_lost"].as_f64(), Some(0.0));
        let mut q = Pool::default();
        q.extend(&p);
        q.extend(&p);
        assert_eq!((q.runs, q.score().mean_iou), (4, 0.25));
    }
}
