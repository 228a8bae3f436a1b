//! The subcommands (`eval` in its own module). Each returns the exit code, or an error for `main` to print.

mod eval;

use crate::cli::{Cli, Command, DemoArgs, SynthArgs, TrackArgs, parse_init};
use anyhow::{Context, Result, bail};
use llnf_track::config::TrackerConfig;
use llnf_track::eval::formats::{Sequence, format_box, open_sequence};
use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::runner::{self, FrameSource, RunOptions, RunResult, run as run_seq};
use llnf_track::eval::synth::{self, SCENARIOS};
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use serde_json::json;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

pub fn run(cli: Cli) -> Result<i32> {
    match cli.command {
        Command::Track(a) => track(a),
        Command::Demo(a) => demo(a),
        Command::Synth(a) => synth_cmd(a),
        Command::Eval(a) => eval::eval(a),
        Command::Config(a) => config_cmd(a),
    }
}

fn config_cmd(a: crate::cli::ConfigArgs) -> Result<i32> {
    use llnf_track::config::fields::FIELDS;
    let mut cfg = TrackerConfig::preset(a.preset);
    crate::cli::apply_sets(&mut cfg, &a.set)?;
    cfg.validate()?;
    let rows: Vec<[String; 7]> = FIELDS
        .iter()
        .map(|f| {
            [
                f.stage.to_string(),
                f.name.to_string(),
                f.kind.show((f.get)(&cfg)),
                f.kind.range(),
                f.unit.to_string(),
                f.origin.describe(),
                f.help.to_string(),
            ]
        })
        .collect();
    let mut out = std::io::stdout().lock();
    match write_config(&mut out, &a, &rows) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(0),
        r => r.map(|_| 0).context("cannot write to stdout"),
    }
}

fn write_config(
    out: &mut impl Write,
    a: &crate::cli::ConfigArgs,
    rows: &[[String; 7]],
) -> std::io::Result<()> {
    if a.json {
        let fields: Vec<_> = rows
            .iter()
            .map(|r| {
                json!({"stage": r[0], "name": r[1], "value": r[2], "range": r[3], "unit": r[4],
                       "origin": r[5], "help": r[6]})
            })
            .collect();
        let doc = json!({"preset": a.preset, "fields": fields});
        return writeln!(out, "{}", serde_json::to_string_pretty(&doc)?);
    }
    let width = |k: usize| rows.iter().map(|r| r[k].chars().count()).max().unwrap_or(0);
    let w: Vec<usize> = (0..6).map(width).collect();
    writeln!(
        out,
        "preset {} (`--set FIELD=VALUE` takes the names below)",
        a.preset
    )?;
    let mut stage = "";
    for r in rows {
        if r[0] != stage {
            stage = &r[0];
            writeln!(out, "\n[{stage}]")?;
        }
        writeln!(
            out,
            "  {:<w1$}  {:<w2$}  {:<w3$}  {:<w4$}  {:<w5$}  {}",
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            r[6],
            w1 = w[1],
            w2 = w[2],
            w3 = w[3],
            w4 = w[4],
            w5 = w[5]
        )?;
    }
    Ok(())
}

/// Create (truncate) a file for writing, failing early with the path in the message.
fn create(path: &Path) -> Result<std::fs::File> {
    std::fs::File::create(path).with_context(|| format!("{}: cannot write", path.display()))
}

fn scores_path(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "track".into());
    output.with_file_name(format!("{stem}.scores.csv"))
}

fn write_tracks(
    boxes: &mut dyn Write,
    scores: Option<&mut dyn Write>,
    res: &RunResult,
) -> std::io::Result<()> {
    for t in &res.tracks {
        writeln!(boxes, "{}", format_box(&t.bbox))?;
    }
    if let Some(s) = scores {
        writeln!(s, "frame,found,score")?;
        for (i, t) in res.tracks.iter().enumerate() {
            writeln!(s, "{},{},{:.4}", i + 1, t.found as u8, t.score)?;
        }
    }
    Ok(())
}

/// A progress bar on stderr (indicatif): hidden when stderr is not a terminal or `quiet`.
fn progress_bar(label: &str, total: usize, unit: &str, quiet: bool) -> indicatif::ProgressBar {
    if quiet || !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let pb = if total > 0 {
        indicatif::ProgressBar::new(total as u64)
    } else {
        indicatif::ProgressBar::new_spinner()
    };
    let template = if total > 0 {
        format!("{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} ({{per_sec}}, eta {{eta}})")
    } else {
        format!("{{prefix}} {{pos}} {unit} ({{per_sec}})")
    };
    if let Ok(style) = indicatif::ProgressStyle::with_template(&template) {
        pb.set_style(style.progress_chars("=> "));
    }
    pb.set_prefix(label.to_string());
    pb
}

fn progress_printer(label: String, total: usize, quiet: bool) -> impl FnMut(usize) {
    let pb = progress_bar(&label, total, "frames", quiet);
    move |i| {
        pb.set_position(i as u64);
        if total > 0 && i >= total {
            pb.finish_and_clear();
        }
    }
}

