//! The track's own state: the frame size, the last box, how long the target has been lost,
//! and the prediction between `prepare` and `finish`; the search region follows from it.

use super::estimator::Estimate;
use crate::config::{LossConfig, SearchConfig};
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::geometry::BBox;

#[derive(Debug, Clone)]
pub(super) struct State {
    pub width: u32,
    pub height: u32,
    /// The last estimate (held while the target is lost).
    pub bbox: BBox,
    /// Frames lost in a row.
    pub lost_frames: u32,
    /// The predicted box between `prepare` and `finish`.
    pub pending: Option<BBox>,
}

impl Default for State {
    fn default() -> State {
        State {
            width: 0,
            height: 0,
            bbox: BBox::new(0.0, 0.0, 0.0, 0.0),
            lost_frames: 0,
            pending: None,
        }
    }
}

impl State {
    /// A track starting at `bbox` on a `width × height` frame.
    pub(super) fn start(width: u32, height: u32, bbox: BBox) -> State {
        State {
            width,
            height,
            bbox,
            ..State::default()
        }
    }

    /// A frame of the size the track started on, or an error saying both sizes.
    pub(super) fn check_size(&self, frame: &Frame) -> Result<()> {
        if frame.width != self.width || frame.height != self.height {
            return Err(Error::Input(format!(
                "frame is {}x{}, but the tracker was initialised on {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        Ok(())
    }

    pub(super) fn lost(&self) -> bool {
        self.lost_frames > 0
    }

    /// The search region around a predicted box: scaled by `search_scale` plus
    /// `search_margin` pixels, grown by `lost_growth` per lost frame until it covers the
    /// frame.
    pub(super) fn search_region(&self, pred: &BBox, s: &SearchConfig, loss: &LossConfig) -> BBox {
        let grow = loss.growth.powi(self.lost_frames.min(64) as i32);
        let scale = s.region_scale * grow;
        let m = s.region_margin * grow;
        let r = BBox::from_center(
            pred.cx(),
            pred.cy(),
            pred.w * scale + 2.0 * m,
            pred.h * scale + 2.0 * m,
        );
        let c = r.clip_to(self.width, self.height);
        if c.w < 1.0 || c.h < 1.0 {
            BBox::new(0.0, 0.0, self.width as f32, self.height as f32)
        } else {
            c
        }
    }

    /// After a frame's estimate: a found box is the new one; not found, the estimate's box
    /// where it follows the evidence, else the prediction `pred` (the swarm holds).
    pub(super) fn follow(&mut self, e: &Estimate, pred: &BBox) {
        if e.found {
            self.bbox = e.bbox;
            self.lost_frames = 0;
        } else {
            self.lost_frames += 1;
            self.bbox = if e.follows {
                e.bbox
            } else {
                pred.keep_center_inside(self.width, self.height)
            };
        }
    }
}

/// The first frame's box, clipped to the frame; one of zero, negative or NaN size, or
/// wholly outside, is an error.
pub(super) fn init_box(frame: &Frame, bbox: &BBox) -> Result<BBox> {
    if !bbox.is_valid() {
        return Err(Error::InitBox {
            bbox: bbox.to_string(),
            reason: "width and height must be positive finite numbers".into(),
        });
    }
    let b = bbox.clip_to(frame.width, frame.height);
    if b.w < 1.0 || b.h < 1.0 {
        return Err(Error::InitBox {
            bbox: bbox.to_string(),
            reason: format!(
                "the box lies outside the {}x{} frame (less than one pixel inside)",
                frame.width, frame.height
            ),
        });
    }
    Ok(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TrackerConfig;

    #[test]
    fn the_region_grows_while_lost_until_it_covers_the_frame() {
        let cfg = TrackerConfig::default();
        let (s, l) = (&cfg.search, &cfg.loss);
        let mut st = State::start(640, 480, BBox::new(100.0, 100.0, 20.0, 40.0));
        let pred = BBox::new(100.0, 100.0, 20.0, 40.0);
        // 2× the box plus 24 px on every side
        assert_eq!(
            st.search_region(&pred, s, l),
            BBox::new(66.0, 56.0, 88.0, 128.0)
        );
        let lost = Estimate {
            bbox: pred,
            score: 0.0,
            confidence: 0.0,
            found: false,
            follows: false,
            shown: false,
        };
        st.follow(&lost, &pred);
        assert!(st.lost());
        let r = st.search_region(&pred, s, l);
        assert!((r.w - 1.5 * 88.0).abs() < 1e-3 && (r.h - 1.5 * 128.0).abs() < 1e-3);
        for _ in 0..20 {
            st.follow(&lost, &pred);
        }
        assert_eq!(
            st.search_region(&pred, s, l),
            BBox::new(0.0, 0.0, 640.0, 480.0)
        );
        // found again: the box is the estimate's and the region is back to its size
        let found = Estimate {
            bbox: BBox::new(300.0, 200.0, 20.0, 40.0),
            found: true,
            ..lost
        };
        st.follow(&found, &pred);
        assert_eq!((st.lost_frames, st.bbox), (0, found.bbox));
    }

    #[test]
    fn a_lost_target_holds_the_prediction_with_its_centre_inside() {
        let mut st = State::start(100, 100, BBox::new(10.0, 10.0, 10.0, 10.0));
        let e = Estimate {
            bbox: BBox::new(0.0, 0.0, 1.0, 1.0),
            score: 0.0,
            confidence: 0.0,
            found: false,
            follows: false,
            shown: false,
        };
        st.follow(&e, &BBox::new(120.0, 50.0, 10.0, 10.0));
        assert!(st.bbox.cx() <= 100.0 && st.bbox.w == 10.0, "{}", st.bbox);
    }

    /// A lost frame whose box follows its evidence moves the track there, still lost.
    #[test]
    fn a_lost_box_that_follows_is_taken_and_the_loss_goes_on() {
        let mut st = State::start(100, 100, BBox::new(10.0, 10.0, 10.0, 10.0));
        let e = Estimate {
            bbox: BBox::new(40.0, 30.0, 10.0, 10.0),
            score: 0.25,
            confidence: 0.3,
            found: false,
            follows: true,
            shown: false,
        };
        st.follow(&e, &BBox::new(10.0, 10.0, 10.0, 10.0));
        assert_eq!((st.bbox, st.lost_frames), (e.bbox, 1));
    }
}
