//! What `eval` writes after the runs: a console table per protocol (per variant, per
//! sequence: mean and spread over seeds, AUC, precision, failures, lost recall, confidence
//! AUC) and the failure detection pooled over them, the JSON rows, the contact sheets of the
//! OPE runs (`--render`); the report (`--report`, plots per protocol) is [`super::report`].

use super::inputs::Data;
use super::plan::{EvalPlan, Variant};
use super::pool::Pool;
use super::{Job, JobResult, run_stem};
use crate::cli::Protocol;
use crate::commands::mean_scores;
use crate::commands::track::render_run;
use anyhow::Result;
use llnf_track::eval::metrics::{Scores, fmt_share};
use llnf_track::eval::runner::RunResult;
use llnf_track::frame::Frame;
use serde_json::{Value, json};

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
pub(super) struct Unit<'r> {
    pub d: usize,
    pub runs: Vec<(&'r Job, &'r RunResult, &'r Scores)>,
    pub pool: Pool,
    pub scores: Scores,
}

/// The units of variant `vi` and protocol `p`, in data order (the failed runs go to
/// `errors`).
pub(super) fn units<'r>(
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
            "TRE (20 runs from OTB's splitSeqTRE start frames; a sequence's frames pooled over them)"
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

/// What one variant's sequences of one protocol gather for its MEAN line and JSON.
#[derive(Default)]
struct VariantAcc {
    all: Vec<Scores>,
    per_seed_means: std::collections::BTreeMap<u64, Vec<f64>>,
    fps: Vec<f64>,
    pool: Pool,
    seq_rows: Vec<Value>,
}

/// The JSON row of one run (TRE and SRE runs also name their start frame and first box).
fn run_row(
    p: Protocol,
    var: &Variant,
    name: &str,
    seed: u64,
    data: &[(u64, std::sync::Arc<Data>)],
    (job, res, sc): (&Job, &RunResult, &Scores),
) -> Value {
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
    row
}

/// The JSON row of one (seed, sequence) unit: its runs' frames pooled.
fn seed_row(p: Protocol, var: &Variant, name: &str, seed: u64, u: &Unit, u_fps: &[f64]) -> Value {
    let mut row = scores_json(&u.scores);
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
    Value::Object(row)
}

