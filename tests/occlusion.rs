//! A person walks between the camera and the target: a walker cut from BoBoT-ped-a
//! (its first ground-truth box, scaled to twice the width of Crossing's pedestrian)
//! composited across Crossing's target, right to left. While it covers the target the
//! track must say "lost" and must not follow the occluder; after it has passed, the box
//! must be back on the target (the target walked on while hidden: the window searched where
//! its motion would have taken it, `cf_coast_frames`, finds it again).

mod common;

use llnf_track::eval::formats::read_otb_boxes;
use llnf_track::frame::{Frame, list_frames};
use llnf_track::{BBox, Tracker, TrackerConfig};
use std::path::Path;

/// Frames `0..n` of Crossing with the walker pasted in; returns the frames, Crossing's
/// ground truth and the occluder's box per frame (`None` where it is not in the frame).
struct Scene {
    frames: Vec<Frame>,
    gt: Vec<BBox>,
    occluder: Vec<Option<BBox>>,
}

const OCC_W: u32 = 36;
const OCC_H: u32 = 76;
/// The occluder enters at this frame, 45 px right of the target, and moves 2.5 px a frame
/// leftwards relative to it.
const T0: usize = 30;
const T1: usize = 66;
/// Frames of the scene.
const N: usize = 90;

fn scene(crossing: &Path, bobot: &Path, n: usize) -> Scene {
    let walker_frame = Frame::load(&list_frames(&bobot.join("img")).unwrap()[0]).unwrap();
    let wb = read_otb_boxes(&bobot.join("groundtruth_rect.txt")).unwrap()[0].unwrap();
    // the walker resampled (nearest) to OCC_W × OCC_H
    let walker: Vec<[u8; 3]> = (0..OCC_H)
        .flat_map(|j| (0..OCC_W).map(move |i| (i, j)))
        .map(|(i, j)| {
            let x = (wb.x + (i as f32 + 0.5) * wb.w / OCC_W as f32) as u32;
            let y = (wb.y + (j as f32 + 0.5) * wb.h / OCC_H as f32) as u32;
            walker_frame.pixel(
                x.min(walker_frame.width - 1),
                y.min(walker_frame.height - 1),
            )
        })
        .collect();
    let gt: Vec<BBox> = read_otb_boxes(&crossing.join("groundtruth_rect.txt"))
        .unwrap()
        .into_iter()
        .take(n)
        .map(|b| b.unwrap())
        .collect();
    let paths = list_frames(&crossing.join("img")).unwrap();
    let mut frames = Vec::new();
    let mut occluder = Vec::new();
    for (t, p) in paths.iter().take(n).enumerate() {
        let mut f = Frame::load(p).unwrap();
        let occ = (T0..T1).contains(&t).then(|| {
            let g = gt[t];
            let cx = g.cx() + 45.0 - 2.5 * (t - T0) as f32;
            BBox::from_center(cx, g.cy() - 4.0, OCC_W as f32, OCC_H as f32)
        });
        if let Some(o) = occ {
            for j in 0..OCC_H {
                for i in 0..OCC_W {
                    let (x, y) = (o.x as i64 + i as i64, o.y as i64 + j as i64);
                    if x < 0 || y < 0 || x >= f.width as i64 || y >= f.height as i64 {
                        continue;
                    }
                    let k = 3 * (y as usize * f.width as usize + x as usize);
                    f.rgb[k..k + 3].copy_from_slice(&walker[(j * OCC_W + i) as usize]);
                }
            }
        }
        frames.push(f);
        occluder.push(occ);
    }
    Scene {
        frames,
        gt,
        occluder,
    }
}

/// (found, box) per frame from frame 1 on.
fn run(cfg: TrackerConfig, s: &Scene) -> Vec<(bool, BBox)> {
    let mut t = Tracker::new(cfg).unwrap();
    t.init(&s.frames[0], s.gt[0]).unwrap();
    s.frames[1..]
        .iter()
        .map(|f| {
            let r = t.update(f).unwrap();
            (r.found, r.bbox)
        })
        .collect()
}

/// Share of the target's box the occluder covers.
fn covered(g: &BBox, o: &Option<BBox>) -> f32 {
    o.map_or(0.0, |o| g.intersection(&o) / g.area())
}

/// What a run did while the walker passed.
#[derive(Debug)]
struct Outcome {
    /// Frames where the walker covers ≥ 90 % of the target, and how many were flagged lost.
    hidden: usize,
    hidden_lost: usize,
    /// Frames reported found with the box more on the walker than on the target.
    on_occluder: usize,
    /// Frames after the walker has gone with the box back on the target (IoU ≥ 0.5).
    back: usize,
}

fn outcome(s: &Scene, track: &[(bool, BBox)]) -> Outcome {
    let mut o = Outcome {
        hidden: 0,
        hidden_lost: 0,
        on_occluder: 0,
        back: 0,
    };
    for (k, &(found, b)) in track.iter().enumerate() {
        let t = k + 1;
        let (g, occ) = (s.gt[t], s.occluder[t]);
        let cov = covered(&g, &occ);
        let iou_o = occ.map_or(0.0, |w| b.iou(&w));
        if cov >= 0.9 {
            o.hidden += 1;
            o.hidden_lost += (!found) as usize;
        }
        if found && iou_o > b.iou(&g) {
            o.on_occluder += 1;
        }
        if t >= T1 + 5 && b.iou(&g) >= 0.5 {
            o.back += 1;
        }
    }
    o
}

#[test]
fn an_occluding_walker_is_flagged_lost_and_not_followed() {
    let (Some(crossing), Some(bobot)) = (
        common::otb("Crossing", "occlusion"),
        common::otb("BoBoT-ped-a", "occlusion"),
    ) else {
        return;
    };
    let s = scene(&crossing, &bobot, N);
    let o = outcome(&s, &run(TrackerConfig::default(), &s));
    eprintln!("default: {o:?} (of {} frames after the walker)", N - T1 - 5);
    assert!(
        o.hidden >= 6,
        "the scene hides the target for {} frames",
        o.hidden
    );
    assert!(
        o.hidden_lost * 10 >= o.hidden * 7,
        "only {} of {} hidden frames flagged lost",
        o.hidden_lost,
        o.hidden
    );
    assert_eq!(o.on_occluder, 0, "the box was reported found on the walker");
    let after = N - T1 - 5;
    assert!(
        o.back * 10 >= after * 8,
        "the box is back on the target on {} of the {after} frames after the walker",
        o.back
    );
    // what brings it back: the window where the target's motion would have taken it
    // (`cf_coast_frames`); without it the track stays lost at the place the walker hid it
    let mut held = TrackerConfig::default();
    held.set("cf_coast_frames", "0").unwrap();
    let held = outcome(&s, &run(held, &s));
    eprintln!("cf_coast_frames=0: {held:?}");
    assert!(
        held.back * 2 < after,
        "the target is found again without the coast window too: {held:?}"
    );
}
