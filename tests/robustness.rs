//! The default on the shared clips (`../shared/data/otb`; SKIP without them unless
//! `LLNF_REQUIRE_DATA=1`): one-pass floors on the clips it was not tuned on (Girl, VOT-bag),
//! OTB's spatial robustness (the first box shifted and scaled, `eval --protocol sre`), and
//! the spread over seeds. Floors a few points under what docs/results.md reports.

mod common;

use llnf_track::eval::formats::open_otb;
use llnf_track::eval::metrics::score;
use llnf_track::eval::runner::{FrameSource, RunOptions, RunResult, run};
use llnf_track::frame::Frame;
use llnf_track::{Backend, TrackerConfig};

/// The CPU run of `cfg` from the box `first` over `frames`.
fn track_from(cfg: &TrackerConfig, first: llnf_track::BBox, frames: &[Frame]) -> RunResult {
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    run(cfg, first, FrameSource::memory(frames), opts, |_| {}).unwrap()
}

/// Mean IoU % of the default with `seed` on a shared clip.
fn ope(name: &str, frames: &[Frame], gt: &[Option<llnf_track::BBox>], seed: u64) -> f64 {
    let cfg = TrackerConfig {
        seed,
        ..TrackerConfig::default()
    };
    let r = track_from(&cfg, gt[0].unwrap(), frames);
    let s = score(gt, &r.reported(), &r.boxes());
    eprintln!("{name} seed {seed}: {:.1} %", 100.0 * s.mean_iou);
    100.0 * s.mean_iou
}

fn clip(name: &str, test: &str) -> Option<(Vec<Frame>, Vec<Option<llnf_track::BBox>>)> {
    let dir = common::otb(name, test)?;
    let seq = open_otb(&dir).unwrap();
    let frames = seq.frames.iter().map(|p| Frame::load(p).unwrap()).collect();
    Some((frames, seq.groundtruth))
}

/// The face turns away (Girl) and the bag deforms (VOT-bag): before the confidence against
/// a reference, the box slid onto the background and shrank (Girl 15 %) or stayed on the
/// ground where the bag had been (VOT-bag 29 %), reported found throughout. Seeds 0-4: the
/// mean over them above its floor, and within a few points of each other (measured Girl
/// 61.8-64.6, mean 63.4; VOT-bag 67.2-69.6, mean 68.3; with a patch per scale instead of
/// the scale filter's response interpolated from 11, VOT-bag was 44.2-64.6, mean 57.1, which
/// fails both of its bounds).
#[test]
fn unseen_clips_hold_their_floors_over_seeds() {
    for (name, floor, spread) in [("Girl", 60.0, 3.5), ("VOT-bag", 65.0, 3.5)] {
        let Some((frames, gt)) = clip(name, "unseen_clips") else {
            return;
        };
        let v: Vec<f64> = (0..5).map(|s| ope(name, &frames, &gt, s)).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        let (lo, hi) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        assert!(
            mean >= floor,
            "{name}: mean {mean:.1} % under the floor {floor} % ({v:?})"
        );
        assert!(
            hi - lo <= spread,
            "{name}: seeds spread {:.1} points ({v:?})",
            hi - lo
        );
    }
}

/// OTB's SRE through `eval --protocol sre` (12 runs from shifted and scaled first boxes):
/// Crossing and Girl, the mean over the runs above its floor.
#[test]
fn spatial_robustness_floors() {
    let (Some(c), Some(g)) = (common::otb("Crossing", "sre"), common::otb("Girl", "sre")) else {
        return;
    };
    let d = tempfile::tempdir().unwrap();
    let js = d.path().join("sre.json");
    let o = common::bin()
        .args([
            "eval",
            c.to_str().unwrap(),
            g.to_str().unwrap(),
            "--protocol",
            "sre",
            "--backend",
            "cpu",
            "-q",
            "--json",
            js.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&js).unwrap()).unwrap();
    let rows = v["protocols"]["sre"]["variants"][0]["sequences"]
        .as_array()
        .unwrap()
        .clone();
    for (name, floor) in [("Crossing", FLOOR_SRE_CROSSING), ("Girl", FLOOR_SRE_GIRL)] {
        let row = rows.iter().find(|r| r["name"] == name).unwrap();
        let m = 100.0 * row["mean_iou"].as_f64().unwrap();
        eprintln!("SRE {name}: {m:.1} %");
        assert!(m >= floor, "SRE {name}: {m:.1} % under the floor {floor} %");
    }
}

