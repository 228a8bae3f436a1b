//! The tracker end to end: `update` against resolution (flat) and against the sample count
//! M (linear), initialisation (paper: 5000 samples, PSO 30×20, R = 10; default: k-means
//! R = 32), end-to-end against decode-only on the same JPEG frames, a folder of sequences on
//! 1 vs 2 threads, and the lockstep GPU batch against the CPU.
//!
//! `cargo bench --bench tracker`

mod common;

use common::ping_pong;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use llnf_track::eval::batch::{BatchJob, run_batch};
use llnf_track::eval::runner::{FrameSource, RunOptions, ahead_of, run};
use llnf_track::eval::synth;
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};
use llnf_track::frame::Frame;
use llnf_track::{BBox, Backend, Preset, Tracker, TrackerConfig};
use std::time::{Duration, Instant};

/// The synthetic frame scaled (nearest neighbour) to `w × h`.
fn upscale(f: &Frame, w: u32, h: u32) -> Frame {
    let mut rgb = Vec::with_capacity((3 * w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            rgb.extend_from_slice(&f.pixel(x * f.width / w, y * f.height / h));
        }
    }
    Frame::from_rgb(w, h, rgb).unwrap()
}

fn scaled_box(b: &BBox, sx: f32, sy: f32) -> BBox {
    BBox::new(b.x * sx, b.y * sy, b.w * sx, b.h * sy)
}

/// `update` on the real BoBoT-ped-a frames (the first 40, forth and back), the default
/// against the LLNF path alone: the frames `scripts/peer_speed.py` times OpenCV's KCF and
/// CSRT on. Skipped without `../shared/data`.
fn update_real(c: &mut Criterion) {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/otb/BoBoT-ped-a");
    let Ok(seq) = llnf_track::eval::formats::open_otb(&dir) else {
        eprintln!("no update_real group: {} not found", dir.display());
        return;
    };
    let frames: Vec<Frame> = seq.frames[..40]
        .iter()
        .map(|p| Frame::load(p).unwrap())
        .collect();
    let init = seq.groundtruth[0].unwrap();
    let mut g = c.benchmark_group("update_bobot");
    let mut llnf_only = TrackerConfig::default();
    llnf_only.cf.enabled = false;
    for (name, cfg) in [
        ("default", TrackerConfig::default()),
        ("llnf_only", llnf_only),
    ] {
        let mut t = Tracker::new(cfg).unwrap();
        t.init(&frames[0], init).unwrap();
        let mut k = 0;
        g.bench_function(name, |bch| {
            bch.iter(|| {
                t.update(&frames[ping_pong(k, frames.len())]).unwrap();
                k += 1;
            })
        });
    }
    g.finish();
}

fn update_vs_resolution_and_m(c: &mut Criterion) {
    let s = synth::generate("smooth", 1).unwrap();
    let mut g = c.benchmark_group("update_resolution");
    for (w, h) in [(320u32, 240u32), (640, 480), (1280, 720), (1920, 1080)] {
        let frames: Vec<Frame> = s.frames[..12].iter().map(|f| upscale(f, w, h)).collect();
        let b = scaled_box(
            &s.groundtruth[0].unwrap(),
            w as f32 / 320.0,
            h as f32 / 240.0,
        );
        let mut t = Tracker::new(TrackerConfig::default()).unwrap();
        t.init(&frames[0], b).unwrap();
        let mut k = 0;
        g.bench_function(BenchmarkId::new("cpu", format!("{w}x{h}")), |bch| {
            bch.iter(|| {
                t.update(&frames[ping_pong(k, frames.len())]).unwrap();
                k += 1;
            })
        });
    }
    g.finish();
    let mut g = c.benchmark_group("update_samples");
    for m in [1024usize, 2048, 4096, 8192, 16384] {
        // a larger search region so that M points really are M (stride 1 caps them)
        let mut cfg = TrackerConfig::default();
        (cfg.search.frame_samples, cfg.search.region_scale) = (m, 4.0);
        let mut t = Tracker::new(cfg).unwrap();
        t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
        let mut k = 0;
        g.bench_function(BenchmarkId::new("cpu", m), |bch| {
            bch.iter(|| {
                t.update(&s.frames[ping_pong(k, s.frames.len())]).unwrap();
                k += 1;
            })
        });
    }
    g.finish();
}

