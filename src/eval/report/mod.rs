//! `eval --report DIR`: a Markdown summary (per sequence and overall, with the paper's
//! Table 1 as reference rows), the OTB success and precision plots, and a per-frame overlap
//! plot per sequence (the paper's Fig. 3), as PNG made with plotters; with OTB's TRE and
//! SRE, their tables and success and precision plots too (`success_tre.png`, …). Other trackers'
//! result folders (`--compare NAME=DIR`) appear in the same tables and plots.

use crate::error::{Error, Result};
use crate::eval::metrics::{Scores, fmt_share, mean_defined, thresholds};
use crate::geometry::BBox;
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

mod chart;
use chart::line_chart;

/// The paper's Table 1 (BoBoT, mean overlap %, average over its 9 sequences).
pub const PAPER_TABLE1: [(&str, f64); 6] = [
    ("Histogram", 60.97),
    ("Multi-comp", 61.70),
    ("non-adaptive HCS", 58.08),
    ("adaptive HCS", 77.54),
    ("adaptive particle HCS", 75.54),
    ("paper's proposed method (as published)", 82.73),
];

static FONT: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSansMono.ttf");

/// One tracker's result on one sequence (one seed).
#[derive(Debug, Clone)]
pub struct ReportRun {
    pub tracker: String,
    pub sequence: String,
    pub groundtruth: Vec<Option<BBox>>,
    pub boxes: Vec<BBox>,
    pub scores: Scores,
}

impl ReportRun {
    fn ious(&self) -> Vec<Option<f64>> {
        self.groundtruth
            .iter()
            .zip(&self.boxes)
            .map(|(g, b)| g.map(|g| g.iou(b) as f64))
            .collect()
    }
    fn errors(&self) -> Vec<f64> {
        self.groundtruth
            .iter()
            .zip(&self.boxes)
            .filter_map(|(g, b)| g.map(|g| g.center_distance(b) as f64))
            .collect()
    }
}

pub(crate) fn register_font() -> Result<()> {
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| Error::Internal("the embedded plot font is unreadable".into()))
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

fn safe(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Write `report.md`, `success.png`, `precision.png` and `overlap_<sequence>.png` into `dir`.
pub fn write_report(dir: &Path, runs: &[ReportRun]) -> Result<()> {
    write_report_protocols(dir, Some(runs), &[])
}

/// The trackers and the sequences of `runs`, each once, in order of appearance.
fn trackers_and_sequences(runs: &[ReportRun]) -> (Vec<String>, Vec<String>) {
    let mut trackers: Vec<String> = Vec::new();
    let mut sequences: Vec<String> = Vec::new();
    for r in runs {
        if !trackers.contains(&r.tracker) {
            trackers.push(r.tracker.clone());
        }
        if !sequences.contains(&r.sequence) {
            sequences.push(r.sequence.clone());
        }
    }
    (trackers, sequences)
}

fn by<'a>(runs: &'a [ReportRun], t: &'a str, s: &'a str) -> impl Iterator<Item = &'a ReportRun> {
    runs.iter()
        .filter(move |r| r.tracker == t && r.sequence == s)
}

/// The overall table's rows (one per tracker), after its header.
fn overall_rows(md: &mut String, runs: &[ReportRun], trackers: &[String]) {
    let _ = writeln!(
        md,
        "| tracker | mean IoU | BoBoT overlap | AUC | P@20 | failures | lost recall | false lost | runs |\n|---|---|---|---|---|---|---|---|---|"
    );
    for t in trackers {
        let rs: Vec<&ReportRun> = runs.iter().filter(|r| &r.tracker == t).collect();
        let f = |g: fn(&Scores) -> f64| mean(&rs.iter().map(|r| g(&r.scores)).collect::<Vec<_>>());
        let _ = writeln!(
            md,
            "| {t} | {:.1} | {:.1} | {:.3} | {:.3} | {} | {} | {} | {} |",
            100.0 * f(|s| s.mean_iou),
            100.0 * f(|s| s.bobot),
            f(|s| s.auc),
            f(|s| s.precision_20px),
            rs.iter().map(|r| r.scores.failures).sum::<usize>(),
            fmt_share(mean_defined(rs.iter().map(|r| r.scores.lost_recall))),
            fmt_share(mean_defined(rs.iter().map(|r| r.scores.false_lost))),
            rs.len()
        );
    }
}

