//! The cues of the fused estimate, and the fusion: one loop over them.
//!
//! A cue scores every cell of a window around a candidate centre; the fused score of a cell
//! is the weighted sum of the cues' scores there, and the window's best cell (refined to a
//! fraction of a cell) is its [`Peak`], which keeps each cue's own value at it. What the
//! decisions of the estimator ask of a peak is asked of every cue in the same way: its floor
//! for a [`Gate`] (a peak read in another window replaces the first one's only when every
//! cue clears its floor), its part of the confidence (the reported confidence is the weakest
//! part), and whether it learns from a confident frame.
//!
//! The cues, in the order their scores are summed:
//! - [`filter::FilterCue`]: the translation correlation filter's response, judged against
//!   its reference response; it also carries the found flag;
//! - [`colour::ColourCue`]: the LLNF's inside-vs-ring contrast of a box of the current size,
//!   over the first frame's.
//!
//! A new cue is a file here implementing [`Cue`], its `mod` and one line in [`Cues::new`],
//! its slice in `src/config/stages.rs` (a field of `CueConfigs`, with its default) and its
//! knobs in `src/config/table.rs`: three files beside its own.

use super::input::Fusion;
use crate::cf::filter::{parabola_offset, signed};
use crate::cf::hog::{GreyPlane, PatchGeom};
use crate::config::CfConfig;

pub(super) mod colour;
pub(super) mod filter;

/// The most cues a peak keeps values for.
pub(super) const MAX_CUES: usize = 4;

/// A window being scored: the frame's inputs, the window's geometry, the current box size.
pub(super) struct View<'v, 'f> {
    pub fusion: &'v Fusion<'f>,
    /// The frame's grey levels shared by the filters (reset per frame).
    pub grey: &'v mut GreyPlane,
    pub geom: PatchGeom,
    /// The box size at the current scale.
    pub size: (f32, f32),
}

impl View<'_, '_> {
    /// The frame-pixel centre of cell `(i, j)` of the window (the filters' layout: cell
    /// `(0, 0)` is the window's centre, the others wrap around it).
    pub(super) fn cell_centre(&self, i: usize, j: usize) -> (f32, f32) {
        let g = &self.geom;
        let (px, py) = (g.src_w / g.cells_w as f32, g.src_h / g.cells_h as f32);
        (
            g.cx + signed(i, g.cells_w) * px,
            g.cy + signed(j, g.cells_h) * py,
        )
    }
}

/// What a cue's value at a peak is held to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Gate {
    /// Below its floor, the cue puts the peak of the first window in doubt (a second window
    /// is then read at the LLNF's best box).
    Doubt,
    /// A peak of the window at the LLNF's best box replaces the first window's.
    Far,
    /// A peak ends a loss from a window other than the first (the coast window, another
    /// size while lost).
    Reacquire,
    /// A lost frame's box follows its peak (still lost).
    Follow,
    /// A lost frame whose peak lies at the box reported is reported found.
    Shown,
}

/// A floor on a cue's value (in the cue's own units).
#[derive(Debug, Clone, Copy)]
pub(super) struct Floor {
    pub value: f32,
    /// The value must be strictly above it.
    pub strict: bool,
}

impl Floor {
    pub(super) const NONE: Floor = Floor {
        value: f32::NEG_INFINITY,
        strict: false,
    };

    pub(super) fn at_least(value: f32) -> Floor {
        Floor {
            value,
            strict: false,
        }
    }

    pub(super) fn passes(&self, v: f32) -> bool {
        if self.strict {
            v > self.value
        } else {
            v >= self.value
        }
    }
}

/// One cue of the fused estimate.
pub(super) trait Cue: Send + Sync {
    /// Its weight in the fused score.
    fn weight(&self) -> f32;

    /// Whether it is read at all (a cue of weight 0 that nothing else reads is not).
    fn active(&self) -> bool {
        self.weight() > 0.0
    }

    /// Its score at each cell of the window `v` into `out` (`cells_w × cells_h`, row-major,
    /// cell `(i, j)` at [`View::cell_centre`]).
    fn score(&mut self, v: &mut View, out: &mut [f32]);

    /// The highest score it would give in the window `v`, where that is cheap to know
    /// without [`score`](Cue::score) (None: not cheap). A size whose window cannot pass the
    /// cue's floor is then not read.
    fn bound(&self, _v: &View) -> Option<f32> {
        None
    }

    /// The first frame: learn the target in the window `v` centred on it.
    fn start(&mut self, _v: &mut View) {}

    /// The frame's first window's peak has value `near`: set what this frame's floors and
    /// confidence are judged against.
    fn begin(&mut self, _near: f32) {}

    /// The floor of `gate`.
    fn floor(&self, gate: Gate) -> Floor;

    /// The value another size must reach to replace the current size's `cur` (the size
    /// search: a margin over it).
    fn beats(&self, cur: f32) -> f32;

