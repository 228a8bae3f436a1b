//! `eval --protocol ope,tre,sre` (OTB's one-pass, temporal and spatial robustness
//! evaluations), `confidence_auc` and `--seed` ranges, through the binary on small sequences
//! written from the synthetic generator: the runs' start frames and first boxes against
//! hand-computed values, their files, `--resume`, `--merge`, the JSON keys, and the same runs
//! through a video file and the GPU batches (SKIP without ffmpeg / an adapter, unless
//! required).

mod common;

use common::{bin, json, run, stderr, write_seq};
use llnf_track::BBox;
use llnf_track::eval::formats::{read_otb_boxes, read_tracks};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Output;

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "exit {:?}: {}", o.status, stderr(o));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn lines(p: &Path) -> Vec<String> {
    std::fs::read_to_string(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .lines()
        .map(String::from)
        .collect()
}

/// The four numbers of an OTB line.
fn nums(l: &str) -> Vec<f64> {
    l.split(',').map(|v| v.trim().parse().unwrap()).collect()
}

fn assert_box(file: &Path, want: &[f64]) {
    let got = nums(&lines(file)[0]);
    let close = got.iter().zip(want).all(|(a, b)| (a - b).abs() < 0.011);
    assert!(
        close,
        "{}: first box {got:?}, want {want:?}",
        file.display()
    );
}

/// A sequence of `frames` frames whose first ground-truth box is `first` (OTB, 1-based).
fn seq_with_first_box(dir: &Path, frames: usize, first: &str) -> PathBuf {
    let seq = write_seq(dir, frames);
    let gt = seq.join("groundtruth_rect.txt");
    let mut l = lines(&gt);
    l[0] = first.to_string();
    std::fs::write(&gt, l.join("\n") + "\n").unwrap();
    seq
}

/// TRE over 45 frames: OTB's splitSeqTRE.m starts (the last frame leaving 20 is the 26th,
/// 1-based starts floor(1 : 26/19 : 26) and 26) 0,1,2,4,5,6,8,9,10,12,13,15,16,17,19,20,
/// 21,23,24,25, 0-based; run i's file has 45 − s_i lines and starts on the ground truth at
/// s_i. Its JSON rows say so, and each run's mean IoU is its file's boxes against the ground
/// truth from s_i on (from frame 0 on it is another number: the target moves). The
/// sequence's TRE row pools its 20 runs.
#[test]
fn tre_runs_start_on_otbs_frames_and_score_from_them() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 45);
    let res = d.path().join("res");
    let j = d.path().join("e.json");
    let out = ok(&run(&[
        "eval",
        seq.to_str().unwrap(),
        "--protocol",
        "tre",
        "--backend",
        "cpu",
        "-q",
        "--results",
        res.to_str().unwrap(),
        "--json",
        j.to_str().unwrap(),
    ]));
    assert!(out.contains("TRE (20 runs"), "{out}");
    let starts = [
        0, 1, 2, 4, 5, 6, 8, 9, 10, 12, 13, 15, 16, 17, 19, 20, 21, 23, 24, 25,
    ];
    let gt = lines(&seq.join("groundtruth_rect.txt"));
    for (i, s) in starts.iter().enumerate() {
        let f = res.join(format!("seq.tre{i:02}.txt"));
        assert_eq!(lines(&f).len(), 45 - s, "{}", f.display());
        assert_box(&f, &nums(&gt[*s]));
        assert!(res.join(format!("seq.tre{i:02}.scores.csv")).is_file());
    }
    // OPE's files are not written when OPE is not asked for
    assert!(!res.join("seq.txt").exists());
    let v = json(&j);
    let rows = v["sequences"].as_array().unwrap();
    assert_eq!(rows.len(), 20);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["protocol"], "tre");
        assert_eq!(r["run"], format!("tre{i:02}"));
        assert_eq!(r["start_frame"], starts[i] + 1, "1-based");
        assert_eq!(r["frames"], 45 - starts[i]);
    }
    // scored from the run's own start frame: the mean IoU of its file (boxes to 0.01 px)
    // against the ground truth from s_i, not from frame 0
    let truth = read_otb_boxes(&seq.join("groundtruth_rect.txt")).unwrap();
    let mean_iou = |boxes: &[BBox], from: usize| {
        let t = &truth[from..from + boxes.len()];
        let s: f64 = t
            .iter()
            .zip(boxes)
            .map(|(g, b)| g.unwrap().iou(b) as f64)
            .sum();
        s / boxes.len() as f64
    };
    for (i, s) in starts.iter().enumerate().skip(1) {
        let f = res.join(format!("seq.tre{i:02}.txt"));
        let boxes: Vec<BBox> = read_otb_boxes(&f).unwrap().into_iter().flatten().collect();
        assert_eq!(boxes.len(), 45 - s);
        let (own, from0) = (mean_iou(&boxes, *s), mean_iou(&boxes, 0));
        let got = rows[i]["mean_iou"].as_f64().unwrap();
        assert!((got - own).abs() < 2e-3, "tre{i:02}: {got} vs {own}");
        if *s >= 8 {
            assert!((own - from0).abs() > 0.05, "tre{i:02}: {own} vs {from0}");
        }
    }
    let tre = &v["protocols"]["tre"]["variants"][0];
    let row = &tre["sequences"][0];
    assert_eq!(row["name"], "seq");
    assert_eq!(row["per_seed"][0]["runs"], 20);
    // pooled: every frame of every segment
    let frames: usize = starts.iter().map(|s| 45 - s).sum();
    assert_eq!(row["pooled"]["frames"], frames);
    assert_eq!(row["per_seed"][0]["frames"], frames);
    // the top-level rows are TRE's when OPE did not run
    assert_eq!(v["variants"][0]["protocol"], "tre");
}

