//! `llnf-track track SEQ --targets FILE`: many targets in one pass over the video through a
//! [`MultiTracker`] (each frame decoded once; on a GPU one dispatch per frame for all
//! targets), MOTChallenge CSV out.

use super::{Outputs, open_input, progress_printer};
use crate::cli::TrackArgs;
use anyhow::{Context, Result};
use llnf_track::eval::formats::format_box;
use llnf_track::multi::{
    MultiBackend, MultiTracker, TargetFailure, TargetSpec, TargetTrack, derive_seed, parse_targets,
};
use llnf_track::{Error, TrackerConfig};
use serde_json::json;
use std::io::Write;
use std::path::Path;
use std::time::Instant;

/// One MOTChallenge row: `frame,id,x,y,w,h,conf,-1,-1,-1` (frame and box 1-based).
pub fn mot_row(t: &TargetTrack) -> String {
    format!(
        "{},{},{},{:.4},-1,-1,-1",
        t.frame + 1,
        t.id,
        format_box(&t.track.bbox),
        t.track.score
    )
}

/// What the pass over the frames counted, for the stats and the exit code.
#[derive(Default)]
struct Pass {
    decode_secs: f64,
    bad_frames: usize,
    wall_secs: f64,
}

pub(super) fn track_targets(a: TrackArgs) -> Result<i32> {
    let path = a.targets.clone().expect("called with --targets");
    let cfg = a.tracker.config(a.seed)?;
    let threads = super::threads(a.jobs);
    let specs = read_specs(&path)?;
    let (seq, mut source) = open_input(&a)?;
    let quiet = a.tracker.shared.quiet;
    let backend = MultiBackend::create(a.tracker.shared.backend, threads, quiet)?;
    let n_targets = specs.len();
    let mut mt = MultiTracker::new(cfg.clone(), specs, backend)
        .map_err(|e| anyhow::anyhow!("--targets {}: {e}", path.display()))?;
    if !quiet {
        eprintln!(
            "llnf-track: {} target(s) on {}{}",
            n_targets,
            mt.backend_name(),
            mt.adapter().map(|a| format!(" ({a})")).unwrap_or_default()
        );
    }
    // every output opened before the run, so an unwritable path fails at once
    let mut outs = Outputs::open(&a)?;
    let mut progress = progress_printer(seq.name.clone(), seq.frames.len(), quiet);
    let pass = match run_frames(&a, &path, &mut mt, &mut source, &mut outs, &mut progress) {
        Ok(p) => p,
        Err(e) if mt.frame_index() == 0 => {
            // nothing was tracked: no empty output files left behind
            outs.discard();
            return Err(e);
        }
        Err(e) => return Err(e),
    };
    let frames = mt.frame_index();
    let never: Vec<TargetSpec> = mt.waiting().copied().collect();
    for t in &never {
        eprintln!(
            "llnf-track: error: --targets {} line {}: target {} starts on frame {}, but the sequence has {frames} frame(s)",
            path.display(),
            t.line,
            t.id,
            t.start + 1
        );
    }
    if let Some(f) = outs.stats.as_mut() {
        let v = stats_json(&mt, &cfg, &pass, &never, threads);
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --stats")?;
        writeln!(f)?;
    }
    if !quiet {
        eprintln!("{}", summary_line(&seq.name, &mt, &pass));
    }
    let clean = mt.failures().is_empty() && never.is_empty() && pass.bad_frames == 0;
    Ok(if clean { 0 } else { 1 })
}

/// The targets file, parsed; its errors are usage errors naming the file and line.
fn read_specs(path: &Path) -> Result<Vec<TargetSpec>> {
    let text = std::fs::read(path).with_context(|| format!("{}: cannot read", path.display()))?;
    match parse_targets(&String::from_utf8_lossy(&text)) {
        Ok(s) => Ok(s),
        Err((0, e)) => crate::usage!("--targets {}: {e}", path.display()),
        Err((line, e)) => crate::usage!("--targets {} line {line}: {e}", path.display()),
    }
}

/// Every frame through the tracker, its rows and scores written as it comes. An error
/// before the first frame was tracked leaves `mt.frame_index() == 0` (the caller then
/// discards the outputs).
fn run_frames(
    a: &TrackArgs,
    path: &Path,
    mt: &mut MultiTracker,
    source: &mut llnf_track::eval::runner::FrameSource,
    outs: &mut Outputs,
    progress: &mut impl FnMut(usize),
) -> Result<Pass> {
    let wall = Instant::now();
    let mut pass = Pass::default();
    let stdout = std::io::stdout();
    let mut lock = stdout.lock();
    let rows: &mut dyn Write = match outs.boxes.as_mut() {
        Some(f) => f,
        None => &mut lock,
    };
    let mut rows = std::io::BufWriter::new(rows);
    if let Some(f) = outs.scores.as_mut() {
        writeln!(f, "frame,id,found,score")?;
    }
    // the frame's tracks, one buffer for the whole run: an unusable frame holds them
    let (mut reported, mut tracks, mut size) = (0usize, Vec::<TargetTrack>::new(), None);
    while let Some(d) = source.next_frame() {
        pass.decode_secs += d.decode_secs;
        let index = d.index;
        let frame = match size {
            None => d.frame,
            Some(sz) => d.into_frame(sz),
        };
        match frame {
            Ok(f) => {
                size.get_or_insert((f.width, f.height));
                tracks.clear();
                tracks.extend_from_slice(mt.step(&f)?);
            }
            Err(e) if mt.frame_index() == 0 => return Err(e.into()),
            Err(e) if a.strict => {
                return Err(anyhow::Error::new(e).context(format!(
                    "stopped after {} frame(s); their rows were written",
                    mt.frame_index()
                )));
            }
            Err(e) => {
                pass.bad_frames += 1;
                hold_frame(mt, &e, index, &mut tracks)
            }
        }
        for f in mt.failures().iter().skip(reported) {
            eprintln!(
                "llnf-track: error: --targets {} line {}: target {}: {} (the other targets go on)",
                path.display(),
                f.spec.line,
                f.spec.id,
                failure_reason(f)
            );
        }
        reported = mt.failures().len();
        write_rows(&mut rows, outs.scores.as_mut(), &tracks)?;
        progress(index + 1);
    }
    rows.flush().context("writing the rows")?;
    pass.wall_secs = wall.elapsed().as_secs_f64();
    Ok(pass)
}

