//! The fused estimator's confidence against the target's reference response (stage
//! `confidence`, [`ConfidenceConfig`]): the translation filter's response at the fused peak,
//! divided by its mean over the first frames after `init`, which then follows confident
//! frames slowly and never falls below a share of its first value. A confidence judged
//! against its own running level follows a slow decline all the way down (a face turning
//! away, a box sliding onto the background beside it) and never says "lost"; a reference
//! set while the target was surely in view does (peak-to-reference gating, as MOSSE's and
//! LMCF's confidence-gated updates; Bolme et al. CVPR 2010, Wang et al. CVPR 2017).
//!
//! CPU only, like the filters whose response it reads (`crate::cf`): one number a frame.

use crate::config::ConfidenceConfig;

/// The reference response and how many frames set it so far.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Reference {
    value: f32,
    first: f32,
    frames: usize,
}

impl Reference {
    /// Still within the first `ref_frames` frames: every frame is taken as found and
    /// learnt from while the reference forms.
    pub(super) fn establishing(&self, c: &ConfidenceConfig) -> bool {
        self.frames < c.ref_frames
    }

    /// The reference, or `peak` itself before there is one.
    pub(super) fn or(&self, peak: f32) -> f32 {
        if self.value > 0.0 {
            self.value
        } else {
            peak.max(1e-6)
        }
    }

    /// A found frame's filter peak: part of the mean while the reference forms, else
    /// followed at `ref_rate` when the frame was `confident`.
    pub(super) fn observe(&mut self, c: &ConfidenceConfig, peak: f32, confident: bool) {
        if self.establishing(c) {
            self.frames += 1;
            self.value = if self.value > 0.0 {
                self.value + (peak - self.value) / self.frames as f32
            } else {
                peak
            };
            self.first = self.value;
        } else if confident && c.ref_rate > 0.0 {
            let v = self.value + c.ref_rate * (peak - self.value);
            self.value = v.max(c.ref_floor * self.first);
        }
    }
}

/// The size factor after a scale-filter change of `d` steps of `step`: at most
/// `scale_max_step` steps, within `scale_min`… `min(scale_max, lim)` of the first box.
pub(super) fn bounded_factor(
    c: &ConfidenceConfig,
    factor: f32,
    step: f32,
    d: f32,
    lim: f32,
) -> f32 {
    let d = d.clamp(-c.scale_max_step, c.scale_max_step);
    let (lo, hi) = factor_bounds(c, lim);
    (factor * step.powf(d)).clamp(lo, hi)
}

/// The smallest and largest size factor: `scale_min`… `min(scale_max, lim)` of the first box.
pub(super) fn factor_bounds(c: &ConfidenceConfig, lim: f32) -> (f32, f32) {
    (c.scale_min, lim.min(c.scale_max).max(c.scale_min))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_reference_is_the_first_frames_mean_then_follows_slowly_above_its_floor() {
        let c = ConfidenceConfig {
            ref_frames: 2,
            ref_rate: 0.5,
            ref_floor: 0.6,
            ..ConfidenceConfig::default()
        };
        let mut r = Reference::default();
        assert_eq!(r.or(0.3), 0.3);
        assert!(r.establishing(&c));
        r.observe(&c, 0.8, false);
        r.observe(&c, 0.6, false);
        assert!(!r.establishing(&c));
        assert!((r.or(0.0) - 0.7).abs() < 1e-6);
        // an unconfident frame is not followed
        r.observe(&c, 0.1, false);
        assert!((r.or(0.0) - 0.7).abs() < 1e-6);
        // a confident one is, at ref_rate, but not below 0.6 of 0.7
        r.observe(&c, 0.5, true);
        assert!((r.or(0.0) - 0.6).abs() < 1e-6);
        r.observe(&c, 0.0, true);
        assert!((r.or(0.0) - 0.42).abs() < 1e-6);
    }

    #[test]
    fn the_scale_moves_one_step_a_frame_within_its_bounds() {
        let c = ConfidenceConfig::default();
        // the filter asks for 5 steps up: one is taken
        assert!((bounded_factor(&c, 1.0, 1.04, 5.0, 10.0) - 1.04).abs() < 1e-6);
        assert!((bounded_factor(&c, 1.0, 1.04, -0.5, 10.0) - 1.04f32.powf(-0.5)).abs() < 1e-6);
        // never under scale_min of the first box, nor over the frame's limit
        assert_eq!(bounded_factor(&c, 0.331, 1.04, -1.0, 10.0), c.scale_min);
        assert_eq!(bounded_factor(&c, 1.9, 1.04, 1.0, 1.95), 1.95);
    }
}
