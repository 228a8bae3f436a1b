//! End-to-end tracking on the synthetic scenarios and on the real Crossing sequence, with
//! mean-IoU floors a few points under what was measured (README, "Results"), and
//! determinism. CPU backend (the GPU gives the same boxes: see parity.rs).

mod common;

use llnf_track::eval::metrics::{Scores, score};
use llnf_track::eval::runner::{FrameSource, RunOptions, RunResult, run};
use llnf_track::eval::synth;
use llnf_track::frame::Frame;
use llnf_track::{BBox, Backend, Preset, Tracker, TrackerConfig};

fn track(cfg: &TrackerConfig, frames: &[Frame], init: BBox) -> RunResult {
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    run(cfg, init, FrameSource::memory(frames), opts, |_| {}).unwrap()
}

fn synth_score(name: &str, cfg: &TrackerConfig) -> (Scores, RunResult) {
    let s = synth::generate(name, 1).unwrap();
    let r = track(cfg, &s.frames, s.groundtruth[0].unwrap());
    (score(&s.groundtruth, &r.reported(), &r.boxes()), r)
}

fn default_cfg() -> TrackerConfig {
    TrackerConfig {
        seed: 1,
        ..TrackerConfig::default()
    }
}

fn assert_floor(name: &str, floor: f64) {
    let (s, _) = synth_score(name, &default_cfg());
    eprintln!(
        "{name}: mean IoU {:.1} % (floor {floor})",
        100.0 * s.mean_iou
    );
    assert!(
        100.0 * s.mean_iou >= floor,
        "{name}: mean IoU {:.1} % below the floor {floor} %",
        100.0 * s.mean_iou
    );
}

#[test]
fn smooth_motion() {
    assert_floor("smooth", 94.0);
}

#[test]
fn fast_motion() {
    assert_floor("fast", 94.0);
}

#[test]
fn scale_change() {
    assert_floor("scale", 93.0);
}

#[test]
fn similar_coloured_distractor() {
    assert_floor("distractor", 94.0);
}

/// The light dims to 55 % and warms (an affine change per channel): the LLNF's colours
/// drift from the first frame's, and the fused estimate stays on the target. Measured
/// 95.8 % (seed 1).
#[test]
fn illumination_change() {
    assert_floor("illumination", 94.0);
}

/// The camera pans: the whole scene moves under the target. Measured 97.5 % (seed 1).
#[test]
fn camera_pan() {
    assert_floor("pan", 96.0);
}

/// Sensor noise on every frame: the features are window means, the filter's are gradient
/// histograms, both smooth it out.
#[test]
fn sensor_noise() {
    assert_floor("noise", NOISE_FLOOR);
}

/// Measured 95.0 % (seed 1).
const NOISE_FLOOR: f64 = 92.0;

/// Full occlusion: the target is reported lost while hidden and found again afterwards.
#[test]
fn full_occlusion_and_reappearance() {
    let s = synth::generate("occlusion", 1).unwrap();
    let r = track(&default_cfg(), &s.frames, s.groundtruth[0].unwrap());
    let sc = score(&s.groundtruth, &r.reported(), &r.boxes());
    eprintln!("occlusion: mean IoU {:.1} %", 100.0 * sc.mean_iou);
    assert!(
        100.0 * sc.mean_iou >= OCCLUSION_FLOOR,
        "occlusion: mean IoU {:.1} %",
        100.0 * sc.mean_iou
    );
    let hidden: Vec<usize> = (0..s.groundtruth.len())
        .filter(|&i| s.groundtruth[i].is_none())
        .collect();
    let lost_while_hidden = hidden.iter().filter(|&&i| !r.tracks[i].found).count();
    // measured: all 8 hidden frames lost
    assert!(
        lost_while_hidden * 8 >= hidden.len() * 7,
        "lost on only {lost_while_hidden} of {} hidden frames",
        hidden.len()
    );
}

