//! The tracker: `init` learns the object model on the first frame, `update` runs
//! predict → evaluate → estimate box → update swarm on every following frame.
//!
//! It is a few stages that own their state, each with its slice of the configuration:
//!
//! - the learnt model ([`learner`]: paper §4–6; eq. 4 samples → eq. 3 features →
//!   eq. 5–6 clustering → one LLNF rule per non-empty cluster, eq. 7–9);
//! - the motion ([`motion`]: the predictor swarm of eq. 10–11);
//! - the box estimator ([`estimator`]): the paper's [`centroid`] of the object samples, or
//!   the [`search`] over positions × scales of the LLNF's inside-vs-ring contrast, with
//!   (default) the fused estimate of the correlation filters ([`fused`]: a list of cues, the filter's response and the LLNF
//!   contrast, scored together over windows; the extent from a scale filter; found/lost
//!   from the filter's response against its reference);
//! - the track's own [`state`]: the last box, the frames lost, the search region.
//!
//! **update** = [`prepare`](Tracker::prepare) (the swarm predicts the box, the estimator lays
//! out its points in the search region) → the evaluator (LLNF outputs at the points; many
//! trackers can share one GPU batch) → [`finish`](Tracker::finish) (box, confidence,
//! found/lost; lost: the box is held, the region grows; the swarm learns the estimate).

use crate::Rng;
use crate::config::TrackerConfig;
use crate::error::{Error, Result};
use crate::evaluator::{Evaluator, cpu::CpuEvaluator};
use crate::frame::Frame;
use crate::geometry::{BBox, Point};
use estimator::{BoxEstimator, Observation, Start};
use learner::Learner;
use motion::Motion;
use rand::SeedableRng;
use state::State;

mod access;
mod centroid;
mod estimator;
mod fused;
mod grid;
mod learner;
mod motion;
mod search;
mod state;
mod track;

pub use track::{InitInfo, Track};

/// A frame's sample points and their LLNF outputs (buffers reused frame to frame).
#[derive(Default)]
struct Samples {
    points: Vec<Point>,
    ys: Vec<f32>,
}

/// The tracker. See the module docs for what `init` and `update` do.
pub struct Tracker {
    cfg: TrackerConfig,
    /// The one RNG behind every random draw, seeded at `init`.
    rng: Rng,
    eval: Box<dyn Evaluator>,
    learner: Learner,
    motion: Motion,
    estimator: BoxEstimator,
    state: State,
    samples: Samples,
    /// What `init` learnt, and the seconds `update` has spent in the evaluator.
    stats: (InitInfo, f64),
    /// A [`look_ahead`](Self::look_ahead) not finished yet: the random state before it.
    ahead: Option<Rng>,
}

impl Tracker {
    /// A tracker on the CPU evaluator. Validates the configuration.
    pub fn new(cfg: TrackerConfig) -> Result<Tracker> {
        Tracker::with_evaluator(cfg, Box::new(CpuEvaluator::default()))
    }

    /// A tracker whose hot path runs on `eval` (CPU or GPU).
    pub fn with_evaluator(cfg: TrackerConfig, eval: Box<dyn Evaluator>) -> Result<Tracker> {
        cfg.validate()?;
        Ok(Tracker {
            rng: Rng::seed_from_u64(cfg.seed),
            eval,
            learner: Learner::new(&cfg),
            motion: Motion::new(&cfg),
            estimator: BoxEstimator::new(&cfg),
            state: State::default(),
            samples: Samples::default(),
            stats: (InitInfo::default(), 0.0),
            ahead: None,
            cfg,
        })
    }

    /// Learn the object model from the first frame and the target's box. A box partly
    /// outside the frame is clipped; one of zero, negative or NaN size, or wholly outside,
    /// is an error.
    pub fn init(&mut self, frame: &Frame, bbox: BBox) -> Result<()> {
        let t0 = std::time::Instant::now();
        let b = state::init_box(frame, &bbox)?;
        self.ahead = None;
        self.rng = Rng::seed_from_u64(self.cfg.seed);
        let learnt = self.learner.learn(
            frame,
            &b,
            &self.cfg.features,
            &mut *self.eval,
            &mut self.rng,
        )?;
        self.motion
            .start(&b, frame.width, frame.height, &mut self.rng);
        self.state = State::start(frame.width, frame.height, b);
        self.estimator = BoxEstimator::new(&self.cfg);
        let init_score = self.estimator.init(Start {
            frame,
            bbox: b,
            region: self
                .state
                .search_region(&b, &self.cfg.search, &self.cfg.loss),
            eval: &mut *self.eval,
            params: &self.cfg.features,
            points: &mut self.samples.points,
            ys: &mut self.samples.ys,
        })?;
        self.stats.0 = InitInfo {
            rules: self.learner.model().rules.len(),
            inside_share: learnt.inside_share,
            init_score,
            features_ms: learnt.features_ms,
            cluster_ms: learnt.cluster_ms,
            total_ms: t0.elapsed().as_secs_f64() * 1e3,
        };
        Ok(())
    }

    /// Track the target into the next frame: [`prepare`](Self::prepare), the evaluator,
    /// [`finish`](Self::finish).
    pub fn update(&mut self, frame: &Frame) -> Result<Track> {
        let t = self.update_answer_first(frame);
        self.train_pending();
        t
    }

