//! The correlation filters' features: a grey patch resampled from the frame around a centre
//! (border pixels repeated outside the frame), and per cell of `CELL × CELL` pixels a
//! histogram of gradient orientations (9 unsigned bins, each gradient's magnitude split
//! between its two nearest bins, normalised by the gradient energy of the 3 × 3 cells around
//! it and clipped) plus the cell's mean grey level: [`CHANNELS`] maps of shape and texture,
//! the cue the LLNF's colour means do not have.

use crate::frame::Frame;

/// Pixels per cell side.
pub const CELL: usize = 4;
/// Orientation bins.
pub const BINS: usize = 9;
/// Feature maps per cell: the orientation bins and the grey level.
pub const CHANNELS: usize = BINS + 1;

/// Where a patch comes from: a `src_w × src_h` pixel rectangle of the frame centred at
/// `(cx, cy)`, resampled to `cells_w·CELL × cells_h·CELL` pixels.
#[derive(Debug, Clone, Copy)]
pub struct PatchGeom {
    pub cx: f32,
    pub cy: f32,
    pub src_w: f32,
    pub src_h: f32,
    pub cells_w: usize,
    pub cells_h: usize,
}

/// Reused buffers of the extraction.
#[derive(Debug, Default)]
pub struct HogScratch {
    grey: Vec<f32>,
    xs: Vec<(usize, usize, f32)>,
    hist: Vec<f32>,
    energy: Vec<f32>,
    /// One row's gradients: the two bins' shares and the lower bin.
    lo: Vec<f32>,
    hi: Vec<f32>,
    bin: Vec<u32>,
}

#[inline(always)]
fn grey_at(rgb: &[u8], i: usize) -> f32 {
    let p = &rgb[3 * i..3 * i + 3];
    (0.299 * p[0] as f32 + 0.587 * p[1] as f32 + 0.114 * p[2] as f32) * (1.0 / 255.0)
}

/// The grey patch of `g` into the scratch, row-major: bilinear where an output pixel spans
/// at most 1.5 source pixels; beyond, the mean of `t × t` nearest source pixels spread over
/// its footprint (`t` up to 3), against aliasing at a cost that does not grow with the
/// frame's resolution.
#[inline(always)]
pub fn sample_grey(frame: &Frame, g: &PatchGeom, s: &mut HogScratch) -> (usize, usize) {
    let (ow, oh) = (g.cells_w * CELL, g.cells_h * CELL);
    let (fw, fh) = (frame.width as usize, frame.height as usize);
    let (sx, sy) = (g.src_w / ow as f32, g.src_h / oh as f32);
    let (x0, y0) = (g.cx - 0.5 * g.src_w, g.cy - 0.5 * g.src_h);
    s.grey.clear();
    s.grey.resize(ow * oh, 0.0);
    let rgb = &frame.rgb;
    if sx <= 1.5 && sy <= 1.5 {
        let lerp_index = |v: f32, n: usize| {
            let v = v.clamp(0.0, (n - 1) as f32);
            // v ≥ 0: the cast is the floor (no libm call per pixel)
            let i = (v as usize).min(n.saturating_sub(2));
            (i, (i + 1).min(n - 1), v - i as f32)
        };
        s.xs.clear();
        for i in 0..ow {
            s.xs.push(lerp_index(x0 + (i as f32 + 0.5) * sx - 0.5, fw));
        }
        for j in 0..oh {
            let (r0, r1, fy) = lerp_index(y0 + (j as f32 + 0.5) * sy - 0.5, fh);
            let (a, b) = (&rgb[r0 * fw * 3..][..fw * 3], &rgb[r1 * fw * 3..][..fw * 3]);
            let out = &mut s.grey[j * ow..][..ow];
            for (o, &(c0, c1, fx)) in out.iter_mut().zip(&s.xs) {
                let top = grey_at(a, c0) * (1.0 - fx) + grey_at(a, c1) * fx;
                let bot = grey_at(b, c0) * (1.0 - fx) + grey_at(b, c1) * fx;
                *o = top * (1.0 - fy) + bot * fy;
            }
        }
        return (ow, oh);
    }
    let taps = |scale: f32| (scale.round() as usize).clamp(1, 3);
    let (tx, ty) = (taps(sx), taps(sy));
    // the source pixel of tap k of output pixel i: spread evenly over its footprint
    let at = |i: usize, k: usize, t: usize, o: f32, scale: f32, n: usize| {
        let v = o + (i as f32 + (k as f32 + 0.5) / t as f32) * scale;
        (v.max(0.0) as usize).min(n - 1)
    };
    s.xs.clear();
    for i in 0..ow {
        for k in 0..tx {
            s.xs.push((at(i, k, tx, x0, sx, fw), 0, 0.0));
        }
    }
    let norm = 1.0 / (tx * ty) as f32;
    for j in 0..oh {
        let out = &mut s.grey[j * ow..][..ow];
        for k in 0..ty {
            let r = at(j, k, ty, y0, sy, fh);
            let row = &rgb[r * fw * 3..][..fw * 3];
            for (o, taps) in out.iter_mut().zip(s.xs.chunks_exact(tx)) {
                let mut v = 0.0;
                for &(c, _, _) in taps {
                    v += grey_at(row, c);
                }
                *o += v * norm;
            }
        }
    }
    (ow, oh)
}

