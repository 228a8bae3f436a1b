//! CPU and GPU side by side: features + LLNF for 1k–64k points, one tracker update, and
//! the GPU batch path for 1, 16 and 256 targets. The GPU rows need an adapter (lavapipe
//! here); without one they are left out with a note.
//!
//! `cargo bench --bench kernels`

mod common;

use common::ping_pong;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use llnf_track::eval::synth;
use llnf_track::evaluator::Evaluator;
use llnf_track::evaluator::cpu::CpuEvaluator;
use llnf_track::evaluator::gpu::{AdapterChoice, BatchItem, GpuEvaluator};
use llnf_track::features::FeatureParams;
use llnf_track::frame::Frame;
use llnf_track::{Rng, Tracker, TrackerConfig};
use rand::{Rng as _, SeedableRng};
use std::time::Duration;

fn setup() -> (Frame, llnf_track::model::llnf::Llnf) {
    let s = synth::generate("smooth", 1).unwrap();
    let mut t = Tracker::new(TrackerConfig::default()).unwrap();
    t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
    (s.frames[1].clone(), t.model().clone())
}

fn points(n: usize, frame: &Frame, rng: &mut Rng) -> Vec<[u32; 2]> {
    (0..n)
        .map(|_| {
            [
                rng.random_range(0..frame.width),
                rng.random_range(0..frame.height),
            ]
        })
        .collect()
}

fn gpu() -> Option<GpuEvaluator> {
    match GpuEvaluator::new(AdapterChoice::Any) {
        Ok(g) => {
            eprintln!("GPU adapter: {}", g.adapter().unwrap_or_default());
            Some(g)
        }
        Err(e) => {
            eprintln!("no GPU rows: {e}");
            None
        }
    }
}

fn kernels(c: &mut Criterion) {
    let (frame, model) = setup();
    let mut rng = Rng::seed_from_u64(1);
    let p = FeatureParams::default();
    let mut cpu = CpuEvaluator::default();
    cpu.set_model(&model).unwrap();
    let mut gpu = gpu();
    if let Some(g) = gpu.as_mut() {
        g.set_model(&model).unwrap();
    }
    let mut g = c.benchmark_group("features_llnf");
    for n in [1024usize, 4096, 16384, 65536] {
        let pts = points(n, &frame, &mut rng);
        let mut out = Vec::new();
        g.bench_with_input(BenchmarkId::new("cpu", n), &pts, |b, pts| {
            b.iter(|| cpu.evaluate(&frame, pts, &p, &mut out).unwrap())
        });
        if let Some(gp) = gpu.as_mut() {
            g.bench_with_input(BenchmarkId::new("gpu", n), &pts, |b, pts| {
                b.iter(|| gp.evaluate(&frame, pts, &p, &mut out).unwrap())
            });
        }
    }
    g.finish();

    let s = synth::generate("smooth", 1).unwrap();
    let mut g = c.benchmark_group("tracker_update");
    let backends: Vec<(&str, Box<dyn Evaluator>)> = {
        let mut v: Vec<(&str, Box<dyn Evaluator>)> =
            vec![("cpu", Box::new(CpuEvaluator::default()))];
        if let Ok(ge) = GpuEvaluator::new(AdapterChoice::Any) {
            v.push(("gpu", Box::new(ge)));
        }
        v
    };
    for (name, ev) in backends {
        let mut t = Tracker::with_evaluator(TrackerConfig::default(), ev).unwrap();
        t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
        let mut k = 0;
        g.bench_function(name, |b| {
            b.iter(|| {
                t.update(&s.frames[ping_pong(k, s.frames.len())]).unwrap();
                k += 1;
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("batch_targets");
    let per = 4096;
    for targets in [1usize, 16, 256] {
        let pts: Vec<Vec<[u32; 2]>> = (0..targets)
            .map(|_| points(per, &frame, &mut rng))
            .collect();
        let mut out = Vec::new();
        g.bench_with_input(BenchmarkId::new("cpu", targets), &pts, |b, pts| {
            b.iter(|| {
                for tp in pts {
                    cpu.evaluate(&frame, tp, &p, &mut out).unwrap();
                }
            })
        });
        if let Some(gp) = gpu.as_mut() {
            let items: Vec<BatchItem> = pts
                .iter()
                .map(|tp| BatchItem {
                    frame: &frame,
                    points: tp,
                    params: p,
                    model: &model,
                })
                .collect();
            g.bench_with_input(BenchmarkId::new("gpu", targets), &items, |b, items| {
                b.iter(|| gp.context_mut().evaluate_batch(items, &mut out).unwrap())
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    targets = kernels
}
criterion_main!(benches);
