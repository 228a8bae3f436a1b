//! `eval`'s runs: the jobs not already complete in `--results` (`--resume`) tracked on the
//! CPU threads or in lockstep GPU batches, each one's files written as it ends; or, with
//! `--merge`, every job read from earlier result folders (`<stem>.txt`, as `--results`
//! names them). A TRE run's frames start at its start frame (a video's first frames are
//! decoded and dropped).

use super::inputs::{Data, read_results};
use super::plan::{EvalPlan, Mode};
use super::resume::{self, Record};
use super::{Job, run_stem};
use crate::commands::progress_bar;
use anyhow::Result;
use llnf_track::eval::batch::{BatchJob, run_batches};
use llnf_track::eval::runner::{self, FrameSource, RunOptions, RunResult, run_parallel};
use llnf_track::evaluator::Backend;
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};

/// How the runs ended.
pub(super) enum Ran {
    /// The outcome of every job.
    Done(Vec<(Job, std::result::Result<RunResult, String>)>),
    /// Stopped by SIGINT: the exit code, the way to resume said.
    Interrupted(i32),
}

/// Every job's outcome: read back from `--results` (`--resume`), tracked (writing its
/// files there as it ends), or from `--merge` folders. Files that could not be written go
/// to `errors`.
pub(super) fn run_all(
    plan: &EvalPlan,
    data: &[(u64, std::sync::Arc<Data>)],
    jobs: &[Job],
    errors: &mut Vec<String>,
) -> Result<Ran> {
    let stem = |j: Job| run_stem(plan, data, j);
    let variants = &plan.variants;
    let record = |j: Job| Record::of(data[j.d].1.name(), &variants[j.v].name, data[j.d].0, &j.run);
    let (backend, batch, resume) = match &plan.mode {
        Mode::Merge(dirs) => {
            return Ok(Ran::Done(
                jobs.iter()
                    .map(|&j| (j, read_results(dirs, &stem(j), &record(j))))
                    .collect(),
            ));
        }
        &Mode::Track {
            backend,
            batch,
            resume,
        } => (backend, batch, resume),
    };
    let results = plan.outputs.results.as_deref();
    {
        // --resume: the runs whose record is in --results are not tracked again
        let kept = match results.filter(|_| resume) {
            Some(dir) => complete(dir, jobs, &stem, &record, plan.quiet)?,
            None => vec![None; jobs.len()],
        };
        let todo: Vec<usize> = (0..jobs.len()).filter(|&k| kept[k].is_none()).collect();
        let pb = progress_bar("eval", jobs.len(), "runs", plan.quiet);
        pb.set_position((jobs.len() - todo.len()) as u64);
        let write_errors = std::sync::Mutex::new(Vec::new());
        let done = |k: usize, r: &llnf_track::Result<RunResult>| {
            pb.inc(1);
            if let (Some(dir), Ok(res)) = (results, r) {
                if let Err(e) = resume::write(dir, &stem(jobs[k]), &record(jobs[k]), res) {
                    write_errors
                        .lock()
                        .expect("no panics")
                        .push(format!("{e:#}"));
                }
            }
        };
        let sigint = resume::on_sigint(results);
        let how = How {
            backend,
            batch,
            threads: plan.threads,
            quiet: plan.quiet,
        };
        let ran = execute(&how, variants, data, jobs, &todo, &done);
        pb.finish_and_clear();
        errors.extend(write_errors.into_inner().expect("no panics"));
        let interrupted = runner::cancelled()
            || matches!(
                ran.as_ref().err().and_then(|e| e.downcast_ref()),
                Some(llnf_track::Error::Interrupted)
            );
        if interrupted {
            return Ok(Ran::Interrupted(resume::interrupted(results, sigint)));
        }
        let mut all: Vec<Done> = ran?;
        all.extend(
            kept.into_iter()
                .enumerate()
                .filter_map(|(k, r)| r.map(|r| (k, Ok(r)))),
        );
        Ok(Ran::Done(
            all.into_iter()
                .map(|(k, r)| {
                    let j = jobs[k];
                    let name = format!("{}{}", data[j.d].1.name(), j.run.suffix());
                    (j, r.map_err(|e| format!("{name}: {e}")))
                })
                .collect(),
        ))
    }
}

