//! Tests of the fused estimator.

use super::*;
use crate::frame::Frame;

/// A grey 120×120 frame with a textured 20×20 target at (50, 50).
fn frame() -> Frame {
    let mut px = vec![90u8; 120 * 120 * 3];
    for y in 50..70 {
        for x in 50..70 {
            let v = if (x / 4 + y / 3) % 2 == 0 { 230 } else { 20 };
            let k = (y * 120 + x) * 3;
            px[k..k + 3].copy_from_slice(&[v, v / 2, 255 - v]);
        }
    }
    Frame::from_rgb(120, 120, px).unwrap()
}

fn fusion<'a>(frame: &'a Frame, pred: BBox, contrast: &'a dyn Fn(&BBox) -> f32) -> Fusion<'a> {
    let (width, height) = (frame.width, frame.height);
    Fusion {
        frame,
        pred,
        llnf_box: pred,
        contrast,
        init_score: 1.0,
        lost: false,
        width,
        height,
    }
}

/// The estimator started on `b` in `frame`.
fn start(cfg: CfConfig, frame: &Frame, b: &BBox) -> FusedEstimator {
    FusedEstimator::new(cfg, &fusion(frame, *b, &|_: &BBox| 1.0), b)
}

/// The reported confidence is the weaker cue: with the LLNF seeing the target as on the
/// first frame it is the filter's (peak over reference); with the LLNF seeing none of
/// it, it is that, while found/lost and the box still follow the filter. (The number
/// before the found flag is folded in: `cf_flag_confidence` off.)
#[test]
fn the_confidence_is_the_weaker_of_the_two_cues() {
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let mut cfg = CfConfig::default();
    cfg.confidence.flag_confidence = false;
    assert_eq!(start(cfg, &f, &target).first_confidence(), None);
    let run = |contrast: &dyn Fn(&BBox) -> f32| {
        let mut a = start(cfg, &f, &target);
        (0..3)
            .map(|_| a.estimate(&fusion(&f, target, contrast)))
            .last()
            .unwrap()
    };
    let (as_first, none) = (run(&|_: &BBox| 1.0), run(&|_: &BBox| 0.0));
    assert!(as_first.found && none.found);
    assert!(
        as_first.score > 0.5 && as_first.score <= 1.0,
        "{}",
        as_first.score
    );
    // the LLNF cue is 1 at the peak: the filter's is the weaker
    assert_eq!(as_first.confidence, as_first.score);
    assert!(none.score > 0.5, "the filter alone: {}", none.score);
    assert!(none.confidence.abs() < 1e-5, "{}", none.confidence);
}

#[test]
fn the_fused_peak_recentres_on_the_learnt_target() {
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let mut a = start(CfConfig::default(), &f, &target);
    // predicted 5 px right and 3 px down of the target; no LLNF contrast anywhere
    let flat = |_: &BBox| 0.0;
    let Estimate {
        bbox: b,
        score,
        found,
        ..
    } = a.estimate(&fusion(&f, BBox::new(55.0, 53.0, 20.0, 20.0), &flat));
    assert!(found && score > 0.0);
    // at least half of the 5.8 px offset undone (the texture repeats every 6 rows, so
    // the vertical shift is the less certain)
    let off = |x: f32, y: f32| (x - 60.0).hypot(y - 60.0);
    assert!(off(b.cx(), b.cy()) < 0.5 * off(65.0, 63.0), "{b}");
    assert!((b.cx() - 60.0).abs() < 1.5, "{b}");
    assert!(
        (b.w - 20.0).abs() < 2.0,
        "the scale filter keeps the size: {b}"
    );
}

/// A grey 240×240 frame with a `side × side` target centred at (120, 120): the same pattern
/// at every side, scaled with it.
fn target_of_side(side: usize) -> (Frame, BBox) {
    let mut px = vec![90u8; 240 * 240 * 3];
    let x0 = 120 - side / 2;
    for y in x0..x0 + side {
        for x in x0..x0 + side {
            // a smooth pattern, in units of the target's side
            let (u, v) = ((x - x0) as f32 / side as f32, (y - x0) as f32 / side as f32);
            let tau = std::f32::consts::TAU;
            let c = (128.0 + 100.0 * (tau * 2.5 * u).sin() * (tau * 1.5 * v).cos()) as u8;
            let k = (y * 240 + x) * 3;
            px[k..k + 3].copy_from_slice(&[c, c / 2, 255 - c]);
        }
    }
    let b = BBox::new(x0 as f32, x0 as f32, side as f32, side as f32);
    (Frame::from_rgb(240, 240, px).unwrap(), b)
}

