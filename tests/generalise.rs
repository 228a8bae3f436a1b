//! Failure modes of real footage the default was not built on, each against the ingredient
//! that mends it: a prediction that runs away over a panning, uniform background no longer
//! tips a run to another sprinter with the seed (Bolt2, the default), and a target that turns
//! or deforms is followed while lost instead of held where it was (Skating2-1, with
//! `cf_follow_lost`, off by default: it follows an occluder too, see tests/occlusion.rs), and
//! a target still under the box held while the track is lost is reported found (Dog,
//! UAV-person11, `cf_found_near`), and a distractor of the target's colours no longer pulls
//! the box off her (Woman, `cf_distractor`).
//! The nine clips' mean IoU over seeds 0–2 against floors. Floors a few points under what
//! was measured; CPU backend; SKIP without `../shared/data`.

mod common;

use llnf_track::eval::metrics::score;
use llnf_track::eval::runner::{FrameSource, RunOptions, RunResult, run};
use llnf_track::frame::Frame;
use llnf_track::{BBox, Backend, TrackerConfig};

/// A clip's frames and ground truth.
struct Clip {
    frames: Vec<Frame>,
    gt: Vec<Option<BBox>>,
}

fn clip(name: &str, test: &str) -> Option<Clip> {
    let dir = common::otb(name, test)?;
    let seq = llnf_track::eval::formats::open_otb(&dir).unwrap();
    let frames = seq.frames.iter().map(|p| Frame::load(p).unwrap()).collect();
    Some(Clip {
        frames,
        gt: seq.groundtruth,
    })
}

/// One run of `cfg` on the clip from its first ground-truth box, CPU backend.
fn track(c: &Clip, cfg: &TrackerConfig) -> RunResult {
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    run(
        cfg,
        c.gt[0].unwrap(),
        FrameSource::memory(&c.frames),
        opts,
        |_| {},
    )
    .unwrap()
}

/// Mean IoU % of one run from the first ground-truth box.
fn mean_iou(c: &Clip, cfg: &TrackerConfig) -> f64 {
    let r = track(c, cfg);
    100.0 * score(&c.gt, &r.reported(), &r.boxes()).mean_iou
}

/// One run's found flags against the ground truth: (frames with IoU ≥ 0.5 reported lost,
/// frames with IoU ≥ 0.5, frames with IoU 0 reported lost, frames with IoU 0), frame 0 (the
/// box given) left out; and the run's boxes.
fn flags(c: &Clip, cfg: &TrackerConfig) -> ([usize; 4], Vec<BBox>) {
    let r = track(c, cfg);
    let mut n = [0; 4];
    for (t, g) in r.tracks.iter().zip(&c.gt).skip(1) {
        let Some(g) = g else { continue };
        let iou = t.bbox.iou(g);
        if iou >= 0.5 {
            n[0] += !t.found as usize;
            n[1] += 1;
        } else if iou == 0.0 {
            n[2] += !t.found as usize;
            n[3] += 1;
        }
    }
    (n, r.boxes())
}

fn with(seed: u64, sets: &[(&str, &str)]) -> TrackerConfig {
    let mut cfg = TrackerConfig {
        seed,
        ..TrackerConfig::default()
    };
    for (k, v) in sets {
        cfg.set(k, v).unwrap();
    }
    cfg
}

/// Skating2-1: the skater turns and her partner passes in front; the filter's response falls
/// under `cf_lost` of its reference for long stretches while she is in the window. Held
/// there (the default), the box stays while she skates on; followed (`cf_follow_lost=0.2`),
/// still lost inside and learning nothing, it stays on her. Seed 0: 35.7 % followed, 16.2 %
/// held (47.3 and 29.7 % with the colour correction the default had before).
#[test]
fn a_turning_target_is_followed_not_held() {
    let Some(c) = clip("Skating2-1", "a_turning_target_is_followed_not_held") else {
        return;
    };
    let followed = mean_iou(&c, &with(0, &[("cf_follow_lost", "0.2")]));
    let held = mean_iou(&c, &with(0, &[]));
    eprintln!("Skating2-1 seed 0: followed {followed:.1} %, held {held:.1} %");
    assert!(followed >= SKATING_FLOOR, "followed: {followed:.1} %");
    assert!(
        followed >= held + 10.0,
        "following gains too little to test it: {followed:.1} against {held:.1} %"
    );
}