fn initialisation(c: &mut Criterion) {
    let s = synth::generate("smooth", 1).unwrap();
    let mut g = c.benchmark_group("init");
    for (name, preset) in [
        ("paper_pso_5000x30x20_R10", Preset::Paper),
        ("default_kmeans_R32", Preset::Default),
    ] {
        let cfg = TrackerConfig::preset(preset);
        let mut t = Tracker::new(cfg).unwrap();
        t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap();
        let i = t.init_info();
        eprintln!(
            "init {name}: total {:.2} ms = features {:.2} ms + clustering {:.2} ms + rest {:.2} ms",
            i.total_ms,
            i.features_ms,
            i.cluster_ms,
            i.total_ms - i.features_ms - i.cluster_ms
        );
        g.bench_function(name, |b| {
            b.iter(|| t.init(&s.frames[0], s.groundtruth[0].unwrap()).unwrap())
        });
    }
    g.finish();
}

fn end_to_end_vs_decode(c: &mut Criterion) {
    // the same frames as JPEG files: BoBoT-ped-a (the speed table's clip) or Crossing when there,
    // else a synthetic sequence
    let shared = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/otb");
    let real = ["BoBoT-ped-a", "Crossing"]
        .iter()
        .map(|n| shared.join(n))
        .find(|d| d.join("img").is_dir());
    let tmp = tempfile::tempdir().unwrap();
    // the clip in the benchmarks' ids: criterion compares a run with the last of the same id
    let clip = real.as_ref().map_or("synth-smooth".to_string(), |d| {
        d.file_name().unwrap().to_string_lossy().into_owned()
    });
    let (paths, init) = if let Some(dir) = real {
        let seq = llnf_track::eval::formats::open_otb(&dir).unwrap();
        (seq.frames.clone(), seq.groundtruth[0].unwrap())
    } else {
        let s = synth::generate("smooth", 1).unwrap();
        let p: Vec<_> = s
            .frames
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let p = tmp.path().join(format!("{:04}.jpg", i + 1));
                f.save(&p).unwrap();
                p
            })
            .collect();
        (p, s.groundtruth[0].unwrap())
    };
    eprintln!(
        "end_to_end: {} frames from {}",
        paths.len(),
        paths[0].parent().unwrap().display()
    );
    let mut g = c.benchmark_group("end_to_end");
    g.bench_function(BenchmarkId::new("decode_only", &clip), |b| {
        b.iter(|| {
            for p in &paths {
                std::hint::black_box(Frame::load(p).unwrap());
            }
        })
    });
    let cfg = TrackerConfig::default();
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    g.bench_function(BenchmarkId::new("track_e2e_cpu", &clip), |b| {
        b.iter(|| {
            run(
                &cfg,
                init,
                FrameSource::disk(paths.clone(), ahead_of(paths.first().map(|p| p.as_path()))),
                opts,
                |_| {},
            )
            .unwrap()
        })
    });
    g.finish();
}

fn folder_throughput(c: &mut Criterion) {
    let seqs: Vec<_> = synth::SCENARIOS
        .iter()
        .map(|n| synth::generate(n, 1).unwrap())
        .collect();
    let cfg = TrackerConfig::default();
    let opts = RunOptions {
        backend: Backend::Cpu,
        strict: true,
        quiet: true,
    };
    let mut g = c.benchmark_group("folder_8_sequences");
    g.sample_size(10);
    for threads in [1usize, 2] {
        g.bench_function(BenchmarkId::new("cpu_threads", threads), |b| {
            b.iter(|| {
                let next = std::sync::atomic::AtomicUsize::new(0);
                std::thread::scope(|sc| {
                    for _ in 0..threads {
                        sc.spawn(|| {
                            loop {
                                let k = next.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                                let Some(s) = seqs.get(k) else { break };
                                run(
                                    &cfg,
                                    s.groundtruth[0].unwrap(),
                                    FrameSource::memory(&s.frames),
                                    opts,
                                    |_| {},
                                )
                                .unwrap();
                            }
                        });
                    }
                });
            })
        });
    }
    match GpuContext::new(AdapterChoice::Any) {
        Ok(mut ctx) => {
            eprintln!("GPU adapter: {}", ctx.adapter_name());
            g.bench_function("gpu_lockstep_batch", |b| {
                b.iter_custom(|iters| {
                    let t = Instant::now();
                    for _ in 0..iters {
                        let jobs = seqs
                            .iter()
                            .map(|s| BatchJob {
                                cfg: cfg.clone(),
                                init: s.groundtruth[0].unwrap(),
                                source: FrameSource::memory(&s.frames),
                            })
                            .collect();
                        run_batch(jobs, &mut ctx, |_| {}).unwrap();
                    }
                    t.elapsed()
                })
            });
        }
        Err(e) => eprintln!("no GPU row: {e}"),
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(300)).measurement_time(Duration::from_secs(2));
    targets = update_real, update_vs_resolution_and_m, initialisation, end_to_end_vs_decode, folder_throughput
}
criterion_main!(benches);
