//! Many targets in one video: a [`MultiTracker`] owns one [`Tracker`] per target (its own
//! model, swarm and seed, so one target's boxes do not depend on the others) and one
//! evaluator for all of them. Every frame is decoded once by the caller and handed to
//! [`MultiTracker::step`]; on the GPU the points of every target go up in **one dispatch** per frame with
//! the frame uploaded once ([`GpuContext::evaluate_batch`] shares the crop of items on the
//! same frame, and [`Lockstep`] is the same driver `eval`'s GPU batches use); on the CPU
//! the targets are spread over threads.
//!
//! Targets start on their own frames (`TargetSpec::start`); a target whose start fails (a
//! box outside the frame) is recorded in [`MultiTracker::failures`] and the others go on.
//!
//! ```no_run
//! use llnf_track::multi::{MultiBackend, MultiTracker, TargetSpec};
//! use llnf_track::{BBox, Frame, TrackerConfig};
//! # fn main() -> llnf_track::Result<()> {
//! let targets = vec![
//!     TargetSpec { id: 1, start: 0, bbox: BBox::new(10.0, 20.0, 30.0, 40.0), line: 1 },
//!     TargetSpec { id: 2, start: 5, bbox: BBox::new(100.0, 50.0, 20.0, 20.0), line: 2 },
//! ];
//! let mut mt = MultiTracker::new(TrackerConfig::default(), targets, MultiBackend::Cpu { threads: 4 })?;
//! for k in 1..=100 {
//!     let frame = Frame::load(format!("seq/img/{k:04}.jpg").as_ref())?;
//!     for t in mt.step(&frame)? {
//!         println!("{},{},{}", t.frame + 1, t.id, t.track.bbox);
//!     }
//! }
//! # Ok(()) }
//! ```

use crate::config::TrackerConfig;
use crate::error::{Error, Result};
use crate::eval::batch::{Lane, Lockstep};
use crate::eval::queue::par_each;
use crate::evaluator::cpu::CpuEvaluator;
use crate::evaluator::gpu::{BatchItem, GpuContext};
use crate::frame::Frame;
use crate::tracker::{Track, Tracker};
use std::time::Instant;

/// The targets file and its specs live with the other formats; here for the paths
/// `llnf_track::multi::{TargetSpec, parse_targets}`.
pub use crate::eval::formats::{TargetSpec, parse_targets};

/// The seed of target `id` in a run with seed `seed`: a mix of both (SplitMix64), so every
/// target draws its own numbers whatever the other targets are. A single-target run with
/// this seed gives the same boxes as the target's boxes in a multi-target run. 63 bits, as
/// every seed of the configuration.
pub fn derive_seed(seed: u64, id: u32) -> u64 {
    fn mix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    mix(seed ^ mix(id as u64 ^ 0x6c6c_6e66_0000_0000)) >> 1
}

/// Where the targets' points are evaluated.
pub enum MultiBackend {
    /// The CPU, the targets spread over `threads` threads (1: all on the caller's thread).
    Cpu { threads: usize },
    /// One GPU dispatch per frame for every target; `threads` threads lay out the points and
    /// finish the frames (the correlation filters, the swarm) on the CPU.
    Gpu {
        ctx: Box<GpuContext>,
        threads: usize,
    },
}

impl MultiBackend {
    /// The backend a choice selects, as [`crate::evaluator::create`] does for one tracker:
    /// `Auto` takes a hardware GPU if there is one (saying so in an `info` log record
    /// unless `quiet`), else the CPU; `Gpu` any adapter, lavapipe included, or an error.
    pub fn create(choice: crate::Backend, threads: usize, quiet: bool) -> Result<MultiBackend> {
        use crate::evaluator::gpu::AdapterChoice;
        let gpu = |ctx| MultiBackend::Gpu {
            ctx: Box::new(ctx),
            threads,
        };
        Ok(match choice {
            crate::Backend::Cpu => MultiBackend::Cpu { threads },
            crate::Backend::Gpu => gpu(GpuContext::new(AdapterChoice::Any)?),
            crate::Backend::Auto => match GpuContext::new(AdapterChoice::HardwareOnly) {
                Ok(ctx) => {
                    if !quiet {
                        log::info!("backend auto: using GPU adapter {}", ctx.adapter_name());
                    }
                    gpu(ctx)
                }
                Err(e) => {
                    if !quiet {
                        log::info!("backend auto: using the CPU ({e})");
                    }
                    MultiBackend::Cpu { threads }
                }
            },
        })
    }
}