/// The target learnt at 40 × 40, the reference set, then one frame lost and the target
/// back at `side` on the next ones (the LLNF's contrast standing in as the box's overlap
/// with the target): the boxes of the frames from the one that ends the loss. With
/// `stays_lost`, each of those frames is lost while the one before was (else only the
/// first is).
fn back_after_a_loss(cfg: CfConfig, side: usize, stays_lost: bool) -> Vec<Estimate> {
    let (first, b0) = target_of_side(40);
    let (later, b) = target_of_side(side);
    let mut a = start(cfg, &first, &b0);
    let seen = |t: BBox| move |x: &BBox| 1.5 * x.iou(&t);
    for _ in 0..cfg.confidence.ref_frames + 2 {
        a.estimate(&fusion(&first, b0, &seen(b0)));
    }
    let back = seen(b);
    let mut lost = true;
    (0..4)
        .map(|_| {
            let mut fu = fusion(&later, b0, &back);
            fu.lost = lost;
            let e = a.estimate(&fu);
            lost = stays_lost && !e.found;
            e
        })
        .collect()
}

fn after_a_loss(cfg: CfConfig, side: usize) -> Vec<Estimate> {
    back_after_a_loss(cfg, side, false)
}

fn search_off(mut cfg: CfConfig) -> CfConfig {
    cfg.confidence.reacquire_scales = 0;
    cfg
}

/// A loss ending on a target whose size has not changed: no other size wins, and every
/// box, score and flag is the one without the search, bit for bit (the search's windows
/// must not become the frame's peak or what the filter learns).
#[test]
fn a_size_search_that_finds_no_better_size_changes_nothing() {
    let cfg = CfConfig::default();
    let (on, off) = (after_a_loss(cfg, 40), after_a_loss(search_off(cfg), 40));
    assert!(on[0].found, "the loss ends");
    for (a, b) in on.iter().zip(&off) {
        assert_eq!(
            (a.bbox, a.score, a.confidence, a.found),
            (b.bbox, b.score, b.confidence, b.found)
        );
    }
}

/// A loss ending on a target that shrank from 40 to 24 px while lost, beyond the scale
/// filter's ±32 %: the search takes a size near 24 (0.63×: the filter's peak 1.9× the old
/// size's, the contrast +0.79) on the frame that ends the loss and keeps it; without it the
/// box keeps the old size.
#[test]
fn a_loss_ends_at_the_size_the_target_has_now() {
    let mut cfg = CfConfig::default();
    // at the old size the filter's peak on the shrunk target is low: found at any level
    (cfg.confidence.reacquire, cfg.confidence.lost) = (0.0, 0.0);
    let (on, off) = (after_a_loss(cfg, 24), after_a_loss(search_off(cfg), 24));
    let w = |v: &[Estimate]| v.iter().map(|f| f.bbox.w).collect::<Vec<_>>();
    assert!(on.iter().all(|f| f.found) && off.iter().all(|f| f.found));
    assert!(
        on.iter().all(|f| (f.bbox.w - 24.0).abs() < 3.0),
        "with the search: {:?}",
        w(&on)
    );
    assert!(
        off.iter().all(|f| f.bbox.w > 36.0),
        "without it: {:?}",
        w(&off)
    );
}

/// A target that shrank from 40 to 24 px while lost: at the old size the filter's peak on
/// it stays under `cf_reacquire`, so the loss never ends; with `cf_lost_scales` the lost
/// frame reads other sizes too, and the loss ends at once at a size near 24, kept after.
/// The same target at its old size ends the loss at the old size either way.
#[test]
fn a_lost_target_is_found_again_at_the_size_it_has_now() {
    let cfg = CfConfig::default();
    let mut off = cfg;
    off.confidence.lost_scales = 0;
    let (on, without) = (
        back_after_a_loss(cfg, 24, true),
        back_after_a_loss(off, 24, true),
    );
    let w = |v: &[Estimate]| v.iter().map(|f| (f.found, f.bbox.w)).collect::<Vec<_>>();
    assert!(
        on.iter().all(|f| f.found && (f.bbox.w - 24.0).abs() < 3.0),
        "with the lost frames' sizes: {:?}",
        w(&on)
    );
    assert!(
        without.iter().all(|f| !f.found && f.bbox.w > 36.0),
        "without them: {:?}",
        w(&without)
    );
    let (same, same_off) = (
        back_after_a_loss(cfg, 40, true),
        back_after_a_loss(off, 40, true),
    );
    assert!(same[0].found && same_off[0].found);
    assert_eq!(
        same[0].bbox, same_off[0].bbox,
        "found at the old size: no search"
    );
}