/// The per-sequence table of mean IoU %.
fn per_sequence(md: &mut String, runs: &[ReportRun], trackers: &[String], sequences: &[String]) {
    let _ = writeln!(
        md,
        "| sequence | {} |\n|---|{}",
        trackers.join(" | "),
        "---|".repeat(trackers.len())
    );
    for s in sequences {
        let cells: Vec<String> = trackers
            .iter()
            .map(|t| {
                let v: Vec<f64> = by(runs, t, s).map(|r| r.scores.mean_iou).collect();
                if v.is_empty() {
                    "–".into()
                } else {
                    format!("{:.1}", 100.0 * mean(&v))
                }
            })
            .collect();
        let _ = writeln!(md, "| {s} | {} |", cells.join(" | "));
    }
}

/// Success and precision curves of every tracker, each the mean over its runs, into
/// `success<suffix>.png` and `precision<suffix>.png`.
fn success_and_precision(
    dir: &Path,
    runs: &[ReportRun],
    trackers: &[String],
    suffix: &str,
    what: &str,
) -> Result<()> {
    let mut success = Vec::new();
    let mut precision = Vec::new();
    for t in trackers {
        let rs: Vec<&ReportRun> = runs.iter().filter(|r| &r.tracker == t).collect();
        let sc: Vec<(f64, f64)> = thresholds()
            .iter()
            .map(|&th| {
                let per: Vec<f64> = rs
                    .iter()
                    .map(|r| {
                        let v: Vec<f64> = r.ious().into_iter().flatten().collect();
                        if v.is_empty() {
                            0.0
                        } else {
                            v.iter().filter(|&&x| x > th).count() as f64 / v.len() as f64
                        }
                    })
                    .collect();
                (th, mean(&per))
            })
            .collect();
        let auc = mean(&sc.iter().map(|p| p.1).collect::<Vec<_>>());
        success.push((format!("{t} [{auc:.3}]"), sc));
        let pc: Vec<(f64, f64)> = (0..=50)
            .map(|px| {
                let per: Vec<f64> = rs
                    .iter()
                    .map(|r| {
                        let e = r.errors();
                        if e.is_empty() {
                            0.0
                        } else {
                            e.iter().filter(|&&d| d <= px as f64).count() as f64 / e.len() as f64
                        }
                    })
                    .collect();
                (px as f64, mean(&per))
            })
            .collect();
        let p20 = pc[20].1;
        precision.push((format!("{t} [{p20:.3}]"), pc));
    }
    line_chart(
        &dir.join(format!("success{suffix}.png")),
        &format!("Success plot ({what})"),
        "overlap threshold",
        "success rate",
        1.0,
        1.0,
        &success,
    )?;
    line_chart(
        &dir.join(format!("precision{suffix}.png")),
        &if suffix.is_empty() {
            "Precision plot".to_string()
        } else {
            format!("Precision plot ({what})")
        },
        "location error threshold (px)",
        "precision",
        50.0,
        1.0,
        &precision,
    )
}

