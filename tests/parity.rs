//! CPU vs GPU on the same inputs. Tolerances: features within 1e-5 (hue compared on the
//! circle, since 0 ≡ 1), LLNF outputs within 1e-4; whole sequences: every box coordinate
//! within 0.05 px on every frame, and 0.01 px on average over the sequence (docs/gpu.md),
//! the same found flag and the score within 1e-3 on every frame.
//! Without an adapter these print SKIP; with
//! `LLNF_REQUIRE_GPU=1` (CI) they fail instead.

mod common;

use llnf_track::eval::runner::{FrameSource, RunOptions, run};
use llnf_track::eval::synth;
use llnf_track::evaluator::Evaluator;
use llnf_track::evaluator::cpu::CpuEvaluator;
use llnf_track::evaluator::gpu::BatchItem;
use llnf_track::features::{FEAT_DIM, FeatureParams, HueMode};
use llnf_track::frame::Frame;
use llnf_track::model::llnf::{Llnf, Rule};
use llnf_track::{BBox, Backend, Rng, Track, TrackerConfig};
use rand::{Rng as _, SeedableRng};

fn random_frame(w: u32, h: u32, rng: &mut Rng) -> Frame {
    Frame::from_rgb(w, h, (0..w * h * 3).map(|_| rng.random::<u8>()).collect()).unwrap()
}

fn random_model(rules: usize, rng: &mut Rng) -> Llnf {
    Llnf {
        rules: (0..rules)
            .map(|_| Rule {
                centre: std::array::from_fn(|_| rng.random()),
                inv_var: std::array::from_fn(|_| 1.0 / rng.random_range(0.05f32..0.5).powi(2)),
                a: std::array::from_fn(|_| rng.random_range(-0.2..0.2)),
                a0: rng.random(),
            })
            .collect(),
        ..Default::default()
    }
}

fn hue_diff(a: f32, b: f32) -> f32 {
    let d = (a - b).abs();
    d.min(1.0 - d)
}

fn check_features(cpu: &[[f32; FEAT_DIM]], gpu: &[[f32; FEAT_DIM]], tol: f32) {
    assert_eq!(cpu.len(), gpu.len());
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        for k in 0..FEAT_DIM {
            let d = if k == 3 {
                hue_diff(c[k], g[k])
            } else {
                (c[k] - g[k]).abs()
            };
            assert!(
                d <= tol,
                "first difference at point {i}, feature {k}: cpu {c:?} gpu {g:?} (tolerance {tol})"
            );
        }
    }
}

fn check_outputs(cpu: &[f32], gpu: &[f32], tol: f32) {
    assert_eq!(cpu.len(), gpu.len());
    for (i, (c, g)) in cpu.iter().zip(gpu).enumerate() {
        assert!(
            (c - g).abs() <= tol,
            "first difference at point {i}: cpu {c} gpu {g} (tolerance {tol})"
        );
    }
}

/// Tiny hand-made frames, odd sizes, every pixel as a sample (borders included), counts
/// that are not multiples of the workgroup size, both hue modes, several radii.
#[test]
fn features_and_llnf_match_on_small_and_odd_frames() {
    let Some(mut gpu) = common::gpu("features_and_llnf_match_on_small_and_odd_frames") else {
        return;
    };
    let mut cpu = CpuEvaluator::default();
    let mut rng = Rng::seed_from_u64(7);
    for &(w, h) in &[(1u32, 1u32), (3, 2), (7, 5), (33, 17), (65, 3), (101, 63)] {
        let frame = random_frame(w, h, &mut rng);
        let points: Vec<[u32; 2]> = (0..h).flat_map(|y| (0..w).map(move |x| [x, y])).collect();
        for hue in [HueMode::Plain, HueMode::Circular] {
            for radius in [0u32, 1, 2, 4] {
                let p = FeatureParams { radius, hue };
                let (mut fc, mut fg) = (Vec::new(), Vec::new());
                cpu.features(&frame, &points, &p, &mut fc).unwrap();
                gpu.features(&frame, &points, &p, &mut fg).unwrap();
                check_features(&fc, &fg, 1e-5);
                let model = random_model(1 + (w as usize % 9), &mut rng);
                cpu.set_model(&model).unwrap();
                gpu.set_model(&model).unwrap();
                let (mut yc, mut yg) = (Vec::new(), Vec::new());
                cpu.evaluate(&frame, &points, &p, &mut yc).unwrap();
                gpu.evaluate(&frame, &points, &p, &mut yg).unwrap();
                check_outputs(&yc, &yg, 1e-4);
            }
        }
    }
}

