//! What `eval` writes after the runs: a console table per protocol (per variant, per
//! sequence: mean and spread over seeds, AUC, precision, failures, lost recall, confidence
//! AUC) and the failure detection pooled over them, the JSON rows, the contact sheets of the
//! OPE runs (`--render`) and the report (`--report`, plots per protocol).

use super::inputs::Data;
use super::pool::Pool;
use super::{Job, JobResult, Variant, run_stem};
use crate::cli::{EvalArgs, Protocol};
use crate::commands::mean_scores;
use crate::commands::track::render_run;
use anyhow::Result;
use llnf_track::eval::metrics::{Scores, fmt_share, score};
use llnf_track::eval::report::{ReportRun, write_report_protocols};
use llnf_track::eval::runner::RunResult;
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// What [`tables`] gives the JSON: every run's row, the variant rows of the headline
/// protocol (OPE when it ran), each protocol's per-sequence results and the failure
/// detection pooled over all protocols.
pub(super) struct Tables {
    pub runs: Vec<Value>,
    pub variants: Vec<Value>,
    pub protocols: serde_json::Map<String, Value>,
    pub failure_detection: Vec<Value>,
}

/// One (variant, seed, sequence) under one protocol: its runs (OPE one, TRE 20, SRE 12) and
/// their frames pooled.
struct Unit<'r> {
    d: usize,
    runs: Vec<(&'r Job, &'r RunResult, &'r Scores)>,
    pool: Pool,
    scores: Scores,
}

/// The units of variant `vi` and protocol `p`, in data order (the failed runs go to
/// `errors`).
fn units<'r>(
    p: Protocol,
    vi: usize,
    data: &[(u64, std::sync::Arc<Data>)],
    results: &'r [JobResult],
    errors: &mut Vec<String>,
) -> Vec<Unit<'r>> {
    let mut out: Vec<Unit<'r>> = Vec::new();
    for (job, r) in results {
        if job.v != vi || job.run.protocol != p {
            continue;
        }
        let (res, sc) = match r {
            Ok((res, sc)) => (res, sc),
            Err(e) => {
                errors.push(e.clone());
                continue;
            }
        };
        if out.last().is_none_or(|u| u.d != job.d) {
            out.push(Unit {
                d: job.d,
                runs: Vec::new(),
                pool: Pool::default(),
                scores: Scores::default(),
            });
        }
        let u = out.last_mut().expect("pushed");
        u.pool
            .add(super::run_groundtruth(&data[job.d].1, &job.run), res);
        u.runs.push((job, res, sc));
    }
    for u in &mut out {
        u.scores = u.pool.score();
    }
    out
}

/// How a protocol's table is headed.
fn heading(p: Protocol) -> &'static str {
    match p {
        Protocol::Ope => "OPE (one pass from the ground-truth box)",
        Protocol::Tre => {
            "TRE (20 runs from evenly spaced start frames; a sequence's frames pooled over them)"
        }
        Protocol::Sre => {
            "SRE (12 runs from a shifted, corner-moved or scaled first box; frames pooled over them)"
        }
    }
}

/// The JSON of a [`Scores`] (the keys of the per-run rows).
fn scores_json(s: &Scores) -> serde_json::Map<String, Value> {
    let v = json!({"mean_iou": s.mean_iou, "auc": s.auc, "precision_20px": s.precision_20px,
        "failures": s.failures, "bobot": s.bobot, "lost_recall": s.lost_recall,
        "false_lost": s.false_lost});
    match v {
        Value::Object(m) => m,
        _ => unreachable!("an object"),
    }
}

fn min_max(v: &[f64]) -> (f64, f64) {
    (
        v.iter().cloned().fold(f64::INFINITY, f64::min),
        v.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    )
}