    /// Its part of the reported confidence for its value `x` at the peak (None: it takes no
    /// part).
    fn confidence(&self, x: f32) -> Option<f32>;

    /// Still forming what it judges against: every frame is taken as found and learnt.
    fn establishing(&self) -> bool {
        false
    }

    /// A found frame's peak value; `confident`: the frame is learnt.
    fn found(&mut self, _x: f32, _confident: bool) {}

    /// Learn the target `cells` off the centre of the window `v` (a confident frame).
    fn learn(&mut self, _v: &mut View, _cells: (f32, f32)) {}

    /// Training left for later by [`learn`](Cue::learn) (runs before the cue is next read).
    fn train_pending(&mut self) {}

    /// A frame not lost: `far` is its best part of the confidence at a box one mean side or
    /// more from the first window's fused peak, `flag_far` the flag cue's (not called on
    /// the flag cue).
    fn distractor(&mut self, _far: f32, _flag_far: f32) {}
}

/// One window's best position.
#[derive(Clone, Copy)]
pub(super) struct Peak {
    pub cx: f32,
    pub cy: f32,
    /// The fused score.
    pub score: f32,
    /// The offset from the window's centre, in cells.
    pub cells: (f32, f32),
    /// The window's centre.
    pub window: (f32, f32),
    /// Each cue's value at the peak's cell, in the order of [`Cues`].
    pub values: [f32; MAX_CUES],
}

/// The cues, and the scratch of the fusion.
pub(super) struct Cues {
    list: Vec<Box<dyn Cue>>,
    /// Each cue's score over the last window, and their fused sum.
    scores: Vec<Vec<f32>>,
    fused: Vec<f32>,
}

/// The position of the flag cue (the filter) in the list.
pub(super) const FLAG: usize = 0;

impl Cues {
    /// The list: the filter (which carries the found flag), then one cue per slice of
    /// `cfg`.
    pub(super) fn new(flag: filter::FilterCue, cfg: &CfConfig) -> Cues {
        let rate = cfg.confidence.ref_rate;
        let list: Vec<Box<dyn Cue>> = vec![
            Box::new(flag),
            Box::new(colour::ColourCue::new(&cfg.cues.colour, rate)),
        ];
        assert!(list.len() <= MAX_CUES);
        Cues {
            scores: vec![Vec::new(); list.len()],
            list,
            fused: Vec::new(),
        }
    }

    /// The best fused position in the window `v`.
    pub(super) fn peak(&mut self, v: &mut View) -> Peak {
        let (cw, ch) = (v.geom.cells_w, v.geom.cells_h);
        let n = cw * ch;
        self.fused.clear();
        self.fused.resize(n, 0.0);
        for (cue, s) in self.list.iter_mut().zip(&mut self.scores) {
            s.clear();
            s.resize(n, 0.0);
            if cue.active() {
                cue.score(v, s);
            }
        }
        // the weights of the cues read, looked up once a window rather than once a cell
        let mut weights = [0.0f32; MAX_CUES];
        let mut read = [false; MAX_CUES];
        for (k, cue) in self.list.iter().enumerate() {
            (weights[k], read[k]) = (cue.weight(), cue.active());
        }
        let (mut best, mut bi) = (f32::NEG_INFINITY, 0usize);
        for k in 0..n {
            let mut f = 0.0;
            for (c, s) in self.scores.iter().enumerate() {
                if read[c] {
                    f += weights[c] * s[k];
                }
            }
            self.fused[k] = f;
            if f > best {
                (best, bi) = (f, k);
            }
        }
        let (bx, by) = (bi % cw, bi / cw);
        let at = |i: usize, j: usize| self.fused[j * cw + i];
        let ox = parabola_offset(at((bx + cw - 1) % cw, by), best, at((bx + 1) % cw, by));
        let oy = parabola_offset(at(bx, (by + ch - 1) % ch), best, at(bx, (by + 1) % ch));
        let (sx, sy) = (signed(bx, cw) + ox, signed(by, ch) + oy);
        let g = &v.geom;
        let (px, py) = (g.src_w / cw as f32, g.src_h / ch as f32);
        let mut values = [0.0; MAX_CUES];
        for (x, s) in values.iter_mut().zip(&self.scores) {
            *x = s[bi];
        }
        Peak {
            cx: g.cx + sx * px,
            cy: g.cy + sy * py,
            score: best,
            cells: (sx, sy),
            window: (g.cx, g.cy),
            values,
        }
    }

