//! The one lockstep GPU batch driver.
//!
//! Many trackers through one GPU in lockstep: every step, each tracker lays out its points
//! ([`Tracker::prepare`]), all of them go to the GPU in **one dispatch**
//! ([`GpuContext::evaluate_batch`]), and each tracker finishes its frame
//! ([`Tracker::finish`]). This is what makes offline processing of many videos (and of
//! many targets in one video) fast on a GPU: one submit and one readback per step instead
//! of one per tracker.
//!
//! [`Lockstep::step`] is that step over any [`Lane`]s; it serves the sequences of `eval`
//! ([`run_batch`], each lane its own sequence and frame) and the targets of a
//! [`MultiTracker`](crate::eval::multi::MultiTracker) (every lane on the same frame), and
//! through the latter the Python package. `init` (5000 samples, clustering) runs on the CPU
//! evaluator of each tracker.

use crate::TrackerConfig;
use crate::error::{Error, Result};
use crate::eval::queue::par_zip;
use crate::eval::runner::{FrameSource, RunResult, cancelled, start};
use crate::evaluator::cpu::CpuEvaluator;
use crate::evaluator::gpu::{BatchItem, GpuContext};
use crate::frame::Frame;
use crate::geometry::BBox;
use crate::tracker::Tracker;
use std::ops::Range;
use std::time::Instant;

/// One tracker of a lockstep batch. `C` is what every lane reads during a step (the frame
/// shared by the targets of one video; `()` when each lane holds its own). A lane handles
/// its own failures (it records them and sits the following steps out): the driver's `Err`
/// is the GPU's.
pub trait Lane<C: ?Sized + Sync>: Send {
    /// Phase 1 (on a pool thread): take this step's frame and lay out the points
    /// ([`Tracker::prepare`]), or do the whole step without the GPU. `true`: points wait
    /// for the batch, and [`item`](Self::item) and [`finish`](Self::finish) follow.
    fn prepare(&mut self, cx: &C) -> bool;
    /// What a prepared lane sends to the GPU: its frame, points, parameters and model.
    fn item<'a>(&'a self, cx: &'a C) -> BatchItem<'a>;
    /// Phase 3 (on a pool thread): finish the step with this lane's LLNF outputs.
    fn finish(&mut self, cx: &C, ys: &[f32]);
}

/// What one [`Lockstep::step`] did.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepReport {
    /// Lanes whose points went in the dispatch.
    pub lanes: usize,
    /// Whether a dispatch ran (no lane prepared: none).
    pub dispatched: bool,
    /// Wall-clock seconds of the batch (packing, dispatch, readback).
    pub evaluate_secs: f64,
    /// 32-bit words uploaded to the GPU's pixel buffer ([`GpuContext::last_upload_words`]).
    pub upload_words: usize,
}

/// The driver: the outputs buffer and the lanes' ranges in it, reused every step.
#[derive(Debug, Default)]
pub struct Lockstep {
    threads: usize,
    ys: Vec<f32>,
    ranges: Vec<Option<Range<usize>>>,
}

impl Lockstep {
    /// A driver that runs the lanes' CPU phases on `threads` threads (1: the caller's).
    pub fn new(threads: usize) -> Lockstep {
        Lockstep {
            threads: threads.max(1),
            ..Default::default()
        }
    }

    /// One step: prepare every lane, evaluate the prepared ones in one dispatch (in lane
    /// order), finish them with their outputs. `Err`: the GPU failed (the lanes are then
    /// left prepared but unfinished).
    pub fn step<C: ?Sized + Sync, L: Lane<C>>(
        &mut self,
        ctx: &mut GpuContext,
        lanes: &mut [L],
        cx: &C,
    ) -> Result<StepReport> {
        self.ranges.clear();
        self.ranges.resize(lanes.len(), None);
        par_zip(lanes, &mut self.ranges, self.threads, |l, r| {
            // a placeholder: the real range is known once every lane is prepared
            *r = l.prepare(cx).then_some(0..0);
        });
        let t = Instant::now();
        let mut report = StepReport::default();
        let mut items = Vec::new();
        let mut off = 0;
        for (l, r) in lanes.iter().zip(self.ranges.iter_mut()) {
            if let Some(r) = r.as_mut() {
                let item = l.item(cx);
                *r = off..off + item.points.len();
                off = r.end;
                items.push(item);
            }
        }
        report.lanes = items.len();
        if !items.is_empty() {
            ctx.evaluate_batch(&items, &mut self.ys)?;
            report.dispatched = true;
            report.upload_words = ctx.last_upload_words();
        }
        drop(items);
        report.evaluate_secs = t.elapsed().as_secs_f64();
        let ys = &self.ys;
        par_zip(lanes, &mut self.ranges, self.threads, |l, r| {
            if let Some(r) = r.take() {
                l.finish(cx, &ys[r]);
            }
        });
        Ok(report)
    }
}

/// One sequence of a batch.
pub struct BatchJob<'a> {
    pub cfg: TrackerConfig,
    pub init: BBox,
    pub source: FrameSource<'a>,
}

/// A started sequence of [`run_batch`]: its tracker, its frames, what it produced so far.
struct SeqLane<'a> {
    tracker: Tracker,
    source: FrameSource<'a>,
    res: RunResult,
    size: (u32, u32),
    frame: Option<Frame>,
    done: bool,
    /// In this step's batch (its share of the batch time is added after the step).
    in_batch: bool,
    failed: Option<Error>,
}

