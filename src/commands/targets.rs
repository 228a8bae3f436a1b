//! `llnf-track track SEQ --targets FILE`: many targets in one pass over the video through a
//! [`MultiTracker`] (each frame decoded once; on a GPU one dispatch per frame for all
//! targets), MOTChallenge CSV out.

use super::track::open_input;
use super::{Outputs, progress_printer};
use crate::cli::TrackArgs;
use anyhow::{Context, Result};
use llnf_track::multi::{MultiBackend, MultiTracker, TargetTrack, parse_targets};
use serde_json::json;
use std::io::Write;
use std::time::Instant;

/// One MOTChallenge row: `frame,id,x,y,w,h,conf,-1,-1,-1` (frame and box 1-based).
pub fn mot_row(t: &TargetTrack) -> String {
    format!(
        "{},{},{},{:.4},-1,-1,-1",
        t.frame + 1,
        t.id,
        llnf_track::eval::formats::format_box(&t.track.bbox),
        t.track.score
    )
}

pub(super) fn track_targets(a: TrackArgs) -> Result<i32> {
    let path = a.targets.clone().expect("called with --targets");
    let cfg = a.tracker.config(a.seed)?;
    let threads = super::threads(a.jobs);
    let text = std::fs::read(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    let text = String::from_utf8_lossy(&text);
    let specs = match parse_targets(&text) {
        Ok(s) => s,
        Err((0, e)) => crate::usage!("--targets {}: {e}", path.display()),
        Err((line, e)) => crate::usage!("--targets {} line {line}: {e}", path.display()),
    };
    let (seq, mut source) = open_input(&a)?;
    let n_frames = seq.frames.len();
    let quiet = a.tracker.quiet;
    let backend = MultiBackend::create(a.tracker.backend, threads, quiet)?;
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
    let wall = Instant::now();
    let mut decode_secs = 0.0;
    let mut bad_frames = 0usize;
    let mut reported = 0usize;
    let mut progress = progress_printer(seq.name.clone(), n_frames, quiet);
    let mut last = Vec::new();
    let mut size = None;
    while let Some(d) = source.next_frame() {
        decode_secs += d.decode_secs;
        let index = d.index;
        let frame = match size {
            None => d.frame.map(|f| (f, None)),
            Some(sz) => d.into_parts(sz),
        };
        let tracks: Vec<TargetTrack> = match frame {
            Ok((f, stats)) => {
                size.get_or_insert((f.width, f.height));
                mt.step(&f, stats)?.to_vec()
            }
            Err(e) if mt.frame_index() == 0 => {
                // nothing was tracked: no empty output files left behind
                drop(rows);
                outs.discard();
                return Err(e.into());
            }
            Err(e) if a.strict => {
                return Err(anyhow::Error::new(e).context(format!(
                    "stopped after {} frame(s); their rows were written",
                    mt.frame_index()
                )));
            }
            Err(e) => {
                // an unusable frame: every live target holds its last box, not found (the
                // targets starting on it cannot start: they are told below)
                eprintln!("llnf-track: warning: {e}; holding the last boxes for this frame");
                bad_frames += 1;
                mt.skip_frame();
                last.iter()
                    .map(|t: &TargetTrack| TargetTrack {
                        frame: index,
                        track: llnf_track::Track {
                            found: false,
                            ..t.track
                        },
                        ..*t
                    })
                    .collect()
            }
        };
        for f in mt.failures().iter().skip(reported) {
            eprintln!(
                "llnf-track: error: --targets {} line {}: target {}: {} (the other targets go on)",
                path.display(),
                f.spec.line,
                f.spec.id,
                f.error
            );
        }
        reported = mt.failures().len();
        for t in &tracks {
            writeln!(rows, "{}", mot_row(t)).context("writing the rows")?;
            if let Some(f) = outs.scores.as_mut() {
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
        last = tracks;
        progress(index + 1);
    }
    rows.flush().context("writing the rows")?;
    drop(rows);
    let frames = mt.frame_index();
    let never: Vec<_> = mt.waiting().copied().collect();
    for t in &never {
        eprintln!(
            "llnf-track: error: --targets {} line {}: target {} starts on frame {}, but the sequence has {frames} frame(s)",
            path.display(),
            t.line,
            t.id,
            t.start + 1
        );
    }
    let tm = mt.timing();
    let per = |s: f64| 1e3 * s / frames.max(1) as f64;
    let rest = (tm.step_secs - tm.evaluate_secs).max(0.0);
    let ups = if tm.step_secs > 0.0 {
        tm.target_updates as f64 / tm.step_secs
    } else {
        0.0
    };
    if let Some(f) = outs.stats.as_mut() {
        let failed: Vec<_> = mt
            .failures()
            .iter()
            .map(|f| json!({"id": f.spec.id, "line": f.spec.line, "frame": f.frame + 1, "error": f.error.to_string()}))
            .chain(never.iter().map(|t| json!({"id": t.id, "line": t.line, "frame": t.start + 1, "error": "the start frame is past the sequence's end"})))
            .collect();
        let v = json!({
            "targets": n_targets,
            "frames": frames,
            "target_updates": tm.target_updates,
            "target_inits": tm.target_inits,
            "target_updates_per_s": ups,
            "per_frame_ms": {"decode": per(decode_secs), "features_llnf": per(tm.evaluate_secs), "rest": per(rest)},
            "wall_secs": wall.elapsed().as_secs_f64(),
            "backend": mt.backend_name(),
            "adapter": mt.adapter(),
            "threads": threads,
            "gpu_dispatches": tm.gpu_dispatches,
            "preset": cfg.preset,
            "seed": cfg.seed,
            "bad_frames": bad_frames,
            "failed_targets": failed,
            // each target's seed: `track --seed S` on its start box gives its boxes alone
            "target_seeds": mt.targets().map(|t| (t.id.to_string(), json!(llnf_track::multi::derive_seed(cfg.seed, t.id)))).collect::<serde_json::Map<_, _>>(),
        });
        serde_json::to_writer_pretty(&mut *f, &v).context("writing --stats")?;
        writeln!(f)?;
    }
    if !quiet {
        eprintln!(
            "{}: {} target(s), {frames} frames, {:.0} target updates/s ({}), per frame: decode {:.2} ms, features+LLNF {:.2} ms, rest {:.2} ms",
            seq.name,
            n_targets,
            ups,
            mt.backend_name(),
            per(decode_secs),
            per(tm.evaluate_secs),
            per(rest)
        );
    }
    Ok(
        if mt.failures().is_empty() && never.is_empty() && bad_frames == 0 {
            0
        } else {
            1
        },
    )
}