/// Print a table per protocol (per variant, per sequence: mean and [min-max] over seeds,
/// AUC, precision, failures, lost recall, false lost, confidence AUC) and the failure
/// detection pooled over the protocols, render the OPE runs, and return the JSON. The runs
/// that failed go to `errors`.
pub(super) fn tables(
    a: &EvalArgs,
    protocols: &[Protocol],
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
    errors: &mut Vec<String>,
) -> Result<Tables> {
    let mut out = Tables {
        runs: Vec::new(),
        variants: Vec::new(),
        protocols: serde_json::Map::new(),
        failure_detection: Vec::new(),
    };
    let names: Vec<String> = {
        let mut seen = std::collections::BTreeSet::new();
        data.iter()
            .map(|(_, d)| d.name().to_string())
            .filter(|x| seen.insert(x.clone()))
            .collect()
    };
    // every protocol's frames per variant, for the failure detection over all of them
    let mut all_frames: Vec<Pool> = vec![Pool::default(); variants.len()];
    for (pi, &p) in protocols.iter().enumerate() {
        if pi > 0 {
            println!();
        }
        println!(
            "{}: mean IoU % per sequence (mean over seeds {:?}, [min-max])",
            heading(p),
            a.seed
        );
        let mut p_variants = Vec::new();
        for (vi, var) in variants.iter().enumerate() {
            println!("\n{}", var.name);
            let units = units(p, vi, data, results, errors);
            let mut all = Vec::new();
            let mut per_seed_means: std::collections::BTreeMap<u64, Vec<f64>> = Default::default();
            let mut fps = Vec::new();
            let mut v_pool = Pool::default();
            let mut seq_rows = Vec::new();
            for name in &names {
                let mine: Vec<&Unit> = units
                    .iter()
                    .filter(|u| data[u.d].1.name() == name)
                    .collect();
                if mine.is_empty() {
                    continue;
                }
                let mut s_pool = Pool::default();
                let mut seed_rows = Vec::new();
                for u in &mine {
                    let seed = data[u.d].0;
                    let s = &u.scores;
                    all.push(*s);
                    per_seed_means.entry(seed).or_default().push(s.mean_iou);
                    s_pool.extend(&u.pool);
                    let u_fps: Vec<f64> = u.runs.iter().map(|r| r.1.tracker_fps()).collect();
                    fps.extend(&u_fps);
                    for &(job, res, sc) in &u.runs {
                        if p == Protocol::Ope {
                            render(a, variants, data, *job, res)?;
                        }
                        let mut row = json!({
                            "name": name, "variant": var.name, "seed": seed, "frames": res.tracks.len(),
                            "mean_iou": sc.mean_iou, "auc": sc.auc, "precision_20px": sc.precision_20px,
                            "failures": sc.failures, "bobot": sc.bobot, "lost_recall": sc.lost_recall,
                            "false_lost": sc.false_lost, "tracker_fps": res.tracker_fps(),
                            "e2e_fps": res.e2e_fps(), "init_ms": res.init_ms,
                            "protocol": p.key(),
                            "confidence_auc": llnf_track::eval::metrics::confidence_auc(
                                super::run_groundtruth(&data[job.d].1, &job.run), &res.boxes(),
                                &res.tracks.iter().map(|t| t.score).collect::<Vec<_>>()),
                        });
                        if p != Protocol::Ope {
                            let b = &job.run.init;
                            row["run"] = json!(job.run.label());
                            // 1-based, as the frames of the results files
                            row["start_frame"] = json!(job.run.start + 1);
                            row["init"] = json!([b.x + 1.0, b.y + 1.0, b.w, b.h]);
                        }
                        out.runs.push(row);
                    }
                    let mut row = scores_json(s);
                    row.insert("name".into(), json!(name));
                    row.insert("variant".into(), json!(var.name));
                    row.insert("seed".into(), json!(seed));
                    row.insert("protocol".into(), json!(p.key()));
                    row.insert("runs".into(), json!(u.runs.len()));
                    row.insert("frames".into(), json!(u.pool.gt.len()));
                    row.insert(
                        "tracker_fps".into(),
                        json!(u_fps.iter().sum::<f64>() / u_fps.len().max(1) as f64),
                    );
                    row.insert("confidence_auc".into(), json!(u.pool.confidence_auc()));
                    seed_rows.push(Value::Object(row));
                }
                let ious: Vec<f64> = mine.iter().map(|u| u.scores.mean_iou).collect();
                let m = ious.iter().sum::<f64>() / ious.len() as f64;
                let (lo, hi) = min_max(&ious);
                let ms = mean_scores(&mine.iter().map(|u| u.scores).collect::<Vec<_>>());
                let conf = s_pool.confidence_auc();
                println!(
                    "  {:<20} {:>6.1} [{:>5.1}-{:>5.1}]  AUC {:.3}  P@20 {:.3}  fails {:>4}  lost-recall {}  false-lost {}  conf-AUC {}",
                    name,
                    100.0 * m,
                    100.0 * lo,
                    100.0 * hi,
                    ms.auc,
                    ms.precision_20px,
                    ms.failures,
                    fmt_share(ms.lost_recall),
                    fmt_share(ms.false_lost),
                    fmt_share(conf)
                );
                let mut row = scores_json(&ms);
                row.insert("name".into(), json!(name));
                row.insert("mean_iou".into(), json!(m));
                row.insert("seed_min_mean_iou".into(), json!(lo));
                row.insert("seed_max_mean_iou".into(), json!(hi));
                row.insert("confidence_auc".into(), json!(conf));
                row.insert("seeds".into(), json!(mine.len()));
                row.insert("pooled".into(), s_pool.detection());
                row.insert("per_seed".into(), json!(seed_rows));
                seq_rows.push(Value::Object(row));
                v_pool.extend(&s_pool);
            }
            if all.is_empty() {
                // no mean over nothing (it printed -0.0 [inf- -inf]): the errors say why
                println!("  {:<20} no run of this variant succeeded", "MEAN");
                if pi == 0 {
                    out.variants.push(json!({"variant": var.name, "set": a.set, "protocol": p.key(), "mean": null}));
                }
                p_variants.push(json!({"variant": var.name, "mean": null, "sequences": seq_rows}));
                continue;
            }
            let m = mean_scores(&all);
            let seed_means: Vec<f64> = per_seed_means
                .values()
                .map(|v| v.iter().sum::<f64>() / v.len() as f64)
                .collect();
            let (lo, hi) = min_max(&seed_means);
            let mfps = fps.iter().sum::<f64>() / fps.len().max(1) as f64;
            let conf = v_pool.confidence_auc();
            println!(
                "  {:<20} {:>6.1} [{:>5.1}-{:>5.1}]  AUC {:.3}  P@20 {:.3}  fails {:>4}  tracker {:.0} fps  conf-AUC {}",
                "MEAN",
                100.0 * m.mean_iou,
                100.0 * lo,
                100.0 * hi,
                m.auc,
                m.precision_20px,
                m.failures,
                mfps,
                fmt_share(conf)
            );
            let det = v_pool.detection();
            print_detection("pooled", &det);
            let mean = json!({
                "mean_iou": m.mean_iou, "auc": m.auc, "precision_20px": m.precision_20px, "failures": m.failures,
                "lost_recall": m.lost_recall, "false_lost": m.false_lost,
                "bobot": m.bobot, "tracker_fps": mfps, "seed_min_mean_iou": lo, "seed_max_mean_iou": hi,
                "confidence_auc": conf});
            if pi == 0 {
                // the headline protocol's rows, as the JSON had them before protocols
                out.variants.push(
                    json!({"variant": var.name, "set": a.set, "protocol": p.key(), "mean": mean}),
                );
            }
            p_variants.push(
                json!({"variant": var.name, "mean": mean, "pooled": det, "sequences": seq_rows}),
            );
            all_frames[vi].extend(&v_pool);
        }
        out.protocols
            .insert(p.key().into(), json!({"variants": p_variants}));
    }
    let keys: Vec<&str> = protocols.iter().map(|p| p.key()).collect();
    if protocols.len() > 1 {
        println!(
            "\nfailure detection pooled over all runs of {}",
            keys.join(", ")
        );
    }
    for (var, pool) in variants.iter().zip(&all_frames) {
        let mut det = pool.detection();
        if protocols.len() > 1 {
            println!("{}", var.name);
            print_detection("all", &det);
        }
        det["variant"] = json!(var.name);
        det["protocols"] = json!(keys);
        out.failure_detection.push(det);
    }
    Ok(out)
}