    /// The first window's peak `near` of a frame not lost, the window `v` the last one
    /// scored: each cue's best part of the confidence over the cells one mean side of the
    /// box or more from the peak, told to the cues other than the flag's with the flag
    /// cue's ([`Cue::distractor`]). No cell that far: nothing is told.
    pub(super) fn distractors(&mut self, v: &View, near: &Peak) {
        let cw = v.geom.cells_w;
        let side = 0.5 * (v.size.0 + v.size.1);
        let mut far = [f32::NEG_INFINITY; MAX_CUES];
        for k in 0..cw * v.geom.cells_h {
            let (x, y) = v.cell_centre(k % cw, k / cw);
            if (x - near.cx).hypot(y - near.cy) < side {
                continue;
            }
            for ((f, cue), s) in far.iter_mut().zip(&self.list).zip(&self.scores) {
                if let Some(q) = cue.confidence(s[k]) {
                    *f = f.max(q);
                }
            }
        }
        let flag_far = far[FLAG];
        if !flag_far.is_finite() {
            return;
        }
        for (k, cue) in self.list.iter_mut().enumerate() {
            if k != FLAG && cue.active() && far[k].is_finite() {
                cue.distractor(far[k], flag_far);
            }
        }
    }

    /// The first frame ([`Cue::start`]).
    pub(super) fn start(&mut self, v: &mut View) {
        for cue in &mut self.list {
            cue.start(v);
        }
    }

    /// The frame's first window's peak is `near` ([`Cue::begin`]).
    pub(super) fn begin(&mut self, near: &Peak) {
        for (cue, &x) in self.list.iter_mut().zip(&near.values) {
            cue.begin(x);
        }
    }

    /// Which active cues of `p` are below their floor of `gate` (bit `k`: cue `k`).
    pub(super) fn below(&self, p: &Peak, gate: Gate) -> u32 {
        let mut m = 0;
        for (k, (cue, &x)) in self.list.iter().zip(&p.values).enumerate() {
            if cue.active() && !cue.floor(gate).passes(x) {
                m |= 1 << k;
            }
        }
        m
    }

    /// Whether every cue of `p` clears its floor of `gate`.
    pub(super) fn clear(&self, p: &Peak, gate: Gate) -> bool {
        self.below(p, gate) == 0
    }

    /// Whether `p`, read at another size, beats `cur` (the current size's peak) on every
    /// cue ([`Cue::beats`]) and clears `gate`'s floors (None: no floor).
    pub(super) fn beats(&self, p: &Peak, cur: &Peak, gate: Option<Gate>) -> bool {
        let mut margins = self.list.iter().zip(&p.values).zip(&cur.values);
        margins.all(|((cue, &x), &c)| !cue.active() || x >= cue.beats(c))
            && gate.is_none_or(|g| self.clear(p, g))
    }

    /// The value each cue must reach for a peak at another size to beat `cur` and clear
    /// `gate`'s floor: the bar [`Cues::cannot_beat`] holds a window's bound to.
    fn minima(&self, cur: &Peak, gate: Option<Gate>) -> [f32; MAX_CUES] {
        let mut m = [f32::NEG_INFINITY; MAX_CUES];
        for (k, cue) in self.list.iter().enumerate() {
            if cue.active() {
                let floor = gate.map_or(Floor::NONE, |g| cue.floor(g)).value;
                m[k] = floor.max(cue.beats(cur.values[k]));
            }
        }
        m
    }

    /// Whether some cue's [`bound`](Cue::bound) over the window `v` says no peak there can
    /// beat `cur` (the window need not be read).
    pub(super) fn cannot_beat(&self, v: &View, cur: &Peak, gate: Option<Gate>) -> bool {
        let m = self.minima(cur, gate);
        self.list
            .iter()
            .zip(m)
            .any(|(cue, m)| cue.active() && cue.bound(v).is_some_and(|b| b < m - 1e-3))
    }

    /// The flag cue's confidence at `p`: what found/lost is decided on.
    pub(super) fn flag(&self, p: &Peak) -> f32 {
        self.list[FLAG]
            .confidence(p.values[FLAG])
            .expect("the flag cue takes part in the confidence")
    }

    /// The reported confidence's cue part: the weakest of the cues that take part.
    pub(super) fn weakest(&self, p: &Peak) -> f32 {
        let mut w = f32::INFINITY;
        for (cue, &x) in self.list.iter().zip(&p.values) {
            if cue.active() {
                if let Some(c) = cue.confidence(x) {
                    w = w.min(c);
                }
            }
        }
        w
    }

    /// Some cue still forms what it judges against.
    pub(super) fn establishing(&self) -> bool {
        self.list.iter().any(|c| c.establishing())
    }

    /// A found frame ([`Cue::found`]).
    pub(super) fn found(&mut self, p: &Peak, confident: bool) {
        for (cue, &x) in self.list.iter_mut().zip(&p.values) {
            cue.found(x, confident);
        }
    }

    /// A confident frame: every cue learns the target at `p` in the window `v` (the peak's).
    pub(super) fn learn(&mut self, v: &mut View, p: &Peak) {
        for cue in &mut self.list {
            cue.learn(v, p.cells);
        }
    }

    pub(super) fn train_pending(&mut self) {
        for cue in &mut self.list {
            cue.train_pending();
        }
    }
}

#[cfg(test)]
mod tests;
