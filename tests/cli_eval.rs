//! `eval` from the command line: its JSON, results, report and `--compare`, shards and
//! `--merge`, variants, annotated videos and the dataset layouts it detects.

mod common;

use common::{assert_error, bin, boxes_of, expected_scores, json, run, stderr, write_seq};
use std::path::Path;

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
    let js = d.path().join("e.json");
    let res = d.path().join("res");
    let o = run(&[
        "eval",
        root.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--json",
        js.to_str().unwrap(),
        "--results",
        res.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(1),
        "one bad sequence: non-zero at the end"
    );
    assert!(stderr(&o).contains("0001.jpg"), "{}", stderr(&o));
    let v = json(&js);
    let s = &v["sequences"][0];
    // the scores are those of the boxes in --results, computed here from their definitions
    // (the boxes file rounds to 2 decimals: the mean IoU within 1e-3)
    let gt = boxes_of(&root.join("seq/groundtruth_rect.txt"));
    let (mean, auc, p20, failures) = expected_scores(&gt, &boxes_of(&res.join("seq.txt")));
    let got = |k: &str| {
        s[k].as_f64()
            .unwrap_or_else(|| panic!("{k} is not a number: {s}"))
    };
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
    assert_eq!(s["failures"], failures, "{s}");
    assert!(mean > 0.9, "the smooth scene is tracked: mean IoU {mean}");
    assert!(
        v["errors"][0].as_str().unwrap().contains("0001.jpg"),
        "the broken sequence is an error of its own: {v}"
    );
    for k in ["tracker_fps", "e2e_fps"] {
        let x = s[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{k} is not a number: {s}"));
        assert!(x > 0.0, "{k} = {x}");
    }
    assert_eq!(s["frames"], 5);
    assert_eq!(s["name"], "seq");
    let m = v["mean"]["mean_iou"].as_f64().expect("a mean");
    assert!(
        (m - s["mean_iou"].as_f64().unwrap()).abs() < 1e-12,
        "one sequence: mean = its score"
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
    // another tracker's results, made by hand: the ground truth moved right by half its
    // width (IoU 1/3 on every frame); one folder without the file, one with a short file
    let gt = boxes_of(&set.join("scale/groundtruth_rect.txt"));
    let shifted: Vec<[f64; 4]> = gt
        .iter()
        .map(|b| [b[0] + b[2] / 2.0, b[1], b[2], b[3]])
        .collect();
    let (peer, missing, short) = (
        d.path().join("peer"),
        d.path().join("missing"),
        d.path().join("short"),
    );
    for (dir, n) in [(&peer, shifted.len()), (&missing, 0), (&short, 40)] {
        std::fs::create_dir_all(dir).unwrap();
        if n > 0 {
            let text: String = shifted[..n]
                .iter()
                .map(|b| format!("{:.3},{:.3},{:.3},{:.3}\n", b[0], b[1], b[2], b[3]))
                .collect();
            std::fs::write(dir.join("scale.txt"), text).unwrap();
        }
    }
    let o = run(&[
        "eval",
        set.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--compare",
        &format!("peer={}", peer.display()),
        "--compare",
        &format!("missing={}", missing.display()),
        "--compare",
        &format!("short={}", short.display()),
        "--report",
        rep.to_str().unwrap(),
        "--render",
        ren.to_str().unwrap(),
        "--results",
        res.to_str().unwrap(),
        "--json",
        js.to_str().unwrap(),
    ]);
    // a peer without the sequence's file, or with fewer boxes than frames, is an error of
    // that peer (exit 1 at the end), named; the rest of the report is written
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("--compare missing") && e.contains("scale.txt"),
        "{e}"
    );
    assert!(
        e.contains("--compare short") && e.contains("40 boxes for 80 frames"),
        "{e}"
    );
    let md = std::fs::read_to_string(rep.join("report.md")).unwrap();
    assert!(
        !md.contains("| missing |") && !md.contains("| short |"),
        "{md}"
    );
    // the peer's overall row: its scores, computed here from the boxes written above
    let (mean, auc, p20, failures) = expected_scores(&gt, &shifted);
    assert!((mean - 1.0 / 3.0).abs() < 1e-3, "{mean}");
    let cells: Vec<String> = md
        .lines()
        .find(|l| l.starts_with("| peer |"))
        .unwrap_or_else(|| panic!("no peer row in {md}"))
        .split('|')
        .map(|c| c.trim().to_string())
        .collect();
    assert_eq!(
        &cells[2..7],
        &[
            format!("{:.1}", 100.0 * mean),
            format!("{:.1}", 100.0 * mean),
            format!("{auc:.3}"),
            format!("{p20:.3}"),
            failures.to_string()
        ],
        "peer's overall row (mean IoU, BoBoT overlap, AUC, P@20, failures) in {md}"
    );
    // and its column of the per-sequence table
    let per: Vec<&str> = md
        .lines()
        .find(|l| l.starts_with("| scale |"))
        .unwrap()
        .split('|')
        .map(str::trim)
        .collect();
    assert_eq!(per[3], format!("{:.1}", 100.0 * mean), "{md}");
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
    success_curve_where_its_values_put_it(&rep.join("success.png"));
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
    // a few points under the measured 92.0 %
    assert!(iou > 0.89, "scale sequence from disk: mean IoU {iou}");
}

/// The chart's curve colours, in the order of the trackers (the report's palette).
const CURVES: [[u8; 3]; 8] = [
    [31, 119, 180],
    [214, 39, 40],
    [44, 160, 44],
    [255, 127, 14],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// The success plot of `synth_then_eval_with_report_render_and_results`: the peer's boxes
/// overlap the truth by 1/3 on every frame, so its success is 1 at the thresholds 0…0.30
/// and 0 from 0.35 on. Read from the pixels: the plotting area from the y axis (the longest
/// black column: its top is the chart's top value, 1 + 0.075·(curves + 1), its bottom 0)
/// and the x axis's ticks (the last at 1), then the peer's colour must sit on the row of 1
/// up to 0.30 and on the row of 0 from 0.35 on, within 2 px (the line is 2 px wide).
fn success_curve_where_its_values_put_it(png: &Path) {
    let f = llnf_track::Frame::load(png).unwrap();
    let (w, h) = (f.width, f.height);
    let is = |x: u32, y: u32, c: [u8; 3]| f.pixel(x, y) == c;
    // the y axis: the column of the left half with the longest run of black
    let mut best = (0u32, 0u32, 0u32); // (length, column, last row)
    for x in 0..w / 2 {
        let mut run = 0;
        for y in 0..h {
            run = if is(x, y, [0, 0, 0]) { run + 1 } else { 0 };
            if run > best.0 {
                best = (run, x, y);
            }
        }
    }
    let (len, left, bottom) = best;
    let top = bottom + 1 - len;
    assert!(len > h / 2, "no y axis in {}: {best:?}", png.display());
    // the x axis's ticks, under it: the last is at threshold 1
    let right = (left..w)
        .rev()
        .find(|&x| is(x, bottom + 3, [0, 0, 0]))
        .unwrap();
    eprintln!(
        "{}: plotting area x {left}…{right}, y {top}…{bottom}",
        png.display()
    );
    let curves = CURVES
        .iter()
        .filter(|&&c| (0..h).any(|y| (0..w).any(|x| is(x, y, c))))
        .count();
    assert_eq!(curves, 2, "ours and the peer's curves");
    let y_top = 1.0 + 0.075 * (curves + 1) as f64;
    let row = |s: f64| bottom as f64 - s / y_top * (bottom - top) as f64;
    let col = |th: f64| left as f64 + th * (right - left) as f64;
    let (r1, r0) = (row(1.0), row(0.0));
    let peer = CURVES[1];
    let rows_at = |th: f64| -> Vec<u32> {
        let x = col(th).round() as u32;
        (r1 as u32 - 3..=bottom + 3)
            .filter(|&y| is(x, y, peer))
            .collect()
    };
    // thresholds 0.05…0.95 (0 lies on the y axis): the flat parts all on their row; at
    // 0.30 and 0.35, where the curve drops, its top and its bottom end there
    for k in 1..20 {
        let th = k as f64 * 0.05;
        let r = rows_at(th);
        let near = |y: u32, want: f64| (y as f64 - want).abs() <= 2.0;
        let ok = match k {
            6 => r.first().is_some_and(|&y| near(y, r1)),
            7 => r.last().is_some_and(|&y| near(y, r0)),
            _ => !r.is_empty() && r.iter().all(|&y| near(y, if k < 6 { r1 } else { r0 })),
        };
        assert!(
            ok,
            "{}: the peer's curve at threshold {th:.2} on rows {r:?}; success 1 is row {r1:.1}, 0 row {r0:.1}",
            png.display()
        );
    }
}

/// `--shard K/N` splits a corpus into disjoint parts that cover it; `--merge` scores the
/// shards' result folders as one run, with the unsharded run's numbers.
#[test]
fn shards_cover_the_corpus_and_merge_back() {
    let d = tempfile::tempdir().unwrap();
    let mut total = 0;
    let mut shard_rows = Vec::new();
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
        let v = json(&js);
        total += v["sequences"].as_array().unwrap().len();
        shard_rows.extend(v["sequences"].as_array().unwrap().iter().cloned());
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
    let merged = json(&js);
    let merged_out = String::from_utf8_lossy(&o.stdout).into_owned();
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
    let whole = json(&whole);
    // every sequence's scores are the single run's to the last bit (the records hold the
    // boxes at full precision), and its speed is its shard's (not 0)
    let rows = |v: &serde_json::Value| v["sequences"].as_array().unwrap().clone();
    assert_eq!(rows(&merged).len(), 8);
    // the 8 scenes score apart, so a record merged under another sequence's name changes
    // an exactly compared number
    let mut ious: Vec<f64> = rows(&whole)
        .iter()
        .map(|r| r["mean_iou"].as_f64().unwrap())
        .collect();
    ious.sort_by(f64::total_cmp);
    ious.dedup();
    assert_eq!(ious.len(), 8, "{ious:?}");
    for m in rows(&merged) {
        let name = m["name"].as_str().unwrap();
        let w = rows(&whole)
            .into_iter()
            .find(|w| w["name"] == name)
            .unwrap();
        let sh = shard_rows.iter().find(|r| r["name"] == name).unwrap();
        for k in [
            "mean_iou",
            "auc",
            "precision_20px",
            "failures",
            "bobot",
            "lost_recall",
            "false_lost",
            "frames",
        ] {
            assert_eq!(
                m[k], w[k],
                "{name} {k}: merged {} vs one run {}",
                m[k], w[k]
            );
        }
        for k in ["tracker_fps", "e2e_fps", "init_ms"] {
            // the record's timings, to the JSON round trip's last bit
            let (a, b) = (m[k].as_f64().unwrap(), sh[k].as_f64().unwrap());
            assert!(
                a > 0.0 && (a - b).abs() <= 1e-9 * b,
                "{name} {k}: merged {a} vs its shard {b}"
            );
        }
    }
    for k in ["mean_iou", "auc", "precision_20px", "failures"] {
        assert_eq!(merged["mean"][k], whole["mean"][k], "mean {k}");
    }
    let fps = merged["mean"]["tracker_fps"].as_f64().unwrap();
    assert!(fps > 0.0, "merged tracker fps {fps}");
    assert!(!merged_out.contains("tracker 0 fps"), "{merged_out}");
    assert_error(
        &run(&["eval", "--synth", "--backend", "cpu", "--shard", "4/3"]),
        2,
        "--shard",
    );
}

/// `--synth-seed N` generates the synthetic scenes with N whatever the run's seed: with
/// `--seed N` too the scores are the plain run's (same scenes, same draws), with another
/// scene seed they are not; the sequences are named after their scene seed.
#[test]
fn synth_seed_fixes_the_scenes() {
    let d = tempfile::tempdir().unwrap();
    let eval = |name: &str, more: &[&str]| {
        let js = d.path().join(name);
        let mut args = vec!["eval", "--synth", "--seed", "1", "--backend", "cpu", "-q"];
        args.extend_from_slice(more);
        args.extend_from_slice(&["--json", js.to_str().unwrap()]);
        let o = run(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        json(&js)["sequences"].as_array().unwrap().clone()
    };
    let plain = eval("plain.json", &[]);
    let same = eval("same.json", &["--synth-seed", "1"]);
    let other = eval("other.json", &["--synth-seed", "2"]);
    assert_eq!(plain.len(), 8);
    let mut differ = 0;
    for ((p, s), o) in plain.iter().zip(&same).zip(&other) {
        let name = p["name"].as_str().unwrap();
        assert_eq!(s["name"].as_str().unwrap(), format!("{name}-scene1"));
        assert_eq!(o["name"].as_str().unwrap(), format!("{name}-scene2"));
        assert_eq!(p["mean_iou"], s["mean_iou"], "{name}: same scene and seed");
        differ += usize::from(p["mean_iou"] != o["mean_iou"]);
    }
    assert!(
        differ >= 4,
        "only {differ} of 8 scenes changed with the scene seed"
    );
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

/// A folder of annotated videos (`a.mp4` with `a.txt` beside it, as the README says) is
/// a corpus of sequences, scored as each video given alone (its `.txt` lines read like a
/// BoBoT header to the layout detection, which made it "no frames" before).
#[test]
fn eval_on_a_folder_of_annotated_videos() {
    if !common::ffmpeg("eval_on_a_folder_of_annotated_videos") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 12);
    let vids = d.path().join("vids");
    std::fs::create_dir_all(&vids).unwrap();
    for name in ["a", "b"] {
        common::encode(&seq, &vids.join(format!("{name}.mp4")));
        std::fs::copy(
            seq.join("groundtruth_rect.txt"),
            vids.join(format!("{name}.txt")),
        )
        .unwrap();
    }
    let eval = |input: &Path, js: &Path| {
        let o = run(&[
            "eval",
            input.to_str().unwrap(),
            "--backend",
            "cpu",
            "-q",
            "--json",
            js.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        json(js)
    };
    let folder = eval(&vids, &d.path().join("folder.json"));
    let names: Vec<&str> = folder["sequences"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["a", "b"], "{folder}");
    let alone = eval(&vids.join("a.mp4"), &d.path().join("alone.json"));
    for k in ["mean_iou", "auc", "precision_20px", "frames"] {
        assert_eq!(folder["sequences"][0][k], alone["sequences"][0][k], "{k}");
    }
    assert_eq!(folder["sequences"][0]["frames"], 12);
    let iou = folder["sequences"][0]["mean_iou"].as_f64().unwrap();
    assert!(iou > 0.85, "the clip is tracked: mean IoU {iou}");
}

/// When no run of a variant succeeds, the table says so instead of a mean over nothing
/// (it printed `MEAN -0.0 [inf- -inf]`), and the JSON's mean is null.
#[test]
fn no_mean_over_nothing() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("set/broken");
    std::fs::create_dir_all(bad.join("img")).unwrap();
    std::fs::write(bad.join("img/0001.jpg"), b"zz").unwrap();
    std::fs::write(bad.join("groundtruth_rect.txt"), "1,1,5,5\n").unwrap();
    let js = d.path().join("e.json");
    let o = run(&[
        "eval",
        d.path().join("set").to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--json",
        js.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("no run of this variant succeeded"), "{out}");
    assert!(!out.contains("inf"), "{out}");
    let v = json(&js);
    assert!(v["mean"].is_null(), "{v}");
    assert!(v["errors"][0].as_str().unwrap().contains("0001.jpg"), "{v}");
}

/// The same frames and boxes as an OTB, a GOT-10k (frames beside a 0-based
/// `groundtruth.txt`) and a BoBoT folder (a `.txt` with the video's name on its first line,
/// then `frame x y w h`, 0-based, as fractions of the image): detected and read as such.
#[test]
fn got10k_and_bobot_folders_score_as_otb() {
    let d = tempfile::tempdir().unwrap();
    let root = d.path().join("set");
    let otb = write_seq(&d.path().join("o"), 10);
    let gt = boxes_of(&otb.join("groundtruth_rect.txt"));
    let (got, bobot) = (root.join("got"), root.join("bobot"));
    std::fs::create_dir_all(&got).unwrap();
    std::fs::create_dir_all(bobot.join("img")).unwrap();
    for i in 1..=10 {
        let f = otb.join(format!("img/{i:04}.png"));
        std::fs::copy(&f, got.join(format!("{i:08}.png"))).unwrap();
        std::fs::copy(&f, bobot.join(format!("img/{i:04}.png"))).unwrap();
    }
    let got_gt: String = gt
        .iter()
        .map(|b| format!("{},{},{},{}\n", b[0] - 1.0, b[1] - 1.0, b[2], b[3]))
        .collect();
    std::fs::write(got.join("groundtruth.txt"), got_gt).unwrap();
    let (w, h) = (
        llnf_track::eval::synth::WIDTH as f64,
        llnf_track::eval::synth::HEIGHT as f64,
    );
    let bobot_gt: String = std::iter::once("bobot\n".to_string())
        .chain(gt.iter().enumerate().map(|(i, b)| {
            format!(
                "{i} {} {} {} {}\n",
                (b[0] - 1.0) / w,
                (b[1] - 1.0) / h,
                b[2] / w,
                b[3] / h
            )
        }))
        .collect();
    std::fs::write(bobot.join("bobot.txt"), bobot_gt).unwrap();
    std::fs::rename(&otb, root.join("otb")).unwrap();
    let (js, res) = (d.path().join("e.json"), d.path().join("res"));
    let o = run(&[
        "eval",
        root.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--json",
        js.to_str().unwrap(),
        "--results",
        res.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v = json(&js);
    let rows = v["sequences"].as_array().unwrap();
    for name in ["otb", "got", "bobot"] {
        let r = rows
            .iter()
            .find(|r| r["name"] == name)
            .unwrap_or_else(|| panic!("no {name} row: {v}"));
        assert_eq!(r["frames"], 10, "{r}");
        // the annotation read as the OTB one: the first box (the init box, as written back
        // in OTB pixels) is the OTB ground truth's; and it tracks
        let first = boxes_of(&res.join(format!("{name}.txt")))[0];
        for k in 0..4 {
            assert!(
                (first[k] - gt[0][k]).abs() < 0.011,
                "{name}: {first:?} vs {:?}",
                gt[0]
            );
        }
        let iou = r["mean_iou"].as_f64().unwrap();
        assert!(iou > 0.93, "{name}: mean IoU {iou}");
    }
}

/// A list of presets and seeds is one run per (variant, seed), each under
/// `<sequence>.<preset>-<clusterer>-<hue>.seed<N>` in `--results`, one JSON row each and one
/// variant entry per variant.
#[test]
fn variant_lists_name_their_files() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 4);
    let (res, js) = (d.path().join("res"), d.path().join("e.json"));
    let o = run(&[
        "eval",
        seq.to_str().unwrap(),
        "--backend",
        "cpu",
        "-q",
        "--preset",
        "paper,default",
        "--clusterer",
        "kmeans,pso",
        "--seed",
        "1,2",
        "--results",
        res.to_str().unwrap(),
        "--json",
        js.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<String> = std::fs::read_dir(&res)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".txt") && !n.ends_with(".scores.csv"))
        .collect();
    names.sort();
    let mut want = Vec::new();
    for p in ["default", "paper"] {
        for c in ["kmeans", "pso"] {
            for s in [1, 2] {
                want.push(format!("seq.{p}-{c}-plain.seed{s}.txt"));
            }
        }
    }
    want.sort();
    assert_eq!(names, want);
    let v = json(&js);
    assert_eq!(v["sequences"].as_array().unwrap().len(), 8);
    let variants: Vec<&str> = v["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["variant"].as_str().unwrap())
        .collect();
    assert_eq!(
        variants,
        [
            "paper/kmeans/plain",
            "paper/pso/plain",
            "default/kmeans/plain",
            "default/pso/plain"
        ]
    );
    for r in v["sequences"].as_array().unwrap() {
        let f = format!(
            "seq.{}.seed{}.txt",
            r["variant"].as_str().unwrap().replace('/', "-"),
            r["seed"]
        );
        assert_eq!(
            common::boxes_of(&res.join(&f)).len(),
            4,
            "{f} for the row {r}"
        );
    }
}

/// On a GPU, `eval` runs the sequences in lockstep batches (`--batch-size`); `--no-batch`
/// runs them one by one: the same frames and scores within the parity tolerance, and a
/// sequence whose frames cannot be read fails alone inside its batch. The sequences differ
/// (scene and length), so that results given to the wrong sequence of a batch change its
/// row's frames. Gated as every GPU test.
#[test]
fn gpu_batches_score_as_one_by_one() {
    if common::gpu_context("gpu_batches_score_as_one_by_one").is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let root = d.path().join("set");
    for (k, (scene, n)) in [("smooth", 8), ("pan", 9), ("fast", 10)].iter().enumerate() {
        common::write_scene(&root, &format!("s{k}"), scene, 1, *n);
    }
    // s1's first frame is unreadable: its runs fail, the others of the batch go on
    std::fs::write(root.join("s1/img/0001.png"), b"zz").unwrap();
    let eval = |extra: &[&str], name: &str| {
        let js = d.path().join(format!("{name}.json"));
        let mut args = vec![
            "eval",
            root.to_str().unwrap(),
            "--backend",
            "gpu",
            "--seed",
            "1,2",
            "--json",
            js.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        let o = run(&args);
        (o, json(&js))
    };
    let (ob, batched) = eval(&["--batch-size", "4"], "batched");
    let (o1, alone) = eval(&["--no-batch"], "alone");
    assert!(
        stderr(&ob).contains("6 runs in GPU batches of up to 4"),
        "{}",
        stderr(&ob)
    );
    assert!(!stderr(&o1).contains("GPU batches"), "{}", stderr(&o1));
    for (o, v) in [(&ob, &batched), (&o1, &alone)] {
        assert_eq!(o.status.code(), Some(1), "{}", stderr(o));
        let e = v["errors"].as_array().unwrap();
        assert_eq!(e.len(), 2, "s1 under both seeds: {v}");
        assert!(
            e.iter().all(|e| e.as_str().unwrap().contains("0001.png")),
            "{v}"
        );
    }
    let rows = |v: &serde_json::Value| v["sequences"].as_array().unwrap().clone();
    assert_eq!(rows(&batched).len(), 4, "{batched}");
    for (a, b) in rows(&batched).iter().zip(rows(&alone).iter()) {
        assert_eq!((&a["name"], &a["seed"]), (&b["name"], &b["seed"]));
        let n = if a["name"] == "s0" { 8 } else { 10 };
        assert_eq!(
            (&a["frames"], &b["frames"]),
            (&n.into(), &n.into()),
            "{a} vs {b}"
        );
        let (x, y) = (
            a["mean_iou"].as_f64().unwrap(),
            b["mean_iou"].as_f64().unwrap(),
        );
        assert!((x - y).abs() < 1e-3, "{a} vs {b}");
    }
}