impl Lane<()> for SeqLane<'_> {
    fn prepare(&mut self, _: &()) -> bool {
        self.in_batch = false;
        if self.done {
            return false;
        }
        let Some(d) = self.source.next_frame() else {
            self.done = true;
            return false;
        };
        self.res.decode_secs += d.decode_secs;
        match d.into_frame(self.size) {
            Ok(f) => match self.tracker.prepare(&f) {
                Ok(_) => {
                    self.frame = Some(f);
                    self.in_batch = true;
                }
                Err(e) => self.fail(e),
            },
            Err(e) => self.res.hold_bad_frame(&e),
        }
        self.in_batch
    }

    fn item<'a>(&'a self, _: &'a ()) -> BatchItem<'a> {
        BatchItem {
            frame: self.frame.as_ref().expect("prepared"),
            points: self.tracker.points(),
            params: *self.tracker.feature_params(),
            model: self.tracker.model(),
        }
    }

    fn finish(&mut self, _: &(), ys: &[f32]) {
        let t = Instant::now();
        let frame = self.frame.take().expect("prepared");
        match self.tracker.finish(&frame, ys) {
            Ok(tr) => self.res.tracks.push(tr),
            Err(e) => self.fail(e),
        }
        self.res.update_secs += t.elapsed().as_secs_f64();
    }
}

impl SeqLane<'_> {
    fn fail(&mut self, e: Error) {
        self.failed = Some(e);
        self.done = true;
        self.in_batch = false;
    }
}

/// Track every job to its end through `ctx`. The outer `Result` is a GPU failure; each
/// job's own failure (e.g. an unreadable first frame) is its inner `Err`.
pub fn run_batch<'a>(
    jobs: Vec<BatchJob<'a>>,
    ctx: &mut GpuContext,
    mut progress: impl FnMut(usize),
) -> Result<Vec<Result<RunResult>>> {
    let wall = Instant::now();
    let adapter = ctx.adapter_name();
    // each job's lane, or its error at the start
    let mut lanes: Vec<SeqLane<'a>> = Vec::with_capacity(jobs.len());
    let mut slots: Vec<Result<usize>> = Vec::with_capacity(jobs.len());
    for job in jobs {
        match start_lane(job, &adapter) {
            Ok(l) => {
                slots.push(Ok(lanes.len()));
                lanes.push(l);
            }
            Err(e) => slots.push(Err(e)),
        }
    }
    let mut driver = Lockstep::new(1);
    let mut steps = 0usize;
    loop {
        if cancelled() {
            return Err(Error::Interrupted);
        }
        let r = driver.step(ctx, &mut lanes, &())?;
        if r.lanes == 0 {
            if lanes.iter().all(|l| l.done) {
                break;
            }
            // every live sequence held a bad frame this step
            continue;
        }
        let share = r.evaluate_secs / r.lanes as f64;
        for l in lanes.iter_mut().filter(|l| l.in_batch) {
            l.res.update_secs += share;
        }
        steps += 1;
        progress(steps);
    }
    let wall = wall.elapsed().as_secs_f64();
    let mut lanes: Vec<Option<SeqLane>> = lanes.into_iter().map(Some).collect();
    Ok(slots
        .into_iter()
        .map(|s| {
            let mut l = lanes[s?].take().expect("one job per lane");
            match l.failed {
                Some(e) => Err(e),
                None => {
                    l.res.wall_secs = wall;
                    Ok(l.res)
                }
            }
        })
        .collect())
}

/// A job's lane: its tracker made and `init` on its first frame.
fn start_lane<'a>(mut job: BatchJob<'a>, adapter: &str) -> Result<SeqLane<'a>> {
    let mut tracker = Tracker::with_evaluator(job.cfg.clone(), Box::new(CpuEvaluator::default()))?;
    let mut res = RunResult {
        backend: "gpu".into(),
        adapter: Some(adapter.to_string()),
        ..Default::default()
    };
    let size = start(&mut tracker, &mut job.source, job.init, &mut res)?;
    Ok(SeqLane {
        tracker,
        source: job.source,
        res,
        size,
        frame: None,
        done: false,
        in_batch: false,
        failed: None,
    })
}

/// [`run_batch`] over `n` jobs in batches of at most `batch_size`, each job made by `job(k)`
/// when its batch starts (a disk source decodes only then; a job that cannot be made is
/// that job's error), `done(k, result)` for each job of a batch as the batch completes.
/// The outer `Result` is a GPU failure, or [`Error::Interrupted`] after
/// [`cancel`](crate::eval::runner::cancel) (the batches completed before it have had their
/// `done`); the results come in job order.
pub fn run_batches<'a>(
    n: usize,
    batch_size: usize,
    ctx: &mut GpuContext,
    job: impl Fn(usize) -> Result<BatchJob<'a>>,
    mut done: impl FnMut(usize, &Result<RunResult>),
) -> Result<Vec<Result<RunResult>>> {
    let mut all: Vec<Result<RunResult>> = Vec::with_capacity(n);
    let ks: Vec<usize> = (0..n).collect();
    for chunk in ks.chunks(batch_size.max(1)) {
        if cancelled() {
            return Err(Error::Interrupted);
        }
        log::debug!(
            "GPU batch of {} sequence(s), from job {}",
            chunk.len(),
            chunk[0] + 1
        );
        // a job that cannot be made is its own error; the others run in the batch
        let made: Vec<Result<BatchJob>> = chunk.iter().map(|&k| job(k)).collect();
        let mut batch = Vec::new();
        let mut slots = Vec::with_capacity(made.len());
        for m in made {
            match m {
                Ok(j) => {
                    batch.push(j);
                    slots.push(None);
                }
                Err(e) => slots.push(Some(Err(e))),
            }
        }
        let mut ran = run_batch(batch, ctx, |_| {})?.into_iter();
        for s in slots {
            let r = s.unwrap_or_else(|| ran.next().expect("one result per job run"));
            done(all.len(), &r);
            all.push(r);
        }
    }
    Ok(all)
}
