//! The default on the four shared clips (`../shared/data/otb`; SKIP without them unless
//! `LLNF_REQUIRE_DATA=1`): one-pass floors on the clips it was not tuned on (Girl, VOT-bag),
//! OTB's spatial robustness (the first box shifted and scaled, `eval --protocol sre`), and
//! the spread over seeds. Floors a few points under what docs/results.md reports.

mod common;

use llnf_track::eval::formats::open_otb;
use llnf_track::eval::metrics::score;
use llnf_track::eval::runner::{FrameSource, RunOptions, run};
use llnf_track::frame::Frame;
use llnf_track::{Backend, TrackerConfig};

/// Mean IoU % of the default with `seed` on a shared clip.
fn ope(name: &str, frames: &[Frame], gt: &[Option<llnf_track::BBox>], seed: u64) -> f64 {
    let cfg = TrackerConfig {
        seed,
        ..TrackerConfig::default()
    };
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    let r = run(
        &cfg,
        gt[0].unwrap(),
        FrameSource::memory(frames),
        opts,
        |_| {},
    )
    .unwrap();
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
/// mean over them above its floor, and on Girl within 4 points of each other (measured
/// 58.7-61.0, mean 60.1; VOT-bag still spreads 30.6-40.3, mean 35.5, said in
/// docs/results.md, so only its mean is held).
#[test]
fn unseen_clips_hold_their_floors_over_seeds() {
    for (name, floor, spread) in [("Girl", 58.0, Some(4.0)), ("VOT-bag", 33.0, None)] {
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
        if let Some(sp) = spread {
            assert!(
                hi - lo <= sp,
                "{name}: seeds spread {:.1} points ({v:?})",
                hi - lo
            );
        }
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

/// Measured with seed 0: Crossing 69.6 %, Girl 57.1 %.
const FLOOR_SRE_CROSSING: f64 = 67.0;
const FLOOR_SRE_GIRL: f64 = 55.0;
