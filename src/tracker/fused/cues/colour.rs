//! The LLNF's colour cue: the inside-vs-ring contrast of the LLNF outputs over a box of the
//! current size at each cell, over the first frame's contrast (in `[−1, 1.5]`). Weight
//! `cf_merge`; below `cf_weak_colour` it puts the first window's peak in doubt and a peak
//! read elsewhere must reach it to end a loss from the coast window or at another size; a
//! peak of the window at the LLNF's best box must have some contrast (`> 0`) to replace the
//! first window's; another size must raise it by `cf_reacquire_scale_colour_gain`.
//!
//! On the CPU: one lookup of the LLNF grid's integral image per cell (the LLNF outputs
//! themselves come from the GPU kernels when there is one).

use super::{Cue, Floor, Gate, View};
use crate::config::stages::ColourCueConfig;
use crate::geometry::BBox;
use crate::tracker::fused::input::Fusion;

pub(super) struct ColourCue(ColourCueConfig);

impl ColourCue {
    pub(super) fn new(cfg: &ColourCueConfig) -> ColourCue {
        ColourCue(*cfg)
    }
}

/// The normalised LLNF contrast of a `w × h` box centred at `(x, y)`, in steps of 1/1024:
/// the GPU's LLNF outputs agree with the CPU's to about 1e-4, not bit for bit, and the fused
/// peak's sub-cell refinement would carry such a difference into the box; quantised, the two
/// backends give the same boxes.
pub(in crate::tracker::fused) fn colour_at(f: &Fusion, w: f32, h: f32, x: f32, y: f32) -> f32 {
    let q = |v: f32| crate::tracker::grid::round_inline(v * 1024.0) / 1024.0;
    let c0 = q(f.init_score).max(0.05);
    (q((f.contrast)(&BBox::from_center(x, y, w, h))) / c0).clamp(-1.0, 1.5)
}

impl Cue for ColourCue {
    fn weight(&self) -> f32 {
        self.0.weight
    }

    fn score(&mut self, v: &mut View, out: &mut [f32]) {
        let cw = v.geom.cells_w;
        let (w, h) = v.size;
        for (k, o) in out.iter_mut().enumerate() {
            let (x, y) = v.cell_centre(k % cw, k / cw);
            *o = colour_at(v.fusion, w, h, x, y);
        }
    }

    fn bound(&self, v: &View) -> Option<f32> {
        let cw = v.geom.cells_w;
        let (w, h) = v.size;
        let n = cw * v.geom.cells_h;
        Some((0..n).fold(f32::NEG_INFINITY, |m, k| {
            let (x, y) = v.cell_centre(k % cw, k / cw);
            m.max(colour_at(v.fusion, w, h, x, y))
        }))
    }

    fn floor(&self, gate: Gate) -> Floor {
        match gate {
            Gate::Doubt | Gate::Reacquire => Floor::at_least(self.0.weak),
            Gate::Far | Gate::Follow | Gate::Shown => Floor {
                value: 0.0,
                strict: true,
            },
        }
    }

    fn beats(&self, cur: f32) -> f32 {
        cur + self.0.size_gain
    }

    fn confidence(&self, x: f32) -> Option<f32> {
        Some(x)
    }
}
