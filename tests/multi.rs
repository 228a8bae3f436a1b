//! Many targets in one pass (`MultiTracker`, `track --targets`): each target's boxes equal
//! those of a single-target run with its derived seed, on the CPU and on the GPU (lavapipe
//! in CI), whatever the other targets are; a target that cannot start is an error naming its
//! line and leaves the others alone.

mod common;

use common::bin;
use llnf_track::eval::synth;
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};
use llnf_track::multi::{MultiBackend, MultiTracker, TargetSpec, derive_seed};
use llnf_track::{BBox, Frame, Track, Tracker, TrackerConfig};
use std::collections::BTreeMap;
use std::path::Path;

const FRAMES: usize = 36;

fn frames() -> (Vec<Frame>, Vec<Option<BBox>>) {
    let s = synth::generate("distractor", 4).unwrap();
    (s.frames[..FRAMES].to_vec(), s.groundtruth)
}

/// Three targets on different start frames (the object from frame 1, the same object from
/// frame 9, a patch of background from frame 4), and one whose box lies outside the frame.
fn specs(gt: &[Option<BBox>]) -> Vec<TargetSpec> {
    vec![
        TargetSpec {
            id: 4,
            start: 0,
            bbox: gt[0].unwrap(),
            line: 2,
        },
        TargetSpec {
            id: 11,
            start: 8,
            bbox: gt[8].unwrap(),
            line: 3,
        },
        TargetSpec {
            id: 2,
            start: 3,
            bbox: BBox::new(20.0, 30.0, 40.0, 32.0),
            line: 4,
        },
        TargetSpec {
            id: 7,
            start: 5,
            bbox: BBox::new(5000.0, 10.0, 20.0, 20.0),
            line: 5,
        },
    ]
}

fn run_multi(
    frames: &[Frame],
    specs: Vec<TargetSpec>,
    backend: MultiBackend,
) -> (BTreeMap<u32, Vec<(usize, Track)>>, MultiTracker) {
    let cfg = TrackerConfig {
        seed: 3,
        ..Default::default()
    };
    let mut mt = MultiTracker::new(cfg, specs, backend).unwrap();
    let mut out: BTreeMap<u32, Vec<(usize, Track)>> = BTreeMap::new();
    for f in frames {
        for t in mt.step(f).unwrap() {
            out.entry(t.id).or_default().push((t.frame, t.track));
        }
    }
    (out, mt)
}

/// The single-target run of `spec`: its own tracker with the derived seed, from its frame.
fn run_single(frames: &[Frame], spec: &TargetSpec) -> Vec<(usize, Track)> {
    let cfg = TrackerConfig {
        seed: derive_seed(3, spec.id),
        ..Default::default()
    };
    let mut tr = Tracker::new(cfg).unwrap();
    let f0 = &frames[spec.start];
    tr.init(f0, spec.bbox).unwrap();
    let mut v = vec![(
        spec.start,
        Track {
            bbox: spec.bbox.clip_to(f0.width, f0.height),
            found: true,
            score: tr.first_score(),
        },
    )];
    for (k, f) in frames.iter().enumerate().skip(spec.start + 1) {
        v.push((k, tr.update(f).unwrap()));
    }
    v
}

fn max_px(a: &[(usize, Track)], b: &[(usize, Track)]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|((ka, ta), (kb, tb))| {
            assert_eq!(ka, kb);
            assert_eq!(ta.found, tb.found, "frame {ka}");
            [
                ta.bbox.x - tb.bbox.x,
                ta.bbox.y - tb.bbox.y,
                ta.bbox.w - tb.bbox.w,
                ta.bbox.h - tb.bbox.h,
            ]
            .iter()
            .fold(0f32, |m, d| m.max(d.abs()))
        })
        .fold(0.0, f32::max)
}

fn check_failure(mt: &MultiTracker) {
    let f = mt.failures();
    assert_eq!(f.len(), 1, "{f:?}");
    assert_eq!((f[0].spec.id, f[0].spec.line, f[0].frame), (7, 5, 5));
    assert!(f[0].error.to_string().contains("outside"), "{}", f[0].error);
}

