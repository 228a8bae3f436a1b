//! The size when a loss ends. While the target was lost its size was not followed, and a
//! target that shrank or grew meanwhile is beyond the reach of the scale filter's pyramid
//! (±7 steps of 4 %): the frames that end a loss search the size again
//! (`cf_reacquire_scales`), and a lost frame whose peaks at the old size do not end the
//! loss looks for the target at other sizes too (`cf_lost_scales`;
//! [`crate::config::ConfidenceConfig`]). CPU only, like the filters it reads: a handful of
//! filter windows on those frames, none on the others.

use super::cues::{Gate, Peak};
use super::reference::factor_bounds;
use super::{FusedEstimator, Fusion};

impl FusedEstimator {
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
    /// fused peak is the highest and every cue agrees it is better ([`super::cues::Cue::beats`]:
    /// the filter's peak at least `1 + reacquire_scale_gain` times the current size's, the
    /// LLNF's contrast `reacquire_scale_colour_gain` above it; a box shrunk onto the part of
    /// a target coming back into view, or grown over background that matches the filter,
    /// has one cue for it and not the other).
    fn rescale(&mut self, f: &Fusion, found: &Peak) -> Peak {
        let n = self.cfg.confidence.reacquire_scales;
        let cur = self.peak(f, found.cx, found.cy);
        // no other size better: the peak found stays
        self.other_size(f, (found.cx, found.cy), &cur, n, None)
            .unwrap_or(*found)
    }

    /// A lost frame whose peaks at the current size do not end the loss (`cf_lost_scales`):
    /// a target that came closer or went away while lost is no longer seen by the filter
    /// at the old size. The size search of [`Self::rescale`] at the LLNF's best box, over
    /// `lost_scales` sizes either side, its sizes' peaks also held to what ends any loss
    /// ([`Gate::Reacquire`]). `at_llnf`: the frame's peak at the LLNF's box at the current
    /// size, when it was read. Cost: at most `2·lost_scales` filter windows on such a frame,
    /// none on the others.
    pub(super) fn lost_size(&mut self, f: &Fusion, at_llnf: Option<Peak>) -> Option<Peak> {
        let c = self.cfg.confidence;
        if c.lost_scales == 0 {
            return None;
        }
        let (cx, cy) = (f.llnf_box.cx(), f.llnf_box.cy());
        let cur = at_llnf.unwrap_or_else(|| self.peak(f, cx, cy));
        self.other_size(f, (cx, cy), &cur, c.lost_scales, Some(Gate::Reacquire))
    }

    /// The size search's core: the fused peak in a window at `(cx, cy)` at
    /// `reacquire_scale_range^(k/n)` of the current size for `k = ±1…±n` (within the size
    /// bounds), against `cur`, the peak there at the current size. The highest that beats
    /// `cur`'s fused score, has its box `reacquire_inside` in the frame, beats `cur` on every
    /// cue and clears `gate`'s floors is returned, with the size set to it. None: the size
    /// is left as it was. A size whose window some cue's cheap bound rules out is not read:
    /// its peak could not pass (the same result, no HOG).
    fn other_size(
        &mut self,
        f: &Fusion,
        (cx, cy): (f32, f32),
        cur: &Peak,
        n: usize,
        gate: Option<Gate>,
    ) -> Option<Peak> {
        let c = self.cfg.confidence;
        let (lo, hi) = factor_bounds(&c, self.frame_limit(f));
        let f0 = self.factor;
        // the winner and its size; the last size looked at
        let (mut best, mut last) = (None::<(Peak, f32)>, f0);
        let n = n as i32;
        for k in (-n..=n).filter(|&k| k != 0) {
            let to = (f0 * c.reacquire_scale_range.powf(k as f32 / n as f32)).clamp(lo, hi);
            if to == last || to == f0 {
                continue;
            }
            last = to;
            self.factor = to;
            if self.cannot_beat(f, (cx, cy), cur, gate) {
                continue;
            }
            let p = self.peak(f, cx, cy);
            let beaten = best.map_or(cur.score, |(b, _)| b.score);
            if p.score > beaten && self.cues.beats(&p, cur, gate) && self.inside(f, &p) {
                best = Some((p, to));
            }
        }
        let Some((p, to)) = best else {
            self.factor = f0;
            return None;
        };
        self.factor = to;
        Some(p)
    }
}
