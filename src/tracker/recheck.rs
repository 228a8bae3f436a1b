//! The re-check's state: a box taken again after a loss may be a look-alike, so the track is
//! on probation until its confidence is no longer weak, and every `recheck_interval` frames of
//! probation the whole frame is searched too (a second grid, `global`) for a clearly better
//! candidate (the search is in [`search`](super::search), the decision in `finish`).

use super::search::Grid;
use crate::geometry::Point;

#[derive(Debug, Default)]
pub(super) struct Recheck {
    /// Frames on probation so far.
    pub(super) weak_frames: usize,
    /// Re-acquired after a loss, and not yet confidently found.
    pub(super) probation: bool,
    /// This frame's box came from the whole-frame re-check, away from the track.
    pub(super) jumped: bool,
    /// This frame is a whole-frame re-check: the tracker's points hold the local grid's
    /// points, then those of the whole-frame grid `global`.
    pub(super) checking: bool,
    pub(super) global: Grid,
    pub(super) global_points: Vec<Point>,
    /// How many of the tracker's points belong to the local grid.
    pub(super) n_local: usize,
}
