//! Many sequences through one GPU in lockstep: every frame step, each tracker lays out its
//! points ([`Tracker::prepare`]), all of them go to the GPU in **one dispatch**
//! ([`GpuContext::evaluate_batch`]), and each tracker finishes its frame
//! ([`Tracker::finish`]). This is what makes offline processing of many videos fast on a
//! GPU: one submit and one readback per step instead of one per sequence.
//!
//! `init` (5000 samples, clustering) runs on the CPU evaluator of each tracker.

use crate::TrackerConfig;
use crate::error::{Error, Result};
use crate::eval::runner::{FrameSource, RunResult, cancelled, start};
use crate::evaluator::cpu::CpuEvaluator;
use crate::evaluator::gpu::{BatchItem, GpuContext};
use crate::frame::Frame;
use crate::geometry::BBox;
use crate::tracker::Tracker;
use std::time::Instant;

/// One sequence of a batch.
pub struct BatchJob<'a> {
    pub cfg: TrackerConfig,
    pub init: BBox,
    pub source: FrameSource<'a>,
}

struct Live<'a> {
    tracker: Tracker,
    source: FrameSource<'a>,
    res: RunResult,
    size: (u32, u32),
    frame: Option<Frame>,
    done: bool,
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
    let mut live: Vec<Option<Live<'a>>> = Vec::with_capacity(jobs.len());
    let mut out: Vec<Option<Result<RunResult>>> = Vec::with_capacity(jobs.len());
    for mut job in jobs {
        let started = (|| -> Result<Live<'a>> {
            let mut tracker =
                Tracker::with_evaluator(job.cfg.clone(), Box::new(CpuEvaluator::default()))?;
            let mut res = RunResult {
                backend: "gpu".into(),
                adapter: Some(adapter.clone()),
                ..Default::default()
            };
            let size = start(&mut tracker, &mut job.source, job.init, &mut res)?;
            Ok(Live {
                tracker,
                source: job.source,
                res,
                size,
                frame: None,
                done: false,
            })
        })();
        match started {
            Ok(l) => {
                live.push(Some(l));
                out.push(None);
            }
            Err(e) => {
                live.push(None);
                out.push(Some(Err(e)));
            }
        }
    }
    let mut ys = Vec::new();
    let mut active: Vec<usize> = Vec::with_capacity(live.len());
    let mut steps = 0usize;
    loop {
        if cancelled() {
            return Err(Error::Interrupted);
        }
        // decode and prepare every live tracker
        active.clear();
        for (i, l) in live.iter_mut().enumerate() {
            let Some(l) = l.as_mut().filter(|l| !l.done) else {
                continue;
            };
            let Some(d) = l.source.next_frame() else {
                l.done = true;
                continue;
            };
            l.res.decode_secs += d.decode_secs;
            match d.into_parts(l.size) {
                Ok((f, stats)) => {
                    if let Some(s) = stats {
                        l.tracker.hint_colour_stats(s);
                    }
                    l.tracker.prepare(&f)?;
                    l.frame = Some(f);
                    active.push(i);
                }
                Err(e) => l.res.hold_bad_frame(&e),
            }
        }
        if active.is_empty() {
            if live.iter().all(|l| l.as_ref().is_none_or(|l| l.done)) {
                break;
            }
            continue;
        }
        let t = Instant::now();
        let items: Vec<BatchItem> = active
            .iter()
            .map(|&i| {
                let l = live[i].as_ref().expect("active");
                BatchItem {
                    frame: l.frame.as_ref().expect("prepared"),
                    points: l.tracker.points(),
                    params: *l.tracker.feature_params(),
                    model: l.tracker.model(),
                }
            })
            .collect();
        ctx.evaluate_batch(&items, &mut ys)?;
        drop(items);
        let mut off = 0;
        let share = t.elapsed().as_secs_f64() / active.len() as f64;
        for &i in &active {
            let l = live[i].as_mut().expect("active");
            let n = l.tracker.points().len();
            let t1 = Instant::now();
            let frame = l.frame.as_ref().expect("prepared");
            let tr = l.tracker.finish(frame, &ys[off..off + n])?;
            off += n;
            l.res.update_secs += share + t1.elapsed().as_secs_f64();
            l.res.tracks.push(tr);
            l.frame = None;
        }
        steps += 1;
        progress(steps);
    }
    let wall = wall.elapsed().as_secs_f64();
    Ok(live
        .into_iter()
        .zip(out)
        .map(|(l, o)| match (l, o) {
            (_, Some(e)) => e,
            (Some(mut l), None) => {
                l.res.wall_secs = wall;
                Ok(l.res)
            }
            (None, None) => Err(Error::Internal(
                "internal: job neither started nor failed".into(),
            )),
        })
        .collect())
}

/// [`run_batch`] over `n` jobs in batches of at most `batch_size`, each job made by `job(k)`
/// when its batch starts (a disk source decodes only then; a job that cannot be made is
/// that job's error), `done(k, result)` for each job of a batch as the batch completes.
/// The outer `Result` is a GPU failure, or [`Error::Interrupted`] after [`cancel`](crate::eval::runner::cancel)
/// (the batches completed before it have had their `done`); the results come in job order.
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
