//! `llnf-track eval`: many sequences (and variants × seeds × OTB protocols' runs) tracked in
//! parallel on the CPU or in lockstep GPU batches, scored, and written as tables, JSON,
//! result folders, a report and renders; `--shard` / `--merge` for corpora spread over many
//! machines. Here: the job list (variant, data, run of a
//! protocol) and the order of the stages — `plan` (the flags checked into one value that
//! every stage takes), `inputs` (the sequences), `protocol` (OPE, TRE
//! and SRE's runs of a sequence), `run` (tracking, `--resume`, `--merge`), `resume` (the
//! results files, SIGINT), `pool` (frames pooled over runs), `summary` (tables, JSON rows,
//! renders, report).

use super::create;
use crate::cli::{EvalArgs, Protocol};
use anyhow::{Context, Result};
use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::runner::RunResult;
use serde_json::json;

mod inputs;
mod plan;
mod pool;
mod protocol;
mod report;
mod resume;
mod run;
mod summary;

use inputs::{Data, Loaded, shard_of};
use plan::{EvalPlan, Variant};
use protocol::RunSpec;

/// One run of an eval: variant `v`, data `d` (a seed and a sequence) and which run of which
/// protocol (its start frame and first box).
#[derive(Debug, Clone, Copy)]
struct Job {
    v: usize,
    d: usize,
    run: RunSpec,
}

/// The results' file name of a job: `<sequence>`, or `<sequence>.<variant>.seed<N>` when
/// there are several variants or seeds (also the name of its contact sheet), then the run
/// of its protocol for TRE and SRE: `.tre07`, `.sre03`.
fn run_stem(plan: &EvalPlan, data: &[(u64, std::sync::Arc<Data>)], job: Job) -> String {
    let name = data[job.d].1.name();
    let base = if plan.seeds.len() > 1 || plan.variants.len() > 1 {
        format!(
            "{}.{}.seed{}",
            name,
            plan.variants[job.v].name.replace('/', "-"),
            data[job.d].0
        )
    } else {
        name.to_string()
    };
    base + &job.run.suffix()
}

/// The ground truth of the frames a run tracked (from its start frame on).
fn run_groundtruth<'a>(data: &'a Data, run: &RunSpec) -> &'a [Option<llnf_track::BBox>] {
    data.groundtruth().get(run.start..).unwrap_or(&[])
}

/// How many frames a sequence has for its protocols' start frames: its images, the
/// frames in memory, or the annotation's lines of a video (not decoded before its runs).
fn frame_count(data: &Data) -> usize {
    match data {
        Data::Disk(s) => s.frames.len(),
        Data::Video(s) => s.groundtruth.len(),
        Data::Memory(_, f, _) => f.len(),
    }
}

/// A job and its outcome.
type JobResult = (Job, std::result::Result<(RunResult, Scores), String>);

/// A sequence of a loaded eval with the seed it runs with.
type Seeded = (u64, std::sync::Arc<Data>);

/// `--shard K/N`: keeps this shard's sequences. `Some(exit code)` when the shard holds none
/// (a valid assignment of a job array: nothing to do, said as such, not a table of means
/// over nothing).
fn keep_shard(
    plan: &EvalPlan,
    (k, n): (u64, u64),
    data: &mut Vec<Seeded>,
    errors: &[String],
    json_file: Option<&mut std::fs::File>,
) -> Result<Option<i32>> {
    data.retain(|(_, d)| shard_of(d.name(), n) == k - 1);
    if !data.is_empty() {
        if !plan.quiet {
            eprintln!(
                "llnf-track: shard {k}/{n}: {} sequence run(s) of this shard",
                data.len()
            );
        }
        return Ok(None);
    }
    outln!("shard {k}/{n} holds no sequence of these inputs: nothing to track");
    if let Some(f) = json_file {
        let v = json!({"sequences": [], "mean": null, "variants": [], "protocols": {},
                       "failure_detection": [], "errors": errors,
                       "set": plan.set, "shard": format!("{k}/{n}"), "shard_empty": true});
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --json")?;
    }
    Ok(Some(report_errors(errors)))
}

/// Prints the per-job errors; the exit code they make (1 if any).
fn report_errors(errors: &[String]) -> i32 {
    for e in errors {
        eprintln!("llnf-track: error: {e}");
    }
    if errors.is_empty() { 0 } else { 1 }
}

/// Every (variant, data) pair runs each run of the protocols over its sequence.
fn job_list(protocols: &[Protocol], variants: &[Variant], data: &[Seeded]) -> Vec<Job> {
    let specs: Vec<Vec<RunSpec>> = data
        .iter()
        .map(|(_, d)| protocol::runs(protocols, d.groundtruth(), frame_count(d)))
        .collect();
    (0..variants.len())
        .flat_map(|v| {
            let specs = &specs;
            (0..data.len()).flat_map(move |d| specs[d].iter().map(move |&run| Job { v, d, run }))
        })
        .collect()
}

/// Each run scored against the ground truth of the frames it tracked, in the tables' order.
fn score_all(
    outcomes: Vec<(Job, std::result::Result<RunResult, String>)>,
    data: &[Seeded],
) -> Vec<JobResult> {
    let mut results: Vec<JobResult> = outcomes
        .into_iter()
        .map(|(job, r)| {
            let gt = run_groundtruth(&data[job.d].1, &job.run);
            let r = r.map(|res| {
                let s = score(gt, &res.reported(), &res.boxes());
                (res, s)
            });
            (job, r)
        })
        .collect();
    results.sort_by_key(|(j, _)| (j.v, j.d, j.run.protocol, j.run.index));
    results
}

pub fn eval(a: EvalArgs) -> Result<i32> {
    let plan = EvalPlan::new(a)?;
    let t_start = std::time::Instant::now();
    let Loaded {
        mut data,
        mut errors,
        warnings,
    } = inputs::load(&plan)?;
    let out = &plan.outputs;
    if let Some(d) = &out.results {
        std::fs::create_dir_all(d)
            .with_context(|| format!("{}: cannot create --results folder", d.display()))?;
    }
    let mut json_file = out.json.as_deref().map(create).transpose()?;
    if let Some(shard) = plan.sources.shard
        && let Some(code) = keep_shard(&plan, shard, &mut data, &errors, json_file.as_mut())?
    {
        return Ok(code);
    }
    let jobs = job_list(&plan.protocols, &plan.variants, &data);
    let outcomes = match run::run_all(&plan, &data, &jobs, &mut errors)? {
        run::Ran::Done(o) => o,
        run::Ran::Interrupted(code) => {
            // no half JSON is left behind
            drop(json_file);
            if let Some(p) = &out.json {
                let _ = std::fs::remove_file(p);
            }
            return Ok(code);
        }
    };
    let results = score_all(outcomes, &data);
    let tables = summary::tables(&plan, &data, &results, &mut errors)?;
    if let Some(dir) = &out.report {
        report::report(&plan, dir, &data, &results, &mut errors)?;
    }
    let secs = t_start.elapsed().as_secs_f64();
    outln!(
        "\neval took {secs:.1} s ({} runs, {} threads)",
        jobs.len(),
        plan.threads
    );
    if let Some(f) = json_file.as_mut() {
        let first = tables
            .variants
            .first()
            .map(|v| v["mean"].clone())
            .unwrap_or(json!({}));
        let v = json!({"sequences": tables.runs, "mean": first, "variants": tables.variants,
                       "protocols": tables.protocols, "failure_detection": tables.failure_detection,
                       "errors": errors, "warnings": warnings, "seconds": secs, "set": plan.set});
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --json")?;
    }
    Ok(report_errors(&errors))
}