/// The search grid's layouts: a strided local grid clipped by the frame's border, a
/// whole-frame grid appended, then loose points — the CPU takes the
/// first two by separable sums, the rest window by window; the GPU every point alike.
#[test]
fn grid_layouts_match() {
    let Some(mut gpu) = common::gpu("grid_layouts_match") else {
        return;
    };
    let mut cpu = CpuEvaluator::default();
    let mut rng = Rng::seed_from_u64(9);
    let frame = random_frame(160, 120, &mut rng);
    let grid = |x0: u32, x1: u32, y0: u32, y1: u32, s: usize| -> Vec<[u32; 2]> {
        (y0..y1)
            .step_by(s)
            .flat_map(|y| (x0..x1).step_by(s).map(move |x| [x, y]))
            .collect()
    };
    let mut points = grid(100, 160, 70, 120, 3);
    points.extend(grid(0, 160, 0, 120, 7));
    points.extend((0..50).map(|_| [rng.random_range(0..160), rng.random_range(0..120)]));
    let mut model = random_model(32, &mut rng);
    for hue in [HueMode::Plain, HueMode::Circular] {
        // with circular hue the rules' hue distances are taken on the circle too
        model.circular_hue = hue == HueMode::Circular;
        cpu.set_model(&model).unwrap();
        gpu.set_model(&model).unwrap();
        let p = FeatureParams { radius: 2, hue };
        let (mut fc, mut fg) = (Vec::new(), Vec::new());
        cpu.features(&frame, &points, &p, &mut fc).unwrap();
        gpu.features(&frame, &points, &p, &mut fg).unwrap();
        check_features(&fc, &fg, 1e-5);
        let (mut yc, mut yg) = (Vec::new(), Vec::new());
        cpu.evaluate(&frame, &points, &p, &mut yc).unwrap();
        gpu.evaluate(&frame, &points, &p, &mut yg).unwrap();
        check_outputs(&yc, &yg, 1e-4);
    }
}

/// Seeded random frames, random points (1000, 4097, 20000), random models.
#[test]
fn llnf_matches_on_random_frames_and_models() {
    let Some(mut gpu) = common::gpu("llnf_matches_on_random_frames_and_models") else {
        return;
    };
    let mut cpu = CpuEvaluator::default();
    let mut rng = Rng::seed_from_u64(8);
    for &n in &[1000usize, 4097, 20000] {
        let frame = random_frame(320, 240, &mut rng);
        let points: Vec<[u32; 2]> = (0..n)
            .map(|_| [rng.random_range(0..320), rng.random_range(0..240)])
            .collect();
        let model = random_model(10, &mut rng);
        cpu.set_model(&model).unwrap();
        gpu.set_model(&model).unwrap();
        let p = FeatureParams::default();
        let (mut yc, mut yg) = (Vec::new(), Vec::new());
        cpu.evaluate(&frame, &points, &p, &mut yc).unwrap();
        gpu.evaluate(&frame, &points, &p, &mut yg).unwrap();
        check_outputs(&yc, &yg, 1e-4);
        assert!(
            yc.iter().any(|&y| y > 0.01),
            "a model that outputs 0 everywhere tests nothing"
        );
    }
}

/// A batch of targets with their own frames, points and models equals each evaluated alone.
#[test]
fn batch_equals_single_targets() {
    let Some(mut gpu) = common::gpu("batch_equals_single_targets") else {
        return;
    };
    let mut rng = Rng::seed_from_u64(9);
    let frames: Vec<Frame> = (0..5)
        .map(|i| random_frame(50 + i * 13, 40 + i * 7, &mut rng))
        .collect();
    let models: Vec<Llnf> = (0..5).map(|i| random_model(3 + i, &mut rng)).collect();
    let points: Vec<Vec<[u32; 2]>> = frames
        .iter()
        .map(|f| {
            (0..(100 + f.width as usize))
                .map(|_| [rng.random_range(0..f.width), rng.random_range(0..f.height)])
                .collect()
        })
        .collect();
    let p = FeatureParams::default();
    let items: Vec<BatchItem> = (0..5)
        .map(|i| BatchItem {
            frame: &frames[i],
            points: &points[i],
            params: p,
            model: &models[i],
        })
        .collect();
    let mut batch = Vec::new();
    gpu.context_mut()
        .evaluate_batch(&items, &mut batch)
        .unwrap();
    let mut want = Vec::new();
    for i in 0..5 {
        let mut cpu = CpuEvaluator::default();
        cpu.set_model(&models[i]).unwrap();
        let mut y = Vec::new();
        cpu.evaluate(&frames[i], &points[i], &p, &mut y).unwrap();
        want.extend(y);
    }
    check_outputs(&want, &batch, 1e-4);
}