#[test]
fn cpu_targets_equal_their_single_runs_and_ignore_each_other() {
    let (frames, gt) = frames();
    let all = specs(&gt);
    let (multi, mt) = run_multi(&frames, all.clone(), MultiBackend::Cpu { threads: 2 });
    check_failure(&mt);
    assert!(!multi.contains_key(&7), "the failed target has no rows");
    for s in all.iter().filter(|s| s.id != 7) {
        let m = &multi[&s.id];
        // a row per frame from the start frame, lost or not
        assert_eq!(m.len(), FRAMES - s.start, "target {}", s.id);
        assert_eq!(
            max_px(m, &run_single(&frames, s)),
            0.0,
            "target {} vs its single run",
            s.id
        );
    }
    // one target alone, on one thread: the same boxes (independent of the others)
    let (alone, _) = run_multi(&frames, vec![all[1]], MultiBackend::Cpu { threads: 1 });
    assert_eq!(alone[&11], multi[&11]);
    // the same object started on two frames: both follow it
    let last = |id: u32| multi[&id].last().unwrap().1.bbox;
    assert!(last(4).iou(&last(11)) > 0.7, "{} vs {}", last(4), last(11));
}

#[test]
fn gpu_targets_equal_their_single_runs_in_one_dispatch_per_frame() {
    let Some(ctx) =
        common::gpu_context("gpu_targets_equal_their_single_runs_in_one_dispatch_per_frame")
    else {
        return;
    };
    let (frames, gt) = frames();
    let all = specs(&gt);
    let backend = MultiBackend::Gpu {
        ctx: Box::new(ctx),
        threads: 2,
    };
    let (multi, mt) = run_multi(&frames, all.clone(), backend);
    check_failure(&mt);
    assert_eq!(mt.backend_name(), "gpu");
    // one dispatch per frame after the first, the frame uploaded once: never more words
    // than the frame's pixels plus a 192-word colour table per target
    let tm = mt.timing();
    assert_eq!(tm.gpu_dispatches, FRAMES - 1);
    let (w, h) = (frames[0].width as usize, frames[0].height as usize);
    assert!(
        tm.gpu_pixel_words <= (FRAMES - 1) * (w * h + 3 * 192),
        "{} words for {} frames of {w}x{h}",
        tm.gpu_pixel_words,
        FRAMES - 1
    );
    for s in all.iter().filter(|s| s.id != 7) {
        // the parity tests' tolerance (measured 0 on these frames)
        let d = max_px(&multi[&s.id], &run_single(&frames, s));
        assert!(d <= 0.05, "target {}: {d} px from its single CPU run", s.id);
    }
    // independence on the GPU: a target alone in the batch gets the same boxes
    let ctx = GpuContext::new(AdapterChoice::Any).unwrap();
    let (alone, _) = run_multi(
        &frames,
        vec![all[2]],
        MultiBackend::Gpu {
            ctx: Box::new(ctx),
            threads: 1,
        },
    );
    assert_eq!(alone[&2], multi[&2]);
}

#[test]
fn targets_on_one_frame_share_its_upload() {
    let Some(mut ctx) = common::gpu_context("targets_on_one_frame_share_its_upload") else {
        return;
    };
    use llnf_track::evaluator::gpu::BatchItem;
    use llnf_track::features::FeatureParams;
    use llnf_track::model::llnf::Llnf;
    let (frames, _) = frames();
    let f = &frames[0];
    let copy = f.clone();
    // two overlapping point sets: 20x20 and 30x30 windows' worth, radius 2
    let a: Vec<[u32; 2]> = (10..30)
        .flat_map(|y| (10..30).map(move |x| [x, y]))
        .collect();
    let b: Vec<[u32; 2]> = (20..50)
        .flat_map(|y| (20..50).map(move |x| [x, y]))
        .collect();
    let params = FeatureParams {
        radius: 2,
        ..FeatureParams::default()
    };
    let model = Llnf::default();
    let item = |frame, points| BatchItem {
        frame,
        points,
        params,
        model: &model,
    };
    let mut out = Vec::new();
    ctx.features_batch(&[item(f, &a), item(f, &b)], &mut out)
        .unwrap();
    let shared = ctx.last_upload_words();
    let shared_out = out.clone();
    // the same pixels as two frames: two crops
    ctx.features_batch(&[item(f, &a), item(&copy, &b)], &mut out)
        .unwrap();
    let separate = ctx.last_upload_words();
    assert_eq!(out, shared_out, "the same features either way");
    // union of the windows (8..=51)^2 = 44^2 once, against 24^2 + 34^2
    assert_eq!(shared, 44 * 44);
    assert_eq!(separate, 24 * 24 + 34 * 34);
}

