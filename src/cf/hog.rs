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
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatchGeom {
    pub cx: f32,
    pub cy: f32,
    pub src_w: f32,
    pub src_h: f32,
    pub cells_w: usize,
    pub cells_h: usize,
}

/// The frame's grey levels over a rectangle, computed once per frame and read by every
/// patch taken from it: the translation window, the second window, the fifteen patches of
/// the scale pyramid overlap, and each grey level costs three byte loads and a weighted sum.
/// The values are those [`grey_at`] gives, so the patches are bit for bit the ones sampled
/// from the frame directly. [`reset`](Self::reset) it when the frame changes.
#[derive(Debug, Default)]
pub struct GreyPlane {
    valid: bool,
    x0: usize,
    y0: usize,
    w: usize,
    h: usize,
    data: Vec<f32>,
}

impl GreyPlane {
    /// Forget the frame: the next patch computes its rectangle afresh.
    pub fn reset(&mut self) {
        self.valid = false;
    }

    /// Make the plane cover the source pixels of patch `g` (with a margin of two pixels,
    /// clipped to the frame): nothing when it does already, else the union of what it
    /// covered and what `g` needs.
    #[inline(always)]
    pub fn cover(&mut self, frame: &Frame, g: &PatchGeom) {
        let (fw, fh) = (frame.width as usize, frame.height as usize);
        // a patch outside the frame reads its border's last two pixels (clamped indices)
        let lo = |v: f32, n: usize| ((v.floor() - 2.0).max(0.0) as usize).min(n.saturating_sub(2));
        let hi = |v: f32, n: usize| ((v.ceil() + 3.0).max(2.0) as usize).min(n);
        let (x0, y0) = (g.cx - 0.5 * g.src_w, g.cy - 0.5 * g.src_h);
        let (mut xa, mut ya) = (lo(x0, fw), lo(y0, fh));
        let (mut xb, mut yb) = (
            hi(x0 + g.src_w, fw).max(xa + 1),
            hi(y0 + g.src_h, fh).max(ya + 1),
        );
        if self.valid {
            if xa >= self.x0 && ya >= self.y0 && xb <= self.x0 + self.w && yb <= self.y0 + self.h {
                return;
            }
            xa = xa.min(self.x0);
            ya = ya.min(self.y0);
            xb = xb.max(self.x0 + self.w);
            yb = yb.max(self.y0 + self.h);
        }
        (self.x0, self.y0, self.w, self.h) = (xa, ya, xb - xa, yb - ya);
        self.valid = true;
        // every entry is written below: no clear first, so only a grown part is zero-filled
        self.data.resize(self.w * self.h, 0.0);
        for (y, out) in (ya..yb).zip(self.data.chunks_exact_mut(self.w)) {
            let row = &frame.rgb[(y * fw + xa) * 3..(y * fw + xb) * 3];
            for (o, p) in out.iter_mut().zip(row.chunks_exact(3)) {
                *o = grey_at(p, 0);
            }
        }
    }

    /// Row `y` of the frame from column `x0` on.
    #[inline(always)]
    fn row(&self, y: usize) -> &[f32] {
        &self.data[(y - self.y0) * self.w..][..self.w]
    }
}