/// Measured with seed 0: Crossing 73.1 % (70.1 before `cf_coast_frames`: two runs lost the
/// walker for good where a car passes), Girl 58.2 %.
const FLOOR_SRE_CROSSING: f64 = 71.0;
const FLOOR_SRE_GIRL: f64 = 58.0;

/// Crossing from SRE's 0.8× first box (`sre08`, seed 0): the track is lost at frame 33 and,
/// before `cf_reacquire_inside`, was found again at frame 48 on a box centred on the frame's
/// top edge (half of it outside, its evidence read from replicated border rows), 140 px from
/// the walker, and reported found there on and off to the end. Now no frame is reported
/// found on a box less than `cf_reacquire_inside` inside the frame, nor found with IoU 0;
/// with the gate off (`cf_reacquire_inside=0`) the same run has both. Both runs with the
/// LLNF search's own share off (`lost_inside=0`): since it, the lost search no longer
/// takes that box cut by the edge at all (then 2 of 34 found frames have IoU 0, none is
/// mostly outside), and this test holds the gate on the peaks. And both without the window
/// where the walker's motion would have taken him (`cf_coast_frames=0`): with it this run
/// finds the walker again through that window (106 frames found, none mostly outside or
/// with IoU 0, gate or not).
#[test]
fn a_candidate_half_outside_the_frame_is_not_taken() {
    let Some((frames, gt)) = clip("Crossing", "reacquire_inside") else {
        return;
    };
    let (w, h) = (frames[0].width, frames[0].height);
    // (frames found on a box mostly outside, frames found with IoU 0)
    let outcome = |inside: f32| {
        let mut cfg = TrackerConfig::default();
        cfg.cf.confidence.reacquire_inside = inside;
        cfg.search.lost_inside = 0.0;
        cfg.cf.confidence.coast_frames = 0;
        let r = track_from(
            &cfg,
            llnf_track::BBox::new(206.0, 155.0, 14.0, 40.0),
            &frames,
        );
        let found: Vec<_> = r.tracks.iter().zip(&gt).filter(|(t, _)| t.found).collect();
        let outside = found
            .iter()
            .filter(|(t, _)| t.bbox.clip_to(w, h).area() < 0.75 * t.bbox.area())
            .count();
        let wrong = found
            .iter()
            .filter(|(t, g)| g.is_some_and(|g| t.bbox.iou(&g) == 0.0))
            .count();
        eprintln!(
            "cf_reacquire_inside={inside}: found {} frames, {outside} mostly outside, {wrong} with IoU 0",
            found.len()
        );
        (outside, wrong)
    };
    assert_eq!(
        outcome(0.75),
        (0, 0),
        "found on a box mostly outside the frame or off the walker"
    );
    let (outside, wrong) = outcome(0.0);
    assert!(outside > 0 && wrong > 0, "the gate made no difference");
}

/// Bolt2 from SRE's first box with its top-left corner moved out (`sre04`), seed 0: the
/// near peak's weak LLNF cue opens the far window (`cf_weak_colour`), and a far peak the
/// LLNF barely sees (its cue above 0, below `cf_weak_colour`) takes the box off the
/// sprinter (51.4 % when any far peak with a positive contrast is taken). A far peak looked
/// at only for the LLNF's doubt must have the LLNF see the target there: 68.5 %. (The case
/// this test ran before, VOT-bag's `sre08` with seed 3 and the size searches off, no longer
/// reaches the rule without the colour correction: 41.5 % with it and without.)
#[test]
fn a_far_peak_called_in_by_the_llnf_needs_the_llnf() {
    let Some((frames, gt)) = clip("Bolt2", "far_peak_llnf") else {
        return;
    };
    let cfg = TrackerConfig {
        seed: 0,
        ..TrackerConfig::default()
    };
    let r = track_from(
        &cfg,
        llnf_track::BBox::new(265.0, 68.0, 37.0, 70.0),
        &frames,
    );
    let m = 100.0 * score(&gt, &r.reported(), &r.boxes()).mean_iou;
    eprintln!("Bolt2 sre04 seed 0: {m:.1} %");
    assert!(
        m >= 65.0,
        "{m:.1} % (51.4 % when any far peak with a positive contrast is taken)"
    );
}