/// Measured 87.3 % (seed 1).
const OCCLUSION_FLOOR: f64 = 85.0;

/// After the occlusion of synthetic seed 3 a background look-alike is near where the
/// target reappears: the LLNF path alone (`cf=0`) takes it and stays on it while the target
/// walks away (measured 40.3 %); the default's correlation filter does not take it
/// (measured 87.8 %).
#[test]
fn a_look_alike_after_occlusion_is_not_taken() {
    let s = synth::generate("occlusion", 3).unwrap();
    let init = s.groundtruth[0].unwrap();
    let mean = |cfg: &TrackerConfig| {
        let r = track(cfg, &s.frames, init);
        100.0 * score(&s.groundtruth, &r.reported(), &r.boxes()).mean_iou
    };
    let cfg = TrackerConfig {
        seed: 3,
        ..TrackerConfig::default()
    };
    let mut llnf = cfg.clone();
    llnf.cf.enabled = false;
    let (a, b) = (mean(&cfg), mean(&llnf));
    eprintln!(
        "occlusion seed 3: default {a:.1} % (floor {OCCLUSION_SEED3_FLOOR}), LLNF path {b:.1} %"
    );
    assert!(a >= OCCLUSION_SEED3_FLOOR, "the default: {a:.1} %");
    assert!(
        b < a - 30.0,
        "the LLNF path alone {b:.1} %: the scene has no look-alike to take"
    );
}

const OCCLUSION_SEED3_FLOOR: f64 = 86.0;

/// The paper preset, as written: it runs every frame, but the whole-frame sample share
/// inside the box is tiny (docs/method.md §7), no rule says "object", and the target is
/// lost at once (measured 2.2 % on smooth, seed 1; 33.7 % before the preset followed eq. 5's
/// per-iteration g_best and drew distinct initial centres: both numbers are a method that
/// does not track, which this test pins down).
#[test]
fn paper_preset_runs_and_scores_as_measured() {
    let cfg = TrackerConfig {
        seed: 1,
        ..TrackerConfig::preset(Preset::Paper)
    };
    let (s, r) = synth_score("smooth", &cfg);
    eprintln!("paper preset, smooth: mean IoU {:.1} %", 100.0 * s.mean_iou);
    assert!(100.0 * s.mean_iou < 10.0, "{}", s.mean_iou);
    assert_eq!(r.tracks.len(), 80);
    // the rest of the frames are reported lost, not silently wrong
    let lost = r.tracks.iter().filter(|t| !t.found).count();
    assert!(lost >= 70, "only {lost} of 80 frames reported lost");
    let seq = synth::generate("smooth", 1).unwrap();
    let mut t = Tracker::new(cfg).unwrap();
    t.init(&seq.frames[0], seq.groundtruth[0].unwrap()).unwrap();
    assert!(
        t.init_info().inside_share < 0.05,
        "{}",
        t.init_info().inside_share
    );
}

/// Every clusterer behind the same interface tracks the smooth and the fast sequence, each
/// to a floor a few points under what it was measured at (the clusterers differ on fast).
#[test]
fn every_clusterer_tracks() {
    use llnf_track::model::ClustererKind;
    for (scene, c, floor) in [
        ("smooth", ClustererKind::Pso, 93.0),
        ("smooth", ClustererKind::Ga, 93.0),
        ("smooth", ClustererKind::Kmeans, 93.0),
        // measured 96.7, 91.8 and 96.5 %
        ("fast", ClustererKind::Pso, 93.0),
        ("fast", ClustererKind::Ga, 89.0),
        ("fast", ClustererKind::Kmeans, 93.0),
    ] {
        let mut cfg = default_cfg();
        cfg.clustering.clusterer = c;
        let (s, _) = synth_score(scene, &cfg);
        eprintln!("{scene} {c}: {:.1} %", 100.0 * s.mean_iou);
        assert!(
            100.0 * s.mean_iou >= floor,
            "{scene} {c}: {:.1} % below the floor {floor} %",
            100.0 * s.mean_iou
        );
    }
}