/// `--resume`: the result of each job whose record is complete in `dir` (said on stderr
/// unless `quiet`).
fn complete(
    dir: &std::path::Path,
    jobs: &[Job],
    stem: &dyn Fn(Job) -> String,
    record: &dyn Fn(Job) -> Record,
    quiet: bool,
) -> Result<Vec<Option<RunResult>>> {
    let mut kept = Vec::with_capacity(jobs.len());
    for &j in jobs {
        kept.push(resume::read(dir, &stem(j), &record(j))?);
    }
    if !quiet {
        eprintln!(
            "llnf-track: --resume: {} of {} runs complete in {}, {} to track",
            kept.iter().flatten().count(),
            jobs.len(),
            dir.display(),
            kept.iter().filter(|r| r.is_none()).count()
        );
    }
    Ok(kept)
}

/// A finished run: (job index, outcome).
type Done = (usize, llnf_track::Result<RunResult>);

/// How the runs are tracked: the plan's backend, GPU batch size (none: one by one), CPU
/// threads and quietness.
struct How {
    backend: Backend,
    batch: Option<usize>,
    threads: usize,
    quiet: bool,
}

/// The runs of `todo` (indices into `jobs`): tracked in GPU lockstep batches, or on
/// `how.threads` CPU threads; `done` is called as each completes (the results files). The
/// outer error is a GPU failure or an interruption of a GPU batch.
fn execute(
    how: &How,
    variants: &[super::Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    jobs: &[Job],
    todo: &[usize],
    done: &(dyn Fn(usize, &llnf_track::Result<RunResult>) + Sync),
) -> Result<Vec<Done>> {
    // the GPU batch path: all runs in lockstep, one dispatch per frame step
    let batch_size = how.batch.filter(|_| todo.len() >= 2);
    let gpu_ctx = match batch_size {
        None => None,
        Some(_) => match how.backend {
            Backend::Cpu => None,
            Backend::Gpu => Some(GpuContext::new(AdapterChoice::Any)?),
            Backend::Auto => GpuContext::new(AdapterChoice::HardwareOnly)
                .map_err(|e| llnf_track::evaluator::remember_no_hardware_gpu(e.to_string()))
                .ok(),
        },
    };
    // one job per (variant, sequence run, protocol run); made when its run starts, its
    // frames from the run's start frame on
    let job_of = |k: usize| {
        let j = jobs[todo[k]];
        let (seed, seq) = &data[j.d];
        let mut cfg = variants[j.v].cfg.clone();
        cfg.seed = *seed;
        (cfg, j.run.init, j.run.start, seq)
    };
    let runs = match gpu_ctx.zip(batch_size) {
        Some((mut ctx, batch_size)) => {
            if !how.quiet {
                eprintln!(
                    "llnf-track: eval: {} runs in GPU batches of up to {} on {}",
                    todo.len(),
                    batch_size,
                    ctx.adapter_name()
                );
            }
            let job = |k: usize| {
                let (cfg, init, start, seq) = job_of(k);
                let source = source_from(seq, start, |_| 2)?;
                Ok(BatchJob { cfg, init, source })
            };
            run_batches(todo.len(), batch_size, &mut ctx, job, |k, r| {
                done(todo[k], r)
            })?
        }
        None => {
            let opts = RunOptions {
                backend: how.backend,
                strict: false,
                quiet: true,
            };
            let job = |k: usize| {
                let (cfg, init, start, seq) = job_of(k);
                let source = source_from(seq, start, runner::ahead_of)?;
                Ok(runner::Job { cfg, init, source })
            };
            run_parallel(todo.len(), how.threads, opts, job, |k, r| done(todo[k], r))
        }
    };
    Ok(runs
        .into_iter()
        .enumerate()
        .map(|(k, r)| (todo[k], r))
        .collect())
}

/// A run's frames from frame `start` of `seq` on: a disk sequence's images from there
/// (decoded ahead, `depth(first image)` frames in flight), a video decoded from its start
/// with the first `start` frames read and dropped, or the frames in memory from there.
fn source_from<'a>(
    seq: &'a Data,
    start: usize,
    depth: impl Fn(Option<&std::path::Path>) -> usize,
) -> llnf_track::Result<FrameSource<'a>> {
    Ok(match seq {
        Data::Disk(s) => {
            let paths = s.frames.get(start..).unwrap_or(&[]).to_vec();
            let d = depth(paths.first().map(|p| p.as_path()));
            FrameSource::disk(paths, d)
        }
        Data::Video(s) => {
            let mut src = FrameSource::video(&s.dir)?;
            for i in 0..start {
                if src.next_frame().is_none() {
                    return Err(llnf_track::Error::Sequence {
                        path: s.dir.clone(),
                        reason: format!(
                            "the video ends after {i} frames, before the run's start frame {}",
                            start + 1
                        ),
                    });
                }
            }
            src
        }
        Data::Memory(_, f, _) => FrameSource::memory(f.get(start..).unwrap_or(&[])),
    })
}
