//! The cautious model refresh on confident frames, validated on the frame before it is kept.

use super::Tracker;
use crate::Rng;
use crate::error::Result;
use crate::features::{Feature, HueMode};
use crate::frame::Frame;
use crate::geometry::{BBox, Point};
use crate::model::assign;
use crate::model::llnf::Llnf;
use rand::Rng as _;

/// The refresh's state: the sample pool (the first frame's samples, an anchor never
/// replaced, then a ring of the last two refreshes), the clusters it refines, and when the
/// next refresh is due.
#[derive(Debug, Default)]
pub(super) struct RefreshState {
    pub(super) pool_feats: Vec<Feature>,
    pub(super) pool_labels: Vec<f32>,
    pub(super) centres: Vec<Feature>,
    /// Found frames since the last refresh.
    pub(super) since: usize,
    /// Refresh after this frame's estimate.
    pub(super) due: bool,
    /// How many of the pool's samples are the first frame's.
    pub(super) anchor_len: usize,
    /// The next slot of the ring.
    pub(super) ring_pos: usize,
}

impl Tracker {
    /// The cautious model refresh (after `finish`, on the same frame): when the last frame
    /// was confidently found and `refresh_interval` frames have passed, `refresh_share × N`
    /// samples of this frame — half inside the inner 80 % of the box (label 1), half in the
    /// band between 1.3× and 3× the box (label 0), leaving out the uncertain edge — join the
    /// sample pool, and the clusters are refined by a few Lloyd iterations from the current
    /// centres before the LLNF is rebuilt. The first frame's `N` samples are an anchor that
    /// is never replaced; the refreshed samples form a ring of the last two refreshes. So
    /// the model follows slow appearance change (illumination) without forgetting the
    /// target, and a wrong refresh is forgotten two refreshes later. A refreshed model is kept
    /// only if it separates the box from its ring on this frame at least as well as the old
    /// one (else everything is restored).
    pub(super) fn refresh_if_due(&mut self, frame: &Frame) -> Result<bool> {
        if !self.refresh.due || self.refresh.pool_feats.is_empty() {
            return Ok(false);
        }
        self.refresh.due = false;
        self.refresh.since = 0;
        let n_new = ((self.refresh.anchor_len as f32) * self.cfg.refresh_share).round() as usize;
        if n_new < 2 {
            return Ok(false);
        }
        let saved = (
            self.model.clone(),
            self.refresh.centres.clone(),
            self.refresh.pool_feats.clone(),
            self.refresh.pool_labels.clone(),
            self.refresh.ring_pos,
        );
        let b = self.bbox;
        let inner = b.scaled(0.8).clip_to(self.width, self.height);
        let outer = b.scaled(3.0).clip_to(self.width, self.height);
        let near = b.scaled(1.3);
        let mut pts = Vec::with_capacity(n_new);
        let mut labels = Vec::with_capacity(n_new);
        let pick = |r: &BBox, rng: &mut Rng| -> Point {
            let x0 = r.x.floor().max(0.0) as u32;
            let y0 = r.y.floor().max(0.0) as u32;
            let x1 = ((r.x + r.w).ceil() as u32).max(x0 + 1);
            let y1 = ((r.y + r.h).ceil() as u32).max(y0 + 1);
            [rng.random_range(x0..x1), rng.random_range(y0..y1)]
        };
        if inner.w < 1.0 || inner.h < 1.0 {
            return Ok(false);
        }
        for _ in 0..n_new / 2 {
            pts.push(pick(&inner, &mut self.rng));
            labels.push(1.0);
        }
        let mut tries = 0;
        while pts.len() < n_new && tries < 50 * n_new {
            tries += 1;
            let p = pick(&outer, &mut self.rng);
            if !crate::model::sampling::inside(&near, p) {
                pts.push(p);
                labels.push(0.0);
            }
        }
        let mut feats = Vec::with_capacity(pts.len());
        self.eval.features(frame, &pts, &self.fparams, &mut feats)?;
        // the first frame's samples are the anchor and stay; the recent part is a ring
        let cap = self.refresh.anchor_len + n_new * 2;
        for (f, l) in feats.into_iter().zip(labels) {
            if self.refresh.pool_feats.len() < cap {
                self.refresh.pool_feats.push(f);
                self.refresh.pool_labels.push(l);
            } else {
                let k = self.refresh.anchor_len
                    + self.refresh.ring_pos % (cap - self.refresh.anchor_len);
                self.refresh.pool_feats[k] = f;
                self.refresh.pool_labels[k] = l;
                self.refresh.ring_pos += 1;
            }
        }
        let circ = self.cfg.features.hue == HueMode::Circular;
        crate::model::kmeans::lloyd(&self.refresh.pool_feats, &mut self.refresh.centres, 5, circ);
        let asg = assign(&self.refresh.pool_feats, &self.refresh.centres, circ);
        let cfg = &self.cfg;
        self.model = Llnf::from_clusters(
            &self.refresh.pool_feats,
            &self.refresh.pool_labels,
            &self.refresh.centres,
            &asg,
            cfg.sigma,
            cfg.sigma_floor,
            circ,
        );
        self.model.weight_dimensions(&self.cfg.feature_weights);
        // validate on this frame: keep the new model only if it separates the box from its
        // ring at least as well as the old one did
        let region = self.search_region(&b);
        let new_model = std::mem::replace(&mut self.model, saved.0.clone());
        let c_old = self.contrast_with(frame, &region, &b, &saved.0)?;
        let c_new = self.contrast_with(frame, &region, &b, &new_model)?;
        if c_new >= c_old {
            self.model = new_model;
            Ok(true)
        } else {
            (
                self.model,
                self.refresh.centres,
                self.refresh.pool_feats,
                self.refresh.pool_labels,
                self.refresh.ring_pos,
            ) = saved;
            self.eval.set_model(&self.model)?;
            Ok(false)
        }
    }

    /// The contrast of box `b` on `frame` under `model` (which stays set in the evaluator).
    pub(super) fn contrast_with(
        &mut self,
        frame: &Frame,
        region: &BBox,
        b: &BBox,
        model: &Llnf,
    ) -> Result<f32> {
        self.eval.set_model(model)?;
        self.grid
            .build(region, self.cfg.frame_samples, &mut self.points);
        let mut ys = std::mem::take(&mut self.ys);
        let r = self
            .eval
            .evaluate(frame, &self.points, &self.fparams, &mut ys);
        self.grid.integrate(&ys, 0);
        self.ys = ys;
        r?;
        Ok(self.grid.contrast(b, self.cfg.ring_scale))
    }
}
