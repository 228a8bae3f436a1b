//! The fused estimator of the default preset: a list of cues ([`cues`]: the correlation
//! filter's response and the LLNF's colour contrast) scored together over windows, the box's
//! extent from a scale filter, found/lost from the filter's response against its reference.
//!
//! Per frame: the cues' weighted sum over a window around the predicted centre is the fused
//! response; its best cell (refined to a fraction of a cell) is the candidate. The first
//! window's peak is put in doubt by any cue below its floor; the LLNF's best box (while
//! lost, or away from the first window with the peak in doubt)
//! and, while lost, the place the track's motion would have taken the target
//! ([`coast`]) give other windows, whose peaks replace the first one's only when every cue
//! clears its floor. The target is found while the flag cue's confidence (the filter's peak
//! over its reference) is at least `cf_lost` (`cf_reacquire` to end a loss); the cues learn,
//! and the scale filter moves the size, only on frames at least `cf_update_ratio` of it.
//! When a loss ends, and while lost, the size is searched again ([`rescale`]). The reported
//! confidence is the weakest cue's part, with the found flag folded in.

use super::estimator::Estimate;
use crate::cf::Layout;
use crate::cf::filter::ScaleFilter;
use crate::cf::hog::{GreyPlane, PatchGeom};
use crate::config::CfConfig;
use crate::geometry::BBox;
use colour::colour_at;
use cues::{Cues, Gate, Peak, View, colour, filter::FilterCue};
pub(super) use input::Fusion;
use reference::bounded_factor;

mod candidate;
mod coast;
mod cues;
mod input;
mod reference;
mod rescale;

/// The cues, the scale filter and their geometry, learnt at `init`.
pub(super) struct FusedEstimator {
    cfg: CfConfig,
    cues: Cues,
    scale: ScaleFilter,
    /// The window's cells.
    cells: (usize, usize),
    /// The window's size for the target at the scale of `init` (frame pixels).
    win: (f32, f32),
    /// The target's size at `init`; the current size is `base · factor`.
    base: (f32, f32),
    factor: f32,
    /// The last frame was lost and its box followed its peak (`cf_follow_lost`).
    followed: bool,
    /// The scale filter learns its last pyramid with the target this many steps off, before
    /// it is next used (see [`FusedEstimator::train_pending`]).
    pending_scale: Option<f32>,
    /// The frame's grey levels that this frame's patches read (reset per frame).
    grey: GreyPlane,
    /// Frames left in which the size is searched again (`rescale.rs`).
    resize_left: u32,
    /// Found frames since the last lost one, this frame's included (None: never lost).
    refound: Option<u32>,
    /// The track's recent motion, for the window searched while lost (`coast.rs`).
    coast: coast::Coast,
}

impl FusedEstimator {
    pub(super) fn new(cfg: CfConfig, f: &Fusion, b: &BBox) -> FusedEstimator {
        let l = Layout::new(&cfg, b);
        let filter = FilterCue::new(&cfg, l.translation(&cfg));
        let cells = filter.cells();
        let mut e = FusedEstimator {
            cfg,
            cues: Cues::new(filter, &cfg),
            scale: l.scale(&cfg),
            cells,
            win: l.window(),
            base: (b.w, b.h),
            factor: 1.0,
            followed: false,
            pending_scale: None,
            grey: GreyPlane::default(),
            resize_left: 0,
            refound: None,
            coast: coast::Coast::default(),
        };
        e.start(f, b);
        e
    }

    /// The first frame: the filters are the target's.
    fn start(&mut self, f: &Fusion, b: &BBox) {
        let (geom, size) = (self.geom(b.cx(), b.cy()), self.size());
        let mut v = View {
            fusion: f,
            grey: &mut self.grey,
            geom,
            size,
        };
        self.cues.start(&mut v);
        if self.scale.n > 1 {
            let (w, h) = self.size();
            self.scale
                .observe(f.frame, &mut self.grey, b.cx(), b.cy(), w, h);
            self.scale.train(self.cfg.scale_learning_rate, 0.0);
        }
    }

    fn geom(&self, cx: f32, cy: f32) -> PatchGeom {
        PatchGeom {
            cx,
            cy,
            src_w: self.win.0 * self.factor,
            src_h: self.win.1 * self.factor,
            cells_w: self.cells.0,
            cells_h: self.cells.1,
        }
    }

    /// The training the last frame left (the cues' and the scale filter's models updated
    /// with the samples it took); a no-op when none is pending. What remains needs no
    /// frame, so it can run after the answer is out (the TraX server does it while the
    /// client reads the answer); it runs before the models are next used, so the results
    /// are the same whenever it runs.
    pub(super) fn train_pending(&mut self) {
        self.cues.train_pending();
        if let Some(d) = self.pending_scale.take() {
            self.scale.train(self.cfg.scale_learning_rate, d);
        }
    }