/// The first line of each SRE run of a sequence whose first box is `first`.
fn sre_first_boxes(first: &str, frames: usize) -> Vec<Vec<f64>> {
    let d = tempfile::tempdir().unwrap();
    let seq = seq_with_first_box(d.path(), frames, first);
    let res = d.path().join("res");
    ok(&run(&[
        "eval",
        seq.to_str().unwrap(),
        "--protocol",
        "sre",
        "--backend",
        "cpu",
        "-q",
        "--results",
        res.to_str().unwrap(),
    ]));
    (0..12)
        .map(|k| {
            let f = res.join(format!("seq.sre{k:02}.txt"));
            let l = lines(&f);
            assert_eq!(l.len(), frames, "{}", f.display());
            nums(&l[0])
        })
        .collect()
}

/// SRE: the 12 first boxes of OTB's shiftInitBB.m from 41,61,23,31, whose 10 % is
/// fractional both ways (by hand: shifts of ceil(2.3) = 3 and ceil(3.1) = 4 px where
/// round would give 2 and 3, corners moved out by round(10 %) from the bottom-right
/// corner (63, 91), scales about the centre (52.5, 76.5) rounded), every run from frame 0
/// to the end.
#[test]
fn sre_runs_start_from_shifted_and_scaled_boxes() {
    let want: [[f64; 4]; 12] = [
        [38.0, 61.0, 23.0, 31.0], // left
        [44.0, 61.0, 23.0, 31.0], // right
        [41.0, 57.0, 23.0, 31.0], // up
        [41.0, 65.0, 23.0, 31.0], // down
        [39.0, 58.0, 25.0, 34.0], // top-left out to (round(38.7), round(57.9))
        [41.0, 58.0, 25.0, 34.0], // top-right: right edge round(65.3) = 65
        [39.0, 61.0, 25.0, 34.0], // bottom-left: bottom round(94.1) = 94
        [41.0, 61.0, 25.0, 34.0], // bottom-right
        [43.0, 64.0, 18.0, 25.0], // × 0.8: round(43.3, 64.1, 18.4, 24.8)
        [42.0, 63.0, 21.0, 28.0], // × 0.9: round(42.15, 62.55, 20.7, 27.9)
        [40.0, 59.0, 25.0, 34.0], // × 1.1: round(39.85, 59.45, 25.3, 34.1)
        [39.0, 58.0, 28.0, 37.0], // × 1.2: round(38.7, 57.9, 27.6, 37.2)
    ];
    let got = sre_first_boxes("41,61,23,31", 8);
    for (k, w) in want.iter().enumerate() {
        assert_eq!(got[k], w, "sre{k:02}");
    }
}

