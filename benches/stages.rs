//! Where `update`'s time goes, stage by stage, on BoBoT-ped-a (320×240, a 56×156 walker;
//! `../shared/data/otb`, else the synthetic smooth scene): the default's features + LLNF at
//! the grid of points its `prepare` lays out, the HOG extraction of the translation window, the translation
//! filter's observe (extraction + FFT) / detect / train, the scale filter's observe (its
//! pyramid) / detect / train, and whole updates with and without the filters (the
//! difference is the filters and the fusion; the LLNF box search is in both).
//!
//! `cargo bench --bench stages`

mod common;

use common::ping_pong;
use criterion::{Criterion, criterion_group, criterion_main};
use llnf_track::cf::Layout;
use llnf_track::cf::hog::{self, GreyPlane, HogScratch, PatchGeom};
use llnf_track::eval::formats::open_otb;
use llnf_track::eval::synth;
use llnf_track::evaluator::Evaluator;
use llnf_track::evaluator::cpu::CpuEvaluator;
use llnf_track::frame::Frame;
use llnf_track::{BBox, Tracker, TrackerConfig};
use std::time::Duration;

/// The first 60 frames of BoBoT-ped-a and its first box, or the synthetic smooth scene's.
fn clip() -> (String, Vec<Frame>, BBox) {
    let dir =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data/otb/BoBoT-ped-a");
    if let Ok(seq) = open_otb(&dir) {
        let frames = seq
            .frames
            .iter()
            .take(60)
            .map(|p| Frame::load(p).unwrap())
            .collect();
        return ("BoBoT-ped-a".into(), frames, seq.groundtruth[0].unwrap());
    }
    eprintln!(
        "{} not found: the synthetic smooth scene instead",
        dir.display()
    );
    let s = synth::generate("smooth", 1).unwrap();
    ("synth-smooth".into(), s.frames, s.groundtruth[0].unwrap())
}

fn stages(c: &mut Criterion) {
    let (name, frames, b) = clip();
    let cfg = TrackerConfig::default();
    let cf = cfg.cf;
    let l = Layout::new(&cf, &b);
    let (ww, wh) = l.window();
    eprintln!(
        "{name}: box {:.0}×{:.0}; translation window {}×{} cells of {:.1} px; scale patch {}×{} cells × {} scales",
        b.w, b.h, l.cells_w, l.cells_h, l.cell, l.scale_w, l.scale_h, cf.scale_steps
    );
    let f1 = &frames[1];
    let mut g = c.benchmark_group(format!("stages_{name}"));

    // features + LLNF at the search grid (the model the tracker learns on frame 0)
    let mut t = Tracker::new(cfg.clone()).unwrap();
    t.init(&frames[0], b).unwrap();
    let mut cpu = CpuEvaluator::default();
    cpu.set_model(t.model()).unwrap();
    // the tracker's own grid on frame 1 (the search region clipped to the frame)
    let pts = t.prepare(f1).unwrap().to_vec();
    let p = *t.feature_params();
    let mut ys = Vec::new();
    g.bench_function(format!("features_llnf_{}_points", pts.len()), |bch| {
        bch.iter(|| cpu.evaluate(f1, &pts, &p, &mut ys).unwrap())
    });

    let geom = PatchGeom {
        cx: b.cx(),
        cy: b.cy(),
        src_w: ww,
        src_h: wh,
        cells_w: l.cells_w,
        cells_h: l.cells_h,
    };
    let mut scratch = HogScratch::default();
    // every stage reads the frame afresh (the plane reset): what one patch costs alone
    let mut grey = GreyPlane::default();
    let mut feats = Vec::new();
    g.bench_function("hog_translation_window", |bch| {
        bch.iter(|| {
            grey.reset();
            hog::features(f1, &mut grey, &geom, &mut scratch, &mut feats)
        })
    });

    let mut trans = l.translation(&cf);
    grey.reset();
    trans.observe(&frames[0], &mut grey, &geom);
    trans.train(1.0, 0.0, 0.0);
    g.bench_function("translation_observe", |bch| {
        bch.iter(|| {
            grey.reset();
            trans.observe(f1, &mut grey, &geom)
        })
    });
    g.bench_function("translation_detect", |bch| {
        bch.iter(|| {
            std::hint::black_box(trans.detect());
        })
    });
    g.bench_function("translation_train", |bch| {
        bch.iter(|| trans.train(cf.learning_rate, 0.0, 0.0))
    });

    let mut scale = l.scale(&cf);
    grey.reset();
    scale.observe(&frames[0], &mut grey, b.cx(), b.cy(), b.w, b.h);
    scale.train(1.0, 0.0);
    g.bench_function("scale_observe", |bch| {
        bch.iter(|| {
            grey.reset();
            scale.observe(f1, &mut grey, b.cx(), b.cy(), b.w, b.h)
        })
    });
    g.bench_function("scale_detect", |bch| {
        bch.iter(|| std::hint::black_box(scale.detect()))
    });
    g.bench_function("scale_train", |bch| {
        bch.iter(|| scale.train(cf.scale_learning_rate, 0.0))
    });

    for (label, with_cf) in [("update_default", true), ("update_without_filters", false)] {
        let mut c2 = cfg.clone();
        c2.cf.enabled = with_cf;
        let mut t = Tracker::new(c2).unwrap();
        t.init(&frames[0], b).unwrap();
        let mut k = 0;
        g.bench_function(label, |bch| {
            bch.iter(|| {
                t.update(&frames[ping_pong(k, frames.len())]).unwrap();
                k += 1;
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = stages
}
criterion_main!(benches);
