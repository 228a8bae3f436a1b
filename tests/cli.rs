//! The command line's `track`, `demo` and `config`: the main job and the outputs other tools
//! read. `eval`: tests/cli_eval.rs; every bad input as one table: tests/cli_errors.rs.

mod common;

use common::{assert_error, bin, boxes_of, expected_scores, run, stderr, write_seq};
use std::path::Path;
use std::process::Command;

#[test]
fn track_writes_boxes_scores_and_stats() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
    // the ground truth after the first frame moved right by 0…70 px (the track follows the
    // scene's own target): centre errors on both sides of 20 px (22 and 23 px would count
    // at 25 px), overlaps from 1 to 0, so that the scores below have values to get wrong
    let gt_path = seq.join("groundtruth_rect.txt");
    let truth = boxes_of(&gt_path);
    let shifts = [
        0.0, 0.0, 3.0, 6.0, 9.0, 13.0, 17.0, 22.0, 23.0, 30.0, 45.0, 70.0,
    ];
    let moved: String = truth
        .iter()
        .zip(shifts)
        .map(|(b, dx)| format!("{},{},{},{}\n", b[0] + dx, b[1], b[2], b[3]))
        .collect();
    std::fs::write(&gt_path, moved).unwrap();
    let out = d.path().join("res.txt");
    let stats = d.path().join("stats.json");
    let o = run(&[
        "track",
        seq.to_str().unwrap(),
        "--backend",
        "cpu",
        "-o",
        out.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let boxes = std::fs::read_to_string(&out).unwrap();
    assert_eq!(boxes.lines().count(), 12);
    let first_gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt")).unwrap();
    assert_eq!(
        boxes.lines().next(),
        first_gt.lines().next(),
        "first line is the init box"
    );
    let scores = std::fs::read_to_string(d.path().join("res.scores.csv")).unwrap();
    assert_eq!(scores.lines().count(), 13);
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&stats).unwrap()).unwrap();
    // the speeds are numbers (serde writes NaN as null: a null would be a bug), positive
    for k in ["init_ms", "tracker_fps", "decode_fps", "e2e_fps"] {
        let x = v[k]
            .as_f64()
            .unwrap_or_else(|| panic!("--stats {k} is not a number: {v}"));
        assert!(x.is_finite() && x > 0.0, "--stats {k} = {x}");
    }
    // the scores are those of the boxes written, computed here from their definitions
    // (the boxes file rounds to 2 decimals: the mean IoU within 1e-3)
    let gt = boxes_of(&seq.join("groundtruth_rect.txt"));
    let (mean, auc, p20, _) = expected_scores(&gt, &boxes_of(&out));
    let got = |k: &str| v[k].as_f64().unwrap_or_else(|| panic!("--stats {k}: {v}"));
    assert!(
        (got("mean_iou") - mean).abs() < 1e-3,
        "mean_iou {} vs {mean}",
        got("mean_iou")
    );
    assert!(
        (got("auc") - auc).abs() < 1e-9,
        "auc {} vs {auc}",
        got("auc")
    );
    assert!(
        (got("precision_20px") - p20).abs() < 1e-9,
        "precision_20px {} vs {p20}",
        got("precision_20px")
    );
    assert!(
        0.05 < p20 && p20 < 0.95 && 0.05 < auc && auc < 0.95,
        "the moved truth spreads the scores: P@20 {p20}, AUC {auc}"
    );
    let (on_target, ..) = expected_scores(&truth, &boxes_of(&out));
    assert!(
        on_target > 0.9,
        "the smooth scene is tracked: mean IoU {on_target}"
    );
    // not_found counts the frames the scores file flags not found
    let lost = scores
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(1) == Some("0"))
        .count();
    assert_eq!(v["not_found"], lost, "{v}");
    assert_eq!(v["bad_frames"], serde_json::json!([]), "{v}");
    assert_eq!(v["frames"], 12);
    assert_eq!(v["backend"], "cpu");
    assert!(v["adapter"].is_null());
    // stdout when no --output; --init overrides and works without ground truth
    std::fs::remove_file(seq.join("groundtruth_rect.txt")).unwrap();
    let o = run(&[
        "track",
        seq.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--init",
        "150,90,30,40",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(text.lines().count(), 12);
    assert_eq!(text.lines().next(), Some("150,90,30,40"));
}

#[test]
fn demo_runs_the_embedded_default() {
    let o = run(&["demo", "--scenario", "smooth", "--backend", "cpu", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    // the rows a user reads: the sequence's and the mean's, with finite scores in range
    let row = |name: &str| -> Vec<f64> {
        let l = text
            .lines()
            .find(|l| l.split_whitespace().next() == Some(name))
            .unwrap_or_else(|| panic!("no {name} row in {text}"));
        l.split_whitespace()
            .skip(1)
            .map(|v| v.parse().unwrap())
            .collect()
    };
    // floors a few points under what was measured (96.7 %, AUC 0.947, P@20 1.000)
    for r in [row("smooth"), row("mean")] {
        let (iou, auc, p20) = (r[0], r[1], r[2]);
        assert!((94.0..=100.0).contains(&iou), "mean IoU {iou} %: {text}");
        assert!(
            (0.92..=1.0).contains(&auc) && (0.97..=1.0).contains(&p20),
            "{text}"
        );
    }
    assert_eq!(
        row("smooth")[0],
        row("mean")[0],
        "one sequence: its mean is its score"
    );
}

#[test]
fn corrupt_and_mis_sized_frames() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 6);
    let s = seq.to_str().unwrap();
    let out = d.path().join("r.txt");
    // a corrupt frame mid-sequence: warning naming it, box held, all lines written, exit 1
    std::fs::write(seq.join("img/0003.png"), b"not a png").unwrap();
    // a frame of another size: the same
    llnf_track::Frame::from_rgb(10, 10, vec![0; 300])
        .unwrap()
        .save(&seq.join("img/0005.png"))
        .unwrap();
    let o = run(&[
        "track",
        s,
        "--backend",
        "cpu",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("0003.png") && e.contains("0005.png") && e.contains("10x10"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 6);
    // --strict stops at the first one
    assert_error(
        &run(&[
            "track",
            s,
            "--backend",
            "cpu",
            "--strict",
            "-o",
            out.to_str().unwrap(),
        ]),
        1,
        "0003.png",
    );
    // ... and keeps the boxes up to it (frames 1 and 2), with their scores
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 2);
    let sc = std::fs::read_to_string(out.with_file_name("r.scores.csv")).unwrap();
    assert_eq!(sc.lines().count(), 3, "{sc}");
}

#[test]
fn gpu_backend_without_adapter_is_a_clear_error() {
    // an adapter name that matches nothing: the same path as "no GPU"
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 2);
    let o = bin()
        .args(["track", seq.to_str().unwrap(), "--backend", "gpu"])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-xyz")
        .output()
        .unwrap();
    assert_error(&o, 1, "GPU");
    // with outputs asked for, none is left behind empty
    let out = d.path().join("g.txt");
    let o = bin()
        .args([
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "gpu",
            "-o",
            out.to_str().unwrap(),
        ])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-xyz")
        .output()
        .unwrap();
    assert_error(&o, 1, "GPU");
    assert!(!out.exists() && !d.path().join("g.scores.csv").exists());
    // auto falls back to the CPU and says so
    let o = bin()
        .args([
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "auto",
            "-o",
            d.path().join("a.txt").to_str().unwrap(),
        ])
        .env("WGPU_ADAPTER_NAME", "no-such-adapter-xyz")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("using the CPU"), "{}", stderr(&o));
}