    /// [`update`](Self::update) that returns as soon as the box is known, leaving the
    /// correlation filters' training of this frame (which needs no frame: the samples are
    /// taken) for [`train_pending`](Self::train_pending) — for a caller that can answer
    /// first, like the TraX server. The next `prepare` trains first if it is still due:
    /// the boxes are the same either way.
    pub fn update_answer_first(&mut self, frame: &Frame) -> Result<Track> {
        self.prepare(frame)?;
        self.evaluate_samples(frame)?;
        self.finish_samples(frame)
    }

    /// The evaluator on the points `prepare` laid out, into `samples.ys` (timed).
    fn evaluate_samples(&mut self, frame: &Frame) -> Result<()> {
        let mut ys = std::mem::take(&mut self.samples.ys);
        let t0 = std::time::Instant::now();
        let r = self
            .eval
            .evaluate(frame, &self.samples.points, &self.cfg.features, &mut ys);
        self.stats.1 += t0.elapsed().as_secs_f64();
        self.samples.ys = ys;
        r
    }

    /// [`finish`](Self::finish) with the outputs `evaluate_samples` left.
    fn finish_samples(&mut self, frame: &Frame) -> Result<Track> {
        let ys = std::mem::take(&mut self.samples.ys);
        let t = self.finish(frame, &ys);
        self.samples.ys = ys;
        t
    }

    /// The first half of the update of a frame that has not been asked for yet but probably
    /// will be (the next numbered file, while the client reads the last answer): the pending
    /// training, `prepare` and the evaluation, kept for [`finish_ahead`](Self::finish_ahead).
    /// Any other call that prepares a frame (`update`, `prepare`, `update_answer_first`)
    /// first undoes it, so a look-ahead changes no result. An error leaves nothing pending.
    pub fn look_ahead(&mut self, frame: &Frame) -> Result<()> {
        // (prepare trains what the last frame left first)
        let rng = self.rng.clone();
        let r = self
            .prepare(frame)
            .map(|_| ())
            .and_then(|_| self.evaluate_samples(frame));
        match r {
            Ok(()) => self.ahead = Some(rng),
            Err(_) => {
                self.rng = rng;
                self.state.pending = None;
            }
        }
        r
    }

    /// The update of the frame [`look_ahead`](Self::look_ahead) prepared (the same frame:
    /// the caller knows it by its path), its training left pending as in
    /// [`update_answer_first`](Self::update_answer_first).
    pub fn finish_ahead(&mut self, frame: &Frame) -> Result<Track> {
        if self.ahead.take().is_none() {
            return Err(Error::Api(
                "finish_ahead() without a look_ahead() before it".into(),
            ));
        }
        self.finish_samples(frame)
    }

    /// The training the last [`update_answer_first`](Self::update_answer_first) (or
    /// [`finish`](Self::finish)) left; a no-op when none is pending.
    pub fn train_pending(&mut self) {
        self.estimator.train_pending();
    }

    /// First half of `update`: predict the box, lay out the sample points of this frame in
    /// the search region, and return them. Evaluate them (features + LLNF with
    /// [`model`](Self::model)), e.g. many trackers in one GPU batch, then call
    /// [`finish`](Self::finish) with the outputs.
    pub fn prepare(&mut self, frame: &Frame) -> Result<&[Point]> {
        // a look-ahead not taken: as if it had not run (the rest of what it set is set again)
        if let Some(r) = self.ahead.take() {
            self.rng = r;
        }
        if !self.motion.started() {
            return Err(Error::NotInitialised);
        }
        let st = &self.state;
        st.check_size(frame)?;
        let pred = self.motion.predict(&st.bbox).ok_or(Error::NotInitialised)?;
        let region = st.search_region(&pred, &self.cfg.search, &self.cfg.loss);
        self.estimator.lay_out(
            &region,
            (st.width, st.height),
            &mut self.samples.points,
            &mut self.rng,
        );
        self.state.pending = Some(pred);
        Ok(&self.samples.points)
    }

    /// Second half of `update`, on the frame `prepare` had: the LLNF outputs at the points
    /// `prepare` returned → box, confidence, found/lost; the swarm learns the observation.
    pub fn finish(&mut self, frame: &Frame, ys: &[f32]) -> Result<Track> {
        let Some(pred) = self.state.pending.take() else {
            return Err(Error::Api("finish() without a prepare() before it".into()));
        };
        let points = &self.samples.points;
        if ys.len() != points.len() {
            return Err(Error::Api(format!(
                "finish(): {} outputs for {} points",
                ys.len(),
                points.len()
            )));
        }
        let st = &self.state;
        let was_lost = st.lost();
        let e = self.estimator.estimate(&Observation {
            frame,
            points,
            ys,
            pred,
            last: st.bbox,
            lost: was_lost,
            width: st.width,
            height: st.height,
        });
        self.state.follow(&e, &pred);
        self.motion.follow(&e, was_lost, &mut self.rng);
        Ok(Track {
            bbox: self.state.bbox,
            found: e.shown,
            score: e.confidence,
        })
    }
}