/// After the first frame no buffer, bind group or pipeline is created.
#[test]
fn no_gpu_resources_created_after_the_first_frame() {
    let Some(gpu) = common::gpu("no_gpu_resources_created_after_the_first_frame") else {
        return;
    };
    let seq = synth::generate("smooth", 3).unwrap();
    let mut t =
        llnf_track::Tracker::with_evaluator(TrackerConfig::default(), Box::new(gpu)).unwrap();
    t.init(&seq.frames[0], seq.groundtruth[0].unwrap()).unwrap();
    t.update(&seq.frames[1]).unwrap();
    let after_first = t.resource_creations().unwrap();
    for f in &seq.frames[2..] {
        t.update(f).unwrap();
    }
    assert_eq!(
        t.resource_creations().unwrap(),
        after_first,
        "GPU resources were created after the first frame"
    );
}

fn tracks(backend: Backend, frames: &[Frame], init: BBox, cfg: &TrackerConfig) -> Vec<Track> {
    let opts = RunOptions {
        backend,
        strict: true,
        quiet: true,
    };
    run(cfg, init, FrameSource::memory(frames), opts, |_| {})
        .unwrap()
        .tracks
}

/// Largest score difference between the CPU's and the GPU's track on a frame.
const SCORE_TOL: f32 = 1e-3;

/// Every frame: the box within 0.05 px (0.01 px on average), the found flag the same, the
/// score within [`SCORE_TOL`].
fn check_tracks(cpu: &[Track], gpu: &[Track]) {
    assert_eq!(
        cpu.len(),
        gpu.len(),
        "tracks: cpu {} gpu {}",
        cpu.len(),
        gpu.len()
    );
    assert!(!cpu.is_empty(), "no tracks to compare");
    let mut max = 0f32;
    let mut sum = 0f32;
    let mut max_score = 0f32;
    for (i, (ct, gt)) in cpu.iter().zip(gpu).enumerate() {
        let (c, g) = (ct.bbox, gt.bbox);
        let d = (c.x - g.x)
            .abs()
            .max((c.y - g.y).abs())
            .max((c.w - g.w).abs())
            .max((c.h - g.h).abs());
        // measured 0 px on these sequences (the fused estimator quantises the LLNF
        // contrast so that the GPU's 1e-4 output differences cannot move the box): a
        // tolerance of whole pixels would let a real drift through (it was 3.5 px on
        // BoBoT-ped-a before the quantisation)
        assert!(
            d <= 0.05,
            "frame {i}: cpu {c} gpu {g} differ by {d} px (max 0.05)"
        );
        assert_eq!(
            ct.found, gt.found,
            "frame {i}: found cpu {} gpu {}",
            ct.found, gt.found
        );
        let ds = (ct.score - gt.score).abs();
        assert!(
            ds <= SCORE_TOL,
            "frame {i}: score cpu {} gpu {} differ by {ds} (max {SCORE_TOL})",
            ct.score,
            gt.score
        );
        max = max.max(d);
        sum += d;
        max_score = max_score.max(ds);
    }
    let mean = sum / cpu.len() as f32;
    assert!(mean <= 0.01, "mean box difference {mean} px (max 0.01)");
    let lost = cpu.iter().filter(|t| !t.found).count();
    eprintln!(
        "whole-sequence parity: max {max} px, mean {mean} px, max score difference {max_score}, {lost} of {} frames lost",
        cpu.len()
    );
}

