//! What the fused estimate is given for a frame ([`Fusion`]); it returns the estimator's
//! [`Estimate`](crate::tracker::estimator::Estimate).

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
    pub width: u32,
    pub height: u32,
}
