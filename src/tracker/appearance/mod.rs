//! The fused estimator of the default preset: the LLNF contrast map of [`search`](super::search)
//! and a correlation filter on shape and texture ([`crate::cf`]) scored together, the box's
//! extent from a scale filter, the confidence from the fused peak against its running level.
//!
//! Per frame: the translation filter's response over a window around the predicted centre
//! (and, while lost or after a whole-frame re-check, around the LLNF's best box too) is
//! mixed with the LLNF contrast of a box of the current size at each cell,
//! `(1 − merge)·cf + merge·contrast / contrast₀`; the best cell (refined to a fraction of a
//! cell) is the new centre, the scale filter then gives the size. The fused peak is the
//! confidence: below `lost_ratio ×` its running level the target is lost. The filters learn
//! only from frames whose confidence is at least `update_ratio ×` that level, so an
//! occluder or a look-alike is not learnt.

use super::confidence::{Reference, bounded_factor};
use super::fusion::{Fused, Fusion, colour_at};
use crate::cf::Layout;
use crate::cf::filter::{ScaleFilter, Translation, parabola_offset, signed};
use crate::cf::hog::{GreyPlane, PatchGeom};
use crate::config::CfConfig;
use crate::frame::Frame;
use crate::geometry::BBox;

mod candidate;
mod coast;
mod rescale;

/// The filters and their geometry, learnt at `init`.
pub(super) struct Appearance {
    cfg: CfConfig,
    trans: Translation,
    scale: ScaleFilter,
    /// The window's size for the target at the scale of `init` (frame pixels).
    win: (f32, f32),
    /// The target's size at `init`; the current size is `base · factor`.
    base: (f32, f32),
    factor: f32,
    /// Running level of the fused confidence (0 until the first update).
    level: f32,
    fused: Vec<f32>,
    /// The reference of the confidence (`cf.confidence.ref_frames > 0`).
    reference: Reference,
    /// The last frame's filter training, not done yet (see [`Appearance::train_pending`]).
    pending: Pending,
    /// The frame's grey levels that this frame's patches read (reset per frame).
    grey: GreyPlane,
    /// Frames left in which the size is searched again (`rescale.rs`).
    resize_left: u32,
    /// Found frames since the last lost one, this frame's included (None: never lost).
    refound: Option<u32>,
    /// The track's recent motion, for the window searched while lost (`coast.rs`).
    coast: coast::Coast,
}

/// The training a confident frame leaves for later: both filters' samples are already
/// taken from that frame, so what remains needs no frame and can run after the answer is
/// out (the TraX server does it while the client reads the answer); it runs before the
/// filters are next used, so the results are the same whenever it runs.
#[derive(Debug, Default, Clone, Copy)]
struct Pending {
    /// The translation filter learns its last window with the target this many cells off
    /// its centre.
    trans: Option<(f32, f32)>,
    /// The scale filter learns its last pyramid with the target this many steps off.
    scale: Option<f32>,
}

/// One window's best position.
#[derive(Clone, Copy)]
struct Peak {
    cx: f32,
    cy: f32,
    score: f32,
    /// The offset from the window's centre, in cells.
    cells: (f32, f32),
    /// The window's centre.
    window: (f32, f32),
    /// The translation filter's response and the LLNF term at the fused peak.
    filter: f32,
    colour: f32,
}

impl Appearance {
    pub(super) fn new(cfg: CfConfig, frame: &Frame, b: &BBox) -> Appearance {
        let l = Layout::new(&cfg, b);
        let mut a = Appearance {
            cfg,
            trans: l.translation(&cfg),
            scale: l.scale(&cfg),
            win: l.window(),
            base: (b.w, b.h),
            factor: 1.0,
            level: 0.0,
            fused: Vec::new(),
            reference: Reference::default(),
            pending: Pending::default(),
            grey: GreyPlane::default(),
            resize_left: 0,
            refound: None,
            coast: coast::Coast::default(),
        };
        a.learn(frame, b.cx(), b.cy());
        a
    }

    fn geom(&self, cx: f32, cy: f32) -> PatchGeom {
        PatchGeom {
            cx,
            cy,
            src_w: self.win.0 * self.factor,
            src_h: self.win.1 * self.factor,
            cells_w: self.trans.cells_w,
            cells_h: self.trans.cells_h,
        }
    }

    /// The training the last frame left (both filters' models updated with the samples it
    /// took); a no-op when none is pending.
    pub(super) fn train_pending(&mut self) {
        let p = std::mem::take(&mut self.pending);
        if let Some((dx, dy)) = p.trans {
            self.trans.train(self.cfg.learning_rate, dx, dy);
        }
        if let Some(d) = p.scale {
            self.scale.train(self.cfg.scale_learning_rate, d);
        }
    }