/// One sequence's line of a variant's table (mean and [min-max] over its seeds), its JSON
/// row into `acc`, its runs' rows into `runs`; renders the OPE runs.
#[allow(clippy::too_many_arguments)]
fn sequence(
    plan: &EvalPlan,
    p: Protocol,
    vi: usize,
    data: &[(u64, std::sync::Arc<Data>)],
    name: &str,
    mine: &[&Unit],
    acc: &mut VariantAcc,
    runs: &mut Vec<Value>,
) -> Result<()> {
    let var = &plan.variants[vi];
    let mut s_pool = Pool::default();
    let mut seed_rows = Vec::new();
    for u in mine {
        let seed = data[u.d].0;
        acc.all.push(u.scores);
        acc.per_seed_means
            .entry(seed)
            .or_default()
            .push(u.scores.mean_iou);
        s_pool.extend(&u.pool);
        let u_fps: Vec<f64> = u.runs.iter().map(|r| r.1.tracker_fps()).collect();
        acc.fps.extend(&u_fps);
        for &(job, res, sc) in &u.runs {
            if p == Protocol::Ope {
                render(plan, data, *job, res)?;
            }
            runs.push(run_row(p, var, name, seed, data, (job, res, sc)));
        }
        seed_rows.push(seed_row(p, var, name, seed, u, &u_fps));
    }
    let ious: Vec<f64> = mine.iter().map(|u| u.scores.mean_iou).collect();
    let m = ious.iter().sum::<f64>() / ious.len() as f64;
    let (lo, hi) = min_max(&ious);
    let ms = mean_scores(&mine.iter().map(|u| u.scores).collect::<Vec<_>>());
    let conf = s_pool.confidence_auc();
    outln!(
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
    acc.seq_rows.push(Value::Object(row));
    acc.pool.extend(&s_pool);
    Ok(())
}

/// A variant's MEAN line (or why there is none) and its JSON: `(mean, protocol row)`, the
/// mean `null` when no run succeeded.
fn variant_mean(var: &Variant, acc: &mut VariantAcc) -> Result<(Value, Value)> {
    if acc.all.is_empty() {
        // no mean over nothing (it printed -0.0 [inf- -inf]): the errors say why
        outln!("  {:<20} no run of this variant succeeded", "MEAN");
        let row = json!({"variant": var.name, "mean": null, "sequences": std::mem::take(&mut acc.seq_rows)});
        return Ok((Value::Null, row));
    }
    let m = mean_scores(&acc.all);
    let seed_means: Vec<f64> = acc
        .per_seed_means
        .values()
        .map(|v| v.iter().sum::<f64>() / v.len() as f64)
        .collect();
    let (lo, hi) = min_max(&seed_means);
    let mfps = acc.fps.iter().sum::<f64>() / acc.fps.len().max(1) as f64;
    let conf = acc.pool.confidence_auc();
    outln!(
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
    let det = acc.pool.detection();
    print_detection("pooled", &det)?;
    let mean = json!({
        "mean_iou": m.mean_iou, "auc": m.auc, "precision_20px": m.precision_20px, "failures": m.failures,
        "lost_recall": m.lost_recall, "false_lost": m.false_lost,
        "bobot": m.bobot, "tracker_fps": mfps, "seed_min_mean_iou": lo, "seed_max_mean_iou": hi,
        "confidence_auc": conf});
    let row = json!({"variant": var.name, "mean": mean, "pooled": det, "sequences": std::mem::take(&mut acc.seq_rows)});
    Ok((mean, row))
}

/// The sequence names of the inputs, each once, in their order.
fn sequence_names(data: &[(u64, std::sync::Arc<Data>)]) -> Vec<String> {
    let mut seen = std::collections::BTreeSet::new();
    data.iter()
        .map(|(_, d)| d.name().to_string())
        .filter(|x| seen.insert(x.clone()))
        .collect()
}

/// Print a table per protocol (per variant, per sequence: mean and [min-max] over seeds,
/// AUC, precision, failures, lost recall, false lost, confidence AUC) and the failure
/// detection pooled over the protocols, render the OPE runs, and return the JSON. The runs
/// that failed go to `errors`.
pub(super) fn tables(
    plan: &EvalPlan,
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
    let (protocols, variants) = (&plan.protocols, &plan.variants);
    let names = sequence_names(data);
    // every protocol's frames per variant, for the failure detection over all of them
    let mut all_frames: Vec<Pool> = vec![Pool::default(); variants.len()];
    for (pi, &p) in protocols.iter().enumerate() {
        if pi > 0 {
            outln!();
        }
        outln!(
            "{}: mean IoU % per sequence (mean over seeds {:?}, [min-max])",
            heading(p),
            plan.seeds
        );
        let mut p_variants = Vec::new();
        for (vi, var) in variants.iter().enumerate() {
            outln!("\n{}", var.name);
            let units = units(p, vi, data, results, errors);
            let mut acc = VariantAcc::default();
            for name in &names {
                let mine: Vec<&Unit> = units
                    .iter()
                    .filter(|u| data[u.d].1.name() == name)
                    .collect();
                if !mine.is_empty() {
                    sequence(plan, p, vi, data, name, &mine, &mut acc, &mut out.runs)?;
                }
            }
            let (mean, row) = variant_mean(var, &mut acc)?;
            if pi == 0 {
                // the headline protocol's rows (OPE's when it ran)
                out.variants.push(
                    json!({"variant": var.name, "set": plan.set, "protocol": p.key(), "mean": mean}),
                );
            }
            p_variants.push(row);
            all_frames[vi].extend(&acc.pool);
        }
        out.protocols
            .insert(p.key().into(), json!({"variants": p_variants}));
    }
    failure_detection(protocols, variants, &all_frames, &mut out)?;
    Ok(out)
}

/// The failure detection pooled over all protocols' runs, per variant (printed when there
/// are several protocols).
fn failure_detection(
    protocols: &[Protocol],
    variants: &[Variant],
    all_frames: &[Pool],
    out: &mut Tables,
) -> Result<()> {
    let keys: Vec<&str> = protocols.iter().map(|p| p.key()).collect();
    if protocols.len() > 1 {
        outln!(
            "\nfailure detection pooled over all runs of {}",
            keys.join(", ")
        );
    }
    for (var, pool) in variants.iter().zip(all_frames) {
        let mut det = pool.detection();
        if protocols.len() > 1 {
            outln!("{}", var.name);
            print_detection("all", &det)?;
        }
        det["variant"] = json!(var.name);
        det["protocols"] = json!(keys);
        out.failure_detection.push(det);
    }
    Ok(())
}

/// One line of failure detection from [`Pool::detection`]'s JSON.
fn print_detection(label: &str, d: &Value) -> Result<()> {
    let share = |k: &str| fmt_share(d[k].as_f64());
    outln!(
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
    Ok(())
}

/// `--render`: the contact sheet of an OPE run, DIR/<sequence>.png (one variant and seed)
/// or DIR/<sequence>.<variant>.seed<N>.png; every frame of the first variant's first seed
/// under DIR/<sequence>/.
fn render(
    plan: &EvalPlan,
    data: &[(u64, std::sync::Arc<Data>)],
    job: Job,
    res: &RunResult,
) -> Result<()> {
    let Some(dir) = &plan.outputs.render else {
        return Ok(());
    };
    let seq = &data[job.d].1;
    let every = job.v == 0 && data[job.d].0 == plan.seeds[0];
    let sheet = dir.join(format!("{}.png", run_stem(plan, data, job)));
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