/// A Y4M stream written here from synthetic frames (BT.601 limited range, 4:4:4 or 4:2:0).
fn write_y4m(frames: &[llnf_track::Frame], chroma: &str) -> Vec<u8> {
    let (w, h) = (frames[0].width as usize, frames[0].height as usize);
    let mut s = format!("YUV4MPEG2 W{w} H{h} F25:1 Ip A1:1 C{chroma}\n").into_bytes();
    for f in frames {
        s.extend(b"FRAME\n");
        let yuv: Vec<[f32; 3]> = f
            .rgb
            .chunks(3)
            .map(|p| {
                let (r, g, b) = (p[0] as f32, p[1] as f32, p[2] as f32);
                [
                    16.0 + 0.257 * r + 0.504 * g + 0.098 * b,
                    128.0 - 0.148 * r - 0.291 * g + 0.439 * b,
                    128.0 + 0.439 * r - 0.368 * g - 0.071 * b,
                ]
            })
            .collect();
        s.extend(yuv.iter().map(|p| p[0].round() as u8));
        for k in 1..3 {
            if chroma == "444" {
                s.extend(yuv.iter().map(|p| p[k].round() as u8));
            } else {
                for y in (0..h).step_by(2) {
                    for x in (0..w).step_by(2) {
                        s.push(yuv[y * w + x][k].round() as u8);
                    }
                }
            }
        }
    }
    s
}