/// A target's result on one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetTrack {
    pub id: u32,
    /// The frame (0-based).
    pub frame: usize,
    pub track: Track,
}

/// A target that could not start (or stopped): its spec and why.
#[derive(Debug)]
pub struct TargetFailure {
    pub spec: TargetSpec,
    /// The frame (0-based) it failed on.
    pub frame: usize,
    pub error: Error,
}

/// Time spent so far, summed over the frames.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub struct MultiTiming {
    pub frames: usize,
    /// Target updates (a target's frame after its start frame).
    pub target_updates: usize,
    /// Targets started (their first frame: init).
    pub target_inits: usize,
    /// Wall-clock seconds in [`MultiTracker::step`].
    pub step_secs: f64,
    /// Of `step_secs`, the part spent on features + LLNF outputs: the GPU dispatch's wall
    /// time, or on the CPU the threads' evaluator time scaled to the wall clock.
    pub evaluate_secs: f64,
    /// GPU dispatches (one per frame with a target to update).
    pub gpu_dispatches: usize,
    /// 32-bit words uploaded to the GPU's pixel buffer, summed over the dispatches.
    pub gpu_pixel_words: usize,
}

/// The lockstep driver's view of one GPU step's slots: what every slot reads.
struct StepCx<'f> {
    cfg: &'f TrackerConfig,
    k: usize,
    frame: &'f Frame,
}

enum State {
    Waiting,
    Live(Box<Tracker>),
    Done,
}

struct Slot {
    spec: TargetSpec,
    state: State,
    /// This frame's outcome, between the phases of a step.
    out: Option<Result<Track>>,
    /// This frame's thread time: the whole target's, and of it the evaluator's.
    cpu_secs: f64,
    eval_secs: f64,
}

/// N trackers, one evaluator. See the module docs.
pub struct MultiTracker {
    cfg: TrackerConfig,
    slots: Vec<Slot>,
    backend: MultiBackend,
    frame: usize,
    size: Option<(u32, u32)>,
    /// The GPU backend's lockstep driver (its threads the backend's).
    driver: Lockstep,
    tracks: Vec<TargetTrack>,
    failures: Vec<TargetFailure>,
    timing: MultiTiming,
}

impl MultiTracker {
    /// Trackers for `targets` (sorted by id; ids must be distinct), each with the
    /// configuration `cfg` and the seed [`derive_seed`]`(cfg.seed, id)`.
    pub fn new(
        cfg: TrackerConfig,
        mut targets: Vec<TargetSpec>,
        backend: MultiBackend,
    ) -> Result<MultiTracker> {
        cfg.validate()?;
        targets.sort_by_key(|t| t.id);
        if let Some(w) = targets.windows(2).find(|w| w[0].id == w[1].id) {
            return Err(Error::Input(format!(
                "line {}: target id {} is already used on line {}",
                w[1].line.max(w[0].line),
                w[1].id,
                w[1].line.min(w[0].line)
            )));
        }
        let threads = match &backend {
            MultiBackend::Cpu { threads } | MultiBackend::Gpu { threads, .. } => *threads,
        };
        Ok(MultiTracker {
            cfg,
            slots: targets
                .into_iter()
                .map(|spec| Slot {
                    spec,
                    state: State::Waiting,
                    out: None,
                    cpu_secs: 0.0,
                    eval_secs: 0.0,
                })
                .collect(),
            backend,
            frame: 0,
            size: None,
            driver: Lockstep::new(threads),
            tracks: Vec::new(),
            failures: Vec::new(),
            timing: MultiTiming::default(),
        })
    }

