//! What the fused estimate is given for a frame ([`Fusion`]) and what it returns
//! ([`Fused`]).

use crate::frame::Frame;
use crate::geometry::BBox;

/// What the fused estimate is given for one frame.
pub(in crate::tracker) struct Fusion<'a> {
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
    pub width: u32,
    pub height: u32,
}

/// The fused estimate of one frame.
pub(in crate::tracker) struct Fused {
    pub bbox: BBox,
    /// What the decisions read: the flag cue's confidence (the filter's peak over its
    /// reference).
    pub score: f32,
    /// What the frame reports as its confidence: the weakest cue's part at the peak, with
    /// the found flag folded in (`cf_flag_confidence`).
    pub confidence: f32,
    pub found: bool,
    /// Lost, but the box follows the peak (`cf_follow_lost`).
    pub follows: bool,
    /// The box is still the re-check's after the fusion.
    pub jumped: bool,
}
