//! The command line: the main job, the outputs other tools read, and every bad input
//! giving a one-line error that names the file, line or flag, with a non-zero exit code.

mod common;

use common::{bin, write_seq};
use std::path::Path;
use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    bin().args(args).output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The error line (the last line starting with "llnf-track: error").
fn error_line(o: &Output) -> String {
    stderr(o)
        .lines()
        .rfind(|l| l.starts_with("llnf-track: error"))
        .unwrap_or_default()
        .to_string()
}

#[test]
fn track_writes_boxes_scores_and_stats() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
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
    let iou = v["mean_iou"].as_f64().expect("mean_iou with ground truth");
    assert!((0.5..=1.0).contains(&iou), "mean_iou {iou}");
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
    for r in [row("smooth"), row("mean")] {
        let (iou, auc, p20) = (r[0], r[1], r[2]);
        assert!((80.0..=100.0).contains(&iou), "mean IoU {iou} %: {text}");
        assert!(
            (0.8..=1.0).contains(&auc) && (0.9..=1.0).contains(&p20),
            "{text}"
        );
    }
    assert_eq!(
        row("smooth")[0],
        row("mean")[0],
        "one sequence: its mean is its score"
    );
}

fn assert_error(o: &Output, code: i32, needle: &str) {
    assert_eq!(o.status.code(), Some(code), "{}", stderr(o));
    let line = error_line(o);
    assert!(
        line.contains(needle),
        "error line {line:?} should name {needle:?}; stderr: {}",
        stderr(o)
    );
    assert!(!stderr(o).contains("panicked"), "{}", stderr(o));
}

#[test]
fn missing_empty_and_frameless_folders() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("nope");
    assert_error(
        &run(&["track", missing.to_str().unwrap(), "--backend", "cpu"]),
        1,
        "nope",
    );
    let empty = d.path().join("empty");
    std::fs::create_dir_all(empty.join("img")).unwrap();
    assert_error(
        &run(&["track", empty.to_str().unwrap(), "--backend", "cpu"]),
        1,
        "no frames",
    );
    std::fs::write(empty.join("img/readme.txt"), "x").unwrap();
    assert_error(
        &run(&["track", empty.to_str().unwrap(), "--backend", "cpu"]),
        1,
        "img",
    );
}

#[test]
fn annotation_and_init_box_errors() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 3);
    let s = seq.to_str().unwrap();
    std::fs::write(
        seq.join("groundtruth_rect.txt"),
        "150,90,30,40\n151,91,x,40\n",
    )
    .unwrap();
    assert_error(
        &run(&["track", s, "--backend", "cpu"]),
        1,
        "groundtruth_rect.txt:2",
    );
    std::fs::remove_file(seq.join("groundtruth_rect.txt")).unwrap();
    assert_error(&run(&["track", s, "--backend", "cpu"]), 1, "--init");
    // a malformed --init is a usage error (2); a well-formed box outside this frame is a
    // problem of the box against the data (1)
    for (init, code, needle) in [
        ("1,2,0,5", 2, "--init"),
        ("1,2,-3,5", 2, "negative width or height"),
        ("NaN,2,3,5", 2, "--init"),
        ("1,2,3", 2, "--init"),
        ("900,900,20,20", 1, "outside"),
    ] {
        assert_error(
            &run(&["track", s, "--backend", "cpu", "--init", init]),
            code,
            needle,
        );
    }
    // partly outside: clipped and tracked
    let o = run(&[
        "track",
        s,
        "--backend",
        "cpu",
        "-q",
        "--init",
        "-10,-10,40,40",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // usage errors: exit code 2
    assert_eq!(
        run(&["track", s, "--backend", "tpu"]).status.code(),
        Some(2)
    );
    assert_error(
        &run(&[
            "track",
            s,
            "--backend",
            "cpu",
            "--init",
            "150,90,30,40",
            "--set",
            "threshold=7",
        ]),
        2,
        "--set threshold=7: must be a number in 0..=1",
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
    // a corrupt first frame is an error
    std::fs::write(seq.join("img/0001.png"), b"garbage").unwrap();
    assert_error(&run(&["track", s, "--backend", "cpu"]), 1, "0001.png");
}

#[test]
fn unwritable_output_path() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 2);
    // a missing folder is created now; a regular file where a folder must be cannot be
    let file = d.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let bad = file.join("out.txt");
    assert_error(
        &run(&[
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "cpu",
            "-o",
            bad.to_str().unwrap(),
        ]),
        1,
        "out.txt",
    );
}