/// An unusable frame: every live target holds its last box, not found (the targets starting
/// on it cannot start: they are told with the failures).
fn hold_frame(mt: &mut MultiTracker, e: &Error, index: usize, last: &mut [TargetTrack]) {
    eprintln!("llnf-track: warning: {e}; holding the last boxes for this frame");
    mt.skip_frame();
    for t in last {
        t.frame = index;
        t.track.found = false;
    }
}

/// Why a target failed, its box in the file's own 1-based coordinates.
fn failure_reason(f: &TargetFailure) -> String {
    match &f.error {
        Error::InitBox { reason, .. } => format!("box {}: {reason}", format_box(&f.spec.bbox)),
        e => e.to_string(),
    }
}

/// A frame's MOTChallenge rows, and its `frame,id,found,score` lines when there is a file.
fn write_rows(
    rows: &mut impl Write,
    scores: Option<&mut std::fs::File>,
    tracks: &[TargetTrack],
) -> Result<()> {
    for t in tracks {
        writeln!(rows, "{}", mot_row(t)).context("writing the rows")?;
    }
    if let Some(f) = scores {
        for t in tracks {
            writeln!(
                f,
                "{},{},{},{:.4}",
                t.frame + 1,
                t.id,
                t.track.found as u8,
                t.track.score
            )?;
        }
    }
    Ok(())
}

/// Milliseconds per frame of `secs` over the run's frames.
fn per_frame_ms(mt: &MultiTracker, secs: f64) -> f64 {
    1e3 * secs / mt.frame_index().max(1) as f64
}

/// Target updates per second of `step`.
fn updates_per_s(mt: &MultiTracker) -> f64 {
    let tm = mt.timing();
    if tm.step_secs > 0.0 {
        tm.target_updates as f64 / tm.step_secs
    } else {
        0.0
    }
}

fn stats_json(
    mt: &MultiTracker,
    cfg: &TrackerConfig,
    pass: &Pass,
    never: &[TargetSpec],
    threads: usize,
) -> serde_json::Value {
    let tm = mt.timing();
    let per = |s: f64| per_frame_ms(mt, s);
    let rest = (tm.step_secs - tm.evaluate_secs).max(0.0);
    let failed: Vec<_> = mt
        .failures()
        .iter()
        .map(|f| json!({"id": f.spec.id, "line": f.spec.line, "frame": f.frame + 1, "error": f.error.to_string()}))
        .chain(never.iter().map(|t| json!({"id": t.id, "line": t.line, "frame": t.start + 1, "error": "the start frame is past the sequence's end"})))
        .collect();
    json!({
        "targets": mt.targets().count(),
        "frames": mt.frame_index(),
        "target_updates": tm.target_updates,
        "target_inits": tm.target_inits,
        "target_updates_per_s": updates_per_s(mt),
        "per_frame_ms": {"decode": per(pass.decode_secs), "features_llnf": per(tm.evaluate_secs), "rest": per(rest)},
        "wall_secs": pass.wall_secs,
        "backend": mt.backend_name(),
        "adapter": mt.adapter(),
        "threads": threads,
        "gpu_dispatches": tm.gpu_dispatches,
        "preset": cfg.preset,
        "seed": cfg.seed,
        "bad_frames": pass.bad_frames,
        "failed_targets": failed,
        // each target's seed: `track --seed S` on its start box gives its boxes alone
        "target_seeds": mt.targets().map(|t| (t.id.to_string(), json!(derive_seed(cfg.seed, t.id)))).collect::<serde_json::Map<_, _>>(),
    })
}

/// The line `track --targets` ends with: targets, frames, speed, and where the time went.
fn summary_line(name: &str, mt: &MultiTracker, pass: &Pass) -> String {
    let tm = mt.timing();
    let rest = (tm.step_secs - tm.evaluate_secs).max(0.0);
    format!(
        "{}: {} target(s), {} frames, {:.0} target updates/s ({}), per frame: decode {:.2} ms, features+LLNF {:.2} ms, rest {:.2} ms",
        name,
        mt.targets().count(),
        mt.frame_index(),
        updates_per_s(mt),
        mt.backend_name(),
        per_frame_ms(mt, pass.decode_secs),
        per_frame_ms(mt, tm.evaluate_secs),
        per_frame_ms(mt, rest)
    )
}