#[test]
fn duplicate_ids_are_refused_naming_both_lines() {
    let (_, gt) = frames();
    let mut s = specs(&gt);
    s[2].id = 4;
    let e = MultiTracker::new(
        TrackerConfig::default(),
        s,
        MultiBackend::Cpu { threads: 1 },
    )
    .err()
    .expect("a duplicate id");
    assert!(
        e.to_string().contains("line 4") && e.to_string().contains("line 2"),
        "{e}"
    );
}

#[test]
fn track_targets_writes_mot_rows_and_names_the_bad_line() {
    let d = tempfile::tempdir().unwrap();
    let seq = common::write_seq(d.path(), 12);
    let gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt")).unwrap();
    let first = gt.lines().next().unwrap();
    let fourth = gt.lines().nth(3).unwrap();
    let targets = d.path().join("targets.txt");
    std::fs::write(
        &targets,
        format!("# id,frame,x,y,w,h\n1,1,{first}\n3,4,{fourth}\n8,2,900,900,10,10\n"),
    )
    .unwrap();
    let out = d.path().join("mot.csv");
    let stats = d.path().join("stats.json");
    let run = |more: &[&Path]| {
        let mut c = bin();
        c.args([
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "cpu",
            "--targets",
        ]);
        c.arg(&targets).args(more).output().unwrap()
    };
    let o = run(&[Path::new("-o"), &out, Path::new("--stats"), &stats]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("targets.txt line 4: target 8") && err.contains("outside"),
        "{err}"
    );
    let rows: Vec<Vec<String>> = std::fs::read_to_string(&out)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    // target 1 on frames 1..=12, target 3 on 4..=12, none for 8
    assert_eq!(rows.len(), 12 + 9);
    for r in &rows {
        assert_eq!(r.len(), 10, "{r:?}");
        assert_eq!(&r[7..], ["-1", "-1", "-1"]);
        let conf: f32 = r[6].parse().unwrap();
        assert!(conf.is_finite(), "{r:?}");
    }
    assert_eq!(rows[0][..6].join(","), format!("1,1,{first}"));
    assert_eq!(rows.iter().filter(|r| r[1] == "3").count(), 9);
    // target 1's boxes are a single-target run's with the derived seed
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(v["targets"], 3);
    assert_eq!(v["frames"], 12);
    assert_eq!(v["target_updates"], 11 + 8);
    assert!(v["target_updates_per_s"].as_f64().unwrap() > 0.0);
    for k in ["decode", "features_llnf", "rest"] {
        assert!(v["per_frame_ms"][k].as_f64().unwrap() >= 0.0, "{k}");
    }
    assert_eq!(v["failed_targets"][0]["line"], 4);
    let seed = v["target_seeds"]["1"].as_u64().unwrap();
    let single = d.path().join("single.txt");
    let o = bin()
        .args([
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "cpu",
            "-q",
            "--seed",
        ])
        .arg(seed.to_string())
        .arg("-o")
        .arg(&single)
        .output()
        .unwrap();
    assert!(o.status.success());
    let mine: Vec<String> = rows
        .iter()
        .filter(|r| r[1] == "1")
        .map(|r| r[2..6].join(","))
        .collect();
    let single: Vec<String> = std::fs::read_to_string(&single)
        .unwrap()
        .lines()
        .map(String::from)
        .collect();
    assert_eq!(mine, single);
    // the scores file: frame,id,found,score
    let sc = std::fs::read_to_string(d.path().join("mot.scores.csv")).unwrap();
    assert_eq!(sc.lines().next(), Some("frame,id,found,score"));
    assert_eq!(sc.lines().count(), 1 + 21);
    // a malformed line is a usage error naming the file and line, before any tracking
    std::fs::write(&targets, "1,1,10,10,5,5\n2,1,10,10\n").unwrap();
    let o = run(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("targets.txt line 2: expected id,frame,x,y,w,h"),
        "{err}"
    );
    assert!(o.stdout.is_empty());
}