/// VOT-bag, seeds 0-4: the track is lost while the bag blows away and shrinks (146 × 132
/// on the first frame, about 50 × 60 at frame 60), so the size is not followed; before the
/// size search that ends a loss (`cf_reacquire_scales`), the box found again kept the old
/// size to the end (mean 35.5 %, the box's area a median 2.36× the bag's over the second
/// half). Searching sizes up to 2× either way on the frames that end a loss, where both cues
/// agree, takes the bag's size again: mean 52.3 %, area 1.52× (65.5 %, 1.25× since the
/// scale filter's interpolated pyramid, `cf_scale_samples`; 61.7 %, 0.97× against 32.3 %,
/// 3.13× without the search since the colour correction is gone). Which seeds gain is a tipping
/// point (61.8, 30.6, 66.1, 36.2, 67.0 against 33.6, 30.6, 35.2, 37.7, 40.3), so the test
/// holds the mean over seeds and the pooled size. Both runs without the size search of the
/// lost frames (`cf_lost_scales=0`), which also ends some of these losses at the bag's size
/// (with it and without this search: 39.7 %, 2.09×): this test holds the search that ends
/// a loss.
#[test]
fn a_loss_ends_with_a_search_over_sizes() {
    let Some((frames, gt)) = clip("VOT-bag", "reacquire_scales") else {
        return;
    };
    let run = |scales: usize| {
        let (mut sum, mut ratio) = (0.0, Vec::new());
        for seed in 0..5 {
            let mut cfg = TrackerConfig {
                seed,
                ..TrackerConfig::default()
            };
            cfg.cf.confidence.reacquire_scales = scales;
            cfg.cf.confidence.lost_scales = 0;
            let r = track_from(&cfg, gt[0].unwrap(), &frames);
            let boxes = r.boxes();
            sum += 100.0 * score(&gt, &r.reported(), &boxes).mean_iou / 5.0;
            ratio.extend(
                (frames.len() / 2..frames.len())
                    .filter_map(|i| gt[i].map(|g| boxes[i].area() / g.area())),
            );
        }
        ratio.sort_by(f32::total_cmp);
        let median = ratio[ratio.len() / 2];
        eprintln!(
            "cf_reacquire_scales={scales}: mean {sum:.1} %, area / truth {median:.2} (median, 2nd half)"
        );
        (sum, median)
    };
    let (on, off) = (run(3), run(0));
    assert!(
        on.0 >= 60.0,
        "mean {:.1} % (32.3 % without the search)",
        on.0
    );
    assert!(on.1 <= 1.35, "the box is {:.2}× the bag's area", on.1);
    assert!(
        off.0 <= 40.0 && off.1 >= 2.0,
        "without the search the box stays too large: {off:?}"
    );
}

/// Girl from frame 152 (TRE's `tre06`), seeds 0-2: the face turns away at frame 176 and
/// the track is lost; it comes back closer to the camera (36 px wide against the 23 of the
/// box held while lost), where the filter at the old size stays under `cf_reacquire`, so
/// the loss went on for about 200 frames (mean IoU 43.3 / 47.8 / 40.1 %). A lost frame
/// that also reads other sizes (`cf_lost_scales`) ends the loss at frame ~200 at the face's
/// size: 69.0 / 70.4 / 71.3 %; 75.3 / 71.1 / 75.1 % since the scale filter interpolates
/// its response from 11 patches (43.2 / 45.9 / 50.7 % without the lost frames' sizes);
/// 70.0 / 71.3 / 65.8 % (13.4 / 53.6 / 46.0 % without) since the colour correction is gone.
#[test]
fn a_lost_target_is_found_again_at_another_size() {
    let Some((frames, gt)) = clip("Girl", "lost_scales") else {
        return;
    };
    let start = 151;
    let run = |scales: usize| {
        let v: Vec<f64> = (0..3)
            .map(|seed| {
                let mut cfg = TrackerConfig {
                    seed,
                    ..TrackerConfig::default()
                };
                cfg.cf.confidence.lost_scales = scales;
                let r = track_from(&cfg, gt[start].unwrap(), &frames[start..]);
                100.0 * score(&gt[start..], &r.reported(), &r.boxes()).mean_iou
            })
            .collect();
        eprintln!("cf_lost_scales={scales}: {v:.1?}");
        v
    };
    let (on, off) = (run(3), run(0));
    assert!(on.iter().all(|&m| m >= 64.0), "{on:.1?}");
    assert!(off.iter().all(|&m| m <= 56.0), "without: {off:.1?}");
}
