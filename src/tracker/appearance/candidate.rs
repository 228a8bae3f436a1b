//! What a peak read in another window than the first must pass: the box mostly inside the
//! frame, and for replacing the first window's peak and ending a loss, both cues.

use super::{Appearance, Peak};
use crate::geometry::BBox;
use crate::tracker::fusion::Fusion;

impl Appearance {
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

    /// Whether a peak read in another window than the first may replace the first one's and
    /// end a loss: a higher fused score than `near`'s, the filter's peak at least `reacquire`
    /// of the reference `refv`, the LLNF's contrast above `colour_floor` (`colour_strict`:
    /// strictly), the box [`inside`](Self::inside) the frame. The far window and the coast
    /// window ask it with their own LLNF floor.
    pub(super) fn replaces(
        &self,
        f: &Fusion,
        p: &Peak,
        near: &Peak,
        refv: f32,
        (colour_floor, colour_strict): (f32, bool),
    ) -> bool {
        let colour_ok = if colour_strict {
            p.colour > colour_floor
        } else {
            p.colour >= colour_floor
        };
        p.score > near.score
            && p.filter >= self.cfg.confidence.reacquire * refv
            && colour_ok
            && self.inside(f, p)
    }
}
