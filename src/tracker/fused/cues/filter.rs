//! The correlation filter's cue: the translation filter's response over the window (HOG and
//! grey levels, [`crate::cf`]), judged against the target's reference response
//! ([`Reference`]). Its confidence, the response over the reference, decides found and lost;
//! below `cf_lost` of the reference it puts the first window's peak in doubt, and a peak
//! read elsewhere must reach `cf_reacquire` of it to replace that one or end a loss; another
//! size must raise it by `cf_reacquire_scale_gain`. It learns confident frames.
//!
//! CPU only: a few FFTs of one window a frame (`crate::cf`).

use super::{Cue, Floor, Gate, View};
use crate::cf::filter::Translation;
use crate::cf::hog::PatchGeom;
use crate::config::{CfConfig, ConfidenceConfig};
use crate::tracker::fused::reference::Reference;

pub(in crate::tracker::fused) struct FilterCue {
    trans: Translation,
    conf: ConfidenceConfig,
    weight: f32,
    learning_rate: f32,
    reference: Reference,
    /// The reference this frame is judged against (set by `begin`).
    refv: f32,
    /// The window the filter observed last in this frame: learning reads its spectrum.
    last: Option<PatchGeom>,
    /// The last confident frame's training, not done yet: the target this many cells off
    /// the centre of the last window observed.
    pending: Option<(f32, f32)>,
}

impl FilterCue {
    pub(in crate::tracker::fused) fn new(cfg: &CfConfig, trans: Translation) -> FilterCue {
        FilterCue {
            trans,
            conf: cfg.confidence,
            weight: 1.0 - cfg.cues.colour.weight,
            learning_rate: cfg.learning_rate,
            reference: Reference::default(),
            refv: 1.0,
            last: None,
            pending: None,
        }
    }

    /// The window's cells (`cells_w`, `cells_h`).
    pub(in crate::tracker::fused) fn cells(&self) -> (usize, usize) {
        (self.trans.cells_w, self.trans.cells_h)
    }

    fn observe(&mut self, v: &mut View) {
        self.trans.observe(v.fusion.frame, v.grey, &v.geom);
        self.last = Some(v.geom);
    }
}

impl Cue for FilterCue {
    fn weight(&self) -> f32 {
        self.weight
    }

    /// Read whatever its weight: it carries the found flag.
    fn active(&self) -> bool {
        true
    }

    fn score(&mut self, v: &mut View, out: &mut [f32]) {
        self.observe(v);
        out.copy_from_slice(self.trans.detect());
    }

    /// The first frame: the filter is the target's window `v`.
    fn start(&mut self, v: &mut View) {
        self.observe(v);
        self.trans.train(self.learning_rate, 0.0, 0.0);
    }

    fn begin(&mut self, near: f32) {
        self.refv = self.reference.or(near);
    }

    fn floor(&self, gate: Gate) -> Floor {
        let c = &self.conf;
        match gate {
            Gate::Doubt => Floor::at_least(c.lost * self.refv),
            Gate::Far | Gate::Reacquire => Floor::at_least(c.reacquire * self.refv),
            Gate::Follow => Floor::at_least(c.follow_lost * self.refv),
            Gate::Shown => Floor::at_least(c.found_near * self.refv),
        }
    }

    fn beats(&self, cur: f32) -> f32 {
        (1.0 + self.conf.reacquire_scale_gain) * cur
    }

    fn confidence(&self, x: f32) -> Option<f32> {
        Some(x / self.refv)
    }

    fn establishing(&self) -> bool {
        self.reference.establishing(&self.conf)
    }

    fn found(&mut self, x: f32, confident: bool) {
        self.reference.observe(&self.conf, x, confident);
    }

    /// The window `v` read again when another was observed after it; its training waits
    /// for [`train_pending`](Cue::train_pending) (a shifted label: the filter is
    /// shift-equivariant, so no second extraction at the peak).
    fn learn(&mut self, v: &mut View, cells: (f32, f32)) {
        if self.last != Some(v.geom) {
            self.observe(v);
        }
        self.pending = Some(cells);
    }

    /// Also the end of the frame's windows: the next one read is a new frame's.
    fn train_pending(&mut self) {
        if let Some((dx, dy)) = self.pending.take() {
            self.trans.train(self.learning_rate, dx, dy);
        }
        self.last = None;
    }
}
