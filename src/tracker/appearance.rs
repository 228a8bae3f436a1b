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

use super::Tracker;
use crate::cf::filter::{ScaleFilter, Translation, parabola_offset};
use crate::cf::hog::PatchGeom;
use crate::frame::Frame;
use crate::geometry::BBox;

/// The correlation filters' parameters (see `TrackerConfig::cf`).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CfConfig {
    /// Use the filters (paper: no; the LLNF alone).
    pub enabled: bool,
    /// Window = target + `padding ×` its mean side, per axis (0.2..=4).
    pub padding: f32,
    /// About `cells²` cells in the window (8..=64).
    pub cells: f32,
    /// Regularisation λ (> 0).
    pub lambda: f32,
    /// Learning rate of the translation filter (0..=1).
    pub learning_rate: f32,
    /// Label width: `sigma ×` the target's size in cells (geometric mean, > 0).
    pub sigma: f32,
    /// Weight of the LLNF contrast in the fused score (0..=1; 0: the filter alone).
    pub merge: f32,
    /// Scales of the scale filter (odd, 3..=33; 1 = no scale filter).
    pub scale_steps: usize,
    /// Ratio between neighbouring scales (1..=1.2).
    pub scale_step: f32,
    /// Learning rate of the scale filter (0..=1).
    pub scale_learning_rate: f32,
    /// About this many cells in a scale sample (4..=256).
    pub scale_cells: f32,
    /// The filters learn only at confidence ≥ this × its running level (0..=2).
    pub update_ratio: f32,
    /// Rate of the running confidence level (0..=1).
    pub level_rate: f32,
}

impl Default for CfConfig {
    fn default() -> Self {
        CfConfig {
            enabled: true,
            padding: 1.0,
            cells: 24.0,
            lambda: 1e-3,
            learning_rate: 0.015,
            sigma: 1.0 / 16.0,
            merge: 0.15,
            scale_steps: 15,
            scale_step: 1.04,
            scale_learning_rate: 0.025,
            scale_cells: 32.0,
            update_ratio: 0.5,
            level_rate: 0.05,
        }
    }
}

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
    pub level: f32,
    fused: Vec<f32>,
}

/// One window's best position.
struct Peak {
    cx: f32,
    cy: f32,
    score: f32,
    /// The offset from the window's centre, in cells.
    cells: (f32, f32),
}