/// Reused buffers of the extraction.
#[derive(Debug, Default)]
pub struct HogScratch {
    grey: Vec<f32>,
    xs: Vec<(usize, usize, f32)>,
    /// Beyond bilinear: per output column its source columns (`t` each), from the plane's x0.
    taps: Vec<u32>,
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
///
/// The grey levels come from `plane`, made to cover the patch first.
#[inline(always)]
pub fn sample_grey(
    frame: &Frame,
    plane: &mut GreyPlane,
    g: &PatchGeom,
    s: &mut HogScratch,
) -> (usize, usize) {
    let (ow, oh) = (g.cells_w * CELL, g.cells_h * CELL);
    let (fw, fh) = (frame.width as usize, frame.height as usize);
    let (sx, sy) = (g.src_w / ow as f32, g.src_h / oh as f32);
    let (x0, y0) = (g.cx - 0.5 * g.src_w, g.cy - 0.5 * g.src_h);
    s.grey.clear();
    s.grey.resize(ow * oh, 0.0);
    plane.cover(frame, g);
    let plane = &*plane;
    // columns are read from the plane's rows, which start at its x0
    let px = plane.x0;
    if sx <= 1.5 && sy <= 1.5 {
        let lerp_index = |v: f32, n: usize| {
            let v = v.clamp(0.0, (n - 1) as f32);
            // v ≥ 0: the cast is the floor (no libm call per pixel)
            let i = (v as usize).min(n.saturating_sub(2));
            (i, (i + 1).min(n - 1), v - i as f32)
        };
        s.xs.clear();
        for i in 0..ow {
            let (c0, c1, fx) = lerp_index(x0 + (i as f32 + 0.5) * sx - 0.5, fw);
            s.xs.push((c0 - px, c1 - px, fx));
        }
        for j in 0..oh {
            let (r0, r1, fy) = lerp_index(y0 + (j as f32 + 0.5) * sy - 0.5, fh);
            let (a, b) = (plane.row(r0), plane.row(r1));
            let out = &mut s.grey[j * ow..][..ow];
            for (o, &(c0, c1, fx)) in out.iter_mut().zip(&s.xs) {
                let top = a[c0] * (1.0 - fx) + a[c1] * fx;
                let bot = b[c0] * (1.0 - fx) + b[c1] * fx;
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
    s.taps.clear();
    for i in 0..ow {
        for k in 0..tx {
            s.taps.push((at(i, k, tx, x0, sx, fw) - px) as u32);
        }
    }
    let norm = 1.0 / (tx * ty) as f32;
    for j in 0..oh {
        let out = &mut s.grey[j * ow..][..ow];
        for k in 0..ty {
            let row = plane.row(at(j, k, ty, y0, sy, fh));
            match tx {
                1 => add_taps::<1>(out, row, &s.taps, norm),
                2 => add_taps::<2>(out, row, &s.taps, norm),
                _ => add_taps::<3>(out, row, &s.taps, norm),
            }
        }
    }
    (ow, oh)
}

/// One source row's share of a row of output pixels: per pixel the sum of its `T` taps
/// (columns of `row`), times `norm`, added on. `T` a constant: the taps' loop unrolled.
///
/// The taps are non-decreasing (a later output column's footprint lies further right), so
/// the last one bounds them all: checked once here, and the loads need no check each (the
/// loop stays scalar: no gathers; unrolled and branch-free it still took the window's HOG
/// from 140 to 94 µs).
#[inline(always)]
fn add_taps<const T: usize>(out: &mut [f32], row: &[f32], taps: &[u32], norm: f32) {
    let taps = &taps[..out.len() * T];
    debug_assert!(taps.windows(2).all(|w| w[0] <= w[1]));
    let Some(&last) = taps.last() else { return };
    assert!(
        (last as usize) < row.len(),
        "HOG taps outside the grey plane's row"
    );
    for (o, taps) in out.iter_mut().zip(taps.chunks_exact(T)) {
        let mut v = 0.0;
        for &c in taps {
            // SAFETY: c ≤ last < row.len() (non-decreasing taps, checked above)
            v += unsafe { *row.get_unchecked(c as usize) };
        }
        *o += v * norm;
    }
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
/// `out`; the grey levels read through `plane` (reset it when the frame changes).
pub fn features(
    frame: &Frame,
    plane: &mut GreyPlane,
    g: &PatchGeom,
    s: &mut HogScratch,
    out: &mut Vec<f32>,
) {
    crate::simd::dispatch!(fn(
        frame: &Frame,
        plane: &mut GreyPlane,
        g: &PatchGeom,
        s: &mut HogScratch,
        out: &mut Vec<f32>,
    ) -> () {
        features_body(frame, plane, g, s, out)
    })
}

/// One row's gradients (`rows`: the row above, the row, the row below; the border columns
/// repeat their neighbour): per pixel the magnitude's shares of its two nearest orientation
/// bins (`lo`, `hi`) and the lower bin. No stores to the histogram here: the interior, as
/// zipped slices without index clamps, vectorises.
#[inline(always)]
fn row_gradients([up, row, dn]: [&[f32]; 3], lo: &mut [f32], hi: &mut [f32], bin: &mut [u32]) {
    let pw = row.len();
    let bin_scale = BINS as f32 / std::f32::consts::PI;
    let pixel = |gx: f32, gy: f32| {
        let m = (gx * gx + gy * gy).sqrt();
        let t = orientation(gy, gx) * bin_scale;
        // t ∈ [0, 9]: through i32, the conversion vectorises (AVX2 has no f32 → u32)
        let b0 = (t as i32).min(BINS as i32 - 1);
        let f = t - b0 as f32;
        (m * (1.0 - f), m * f, b0 as u32)
    };
    for x in [0, pw - 1] {
        let gx = row[(x + 1).min(pw - 1)] - row[x.saturating_sub(1)];
        (lo[x], hi[x], bin[x]) = pixel(gx, dn[x] - up[x]);
    }
    if pw > 2 {
        let n = pw - 2;
        let outs = lo[1..pw - 1].iter_mut().zip(&mut hi[1..pw - 1]);
        let ins = row[2..]
            .iter()
            .zip(&row[..n])
            .zip(dn[1..].iter().zip(&up[1..]));
        for ((l, h), (b, ((&r, &q), (&d, &u)))) in outs.zip(bin[1..].iter_mut().zip(ins)) {
            (*l, *h, *b) = pixel(r - q, d - u);
        }
    }
}

/// [`features`]' code, compiled twice (no FMA: the same operations either way).
#[inline(always)]
fn features_body(
    frame: &Frame,
    plane: &mut GreyPlane,
    g: &PatchGeom,
    s: &mut HogScratch,
    out: &mut Vec<f32>,
) {
    let (pw, ph) = sample_grey(frame, plane, g, s);
    let (cw, ch) = (g.cells_w, g.cells_h);
    let nc = cw * ch;
    s.hist.clear();
    s.hist.resize(nc * BINS, 0.0);
    let grey = &s.grey;
    s.lo.resize(pw, 0.0);
    s.hi.resize(pw, 0.0);
    s.bin.resize(pw, 0);
    for y in 0..ph {
        let (ym, yp) = (y.saturating_sub(1), (y + 1).min(ph - 1));
        let row = &grey[y * pw..][..pw];
        let (up, dn) = (&grey[ym * pw..][..pw], &grey[yp * pw..][..pw]);
        // the row's gradients, then their scatter into the cells
        let (lo, hi, bin) = (&mut s.lo[..pw], &mut s.hi[..pw], &mut s.bin[..pw]);
        row_gradients([up, row, dn], lo, hi, bin);
        let cells = &mut s.hist[(y / CELL) * cw * BINS..][..cw * BINS];
        // a cell's CELL pixels of the row into its bins, in the row's order
        let px = lo.chunks_exact(CELL).zip(hi.chunks_exact(CELL));
        for ((h, (lo, hi)), bin) in cells
            .chunks_exact_mut(BINS)
            .zip(px)
            .zip(bin.chunks_exact(CELL))
        {
            for k in 0..CELL {
                let b0 = bin[k] as usize;
                h[b0] += lo[k];
                h[if b0 + 1 == BINS { 0 } else { b0 + 1 }] += hi[k];
            }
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

    /// A plane reused across patches of one frame (grown to their union, patches half or
    /// wholly outside the frame, bilinear and multi-tap sampling) gives the features a fresh
    /// plane gives, bit for bit.
    #[test]
    fn a_shared_grey_plane_gives_the_features_of_a_fresh_one() {
        let (w, h) = (97u32, 71u32);
        let mut v = 7u32;
        let rgb = (0..w * h * 3)
            .map(|_| {
                v = v.wrapping_mul(1_103_515_245).wrapping_add(12_345);
                (v >> 16) as u8
            })
            .collect();
        let f = Frame::from_rgb(w, h, rgb).unwrap();
        let patches = [
            (48.0, 35.0, 40.0, 30.0, 8, 6),
            (50.3, 33.7, 90.0, 80.0, 6, 8),
            (2.0, 70.0, 20.0, 16.0, 4, 4),
            (-40.0, -30.0, 10.0, 12.0, 2, 2),
            (140.0, 90.0, 9.0, 9.0, 3, 2),
            (96.5, 0.5, 33.0, 7.0, 5, 3),
        ];
        let mut shared = GreyPlane::default();
        let (mut s, mut a, mut b) = (HogScratch::default(), Vec::new(), Vec::new());
        for &(cx, cy, src_w, src_h, cells_w, cells_h) in &patches {
            let g = PatchGeom {
                cx,
                cy,
                src_w,
                src_h,
                cells_w,
                cells_h,
            };
            features(&f, &mut shared, &g, &mut s, &mut a);
            features(&f, &mut GreyPlane::default(), &g, &mut s, &mut b);
            let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&a), bits(&b), "patch at ({cx}, {cy})");
            // the baseline build gives what the dispatched (AVX2 where the CPU has it) one does
            features_body(&f, &mut GreyPlane::default(), &g, &mut s, &mut b);
            assert_eq!(bits(&a), bits(&b), "baseline build, patch at ({cx}, {cy})");
        }
        // the plane grew to the union of what the patches read: the whole frame here
        assert_eq!((shared.w, shared.h), (w as usize, h as usize));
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
        features(&f, &mut GreyPlane::default(), &g, &mut s, &mut out);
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
