//! Many targets in one video (`MultiTracker`, `track --targets`): 1, 4, 16 and 64 targets
//! on a 640×480, a 1280×720 and a 1920×1080 synthetic video, one frame per iteration, the frame read
//! from its JPEG file in every row (as `track` reads a folder). Throughput is in target
//! updates per second. Rows:
//!
//! - `separate/N`: N single-target trackers, each reading the frame itself (what N runs of
//!   `llnf-track track` cost, on one thread);
//! - `cpu_1_thread/N`, `cpu_all_cores/N`: one `MultiTracker` on the CPU, the frame read once;
//! - `gpu/N`: one `MultiTracker` on the GPU (one dispatch per frame), all cores for the rest.
//!
//! The videos tile the synthetic "smooth" scene (each tile its own seed); target `i` follows
//! the object of tile `i mod tiles`, so every target is a tracked object in steady state.
//!
//! `cargo bench --bench multi`

mod common;

use common::ping_pong;
use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use llnf_track::evaluator::gpu::{AdapterChoice, GpuContext};
use llnf_track::frame::Frame;
use llnf_track::multi::{MultiBackend, MultiTracker, TargetSpec, derive_seed};
use llnf_track::{BBox, Tracker, TrackerConfig};
use std::path::PathBuf;
use std::time::Duration;

const FRAMES: usize = 12;

/// A `w × h` video of 320×240 tiles of the smooth scene written as JPEG files, and each
/// whole tile's first box in frame pixels.
fn video(dir: &std::path::Path, w: u32, h: u32) -> (Vec<PathBuf>, Vec<BBox>) {
    let (cols, rows) = (w.div_ceil(320), h.div_ceil(240));
    let tiles: Vec<_> = (0..cols * rows)
        .map(|k| llnf_track::eval::synth::generate("smooth", 1 + k as u64).unwrap())
        .collect();
    let mut paths = Vec::new();
    for i in 0..FRAMES {
        let mut rgb = Vec::with_capacity((3 * w * h) as usize);
        for y in 0..h {
            for x in 0..w {
                let t = &tiles[((y / 240) * cols + x / 320) as usize];
                rgb.extend_from_slice(&t.frames[i].pixel(x % 320, y % 240));
            }
        }
        let p = dir.join(format!("{w}x{h}_{i:04}.jpg"));
        Frame::from_rgb(w, h, rgb).unwrap().save(&p).unwrap();
        paths.push(p);
    }
    let mut boxes = Vec::new();
    for r in 0..h / 240 {
        for c in 0..w / 320 {
            let b = tiles[(r * cols + c) as usize].groundtruth[0].unwrap();
            boxes.push(BBox::new(
                b.x + 320.0 * c as f32,
                b.y + 240.0 * r as f32,
                b.w,
                b.h,
            ));
        }
    }
    (paths, boxes)
}

fn specs(boxes: &[BBox], n: usize) -> Vec<TargetSpec> {
    (0..n)
        .map(|i| TargetSpec {
            id: i as u32 + 1,
            start: 0,
            bbox: boxes[i % boxes.len()],
            line: i + 1,
        })
        .collect()
}

fn targets(c: &mut Criterion) {
    let dir = tempfile::tempdir().unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let gpu_ok = match GpuContext::new(AdapterChoice::Any) {
        Ok(ctx) => {
            eprintln!("GPU adapter: {}", ctx.adapter_name());
            true
        }
        Err(e) => {
            eprintln!("no GPU rows: {e}");
            false
        }
    };
    eprintln!("CPU threads for cpu_all_cores and gpu: {cores}");
    for (w, h) in [(640u32, 480u32), (1280, 720), (1920, 1080)] {
        let (paths, boxes) = video(dir.path(), w, h);
        let first = Frame::load(&paths[0]).unwrap();
        let mut g = c.benchmark_group(format!("targets_{w}x{h}"));
        for n in [1usize, 4, 16, 64] {
            g.throughput(Throughput::Elements(n as u64));
            // N separate single-target runs: each reads the frame itself
            let mut singles: Vec<Tracker> = specs(&boxes, n)
                .iter()
                .map(|s| {
                    let cfg = TrackerConfig {
                        seed: derive_seed(0, s.id),
                        ..Default::default()
                    };
                    let mut t = Tracker::new(cfg).unwrap();
                    t.init(&first, s.bbox).unwrap();
                    t
                })
                .collect();
            let mut k = 0;
            g.bench_function(BenchmarkId::new("separate", n), |b| {
                b.iter(|| {
                    let p = &paths[ping_pong(k, FRAMES)];
                    for t in singles.iter_mut() {
                        t.update(&Frame::load(p).unwrap()).unwrap();
                    }
                    k += 1;
                })
            });
            drop(singles);
            let mut rows: Vec<(&str, MultiBackend)> = vec![
                ("cpu_1_thread", MultiBackend::Cpu { threads: 1 }),
                ("cpu_all_cores", MultiBackend::Cpu { threads: cores }),
            ];
            if gpu_ok {
                let ctx = GpuContext::new(AdapterChoice::Any).unwrap();
                rows.push((
                    "gpu",
                    MultiBackend::Gpu {
                        ctx: Box::new(ctx),
                        threads: cores,
                    },
                ));
            }
            for (name, backend) in rows {
                let mut mt =
                    MultiTracker::new(TrackerConfig::default(), specs(&boxes, n), backend).unwrap();
                mt.step(&first).unwrap();
                let mut k = 0;
                g.bench_function(BenchmarkId::new(name, n), |b| {
                    b.iter(|| {
                        let f = Frame::load(&paths[ping_pong(k, FRAMES)]).unwrap();
                        assert_eq!(mt.step(&f).unwrap().len(), n);
                        k += 1;
                    })
                });
            }
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).warm_up_time(Duration::from_millis(200)).measurement_time(Duration::from_secs(1));
    targets = targets
}
criterion_main!(benches);
