//! The colour-correction stage: the feature parameters of each frame are the
//! configuration's, with a per-frame colour map back to the first frame's light
//! ([`crate::colour`]; `colour_norm`, off in the paper preset).

use crate::colour::{ColourMap, ColourNorm, ColourStats};
use crate::config::{ColourConfig, TrackerConfig};
use crate::features::FeatureParams;
use crate::frame::Frame;

pub(super) struct ColourCorrection {
    cfg: ColourConfig,
    /// The configuration's feature parameters.
    base: FeatureParams,
    /// The first frame's statistics.
    reference: ColourStats,
    /// The next frame's statistics, when the caller already has them.
    hint: Option<ColourStats>,
    /// This frame's parameters: `base` with this frame's colour map.
    params: FeatureParams,
}

impl ColourCorrection {
    pub(super) fn new(cfg: &TrackerConfig) -> ColourCorrection {
        ColourCorrection {
            cfg: cfg.colour,
            base: cfg.features,
            reference: ColourStats::default(),
            hint: None,
            params: cfg.features,
        }
    }

    /// The first frame: its light is the reference.
    pub(super) fn start(&mut self, frame: &Frame) {
        self.params = self.base;
        self.params.colour = ColourMap::IDENTITY;
        if self.cfg.norm != ColourNorm::Off {
            self.reference = ColourStats::of(frame);
        }
    }

    /// The statistics of the next frame, computed by the caller (used once).
    pub(super) fn hint(&mut self, stats: ColourStats) {
        self.hint = Some(stats);
    }

    pub(super) fn take_hint(&mut self) -> Option<ColourStats> {
        self.hint.take()
    }

    /// This frame's colour map (from `hint`, the frame's statistics if the caller had them).
    pub(super) fn correct(&mut self, frame: &Frame, hint: Option<ColourStats>) {
        if self.cfg.norm != ColourNorm::Off {
            let now = hint.unwrap_or_else(|| ColourStats::of(frame));
            self.params.colour = ColourMap::between(
                &now,
                &self.reference,
                self.cfg.norm,
                (self.cfg.band_mean, self.cfg.band_gain),
            );
        }
    }

    /// The current frame's feature parameters.
    pub(super) fn params(&self) -> &FeatureParams {
        &self.params
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;

    fn grey(v: u8) -> Frame {
        let px: Vec<u8> = (0..16 * 16 * 3)
            .map(|k| v.saturating_add((k % 7) as u8 * 9))
            .collect();
        Frame::from_rgb(16, 16, px).unwrap()
    }

    #[test]
    fn a_darker_frame_is_mapped_back_and_the_paper_never_corrects() {
        let mut cfg = TrackerConfig::default();
        cfg.colour.norm = ColourNorm::Affine;
        let mut c = ColourCorrection::new(&cfg);
        c.start(&grey(120));
        assert!(c.params().colour.is_identity());
        c.correct(&grey(60), None);
        assert!(!c.params().colour.is_identity());
        // the same light again: identity (within the dead band)
        c.correct(&grey(120), None);
        assert!(c.params().colour.is_identity());
        // a hint stands for the frame's own statistics
        c.hint(ColourStats::of(&grey(60)));
        let h = c.take_hint();
        c.correct(&grey(120), h);
        assert!(!c.params().colour.is_identity());
        assert!(c.take_hint().is_none(), "a hint is used once");
        let mut p = ColourCorrection::new(&TrackerConfig::preset(Preset::Paper));
        p.start(&grey(120));
        p.correct(&grey(60), None);
        assert!(p.params().colour.is_identity());
    }
}
