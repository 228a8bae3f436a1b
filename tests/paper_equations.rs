//! The paper's equations, one hand-computed case each, against the code the paper preset
//! runs (docs/method.md states each). Eq. 3, 4, 6 and 7–9 are checked where they are
//! implemented:
//!
//! - eq. 3 (neighbourhood means, border clamp): `features::tests::eq3_neighbourhood_mean_and_border_clamp`
//! - eq. 4 (labels): `model::sampling::tests::labels_follow_eq4_and_modes_place_samples`
//! - eq. 6 (the three terms by hand): `model::fitness::tests::eq6_terms_by_hand`
//! - eq. 7–9 (rule output, weights, normalised sum by hand; Σ from the largest deviation):
//!   `model::llnf::tests::eq9_by_hand`, `eq7_linear_consequent`,
//!   `from_clusters_sigma_and_labels`
//!
//! Here: a PSO step of eq. 5 from known draws, eq. 10 with explicit matrices, one eq. 11
//! update from known weights and draws, and the paper preset's settings of the guards.

use llnf_track::model::pso::{Pso, step};
use llnf_track::predictor::{Linear, pull_towards_best};
use llnf_track::{Preset, TrackerConfig};

fn close(a: f32, b: f32) {
    assert!((a - b).abs() < 1e-6, "{a} vs {b}");
}

/// Eq. 5 as written: `v = c1·r1·(g − x) + c2·r2·(p − x)`, `x ← x + v`; no inertia (the old
/// velocity does not count) and no clamp in the paper preset.
#[test]
fn eq5_one_pso_step_from_known_draws() {
    let pso = TrackerConfig::preset(Preset::Paper).clustering.pso;
    assert_eq!(
        (pso.inertia, pso.v_max),
        (None, 0.0),
        "the paper preset adds neither"
    );
    let (x, v_old, g, p) = (0.2, 0.7, 0.6, 0.4);
    let (r1, r2) = (0.5, 0.25);
    // 1.5·0.5·(0.6 − 0.2) + 1.5·0.25·(0.4 − 0.2) = 0.3 + 0.075
    let (x1, v1) = step(x, v_old, g, p, (r1, r2), &pso);
    close(v1, 0.375);
    close(x1, 0.575);
    // a large pull is not clamped as written; with the default's guard it is
    let (_, v) = step(0.0, 0.0, 1.0, 1.0, (1.0, 1.0), &pso);
    close(v, 3.0);
    let (_, v) = step(0.0, 0.0, 1.0, 1.0, (1.0, 1.0), &Pso::default());
    close(v, Pso::default().v_max);
}

fn lin(b0: [f32; 4], b1: [[f32; 4]; 4], b2: [[f32; 4]; 4]) -> Linear {
    Linear { b0, b1, b2 }
}

/// Eq. 10: `X_{t+1} = B0 + B1·X_t + B2·X_{t−1}` with explicit matrices.
#[test]
fn eq10_with_explicit_matrices() {
    let b0 = [0.01, -0.02, 0.0, 0.005];
    let b1 = [
        [2.0, 0.0, 0.0, 0.0],
        [0.0, 1.5, 0.1, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 0.5],
    ];
    let b2 = [
        [-1.0, 0.0, 0.0, 0.0],
        [0.0, -0.5, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0],
        [0.0, 0.2, 0.0, 0.5],
    ];
    let xt = [0.5, 0.4, 0.1, 0.2];
    let xt1 = [0.45, 0.42, 0.1, 0.22];
    let x = lin(b0, b1, b2).predict(&xt, &xt1);
    // row by row: b0 + b1·xt + b2·xt1
    close(x[0], 0.01 + 2.0 * 0.5 - 0.45); // 0.56
    close(x[1], -0.02 + 1.5 * 0.4 + 0.1 * 0.1 - 0.5 * 0.42); // 0.38
    close(x[2], 0.1);
    close(x[3], 0.005 + 0.5 * 0.2 + 0.2 * 0.42 + 0.5 * 0.22); // 0.299
}

/// Eq. 11: every predictor but the best moves towards it by
/// `δ · |w_i − w_best| / Σ w` of the way.
#[test]
fn eq11_one_update_from_known_weights_and_draws() {
    let zero = [[0.0; 4]; 4];
    let mut preds = [
        lin([0.0; 4], zero, zero),
        lin([1.0, 2.0, 3.0, 4.0], zero, zero),
        lin([2.0; 4], zero, zero),
    ];
    let weights = [0.2, 0.6, 0.2];
    let mut draws = [0.5f32, 1.0].into_iter();
    let best = pull_towards_best(&mut preds, &weights, || draws.next().unwrap());
    assert_eq!(best, 1);
    assert_eq!(preds[1].b0, [1.0, 2.0, 3.0, 4.0], "the best does not move");
    // predictor 0: pull 0.5 · |0.2 − 0.6| / 1.0 = 0.2 of the way from 0 to the best
    let want0 = [0.2, 0.4, 0.6, 0.8];
    // predictor 2: pull 1.0 · 0.4 = 0.4 of the way from 2 to the best
    let want2 = [1.6, 2.0, 2.4, 2.8];
    for i in 0..4 {
        close(preds[0].b0[i], want0[i]);
        close(preds[2].b0[i], want2[i]);
    }
}

/// What the paper preset runs: its N, R, K, M, the predicted size feeding the search, and
/// none of the guards or additions.
#[test]
fn the_paper_preset_is_as_written() {
    let c = TrackerConfig::preset(Preset::Paper);
    assert_eq!(
        (
            c.clustering.init_samples,
            c.clustering.clusters,
            c.predictor.count,
            c.search.frame_samples
        ),
        (5000, 10, 8, 1000)
    );
    let pso = &c.clustering.pso;
    assert_eq!((pso.particles, pso.iterations), (30, 20));
    assert!(c.search.predict_size);
    assert_eq!(c.predictor.max_scale_step, 0.0);
    assert_eq!(c.predictor.mutation, 0.0);
    assert!(!c.cf.enabled);
    assert_eq!(c.llnf.threshold, 0.5);
}
