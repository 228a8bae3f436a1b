//! The motion stage: the predictor swarm of eq. 10–11 ([`PredictorSwarm`]) sets where the
//! next frame's search is; its size is the swarm's too as eq. 10 has it (paper preset), or
//! the last estimate's (default: a velocity on the size amplifies noise). A box found again
//! after a loss restarts the swarm's motion there (`restart_on_reacquire`).

use super::estimator::Estimate;
use crate::Rng;
use crate::config::TrackerConfig;
use crate::geometry::BBox;
use crate::predictor::{PredictorConfig, PredictorSwarm};

pub(super) struct Motion {
    cfg: PredictorConfig,
    /// The prediction's size is the swarm's (`predict_size`).
    predict_size: bool,
    /// Restart at a box found again after a loss (`restart_on_reacquire`).
    restart_on_reacquire: bool,
    /// From `init` on.
    swarm: Option<PredictorSwarm>,
}

impl Motion {
    pub(super) fn new(cfg: &TrackerConfig) -> Motion {
        Motion {
            cfg: cfg.predictor,
            predict_size: cfg.search.predict_size,
            restart_on_reacquire: cfg.loss.restart_on_reacquire,
            swarm: None,
        }
    }

    /// A swarm starting at the first frame's box.
    pub(super) fn start(&mut self, b: &BBox, width: u32, height: u32, rng: &mut Rng) {
        self.swarm = Some(PredictorSwarm::new(self.cfg, b, width, height, rng));
    }

    pub(super) fn started(&self) -> bool {
        self.swarm.is_some()
    }

    /// The predicted box of the next frame, given the last estimate `last` (`None` before
    /// `start`).
    pub(super) fn predict(&mut self, last: &BBox) -> Option<BBox> {
        let mut predicted = self.swarm.as_mut()?.predict();
        let k = self.cfg.max_step;
        if k > 0.0 {
            // a swarm that learnt its velocity from a window drifting over a flat response
            // runs ahead of it, and the window with it: never more than k sides a frame
            let m = k * 0.5 * (last.w + last.h);
            let cx = predicted.cx().clamp(last.cx() - m, last.cx() + m);
            let cy = predicted.cy().clamp(last.cy() - m, last.cy() + m);
            if (cx, cy) != (predicted.cx(), predicted.cy()) {
                predicted = BBox::from_center(cx, cy, predicted.w, predicted.h);
            }
        }
        Some(if self.predict_size {
            predicted
        } else {
            BBox::from_center(predicted.cx(), predicted.cy(), last.w, last.h)
        })
    }

    /// The swarm learns the frame's estimate (`was_lost`: the target was lost before it).
    pub(super) fn follow(&mut self, e: &Estimate, was_lost: bool, rng: &mut Rng) {
        let Some(swarm) = self.swarm.as_mut() else {
            return;
        };
        let restart = e.found && was_lost && self.restart_on_reacquire;
        if e.follows && !e.found {
            // a box followed while lost: the swarm moves with it
            swarm.observe(Some(&e.bbox), rng);
        } else if !e.found {
            swarm.observe(None, rng);
        } else if restart {
            // the velocity into a re-detected box is not the target's motion
            swarm.jump_to(&e.bbox);
        } else {
            swarm.observe(Some(&e.bbox), rng);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Preset;
    use rand::SeedableRng;

    fn found(b: BBox) -> Estimate {
        Estimate {
            bbox: b,
            score: 1.0,
            confidence: 1.0,
            found: true,
            follows: false,
            shown: true,
        }
    }

    #[test]
    fn the_default_keeps_the_last_size_and_the_paper_predicts_it() {
        let mut rng = Rng::seed_from_u64(0);
        let b = BBox::new(100.0, 100.0, 20.0, 40.0);
        let mut m = Motion::new(&TrackerConfig::default());
        assert!(m.predict(&b).is_none() && !m.started());
        m.start(&b, 640, 480, &mut rng);
        let last = BBox::new(0.0, 0.0, 30.0, 50.0);
        let p = m.predict(&last).unwrap();
        assert_eq!((p.w, p.h), (30.0, 50.0));
        let mut m = Motion::new(&TrackerConfig::preset(Preset::Paper));
        m.start(&b, 640, 480, &mut rng);
        let p = m.predict(&last).unwrap();
        assert!((p.w - 20.0).abs() < 2.0 && (p.h - 40.0).abs() < 4.0, "{p}");
    }

    #[test]
    fn a_reacquired_box_restarts_the_motion_there() {
        let mut rng = Rng::seed_from_u64(0);
        let b = BBox::new(100.0, 100.0, 20.0, 40.0);
        let mut m = Motion::new(&TrackerConfig::default());
        m.start(&b, 640, 480, &mut rng);
        for k in 1..6 {
            m.predict(&b);
            m.follow(
                &found(BBox::new(100.0 + 5.0 * k as f32, 100.0, 20.0, 40.0)),
                false,
                &mut rng,
            );
        }
        // moving right at about 5 px a frame; found again far away after a loss: no
        // velocity is learnt from the jump, the prediction is at the new box
        let away = BBox::new(400.0, 300.0, 20.0, 40.0);
        m.predict(&b);
        m.follow(&found(away), true, &mut rng);
        let p = m.predict(&away).unwrap();
        assert!(
            (p.cx() - away.cx()).abs() < 10.0 && (p.cy() - away.cy()).abs() < 10.0,
            "{p}"
        );
    }

    /// A swarm that learnt 40 px a frame predicts at most half the box's mean side (15 px)
    /// from the last box with `predictor_max_step = 0.5`; with 0, the whole 40 px.
    #[test]
    fn the_prediction_moves_at_most_max_step_sides_a_frame() {
        let run = |max_step: f32| {
            let mut rng = Rng::seed_from_u64(0);
            let mut cfg = TrackerConfig::default();
            cfg.predictor.max_step = max_step;
            let mut m = Motion::new(&cfg);
            let mut b = BBox::new(100.0, 100.0, 20.0, 40.0);
            m.start(&b, 2000, 480, &mut rng);
            for _ in 0..30 {
                m.predict(&b);
                b = BBox::new(b.x + 40.0, b.y, 20.0, 40.0);
                m.follow(&found(b), false, &mut rng);
            }
            m.predict(&b).unwrap().cx() - b.cx()
        };
        let (clamped, free) = (run(0.5), run(0.0));
        assert!((clamped - 15.0).abs() < 1e-3, "{clamped}");
        assert!(free > 35.0, "{free}");
    }
}