impl Appearance {
    pub(super) fn new(cfg: CfConfig, frame: &Frame, b: &BBox) -> Appearance {
        let avg = 0.5 * (b.w + b.h);
        let (ww, wh) = (b.w + cfg.padding * avg, b.h + cfg.padding * avg);
        let cell = (ww * wh).sqrt() / cfg.cells;
        let even = |v: f32| ((v / 2.0).round() as usize * 2).max(8);
        let (cw, ch) = (even(ww / cell), even(wh / cell));
        let sigma = cfg.sigma * ((b.w / cell) * (b.h / cell)).sqrt();
        let sw = ((cfg.scale_cells * b.w / b.h).sqrt().round() as usize).max(2);
        let sh = ((cfg.scale_cells / sw as f32).round() as usize).max(2);
        let mut a = Appearance {
            cfg,
            trans: Translation::new(cw, ch, sigma.max(0.5), cfg.lambda),
            scale: ScaleFilter::new(cfg.scale_steps.max(1), cfg.scale_step, sw, sh, cfg.lambda),
            win: (cw as f32 * cell, ch as f32 * cell),
            base: (b.w, b.h),
            factor: 1.0,
            level: 0.0,
            fused: Vec::new(),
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

    /// The current target size.
    pub(super) fn size(&self) -> (f32, f32) {
        (self.base.0 * self.factor, self.base.1 * self.factor)
    }

    /// Learn the target centred at `(cx, cy)` at the current size (the first time, the
    /// filters are the frame's).
    fn learn(&mut self, frame: &Frame, cx: f32, cy: f32) {
        let g = self.geom(cx, cy);
        self.trans.observe(frame, &g);
        self.trans.train(self.cfg.learning_rate, 0.0, 0.0);
        if self.scale.n > 1 {
            let (w, h) = self.size();
            self.scale.observe(frame, cx, cy, w, h);
            self.scale.train(self.cfg.scale_learning_rate, 0.0);
        }
    }

    /// The best fused position in the window centred at `(cx, cy)`; `colour(x, y)` is the
    /// normalised LLNF contrast of a box of the current size centred there.
    fn peak(&mut self, frame: &Frame, cx: f32, cy: f32, colour: &dyn Fn(f32, f32) -> f32) -> Peak {
        let g = self.geom(cx, cy);
        self.trans.observe(frame, &g);
        let (cw, ch) = (self.trans.cells_w, self.trans.cells_h);
        let (px, py) = (g.src_w / cw as f32, g.src_h / ch as f32);
        let merge = self.cfg.merge;
        let r = self.trans.detect();
        self.fused.clear();
        self.fused.resize(cw * ch, 0.0);
        let (mut best, mut bi) = (f32::NEG_INFINITY, 0usize);
        for j in 0..ch {
            let dy = if j <= ch / 2 {
                j as f32
            } else {
                j as f32 - ch as f32
            };
            for i in 0..cw {
                let dx = if i <= cw / 2 {
                    i as f32
                } else {
                    i as f32 - cw as f32
                };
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
        let sx = if bx <= cw / 2 {
            bx as f32
        } else {
            bx as f32 - cw as f32
        } + ox;
        let sy = if by <= ch / 2 {
            by as f32
        } else {
            by as f32 - ch as f32
        } + oy;
        Peak {
            cx: cx + sx * px,
            cy: cy + sy * py,
            score: best,
            cells: (sx, sy),
        }
    }
}

impl Tracker {
    /// The fused estimate: (box, confidence, found), given the predicted box and the LLNF
    /// search's own best box (the grid's integral is built).
    pub(super) fn estimate_fused(
        &mut self,
        frame: &Frame,
        pred: &BBox,
        llnf_box: &BBox,
    ) -> (BBox, f32, bool) {
        let Some(mut app) = self.appearance.take() else {
            return (*pred, 0.0, false);
        };
        let (w, h) = app.size();
        let ring = self.cfg.ring_scale;
        // the LLNF's contrast in steps of 1/1024: the GPU's LLNF outputs agree with the CPU's
        // to about 1e-4, not bit for bit, and the fused peak's sub-cell refinement would carry
        // such a difference into the box; quantised, the two backends give the same boxes
        let q = |v: f32| (v * 1024.0).round() / 1024.0;
        let c0 = q(self.init_score).max(0.05);
        let grid = &self.grid;
        let colour = |x: f32, y: f32| {
            (q(grid.contrast(&BBox::from_center(x, y, w, h), ring)) / c0).clamp(-1.0, 1.5)
        };
        let lost = self.lost_frames > 0;
        let mut best = app.peak(frame, pred.cx(), pred.cy(), &colour);
        // the filter's spectrum is that of the window `best` came from
        let mut observed = true;
        // the LLNF's best box is a second window's centre when the track is lost, after a
        // re-check, or when it lies away from the first window's middle (fast motion the
        // window cannot reach; the LLNF's region is wider)
        let g = app.geom(pred.cx(), pred.cy());
        let far = (llnf_box.cx() - pred.cx()).abs() > 0.25 * g.src_w
            || (llnf_box.cy() - pred.cy()).abs() > 0.25 * g.src_h;
        if lost || self.recheck.jumped || far {
            let other = app.peak(frame, llnf_box.cx(), llnf_box.cy(), &colour);
            if other.score > best.score {
                best = other;
            } else {
                self.recheck.jumped = false;
                observed = false;
            }
        }
        let level = if app.level > 0.0 {
            app.level
        } else {
            best.score
        };
        let ratio = if lost {
            self.cfg.reacquire_ratio.max(self.cfg.lost_ratio)
        } else {
            self.cfg.lost_ratio
        };
        let found = best.score > 0.0 && best.score >= ratio * level;
        let (cx, cy) = (
            best.cx.clamp(0.0, self.width as f32),
            best.cy.clamp(0.0, self.height as f32),
        );
        if found {
            let learn = best.score >= app.cfg.update_ratio * level;
            if learn {
                // the window just seen, with the target at the peak's offset (a shifted
                // label: the filter is shift-equivariant, so no second extraction)
                if !observed {
                    let g = app.geom(pred.cx(), pred.cy());
                    app.trans.observe(frame, &g);
                }
                app.trans
                    .train(app.cfg.learning_rate, best.cells.0, best.cells.1);
                app.level = if app.level > 0.0 {
                    app.level + app.cfg.level_rate * (best.score - app.level)
                } else {
                    best.score
                };
            }
            // the extent: the scale filter at the new centre
            if app.scale.n > 1 {
                app.scale.observe(frame, cx, cy, w, h);
                let d = app.scale.detect();
                if learn {
                    // the pyramid just seen, with the target `d` steps from its centre
                    app.scale.train(app.cfg.scale_learning_rate, d);
                }
                let f = app.factor * app.cfg.scale_step.powf(d);
                let lim =
                    (self.width.min(self.height) as f32 / app.base.0.min(app.base.1)).max(1.0);
                app.factor = f.clamp(0.2, lim);
            }
        }
        let (nw, nh) = app.size();
        self.appearance = Some(app);
        (BBox::from_center(cx, cy, nw, nh), best.score, found)
    }
}