/// SRE at the frame's top-left corner, 1,1,23,31 in the 320 × 240 frame: OTB's boxes reach
/// outside it (left −2,1,23,31; up 1,−3,23,31; top-left −1,−2,25,34; × 1.1 0,−1,25,34;
/// × 1.2 −1,−2,28,37) and each run starts from that box clipped to the frame (the part
/// inside kept, as every first box), which is its file's first line.
#[test]
fn sre_runs_at_the_frame_edge_start_from_the_clipped_box() {
    let want: [[f64; 4]; 12] = [
        [1.0, 1.0, 20.0, 31.0], // left: −2…20 → 1…20
        [4.0, 1.0, 23.0, 31.0], // right
        [1.0, 1.0, 23.0, 27.0], // up: −3…27 → 1…27
        [1.0, 5.0, 23.0, 31.0], // down
        [1.0, 1.0, 23.0, 31.0], // top-left: −1…23 × −2…31
        [1.0, 1.0, 25.0, 31.0], // top-right: 1…25 × −2…31
        [1.0, 1.0, 23.0, 34.0], // bottom-left: −1…23 × 1…34
        [1.0, 1.0, 25.0, 34.0], // bottom-right
        [3.0, 4.0, 18.0, 25.0], // × 0.8
        [2.0, 3.0, 21.0, 28.0], // × 0.9
        [1.0, 1.0, 24.0, 32.0], // × 1.1: 0…24 × −1…32
        [1.0, 1.0, 26.0, 34.0], // × 1.2: −1…26 × −2…34
    ];
    let got = sre_first_boxes("1,1,23,31", 4);
    for (k, w) in want.iter().enumerate() {
        assert_eq!(got[k], w, "sre{k:02}");
    }
}

/// The AUC of `(score, IoU ≥ 0.5)` by counting every (positive, negative) pair, ties ½:
/// the test's own computation, not the library's.
fn pairwise_auc(pairs: &[(f32, bool)]) -> f64 {
    let pos: Vec<f32> = pairs.iter().filter(|p| p.1).map(|p| p.0).collect();
    let neg: Vec<f32> = pairs.iter().filter(|p| !p.1).map(|p| p.0).collect();
    assert!(!pos.is_empty() && !neg.is_empty(), "both classes needed");
    let mut twice = 0u64;
    for p in &pos {
        for n in &neg {
            twice += if p > n { 2 } else { (p == n) as u64 };
        }
    }
    twice as f64 / (2 * pos.len() * neg.len()) as f64
}

