//! The size when a loss ends. While the target was lost its size was not followed, and a
//! target that shrank or grew meanwhile is beyond the reach of the scale filter's pyramid
//! (±7 steps of 4 %): the frames that end a loss search the size again
//! (`cf_reacquire_scales`), and a lost frame whose peaks at the old size do not end the
//! loss looks for the target at other sizes too (`cf_lost_scales`;
//! [`crate::config::ConfidenceConfig`]). CPU only, like the filters it reads: a handful of
//! filter windows on those frames, none on the others.

use super::{Appearance, Peak};
use crate::cf::filter::signed;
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

    /// A lost frame whose peaks at the current size do not end the loss (`cf_lost_scales`):
    /// a target that came closer or went away while lost is no longer seen by the filter
    /// at the old size. The fused peak in a window at the LLNF's best box is read at
    /// `lost_scales` sizes either side of the current one (spaced as the size search's,
    /// within the size bounds). The highest that would end a loss at the current size —
    /// its box `reacquire_inside` in the frame, its filter peak at least `reacquire` of the
    /// reference `refv`, its LLNF contrast at least `weak_colour` — and that both cues say
    /// is better than the current size there (`at_llnf`, the frame's peak at the LLNF's box
    /// at the current size, when it was read; the size search's two margins) ends the loss
    /// at its size. None: the size stays and `None` is returned. Cost: `2·lost_scales`
    /// filter windows on such a frame, none on the others.
    pub(super) fn lost_size(
        &mut self,
        f: &Fusion,
        refv: f32,
        at_llnf: Option<Peak>,
    ) -> Option<Peak> {
        let c = self.cfg.confidence;
        if c.lost_scales == 0 {
            return None;
        }
        let (lo, hi) = factor_bounds(&c, self.frame_limit(f));
        let n = c.lost_scales as i32;
        let f0 = self.factor;
        let (cx, cy) = (f.llnf_box.cx(), f.llnf_box.cy());
        let cur = at_llnf.unwrap_or_else(|| {
            let (w, h) = self.size();
            let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
            self.peak(f.frame, cx, cy, &colour)
        });
        let mut best: Option<(Peak, f32)> = None;
        let mut last = f0;
        for k in (-n..=n).filter(|&k| k != 0) {
            let to = (f0 * c.reacquire_scale_range.powf(k as f32 / n as f32)).clamp(lo, hi);
            if to == last || to == f0 {
                continue;
            }
            last = to;
            self.factor = to;
            let (w, h) = self.size();
            let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
            // the LLNF's cue of every cell of the window, without the filter's (a lookup
            // each): where none reaches the thresholds, no peak of the window can
            let need = c
                .weak_colour
                .max(cur.colour + c.reacquire_scale_colour_gain);
            if self.window_colour_max(cx, cy, &colour) < need - 1e-3 {
                continue;
            }
            let p = self.peak(f.frame, cx, cy, &colour);
            if p.filter >= c.reacquire * refv
                && p.colour >= c.weak_colour
                && p.filter >= (1.0 + c.reacquire_scale_gain) * cur.filter
                && p.colour >= cur.colour + c.reacquire_scale_colour_gain
                && self.inside(f, &p)
                && best.is_none_or(|(b, _)| p.score > b.score)
            {
                best = Some((p, to));
            }
        }
        let Some((p, to)) = best else {
            self.factor = f0;
            return None;
        };
        self.factor = to;
        if last != to {
            // the filter's last window is the peak's: the frame learns from it
            let g = self.geom(p.window.0, p.window.1);
            self.trans.observe(f.frame, &mut self.grey, &g);
        }
        Some(p)
    }

    /// The highest LLNF cue `colour` of the cells of the window centred at `(cx, cy)` at
    /// the current size: the cue [`Appearance::peak`] mixes in at each cell, so a peak's
    /// `colour` is one of these values (to rounding).
    fn window_colour_max(&self, cx: f32, cy: f32, colour: &dyn Fn(f32, f32) -> f32) -> f32 {
        let g = self.geom(cx, cy);
        let (cw, ch) = (self.trans.cells_w, self.trans.cells_h);
        let (px, py) = (g.src_w / cw as f32, g.src_h / ch as f32);
        let mut m = f32::NEG_INFINITY;
        for j in 0..ch {
            let dy = signed(j, ch);
            for i in 0..cw {
                m = m.max(colour(cx + signed(i, cw) * px, cy + dy * py));
            }
        }
        m
    }
}
