//! `llnf-track eval`: many sequences (and variants × seeds × OTB protocols' runs) tracked in
//! parallel on the CPU or in lockstep GPU batches, scored, and written as tables, JSON,
//! result folders, a report and renders; `--shard` / `--merge` for corpora spread over many
//! machines. Here: the flags checked into a plan, the job list (variant, data, run of a
//! protocol) and the order of the stages — `inputs` (the sequences), `protocol` (OPE, TRE
//! and SRE's runs of a sequence), `run` (tracking, `--resume`, `--merge`), `resume` (the
//! results files, SIGINT), `pool` (frames pooled over runs), `summary` (tables, JSON rows,
//! renders, report).

use super::create;
use crate::cli::{EvalArgs, Protocol, apply_sets, no_seed_set};
use anyhow::{Context, Result};
use llnf_track::config::TrackerConfig;
use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::runner::RunResult;
use serde_json::json;
use std::path::{Path, PathBuf};

mod inputs;
mod pool;
mod protocol;
mod report;
mod resume;
mod run;
mod summary;

use inputs::{Data, Loaded, parse_shard, shard_of};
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
fn run_stem(
    a: &EvalArgs,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    job: Job,
) -> String {
    let name = data[job.d].1.name();
    let base = if a.seed.len() > 1 || variants.len() > 1 {
        format!(
            "{}.{}.seed{}",
            name,
            variants[job.v].name.replace('/', "-"),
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

struct Variant {
    name: String,
    cfg: TrackerConfig,
}

/// The flags of `eval`, every one checked before a sequence is read or tracked.
struct Plan {
    variants: Vec<Variant>,
    shard: Option<(u64, u64)>,
    /// `--compare NAME=DIR`, for the report.
    compare: Vec<(String, PathBuf)>,
    /// `--protocol`, each once, in the order OPE, TRE, SRE.
    protocols: Vec<Protocol>,
}

fn plan(a: &EvalArgs) -> Result<Plan> {
    if a.inputs.is_empty() && !a.synth {
        crate::usage!(
            "give OTB sequence folders (or folders of them), or --synth for the built-in synthetic set"
        );
    }
    let mut variants = Vec::new();
    for &p in &a.preset {
        let base = TrackerConfig::preset(p);
        let clus = if a.clusterer.is_empty() {
            vec![base.clustering.clusterer]
        } else {
            a.clusterer.clone()
        };
        let hues = if a.hue.is_empty() {
            vec![base.features.hue]
        } else {
            a.hue.clone()
        };
        for &c in &clus {
            for &h in &hues {
                let mut cfg = base.clone();
                cfg.clustering.clusterer = c;
                cfg.features.hue = h;
                no_seed_set(&a.set)?;
                apply_sets(&mut cfg, &a.set)?;
                cfg.validate()?;
                // the overrides are part of the variant's name (and of its results' file names)
                let mut name = format!("{p}/{c}/{h:?}").to_lowercase();
                if !a.set.is_empty() {
                    name += &format!("+{}", a.set.join("+"));
                }
                variants.push(Variant { name, cfg });
            }
        }
    }
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    let mut compare = Vec::new();
    for c in &a.compare {
        let Some((name, dir)) = c
            .split_once('=')
            .filter(|(n, d)| !n.is_empty() && !d.is_empty())
        else {
            crate::usage!(
                "--compare {c:?}: expected NAME=DIR (a folder of <sequence>.txt results)"
            );
        };
        if !Path::new(dir).is_dir() {
            crate::usage!("--compare {c:?}: {dir} is not a folder");
        }
        compare.push((name.to_string(), PathBuf::from(dir)));
    }
    if a.resume && a.results.is_none() {
        crate::usage!("--resume continues from the files of --results DIR: give --results DIR too");
    }
    if a.resume && !a.merge.is_empty() {
        crate::usage!("--resume is for runs that track; --merge only scores folders");
    }
    if !compare.is_empty() && a.report.is_none() {
        crate::usage!("--compare puts other trackers into the report: give --report DIR too");
    }
    let mut protocols = a.protocol.clone();
    protocols.sort();
    protocols.dedup();
    if !compare.is_empty() && !protocols.contains(&Protocol::Ope) {
        crate::usage!(
            "--compare folders hold other trackers' one-pass (OPE) results: add ope to --protocol"
        );
    }
    Ok(Plan {
        variants,
        shard,
        compare,
        protocols,
    })
}

/// A sequence of a loaded eval with the seed it runs with.
type Seeded = (u64, std::sync::Arc<Data>);

/// `--shard K/N`: keeps this shard's sequences. `Some(exit code)` when the shard holds none
/// (a valid assignment of a job array: nothing to do, said as such, not a table of means
/// over nothing).
fn keep_shard(
    a: &EvalArgs,
    (k, n): (u64, u64),
    data: &mut Vec<Seeded>,
    errors: &[String],
    json_file: Option<&mut std::fs::File>,
) -> Result<Option<i32>> {
    data.retain(|(_, d)| shard_of(d.name(), n) == k - 1);
    if !data.is_empty() {
        if !a.quiet {
            eprintln!(
                "llnf-track: shard {k}/{n}: {} sequence run(s) of this shard",
                data.len()
            );
        }
        return Ok(None);
    }
    println!("shard {k}/{n} holds no sequence of these inputs: nothing to track");
    if let Some(f) = json_file {
        let v = json!({"sequences": [], "mean": null, "variants": [], "protocols": {},
                       "failure_detection": [], "errors": errors,
                       "set": a.set, "shard": format!("{k}/{n}"), "shard_empty": true});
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
    let Plan {
        variants,
        shard,
        compare,
        protocols,
    } = plan(&a)?;
    let t_start = std::time::Instant::now();
    let Loaded {
        mut data,
        mut errors,
        warnings,
    } = inputs::load(&a)?;
    if let Some(d) = &a.results {
        std::fs::create_dir_all(d)
            .with_context(|| format!("{}: cannot create --results folder", d.display()))?;
    }
    let mut json_file = a.json.as_deref().map(create).transpose()?;
    if let Some(shard) = shard
        && let Some(code) = keep_shard(&a, shard, &mut data, &errors, json_file.as_mut())?
    {
        return Ok(code);
    }
    let jobs = job_list(&protocols, &variants, &data);
    let threads = super::threads(a.jobs);
    let outcomes = match run::run_all(&a, &variants, &data, &jobs, threads, &mut errors)? {
        run::Ran::Done(o) => o,
        run::Ran::Interrupted(code) => {
            // no half JSON is left behind
            drop(json_file);
            if let Some(p) = &a.json {
                let _ = std::fs::remove_file(p);
            }
            return Ok(code);
        }
    };
    let results = score_all(outcomes, &data);
    let tables = summary::tables(&a, &protocols, &variants, &data, &results, &mut errors)?;
    if let Some(dir) = &a.report {
        report::report(&a, dir, &variants, &data, &results, &compare, &mut errors)?;
    }
    let secs = t_start.elapsed().as_secs_f64();
    println!(
        "\neval took {secs:.1} s ({} runs, {threads} threads)",
        jobs.len()
    );
    if let Some(f) = json_file.as_mut() {
        let first = tables
            .variants
            .first()
            .map(|v| v["mean"].clone())
            .unwrap_or(json!({}));
        let v = json!({"sequences": tables.runs, "mean": first, "variants": tables.variants,
                       "protocols": tables.protocols, "failure_detection": tables.failure_detection,
                       "errors": errors, "warnings": warnings, "seconds": secs, "set": a.set});
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --json")?;
    }
    Ok(report_errors(&errors))
}
