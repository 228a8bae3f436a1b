//! `llnf-track track`: one sequence (a folder, a video or Y4M file, a Y4M stream), boxes,
//! scores, stats and renders. (`track --targets` is `targets.rs`; `commands/mod.rs`
//! chooses, and holds what both use.)

use super::{Outputs, open_input, progress_printer, write_tracks};
use crate::cli::{TrackArgs, parse_init};
use anyhow::{Context, Result, bail};
use llnf_track::config::TrackerConfig;
use llnf_track::eval::formats::Sequence;
use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::runner::{self, RunOptions, RunResult};
use llnf_track::frame::Frame;
use llnf_track::geometry::BBox;
use serde_json::json;
use std::io::Write;
use std::path::Path;

pub(super) fn track(a: TrackArgs) -> Result<i32> {
    if a.jobs.is_some() {
        crate::usage!("--jobs spreads the targets of --targets over threads: give --targets FILE");
    }
    // every flag checked before any input is read
    let cfg = a.tracker.config(a.seed)?;
    let (seq, source) = open_input(&a)?;
    let init = initial_box(&a, &seq)?;
    // open every output before the run, so an unwritable path fails at once
    let mut outs = Outputs::open(&a)?;
    let opts = RunOptions {
        backend: a.tracker.shared.backend,
        strict: a.strict,
        quiet: a.tracker.shared.quiet,
    };
    let (res, failed) = runner::run_partial(
        &cfg,
        init,
        source,
        opts,
        progress_printer(seq.name.clone(), seq.frames.len(), a.tracker.shared.quiet),
    );
    if let Some(e) = failed.as_ref().filter(|_| res.tracks.is_empty()) {
        outs.discard();
        if let (llnf_track::Error::InitBox { reason, .. }, Some(init)) = (e, &a.init) {
            bail!("--init {init}: {reason}");
        }
        return Err(failed.expect("checked").into());
    }
    write_outputs(&a, &seq, &cfg, &res, &mut outs)?;
    if let Some(e) = failed {
        // --strict (or a failure mid-run): the boxes up to here are written
        return Err(anyhow::Error::new(e).context(format!(
            "stopped after {} frame(s); their boxes were written",
            res.tracks.len()
        )));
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

/// `--init`, else the first ground-truth box, else an error saying which to give.
fn initial_box(a: &TrackArgs, seq: &Sequence) -> Result<BBox> {
    Ok(match &a.init {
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
    })
}

/// The boxes and scores (stdout or files), the renders, the stats, and the summary line.
fn write_outputs(
    a: &TrackArgs,
    seq: &Sequence,
    cfg: &TrackerConfig,
    res: &RunResult,
    outs: &mut Outputs,
) -> Result<()> {
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    let boxes: &mut dyn Write = match outs.boxes.as_mut() {
        Some(f) => f,
        None => &mut lock,
    };
    write_tracks(
        boxes,
        outs.scores.as_mut().map(|f| f as &mut dyn Write),
        res,
    )
    .context("writing the results")?;
    if let Some(dir) = &a.render {
        if seq.frames.is_empty() {
            eprintln!(
                "llnf-track: warning: --render needs an image folder (a Y4M stream is not read twice); skipped"
            );
        } else {
            render_run(
                &dir.join("contact_sheet.png"),
                Some(dir),
                &mut |i| seq.frames.get(i).and_then(|p| Frame::load(p).ok()),
                res,
                &seq.groundtruth,
            )?;
        }
    }
    let gt_scores = (!seq.groundtruth.is_empty())
        .then(|| score(&seq.groundtruth, &res.reported(), &res.boxes()));
    if let Some(f) = outs.stats.as_mut() {
        let mut v = stats_json(res, cfg);
        if let Some(s) = gt_scores {
            v["mean_iou"] = json!(s.mean_iou);
            v["auc"] = json!(s.auc);
            v["precision_20px"] = json!(s.precision_20px);
        }
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --stats")?;
        writeln!(f)?;
    }
    if !a.tracker.shared.quiet {
        eprintln!("{}", summary_line(&seq.name, res, gt_scores));
    }
    Ok(())
}

/// `NAME: N frames, … fps (backend)[, mean IoU …]`, the line `track` ends with.
fn summary_line(name: &str, res: &RunResult, gt: Option<Scores>) -> String {
    let lost = res.tracks.iter().filter(|t| !t.found).count();
    let mut line = format!(
        "{}: {} frames, {} not found, init {:.1} ms, tracker {:.0} fps, e2e {:.0} fps ({})",
        name,
        res.tracks.len(),
        lost,
        res.init_ms,
        res.tracker_fps(),
        res.e2e_fps(),
        res.backend
    );
    if let Some(s) = gt {
        line += &format!(
            ", mean IoU {:.1} %, AUC {:.3}, P@20 {:.3}",
            100.0 * s.mean_iou,
            s.auc,
            s.precision_20px
        );
    }
    line
}

/// Peak resident memory of this process (Linux: VmHWM), in MiB; `None` elsewhere.
fn peak_rss_mb() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Write a contact sheet of 12 frames to `sheet`, and every annotated frame as
/// `frames_dir/NNNN.png` when there is one.
pub(super) fn render_run(
    sheet: &Path,
    frames_dir: Option<&Path>,
    frames: &mut dyn FnMut(usize) -> Option<Frame>,
    res: &RunResult,
    gt: &[Option<BBox>],
) -> Result<()> {
    use llnf_track::eval::render::{ContactSheet, annotate};
    for d in [sheet.parent(), frames_dir].into_iter().flatten() {
        std::fs::create_dir_all(d)
            .with_context(|| format!("{}: cannot create --render folder", d.display()))?;
    }
    let every_frame = frames_dir.is_some();
    let sheet_path = sheet;
    let n = res.tracks.len();
    let pick: Vec<usize> = (0..12).map(|k| k * (n.max(1) - 1) / 11).collect();
    let mut contact = ContactSheet::new();
    for (i, t) in res.tracks.iter().enumerate() {
        if !every_frame && !pick.contains(&i) {
            continue;
        }
        let Some(f) = frames(i) else { continue };
        let a = annotate(&f, &t.bbox, t.found, gt.get(i).copied().flatten().as_ref());
        if let Some(dir) = frames_dir {
            a.save(&dir.join(format!("{:04}.png", i + 1)))?;
        }
        if pick.contains(&i) {
            contact.push(&a, if f.width > 640 { 4 } else { 2 }, i + 1, t.found);
        }
    }
    contact.save(sheet_path)?;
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
        "clusterer": cfg.clustering.clusterer,
        "seed": cfg.seed,
        "rules": res.rules,
        "not_found": res.tracks.iter().filter(|t| !t.found).count(),
        "peak_rss_mb": peak_rss_mb(),
        "bad_frames": res.bad_frames,
    })
}