/// Write the report: `ope`'s runs as [`write_report`] writes them (`report.md`,
/// `success.png`, `precision.png`, `overlap_<sequence>.png`), then a section per robustness
/// protocol of `robustness` (`("TRE", runs)`: one run per tracker, sequence and seed, its
/// frames pooled over the protocol's runs) with its tables and `success_tre.png`,
/// `precision_tre.png`.
pub fn write_report_protocols(
    dir: &Path,
    ope: Option<&[ReportRun]>,
    robustness: &[(String, Vec<ReportRun>)],
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut md = String::new();
    let _ = writeln!(md, "# llnf-track evaluation report\n");
    let _ = writeln!(
        md,
        "Mean IoU and BoBoT overlap in %, success AUC over 21 IoU thresholds (OTB), precision at 20 px, failures = visible frames with IoU 0; lost recall = share of those reported not found, false lost = share of the frames with IoU ≥ 0.5 reported not found (trackers without a found flag never report one). Several seeds: mean over seeds.\n"
    );
    if let Some(runs) = ope {
        let (trackers, sequences) = trackers_and_sequences(runs);
        let _ = writeln!(md, "## Overall\n");
        overall_rows(&mut md, runs, &trackers);
        for (name, v) in PAPER_TABLE1 {
            let _ = writeln!(
                md,
                "| *{name}, BoBoT (paper's Table 1)* | | {v:.2} | | | | | | |"
            );
        }
        let _ = writeln!(
            md,
            "\nThe Table 1 rows are the paper's published averages on its nine BoBoT sequences (A–I), for reference only: they were not measured here, and the rows above are means over this report's sequences, which are others. Compare them with a row of this report only for a run on those BoBoT sequences.\n"
        );
        let _ = writeln!(md, "## Per sequence (mean IoU %)\n");
        per_sequence(&mut md, runs, &trackers, &sequences);
        let _ = writeln!(
            md,
            "\n![success](success.png)\n\n![precision](precision.png)\n"
        );
        // success and precision curves, averaged over sequences and seeds
        success_and_precision(dir, runs, &trackers, "", "OTB")?;
        overlap_plots(&mut md, dir, runs, &trackers, &sequences)?;
    }
    for (name, runs) in robustness {
        let (trackers, sequences) = trackers_and_sequences(runs);
        let key = safe(&name.to_lowercase());
        let _ = writeln!(
            md,
            "## {name}\n\nOTB's {name}: the frames of a sequence's {name} runs pooled (one row per tracker, sequence and seed); docs/protocols.md defines the runs.\n"
        );
        overall_rows(&mut md, runs, &trackers);
        let _ = writeln!(md, "\n### {name} per sequence (mean IoU %)\n");
        per_sequence(&mut md, runs, &trackers, &sequences);
        let _ = writeln!(
            md,
            "\n![success {name}](success_{key}.png)\n\n![precision {name}](precision_{key}.png)\n"
        );
        success_and_precision(
            dir,
            runs,
            &trackers,
            &format!("_{key}"),
            &format!("OTB {name}"),
        )?;
    }
    let p = dir.join("report.md");
    std::fs::write(&p, md).map_err(|e| Error::io(&p, e))
}

/// The per-frame overlap plot of every sequence (the paper's Fig. 3): each tracker's first
/// run, `overlap_<sequence>.png`, linked from `md`.
fn overlap_plots(
    md: &mut String,
    dir: &Path,
    runs: &[ReportRun],
    trackers: &[String],
    sequences: &[String],
) -> Result<()> {
    let _ = writeln!(md, "## Overlap per frame (the paper's Fig. 3)\n");
    for s in sequences {
        let mut curves = Vec::new();
        let mut n_max = 1usize;
        for t in trackers {
            // first seed's run: a per-frame curve is one run
            if let Some(r) = by(runs, t, s).next() {
                let pts: Vec<(f64, f64)> = r
                    .ious()
                    .iter()
                    .enumerate()
                    .filter_map(|(i, v)| v.map(|v| ((i + 1) as f64, 100.0 * v)))
                    .collect();
                n_max = n_max.max(r.boxes.len());
                curves.push((t.clone(), pts));
            }
        }
        let file = format!("overlap_{}.png", safe(s));
        line_chart(
            &dir.join(&file),
            &format!("{s}: overlap per frame"),
            "frame",
            "overlap %",
            n_max as f64,
            100.0,
            &curves,
        )?;
        let _ = writeln!(md, "![{s}]({file})\n");
    }
    Ok(())
}