/// Bolt2: the camera pans with the sprinter over a track whose lines look alike everywhere.
/// The swarm learnt a velocity from a window that drifted on that flat response and ran
/// ahead, the window with it, onto another sprinter on some seeds (0-2: 13.4 / 68.9 / 2.3 %).
/// With the prediction's move clamped to half a side a frame (the default), no seed tips
/// (68.3 / 72.3 / 69.3 % against 17.2 / 72.3 / 40.5 % free).
#[test]
fn a_runaway_prediction_does_not_tip_the_run_with_the_seed() {
    let Some(c) = clip(
        "Bolt2",
        "a_runaway_prediction_does_not_tip_the_run_with_the_seed",
    ) else {
        return;
    };
    let (clamped, free) = seeds_0_2(&c, &[("predictor_max_step", "0")]);
    eprintln!("Bolt2 seeds 0-2: clamped {clamped:.1?} %, free {free:.1?} %");
    assert!(min(&clamped) >= BOLT_FLOOR, "clamped: {clamped:.1?}");
    assert!(
        min(&free) < 30.0,
        "no seed tips without the clamp: {free:.1?}; the case does not test it"
    );
}

/// Dog and UAV-person11: the dog turns and the walker changes his aspect; the filter's
/// response falls under `cf_lost` while the target is still under the box, and the loss
/// ends only at `cf_reacquire`, so the held box was reported lost on frames that overlap the
/// target (seed 0: 26 of the 105 frames with IoU ≥ 0.5). A lost frame whose fused peak lies
/// at the box held, the filter there at `cf_found_near = 0.2` of its reference, is reported
/// found: 6 of 105, while all 218 frames with IoU 0 are still reported lost. The boxes are
/// the same either way.
#[test]
fn a_target_under_the_held_box_is_reported_found() {
    let mut shown = [0; 4];
    let mut lost = [0; 4];
    for name in ["Dog", "UAV-person11"] {
        let Some(c) = clip(name, "a_target_under_the_held_box_is_reported_found") else {
            return;
        };
        let (a, boxes_a) = flags(&c, &with(0, &[]));
        let (b, boxes_b) = flags(&c, &with(0, &[("cf_found_near", "10")]));
        assert_eq!(boxes_a, boxes_b, "{name}: the rule changed the boxes");
        eprintln!("{name} seed 0: default {a:?}, reported lost while lost {b:?}");
        for k in 0..4 {
            shown[k] += a[k];
            lost[k] += b[k];
        }
    }
    let share = |n: [usize; 4], k: usize| n[k] as f64 / n[k + 1].max(1) as f64;
    assert!(
        share(shown, 0) <= 0.08,
        "frames on the target reported lost: {} of {}",
        shown[0],
        shown[1]
    );
    assert!(
        share(lost, 0) >= 0.15,
        "without cf_found_near only {} of {} frames on the target are reported lost: the case does not test it",
        lost[0],
        lost[1]
    );
    assert!(
        share(shown, 2) >= 0.95,
        "frames off the target reported lost: {} of {}",
        shown[2],
        shown[3]
    );
}

/// The mean IoU % of seeds 0, 1 and 2: the default's, and with `sets`.
fn seeds_0_2(c: &Clip, sets: &[(&str, &str)]) -> (Vec<f64>, Vec<f64>) {
    let default = (0..3).map(|s| mean_iou(c, &with(s, &[]))).collect();
    let changed = (0..3).map(|s| mean_iou(c, &with(s, sets))).collect();
    (default, changed)
}

