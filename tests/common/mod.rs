//! Helpers shared by the integration tests: GPU and data gates that print SKIP, or fail
//! when `LLNF_REQUIRE_GPU=1` / `LLNF_REQUIRE_DATA=1` (CI sets both).
#![allow(dead_code)]

use llnf_track::evaluator::gpu::{AdapterChoice, GpuEvaluator};
use std::path::{Path, PathBuf};

fn required(var: &str) -> bool {
    std::env::var(var).map(|v| v == "1").unwrap_or(false)
}

/// The `llnf-track` binary of this build, with `XDG_RUNTIME_DIR` set (the Vulkan loader's
/// warning would fill the logs).
pub fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_llnf-track"));
    c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    c
}

/// A GPU evaluator on any adapter (lavapipe included), or `None` after printing SKIP.
pub fn gpu(test: &str) -> Option<GpuEvaluator> {
    match GpuEvaluator::new(AdapterChoice::Any) {
        Ok(g) => Some(g),
        Err(e) if required("LLNF_REQUIRE_GPU") => panic!("LLNF_REQUIRE_GPU=1 but no GPU: {e}"),
        Err(e) => {
            eprintln!("SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

/// A GPU context on any adapter (for batches, `MultiTracker`), gated as [`gpu`].
pub fn gpu_context(test: &str) -> Option<llnf_track::evaluator::gpu::GpuContext> {
    match llnf_track::evaluator::gpu::GpuContext::new(AdapterChoice::Any) {
        Ok(c) => Some(c),
        Err(e) if required("LLNF_REQUIRE_GPU") => panic!("LLNF_REQUIRE_GPU=1 but no GPU: {e}"),
        Err(e) => {
            eprintln!("SKIP {test}: no GPU adapter ({e})");
            None
        }
    }
}

/// `../shared/data/otb/Crossing`, or `None` after printing SKIP.
pub fn crossing(test: &str) -> Option<PathBuf> {
    otb("Crossing", test)
}

/// `../shared/data/otb/<name>`, or `None` after printing SKIP.
pub fn otb(name: &str, test: &str) -> Option<PathBuf> {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../shared/data/otb")
        .join(name);
    if p.join("img").is_dir() {
        Some(p)
    } else if required("LLNF_REQUIRE_DATA") {
        panic!("LLNF_REQUIRE_DATA=1 but {} is missing", p.display());
    } else {
        eprintln!("SKIP {test}: {} not found", p.display());
        None
    }
}

/// A small OTB sequence written from the synthetic generator (`frames` of the smooth scene, seed 1).
pub fn write_seq(dir: &Path, frames: usize) -> PathBuf {
    write_scene(dir, "seq", "smooth", 1, frames)
}

/// `dir/name`: an OTB sequence of the first `frames` frames of synthetic scene `scene`
/// drawn with `seed`. Sequences of one corpus that differ (another scene, seed or length
/// each) make a result given to the wrong sequence change its numbers.
pub fn write_scene(dir: &Path, name: &str, scene: &str, seed: u64, frames: usize) -> PathBuf {
    let s = llnf_track::eval::synth::generate(scene, seed).unwrap();
    let seq = dir.join(name);
    std::fs::create_dir_all(seq.join("img")).unwrap();
    let mut gt = String::new();
    for i in 0..frames {
        s.frames[i]
            .save(&seq.join("img").join(format!("{:04}.png", i + 1)))
            .unwrap();
        gt += &llnf_track::eval::formats::format_box(&s.groundtruth[i].unwrap());
        gt += "\n";
    }
    std::fs::write(seq.join("groundtruth_rect.txt"), gt).unwrap();
    seq
}

/// `llnf-track ARGS`, waited for.
pub fn run(args: &[&str]) -> std::process::Output {
    bin().args(args).output().unwrap()
}

pub fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The error line: the last line starting with "llnf-track: error" (ours) or "error:"
/// (clap's usage errors).
pub fn error_line(o: &std::process::Output) -> String {
    stderr(o)
        .lines()
        .rfind(|l| l.starts_with("llnf-track: error") || l.starts_with("error:"))
        .unwrap_or_default()
        .to_string()
}

/// Exit code `code`, an error line naming `needle`, no panic.
pub fn assert_error(o: &std::process::Output, code: i32, needle: &str) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
    let line = error_line(o);
    assert!(
        line.contains(needle),
        "error line {line:?} should name {needle:?}; stderr: {}",
        stderr(o)
    );
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

/// A JSON file, parsed.
pub fn json(p: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap())
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The `x,y,w,h` lines of a box file (OTB, 1-based), as numbers.
pub fn boxes_of(p: &Path) -> Vec<[f64; 4]> {
    std::fs::read_to_string(p)
        .unwrap()
        .lines()
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            [v[0], v[1], v[2], v[3]]
        })
        .collect()
}

/// The overlap of two `x,y,w,h` boxes, written out here (not the library's) so that the
/// tests compute the expected scores independently.
pub fn iou(a: [f64; 4], b: [f64; 4]) -> f64 {
    let w = (a[0] + a[2]).min(b[0] + b[2]) - a[0].max(b[0]);
    let h = (a[1] + a[3]).min(b[1] + b[3]) - a[1].max(b[1]);
    let i = w.max(0.0) * h.max(0.0);
    let u = a[2] * a[3] + b[2] * b[3] - i;
    if u > 0.0 { i / u } else { 0.0 }
}

/// The OTB scores of `pred` against `gt` (every frame visible), from their definitions:
/// (mean IoU, success AUC over the 21 thresholds 0, 0.05, …, 1, precision at 20 px, failures).
pub fn expected_scores(gt: &[[f64; 4]], pred: &[[f64; 4]]) -> (f64, f64, f64, usize) {
    let n = gt.len().min(pred.len());
    let ious: Vec<f64> = (0..n).map(|i| iou(gt[i], pred[i])).collect();
    let mean = ious.iter().sum::<f64>() / n as f64;
    let auc = (0..21)
        .map(|k| ious.iter().filter(|&&x| x > k as f64 * 0.05).count() as f64 / n as f64)
        .sum::<f64>()
        / 21.0;
    let centre = |b: [f64; 4]| (b[0] + b[2] / 2.0, b[1] + b[3] / 2.0);
    let p20 = (0..n)
        .filter(|&i| {
            let (a, b) = (centre(gt[i]), centre(pred[i]));
            (a.0 - b.0).hypot(a.1 - b.1) <= 20.0
        })
        .count() as f64
        / n as f64;
    let failures = ious.iter().filter(|&&x| x == 0.0).count();
    (mean, auc, p20, failures)
}

/// Whether ffmpeg is on PATH; without it prints SKIP, or fails when `LLNF_REQUIRE_FFMPEG=1`.
pub fn ffmpeg(test: &str) -> bool {
    if std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok()
    {
        return true;
    }
    if required("LLNF_REQUIRE_FFMPEG") {
        panic!("LLNF_REQUIRE_FFMPEG=1 but ffmpeg is not on PATH");
    }
    eprintln!("SKIP {test}: no ffmpeg on PATH");
    false
}

/// ffmpeg's standard output for `args` (no stdin, errors only on stderr); a failed run
/// fails the test with ffmpeg's message.
pub fn ffmpeg_output(args: &[&str]) -> Vec<u8> {
    let o = std::process::Command::new("ffmpeg")
        .args(["-nostdin", "-loglevel", "error"])
        .args(args)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "ffmpeg {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o.stdout
}

/// `seq`'s frames encoded by ffmpeg as `clip` (MPEG-4, near lossless).
pub fn encode(seq: &Path, clip: &Path) {
    let pngs = seq.join("img/%04d.png");
    ffmpeg_output(&[
        "-y",
        "-framerate",
        "25",
        "-i",
        pngs.to_str().unwrap(),
        "-c:v",
        "mpeg4",
        "-q:v",
        "2",
        "-pix_fmt",
        "yuv420p",
        clip.to_str().unwrap(),
    ]);
}