/// Per-sequence scores of many runs keyed by tracker (for tests and callers).
pub fn group_by_tracker(runs: &[ReportRun]) -> BTreeMap<String, Vec<Scores>> {
    let mut m: BTreeMap<String, Vec<Scores>> = BTreeMap::new();
    for r in runs {
        m.entry(r.tracker.clone()).or_default().push(r.scores);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::metrics::score;

    #[test]
    fn report_files_are_written_and_not_empty() {
        let gt: Vec<Option<BBox>> = (0..20)
            .map(|i| {
                if i == 5 {
                    None
                } else {
                    Some(BBox::new(i as f32, 10.0, 20.0, 20.0))
                }
            })
            .collect();
        let good: Vec<BBox> = gt
            .iter()
            .map(|g| g.unwrap_or(BBox::new(0.0, 0.0, 1.0, 1.0)))
            .collect();
        let bad: Vec<BBox> = (0..20)
            .map(|i| BBox::new(2.0 * i as f32, 10.0, 20.0, 20.0))
            .collect();
        let mk = |t: &str, b: &Vec<BBox>| ReportRun {
            tracker: t.into(),
            sequence: "s1".into(),
            groundtruth: gt.clone(),
            boxes: b.clone(),
            scores: score(&gt, &b.iter().map(|x| Some(*x)).collect::<Vec<_>>(), b),
        };
        let runs = vec![mk("ours", &good), mk("other", &bad)];
        let d = tempfile::tempdir().unwrap();
        write_report(d.path(), &runs).unwrap();
        let md = std::fs::read_to_string(d.path().join("report.md")).unwrap();
        assert!(
            md.contains("| ours | 100.0") && md.contains("overlap_s1.png"),
            "{md}"
        );
        // the other tracker's rows: its box at x = 2i against the truth at x = i (20×20)
        // overlaps (20 − i)·20 of a union 2·400 − (20 − i)·20, IoU (20 − i)/(20 + i), on the
        // 19 visible frames (frame 5 has no truth); its centre is i px off, within 20 px on all
        let ious: Vec<f64> = (0..20)
            .filter(|&i| i != 5)
            .map(|i| (20.0 - i as f64) / (20.0 + i as f64))
            .collect();
        let mean = ious.iter().sum::<f64>() / 19.0;
        let auc = (0..21)
            .map(|k| ious.iter().filter(|&&v| v > k as f64 * 0.05).count() as f64 / 19.0)
            .sum::<f64>()
            / 21.0;
        // BoBoT overlap: frame 5 (no truth, a box reported) scores 0 and counts
        let bobot = ious.iter().sum::<f64>() / 20.0;
        let overall = format!(
            "| other | {:.1} | {:.1} | {auc:.3} | 1.000 | 0 |",
            100.0 * mean,
            100.0 * bobot
        );
        assert!(md.contains(&overall), "no {overall:?} in {md}");
        let per = format!("| s1 | 100.0 | {:.1} |", 100.0 * mean);
        assert!(md.contains(&per), "no {per:?} in {md}");
        for f in ["success.png", "precision.png", "overlap_s1.png"] {
            let img = image::open(d.path().join(f)).unwrap().to_rgb8();
            assert_eq!(img.dimensions(), (800, 500));
            // not blank: some pixels are neither white nor one flat colour
            let distinct = img.pixels().filter(|p| p.0 != [255, 255, 255]).count();
            assert!(
                distinct > 2000,
                "{f} looks empty ({distinct} non-white pixels)"
            );
        }
        assert_eq!(group_by_tracker(&runs).len(), 2);
    }

    /// TRE and SRE sections: their tables and plots, beside OPE's (or without it).
    #[test]
    fn robustness_protocols_get_their_own_plots() {
        let gt: Vec<Option<BBox>> = (0..10)
            .map(|i| Some(BBox::new(i as f32, 10.0, 20.0, 20.0)))
            .collect();
        let boxes: Vec<BBox> = gt.iter().map(|g| g.unwrap()).collect();
        let run = ReportRun {
            tracker: "ours".into(),
            sequence: "s1".into(),
            groundtruth: gt.clone(),
            boxes: boxes.clone(),
            scores: score(&gt, &gt, &boxes),
        };
        let d = tempfile::tempdir().unwrap();
        let rob = vec![
            ("TRE".to_string(), vec![run.clone()]),
            ("SRE".to_string(), vec![run.clone()]),
        ];
        write_report_protocols(d.path(), Some(std::slice::from_ref(&run)), &rob).unwrap();
        let md = std::fs::read_to_string(d.path().join("report.md")).unwrap();
        for s in [
            "## Overall",
            "## TRE",
            "## SRE",
            "success_tre.png",
            "precision_sre.png",
        ] {
            assert!(md.contains(s), "{s} missing: {md}");
        }
        for f in [
            "success.png",
            "success_tre.png",
            "precision_tre.png",
            "success_sre.png",
        ] {
            assert!(d.path().join(f).is_file(), "{f}");
        }
        // TRE alone: no OPE section, no OPE plots
        let d = tempfile::tempdir().unwrap();
        write_report_protocols(d.path(), None, &rob[..1]).unwrap();
        let md = std::fs::read_to_string(d.path().join("report.md")).unwrap();
        assert!(
            md.contains("## TRE") && !md.contains("## Overall\n"),
            "{md}"
        );
        assert!(!d.path().join("success.png").exists());
        assert!(d.path().join("success_tre.png").is_file());
    }
}