    /// The largest size factor the frame allows: the first box's shorter side scaled to
    /// the frame's shorter side (at least 1).
    fn frame_limit(&self, f: &Fusion) -> f32 {
        (f.width.min(f.height) as f32 / self.base.0.min(self.base.1)).max(1.0)
    }

    /// The running level of the fused confidence (0 until the first confident update).
    pub(super) fn level(&self) -> f32 {
        self.level
    }

    /// The current target size.
    pub(super) fn size(&self) -> (f32, f32) {
        (self.base.0 * self.factor, self.base.1 * self.factor)
    }

    /// Learn the target centred at `(cx, cy)` at the current size (the first time, the
    /// filters are the frame's).
    fn learn(&mut self, frame: &Frame, cx: f32, cy: f32) {
        let g = self.geom(cx, cy);
        self.trans.observe(frame, &mut self.grey, &g);
        self.trans.train(self.cfg.learning_rate, 0.0, 0.0);
        if self.scale.n > 1 {
            let (w, h) = self.size();
            self.scale.observe(frame, &mut self.grey, cx, cy, w, h);
            self.scale.train(self.cfg.scale_learning_rate, 0.0);
        }
    }

    /// The best fused position in the window centred at `(cx, cy)`; `colour(x, y)` is the
    /// normalised LLNF contrast of a box of the current size centred there.
    fn peak(&mut self, frame: &Frame, cx: f32, cy: f32, colour: &dyn Fn(f32, f32) -> f32) -> Peak {
        let g = self.geom(cx, cy);
        self.trans.observe(frame, &mut self.grey, &g);
        let (cw, ch) = (self.trans.cells_w, self.trans.cells_h);
        let (px, py) = (g.src_w / cw as f32, g.src_h / ch as f32);
        let merge = self.cfg.merge;
        let r = self.trans.detect();
        self.fused.clear();
        self.fused.resize(cw * ch, 0.0);
        let (mut best, mut bi) = (f32::NEG_INFINITY, 0usize);
        for j in 0..ch {
            let dy = signed(j, ch);
            for i in 0..cw {
                let dx = signed(i, cw);
                let k = j * cw + i;
                let c = if merge > 0.0 {
                    colour(cx + dx * px, cy + dy * py)
                } else {
                    0.0
                };
                let f = (1.0 - merge) * r[k] + merge * c;
                self.fused[k] = f;
                if f > best {
                    (best, bi) = (f, k);
                }
            }
        }
        let (bx, by) = (bi % cw, bi / cw);
        let at = |i: usize, j: usize| self.fused[j * cw + i];
        let ox = parabola_offset(at((bx + cw - 1) % cw, by), best, at((bx + 1) % cw, by));
        let oy = parabola_offset(at(bx, (by + ch - 1) % ch), best, at(bx, (by + 1) % ch));
        let (sx, sy) = (signed(bx, cw) + ox, signed(by, ch) + oy);
        let filter = r[bi];
        Peak {
            cx: cx + sx * px,
            cy: cy + sy * py,
            score: best,
            cells: (sx, sy),
            window: (cx, cy),
            filter,
            colour: if merge > 0.0 {
                (best - (1.0 - merge) * filter) / merge
            } else {
                0.0
            },
        }
    }
}

impl Appearance {
    /// The fused estimate.
    pub(super) fn estimate(&mut self, f: &Fusion) -> Fused {
        self.train_pending();
        self.grey.reset();
        if self.cfg.confidence.ref_frames > 0 {
            return self.estimate_referenced(f);
        }
        let (w, h) = self.size();
        let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
        let (pred, llnf_box) = (&f.pred, &f.llnf_box);
        let mut jumped = f.jumped;
        let mut best = self.peak(f.frame, pred.cx(), pred.cy(), &colour);
        // the filter's spectrum is that of the window `best` came from
        let mut observed = true;
        // the LLNF's best box is a second window's centre when the track is lost, after a
        // re-check, or when it lies away from the first window's middle (fast motion the
        // window cannot reach; the LLNF's region is wider)
        let g = self.geom(pred.cx(), pred.cy());
        let far = (llnf_box.cx() - pred.cx()).abs() > 0.25 * g.src_w
            || (llnf_box.cy() - pred.cy()).abs() > 0.25 * g.src_h;
        if f.lost || jumped || far {
            let other = self.peak(f.frame, llnf_box.cx(), llnf_box.cy(), &colour);
            if other.score > best.score {
                best = other;
            } else {
                jumped = false;
                observed = false;
            }
        }
        let level = if self.level > 0.0 {
            self.level
        } else {
            best.score
        };
        let found = best.score > 0.0 && best.score >= f.ratio * level;
        let (cx, cy) = (
            best.cx.clamp(0.0, f.width as f32),
            best.cy.clamp(0.0, f.height as f32),
        );
        if found {
            self.follow(f, &best, (cx, cy), level, observed);
        }
        let (nw, nh) = self.size();
        Fused {
            bbox: BBox::from_center(cx, cy, nw, nh),
            score: best.score,
            confidence: best.score,
            found,
            jumped,
        }
    }

