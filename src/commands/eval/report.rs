//! `eval --report DIR`: the success and precision plots of every protocol, with the
//! `--compare` trackers' OPE result folders scored on the same sequences.

use super::JobResult;
use super::inputs::Data;
use super::plan::EvalPlan;
use super::summary::units;
use crate::cli::Protocol;
use anyhow::Result;
use llnf_track::eval::metrics::score;
use llnf_track::eval::report::{ReportRun, write_report_protocols};
use llnf_track::geometry::BBox;
use std::path::Path;

/// The TRE and SRE report runs: one per (variant, seed, sequence) with the frames of its
/// runs pooled (OTB's success plots of TRE and SRE count every frame of every run), so the
/// curves are means over sequences and seeds for every protocol.
fn robustness_runs(
    tracker: &dyn Fn(usize) -> String,
    n_variants: usize,
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
) -> Vec<(String, Vec<ReportRun>)> {
    let mut robustness = Vec::new();
    let mut ignored = Vec::new();
    for p in [Protocol::Tre, Protocol::Sre] {
        let mut rs = Vec::new();
        for v in 0..n_variants {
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
    robustness
}

/// The report runs of one `--compare NAME=DIR` folder (OTB box files per sequence); a
/// missing or short file goes to `errors`.
fn compare_runs(
    cname: &str,
    cdir: &Path,
    data: &[(u64, std::sync::Arc<Data>)],
    errors: &mut Vec<String>,
) -> Vec<ReportRun> {
    let mut runs = Vec::new();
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
    runs
}

/// The report (`--report DIR`): our runs, and the `--compare` trackers' result folders scored
/// on the same sequences (a missing file is an error of that tracker, the others still go in).
pub(super) fn report(
    plan: &EvalPlan,
    dir: &Path,
    data: &[(u64, std::sync::Arc<Data>)],
    results: &[JobResult],
    errors: &mut Vec<String>,
) -> Result<()> {
    let variants = &plan.variants;
    let single = variants.len() == 1;
    let tracker = |v: usize| {
        if single {
            "llnf-track".to_string()
        } else {
            variants[v].name.clone()
        }
    };
    let robustness = robustness_runs(&tracker, variants.len(), data, results);
    // OPE: one report run per run
    let mut runs = Vec::new();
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
    let ope = plan.protocols.contains(&Protocol::Ope);
    // --compare folders are OPE results (the plan refuses them without OPE)
    for (cname, cdir) in plan.outputs.compare.iter().filter(|_| ope) {
        runs.extend(compare_runs(cname, cdir, data, errors));
    }
    write_report_protocols(dir, ope.then_some(runs.as_slice()), &robustness)?;
    if !plan.quiet {
        eprintln!(
            "llnf-track: report written to {}",
            dir.join("report.md").display()
        );
    }
    Ok(())
}