    /// `"cpu"` or `"gpu"`.
    pub fn backend_name(&self) -> &'static str {
        match self.backend {
            MultiBackend::Cpu { .. } => "cpu",
            MultiBackend::Gpu { .. } => "gpu",
        }
    }

    /// The GPU adapter's name, if any.
    pub fn adapter(&self) -> Option<String> {
        match &self.backend {
            MultiBackend::Cpu { .. } => None,
            MultiBackend::Gpu { ctx, .. } => Some(ctx.adapter_name()),
        }
    }

    /// The targets, sorted by id.
    pub fn targets(&self) -> impl Iterator<Item = &TargetSpec> {
        self.slots.iter().map(|s| &s.spec)
    }

    /// The targets that could not start or stopped, in the order they failed.
    pub fn failures(&self) -> &[TargetFailure] {
        &self.failures
    }

    /// The targets whose start frame has not come yet.
    pub fn waiting(&self) -> impl Iterator<Item = &TargetSpec> {
        self.slots
            .iter()
            .filter(|s| matches!(s.state, State::Waiting))
            .map(|s| &s.spec)
    }

    /// Frames stepped so far (the index of the next frame).
    pub fn frame_index(&self) -> usize {
        self.frame
    }

    /// Time spent so far.
    pub fn timing(&self) -> MultiTiming {
        self.timing
    }

    /// A frame that could not be read: nothing is tracked on it (the live targets keep
    /// their state, as a single-target run holds its box), and the targets that were to
    /// start on it fail.
    pub fn skip_frame(&mut self) {
        let k = self.frame;
        for s in self.slots.iter_mut() {
            if matches!(s.state, State::Waiting) && s.spec.start == k {
                s.state = State::Done;
                self.failures.push(TargetFailure {
                    spec: s.spec,
                    frame: k,
                    error: Error::Input(format!("its start frame {} could not be read", k + 1)),
                });
            }
        }
        self.frame += 1;
    }

    /// Track every target into the next frame: targets starting on it are initialised
    /// (their track is the clipped start box, found, with the first frame's confidence), the
    /// others updated. Returns the tracks of this frame in id order. A target's own failure
    /// goes to [`failures`](Self::failures); the `Err` is a failure of the GPU or a frame of
    /// another size than the first.
    pub fn step(&mut self, frame: &Frame) -> Result<&[TargetTrack]> {
        let t0 = Instant::now();
        let size = (frame.width, frame.height);
        if *self.size.get_or_insert(size) != size {
            let (w, h) = self.size.expect("set");
            return Err(Error::Input(format!(
                "frame {} is {}x{}, but the first frame was {w}x{h}",
                self.frame + 1,
                frame.width,
                frame.height
            )));
        }
        let k = self.frame;
        let cfg = &self.cfg;
        let mut eval_wall = 0.0;
        match &mut self.backend {
            MultiBackend::Cpu { threads } => {
                par_each(&mut self.slots, *threads, |s| {
                    let t = Instant::now();
                    s.out = begin(s, cfg, k, frame, true);
                    s.cpu_secs = t.elapsed().as_secs_f64();
                });
            }
            MultiBackend::Gpu { ctx, .. } => {
                let cx = StepCx { cfg, k, frame };
                let r = self.driver.step(ctx, &mut self.slots, &cx)?;
                if r.dispatched {
                    self.timing.gpu_dispatches += 1;
                    self.timing.gpu_pixel_words += r.upload_words;
                }
                eval_wall = r.evaluate_secs;
            }
        }
        let (cpu, ev) = self.collect(k);
        let wall = t0.elapsed().as_secs_f64();
        self.timing.frames += 1;
        self.timing.step_secs += wall;
        self.timing.evaluate_secs += match self.backend {
            MultiBackend::Gpu { .. } => eval_wall,
            MultiBackend::Cpu { .. } if cpu > 0.0 => wall * ev / cpu,
            MultiBackend::Cpu { .. } => 0.0,
        };
        self.frame += 1;
        Ok(&self.tracks)
    }
}