#[test]
fn same_seed_same_boxes_other_seed_other_model() {
    for preset in [Preset::Paper, Preset::Default] {
        let cfg = TrackerConfig {
            seed: 5,
            ..TrackerConfig::preset(preset)
        };
        let (_, a) = synth_score("pan", &cfg);
        let (_, b) = synth_score("pan", &cfg);
        assert_eq!(a.boxes(), b.boxes(), "{preset}: same seed, other boxes");
        let s = synth::generate("pan", 1).unwrap();
        let model = |seed| {
            let mut t = Tracker::new(TrackerConfig {
                seed,
                ..cfg.clone()
            })
            .unwrap();
            t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
            t.model().clone()
        };
        assert_eq!(model(5), model(5));
        assert_ne!(
            model(5),
            model(6),
            "{preset}: the seed must drive the random draws"
        );
    }
}

#[test]
fn box_partly_outside_is_clipped_and_tracked() {
    let s = synth::generate("smooth", 1).unwrap();
    let g = s.groundtruth[0].unwrap();
    let mut t = Tracker::new(default_cfg()).unwrap();
    // a box that sticks out of the frame on the left/top: clipped, no error
    t.init(
        &s.frames[0],
        BBox::new(-10.0, -10.0, g.x + g.w + 10.0, g.y + g.h + 10.0),
    )
    .unwrap();
    t.update(&s.frames[1]).unwrap();
    let mut t = Tracker::new(default_cfg()).unwrap();
    assert!(
        t.init(&s.frames[0], BBox::new(400.0, 10.0, 20.0, 20.0))
            .is_err()
    );
    assert!(
        t.init(&s.frames[0], BBox::new(10.0, 10.0, 0.0, 20.0))
            .is_err()
    );
    assert!(
        t.init(&s.frames[0], BBox::new(10.0, 10.0, f32::NAN, 20.0))
            .is_err()
    );
    let mut u = Tracker::new(default_cfg()).unwrap();
    assert!(matches!(
        u.update(&s.frames[0]),
        Err(llnf_track::Error::NotInitialised)
    ));
}

/// A real OTB sequence of `../shared/data/otb` tracked with `cfg`: (ground truth, result).
fn real(name: &str, test: &str, cfg: &TrackerConfig) -> Option<(Vec<Option<BBox>>, RunResult)> {
    let dir = common::otb(name, test)?;
    let seq = llnf_track::eval::formats::open_otb(&dir).unwrap();
    let frames: Vec<Frame> = seq.frames.iter().map(|p| Frame::load(p).unwrap()).collect();
    let r = track(cfg, &frames, seq.groundtruth[0].unwrap());
    Some((seq.groundtruth, r))
}

/// Seeds 0–2 of a real sequence: each seed's mean IoU at least `floor` %, and at most 10 %
/// of the frames with IoU ≥ 0.5 flagged lost.
fn assert_real_floor(name: &str, floor: f64) {
    for seed in 0..3 {
        let cfg = TrackerConfig {
            seed,
            ..TrackerConfig::default()
        };
        let Some((gt, r)) = real(name, name, &cfg) else {
            return;
        };
        let s = score(&gt, &r.reported(), &r.boxes());
        eprintln!(
            "{name} seed {seed}: mean IoU {:.1} %, AUC {:.3}, P@20 {:.3}, false lost {:?}",
            100.0 * s.mean_iou,
            s.auc,
            s.precision_20px,
            s.false_lost
        );
        assert!(
            100.0 * s.mean_iou >= floor,
            "{name} seed {seed}: mean IoU {:.1} % below the floor {floor} %",
            100.0 * s.mean_iou
        );
        // found while on the target: at most 10 % of the good frames flagged lost
        assert!(
            s.false_lost.unwrap() <= 0.1,
            "{name} seed {seed}: false lost {:?}",
            s.false_lost
        );
    }
}