/// `confidence_auc` of an OPE run from its box and scores files: equal to what `--merge`
/// of those files alone reports (the run record `seq.run.json` taken away), and within
/// rounding of the tracking run's own (its scores have all their digits; the files keep 4,
/// so two frames' scores may tie there); `--merge` of the folder with its record gives the
/// run's own exactly. The ground truth is moved far away after frame 15, so that there are
/// frames with IoU < 0.5.
#[test]
fn confidence_auc_is_the_rank_statistic_of_the_files() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 30);
    let gt_path = seq.join("groundtruth_rect.txt");
    let mut gt = lines(&gt_path);
    for l in gt.iter_mut().skip(15) {
        *l = "250,190,20,20".into();
    }
    std::fs::write(&gt_path, gt.join("\n") + "\n").unwrap();
    let res = d.path().join("res");
    let (j, jm) = (d.path().join("e.json"), d.path().join("m.json"));
    let s = seq.to_str().unwrap();
    ok(&run(&[
        "eval",
        s,
        "--backend",
        "cpu",
        "-q",
        "--results",
        res.to_str().unwrap(),
        "--json",
        j.to_str().unwrap(),
    ]));
    // the files without the record
    let files = d.path().join("files");
    std::fs::create_dir(&files).unwrap();
    for f in ["seq.txt", "seq.scores.csv"] {
        std::fs::copy(res.join(f), files.join(f)).unwrap();
    }
    ok(&run(&[
        "eval",
        s,
        "-q",
        "--merge",
        files.to_str().unwrap(),
        "--json",
        jm.to_str().unwrap(),
    ]));
    let jr = d.path().join("r.json");
    ok(&run(&[
        "eval",
        s,
        "-q",
        "--merge",
        res.to_str().unwrap(),
        "--json",
        jr.to_str().unwrap(),
    ]));
    let tracks = read_tracks(&res.join("seq.txt"), Some(&res.join("seq.scores.csv"))).unwrap();
    let truth = read_otb_boxes(&gt_path).unwrap();
    let pairs: Vec<(f32, bool)> = truth
        .iter()
        .zip(&tracks)
        .filter_map(|(g, t)| g.map(|g: BBox| (t.score, g.iou(&t.bbox) >= 0.5)))
        .collect();
    let want = pairwise_auc(&pairs);
    let (v, m) = (json(&j), json(&jm));
    let merged = m["sequences"][0]["confidence_auc"].as_f64().unwrap();
    assert!((merged - want).abs() < 1e-12, "{merged} vs {want}");
    let tracked = v["sequences"][0]["confidence_auc"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&tracked));
    assert!((tracked - want).abs() < 0.02, "{tracked} vs {want}");
    assert_eq!(
        json(&jr)["sequences"][0]["confidence_auc"].as_f64(),
        Some(tracked)
    );
    // the same per sequence and overall (one run here), and in the failure detection
    let ope = &v["protocols"]["ope"]["variants"][0];
    assert_eq!(
        ope["sequences"][0]["confidence_auc"],
        v["sequences"][0]["confidence_auc"]
    );
    assert_eq!(
        ope["mean"]["confidence_auc"],
        v["sequences"][0]["confidence_auc"]
    );
    assert_eq!(
        v["failure_detection"][0]["confidence_auc"],
        ope["mean"]["confidence_auc"]
    );
}

