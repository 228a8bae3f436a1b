//! `llnf-track eval`: many sequences (and variants × seeds) tracked in parallel on the CPU or
//! in lockstep GPU batches, scored, and written as a table, JSON, result folders, a report
//! and renders; `--shard` / `--merge` for corpora spread over many machines.

use super::track::render_run;
use super::{create, mean_scores, progress_bar};
use crate::cli::{EvalArgs, apply_sets};
use anyhow::{Context, Result};
use llnf_track::config::TrackerConfig;
use llnf_track::eval::batch::{BatchJob, run_batches};
use llnf_track::eval::formats::{Sequence, open_sequence};
use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::report::{ReportRun, write_report};
use llnf_track::eval::runner::{self, FrameSource, Job, RunOptions, RunResult, run_parallel};
use llnf_track::eval::synth::{self, SCENARIOS};
use llnf_track::evaluator::Backend;
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use serde_json::json;
use std::path::{Path, PathBuf};

mod inputs;
mod resume;

use inputs::{Data, collect_sequences, parse_shard, read_results, shard_of};
use resume::Record;

/// (variant index, data index, outcome) of one run.
type JobResult = (
    usize,
    usize,
    std::result::Result<(RunResult, Scores), String>,
);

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
            vec![base.clusterer]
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
                cfg.clusterer = c;
                cfg.features.hue = h;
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
    Ok(Plan {
        variants,
        shard,
        compare,
    })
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

/// `--merge`: no tracking; every job's result read from the result folders of earlier
/// (sharded) runs.
fn merged(
    a: &EvalArgs,
    data: &[(u64, std::sync::Arc<Data>)],
    jobs: &[(usize, usize)],
) -> Vec<(usize, usize, std::result::Result<RunResult, String>)> {
    jobs.iter()
        .map(|&(v, d)| (v, d, read_results(&a.merge, data[d].1.name())))
        .collect()
}

/// The report (`--report DIR`): our runs, and the `--compare` trackers' result folders scored
/// on the same sequences (a missing file is an error of that tracker, the others still go in).
fn report(
    a: &EvalArgs,
    dir: &Path,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
    compare: &[(String, PathBuf)],
    errors: &mut Vec<String>,
) -> Result<()> {
    let mut runs = Vec::new();
    let single = variants.len() == 1;
    for (v, d, r) in results {
        if let Ok((res, sc)) = r {
            let seq = &data[*d].1;
            runs.push(ReportRun {
                tracker: if single {
                    "llnf-track".into()
                } else {
                    variants[*v].name.clone()
                },
                sequence: seq.name().to_string(),
                groundtruth: seq.groundtruth().to_vec(),
                boxes: res.boxes(),
                scores: *sc,
            });
        }
    }
    for (cname, cdir) in compare {
        let mut seen = std::collections::BTreeSet::new();
        for (_, seq) in data {
            if !seen.insert(seq.name().to_string()) {
                continue;
            }
            let f = cdir.join(format!("{}.txt", seq.name()));
            match llnf_track::eval::formats::read_otb_boxes(&f) {
                Ok(b) => {
                    let boxes: Vec<BBox> = b
                        .iter()
                        .map(|x| x.unwrap_or(BBox::new(0.0, 0.0, 0.0, 0.0)))
                        .collect();
                    let sc = score(seq.groundtruth(), &b, &boxes);
                    runs.push(ReportRun {
                        tracker: cname.to_string(),
                        sequence: seq.name().to_string(),
                        groundtruth: seq.groundtruth().to_vec(),
                        boxes,
                        scores: sc,
                    });
                }
                Err(e) => errors.push(format!("--compare {cname}: {e}")),
            }
        }
    }
    write_report(dir, &runs)?;
    if !a.quiet {
        eprintln!(
            "llnf-track: report written to {}",
            dir.join("report.md").display()
        );
    }
    Ok(())
}

