//! While lost, a window where the target's last motion would have taken it
//! (`cf_coast_frames`): a target hidden by a passer-by walks on behind it, and by the time
//! it is seen again it has left the window at the held box, while the LLNF's best box over
//! the grown search region may be anything of the target's colours. The displacement per
//! frame is smoothed over found frames; the window is read on lost frames only, as a
//! candidate held to what ends any loss (see `FusedEstimator::estimate`).
//!
//! Not the predictor swarm's motion: the swarm holds its state while lost (coasting there,
//! a knob that was removed, moved the one window away from the held box, and in a replica
//! of the occlusion test's scene 0.8 lost the target that 0.5 and 0.95 found again), and
//! its damped constant velocity (gain 0.7) carries a prediction iterated `k` frames at most
//! 2.3 frames' displacement ahead: behind a passer-by the target walks on for 20 frames and
//! more.

use super::cues::{Gate, Peak};
use super::{FusedEstimator, Fusion};

/// Weight of a found frame's displacement in the smoothed one.
const RATE: f32 = 0.2;

/// The track's recent motion.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Coast {
    /// Smoothed displacement per frame over consecutive found frames (pixels).
    v: (f32, f32),
    /// The last found centre.
    last: Option<(f32, f32)>,
    /// Lost frames since it.
    since: u32,
}

impl Coast {
    /// A found frame with its centre; `was_lost`: the frame before it was lost (a jump, not
    /// a displacement).
    pub(super) fn found(&mut self, c: (f32, f32), was_lost: bool) {
        if let (Some(l), false) = (self.last, was_lost) {
            self.v.0 += RATE * (c.0 - l.0 - self.v.0);
            self.v.1 += RATE * (c.1 - l.1 - self.v.1);
        }
        self.last = Some(c);
        self.since = 0;
    }

    /// A lost frame.
    pub(super) fn lost(&mut self) {
        self.since = self.since.saturating_add(1);
    }

    /// A frame's outcome: its centre when found (None: lost); `was_lost`: the frame before.
    pub(super) fn follow(&mut self, found: Option<(f32, f32)>, was_lost: bool) {
        match found {
            Some(c) => self.found(c, was_lost),
            None => self.lost(),
        }
    }

    /// The centre this frame would have at the smoothed motion from the last found one, while
    /// that is at most `frames` frames back (None: never found, or longer ago).
    pub(super) fn centre(&self, frames: u32) -> Option<(f32, f32)> {
        let l = self.last?;
        let k = self.since.saturating_add(1);
        let k = k as f32;
        (k <= frames as f32).then_some((l.0 + self.v.0 * k, l.1 + self.v.1 * k))
    }
}

impl FusedEstimator {
    /// On a lost frame (`cf_coast_frames`), the fused peak in a window at the centre the
    /// smoothed motion gives, when that is a quarter of the window or more from the first
    /// window's centre, and when it replaces `near` (the first window's peak): a higher
    /// fused score and every cue clear of what ends a loss ([`Gate::Reacquire`]), the box
    /// `reacquire_inside` in the frame. None: no window read, or its peak does not replace.
    pub(super) fn coast_window(&mut self, f: &Fusion, near: &Peak) -> Option<Peak> {
        let c = self.cfg.confidence;
        let (ex, ey) = self.coast.centre(c.coast_frames).filter(|_| f.lost)?;
        let (ex, ey) = (
            ex.clamp(0.0, f.width as f32),
            ey.clamp(0.0, f.height as f32),
        );
        let g = self.geom(near.window.0, near.window.1);
        if (ex - g.cx).abs() <= 0.25 * g.src_w && (ey - g.cy).abs() <= 0.25 * g.src_h {
            return None;
        }
        let e = self.peak(f, ex, ey);
        self.replaces(f, &e, near, Gate::Reacquire).then_some(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_goes_on_at_the_smoothed_motion_and_stops_after_its_frames() {
        let mut c = Coast::default();
        assert_eq!(c.centre(10), None);
        for k in 0..40 {
            c.found((100.0 + 2.0 * k as f32, 50.0), false);
        }
        // 2 px a frame to within the smoothing's remainder
        let (x0, y0) = c.centre(10).unwrap();
        assert!((x0 - 180.0).abs() < 0.01 && y0 == 50.0, "{x0} {y0}");
        c.lost();
        c.lost();
        let (x, _) = c.centre(10).unwrap();
        assert!((x - 184.0).abs() < 0.01, "{x}");
        for _ in 0..8 {
            c.lost();
        }
        assert_eq!(c.centre(10), None, "11 frames after the last found one");
        // a jump after a loss is not a displacement
        c.found((400.0, 50.0), true);
        let (x, _) = c.centre(10).unwrap();
        assert!((x - 402.0).abs() < 0.01, "{x}");
    }
}