    /// The fused estimate with the confidence against the reference
    /// ([`super::confidence`]): the filter's peak over the reference is the score; a far
    /// window replaces the one at the prediction only when that one is weak and the far one
    /// is confirmed by both cues; the filters learn, and the scale changes (bounded), only
    /// on confident frames. The reported confidence is the weaker cue: a peak the filter
    /// finds where the LLNF sees little of the target's colours (an occluder with the
    /// target's texture, a drifted box) is not a confident frame, nor the reverse.
    fn estimate_referenced(&mut self, f: &Fusion) -> Fused {
        let c = self.cfg.confidence;
        let (w, h) = self.size();
        let colour = |x: f32, y: f32| colour_at(f, w, h, x, y);
        let (pred, llnf_box) = (&f.pred, &f.llnf_box);
        let mut jumped = f.jumped;
        let mut best = self.peak(f.frame, pred.cx(), pred.cy(), &colour);
        let mut observed = true;
        let refv = self.reference.or(best.filter);
        let g = self.geom(pred.cx(), pred.cy());
        let far = (llnf_box.cx() - pred.cx()).abs() > 0.25 * g.src_w
            || (llnf_box.cy() - pred.cy()).abs() > 0.25 * g.src_h;
        // the near peak is in doubt when either cue is: the filter's window also learns the
        // background around the target, and on it the filter can keep its reference while
        // the LLNF sees none of the target's colours
        let filter_weak = best.filter < c.lost * refv;
        let weak = filter_weak || (self.cfg.merge > 0.0 && best.colour < c.weak_colour);
        // a far candidate never replaces a near one on score alone; one looked at only for
        // the near peak's weak LLNF cue must have the LLNF see the target where it is
        let colour_only = !(f.lost || jumped || filter_weak);
        // while lost, a window where the track's last motion would have taken the target
        match self.coast_window(f, &best, refv) {
            Some((e, true)) => best = e,
            Some((_, false)) => observed = false,
            None => {}
        }
        // a peak mostly outside the frame neither replaces the near one nor ends a loss
        // the peak at the LLNF's best box at the current size, when read
        let mut at_llnf = None;
        if f.lost || jumped || (far && weak) {
            let other = self.peak(f.frame, llnf_box.cx(), llnf_box.cy(), &colour);
            at_llnf = Some(other);
            if self.replaces(f, &other, &best, refv, (0.0, true))
                && (!colour_only || other.colour >= c.weak_colour)
            {
                best = other;
                observed = true;
            } else {
                jumped = false;
                observed = false;
            }
        }
        let establishing = self.reference.establishing(&c);
        let mut conf = best.filter / refv;
        let mut found = establishing
            || if f.lost {
                conf >= c.reacquire && self.inside(f, &best)
            } else {
                conf >= c.lost
            };
        if f.lost && !found {
            if let Some(p) = self.lost_size(f, refv, at_llnf) {
                (best, observed, conf, found) = (p, true, p.filter / refv, true);
            }
        }
        if let Some(p) = self.resize(f, &best, found, found && f.lost && !establishing) {
            (best, observed, conf) = (p, true, p.filter / refv);
        }
        self.conclude(f, &best, conf, (found, observed, establishing), jumped)
    }

    /// The end of a frame in reference mode, its peak `best` decided: a found frame moves
    /// the reference and, when confident (`conf`), the filters learn it (`observed`: the
    /// translation filter's last window is the peak's); the motion for the coast window and
    /// the found run are kept; the estimate.
    fn conclude(
        &mut self,
        f: &Fusion,
        best: &Peak,
        conf: f32,
        (found, observed, establishing): (bool, bool, bool),
        jumped: bool,
    ) -> Fused {
        let c = self.cfg.confidence;
        let (cx, cy) = (
            best.cx.clamp(0.0, f.width as f32),
            best.cy.clamp(0.0, f.height as f32),
        );
        if found {
            let learn = establishing || conf >= self.cfg.update_ratio;
            self.reference.observe(&c, best.filter, learn);
            self.level = 1.0;
            if learn {
                self.learn_at(f, best, (cx, cy), observed);
            }
        }
        self.coast.follow(found.then_some((cx, cy)), f.lost);
        let (nw, nh) = self.size();
        self.refound = if found {
            self.refound.map(|k| k.saturating_add(1))
        } else {
            Some(0)
        };
        Fused {
            bbox: BBox::from_center(cx, cy, nw, nh),
            score: conf,
            confidence: self.reported(conf, best.colour, found),
            found,
            jumped,
        }
    }