/// The JSON of all three protocols: the keys of an OPE-only eval are there, with
/// `protocol` on every run row; `protocols` has each protocol's
/// per-sequence rows with the seed spread and the pooled failure detection.
#[test]
fn json_of_all_protocols_keeps_the_ope_keys() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 21);
    let j = d.path().join("e.json");
    let out = ok(&run(&[
        "eval",
        seq.to_str().unwrap(),
        "--protocol",
        "sre,ope,tre",
        "--seed",
        "3-4",
        "--backend",
        "cpu",
        "-q",
        "--json",
        j.to_str().unwrap(),
    ]));
    // a table per protocol, in OTB's order, and the failure detection over all runs
    let at = |s: &str| {
        out.find(s)
            .unwrap_or_else(|| panic!("{s:?} missing: {out}"))
    };
    assert!(
        at("OPE (") < at("TRE (") && at("TRE (") < at("SRE ("),
        "{out}"
    );
    assert!(
        out.contains("pooled over all runs of ope, tre, sre"),
        "{out}"
    );
    assert!(out.contains("conf-AUC"), "{out}");
    let v = json(&j);
    for k in [
        "sequences",
        "mean",
        "variants",
        "errors",
        "warnings",
        "seconds",
        "set",
        "protocols",
        "failure_detection",
    ] {
        assert!(v.get(k).is_some(), "top-level {k} missing");
    }
    let rows = v["sequences"].as_array().unwrap();
    // 2 seeds × (1 + 20 + 12) runs
    assert_eq!(rows.len(), 66);
    let ope: Vec<&Value> = rows.iter().filter(|r| r["protocol"] == "ope").collect();
    assert_eq!(ope.len(), 2);
    for k in [
        "name",
        "variant",
        "seed",
        "frames",
        "mean_iou",
        "auc",
        "precision_20px",
        "failures",
        "bobot",
        "lost_recall",
        "false_lost",
        "tracker_fps",
        "e2e_fps",
        "init_ms",
        "confidence_auc",
    ] {
        assert!(ope[0].get(k).is_some(), "OPE row key {k} missing");
    }
    assert_eq!(ope[0]["frames"], 21);
    assert!(ope[0].get("run").is_none(), "OPE rows as they were");
    // the headline rows stay OPE's
    assert_eq!(v["variants"][0]["protocol"], "ope");
    assert_eq!(v["mean"], v["variants"][0]["mean"]);
    for p in ["ope", "tre", "sre"] {
        let pv = &v["protocols"][p]["variants"][0];
        let row = &pv["sequences"][0];
        for k in [
            "mean_iou",
            "seed_min_mean_iou",
            "seed_max_mean_iou",
            "auc",
            "precision_20px",
            "failures",
            "lost_recall",
            "false_lost",
            "confidence_auc",
            "pooled",
            "per_seed",
        ] {
            assert!(row.get(k).is_some(), "{p}: sequence key {k} missing");
        }
        let per: Vec<f64> = row["per_seed"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| r["mean_iou"].as_f64().unwrap())
            .collect();
        assert_eq!(per.len(), 2);
        let (lo, hi) = (per[0].min(per[1]), per[0].max(per[1]));
        assert_eq!(row["seed_min_mean_iou"].as_f64(), Some(lo), "{p}");
        assert_eq!(row["seed_max_mean_iou"].as_f64(), Some(hi), "{p}");
        let mean = row["mean_iou"].as_f64().unwrap();
        assert!((mean - (per[0] + per[1]) / 2.0).abs() < 1e-12);
        let runs = [1, 20, 12][["ope", "tre", "sre"].iter().position(|x| *x == p).unwrap()];
        assert_eq!(row["pooled"]["runs"], 2 * runs, "{p}");
        let c = row["confidence_auc"].as_f64();
        assert!(c.is_none_or(|c| (0.0..=1.0).contains(&c)), "{p}: {c:?}");
        for k in ["lost_recall", "false_lost", "iou0_frames", "iou50_frames"] {
            assert!(pv["pooled"].get(k).is_some(), "{p}: pooled {k} missing");
        }
    }
    let fd = &v["failure_detection"][0];
    assert_eq!(fd["runs"], 66);
    assert_eq!(fd["protocols"], serde_json::json!(["ope", "tre", "sre"]));
}