#[test]
fn eval_json_keys_and_bad_sequence_in_a_folder() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().join("set");
    std::fs::create_dir_all(&root).unwrap();
    write_seq(&root, 5);
    let bad = root.join("broken");
    std::fs::create_dir_all(bad.join("img")).unwrap();
    std::fs::write(bad.join("img/0001.jpg"), b"zz").unwrap();
    std::fs::write(bad.join("groundtruth_rect.txt"), "1,1,5,5\n").unwrap();
    let json = d.path().join("e.json");
    let o = run(&[
        "eval",
        root.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "one bad sequence: non-zero at the end"
    );
    assert!(stderr(&o).contains("0001.jpg"), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let s = &v["sequences"][0];
    // fractions in [0, 1], speeds positive, counts whole: a null (NaN) fails
    for k in ["mean_iou", "auc", "precision_20px"] {
        let x = s[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{k} is not a number: {s}"));
        assert!((0.0..=1.0).contains(&x), "{k} = {x}");
    }
    for k in ["tracker_fps", "e2e_fps"] {
        let x = s[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{k} is not a number: {s}"));
        assert!(x > 0.0, "{k} = {x}");
    }
    assert_eq!(s["frames"], 5);
    assert!(s["failures"].as_u64().is_some(), "{s}");
    assert_eq!(s["name"], "seq");
    let m = v["mean"]["mean_iou"].as_f64().expect("a mean");
    assert!(
        (m - s["mean_iou"].as_f64().unwrap()).abs() < 1e-12,
        "one sequence: mean = its score"
    );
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

/// `synth` writes OTB folders; `eval` on them writes results, JSON, a report with plots and
/// rendered frames.
#[test]
fn synth_then_eval_with_report_render_and_results() {
    let d = tempfile::tempdir().unwrap();
    let set = d.path().join("set");
    let o = run(&[
        "synth",
        "--out",
        set.to_str().unwrap(),
        "--scenario",
        "scale",
        "--seed",
        "2",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_dir(set.join("scale/img")).unwrap().count(),
        80
    );
    let (rep, ren, res, js) = (
        d.path().join("rep"),
        d.path().join("ren"),
        d.path().join("res"),
        d.path().join("e.json"),
    );
    let o = run(&[
        "eval",
        set.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--report",
        rep.to_str().unwrap(),
        "--render",
        ren.to_str().unwrap(),
        "--results",
        res.to_str().unwrap(),
        "--json",
        js.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    // the computed rows: the per-sequence row carries this run's score (not only the
    // paper's hard-coded Table 1 row)
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let iou = 100.0 * v["sequences"][0]["mean_iou"].as_f64().unwrap();
    let row = md
        .lines()
        .find(|l| l.starts_with("| scale |"))
        .unwrap_or_else(|| panic!("no scale row in {md}"));
    assert!(
        row.contains(&format!("{iou:.1}")),
        "{row} should carry {iou:.1}"
    );
    assert!(
        md.contains("| llnf-track |"),
        "no overall row for our tracker: {md}"
    );
    for f in ["success.png", "precision.png", "overlap_scale.png"] {
        assert!(std::fs::metadata(rep.join(f)).unwrap().len() > 5000, "{f}");
    }
    assert_eq!(
        std::fs::read_to_string(res.join("scale.txt"))
            .unwrap()
            .lines()
            .count(),
        80
    );
    assert!(ren.join("scale/0080.png").is_file());
    // the contact sheet where --help says: DIR/<sequence>.png for one variant and seed
    assert!(
        ren.join("scale.png").is_file(),
        "no {}",
        ren.join("scale.png").display()
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    let iou = v["sequences"][0]["mean_iou"].as_f64().unwrap();
    assert!(iou > 0.6, "scale sequence from disk: mean IoU {iou}");
    // the tracked folder, compared with itself through --compare: same score
    let o = run(&[
        "eval",
        set.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--report",
        rep.to_str().unwrap(),
        "--compare",
        &format!("again={}", res.display()),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    let row = |name: &str| {
        md.lines()
            .find(|l| l.starts_with(&format!("| {name} |")))
            .unwrap()
            .split('|')
            .nth(2)
            .unwrap()
            .trim()
            .to_string()
    };
    let (a, b) = (row("llnf-track"), row("again"));
    assert!(
        (a.parse::<f64>().unwrap() - b.parse::<f64>().unwrap()).abs() < 0.2,
        "{a} vs {b}"
    );
}

/// `--shard K/N` splits a corpus into disjoint parts that cover it; `--merge` scores the
/// shards' result folders as one run, with the unsharded run's numbers.
#[test]
fn shards_cover_the_corpus_and_merge_back() {
    let d = tempfile::tempdir().unwrap();
    let mut total = 0;
    let mut merge_args = vec![
        "eval".to_string(),
        "--synth".into(),
        "--seed".into(),
        "1".into(),
        "--backend".into(),
        "cpu".into(),
        "-q".into(),
    ];
    for k in 1..=3 {
        let res = d.path().join(format!("shard{k}"));
        let js = d.path().join(format!("s{k}.json"));
        let o = run(&[
            "eval",
            "--synth",
            "--seed",
            "1",
            "--backend",
            "cpu",
            "-q",
            "--shard",
            &format!("{k}/3"),
            "--results",
            res.to_str().unwrap(),
            "--json",
            js.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
        total += v["sequences"].as_array().unwrap().len();
        merge_args.push("--merge".into());
        merge_args.push(res.to_str().unwrap().into());
    }
    assert_eq!(
        total, 8,
        "the shards must cover the 8 synthetic sequences exactly once"
    );
    let js = d.path().join("merged.json");
    merge_args.push("--json".into());
    merge_args.push(js.to_str().unwrap().into());
    let o = bin().args(&merge_args).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = d.path().join("whole.json");
    let o = run(&[
        "eval",
        "--synth",
        "--seed",
        "1",
        "--backend",
        "cpu",
        "-q",
        "--json",
        whole.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let m = |p: &Path| -> f64 {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
        v["mean"]["mean_iou"].as_f64().unwrap()
    };
    assert!(
        (m(&js) - m(&whole)).abs() < 1e-3,
        "merged {} vs whole {}",
        m(&js),
        m(&whole)
    );
    assert_error(
        &run(&["eval", "--synth", "--backend", "cpu", "--shard", "4/3"]),
        2,
        "--shard",
    );
}

/// A `--set` out of range is a usage error (exit 2) naming the flag and its range, before
/// anything is tracked; `config` lists every field of the one description with its origin.
#[test]
fn set_errors_are_usage_errors_and_config_lists_every_field() {
    for (v, needle) in [
        ("radius=-1", "--set radius=-1: must be an integer in 0..=15"),
        (
            "clusters=3.9",
            "--set clusters=3.9: must be an integer in 2..=64",
        ),
        (
            "refresh_share=7",
            "--set refresh_share=7: must be a number in 0..=1",
        ),
        (
            "raduis=2",
            r#"--set raduis=2: unknown field "raduis"; did you mean "radius"?"#,
        ),
    ] {
        assert_error(&run(&["eval", "--synth", "--set", v]), 2, needle);
    }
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
    assert_eq!(get("centroid_size_clamp")["value"], "0");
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

/// `eval` checks every flag before it tracks anything: a malformed `--compare` fails at once
/// with or without `--report` (it was parsed only after the tracking, and ignored without
/// `--report`), and every usage error exits 2.
#[test]
fn eval_flags_are_checked_before_tracking() {
    let d = tempfile::tempdir().unwrap();
    let rep = d.path().join("rep");
    let r = rep.to_str().unwrap();
    for (args, needle) in [
        (
            vec!["--compare", "csrt"],
            "--compare \"csrt\": expected NAME=DIR",
        ),
        (
            vec!["--compare", "csrt", "--report", r],
            "--compare \"csrt\": expected NAME=DIR",
        ),
        (
            vec!["--compare", "csrt=/no/such/dir", "--report", r],
            "/no/such/dir is not a folder",
        ),
        (vec!["--compare", "csrt=."], "give --report DIR too"),
        (vec!["--shard", "0/3"], "--shard \"0/3\": expected K/N"),
    ] {
        let mut all = vec!["eval", "--synth", "--seed", "1"];
        all.extend(args);
        let t = std::time::Instant::now();
        let o = run(&all);
        assert_error(&o, 2, needle);
        // nothing was tracked: a synthetic eval takes seconds, the refusal milliseconds
        assert!(
            t.elapsed().as_secs_f64() < 2.0,
            "{all:?} tracked before failing"
        );
        assert!(!rep.exists(), "{all:?} wrote a report");
    }
}

/// The usual first mistakes are answered with what to do.
#[test]
fn first_mistakes_answered_with_what_to_do() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 4);
    let s = seq.to_str().unwrap();
    // the img/ folder instead of the sequence: the parent is suggested
    let img = seq.join("img");
    assert_error(
        &run(&["track", img.to_str().unwrap(), "--backend", "cpu"]),
        1,
        &format!("this is the img/ folder of a sequence: give the sequence folder, {s}"),
    );
    // a box outside the frame: said in the user's coordinates, with the frame's size
    assert_error(
        &run(&["track", s, "--backend", "cpu", "--init", "1000,1000,10,10"]),
        1,
        "--init 1000,1000,10,10: the box lies outside the 320x240 frame",
    );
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

/// A shard holding no sequence says so (not a table of means over nothing), and `--set`
/// overrides are recorded in the variant's name and the JSON.
#[test]
fn empty_shards_and_recorded_overrides() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 3);
    let s = seq.to_str().unwrap();
    let mut empty = 0;
    for k in 1..=4 {
        let o = run(&[
            "eval",
            s,
            "--backend",
            "cpu",
            "-q",
            "--shard",
            &format!("{k}/4"),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let out = String::from_utf8_lossy(&o.stdout).to_string();
        if out.contains(&format!("shard {k}/4 holds no sequence")) {
            empty += 1;
            assert!(!out.contains("MEAN"), "{out}");
        } else {
            assert!(out.contains("MEAN"), "{out}");
        }
    }
    assert_eq!(empty, 3, "one sequence lies in exactly one of 4 shards");
    let js = d.path().join("e.json");
    let o = run(&[
        "eval",
        s,
        "--backend",
        "cpu",
        "-q",
        "--set",
        "lost_ratio=0.5",
        "--json",
        js.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&js).unwrap()).unwrap();
    assert_eq!(v["set"], serde_json::json!(["lost_ratio=0.5"]));
    assert_eq!(
        v["variants"][0]["variant"],
        "default/kmeans/plain+lost_ratio=0.5"
    );
    assert_eq!(
        v["sequences"][0]["variant"],
        "default/kmeans/plain+lost_ratio=0.5"
    );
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