/// `atan2(y, x)` folded to `[0, π)` (unsigned orientation), within about 0.01 rad.
#[inline(always)]
fn orientation(gy: f32, gx: f32) -> f32 {
    let (ax, ay) = (gx.abs(), gy.abs());
    let (mn, mx) = (ax.min(ay), ax.max(ay));
    let a = mn / mx.max(1e-20);
    let s = a * a;
    // atan on [0, 1]
    let mut r = ((-0.046_496_474 * s + 0.159_314_22) * s - 0.327_622_77) * s * a + a;
    if ay > ax {
        r = std::f32::consts::FRAC_PI_2 - r;
    }
    if gx < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if gy < 0.0 {
        r = std::f32::consts::PI - r;
    }
    if r >= std::f32::consts::PI {
        r - std::f32::consts::PI
    } else {
        r
    }
}

/// The features of patch `g`: `CHANNELS` maps of `cells_w × cells_h`, channel-major, into
/// `out`.
pub fn features(frame: &Frame, g: &PatchGeom, s: &mut HogScratch, out: &mut Vec<f32>) {
    crate::simd::dispatch(|| features_body(frame, g, s, out))
}

/// [`features`]' code, compiled twice (no FMA: the same operations either way).
#[inline(always)]
fn features_body(frame: &Frame, g: &PatchGeom, s: &mut HogScratch, out: &mut Vec<f32>) {
    let (pw, ph) = sample_grey(frame, g, s);
    let (cw, ch) = (g.cells_w, g.cells_h);
    let nc = cw * ch;
    s.hist.clear();
    s.hist.resize(nc * BINS, 0.0);
    let grey = &s.grey;
    let bin_scale = BINS as f32 / std::f32::consts::PI;
    s.lo.resize(pw, 0.0);
    s.hi.resize(pw, 0.0);
    s.bin.resize(pw, 0);
    for y in 0..ph {
        let (ym, yp) = (y.saturating_sub(1), (y + 1).min(ph - 1));
        let row = &grey[y * pw..][..pw];
        let (up, dn) = (&grey[ym * pw..][..pw], &grey[yp * pw..][..pw]);
        // the row's gradients in a loop without stores to the histogram (it vectorises);
        // then the scatter into the cells
        let (lo, hi, bin) = (&mut s.lo[..pw], &mut s.hi[..pw], &mut s.bin[..pw]);
        for x in 0..pw {
            let gx = row[(x + 1).min(pw - 1)] - row[x.saturating_sub(1)];
            let gy = dn[x] - up[x];
            let m = (gx * gx + gy * gy).sqrt();
            let t = orientation(gy, gx) * bin_scale;
            let b0 = ((t as u32) as f32).min((BINS - 1) as f32);
            let f = t - b0;
            lo[x] = m * (1.0 - f);
            hi[x] = m * f;
            bin[x] = b0 as u32;
        }
        let cells = &mut s.hist[(y / CELL) * cw * BINS..][..cw * BINS];
        for x in 0..pw {
            let h = &mut cells[(x / CELL) * BINS..][..BINS];
            let b0 = bin[x] as usize;
            h[b0] += lo[x];
            h[if b0 + 1 == BINS { 0 } else { b0 + 1 }] += hi[x];
        }
    }
    s.energy.clear();
    s.energy.extend(
        s.hist
            .chunks_exact(BINS)
            .map(|h| h.iter().map(|v| v * v).sum::<f32>()),
    );
    out.clear();
    out.resize(CHANNELS * nc, 0.0);
    for cy in 0..ch {
        for cx in 0..cw {
            let mut e = 0.0;
            for yy in cy.saturating_sub(1)..(cy + 2).min(ch) {
                for xx in cx.saturating_sub(1)..(cx + 2).min(cw) {
                    e += s.energy[yy * cw + xx];
                }
            }
            let inv = 1.0 / (e / 9.0 + 1e-4).sqrt();
            let c = cy * cw + cx;
            for b in 0..BINS {
                out[b * nc + c] = (s.hist[c * BINS + b] * inv).min(0.4);
            }
            let mut mean = 0.0;
            for yy in 0..CELL {
                let r = &grey[(cy * CELL + yy) * pw + cx * CELL..][..CELL];
                mean += r.iter().sum::<f32>();
            }
            out[BINS * nc + c] = mean / (CELL * CELL) as f32 - 0.5;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_is_close_to_atan2_folded() {
        for k in 0..720 {
            let a = k as f32 * std::f32::consts::PI / 360.0;
            let (gx, gy) = (a.cos() * 3.0, a.sin() * 3.0);
            let want = gy.atan2(gx).rem_euclid(std::f32::consts::PI);
            let got = orientation(gy, gx);
            let d = (got - want).abs();
            let d = d.min(std::f32::consts::PI - d);
            assert!(d < 0.01, "angle {a}: {got} vs {want}");
        }
    }

    #[test]
    fn a_vertical_edge_fills_the_horizontal_gradient_bin() {
        // left half black, right half white: gradients along x, orientation 0
        let (w, h) = (32u32, 32u32);
        let mut rgb = vec![0u8; (w * h * 3) as usize];
        for y in 0..h {
            for x in w / 2..w {
                let i = ((y * w + x) * 3) as usize;
                rgb[i..i + 3].fill(255);
            }
        }
        let f = Frame::from_rgb(w, h, rgb).unwrap();
        let g = PatchGeom {
            cx: 16.0,
            cy: 16.0,
            src_w: 32.0,
            src_h: 32.0,
            cells_w: 8,
            cells_h: 8,
        };
        let mut s = HogScratch::default();
        let mut out = Vec::new();
        features(&f, &g, &mut s, &mut out);
        let nc = 64;
        // the cells on the edge (columns 3 and 4) have all their energy in bin 0
        let c = 4 * 8 + 4;
        assert!(out[c] > 0.1, "bin 0 {}", out[c]);
        for b in 1..BINS - 1 {
            assert!(out[b * nc + c] < 1e-3, "bin {b}: {}", out[b * nc + c]);
        }
        // grey channel: dark on the left, bright on the right
        assert!(out[BINS * nc + 4 * 8] < -0.4 && out[BINS * nc + 4 * 8 + 7] > 0.4);
    }
}