/// `--resume` of protocol runs: the runs whose files are complete are read back, the
/// others tracked, and the JSON is the same as the uninterrupted eval's; a folder whose
/// record is of another protocol run is refused, naming both runs.
#[test]
fn resume_continues_protocol_runs() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 22);
    let res = d.path().join("res");
    let eval = |json: &Path, resume: bool| {
        let mut args = vec![
            "eval".to_string(),
            seq.to_str().unwrap().into(),
            "--protocol".into(),
            "tre,sre".into(),
            "--backend".into(),
            "cpu".into(),
            "--results".into(),
            res.to_str().unwrap().into(),
            "--json".into(),
            json.to_str().unwrap().into(),
        ];
        if resume {
            args.push("--resume".into());
        }
        bin().args(&args).output().unwrap()
    };
    let (j1, j2) = (d.path().join("1.json"), d.path().join("2.json"));
    ok(&eval(&j1, false));
    // as if killed: two runs never finished
    for stem in ["seq.tre05", "seq.sre11"] {
        std::fs::remove_file(res.join(format!("{stem}.run.json"))).unwrap();
    }
    let o = eval(&j2, true);
    ok(&o);
    assert!(
        stderr(&o).contains("--resume: 30 of 32 runs complete"),
        "{}",
        stderr(&o)
    );
    let iou = |v: &Value| -> Vec<(String, f64)> {
        v["sequences"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                (
                    r["run"].as_str().unwrap().to_string(),
                    r["mean_iou"].as_f64().unwrap(),
                )
            })
            .collect()
    };
    assert_eq!(iou(&json(&j1)), iou(&json(&j2)));
    // another run's record under this run's name
    std::fs::copy(
        res.join("seq.tre07.run.json"),
        res.join("seq.tre08.run.json"),
    )
    .unwrap();
    let o = eval(&j2, true);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("seq.tre08.run.json") && e.contains("tre07 from frame"),
        "{e}"
    );
}

/// `--seed 0-2` is `--seed 0,1,2`: the same runs and results; a range that runs backwards
/// or repeats a seed is a usage error naming `--seed`.
#[test]
fn seed_ranges_are_seed_lists() {
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 8);
    let eval = |seeds: &str, j: &Path| {
        run(&[
            "eval",
            seq.to_str().unwrap(),
            "--seed",
            seeds,
            "--backend",
            "cpu",
            "-q",
            "--json",
            j.to_str().unwrap(),
        ])
    };
    let (a, b) = (d.path().join("a.json"), d.path().join("b.json"));
    let out = ok(&eval("0-2", &a));
    assert!(out.contains("mean over seeds [0, 1, 2]"), "{out}");
    ok(&eval("0,1,2", &b));
    let rows = |p: &Path| -> Vec<(u64, f64)> {
        json(p)["sequences"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| (r["seed"].as_u64().unwrap(), r["mean_iou"].as_f64().unwrap()))
            .collect()
    };
    assert_eq!(rows(&a), rows(&b));
    assert_eq!(rows(&a).iter().map(|r| r.0).collect::<Vec<_>>(), [0, 1, 2]);
    for (bad, needle) in [
        ("2-0", "runs backwards"),
        ("0-2,1", "seed 1 is given twice"),
        ("x", "is not a seed"),
    ] {
        let o = eval(bad, &a);
        assert_eq!(o.status.code(), Some(2), "{bad}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains("--seed") && e.contains(needle), "{bad}: {e}");
    }
}

/// A TRE run of a video file: its first frames are decoded and dropped, its box file has
/// L − s lines and starts on the ground truth at s. Needs ffmpeg (SKIP without it unless
/// LLNF_REQUIRE_FFMPEG=1).
#[test]
fn tre_of_a_video_file_starts_at_its_frame() {
    let have = std::process::Command::new("ffmpeg")
        .arg("-version")
        .output()
        .is_ok();
    if !have {
        if std::env::var("LLNF_REQUIRE_FFMPEG").is_ok_and(|v| v == "1") {
            panic!("LLNF_REQUIRE_FFMPEG=1 but ffmpeg is not on PATH");
        }
        eprintln!("SKIP tre_of_a_video_file_starts_at_its_frame: no ffmpeg on PATH");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 24);
    let vids = d.path().join("videos");
    std::fs::create_dir_all(&vids).unwrap();
    let clip = vids.join("clip.mp4");
    let enc = std::process::Command::new("ffmpeg")
        .args(["-loglevel", "error", "-framerate", "25", "-i"])
        .arg(seq.join("img/%04d.png"))
        .args(["-c:v", "mpeg4", "-q:v", "2", "-pix_fmt", "yuv420p"])
        .arg(&clip)
        .output()
        .unwrap();
    assert!(enc.status.success(), "{}", stderr(&enc));
    std::fs::copy(seq.join("groundtruth_rect.txt"), vids.join("clip.txt")).unwrap();
    let res = d.path().join("res");
    ok(&run(&[
        "eval",
        clip.to_str().unwrap(),
        "--protocol",
        "tre",
        "--backend",
        "cpu",
        "-q",
        "--results",
        res.to_str().unwrap(),
    ]));
    let gt = lines(&vids.join("clip.txt"));
    // 24 frames: the last frame leaving 20 is the 5th (E = 5): run 19 starts at 4, run 10
    // on floor(10·5/19) = 2
    for (i, s) in [(19usize, 4usize), (10, 2), (0, 0)] {
        let f = res.join(format!("clip.tre{i:02}.txt"));
        assert_eq!(lines(&f).len(), 24 - s, "{}", f.display());
        assert_box(&f, &nums(&gt[s]));
    }
}

