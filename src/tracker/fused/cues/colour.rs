//! The LLNF's colour cue: the inside-vs-ring contrast of the LLNF outputs over a box of the
//! current size at each cell, over the first frame's contrast (in `[−1, 1.5]`). Weight
//! `cf_merge`; below `cf_weak_colour` it puts the first window's peak in doubt and a peak
//! read elsewhere must reach it to end a loss from the coast window or at another size; a
//! peak of the window at the LLNF's best box must have some contrast (`> 0`) to replace the
//! first window's; another size must raise it by `cf_reacquire_scale_colour_gain`.
//!
//! Its weight falls where the colour sees a distractor that the filter does not
//! ([`Distractor`]): a clip with another object of the target's colours nearby (the cars
//! Woman passes) is tracked on the filter's shape more, one whose colour stands alone (a
//! runner among others in other colours) keeps the colour in full.
//!
//! On the CPU: one lookup of the LLNF grid's integral image per cell (the LLNF outputs
//! themselves come from the GPU kernels when there is one); the distractor's measure is one
//! pass over the window's cells a frame, over the scores already computed.

use super::{Cue, Floor, Gate, View};
use crate::config::stages::ColourCueConfig;
use crate::geometry::BBox;
use crate::tracker::fused::input::Fusion;

pub(super) struct ColourCue {
    cfg: ColourCueConfig,
    distractor: Distractor,
}

impl ColourCue {
    /// `rate`: how fast the distractor's running mean follows (`cf_ref_rate`).
    pub(super) fn new(cfg: &ColourCueConfig, rate: f32) -> ColourCue {
        ColourCue {
            cfg: *cfg,
            distractor: Distractor::new(cfg, rate),
        }
    }
}

/// The colour's share of its weight, from how much more it scores a distractor than the
/// filter does. Each frame not lost, the excess is the colour's best value at a box one
/// mean side or more from the first window's fused peak, less the filter's best response
/// there over its reference; its running mean `d` (from the first frame's excess, at
/// `rate`) sets the share `clamp(1 − gain·max(0, d − margin), 0, 1)`.
///
/// Why: the colour alone cannot tell the target from an object of its colours, while the
/// filter's shape can; the share falls only where the colour has seen such an object for a
/// while (the running mean), not on a frame's passing look-alike. On the 13 clips (OPE,
/// seeds 0–4) the far colour's median is 0.52–0.80 of the first contrast on Woman, Dog and
/// Vase, 0.17–0.23 on Bolt2, VOT-bag and Girl, and the filter's 0.03–0.07 on all.
#[derive(Debug, Clone, Copy)]
pub(super) struct Distractor {
    gain: f32,
    margin: f32,
    rate: f32,
    /// The running mean of the excess (None: not measured yet).
    mean: Option<f32>,
}

impl Distractor {
    pub(super) fn new(cfg: &ColourCueConfig, rate: f32) -> Distractor {
        Distractor {
            gain: cfg.distractor,
            margin: cfg.distractor_margin,
            rate,
            mean: None,
        }
    }

    /// A frame's excess.
    pub(super) fn observe(&mut self, excess: f32) {
        let m = self.mean.get_or_insert(excess);
        *m += self.rate * (excess - *m);
    }

    /// The share of the weight kept.
    pub(super) fn share(&self) -> f32 {
        match self.mean {
            Some(d) if self.gain > 0.0 => {
                (1.0 - self.gain * (d - self.margin).max(0.0)).clamp(0.0, 1.0)
            }
            _ => 1.0,
        }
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
        self.cfg.weight * self.distractor.share()
    }

    /// Read for its floors even when a distractor has taken all of its weight.
    fn active(&self) -> bool {
        self.cfg.weight > 0.0
    }

    fn distractor(&mut self, far: f32, flag_far: f32) {
        // both in the range of the colour's values, as a far filter response over its
        // reference can be anything
        self.distractor
            .observe(far.clamp(-1.0, 1.5) - flag_far.clamp(-1.0, 1.5));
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
            Gate::Doubt | Gate::Reacquire => Floor::at_least(self.cfg.weak),
            Gate::Far | Gate::Follow | Gate::Shown => Floor {
                value: 0.0,
                strict: true,
            },
        }
    }

    fn beats(&self, cur: f32) -> f32 {
        cur + self.cfg.size_gain
    }

    fn confidence(&self, x: f32) -> Option<f32> {
        Some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn distractor(gain: f32) -> Distractor {
        let cfg = ColourCueConfig {
            distractor: gain,
            distractor_margin: 0.3,
            ..ColourCueConfig::default()
        };
        Distractor::new(&cfg, 0.02)
    }

    /// The share stays whole until the running excess passes the margin, then falls by
    /// the gain per unit of excess, to nothing.
    #[test]
    fn the_colour_keeps_its_weight_until_a_distractor_lasts() {
        let mut d = distractor(4.0);
        assert_eq!(d.share(), 1.0, "nothing measured yet");
        d.observe(0.25);
        assert_eq!(d.share(), 1.0, "under the margin");
        // a look-alike on one frame moves the running mean by the rate only
        d.observe(1.25);
        assert!((d.mean.unwrap() - 0.27).abs() < 1e-6);
        assert_eq!(d.share(), 1.0);
        // one that lasts takes the weight away
        for _ in 0..60 {
            d.observe(1.25);
        }
        let m = d.mean.unwrap();
        assert!(m > 0.7, "{m}");
        assert!((d.share() - (1.0 - 4.0 * (m - 0.3)).max(0.0)).abs() < 1e-6);
        for _ in 0..200 {
            d.observe(1.25);
        }
        assert_eq!(d.share(), 0.0);
    }

    /// With a gain of 0 the weight is `cf_merge` whatever the colour sees; with all of
    /// it taken, the cue is still read for its floors.
    #[test]
    fn a_gain_of_zero_keeps_the_weight_and_a_weightless_cue_keeps_its_floors() {
        let mut d = distractor(0.0);
        d.observe(1.5);
        assert_eq!(d.share(), 1.0);
        let mut c = ColourCue::new(&ColourCueConfig::default(), 1.0);
        c.distractor(1.5, -1.0);
        assert_eq!(c.weight(), 0.0);
        assert!(c.active());
        let cfg = ColourCueConfig::default();
        let mut c = ColourCue::new(&cfg, 1.0);
        c.distractor(0.2, 0.1);
        assert_eq!(c.weight(), cfg.weight);
    }
}