fn track(a: TrackArgs) -> Result<i32> {
    // every flag checked before any input is read
    let cfg = a.tracker.config(a.seed)?;
    let is_y4m = a.seq_dir.as_os_str() == "-"
        || a.seq_dir
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("y4m"));
    let (seq, y4m_source) = if is_y4m {
        let name = if a.seq_dir.as_os_str() == "-" {
            "stdin".to_string()
        } else {
            a.seq_dir.display().to_string()
        };
        let reader: Box<dyn std::io::BufRead + Send> = if a.seq_dir.as_os_str() == "-" {
            Box::new(std::io::BufReader::new(std::io::stdin()))
        } else {
            Box::new(std::io::BufReader::new(
                std::fs::File::open(&a.seq_dir)
                    .with_context(|| format!("{}: cannot open", a.seq_dir.display()))?,
            ))
        };
        let r = llnf_track::frame::Y4mReader::new(reader, &name)?;
        let stem = a
            .seq_dir
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "stdin".into());
        let seq = Sequence {
            name: stem,
            dir: a.seq_dir.clone(),
            frames: Vec::new(),
            groundtruth: Vec::new(),
        };
        let depth = runner::ahead(r.width, r.height);
        (seq, Some(FrameSource::y4m(r, name, depth)))
    } else {
        (open_sequence(&a.seq_dir, a.format)?, None)
    };
    let init = match &a.init {
        Some(s) => parse_init(s)?,
        None => match seq.groundtruth.first() {
            Some(Some(b)) => *b,
            Some(None) => bail!(
                "{}: the first ground-truth line marks the target absent; give --init x,y,w,h",
                seq.dir.join("groundtruth_rect.txt").display()
            ),
            None => bail!(
                "{}: no groundtruth_rect.txt; give the initial box with --init x,y,w,h",
                seq.dir.display()
            ),
        },
    };
    // open every output before the run, so an unwritable path fails at once
    let mut out_file = a.output.as_deref().map(create).transpose()?;
    let scores_p = a
        .scores
        .clone()
        .or_else(|| a.output.as_deref().map(scores_path));
    let mut scores_file = scores_p.as_deref().map(create).transpose()?;
    let mut stats_file = a.stats.as_deref().map(create).transpose()?;
    let n = seq.frames.len();
    let opts = RunOptions {
        backend: a.tracker.backend,
        strict: a.strict,
        quiet: a.tracker.quiet,
    };
    let source = match y4m_source {
        Some(s) => s,
        None => FrameSource::disk(
            seq.frames.clone(),
            runner::ahead_of(seq.frames.first().map(|p| p.as_path())),
        ),
    };
    let res = run_seq(
        &cfg,
        init,
        source,
        opts,
        progress_printer(seq.name.clone(), n, a.tracker.quiet),
    )?;
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    let boxes: &mut dyn Write = match out_file.as_mut() {
        Some(f) => f,
        None => &mut lock,
    };
    write_tracks(
        boxes,
        scores_file.as_mut().map(|f| f as &mut dyn Write),
        &res,
    )
    .context("writing the results")?;
    if let Some(dir) = &a.render {
        if seq.frames.is_empty() {
            eprintln!(
                "llnf-track: warning: --render needs an image folder (a Y4M stream is not read twice); skipped"
            );
        } else {
            render_run(
                dir,
                "contact_sheet.png",
                &mut |i| seq.frames.get(i).and_then(|p| Frame::load(p).ok()),
                &res,
                &seq.groundtruth,
                true,
            )?;
        }
    }
    let gt_scores = (!seq.groundtruth.is_empty())
        .then(|| score(&seq.groundtruth, &res.reported(), &res.boxes()));
    if let Some(f) = stats_file.as_mut() {
        let mut v = stats_json(&res, &cfg);
        if let Some(s) = gt_scores {
            v["mean_iou"] = json!(s.mean_iou);
            v["auc"] = json!(s.auc);
            v["precision_20px"] = json!(s.precision_20px);
        }
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --stats")?;
        writeln!(f)?;
    }
    if !a.tracker.quiet {
        let lost = res.tracks.iter().filter(|t| !t.found).count();
        let mut line = format!(
            "{}: {} frames, {} not found, init {:.1} ms, tracker {:.0} fps, e2e {:.0} fps ({})",
            seq.name,
            res.tracks.len(),
            lost,
            res.init_ms,
            res.tracker_fps(),
            res.e2e_fps(),
            res.backend
        );
        if let Some(s) = gt_scores {
            line += &format!(
                ", mean IoU {:.1} %, AUC {:.3}, P@20 {:.3}",
                100.0 * s.mean_iou,
                s.auc,
                s.precision_20px
            );
        }
        eprintln!("{line}");
    }
    if !res.bad_frames.is_empty() {
        eprintln!(
            "llnf-track: {} frame(s) could not be used (see the warnings above); their boxes were held",
            res.bad_frames.len()
        );
        return Ok(1);
    }
    Ok(0)
}