#[test]
fn track_reads_y4m_from_a_file_and_from_stdin() {
    use std::io::Write;
    let s = llnf_track::eval::synth::generate("smooth", 1).unwrap();
    let frames = &s.frames[..10];
    let init = llnf_track::eval::formats::format_box(&s.groundtruth[0].unwrap());
    let d = tempfile::tempdir().unwrap();
    for chroma in ["444", "420jpeg"] {
        let p = d.path().join(format!("clip{chroma}.y4m"));
        std::fs::write(&p, write_y4m(frames, chroma)).unwrap();
        let o = run(&[
            "track",
            p.to_str().unwrap(),
            "--backend",
            "cpu",
            "-q",
            "--init",
            &init,
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout).into_owned();
        assert_eq!(text.lines().count(), 10, "{text}");
        // the target is followed: the last box is near the last ground truth
        let last: Vec<f32> = text
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|v| v.parse().unwrap())
            .collect();
        let g = s.groundtruth[9].unwrap();
        assert!(
            (last[0] - 1.0 - g.x).abs() < 8.0 && (last[1] - 1.0 - g.y).abs() < 8.0,
            "{last:?} vs {g}"
        );
    }
    let mut child = bin()
        .args(["track", "-", "--backend", "cpu", "-q", "--init", &init])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(&write_y4m(frames, "420jpeg"))
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 10);
    // a Y4M without --init: the flag is named
    let p = d.path().join("clip444.y4m");
    assert_error(
        &run(&["track", p.to_str().unwrap(), "--backend", "cpu"]),
        1,
        "--init",
    );
}

/// `config` lists every field of the one description with its origin (a `--set` out of
/// range: tests/cli_errors.rs).
#[test]
fn config_lists_every_field() {
    let o = run(&["config", "--preset", "paper", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let fields = v["fields"].as_array().unwrap();
    assert_eq!(fields.len(), llnf_track::config::fields::FIELDS.len());
    let get = |name: &str| {
        fields
            .iter()
            .find(|f| f["name"] == name)
            .unwrap_or_else(|| panic!("{name} not listed"))
    };
    // the paper preset as written: the guards off, the predicted size used, the paper's N, R
    assert_eq!(get("pso_v_max")["value"], "0");
    assert_eq!(get("predictor_max_scale_step")["value"], "0");
    assert_eq!(get("predict_size")["value"], "1");
    assert_eq!(get("cf")["value"], "0");
    assert_eq!(
        (
            get("init_samples")["value"].clone(),
            get("clusters")["value"].clone()
        ),
        ("5000".into(), "10".into())
    );
    for f in fields {
        let o = f["origin"].as_str().unwrap();
        assert!(
            o == "paper" || o == "added" || o.starts_with("resolved (see docs/method.md §"),
            "{f}"
        );
    }
}

/// Outputs in folders that do not exist yet are created; `-o /dev/null` writes no
/// `/dev/null.scores.csv` (the errors of the first mistakes: tests/cli_errors.rs).
#[test]
fn outputs_in_new_folders_and_dev_null() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 4);
    let s = seq.to_str().unwrap();
    // outputs in folders that do not exist yet are created, as --render and --report are
    let out = d.path().join("new/dir/res.txt");
    let stats = d.path().join("other/stats.json");
    let o = run(&[
        "track",
        s,
        "--backend",
        "cpu",
        "-q",
        "-o",
        out.to_str().unwrap(),
        "--stats",
        stats.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&out).unwrap().lines().count(), 4);
    assert!(out.with_file_name("res.scores.csv").is_file() && stats.is_file());
    // -o /dev/null: no /dev/null.scores.csv
    #[cfg(unix)]
    {
        let o = run(&["track", s, "--backend", "cpu", "-q", "-o", "/dev/null"]);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(!Path::new("/dev/null.scores.csv").exists());
    }
}