/// The walker shrinks with perspective and casts a shadow; cars pass in front. Measured
/// 80.9 / 80.8 / 81.2 % (seeds 0–2).
#[test]
fn real_sequence_crossing() {
    assert_real_floor("Crossing", 80.0);
}

/// A hand-held camera, a walker whose size shrinks, passers-by crossing in front. Measured
/// 94.8 / 94.9 / 94.6 % (seeds 0–2).
#[test]
fn real_sequence_bobot_ped_a() {
    assert_real_floor("BoBoT-ped-a", 94.0);
}

/// Around frame 230 of BoBoT-ped-a a passer-by in the same blue jeans crosses in front of
/// the target. The LLNF's colours alone follow the passer-by and never return (IoU 0 from
/// frame ~240, while still flagged found); the correlation filter, which knows where in the
/// box each part belongs, keeps the target.
#[test]
fn look_alike_crossing_keeps_the_target() {
    let after = |cfg: &TrackerConfig| {
        let (gt, r) = real("BoBoT-ped-a", "look_alike_crossing_keeps_the_target", cfg)?;
        let ious: Vec<f32> = (260..300)
            .map(|i| gt[i].unwrap().iou(&r.tracks[i].bbox))
            .collect();
        Some(ious.iter().sum::<f32>() / ious.len() as f32)
    };
    let on = TrackerConfig::default();
    let Some(with) = after(&on) else {
        return;
    };
    let mut off = on.clone();
    off.cf.enabled = false;
    let without = after(&off).unwrap();
    eprintln!("frames 261-300: mean IoU {with:.4} with the filter, {without:.4} without");
    assert!(
        with >= LOOK_ALIKE_FLOOR,
        "with the filter: {with:.3} below the floor {LOOK_ALIKE_FLOOR}"
    );
    assert!(
        without < 0.5,
        "without the filter {without:.2}: the case does not test it"
    );
}

/// Frames 261–300 of BoBoT-ped-a with the filter: just under the measured 0.946 (the
/// filter's response weighed at a fifth in the fused score gives 0.921, which must fail).
const LOOK_ALIKE_FLOOR: f32 = 0.935;

/// While the target is fully hidden the track is flagged lost, and while it is followed
/// it is not: the found flag is useful for offline processing.
#[test]
fn failure_detection_on_occlusion() {
    let (s, _) = synth_score("occlusion", &default_cfg());
    eprintln!(
        "occlusion: lost recall {:?}, false lost {:?}",
        s.lost_recall, s.false_lost
    );
    assert!(s.lost_recall.unwrap() >= 0.8, "{:?}", s.lost_recall);
    assert!(s.false_lost.unwrap() <= 0.1, "{:?}", s.false_lost);
}

/// A look-ahead (`Tracker::look_ahead`) that is not taken changes nothing: whatever frame
/// comes next instead gives what it gives without the look-ahead, with the default's grid
/// and with the centroid estimator's random sample points (its random state must be put
/// back; the paper preset itself loses this scene at once, so it would not show it).
#[test]
fn a_look_ahead_not_taken_changes_no_result() {
    let s = synth::generate("smooth", 1).unwrap();
    let b = s.groundtruth[0].unwrap();
    let mut centroid = TrackerConfig::preset(Preset::Default);
    centroid.set("estimator", "centroid").unwrap();
    centroid.set("cf", "0").unwrap();
    for (name, cfg) in [
        ("default", TrackerConfig::preset(Preset::Default)),
        ("centroid", centroid),
    ] {
        let (mut plain, mut ahead) = (
            Tracker::new(cfg.clone()).unwrap(),
            Tracker::new(cfg).unwrap(),
        );
        plain.init(&s.frames[0], b).unwrap();
        ahead.init(&s.frames[0], b).unwrap();
        // frames 1..12 in order, each request preceded by a look-ahead at another frame
        // (the one after it), and one look-ahead that is taken
        for k in 1..12 {
            let want = plain.update(&s.frames[k]).unwrap();
            ahead.look_ahead(&s.frames[k + 1]).unwrap();
            let got = if k == 6 {
                ahead.look_ahead(&s.frames[k]).unwrap();
                ahead.finish_ahead(&s.frames[k]).unwrap()
            } else {
                ahead.update_answer_first(&s.frames[k]).unwrap()
            };
            assert_eq!(
                (got.bbox, got.found, got.score.to_bits()),
                (want.bbox, want.found, want.score.to_bits()),
                "{name}, frame {k}"
            );
        }
        assert!(
            ahead.finish_ahead(&s.frames[1]).is_err(),
            "no look-ahead pending"
        );
    }
}

