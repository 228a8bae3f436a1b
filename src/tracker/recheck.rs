//! The re-check of a re-acquired track: a box taken again after a loss may be a look-alike,
//! so the track is on probation until its confidence is no longer weak, and every
//! `recheck_interval` frames of probation the whole frame is searched too (a second grid)
//! for a clearly better candidate. A track followed since the first frame is trusted
//! (re-checking it measured harmful on Crossing, whose look-alikes elsewhere outscore the
//! true target). Part of the [`search`](super::search) estimator, which runs the box search
//! on this grid.

use super::grid::Grid;
use crate::config::RecheckConfig;
use crate::geometry::{BBox, Point};

#[derive(Debug)]
pub(super) struct Recheck {
    cfg: RecheckConfig,
    /// Frames on probation so far.
    weak_frames: usize,
    /// Re-acquired after a loss, and not yet confidently found.
    probation: bool,
    /// This frame is a whole-frame re-check: the frame's points are the local grid's, then
    /// those of the whole-frame grid `global`.
    checking: bool,
    global: Grid,
    global_points: Vec<Point>,
    /// How many of the frame's points belong to the local grid.
    n_local: usize,
}

impl Recheck {
    pub(super) fn new(cfg: RecheckConfig) -> Recheck {
        Recheck {
            cfg,
            weak_frames: 0,
            probation: false,
            checking: false,
            global: Grid::default(),
            global_points: Vec::new(),
            n_local: 0,
        }
    }

    /// After the local grid's `points` are laid out: on a re-check frame (every
    /// `interval` frames of probation) append the whole frame's grid of about `m` points.
    pub(super) fn lay_out(&mut self, whole: &BBox, m: usize, points: &mut Vec<Point>) {
        self.checking = self.weak_frames > 0
            && self.cfg.interval > 0
            && self.weak_frames % self.cfg.interval == 0;
        if self.checking {
            self.global.build(whole, m, &mut self.global_points);
        }
        self.n_local = points.len();
        if self.checking {
            points.extend_from_slice(&self.global_points);
        }
    }

    /// How many of `n` outputs are the local grid's.
    pub(super) fn local_len(&self, n: usize) -> usize {
        self.n_local.min(n)
    }

    /// On a re-check frame, the whole frame's best (box, contrast): `search` runs the box
    /// search on the whole-frame grid given its outputs (those after the local grid's).
    pub(super) fn whole_frame_best(
        &mut self,
        ys: &[f32],
        search: impl FnOnce(&mut Grid, &[f32]) -> (BBox, f32),
    ) -> Option<(BBox, f32)> {
        (self.checking && self.n_local < ys.len())
            .then(|| search(&mut self.global, &ys[self.n_local..]))
    }

    /// Whether a box elsewhere of contrast `global` replaces the local one of contrast
    /// `local`: clearly better, and strong against the first frame's `init`.
    pub(super) fn replaces(&self, global: f32, local: f32, init: f32) -> bool {
        global > self.cfg.margin * local.max(0.0) && global >= self.cfg.accept * init
    }

    /// The probation after a frame: it starts when a lost target is found again, and ends
    /// when it is lost or its confidence `score` reaches `ratio ×` the `level`.
    pub(super) fn settle(&mut self, found: bool, was_lost: bool, score: f32, level: f32) {
        if found && was_lost {
            self.probation = true;
        }
        if !found || score >= self.cfg.ratio * level {
            self.probation = false;
        }
        if self.probation {
            self.weak_frames += 1;
        } else {
            self.weak_frames = 0;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn recheck(interval: usize) -> Recheck {
        Recheck::new(RecheckConfig {
            ratio: 0.8,
            interval,
            margin: 1.3,
            accept: 0.9,
            restart_on_reacquire: true,
        })
    }

    #[test]
    fn probation_after_a_reacquisition_checks_the_whole_frame_every_interval() {
        let whole = BBox::new(0.0, 0.0, 40.0, 30.0);
        let mut r = recheck(2);
        let mut pts = vec![[1, 1]; 5];
        r.lay_out(&whole, 100, &mut pts);
        assert_eq!(
            (pts.len(), r.local_len(5)),
            (5, 5),
            "no probation, no re-check"
        );
        // found again after a loss, weakly (0.5 < 0.8 × 1): on probation
        r.settle(true, true, 0.5, 1.0);
        r.settle(true, false, 0.5, 1.0);
        assert_eq!(r.weak_frames, 2);
        let mut pts = vec![[1, 1]; 5];
        r.lay_out(&whole, 100, &mut pts);
        assert!(r.checking);
        // the whole 40×30 frame in cells of ⌈√(1200 / 100)⌉ = 4 px: 10 × 8 points after the 5
        assert_eq!(r.global_points.len(), 80);
        assert_eq!((pts.len(), r.local_len(pts.len())), (85, 5));
        let ys = vec![0.0; pts.len()];
        let best = r.whole_frame_best(&ys, |g, ys| {
            assert_eq!(ys.len(), g.gw * g.gh);
            (BBox::new(1.0, 2.0, 3.0, 4.0), 0.7)
        });
        assert_eq!(best, Some((BBox::new(1.0, 2.0, 3.0, 4.0), 0.7)));
        // a confident frame ends probation
        r.settle(true, false, 0.9, 1.0);
        assert_eq!((r.probation, r.weak_frames), (false, 0));
        let mut pts = vec![[1, 1]; 5];
        r.lay_out(&whole, 100, &mut pts);
        assert_eq!(pts.len(), 5);
        assert_eq!(r.whole_frame_best(&[0.0; 5], |_, _| unreachable!()), None);
    }

    #[test]
    fn a_candidate_elsewhere_must_be_clearly_better_and_strong() {
        let r = recheck(5);
        assert!(r.replaces(1.4, 1.0, 1.0));
        assert!(!r.replaces(1.2, 1.0, 1.0), "not 1.3× the local one");
        assert!(!r.replaces(0.8, 0.1, 1.0), "below 0.9 × the first frame's");
        assert!(
            r.replaces(0.95, -0.5, 1.0),
            "a negative local contrast counts as 0"
        );
        // interval 0: never a re-check, whatever the probation
        let mut r = recheck(0);
        r.settle(true, true, 0.1, 1.0);
        let mut pts = vec![[1, 1]; 3];
        r.lay_out(&BBox::new(0.0, 0.0, 10.0, 10.0), 16, &mut pts);
        assert!(!r.checking && pts.len() == 3);
    }
}