/// Peak resident memory of this process (Linux: VmHWM), in MiB; `None` elsewhere.
fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Write annotated frames (when `every_frame`) and a contact sheet of 12 frames.
fn render_run(
    dir: &Path,
    sheet_name: &str,
    frames: &mut dyn FnMut(usize) -> Option<Frame>,
    res: &RunResult,
    gt: &[Option<BBox>],
    every_frame: bool,
) -> Result<()> {
    use llnf_track::eval::render::{ContactSheet, annotate};
    std::fs::create_dir_all(dir)
        .with_context(|| format!("{}: cannot create --render folder", dir.display()))?;
    let n = res.tracks.len();
    let pick: Vec<usize> = (0..12).map(|k| k * (n.max(1) - 1) / 11).collect();
    let mut sheet = ContactSheet::new();
    for (i, t) in res.tracks.iter().enumerate() {
        if !every_frame && !pick.contains(&i) {
            continue;
        }
        let Some(f) = frames(i) else { continue };
        let a = annotate(&f, &t.bbox, t.found, gt.get(i).copied().flatten().as_ref());
        if every_frame {
            a.save(&dir.join(format!("{:04}.png", i + 1)))?;
        }
        if pick.contains(&i) {
            sheet.push(&a, if f.width > 640 { 4 } else { 2 });
        }
    }
    sheet.save(&dir.join(sheet_name))?;
    Ok(())
}

fn stats_json(res: &RunResult, cfg: &TrackerConfig) -> serde_json::Value {
    json!({
        "frames": res.tracks.len(),
        "backend": res.backend,
        "adapter": res.adapter,
        "init_ms": res.init_ms,
        "tracker_fps": res.tracker_fps(),
        "decode_fps": res.decode_fps(),
        "e2e_fps": res.e2e_fps(),
        "preset": cfg.preset,
        "clusterer": cfg.clusterer,
        "seed": cfg.seed,
        "rules": res.rules,
        "not_found": res.tracks.iter().filter(|t| !t.found).count(),
        "peak_rss_mb": peak_rss_mb(),
        "bad_frames": res.bad_frames,
    })
}

fn scenarios(name: &str) -> Result<Vec<&'static str>> {
    if name == "all" {
        return Ok(SCENARIOS.to_vec());
    }
    match SCENARIOS.iter().find(|s| **s == name) {
        Some(s) => Ok(vec![*s]),
        None => bail!(
            "--scenario {name:?}: unknown; one of all, {}",
            SCENARIOS.join(", ")
        ),
    }
}

fn demo(a: DemoArgs) -> Result<i32> {
    let cfg = a.tracker.config(a.seed)?;
    println!(
        "llnf-track demo: synthetic set (seed {}), preset {}, clusterer {}",
        a.seed, cfg.preset, cfg.clusterer
    );
    println!(
        "{:<14} {:>8} {:>7} {:>7} {:>6} {:>9} {:>9}",
        "sequence", "meanIoU%", "AUC", "P@20", "fails", "init ms", "trk fps"
    );
    let mut all = Vec::new();
    for (k, name) in scenarios(&a.scenario)?.into_iter().enumerate() {
        let s = synth::generate(name, a.seed).expect("known scenario");
        let init = s.groundtruth[0].expect("synthetic sequences start visible");
        let opts = RunOptions {
            backend: a.tracker.backend,
            strict: true,
            // the backend note once, not per sequence
            quiet: a.tracker.quiet || k > 0,
        };
        let res = run_seq(&cfg, init, FrameSource::memory(&s.frames), opts, |_| {})?;
        let sc = score(&s.groundtruth, &res.reported(), &res.boxes());
        println!(
            "{:<14} {:>8.1} {:>7.3} {:>7.3} {:>6} {:>9.1} {:>9.0}",
            name,
            100.0 * sc.mean_iou,
            sc.auc,
            sc.precision_20px,
            sc.failures,
            res.init_ms,
            res.tracker_fps()
        );
        all.push(sc);
    }
    let m = mean_scores(&all);
    println!(
        "{:<14} {:>8.1} {:>7.3} {:>7.3} {:>6}",
        "mean",
        100.0 * m.mean_iou,
        m.auc,
        m.precision_20px,
        m.failures
    );
    Ok(0)
}

fn synth_cmd(a: SynthArgs) -> Result<i32> {
    for name in scenarios(&a.scenario)? {
        let s = synth::generate(name, a.seed).expect("known scenario");
        s.write_otb(&a.out)?;
        eprintln!("wrote {}", a.out.join(name).display());
    }
    Ok(0)
}

fn mean_scores(v: &[Scores]) -> Scores {
    let n = v.len().max(1) as f64;
    Scores {
        mean_iou: v.iter().map(|s| s.mean_iou).sum::<f64>() / n,
        auc: v.iter().map(|s| s.auc).sum::<f64>() / n,
        precision_20px: v.iter().map(|s| s.precision_20px).sum::<f64>() / n,
        failures: v.iter().map(|s| s.failures).sum(),
        bobot: v.iter().map(|s| s.bobot).sum::<f64>() / n,
        visible: v.iter().map(|s| s.visible).sum(),
        lost_recall: llnf_track::eval::metrics::mean_defined(v.iter().map(|s| s.lost_recall)),
        false_lost: llnf_track::eval::metrics::mean_defined(v.iter().map(|s| s.false_lost)),
    }
}