/// With the found flag folded in (`cf_flag_confidence`, the default), a found frame reports
/// at least ½ and a lost one less, and within each the weaker cue's order is kept: a found
/// frame whose LLNF sees none of the target (weaker cue 0) reports 0.7, one whose LLNF sees
/// it as on the first frame more; the target gone, the frame is lost and reports under ½.
#[test]
fn the_confidence_is_at_least_one_half_exactly_when_found() {
    let flag = |x: f32, found: bool| flagged(x, found, 1.0);
    assert_eq!((flag(0.0, true), flag(0.0, false)), (0.7, 0.2));
    assert_eq!((flag(-1.0, false), flag(-1.0, true)), (0.0, 0.5));
    assert_eq!((flag(1.5, false), flag(9.0, true)), (0.5, 1.0));
    assert!(flag(0.3, true) < flag(0.4, true) && flag(0.3, false) < flag(0.4, false));
    // a track found again and not yet settled: the bottom of the found half at w = 0
    assert_eq!(
        (flagged(1.5, true, 0.0), flagged(1.5, false, 0.0)),
        (0.5, 0.5)
    );
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let last = |a: &mut FusedEstimator, fr: &Frame, c: &dyn Fn(&BBox) -> f32| {
        (0..3)
            .map(|_| a.estimate(&fusion(fr, target, c)))
            .last()
            .unwrap()
    };
    let mut a = start(CfConfig::default(), &f, &target);
    // the box given is the target: the top of the found half
    assert_eq!(a.first_confidence(), Some(1.0));
    let none = last(&mut a, &f, &|_: &BBox| 0.0);
    let mut b = start(CfConfig::default(), &f, &target);
    let seen = last(&mut b, &f, &|_: &BBox| 1.0);
    assert!(none.found && seen.found);
    assert!((none.confidence - 0.7).abs() < 1e-4, "{}", none.confidence);
    assert!(
        seen.confidence > none.confidence && seen.confidence <= 1.0,
        "{}",
        seen.confidence
    );
    let blank = Frame::from_rgb(120, 120, vec![90u8; 120 * 120 * 3]).unwrap();
    let gone = last(&mut b, &blank, &|_: &BBox| 0.0);
    assert!(
        !gone.found && gone.confidence < 0.5,
        "{} {}",
        gone.found,
        gone.confidence
    );
}

/// A track found again is not yet confirmed (`cf_refound_frames`, τ = 20): the first found
/// frames after a loss report little above ½, rising back frame by frame to what a track
/// never lost reports; with the weight off (0) the first found frame already reports it.
/// Boxes and flags are the same either way.
#[test]
fn a_track_found_again_reports_a_confidence_that_rises_back() {
    let (first, b0) = target_of_side(40);
    let blank = Frame::from_rgb(240, 240, vec![90u8; 240 * 240 * 3]).unwrap();
    let seen = move |x: &BBox| 1.5 * x.iou(&b0);
    let run = |refound: f32| {
        let mut cfg = CfConfig::default();
        cfg.confidence.refound_frames = refound;
        let mut a = start(cfg, &first, &b0);
        let tracked: Vec<Estimate> = (0..cfg.confidence.ref_frames + 4)
            .map(|_| a.estimate(&fusion(&first, b0, &seen)))
            .collect();
        let lost = a.estimate(&fusion(&blank, b0, &|_: &BBox| 0.0));
        let mut was_lost = !lost.found;
        let again: Vec<Estimate> = (0..30)
            .map(|_| {
                let mut fu = fusion(&first, b0, &seen);
                fu.lost = was_lost;
                let e = a.estimate(&fu);
                was_lost = !e.found;
                e
            })
            .collect();
        (tracked, lost, again)
    };
    let (tracked, lost, again) = run(20.0);
    assert!(tracked.iter().all(|e| e.found) && !lost.found);
    assert!(again.iter().all(|e| e.found), "the target is found again");
    let c: Vec<f32> = again.iter().map(|e| e.confidence).collect();
    let full = tracked.last().unwrap().confidence;
    assert!(
        c[0] >= 0.5 && c[0] < 0.5 + 0.15 * (full - 0.5),
        "{c:?} (never lost {full})"
    );
    assert!(c.windows(2).all(|w| w[0] < w[1]), "{c:?}");
    let (_, _, off) = run(0.0);
    assert!(
        (off[0].confidence - full).abs() < 0.02,
        "{} vs {full}",
        off[0].confidence
    );
    for (a, b) in again.iter().zip(&off) {
        assert_eq!((a.bbox, a.found), (b.bbox, b.found));
    }
}