/// A video file is read through ffmpeg (a child decoding to a Y4M pipe); without ffmpeg the
/// error says how to get it or how to pipe a stream; a file ffmpeg cannot decode says so.
/// Needs ffmpeg on PATH (`.ci/run` installs it and sets LLNF_REQUIRE_FFMPEG=1).
#[test]
fn track_reads_a_video_file_through_ffmpeg() {
    let have = Command::new("ffmpeg").arg("-version").output().is_ok();
    if !have {
        if std::env::var("LLNF_REQUIRE_FFMPEG").is_ok_and(|v| v == "1") {
            panic!("LLNF_REQUIRE_FFMPEG=1 but ffmpeg is not on PATH");
        }
        eprintln!("SKIP track_reads_a_video_file_through_ffmpeg: no ffmpeg on PATH");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
    let clip = d.path().join("clip.mp4");
    let enc = Command::new("ffmpeg")
        .args(["-loglevel", "error", "-framerate", "25", "-i"])
        .arg(seq.join("img/%04d.png"))
        .args(["-c:v", "mpeg4", "-q:v", "2", "-pix_fmt", "yuv420p"])
        .arg(&clip)
        .output()
        .unwrap();
    assert!(
        enc.status.success(),
        "{}",
        String::from_utf8_lossy(&enc.stderr)
    );
    let gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt")).unwrap();
    let first = gt.lines().next().unwrap();
    let out = d.path().join("v.txt");
    let o = run(&[
        "track",
        clip.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--init",
        first,
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let boxes = llnf_track::eval::formats::read_otb_boxes(&out).unwrap();
    assert_eq!(boxes.len(), 12, "one box per frame of the clip");
    let truth =
        llnf_track::eval::formats::read_otb_boxes(&seq.join("groundtruth_rect.txt")).unwrap();
    let iou = boxes[11].unwrap().iou(&truth[11].unwrap());
    assert!(
        iou > 0.5,
        "the last frame's box is off the target: IoU {iou}"
    );
    // not a video
    let junk = d.path().join("junk.mp4");
    std::fs::write(&junk, b"not a video at all").unwrap();
    assert_error(
        &run(&["track", junk.to_str().unwrap(), "--init", first]),
        1,
        "ffmpeg cannot decode it",
    );
    // no ffmpeg on PATH
    let o = bin()
        .args(["track", clip.to_str().unwrap(), "--init", first])
        .env("PATH", d.path())
        .output()
        .unwrap();
    assert_error(&o, 1, "ffmpeg, which is not on PATH: install it");
}

/// A ground truth shorter than the sequence is scored over the frames it has, and said so
/// (naming the folder and both counts) in `track` and in `eval` and its JSON.
#[test]
fn short_groundtruth_is_warned_about() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
    let gt = seq.join("groundtruth_rect.txt");
    let five: String = std::fs::read_to_string(&gt)
        .unwrap()
        .lines()
        .take(5)
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&gt, five).unwrap();
    let want =
        "the ground truth has 5 lines for 12 frames: the scores cover the first 5 frames only";
    let o = run(&["track", seq.to_str().unwrap(), "--backend", "cpu", "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(want), "{}", stderr(&o));
    let js = d.path().join("w.json");
    let o = run(&[
        "eval",
        seq.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--json",
        js.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(want), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    assert!(v["warnings"][0].as_str().unwrap().contains(want), "{v}");
}

/// `track --render DIR`: every frame with our box drawn, in the found colour on the frames
/// `.scores.csv` says found and in the lost colour on the others (the target leaves the
/// scene after frame 5: grey frames), the rest of the frame untouched, and a contact sheet.
#[test]
fn track_render_draws_our_box_on_every_frame() {
    use llnf_track::eval::render::{FOUND, LOST};
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 10);
    let grey = llnf_track::Frame::from_rgb(320, 240, vec![128; 320 * 240 * 3]).unwrap();
    for i in 6..=10 {
        grey.save(&seq.join("img").join(format!("{i:04}.png")))
            .unwrap();
    }
    let (out, ren) = (d.path().join("r.txt"), d.path().join("ren"));
    let o = run(&[
        "track",
        seq.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "-o",
        out.to_str().unwrap(),
        "--render",
        ren.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(ren.join("contact_sheet.png").is_file());
    let boxes = boxes_of(&out);
    assert_eq!(boxes.len(), 10, "one box per frame");
    let found: Vec<bool> = std::fs::read_to_string(d.path().join("r.scores.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1) == Some("1"))
        .collect();
    assert_eq!(found.len(), 10);
    assert!(found[0] && found.contains(&false), "found flags {found:?}");
    for (i, b) in boxes.iter().enumerate() {
        let name = format!("{:04}.png", i + 1);
        let r = llnf_track::Frame::load(&ren.join(&name)).unwrap();
        let f = llnf_track::Frame::load(&seq.join("img").join(&name)).unwrap();
        assert_eq!((r.width, r.height), (f.width, f.height));
        let px = |g: &llnf_track::Frame, x: f64, y: f64| {
            let k = 3 * (y.round() as usize * g.width as usize + x.round() as usize);
            [g.rgb[k], g.rgb[k + 1], g.rgb[k + 2]]
        };
        // the middle of our box's top edge, and of its left edge
        for (x, y) in [(b[0] + b[2] / 2.0, b[1]), (b[0], b[1] + b[3] / 2.0)] {
            let c = px(&r, x, y);
            // our box is drawn over the truth's, in the colour of the frame's found flag
            let want = if found[i] { FOUND } else { LOST };
            assert_eq!(
                c, want,
                "{name}: {c:?} at ({x}, {y}), found={}: not our box's colour",
                found[i]
            );
        }
        // far from the boxes, the frame as it was
        let (fx, fy) = if b[0] > 160.0 {
            (5.0, 5.0)
        } else {
            (310.0, 230.0)
        };
        assert_eq!(px(&r, fx, fy), px(&f, fx, fy), "{name}");
    }
}

/// A reader that stops early (`llnf-track track … | head -1`): the command ends quietly
/// with exit code 0, as ripgrep does, for the boxes (`track`) and the tables (`eval`);
/// without the handling it was exit 1 with an error (`track`) or a panic (`eval`).
#[test]
fn a_closed_stdout_ends_quietly_with_0() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
    let seq = seq.to_str().unwrap();
    for args in [
        vec!["track", seq, "--backend", "cpu"],
        vec!["eval", seq, "--backend", "cpu", "--jobs", "1"],
    ] {
        let mut child = bin()
            .args(&args)
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        // the reader is gone before the first box or table line is written (the tracking
        // of 12 frames comes first)
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        assert!(
            !stderr(&o).contains("error") && !stderr(&o).contains("panicked"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}