    /// The largest size factor the frame allows: the first box's shorter side scaled to
    /// the frame's shorter side (at least 1).
    fn frame_limit(&self, f: &Fusion) -> f32 {
        (f.width.min(f.height) as f32 / self.base.0.min(self.base.1)).max(1.0)
    }

    /// The current target size.
    pub(super) fn size(&self) -> (f32, f32) {
        (self.base.0 * self.factor, self.base.1 * self.factor)
    }

    /// The best fused position in the window centred at `(cx, cy)` at the current size.
    fn peak(&mut self, f: &Fusion, cx: f32, cy: f32) -> Peak {
        let (geom, size) = (self.geom(cx, cy), self.size());
        let mut v = View {
            fusion: f,
            grey: &mut self.grey,
            geom,
            size,
        };
        self.cues.peak(&mut v)
    }

    /// The first window's peak `best` of a frame not lost: the cues see what scores high
    /// away from it ([`Cues::distractors`]).
    fn distractors(&mut self, f: &Fusion, best: &Peak) {
        let (geom, size) = (self.geom(best.window.0, best.window.1), self.size());
        let v = View {
            fusion: f,
            grey: &mut self.grey,
            geom,
            size,
        };
        self.cues.distractors(&v, best);
    }

    /// Whether the window at `(cx, cy)` at the current size can be skipped: some cue's
    /// cheap bound says no peak there beats `cur` ([`Cues::cannot_beat`]).
    fn cannot_beat(
        &mut self,
        f: &Fusion,
        (cx, cy): (f32, f32),
        cur: &Peak,
        g: Option<Gate>,
    ) -> bool {
        let (geom, size) = (self.geom(cx, cy), self.size());
        let v = View {
            fusion: f,
            grey: &mut self.grey,
            geom,
            size,
        };
        self.cues.cannot_beat(&v, cur, g)
    }

    /// The confidence reported for the box given to `init` with the found flag in it
    /// (`cf_flag_confidence`): the top of the found half, the box given being the target.
    /// None: the first frame's LLNF contrast is reported.
    pub(super) fn first_confidence(&self) -> Option<f32> {
        self.cfg
            .confidence
            .flag_confidence
            .then(|| flagged(1.5, true, 1.0))
    }
}

impl FusedEstimator {
    /// The fused estimate: the first window's peak, the other windows' when they replace
    /// it, found/lost from the flag cue, the size search when a loss ends and while lost.
    pub(super) fn estimate(&mut self, f: &Fusion) -> Estimate {
        self.train_pending();
        self.grey.reset();
        let c = self.cfg.confidence;
        let (pred, llnf_box) = (&f.pred, &f.llnf_box);
        let mut best = self.peak(f, pred.cx(), pred.cy());
        self.cues.begin(&best);
        if !f.lost {
            self.distractors(f, &best);
        }
        let g = self.geom(pred.cx(), pred.cy());
        let far = (llnf_box.cx() - pred.cx()).abs() > 0.25 * g.src_w
            || (llnf_box.cy() - pred.cy()).abs() > 0.25 * g.src_h;
        // the first window's peak is in doubt when any cue is: the filter's window also
        // learns the background around the target, and on it the filter can keep its
        // reference while the LLNF sees none of the target's colours
        let doubt = self.cues.below(&best, Gate::Doubt);
        // a far peak looked at only for a doubt of cues other than the flag's must clear
        // those cues' doubt where it is
        let flag_doubt = doubt & (1 << cues::FLAG) != 0;
        let only_doubt = !(f.lost || flag_doubt);
        // while lost, a window where the track's last motion would have taken the target
        if let Some(e) = self.coast_window(f, &best) {
            best = e;
        }
        // the peak at the LLNF's best box at the current size, when read
        let mut at_llnf = None;
        if f.lost || (far && doubt != 0) {
            let other = self.peak(f, llnf_box.cx(), llnf_box.cy());
            at_llnf = Some(other);
            if self.replaces(f, &other, &best, Gate::Far)
                && (!only_doubt || self.cues.below(&other, Gate::Doubt) & doubt == 0)
            {
                best = other;
            }
        }
        let establishing = self.cues.establishing();
        let conf = self.cues.flag(&best);
        // a loss ends at `reacquire` (hysteresis against a look-alike elsewhere), one whose
        // box went on following the target at `lost`
        let end = if self.followed { c.lost } else { c.reacquire };
        let mut found = establishing
            || if f.lost {
                conf >= end && self.inside(f, &best)
            } else {
                conf >= c.lost
            };
        if f.lost && !found {
            if let Some(p) = self.lost_size(f, at_llnf) {
                (best, found) = (p, true);
            }
        }
        if let Some(p) = self.resize(f, &best, found, found && f.lost && !establishing) {
            best = p;
        }
        self.conclude(f, &best, found, establishing)
    }

