//! The cautious model refresh on confident frames, validated on the frame before it is kept
//! (part of the [`Learner`] stage).

use super::grid::Grid;
use super::learner::Learner;
use crate::Rng;
use crate::error::Result;
use crate::evaluator::Evaluator;
use crate::features::{Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::{BBox, Point};
use crate::model::llnf::Llnf;
use rand::Rng as _;

/// The refresh's state: the sample pool (the first frame's samples, an anchor never
/// replaced, then a ring of the last two refreshes), the clusters it refines, when the next
/// refresh is due, and the scratch of its validation.
#[derive(Debug, Default)]
pub(super) struct RefreshState {
    pool_feats: Vec<Feature>,
    pool_labels: Vec<f32>,
    centres: Vec<Feature>,
    /// Found frames since the last refresh.
    since: usize,
    /// Refresh after this frame's estimate.
    due: bool,
    /// How many of the pool's samples are the first frame's.
    anchor_len: usize,
    /// The next slot of the ring.
    ring_pos: usize,
    grid: Grid,
    points: Vec<Point>,
    ys: Vec<f32>,
}

impl RefreshState {
    /// After the first frame: its clusters, and (when refreshes are on) its samples as the
    /// pool's anchor.
    pub(super) fn start(
        &mut self,
        centres: Vec<Feature>,
        feats: Vec<Feature>,
        labels: Vec<f32>,
        pool: bool,
    ) {
        self.centres = centres;
        if pool {
            self.anchor_len = feats.len();
            self.ring_pos = 0;
            self.pool_feats = feats;
            self.pool_labels = labels;
        } else {
            self.pool_feats.clear();
            self.pool_labels.clear();
        }
        self.since = 0;
        self.due = false;
    }
}

/// What a refresh is given: the frame just estimated, its box and search region, and the
/// evaluator with this frame's feature parameters.
pub(super) struct RefreshFrame<'a> {
    pub frame: &'a Frame,
    pub bbox: BBox,
    pub region: BBox,
    pub eval: &'a mut dyn Evaluator,
    pub params: &'a FeatureParams,
    pub rng: &'a mut Rng,
    /// The validation's grid size and ring (the search estimator's).
    pub frame_samples: usize,
    pub ring_scale: f32,
}

impl Learner {
    /// After a frame's estimate: a refresh is due when the target was found on
    /// `refresh_interval` found frames since the last, and this one's confidence `score`
    /// is at least `refresh_min_ratio ×` the estimator's `level` (none: never).
    pub(super) fn schedule(&mut self, found: bool, score: f32, level: Option<f32>) {
        if !found {
            return;
        }
        let c = &self.refresh_cfg;
        let r = &mut self.refresh;
        r.since += 1;
        r.due = c.interval > 0
            && r.since >= c.interval
            && level.is_some_and(|level| score >= c.min_ratio * level);
    }