fn min(v: &[f64]) -> f64 {
    v.iter().cloned().fold(f64::INFINITY, f64::min)
}

/// The mean IoU % of seeds 0–2 on a clip at least `floor` (a few points under what was
/// measured: more where the seeds spread).
fn assert_clip_floor(name: &str, floor: f64) {
    let Some(c) = clip(name, name) else {
        return;
    };
    let ious: Vec<f64> = (0..3).map(|s| mean_iou(&c, &with(s, &[]))).collect();
    let mean = ious.iter().sum::<f64>() / 3.0;
    eprintln!("{name} seeds 0-2: {ious:.1?} %, mean {mean:.1} % (floor {floor})");
    assert!(
        mean >= floor,
        "{name}: seeds 0-2 {ious:.1?} %, mean {mean:.1} % below {floor} %"
    );
}

// The nine clips from OTB-100, UAV123 and LaSOT the default was not built on: each test's
// doc gives what seeds 0, 1 and 2 measured; OPE seeds 0–4 in README.md.

/// 37.6 / 34.9 / 38.0 %.
#[test]
fn clip_floor_dog() {
    assert_clip_floor("Dog", 34.0);
}

/// 16.2 / 28.2 / 34.5 %: the seed decides where the turning skater is lost.
#[test]
fn clip_floor_skating2_1() {
    assert_clip_floor("Skating2-1", 23.0);
}

/// 56.0 / 53.4 / 52.5 %.
#[test]
fn clip_floor_vase() {
    assert_clip_floor("Vase", 51.0);
}

/// 22.6 / 22.6 / 22.1 %: lost at frame ~50 and never found again.
#[test]
fn clip_floor_uav_person11() {
    assert_clip_floor("UAV-person11", 21.0);
}

/// Woman walks past cars, and the LLNF scores boxes a side or more away from her at about
/// half her contrast (the filter at 0.07 of its reference). With the colour at its full
/// weight the track is lost under a car and where the loss ends decides the run (seeds 0–2:
/// 68.1 / 50.6 / 42.8 %). With the colour's weight falling while that excess lasts
/// (`cf_distractor`, the default): 72.6 / 77.5 / 76.2 %.
#[test]
fn a_distractor_of_the_targets_colours_moves_the_weight_to_the_filter() {
    let Some(c) = clip(
        "Woman",
        "a_distractor_of_the_targets_colours_moves_the_weight_to_the_filter",
    ) else {
        return;
    };
    let (weighed, full) = seeds_0_2(&c, &[("cf_distractor", "0")]);
    eprintln!("Woman seeds 0-2: weighed {weighed:.1?} %, full colour {full:.1?} %");
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    assert!(min(&weighed) >= WOMAN_FLOOR, "weighed: {weighed:.1?}");
    assert!(
        mean(&full) <= mean(&weighed) - 10.0,
        "the full colour loses too little to test it: {full:.1?} against {weighed:.1?}"
    );
}

/// 68.3 / 72.3 / 69.3 %.
#[test]
fn clip_floor_bolt2() {
    assert_clip_floor("Bolt2", 67.0);
}

/// 28.7 / 28.9 / 30.3 %.
#[test]
fn clip_floor_kitesurf() {
    assert_clip_floor("KiteSurf", 27.0);
}

/// 81.2 / 81.3 / 81.6 %.
#[test]
fn clip_floor_lasot_airplane_1() {
    assert_clip_floor("LaSOT-airplane-1-500", 80.0);
}

/// 33.8 / 33.9 / 34.2 %: the diver's box changes its aspect, the tracker's keeps the first.
#[test]
fn clip_floor_diving() {
    assert_clip_floor("Diving", 32.0);
}

const SKATING_FLOOR: f64 = 34.0;
const BOLT_FLOOR: f64 = 65.0;
const WOMAN_FLOOR: f64 = 70.0;