pub fn eval(a: EvalArgs) -> Result<i32> {
    let Plan {
        variants,
        shard,
        compare,
    } = plan(&a)?;
    let t_start = std::time::Instant::now();
    // data: per seed (the synthetic set depends on the seed; disk sequences do not)
    let mut errors = Vec::new();
    let mut disk = Vec::new();
    let mut videos = Vec::new();
    let mut warnings: Vec<String> = Vec::new();
    for p in collect_sequences(&a.inputs)? {
        if llnf_track::eval::video::is_video(&p) {
            // a video file and its annotation <name>.txt beside it (OTB boxes, 1-based)
            let ann = p.with_extension("txt");
            match llnf_track::eval::formats::read_otb_boxes(&ann) {
                Ok(gt) if gt.first().copied().flatten().is_some() => videos.push(Sequence {
                    name: p
                        .file_stem()
                        .map(|s| s.to_string_lossy().into_owned())
                        .unwrap_or_default(),
                    dir: p.clone(),
                    frames: Vec::new(),
                    groundtruth: gt,
                }),
                Ok(_) => errors.push(format!(
                    "{}: no visible first ground-truth box",
                    ann.display()
                )),
                Err(e) => errors.push(e.to_string()),
            }
            continue;
        }
        match open_sequence(&p, a.format) {
            Ok(s) if s.groundtruth.first().copied().flatten().is_some() => {
                if let Some(w) = llnf_track::eval::formats::groundtruth_shortfall(&s) {
                    eprintln!("llnf-track: warning: {w}");
                    warnings.push(w);
                }
                disk.push(s)
            }
            Ok(s) => errors.push(format!(
                "{}: no visible first ground-truth box",
                s.dir.display()
            )),
            Err(e) => errors.push(e.to_string()),
        }
    }
    let mut data: Vec<(u64, std::sync::Arc<Data>)> = Vec::new();
    for &seed in &a.seed {
        for s in &disk {
            data.push((seed, std::sync::Arc::new(Data::Disk(s.clone()))));
        }
        for s in &videos {
            data.push((seed, std::sync::Arc::new(Data::Video(s.clone()))));
        }
        if a.synth {
            for name in SCENARIOS {
                let s = synth::generate(name, seed).expect("known");
                data.push((
                    seed,
                    std::sync::Arc::new(Data::Memory(
                        format!("synth-{name}"),
                        s.frames,
                        s.groundtruth,
                    )),
                ));
            }
        }
    }
    if let Some(d) = &a.results {
        std::fs::create_dir_all(d)
            .with_context(|| format!("{}: cannot create --results folder", d.display()))?;
    }
    let mut json_file = a.json.as_deref().map(create).transpose()?;
    if let Some((k, n)) = shard {
        data.retain(|(_, d)| shard_of(d.name(), n) == k - 1);
        if data.is_empty() {
            // a valid assignment of a job array: nothing to do, said as such (not a table of
            // means over nothing)
            println!("shard {k}/{n} holds no sequence of these inputs: nothing to track");
            if let Some(f) = json_file.as_mut() {
                let v = json!({"sequences": [], "mean": null, "variants": [], "errors": errors,
                               "set": a.set, "shard": format!("{k}/{n}"), "shard_empty": true});
                serde_json::to_writer_pretty(&mut *f, &v).context("writing --json")?;
            }
            for e in &errors {
                eprintln!("llnf-track: error: {e}");
            }
            return Ok(if errors.is_empty() { 0 } else { 1 });
        }
        if !a.quiet {
            eprintln!(
                "llnf-track: shard {k}/{n}: {} sequence run(s) of this shard",
                data.len()
            );
        }
    }
    let jobs: Vec<(usize, usize)> = (0..variants.len())
        .flat_map(|v| (0..data.len()).map(move |d| (v, d)))
        .collect();
    let threads = a
        .jobs
        .unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
        .max(1);
    // the results' file names: <sequence>[.<variant>.seed<N>]
    let stem = |(v, d): (usize, usize)| {
        let name = data[d].1.name();
        if a.seed.len() > 1 || variants.len() > 1 {
            format!(
                "{}.{}.seed{}",
                name,
                variants[v].name.replace('/', "-"),
                data[d].0
            )
        } else {
            name.to_string()
        }
    };
    let record = |(v, d): (usize, usize)| Record {
        sequence: data[d].1.name().to_string(),
        variant: variants[v].name.clone(),
        seed: data[d].0,
    };
    let outcomes: Vec<(usize, usize, std::result::Result<RunResult, String>)> =
        if !a.merge.is_empty() {
            merged(&a, &data, &jobs)
        } else {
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
            let ran = execute(&a, &variants, &data, &jobs, &todo, threads, &done);
            pb.finish_and_clear();
            errors.extend(write_errors.into_inner().expect("no panics"));
            let interrupted = runner::cancelled()
                || matches!(
                    ran.as_ref().err().and_then(|e| e.downcast_ref()),
                    Some(llnf_track::Error::Interrupted)
                );
            if interrupted {
                drop(json_file);
                if let Some(p) = &a.json {
                    let _ = std::fs::remove_file(p);
                }
                return Ok(resume::interrupted(&a, sigint));
            }
            let mut all: Vec<Done> = ran?;
            all.extend(
                kept.into_iter()
                    .enumerate()
                    .filter_map(|(k, r)| r.map(|r| (k, Ok(r)))),
            );
            all.into_iter()
                .map(|(k, r)| {
                    let (v, d) = jobs[k];
                    (v, d, r.map_err(|e| format!("{}: {e}", data[d].1.name())))
                })
                .collect()
        };
    let mut results: Vec<JobResult> = outcomes
        .into_iter()
        .map(|(v, d, r)| {
            let seq = &data[d].1;
            let r = r.map(|res| {
                let s = score(seq.groundtruth(), &res.reported(), &res.boxes());
                (res, s)
            });
            (v, d, r)
        })
        .collect();
    results.sort_by_key(|r| (r.0, r.1));
    // report
    let mut seq_json = Vec::new();
    let mut variant_json = Vec::new();
    let names: Vec<String> = {
        let mut n: Vec<String> = data.iter().map(|(_, d)| d.name().to_string()).collect();
        n.dedup();
        let mut seen = std::collections::BTreeSet::new();
        n.retain(|x| seen.insert(x.clone()));
        n
    };
    println!(
        "mean IoU % per sequence (mean over seeds {:?}, [min-max])",
        a.seed
    );
    for (vi, var) in variants.iter().enumerate() {
        println!("\n{}", var.name);
        let mut all = Vec::new();
        let mut per_seed_means: std::collections::BTreeMap<u64, Vec<f64>> = Default::default();
        let mut fps = Vec::new();
        for name in &names {
            let mut ious = Vec::new();
            let mut scs = Vec::new();
            for (v, d, r) in results.iter() {
                if *v != vi || data[*d].1.name() != name {
                    continue;
                }
                match r {
                    Ok((res, s)) => {
                        ious.push(s.mean_iou);
                        scs.push(*s);
                        all.push(*s);
                        fps.push(res.tracker_fps());
                        per_seed_means
                            .entry(data[*d].0)
                            .or_default()
                            .push(s.mean_iou);
                        if let Some(dir) = &a.render {
                            // DIR/<sequence>.png (one variant and seed) or
                            // DIR/<sequence>.<variant>.seed<N>.png; every frame of the first
                            // variant's first seed under DIR/<sequence>/
                            let every = vi == 0 && data[*d].0 == a.seed[0];
                            let sheet = if variants.len() == 1 && a.seed.len() == 1 {
                                dir.join(format!("{name}.png"))
                            } else {
                                dir.join(format!(
                                    "{}.{}.seed{}.png",
                                    name,
                                    var.name.replace('/', "-"),
                                    data[*d].0
                                ))
                            };
                            let frames_dir = every.then(|| dir.join(name));
                            let mut get = |i: usize| match data[*d].1.as_ref() {
                                Data::Disk(s) => s.frames.get(i).and_then(|p| Frame::load(p).ok()),
                                // a video is not decoded twice: no sheet
                                Data::Video(_) => None,
                                Data::Memory(_, f, _) => f.get(i).cloned(),
                            };
                            render_run(
                                &sheet,
                                frames_dir.as_deref(),
                                &mut get,
                                res,
                                data[*d].1.groundtruth(),
                            )?;
                        }
                        seq_json.push(json!({
                            "name": name, "variant": var.name, "seed": data[*d].0, "frames": res.tracks.len(),
                            "mean_iou": s.mean_iou, "auc": s.auc, "precision_20px": s.precision_20px,
                            "failures": s.failures, "bobot": s.bobot, "lost_recall": s.lost_recall,
                            "false_lost": s.false_lost, "tracker_fps": res.tracker_fps(),
                            "e2e_fps": res.e2e_fps(), "init_ms": res.init_ms,
                        }));
                    }
                    Err(e) => errors.push(e.clone()),
                }
            }
            if ious.is_empty() {
                continue;
            }
            let m = ious.iter().sum::<f64>() / ious.len() as f64;
            let lo = ious.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = ious.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let ms = mean_scores(&scs);
            println!(
                "  {:<20} {:>6.1} [{:>5.1}-{:>5.1}]  AUC {:.3}  P@20 {:.3}  fails {:>4}  lost-recall {}  false-lost {}",
                name,
                100.0 * m,
                100.0 * lo,
                100.0 * hi,
                ms.auc,
                ms.precision_20px,
                ms.failures,
                llnf_track::eval::metrics::fmt_share(ms.lost_recall),
                llnf_track::eval::metrics::fmt_share(ms.false_lost)
            );
        }
        let m = mean_scores(&all);
        let seed_means: Vec<f64> = per_seed_means
            .values()
            .map(|v| v.iter().sum::<f64>() / v.len() as f64)
            .collect();
        let lo = seed_means.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = seed_means.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let mfps = fps.iter().sum::<f64>() / fps.len().max(1) as f64;
        println!(
            "  {:<20} {:>6.1} [{:>5.1}-{:>5.1}]  AUC {:.3}  P@20 {:.3}  fails {:>4}  tracker {:.0} fps",
            "MEAN",
            100.0 * m.mean_iou,
            100.0 * lo,
            100.0 * hi,
            m.auc,
            m.precision_20px,
            m.failures,
            mfps
        );
        variant_json.push(json!({"variant": var.name, "set": a.set, "mean": {
            "mean_iou": m.mean_iou, "auc": m.auc, "precision_20px": m.precision_20px, "failures": m.failures,
            "lost_recall": m.lost_recall, "false_lost": m.false_lost,
            "bobot": m.bobot, "tracker_fps": mfps, "seed_min_mean_iou": lo, "seed_max_mean_iou": hi}}));
    }
    if let Some(dir) = &a.report {
        report(&a, dir, &variants, &data, &results, &compare, &mut errors)?;
    }
    let secs = t_start.elapsed().as_secs_f64();
    println!(
        "\neval took {secs:.1} s ({} runs, {threads} threads)",
        jobs.len()
    );
    if let Some(f) = json_file.as_mut() {
        let first = variant_json
            .first()
            .map(|v| v["mean"].clone())
            .unwrap_or(json!({}));
        let v = json!({"sequences": seq_json, "mean": first, "variants": variant_json, "errors": errors, "warnings": warnings, "seconds": secs, "set": a.set});
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --json")?;
    }
    for e in &errors {
        eprintln!("llnf-track: error: {e}");
    }
    Ok(if errors.is_empty() { 0 } else { 1 })
}