    /// The confidence reported for the box given to `init`, where the reported confidence
    /// carries the found flag (reference mode, `cf_flag_confidence`): the top of the found
    /// half, the box given being the target. None: the first frame's LLNF contrast is
    /// reported, as before the flag.
    pub(super) fn first_confidence(&self) -> Option<f32> {
        let c = &self.cfg.confidence;
        (c.ref_frames > 0 && c.flag_confidence).then(|| flagged(1.5, true, 1.0))
    }

    /// The confidence reported (reference mode): the weaker of the filter's cue `conf` and
    /// the LLNF's `colour`, with the found flag in it (`cf_flag_confidence`, [`flagged`]).
    fn reported(&self, conf: f32, colour: f32, found: bool) -> f32 {
        let weaker = if self.cfg.merge > 0.0 {
            conf.min(colour)
        } else {
            conf
        };
        let c = &self.cfg.confidence;
        if c.flag_confidence {
            // a track found again is not yet confirmed (`cf_refound_frames`)
            let settled = match self.refound {
                Some(k) if found && c.refound_frames > 0.0 => {
                    1.0 - (-(k as f32 + 1.0) / c.refound_frames).exp()
                }
                _ => 1.0,
            };
            flagged(weaker, found, settled)
        } else {
            weaker
        }
    }

    /// A confident frame (reference mode): both filters learn it, and the scale filter moves
    /// the size by at most `scale_max_step` steps, within its bounds.
    fn learn_at(&mut self, f: &Fusion, best: &Peak, (cx, cy): (f32, f32), observed: bool) {
        if !observed {
            // the window the peak came from, read again (another was read after it)
            let g = self.geom(best.window.0, best.window.1);
            self.trans.observe(f.frame, &mut self.grey, &g);
        }
        self.pending.trans = Some(best.cells);
        if self.scale.n > 1 {
            let (w, h) = self.size();
            self.scale.observe(f.frame, &mut self.grey, cx, cy, w, h);
            let c = self.cfg.confidence;
            let d = self
                .scale
                .detect()
                .clamp(-c.scale_max_step, c.scale_max_step);
            self.pending.scale = Some(d);
            let to = bounded_factor(&c, self.factor, self.cfg.scale_step, d, self.frame_limit(f));
            // the extent check: the LLNF's contrast must not fall at the new size
            let (nw, nh) = (self.base.0 * to, self.base.1 * to);
            if c.extent_tol < 0.0
                || colour_at(f, nw, nh, cx, cy) >= colour_at(f, w, h, cx, cy) - c.extent_tol
            {
                self.factor = to;
            }
        }
    }

    /// A found frame: the filters learn from it when its peak is confident against the
    /// running `level` (which follows it then), and the scale filter sets the size at the
    /// new centre `(cx, cy)`. `observed`: the translation filter's last window is the
    /// peak's.
    fn follow(
        &mut self,
        f: &Fusion,
        best: &Peak,
        (cx, cy): (f32, f32),
        level: f32,
        observed: bool,
    ) {
        let (w, h) = self.size();
        let learn = best.score >= self.cfg.update_ratio * level;
        if learn {
            // the window just seen, with the target at the peak's offset (a shifted
            // label: the filter is shift-equivariant, so no second extraction)
            if !observed {
                let g = self.geom(f.pred.cx(), f.pred.cy());
                self.trans.observe(f.frame, &mut self.grey, &g);
            }
            self.pending.trans = Some(best.cells);
            self.level = if self.level > 0.0 {
                self.level + self.cfg.level_rate * (best.score - self.level)
            } else {
                best.score
            };
        }
        // the extent: the scale filter at the new centre
        if self.scale.n > 1 {
            self.scale.observe(f.frame, &mut self.grey, cx, cy, w, h);
            let d = self.scale.detect();
            if learn {
                // the pyramid just seen, with the target `d` steps from its centre
                self.pending.scale = Some(d);
            }
            let s = self.factor * self.cfg.scale_step.powf(d);
            self.factor = s.clamp(0.2, self.frame_limit(f));
        }
    }
}

/// The reported confidence with the found flag in it (`cf_flag_confidence`): the weaker cue
/// `x` mapped from `[−1, 1.5]` (the LLNF cue's range) onto `q ∈ [0, 1]`, then `½ + ½·q·w`
/// when found (`w ∈ [0, 1]`: how settled a track found again is, 1 otherwise), `½·q` when
/// lost. Within each half the order of `x` is kept; across them the flag decides, since it
/// also reads what `x` does not (the hysteresis, the gates on where a loss ends).
fn flagged(x: f32, found: bool, w: f32) -> f32 {
    let q = (x.clamp(-1.0, 1.5) + 1.0) / 2.5;
    if found { 0.5 + 0.5 * q * w } else { 0.5 * q }
}

#[cfg(test)]
mod tests;
