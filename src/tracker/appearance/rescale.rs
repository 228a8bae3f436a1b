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
        let n = self.cfg.confidence.reacquire_scales;
        let (w, h) = self.size();
        let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
        let cur = self.peak(f.frame, found.cx, found.cy, &colour);
        let any = (f32::NEG_INFINITY, f32::NEG_INFINITY);
        match self.other_size(f, (found.cx, found.cy), &cur, n, any) {
            Some(p) => p,
            None => {
                // no other size is better: the peak found stays, and its window is
                // observed again as the filter's last
                let g = self.geom(found.window.0, found.window.1);
                self.trans.observe(f.frame, &mut self.grey, &g);
                *found
            }
        }
    }

    /// A lost frame whose peaks at the current size do not end the loss (`cf_lost_scales`):
    /// a target that came closer or went away while lost is no longer seen by the filter
    /// at the old size. The size search of [`Self::rescale`] at the LLNF's best box, over
    /// `lost_scales` sizes either side, its sizes' peaks also held to what ends any loss:
    /// the filter's peak at least `reacquire` of the reference `refv`, the LLNF's contrast at
    /// least `weak_colour`. `at_llnf`: the frame's peak at the LLNF's box at the current
    /// size, when it was read. Cost: at most `2·lost_scales` filter windows on such a frame,
    /// none on the others.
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
        let (cx, cy) = (f.llnf_box.cx(), f.llnf_box.cy());
        let cur = at_llnf.unwrap_or_else(|| {
            let (w, h) = self.size();
            let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
            self.peak(f.frame, cx, cy, &colour)
        });
        let floor = (c.reacquire * refv, c.weak_colour);
        self.other_size(f, (cx, cy), &cur, c.lost_scales, floor)
    }

    /// The size search's core: the fused peak in a window at `(cx, cy)` at
    /// `reacquire_scale_range^(k/n)` of the current size for `k = ±1…±n` (within the size
    /// bounds), against `cur`, the peak there at the current size. The highest that beats
    /// `cur`'s fused score, has its box `reacquire_inside` in the frame, has both cues
    /// better than `cur`'s (the filter's at least `1 + reacquire_scale_gain` times, the
    /// LLNF's `reacquire_scale_colour_gain` above) and at least `floor` (filter, LLNF) is
    /// returned, with the size set to it and its window the translation filter's last, so
    /// the frame learns from it. None: the size is left as it was (the filter's last window
    /// is then one of the search's). A size where no cell of the window has the LLNF cue
    /// asked for is not read: its peak could not pass (the same result, no HOG).
    fn other_size(
        &mut self,
        f: &Fusion,
        (cx, cy): (f32, f32),
        cur: &Peak,
        n: usize,
        floor: (f32, f32),
    ) -> Option<Peak> {
        let c = self.cfg.confidence;
        let (lo, hi) = factor_bounds(&c, self.frame_limit(f));
        let f0 = self.factor;
        let filter_min = floor.0.max((1.0 + c.reacquire_scale_gain) * cur.filter);
        let colour_min = floor.1.max(cur.colour + c.reacquire_scale_colour_gain);
        // the winner and its size; the last size looked at; the last whose window was read
        let (mut best, mut last, mut read) = (None::<(Peak, f32)>, f0, f0);
        let n = n as i32;
        for k in (-n..=n).filter(|&k| k != 0) {
            let to = (f0 * c.reacquire_scale_range.powf(k as f32 / n as f32)).clamp(lo, hi);
            if to == last || to == f0 {
                continue;
            }
            last = to;
            self.factor = to;
            let (w, h) = self.size();
            let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
            if self.window_colour_max(cx, cy, &colour) < colour_min - 1e-3 {
                continue;
            }
            let p = self.peak(f.frame, cx, cy, &colour);
            read = to;
            let beaten = best.map_or(cur.score, |(b, _)| b.score);
            if p.score > beaten
                && p.filter >= filter_min
                && p.colour >= colour_min
                && self.inside(f, &p)
            {
                best = Some((p, to));
            }
        }
        let Some((p, to)) = best else {
            self.factor = f0;
            return None;
        };
        self.factor = to;
        if read != to {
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
