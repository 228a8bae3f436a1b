//! What a peak read in another window than the first must pass: the box mostly inside the
//! frame, and for replacing the first window's peak and ending a loss, every cue's floor.

use super::cues::{Gate, Peak};
use super::{FusedEstimator, Fusion};
use crate::geometry::BBox;

impl FusedEstimator {
    /// Whether at least `reacquire_inside` of a box of the current size at `p` lies inside
    /// the frame: evidence read on a box mostly outside comes from replicated border pixels,
    /// so such a peak neither replaces the near one, nor ends a loss, nor sets a new size.
    pub(super) fn inside(&self, f: &Fusion, p: &Peak) -> bool {
        let (w, h) = self.size();
        BBox::from_center(p.cx, p.cy, w, h)
            .clip_to(f.width, f.height)
            .area()
            >= self.cfg.confidence.reacquire_inside * w * h
    }

    /// Whether a peak read in another window than the first may replace the first one's
    /// (`near`) and end a loss: a higher fused score, every cue clear of its floor of
    /// `gate` (the far window: [`Gate::Far`], the coast window: [`Gate::Reacquire`]), the
    /// box [`inside`](Self::inside) the frame.
    pub(super) fn replaces(&self, f: &Fusion, p: &Peak, near: &Peak, gate: Gate) -> bool {
        p.score > near.score && self.cues.clear(p, gate) && self.inside(f, p)
    }
}