impl MultiTracker {
    /// The end of step `k`: the tracks in id order, failures recorded and their trackers
    /// dropped. Returns the threads' seconds on the frame and, of them, the evaluators'.
    fn collect(&mut self, k: usize) -> (f64, f64) {
        self.tracks.clear();
        let (mut cpu, mut ev) = (0.0, 0.0);
        for s in self.slots.iter_mut() {
            cpu += s.cpu_secs;
            ev += s.eval_secs;
            s.cpu_secs = 0.0;
            s.eval_secs = 0.0;
            match s.out.take() {
                None => {}
                Some(Ok(track)) => {
                    if s.spec.start == k {
                        self.timing.target_inits += 1;
                    } else {
                        self.timing.target_updates += 1;
                    }
                    self.tracks.push(TargetTrack {
                        id: s.spec.id,
                        frame: k,
                        track,
                    });
                }
                Some(Err(error)) => {
                    s.state = State::Done;
                    self.failures.push(TargetFailure {
                        spec: s.spec,
                        frame: k,
                        error,
                    });
                }
            }
        }
        (cpu, ev)
    }
}

impl<'f> Lane<StepCx<'f>> for Slot {
    fn prepare(&mut self, cx: &StepCx<'f>) -> bool {
        let t = Instant::now();
        self.out = begin(self, cx.cfg, cx.k, cx.frame, false);
        self.cpu_secs = t.elapsed().as_secs_f64();
        self.out.is_none() && matches!(self.state, State::Live(_))
    }

    fn item<'a>(&'a self, cx: &'a StepCx<'f>) -> BatchItem<'a> {
        let State::Live(tr) = &self.state else {
            unreachable!("only a live slot is prepared")
        };
        BatchItem {
            frame: cx.frame,
            points: tr.points(),
            params: *tr.feature_params(),
            model: tr.model(),
        }
    }

    fn finish(&mut self, cx: &StepCx<'f>, ys: &[f32]) {
        let t = Instant::now();
        if let State::Live(tr) = &mut self.state {
            self.out = Some(tr.finish(cx.frame, ys));
        }
        self.cpu_secs += t.elapsed().as_secs_f64();
    }
}

/// A slot's work on frame `k` before any batch: start it on its start frame, else update it
/// (`whole`: prepare + evaluate + finish on its own evaluator) or only prepare it (the GPU
/// batch evaluates, then `finish`). `None`: nothing to report yet (prepared, or not live).
fn begin(
    s: &mut Slot,
    cfg: &TrackerConfig,
    k: usize,
    frame: &Frame,
    whole: bool,
) -> Option<Result<Track>> {
    match &mut s.state {
        State::Done => None,
        State::Waiting if s.spec.start != k => None,
        State::Waiting => {
            let mut c = cfg.clone();
            c.seed = derive_seed(cfg.seed, s.spec.id);
            let started =
                Tracker::with_evaluator(c, Box::new(CpuEvaluator::default())).and_then(|mut tr| {
                    tr.init(frame, s.spec.bbox)?;
                    Ok(tr)
                });
            Some(started.map(|tr| {
                let track = Track {
                    bbox: s.spec.bbox.clip_to(frame.width, frame.height),
                    found: true,
                    score: tr.first_score(),
                };
                s.state = State::Live(Box::new(tr));
                track
            }))
        }
        State::Live(tr) => {
            if whole {
                let before = tr.evaluate_secs();
                let r = tr.update(frame);
                s.eval_secs = tr.evaluate_secs() - before;
                Some(r)
            } else {
                tr.prepare(frame).err().map(Err)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_per_target_and_per_run_seed() {
        assert_ne!(derive_seed(0, 1), derive_seed(0, 2));
        assert_ne!(derive_seed(0, 1), derive_seed(1, 1));
        assert_eq!(derive_seed(5, 9), derive_seed(5, 9));
    }
}
