//! `llnf-track demo` (the synthetic set tracked in memory) and `llnf-track synth` (written
//! as OTB folders).

use super::mean_scores;
use crate::cli::{DemoArgs, SynthArgs};
use anyhow::Result;
use llnf_track::eval::metrics::score;
use llnf_track::eval::runner::{FrameSource, RunOptions, run as run_seq};
use llnf_track::eval::synth::{self, SCENARIOS};

fn scenarios(name: &str) -> Result<Vec<&'static str>> {
    if name == "all" {
        return Ok(SCENARIOS.to_vec());
    }
    match SCENARIOS.iter().find(|s| **s == name) {
        Some(s) => Ok(vec![*s]),
        None => crate::usage!(
            "--scenario {name:?}: unknown; one of all, {}",
            SCENARIOS.join(", ")
        ),
    }
}

pub(super) fn demo(a: DemoArgs) -> Result<i32> {
    let cfg = a.tracker.config(a.seed)?;
    outln!(
        "llnf-track demo: synthetic set (seed {}), preset {}, clusterer {}",
        a.seed,
        cfg.preset,
        cfg.clustering.clusterer
    );
    outln!(
        "{:<14} {:>8} {:>7} {:>7} {:>6} {:>9} {:>9}",
        "sequence",
        "meanIoU%",
        "AUC",
        "P@20",
        "fails",
        "init ms",
        "trk fps"
    );
    let mut all = Vec::new();
    for (k, name) in scenarios(&a.scenario)?.into_iter().enumerate() {
        let s = synth::generate(name, a.seed).expect("known scenario");
        let init = s.groundtruth[0].expect("synthetic sequences start visible");
        let opts = RunOptions {
            backend: a.tracker.shared.backend,
            strict: true,
            // the backend note once, not per sequence
            quiet: a.tracker.shared.quiet || k > 0,
        };
        let res = run_seq(&cfg, init, FrameSource::memory(&s.frames), opts, |_| {})?;
        let sc = score(&s.groundtruth, &res.reported(), &res.boxes());
        outln!(
            "{:<14} {:>8.1} {:>7.3} {:>7.3} {:>6} {:>9.1} {:>9.0}",
            name,
            100.0 * sc.mean_iou,
            sc.auc,
            sc.precision_20px,
            sc.failures,
            res.init_ms,
            res.tracker_fps()
        );
        all.push(sc);
    }
    let m = mean_scores(&all);
    outln!(
        "{:<14} {:>8.1} {:>7.3} {:>7.3} {:>6}",
        "mean",
        100.0 * m.mean_iou,
        m.auc,
        m.precision_20px,
        m.failures
    );
    Ok(0)
}

pub(super) fn synth_cmd(a: SynthArgs) -> Result<i32> {
    for name in scenarios(&a.scenario)? {
        let s = synth::generate(name, a.seed).expect("known scenario");
        s.write_otb(&a.out)?;
        eprintln!("wrote {}", a.out.join(name).display());
    }
    Ok(0)
}