/// TRE through the GPU lockstep batches: the same start frames as on the CPU and, run by
/// run, the CPU run's files within the parity tolerance (boxes 0.05 px, scores 1e-3, found
/// flags equal; SKIP without an adapter unless LLNF_REQUIRE_GPU=1).
#[test]
fn tre_runs_in_gpu_batches() {
    if common::gpu_context("tre_runs_in_gpu_batches").is_none() {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let seq = write_seq(d.path(), 22);
    let eval = |backend: &str| {
        let res = d.path().join(backend);
        let mut args = vec![
            "eval",
            seq.to_str().unwrap(),
            "--protocol",
            "tre",
            "--backend",
            backend,
            "--results",
            res.to_str().unwrap(),
        ];
        if backend == "gpu" {
            args.extend(["--batch-size", "8"]);
        }
        let o = run(&args);
        ok(&o);
        (res, stderr(&o))
    };
    let (res, e) = eval("gpu");
    assert!(e.contains("in GPU batches"), "{e}");
    let (cpu, _) = eval("cpu");
    let gt = lines(&seq.join("groundtruth_rect.txt"));
    // 22 frames: the last frame leaving 20 is the 3rd (E = 3): floor(k·3/19) is 0 for
    // k < 7, 1 for 7…12, 2 for 13…18, and run 19 starts on 2
    for (i, s) in [(0usize, 0usize), (6, 0), (7, 1), (12, 1), (13, 2), (19, 2)] {
        let f = res.join(format!("seq.tre{i:02}.txt"));
        assert_eq!(lines(&f).len(), 22 - s, "{}", f.display());
        assert_box(&f, &nums(&gt[s]));
    }
    for i in 0..20 {
        let name = |ext: &str| format!("seq.tre{i:02}.{ext}");
        let (g, c) = (lines(&res.join(name("txt"))), lines(&cpu.join(name("txt"))));
        assert_eq!(g.len(), c.len(), "{}", name("txt"));
        for (k, (a, b)) in g.iter().zip(&c).enumerate() {
            let close = nums(a)
                .iter()
                .zip(nums(b))
                .all(|(x, y)| (x - y).abs() <= 0.05);
            assert!(close, "{} line {}: gpu {a} cpu {b}", name("txt"), k + 1);
        }
        let (g, c) = (
            lines(&res.join(name("scores.csv"))),
            lines(&cpu.join(name("scores.csv"))),
        );
        assert_eq!(g.len(), c.len(), "{}", name("scores.csv"));
        for (a, b) in g.iter().zip(&c).skip(1) {
            let (x, y) = (nums(a), nums(b));
            assert_eq!(x[..2], y[..2], "{}: gpu {a} cpu {b}", name("scores.csv"));
            assert!(
                (x[2] - y[2]).abs() <= 1e-3,
                "{}: gpu {a} cpu {b}",
                name("scores.csv")
            );
        }
    }
}