#[test]
fn whole_sequence_parity_synthetic() {
    if common::gpu("whole_sequence_parity_synthetic").is_none() {
        return;
    }
    for name in ["smooth", "distractor", "illumination", "occlusion"] {
        let seq = synth::generate(name, 1).unwrap();
        let cfg = TrackerConfig {
            seed: 1,
            ..TrackerConfig::default()
        };
        let init = seq.groundtruth[0].unwrap();
        check_tracks(
            &tracks(Backend::Cpu, &seq.frames, init, &cfg),
            &tracks(Backend::Gpu, &seq.frames, init, &cfg),
        );
    }
}

#[test]
fn whole_sequence_parity_crossing() {
    real_sequence_parity("Crossing", "whole_sequence_parity_crossing");
}

/// The real sequence where the fused estimator once drifted apart on the GPU (3.5 px).
#[test]
fn whole_sequence_parity_bobot() {
    real_sequence_parity("BoBoT-ped-a", "whole_sequence_parity_bobot");
}

fn real_sequence_parity(name: &str, test: &str) {
    if common::gpu(test).is_none() {
        return;
    }
    let Some(dir) = common::otb(name, test) else {
        return;
    };
    let seq = llnf_track::eval::formats::open_otb(&dir).unwrap();
    let frames: Vec<Frame> = seq.frames.iter().map(|p| Frame::load(p).unwrap()).collect();
    let cfg = TrackerConfig::default();
    let init = seq.groundtruth[0].unwrap();
    check_tracks(
        &tracks(Backend::Cpu, &frames, init, &cfg),
        &tracks(Backend::Gpu, &frames, init, &cfg),
    );
}

/// Several sequences in lockstep GPU batches give each sequence's CPU boxes.
#[test]
fn lockstep_batch_matches_cpu_runs() {
    let Some(mut gpu) = common::gpu("lockstep_batch_matches_cpu_runs") else {
        return;
    };
    use llnf_track::eval::batch::{BatchJob, run_batch};
    let seqs: Vec<_> = ["smooth", "fast", "illumination"]
        .iter()
        .map(|n| synth::generate(n, 2).unwrap())
        .collect();
    let cfg = TrackerConfig {
        seed: 2,
        ..TrackerConfig::default()
    };
    let jobs: Vec<BatchJob> = seqs
        .iter()
        .map(|s| BatchJob {
            cfg: cfg.clone(),
            init: s.groundtruth[0].unwrap(),
            source: FrameSource::memory(&s.frames),
        })
        .collect();
    let res = run_batch(jobs, gpu.context_mut(), |_| {}).unwrap();
    for (s, r) in seqs.iter().zip(res) {
        let r = r.unwrap();
        assert_eq!(r.tracks.len(), s.frames.len());
        check_tracks(
            &tracks(Backend::Cpu, &s.frames, s.groundtruth[0].unwrap(), &cfg),
            &r.tracks,
        );
    }
}

/// The resource counter behind `no_gpu_resources_created_after_the_first_frame` really
/// counts: 2 pipelines + 8 buffers + 1 bind group at start, and more when a call outgrows
/// the capacity (so a test that sees no change proves something).
#[test]
fn resource_counter_counts_growth() {
    let Some(mut gpu) = common::gpu("resource_counter_counts_growth") else {
        return;
    };
    assert_eq!(gpu.context().creations(), 11);
    let mut rng = Rng::seed_from_u64(10);
    let frame = random_frame(200, 150, &mut rng);
    let model = random_model(4, &mut rng);
    let small: Vec<[u32; 2]> = (0..100).map(|i| [i % 200, i % 150]).collect();
    let big: Vec<[u32; 2]> = (0..30000).map(|i| [i % 200, (i / 200) % 150]).collect();
    let p = FeatureParams::default();
    let mut out = Vec::new();
    gpu.context_mut()
        .evaluate_batch(
            &[BatchItem {
                frame: &frame,
                points: &small,
                params: p,
                model: &model,
            }],
            &mut out,
        )
        .unwrap();
    assert_eq!(
        gpu.context().creations(),
        11,
        "a call within capacity creates nothing"
    );
    gpu.context_mut()
        .evaluate_batch(
            &[BatchItem {
                frame: &frame,
                points: &big,
                params: p,
                model: &model,
            }],
            &mut out,
        )
        .unwrap();
    assert_eq!(out.len(), 30000);
    assert_eq!(
        gpu.context().creations(),
        11 + 9,
        "growing rebuilds the 8 buffers and the bind group once"
    );
}