    /// The end of a frame, its peak `best` decided: a found frame moves the cues'
    /// references and, when confident, the cues and the scale filter learn it; the motion
    /// for the coast window and the found run are kept; the estimate.
    fn conclude(&mut self, f: &Fusion, best: &Peak, found: bool, establishing: bool) -> Estimate {
        let conf = self.cues.flag(best);
        let (cx, cy) = (
            best.cx.clamp(0.0, f.width as f32),
            best.cy.clamp(0.0, f.height as f32),
        );
        if found {
            let learn = establishing || conf >= self.cfg.update_ratio;
            self.cues.found(best, learn);
            if learn {
                self.learn_at(f, best, (cx, cy));
            }
        }
        self.coast.follow(found.then_some((cx, cy)), f.lost);
        // lost, the box follows a peak the cues still support (`cf_follow_lost`)
        let follows = !found && self.cues.clear(best, Gate::Follow) && self.inside(f, best);
        self.followed = follows;
        let (nw, nh) = self.size();
        let shown = found || self.shown(f, best, follows);
        self.refound = if found {
            self.refound.map(|k| k.saturating_add(1))
        } else {
            Some(0)
        };
        Estimate {
            bbox: BBox::from_center(cx, cy, nw, nh),
            score: conf,
            confidence: self.reported(best, shown),
            found,
            follows,
            shown,
        }
    }

    /// A lost frame is reported found when the box it reports holds the evidence: its peak
    /// within a quarter of the box's side of that box (the box followed, or the prediction
    /// held, its centre kept in the frame) and every cue at its `Shown` floor there
    /// (`cf_found_near`: the filter's response at that share of the reference, some LLNF
    /// contrast). The loss goes on; the box, the swarm and the filters are those of a lost
    /// frame. Why: a loss begins where the response falls below `cf_lost`, and ends only
    /// at `cf_reacquire` (or at another size, or in another window), while a target that
    /// turns or deforms often stays under the held box at 0.2–0.45 of the reference; on the
    /// 13 clips (OPE, seeds 0–4) 7.8 % of the frames with IoU ≥ 0.5 were reported lost, 2.4 %
    /// with this, and 90 % of the frames with IoU 0 still are (98 % before).
    fn shown(&self, f: &Fusion, best: &Peak, follows: bool) -> bool {
        if follows {
            return self.cues.clear(best, Gate::Shown);
        }
        let held = f.pred.keep_center_inside(f.width, f.height);
        let (w, h) = self.size();
        let d = (best.cx - held.cx()).hypot(best.cy - held.cy());
        d < 0.25 * (w * h).sqrt() && self.cues.clear(best, Gate::Shown)
    }

    /// The confidence reported: the weakest cue's part at `best`, with the found flag in it
    /// (`cf_flag_confidence`, [`flagged`]).
    fn reported(&self, best: &Peak, found: bool) -> f32 {
        let weakest = self.cues.weakest(best);
        let c = &self.cfg.confidence;
        if c.flag_confidence {
            // a track found again is not yet confirmed (`cf_refound_frames`)
            let settled = match self.refound {
                Some(k) if found && c.refound_frames > 0.0 => {
                    1.0 - (-(k as f32 + 1.0) / c.refound_frames).exp()
                }
                _ => 1.0,
            };
            flagged(weakest, found, settled)
        } else {
            weakest
        }
    }

    /// A confident frame: the cues learn the peak's window, and the scale filter moves the
    /// size by at most `scale_max_step` steps, within its bounds.
    fn learn_at(&mut self, f: &Fusion, best: &Peak, (cx, cy): (f32, f32)) {
        let (w, h) = self.size();
        let geom = self.geom(best.window.0, best.window.1);
        let mut v = View {
            fusion: f,
            grey: &mut self.grey,
            geom,
            size: (w, h),
        };
        self.cues.learn(&mut v, best);
        if self.scale.n > 1 {
            self.scale.observe(f.frame, &mut self.grey, cx, cy, w, h);
            let c = self.cfg.confidence;
            let d = self
                .scale
                .detect()
                .clamp(-c.scale_max_step, c.scale_max_step);
            self.pending_scale = Some(d);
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
}

/// The reported confidence with the found flag in it (`cf_flag_confidence`): the weakest cue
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