#[test]
fn track_targets_leaves_no_empty_files_when_nothing_is_tracked() {
    let d = tempfile::tempdir().unwrap();
    let seq = common::write_seq(d.path(), 3);
    std::fs::write(seq.join("img").join("0001.png"), b"not a png").unwrap();
    let targets = d.path().join("t.txt");
    std::fs::write(&targets, "1,1,10,10,20,20\n").unwrap();
    let out = d.path().join("out").join("mot.csv");
    let o = bin()
        .args([
            "track",
            seq.to_str().unwrap(),
            "--backend",
            "cpu",
            "-q",
            "--targets",
        ])
        .arg(&targets)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("0001.png"), "{err}");
    assert!(!out.exists() && !out.with_file_name("mot.scores.csv").exists());
}

/// A corrupt frame mid-sequence: every live target holds its last box, flagged not found,
/// the frame is named and counted, the run goes on and exits 1; with `--strict` it stops
/// there, the rows up to it written.
#[test]
fn track_targets_holds_the_boxes_over_a_corrupt_frame() {
    let d = tempfile::tempdir().unwrap();
    let seq = common::write_seq(d.path(), 8);
    let gt = std::fs::read_to_string(seq.join("groundtruth_rect.txt")).unwrap();
    let first = gt.lines().next().unwrap();
    let targets = d.path().join("t.txt");
    std::fs::write(&targets, format!("1,1,{first}\n2,1,20,20,30,30\n")).unwrap();
    std::fs::write(seq.join("img/0005.png"), b"not a png").unwrap();
    let (out, stats) = (d.path().join("mot.csv"), d.path().join("s.json"));
    let run = |strict: bool| {
        let mut c = bin();
        c.args(["track", seq.to_str().unwrap(), "--backend", "cpu", "-q"])
            .arg("--targets")
            .arg(&targets)
            .arg("-o")
            .arg(&out)
            .arg("--stats")
            .arg(&stats);
        if strict {
            c.arg("--strict");
        }
        c.output().unwrap()
    };
    let rows = || -> Vec<Vec<String>> {
        std::fs::read_to_string(&out)
            .unwrap()
            .lines()
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let o = run(false);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("0005.png"), "{err}");
    let r = rows();
    assert_eq!(r.len(), 2 * 8, "every target on every frame");
    for id in ["1", "2"] {
        let at = |f: &str| {
            r.iter()
                .find(|x| x[0] == f && x[1] == id)
                .unwrap_or_else(|| panic!("no row of {id} on frame {f}"))[2..6]
                .join(",")
        };
        assert_eq!(at("5"), at("4"), "target {id}: frame 5 holds frame 4's box");
    }
    let sc = std::fs::read_to_string(d.path().join("mot.scores.csv")).unwrap();
    let lost: Vec<&str> = sc
        .lines()
        .filter(|l| l.split(',').nth(2) == Some("0"))
        .collect();
    assert!(
        lost.iter().filter(|l| l.starts_with("5,")).count() == 2,
        "both targets not found on frame 5: {sc}"
    );
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&stats).unwrap()).unwrap();
    assert_eq!(v["bad_frames"], 1, "{v}");
    let o = run(true);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let line = err
        .lines()
        .rfind(|l| l.starts_with("llnf-track: error"))
        .unwrap_or_default();
    assert!(
        line.contains("0005.png") && line.contains("stopped after 4 frame(s)"),
        "{err}"
    );
    assert_eq!(rows().len(), 2 * 4, "the rows of frames 1-4");
}
