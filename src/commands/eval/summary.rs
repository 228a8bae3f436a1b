//! What `eval` writes after the runs: the console table (per variant, per sequence: mean
//! and spread over seeds, AUC, precision, failures, lost recall), the JSON rows, the
//! contact sheets (`--render`) and the report (`--report`).

use super::inputs::Data;
use super::{JobResult, Variant, run_stem};
use crate::cli::EvalArgs;
use crate::commands::mean_scores;
use crate::commands::track::render_run;
use anyhow::Result;
use llnf_track::eval::metrics::score;
use llnf_track::eval::report::{ReportRun, write_report};
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// Print the table and render the runs; returns the JSON rows (per run, per variant). The
/// runs that failed go to `errors`.
pub(super) fn table(
    a: &EvalArgs,
    variants: &[Variant],
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
    errors: &mut Vec<String>,
) -> Result<(Vec<Value>, Vec<Value>)> {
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
                            let sheet =
                                dir.join(format!("{}.png", run_stem(a, variants, data, (vi, *d))));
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
        if all.is_empty() {
            // no mean over nothing (it printed -0.0 [inf- -inf]): the errors say why
            println!("  {:<20} no run of this variant succeeded", "MEAN");
            variant_json.push(json!({"variant": var.name, "set": a.set, "mean": null}));
            continue;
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
    Ok((seq_json, variant_json))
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
    write_report(dir, &runs)?;
    if !a.quiet {
        eprintln!(
            "llnf-track: report written to {}",
            dir.join("report.md").display()
        );
    }
    Ok(())
}
