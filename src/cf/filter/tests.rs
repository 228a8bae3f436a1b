use super::*;

/// A textured frame with a bright cross at `(cx, cy)`.
fn scene(cx: f32, cy: f32, size: f32) -> Frame {
    let (w, h) = (160u32, 120u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    for y in 0..h {
        for x in 0..w {
            let (dx, dy) = ((x as f32 - cx) / size, (y as f32 - cy) / size);
            // concentric rings inside a radius of 1.5 `size`, a fine texture outside
            let r = (dx * dx + dy * dy).sqrt();
            let v = if r < 1.5 {
                (128.0 + 100.0 * (r * 2.0 * std::f32::consts::PI).cos()) as u8
            } else {
                (((x * 7 + y * 13) % 17) * 4) as u8
            };
            let i = ((y * w + x) * 3) as usize;
            rgb[i..i + 3].fill(v);
        }
    }
    Frame::from_rgb(w, h, rgb).unwrap()
}

#[test]
fn the_translation_filter_finds_a_shifted_target() {
    let (cw, chh) = (24, 24);
    let mut t = Translation::new(cw, chh, 1.5, 1e-3);
    let g = |cx, cy| PatchGeom {
        cx,
        cy,
        src_w: 96.0,
        src_h: 96.0,
        cells_w: cw,
        cells_h: chh,
    };
    t.observe(
        &scene(80.0, 60.0, 16.0),
        &mut GreyPlane::default(),
        &g(80.0, 60.0),
    );
    t.train(1.0, 0.0, 0.0);
    // the target moved by (+8, −4) pixels = (+2, −1) cells
    t.observe(
        &scene(88.0, 56.0, 16.0),
        &mut GreyPlane::default(),
        &g(80.0, 60.0),
    );
    let r = t.detect().to_vec();
    let (mut bi, mut bv) = (0, f32::NEG_INFINITY);
    for (i, &v) in r.iter().enumerate() {
        if v > bv {
            (bi, bv) = (i, v);
        }
    }
    assert_eq!((signed(bi % cw, cw), signed(bi / cw, chh)), (2.0, -1.0));
}

/// The scale steps a filter of 15 scales from `samples` patches estimates, frame after
/// frame, for a target that grew by `1.05^grow` (trained on it before), and the first
/// estimate on the unchanged target.
fn grown_target_steps(samples: usize, grow: i32) -> (f32, f32) {
    let mut s = ScaleFilter::new(15, samples, 1.05, 6, 6, 1e-3);
    // a fresh grey plane each time: each observation is of its own frame
    let observe = |s: &mut ScaleFilter, f: &Frame, w: f32| {
        s.observe(f, &mut GreyPlane::default(), 80.0, 60.0, w, w)
    };
    let small = scene(80.0, 60.0, 16.0);
    observe(&mut s, &small, 40.0);
    s.train(1.0, 0.0);
    observe(&mut s, &small, 40.0);
    let still = s.detect();
    let big = scene(80.0, 60.0, 16.0 * 1.05f32.powi(grow));
    let mut steps = 0.0;
    for _ in 0..6 {
        observe(&mut s, &big, 40.0 * 1.05f32.powf(steps));
        steps += s.detect();
    }
    (still, steps)
}

#[test]
fn the_scale_filter_sees_a_grown_target() {
    // the target is 1.05^3 larger: frame after frame, the estimate moves there (the
    // window over the scales makes each step cautious) and stays
    let (still, steps) = grown_target_steps(0, 3);
    assert!(still.abs() < 0.5);
    assert!((steps - 3.0).abs() < 0.6, "scale steps {steps}");
}

#[test]
fn fewer_patches_interpolated_see_the_same_growth_in_the_same_steps() {
    // 9 (or 7) patches over the range of 15 scales, the response interpolated back to
    // 15: the estimate is in steps of 1.05, as with a patch per scale (which reaches
    // 2.7 of 3 steps and -0.8 of -2 here), on growth and on shrinkage; a step of the
    // samples' (1.05^(15/9)) taken for one of 1.05 would overshoot 3 steps by 2
    for samples in [7, 9] {
        for grow in [3, -2] {
            let (still, steps) = grown_target_steps(samples, grow);
            assert!(still.abs() < 0.5, "{samples} patches: {still} unchanged");
            let g = grow as f32;
            assert!(
                steps * g.signum() >= 0.5 * g.abs() && steps.abs() <= g.abs() + 0.6,
                "{samples} patches, grown 1.05^{grow}: {steps} steps"
            );
        }
    }
    // as many patches as scales is the filter without interpolation, bit for bit
    assert_eq!(grown_target_steps(15, 3), grown_target_steps(0, 3));
}

#[test]
fn a_pyramid_learnt_with_its_target_off_centre_is_detected_there() {
    // the target 1.05^2 larger than the pyramid's centre, learnt as such (`train`'s shift
    // in steps of 1.05): the same pyramid is then read 2 steps off, whether the patches are
    // one per scale or 9 interpolated (a shift taken in the samples' larger steps would
    // put the label ~2 × 15/9 steps off)
    let big = scene(80.0, 60.0, 16.0 * 1.05f32.powi(2));
    for samples in [0, 9] {
        let mut s = ScaleFilter::new(15, samples, 1.05, 6, 6, 1e-3);
        s.observe(&big, &mut GreyPlane::default(), 80.0, 60.0, 40.0, 40.0);
        s.train(1.0, 2.0);
        s.observe(&big, &mut GreyPlane::default(), 80.0, 60.0, 40.0, 40.0);
        let d = s.detect();
        assert!((d - 2.0).abs() < 0.3, "{samples} patches: {d} steps");
    }
}