/// Fast motion started mid-sequence (the TRE run from frame 7 of the seed-0 scene): the
/// target bounces off a wall three frames in, the box carries on and settles on the
/// background, where the translation filter (its window learnt that background) finds
/// 1.0-1.7 of its reference while the LLNF's cue is 0.3. With the far window opened by
/// the filter's cue alone (`cf_weak_colour=-1`) the box sat there, reported found (60
/// found frames at IoU 0, mean IoU 18 %); opened by either cue, the LLNF's best box is
/// looked at and the target taken back at once.
#[test]
fn a_weak_llnf_cue_looks_for_the_target_elsewhere() {
    let s = synth::generate("fast", 0).unwrap();
    let (frames, gt) = (&s.frames[6..], &s.groundtruth[6..]);
    let outcome = |weak_colour: f32| {
        let mut cfg = TrackerConfig::default();
        cfg.cf.cues.colour.weak = weak_colour;
        let r = track(&cfg, frames, gt[0].unwrap());
        let wrong = r
            .tracks
            .iter()
            .zip(gt)
            .filter(|(t, g)| t.found && g.is_some_and(|g| t.bbox.iou(&g) == 0.0))
            .count();
        let m = 100.0 * score(gt, &r.reported(), &r.boxes()).mean_iou;
        eprintln!("cf_weak_colour={weak_colour}: {wrong} found frames at IoU 0, mean IoU {m:.1} %");
        (wrong, m)
    };
    let (wrong, m) = outcome(TrackerConfig::default().cf.cues.colour.weak);
    assert!(
        wrong == 0 && m >= 94.0,
        "{wrong} found frames at IoU 0, {m:.1} %"
    );
    let (wrong, m) = outcome(-1.0);
    assert!(
        wrong >= 20 && m < 30.0,
        "the far window made no difference: {wrong}, {m:.1} %"
    );
}

/// The tracker's own seed spread on a fixed fast-motion scene (scene seed 1, tracker seeds
/// 0-9, as `eval --synth-seed 1 --seed 0-9` runs it), held at 1 point: 8.5 points with the far window opened
/// by the filter's cue alone (`cf_weak_colour=-1`, one seed losing the target at a bounce),
/// 0.4 now.
#[test]
fn fast_motion_does_not_depend_on_the_seed() {
    let s = synth::generate("fast", 1).unwrap();
    let spread = |weak_colour: f32| {
        let v: Vec<f64> = (0..10)
            .map(|seed| {
                let mut cfg = TrackerConfig {
                    seed,
                    ..TrackerConfig::default()
                };
                cfg.cf.cues.colour.weak = weak_colour;
                let r = track(&cfg, &s.frames, s.groundtruth[0].unwrap());
                100.0 * score(&s.groundtruth, &r.reported(), &r.boxes()).mean_iou
            })
            .collect();
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        eprintln!("cf_weak_colour={weak_colour}: {lo:.1}-{hi:.1} % over seeds 0-9");
        hi - lo
    };
    let now = spread(TrackerConfig::default().cf.cues.colour.weak);
    assert!(now <= 1.0, "seeds spread {now:.1} points");
    let before = spread(-1.0);
    assert!(
        before >= 5.0,
        "without the far window the spread was {before:.1}"
    );
}
