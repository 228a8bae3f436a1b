//! Tests of the search estimator.

use super::*;
use crate::frame::Frame;

/// A 60×60 frame whose LLNF outputs are 1 on the 10×10 square at (20, 20), 0 elsewhere.
fn observe(s: &mut Search, pred: BBox, last: BBox, lost: bool) -> Estimate {
    let square = |x: u32, y: u32| f32::from((20..30).contains(&x) && (20..30).contains(&y));
    observe_map(s, pred, last, lost, &square)
}

/// A 60×60 frame whose LLNF output at pixel `(x, y)` is `y_at(x, y)`.
fn observe_map(
    s: &mut Search,
    pred: BBox,
    last: BBox,
    lost: bool,
    y_at: &dyn Fn(u32, u32) -> f32,
) -> Estimate {
    let frame = Frame::from_rgb(60, 60, vec![0; 60 * 60 * 3]).unwrap();
    let mut points = Vec::new();
    s.lay_out(&BBox::new(0.0, 0.0, 60.0, 60.0), &mut points);
    let ys: Vec<f32> = points.iter().map(|p| y_at(p[0], p[1])).collect();
    s.estimate(&Observation {
        frame: &frame,
        points: &points,
        ys: &ys,
        pred,
        last,
        lost,
        width: 60,
        height: 60,
    })
}

fn search() -> Search {
    let mut cfg = TrackerConfig::default();
    // stride 1 over the 60×60 frame; one scale, the last size (the default's five are
    // 0.95…1.05 geometric, whose middle one is 0.99875, not 1)
    (cfg.search.frame_samples, cfg.search.scale_steps) = (3600, 1);
    cfg.cf.enabled = false;
    let mut s = Search::new(&cfg);
    s.init_score = 1.0;
    s
}

#[test]
fn the_box_of_the_highest_contrast_wins_and_a_weak_one_is_lost() {
    let mut s = search();
    assert_eq!(s.scale_pairs, [(1.0, 1.0)]);
    // predicted 3 px off, at the last size: the box snaps onto the square (the cells
    // 20..30, whose centres are at 20.5..29.5)
    let b = BBox::new(23.0, 22.0, 10.0, 10.0);
    let e = observe(&mut s, b, b, false);
    assert!(e.found);
    assert_eq!(e.bbox, BBox::new(20.5, 20.5, 10.0, 10.0));
    assert_eq!(e.score, 1.0);
    // a first frame twice as contrasted: 1.0 is below 0.6 × 2 once lost, above 0.4 × 2
    // while tracked
    s.init_score = 2.0;
    assert!(observe(&mut s, b, b, false).found);
    assert!(!observe(&mut s, b, b, true).found);
}

#[test]
fn the_motion_prior_pulls_towards_the_prediction_but_not_while_lost() {
    let mut s = search();
    s.cfg.motion_prior = 1e3;
    // a strong prior at a prediction far from the square keeps the box near it…
    let far = BBox::new(45.0, 45.0, 10.0, 10.0);
    let e = observe(&mut s, far, far, false);
    assert!((e.bbox.cx() - 50.0).abs() < 2.0, "{}", e.bbox);
    // …but lost, the prior is off and the square is found again
    let e = observe(&mut s, far, far, true);
    assert_eq!(e.bbox, BBox::new(20.5, 20.5, 10.0, 10.0));
}

/// While lost the search covers the frame, and a box cut by the frame's top edge has a
/// clipped box and ring: 5 rows of target-like output there beat the whole target (a
/// square of 0.8) unless the box must lie `lost_inside` on the grid.
#[test]
fn a_lost_search_does_not_take_a_box_cut_by_the_frames_edge() {
    let y_at = |x: u32, y: u32| {
        let square = (20..30).contains(&x) && (20..30).contains(&y);
        let edge = (40..50).contains(&x) && y < 5;
        if edge {
            1.0
        } else if square {
            0.8
        } else {
            0.0
        }
    };
    let pred = BBox::new(40.0, 40.0, 10.0, 10.0);
    let mut s = search();
    assert_eq!(s.cfg.lost_inside, 0.75, "the default");
    let e = observe_map(&mut s, pred, pred, true, &y_at);
    assert_eq!(e.bbox, BBox::new(20.5, 20.5, 10.0, 10.0));
    s.cfg.lost_inside = 0.0;
    let e = observe_map(&mut s, pred, pred, true, &y_at);
    assert!(
        e.bbox.cy() < 3.0 && (e.bbox.cx() - 45.0).abs() < 2.0,
        "{}",
        e.bbox
    );
    // tracked (not lost) the share is not asked: the same box cut by the edge wins when
    // it is the prediction
    s.cfg.lost_inside = 0.75;
    let at_edge = BBox::new(40.0, -5.0, 10.0, 10.0);
    let e = observe_map(&mut s, at_edge, at_edge, false, &y_at);
    assert!(e.bbox.cy() < 3.0, "{}", e.bbox);
}
