//! What the fused estimate of [`super::appearance`] is given for a frame ([`Fusion`]), what
//! it returns ([`Fused`]), and the LLNF term it mixes into the filter's response
//! ([`colour_at`]).

use crate::frame::Frame;
use crate::geometry::BBox;

/// What the fused estimate is given for one frame.
pub(super) struct Fusion<'a> {
    pub frame: &'a Frame,
    pub pred: BBox,
    /// The LLNF search's own best box.
    pub llnf_box: BBox,
    /// The LLNF's inside-vs-ring contrast of a box (its grid's integral is built).
    pub contrast: &'a dyn Fn(&BBox) -> f32,
    /// The first frame's LLNF contrast.
    pub init_score: f32,
    /// Lost in the frame before.
    pub lost: bool,
    /// `llnf_box` is the whole-frame re-check's, away from the track.
    pub jumped: bool,
    /// The share of the level a peak needs to be found (higher once lost).
    pub ratio: f32,
    pub width: u32,
    pub height: u32,
}

/// The normalised LLNF contrast of a `w × h` box centred at `(x, y)`, in steps of 1/1024:
/// the GPU's LLNF outputs agree with the CPU's to about 1e-4, not bit for bit, and the fused
/// peak's sub-cell refinement would carry such a difference into the box; quantised, the two
/// backends give the same boxes.
pub(super) fn colour_at(f: &Fusion, w: f32, h: f32, x: f32, y: f32) -> f32 {
    let q = |v: f32| super::grid::round_inline(v * 1024.0) / 1024.0;
    let c0 = q(f.init_score).max(0.05);
    (q((f.contrast)(&BBox::from_center(x, y, w, h))) / c0).clamp(-1.0, 1.5)
}

/// The fused estimate of one frame.
pub(super) struct Fused {
    pub bbox: BBox,
    /// What the decisions read: the fused peak (against its level), or in reference mode
    /// the filter's peak over the reference.
    pub score: f32,
    /// What the frame reports as its confidence: in reference mode the weaker of the two
    /// cues at the peak, the filter's (peak over reference) and the LLNF's (contrast over
    /// the first frame's); else `score`.
    pub confidence: f32,
    pub found: bool,
    /// The box is still the re-check's after the fusion.
    pub jumped: bool,
}