    /// The cautious model refresh (after `finish`, on the same frame): when due,
    /// `refresh_share × N` samples of this frame — half inside the inner 80 % of the box
    /// (label 1), half in the band between 1.3× and 3× the box (label 0), leaving out the
    /// uncertain edge — join the sample pool, and the clusters are refined by a few Lloyd
    /// iterations from the current centres before the LLNF is rebuilt. The first frame's
    /// `N` samples are an anchor that is never replaced; the refreshed samples form a ring
    /// of the last two refreshes. So the model follows slow appearance change
    /// (illumination) without forgetting the target, and a wrong refresh is forgotten two
    /// refreshes later. A refreshed model is kept only if it separates the box from its ring
    /// on this frame at least as well as the old one (else everything is restored).
    pub(super) fn refresh_if_due(&mut self, mut f: RefreshFrame) -> Result<bool> {
        if !self.refresh.due || self.refresh.pool_feats.is_empty() {
            return Ok(false);
        }
        self.refresh.due = false;
        self.refresh.since = 0;
        let n_new = ((self.refresh.anchor_len as f32) * self.refresh_cfg.share).round() as usize;
        if n_new < 2 {
            return Ok(false);
        }
        let r = &self.refresh;
        let saved = (
            self.model.clone(),
            r.centres.clone(),
            r.pool_feats.clone(),
            r.pool_labels.clone(),
            r.ring_pos,
        );
        let Some((pts, labels)) = new_samples(&f.bbox, f.frame, n_new, f.rng) else {
            return Ok(false);
        };
        let mut feats = Vec::with_capacity(pts.len());
        f.eval.features(f.frame, &pts, f.params, &mut feats)?;
        self.refresh.add(feats, labels, n_new);
        let r = &mut self.refresh;
        crate::model::kmeans::lloyd(&r.pool_feats, &mut r.centres, 5, self.circular);
        let r = &self.refresh;
        let new_model = self.rules(&r.pool_feats, &r.pool_labels, &r.centres);
        // validate on this frame: keep the new model only if it separates the box from its
        // ring at least as well as the old one did
        let c_old = self.refresh.contrast_with(&mut f, &saved.0)?;
        let c_new = self.refresh.contrast_with(&mut f, &new_model)?;
        if c_new >= c_old {
            self.model = new_model;
            Ok(true)
        } else {
            let r = &mut self.refresh;
            (
                self.model,
                r.centres,
                r.pool_feats,
                r.pool_labels,
                r.ring_pos,
            ) = saved;
            f.eval.set_model(&self.model)?;
            Ok(false)
        }
    }
}

/// `n` samples of the frame around box `b`: half inside its inner 80 % (label 1), half in
/// the band between 1.3× and 3× it (label 0); none when the inner box is under a pixel.
fn new_samples(b: &BBox, frame: &Frame, n: usize, rng: &mut Rng) -> Option<(Vec<Point>, Vec<f32>)> {
    let inner = b.scaled(0.8).clip_to(frame.width, frame.height);
    let outer = b.scaled(3.0).clip_to(frame.width, frame.height);
    let near = b.scaled(1.3);
    let mut pts = Vec::with_capacity(n);
    let mut labels = Vec::with_capacity(n);
    let pick = |r: &BBox, rng: &mut Rng| -> Point {
        let x0 = r.x.floor().max(0.0) as u32;
        let y0 = r.y.floor().max(0.0) as u32;
        let x1 = ((r.x + r.w).ceil() as u32).max(x0 + 1);
        let y1 = ((r.y + r.h).ceil() as u32).max(y0 + 1);
        [rng.random_range(x0..x1), rng.random_range(y0..y1)]
    };
    if inner.w < 1.0 || inner.h < 1.0 {
        return None;
    }
    for _ in 0..n / 2 {
        pts.push(pick(&inner, rng));
        labels.push(1.0);
    }
    let mut tries = 0;
    while pts.len() < n && tries < 50 * n {
        tries += 1;
        let p = pick(&outer, rng);
        if !crate::model::sampling::inside(&near, p) {
            pts.push(p);
            labels.push(0.0);
        }
    }
    Some((pts, labels))
}

impl RefreshState {
    /// The new samples join the pool: the first frame's samples are the anchor and stay;
    /// the recent part is a ring of `2 n_new`.
    fn add(&mut self, feats: Vec<Feature>, labels: Vec<f32>, n_new: usize) {
        let cap = self.anchor_len + n_new * 2;
        for (f, l) in feats.into_iter().zip(labels) {
            if self.pool_feats.len() < cap {
                self.pool_feats.push(f);
                self.pool_labels.push(l);
            } else {
                let k = self.anchor_len + self.ring_pos % (cap - self.anchor_len);
                self.pool_feats[k] = f;
                self.pool_labels[k] = l;
                self.ring_pos += 1;
            }
        }
    }

    /// The contrast of the frame's box under `model` (which stays set in the evaluator).
    fn contrast_with(&mut self, f: &mut RefreshFrame, model: &Llnf) -> Result<f32> {
        f.eval.set_model(model)?;
        self.grid
            .build(&f.region, f.frame_samples, &mut self.points);
        let r = f
            .eval
            .evaluate(f.frame, &self.points, f.params, &mut self.ys);
        self.grid.integrate(&self.ys, 0);
        r?;
        Ok(self.grid.contrast(&f.bbox, f.ring_scale))
    }
}
