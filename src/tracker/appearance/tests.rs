//! Tests of the fused estimator.

use super::*;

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
    Fusion {
        frame,
        pred,
        llnf_box: pred,
        contrast,
        init_score: 1.0,
        lost: false,
        jumped: false,
        ratio: 0.4,
        width: 120,
        height: 120,
    }
}

/// The reported confidence is the weaker cue: with the LLNF seeing the target as on the
/// first frame it is the filter's (peak over reference); with the LLNF seeing none of
/// it, it is that, while found/lost and the box still follow the filter.
#[test]
fn the_confidence_is_the_weaker_of_the_two_cues() {
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let run = |contrast: &dyn Fn(&BBox) -> f32| {
        let mut a = Appearance::new(CfConfig::default(), &f, &target);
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
    // the LLNF term is read back from the fused peak: 1 within rounding
    assert!((as_first.confidence - as_first.score).abs() < 1e-5);
    assert!(none.score > 0.5, "the filter alone: {}", none.score);
    assert!(none.confidence.abs() < 1e-5, "{}", none.confidence);
}

#[test]
fn the_fused_peak_recentres_on_the_learnt_target_and_sets_the_level() {
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let mut a = Appearance::new(CfConfig::default(), &f, &target);
    assert_eq!(a.level(), 0.0);
    // predicted 5 px right and 3 px down of the target; no LLNF contrast anywhere
    let flat = |_: &BBox| 0.0;
    let Fused {
        bbox: b,
        score,
        found,
        jumped,
        ..
    } = a.estimate(&fusion(&f, BBox::new(55.0, 53.0, 20.0, 20.0), &flat));
    assert!(found && !jumped && score > 0.0);
    // at least half of the 5.8 px offset undone (the texture repeats every 6 rows, so
    // the vertical shift is the less certain)
    let off = |x: f32, y: f32| (x - 60.0).hypot(y - 60.0);
    assert!(off(b.cx(), b.cy()) < 0.5 * off(65.0, 63.0), "{b}");
    assert!((b.cx() - 60.0).abs() < 1.5, "{b}");
    assert!(
        (b.w - 20.0).abs() < 2.0,
        "the scale filter keeps the size: {b}"
    );
    // the first confident peak is the level
    assert_eq!(a.level(), score);
}

#[test]
fn a_jump_the_filter_does_not_confirm_is_dropped() {
    let f = frame();
    let target = BBox::new(50.0, 50.0, 20.0, 20.0);
    let mut a = Appearance::new(CfConfig::default(), &f, &target);
    let flat = |_: &BBox| 0.0;
    // the re-check's box on the empty background: the window at the prediction wins
    let mut fu = fusion(&f, target, &flat);
    fu.llnf_box = BBox::new(5.0, 5.0, 20.0, 20.0);
    fu.jumped = true;
    let Fused {
        bbox: b,
        found,
        jumped,
        ..
    } = a.estimate(&fu);
    assert!(found && !jumped);
    assert!((b.cx() - 60.0).abs() < 1.5, "{b}");
}
