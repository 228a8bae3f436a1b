//! The size search that ends a loss (`cf_reacquire_scales`, [`crate::config::ConfidenceConfig`]):
//! while the target was lost its size was not followed, and a target that shrank or grew
//! meanwhile is beyond the reach of the scale filter's pyramid (±7 steps of 4 %). CPU only,
//! like the filters it reads: a handful of filter windows on the frames that end a loss.

use super::{Appearance, Peak};
use crate::tracker::confidence::factor_bounds;
use crate::tracker::fusion::{Fusion, colour_at};

impl Appearance {
    /// The size on the first `reacquire_scale_frames` found frames after a loss: `best` is
    /// this frame's found peak; returns the peak to take (`best`, or one at another size).
    pub(super) fn resize(
        &mut self,
        f: &Fusion,
        best: &Peak,
        found: bool,
        ends_loss: bool,
    ) -> Option<Peak> {
        let c = self.cfg.confidence;
        if ends_loss {
            self.resize_left = c.reacquire_scale_frames;
        }
        if !found {
            self.resize_left = 0;
            return None;
        }
        if self.resize_left == 0 || c.reacquire_scales == 0 {
            return None;
        }
        self.resize_left -= 1;
        Some(self.rescale(f, best))
    }

    /// The size search: the fused peak in a window at `found`'s centre, read at the current
    /// size and at `reacquire_scale_range^(k/n)` of it for `k = ±1…±n`
    /// (`n = reacquire_scales`, within the size bounds). Another size, its box at least
    /// `reacquire_inside` in the frame as any peak that ends a loss, is taken where its
    /// fused peak is the highest and both cues agree it is better: the filter's peak at
    /// least `1 + reacquire_scale_gain` times the current size's, the LLNF's contrast
    /// `reacquire_scale_colour_gain` above it (a box shrunk onto the part of a target coming
    /// back into view, or grown over background that matches the filter, has one cue for it
    /// and not the other). The window of the peak returned is the translation filter's last,
    /// so the frame learns from it.
    fn rescale(&mut self, f: &Fusion, found: &Peak) -> Peak {
        let c = self.cfg.confidence;
        let (lo, hi) = factor_bounds(&c, self.frame_limit(f));
        let n = c.reacquire_scales as i32;
        let f0 = self.factor;
        let range = c.reacquire_scale_range;
        let read = |a: &mut Appearance, to: f32| {
            a.factor = to;
            let (w, h) = a.size();
            let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
            let p = a.peak(f.frame, found.cx, found.cy, &colour);
            let inside = a.inside(f, &p);
            (p, inside)
        };
        let (cur, _) = read(self, f0);
        let (cur_filter, cur_colour) = (cur.filter, cur.colour);
        let (mut best, mut at, mut last) = (cur, f0, f0);
        for k in (-n..=n).filter(|&k| k != 0) {
            let to = (f0 * range.powf(k as f32 / n as f32)).clamp(lo, hi);
            if to == last || to == f0 {
                continue;
            }
            let (p, inside) = read(self, to);
            last = to;
            if inside
                && p.score > best.score
                && p.filter >= (1.0 + c.reacquire_scale_gain) * cur_filter
                && p.colour >= cur_colour + c.reacquire_scale_colour_gain
            {
                (best, at) = (p, to);
            }
        }
        if at == f0 {
            // no other size is better: the peak found stays, and its window is observed
            // again as the filter's last
            self.factor = f0;
            let g = self.geom(found.window.0, found.window.1);
            self.trans.observe(f.frame, &mut self.grey, &g);
            return *found;
        }
        if last != at {
            best = read(self, at).0;
        }
        best
    }
}