/// One line of failure detection from [`Pool::detection`]'s JSON.
fn print_detection(label: &str, d: &Value) {
    let share = |k: &str| fmt_share(d[k].as_f64());
    println!(
        "  {label}: {} runs, {} frames; IoU 0: {} frames, {} flagged lost (lost-recall {}); IoU >= 0.5: {} frames, {} flagged lost (false-lost {}); conf-AUC {}",
        d["runs"],
        d["frames"],
        d["iou0_frames"],
        d["iou0_flagged_lost"],
        share("lost_recall"),
        d["iou50_frames"],
        d["iou50_flagged_lost"],
        share("false_lost"),
        share("confidence_auc")
    );
}

/// `--render`: the contact sheet of an OPE run, DIR/<sequence>.png (one variant and seed)
/// or DIR/<sequence>.<variant>.seed<N>.png; every frame of the first variant's first seed
/// under DIR/<sequence>/.
fn render(
    a: &EvalArgs,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    job: Job,
    res: &RunResult,
) -> Result<()> {
    let Some(dir) = &a.render else {
        return Ok(());
    };
    let seq = &data[job.d].1;
    let every = job.v == 0 && data[job.d].0 == a.seed[0];
    let sheet = dir.join(format!("{}.png", run_stem(a, variants, data, job)));
    let frames_dir = every.then(|| dir.join(seq.name()));
    let mut get = |i: usize| match seq.as_ref() {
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
        seq.groundtruth(),
    )
}

