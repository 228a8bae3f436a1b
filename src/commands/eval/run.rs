//! `eval`'s runs: the jobs not already complete in `--results` (`--resume`) tracked on the
//! CPU threads or in lockstep GPU batches, each one's files written as it ends; or, with
//! `--merge`, every job read from earlier result folders.

use super::inputs::{Data, read_results};
use super::resume::{self, Record};
use super::{Variant, run_stem};
use crate::cli::EvalArgs;
use crate::commands::progress_bar;
use anyhow::Result;
use llnf_track::eval::batch::{BatchJob, run_batches};
use llnf_track::eval::runner::{self, FrameSource, Job, RunOptions, RunResult, run_parallel};
use llnf_track::evaluator::Backend;
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};

/// How the runs ended.
pub(super) enum Ran {
    /// (variant, data, outcome) of every job.
    Done(Vec<(usize, usize, std::result::Result<RunResult, String>)>),
    /// Stopped by SIGINT: the exit code, the way to resume said.
    Interrupted(i32),
}

/// Every job's outcome: read back from `--results` (`--resume`), tracked (writing its
/// files there as it ends), or from `--merge` folders. Files that could not be written go
/// to `errors`.
pub(super) fn run_all(
    a: &EvalArgs,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    jobs: &[(usize, usize)],
    threads: usize,
    errors: &mut Vec<String>,
) -> Result<Ran> {
    let stem = |j: (usize, usize)| run_stem(a, variants, data, j);
    let record = |(v, d): (usize, usize)| Record {
        sequence: data[d].1.name().to_string(),
        variant: variants[v].name.clone(),
        seed: data[d].0,
    };
    if !a.merge.is_empty() {
        return Ok(Ran::Done(
            jobs.iter()
                .map(|&j| (j.0, j.1, read_results(&a.merge, &stem(j), &record(j))))
                .collect(),
        ));
    }
    {
        // --resume: the runs whose record is in --results are not tracked again
        let mut kept: Vec<Option<RunResult>> = vec![None; jobs.len()];
        if a.resume {
            let dir = a.results.as_deref().expect("checked by plan");
            for (k, &j) in jobs.iter().enumerate() {
                kept[k] = resume::read(dir, &stem(j), &record(j))?;
            }
            if !a.quiet {
                eprintln!(
                    "llnf-track: --resume: {} of {} runs complete in {}, {} to track",
                    kept.iter().flatten().count(),
                    jobs.len(),
                    dir.display(),
                    kept.iter().filter(|r| r.is_none()).count()
                );
            }
        }
        let todo: Vec<usize> = (0..jobs.len()).filter(|&k| kept[k].is_none()).collect();
        let pb = progress_bar("eval", jobs.len(), "runs", a.quiet);
        pb.set_position((jobs.len() - todo.len()) as u64);
        let write_errors = std::sync::Mutex::new(Vec::new());
        let done = |k: usize, r: &llnf_track::Result<RunResult>| {
            pb.inc(1);
            if let (Some(dir), Ok(res)) = (&a.results, r) {
                if let Err(e) = resume::write(dir, &stem(jobs[k]), &record(jobs[k]), res) {
                    write_errors
                        .lock()
                        .expect("no panics")
                        .push(format!("{e:#}"));
                }
            }
        };
        let sigint = resume::on_sigint(a.results.as_deref());
        let ran = execute(a, variants, data, jobs, &todo, threads, &done);
        pb.finish_and_clear();
        errors.extend(write_errors.into_inner().expect("no panics"));
        let interrupted = runner::cancelled()
            || matches!(
                ran.as_ref().err().and_then(|e| e.downcast_ref()),
                Some(llnf_track::Error::Interrupted)
            );
        if interrupted {
            return Ok(Ran::Interrupted(resume::interrupted(a, sigint)));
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
                    let (v, d) = jobs[k];
                    (v, d, r.map_err(|e| format!("{}: {e}", data[d].1.name())))
                })
                .collect(),
        ))
    }
}

/// A finished run: (job index, outcome).
type Done = (usize, llnf_track::Result<RunResult>);

/// The runs of `todo` (indices into `jobs`): tracked in GPU lockstep batches, or on
/// `threads` CPU threads; `done` is called as each completes (the results files). The
/// outer error is a GPU failure or an interruption of a GPU batch.
fn execute(
    a: &EvalArgs,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    jobs: &[(usize, usize)],
    todo: &[usize],
    threads: usize,
    done: &(dyn Fn(usize, &llnf_track::Result<RunResult>) + Sync),
) -> Result<Vec<Done>> {
    // the GPU batch path: all runs in lockstep, one dispatch per frame step
    let gpu_ctx = if a.no_batch || todo.len() < 2 {
        None
    } else {
        match a.backend {
            Backend::Cpu => None,
            Backend::Gpu => Some(GpuContext::new(AdapterChoice::Any)?),
            Backend::Auto => GpuContext::new(AdapterChoice::HardwareOnly)
                .map_err(|e| llnf_track::evaluator::remember_no_hardware_gpu(e.to_string()))
                .ok(),
        }
    };
    // one job per (variant, sequence run); made when its run starts
    let job_of = |k: usize| {
        let (v, d) = jobs[todo[k]];
        let (seed, seq) = &data[d];
        let mut cfg = variants[v].cfg.clone();
        cfg.seed = *seed;
        let init = seq.groundtruth()[0].expect("checked");
        (cfg, init, seq)
    };
    let runs = match gpu_ctx {
        Some(mut ctx) => {
            if !a.quiet {
                eprintln!(
                    "llnf-track: eval: {} runs in GPU batches of up to {} on {}",
                    todo.len(),
                    a.batch_size,
                    ctx.adapter_name()
                );
            }
            let job = |k: usize| {
                let (cfg, init, seq) = job_of(k);
                let source = match seq.as_ref() {
                    Data::Disk(s) => FrameSource::disk(s.frames.clone(), 2),
                    Data::Video(s) => FrameSource::video(&s.dir)?,
                    Data::Memory(_, f, _) => FrameSource::memory(f),
                };
                Ok(BatchJob { cfg, init, source })
            };
            run_batches(todo.len(), a.batch_size, &mut ctx, job, |k, r| {
                done(todo[k], r)
            })?
        }
        None => {
            let opts = RunOptions {
                backend: a.backend,
                strict: false,
                quiet: true,
            };
            let job = |k: usize| {
                let (cfg, init, seq) = job_of(k);
                let source = match seq.as_ref() {
                    Data::Disk(s) => FrameSource::disk(
                        s.frames.clone(),
                        runner::ahead_of(s.frames.first().map(|p| p.as_path())),
                    ),
                    Data::Video(s) => FrameSource::video(&s.dir)?,
                    Data::Memory(_, f, _) => FrameSource::memory(f),
                };
                Ok(Job { cfg, init, source })
            };
            run_parallel(todo.len(), threads, opts, job, |k, r| done(todo[k], r))
        }
    };
    Ok(runs
        .into_iter()
        .enumerate()
        .map(|(k, r)| (todo[k], r))
        .collect())
}