/// The report (`--report DIR`): our runs, and the `--compare` trackers' result folders scored
/// on the same sequences (a missing file is an error of that tracker, the others still go in).
pub(super) fn report(
    a: &EvalArgs,
    dir: &Path,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
    compare: &[(String, PathBuf)],
    errors: &mut Vec<String>,
) -> Result<()> {
    let single = variants.len() == 1;
    let tracker = |v: usize| {
        if single {
            "llnf-track".to_string()
        } else {
            variants[v].name.clone()
        }
    };
    // OPE: one report run per run; TRE and SRE: one per (variant, seed, sequence) with the
    // frames of its runs pooled (OTB's success plots of TRE and SRE count every frame of
    // every run), so the curves are means over sequences and seeds for every protocol
    let mut runs = Vec::new();
    let mut robustness: Vec<(String, Vec<ReportRun>)> = Vec::new();
    let mut ignored = Vec::new();
    for p in [Protocol::Tre, Protocol::Sre] {
        let mut rs = Vec::new();
        for v in 0..variants.len() {
            for u in units(p, v, data, results, &mut ignored) {
                rs.push(ReportRun {
                    tracker: tracker(v),
                    sequence: data[u.d].1.name().to_string(),
                    groundtruth: u.pool.gt,
                    boxes: u.pool.boxes,
                    scores: u.scores,
                });
            }
        }
        if !rs.is_empty() {
            robustness.push((p.key().to_uppercase(), rs));
        }
    }
    for (job, r) in results {
        if let (Ok((res, sc)), Protocol::Ope) = (r, job.run.protocol) {
            let seq = &data[job.d].1;
            runs.push(ReportRun {
                tracker: tracker(job.v),
                sequence: seq.name().to_string(),
                groundtruth: seq.groundtruth().to_vec(),
                boxes: res.boxes(),
                scores: *sc,
            });
        }
    }
    let ope = a.protocol.contains(&Protocol::Ope);
    // --compare folders are OPE results (plan refuses them without OPE)
    for (cname, cdir) in compare.iter().filter(|_| ope) {
        let mut seen = std::collections::BTreeSet::new();
        for (_, seq) in data {
            if !seen.insert(seq.name().to_string()) {
                continue;
            }
            let f = cdir.join(format!("{}.txt", seq.name()));
            match llnf_track::eval::formats::read_otb_boxes(&f) {
                // fewer boxes than frames would be scored over the first frames only
                Ok(b) if b.len() < seq.groundtruth().len() => errors.push(format!(
                    "--compare {cname}: {}: {} boxes for {} frames",
                    f.display(),
                    b.len(),
                    seq.groundtruth().len()
                )),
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
    write_report_protocols(dir, ope.then_some(runs.as_slice()), &robustness)?;
    if !a.quiet {
        eprintln!(
            "llnf-track: report written to {}",
            dir.join("report.md").display()
        );
    }
    Ok(())
}
