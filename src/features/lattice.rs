//! eq. 3 at the points of a lattice `xs × ys` — the tracker's search grid — by separable
//! window sums: every pixel the windows touch is converted to HSV once, a whole row of them
//! at a time in a branch-free loop the compiler vectorises; each needed row's horizontal
//! window sums are kept in a ring of `2d + 1` rows, and a point's mean is the sum of its
//! rows' sums. The cost is that of the pixels the windows cover (at most the crop, at
//! most `25` per point for `d = 2`), whatever the frame's size.
//!
//! The same means as [`feature_at`](super::feature_at): integer channels (r, g, b and
//! `max(r, g, b) = 255·v`) are summed exactly; hue and saturation per pixel are the scalar
//! twin's (the same [`hue_sat_max`](super::hue_sat_max)), summed per row then over rows
//! (another order of the same f32 additions), so a feature agrees with the scalar one to
//! within a few f32 roundings.

use super::{Feature, FeatureParams, HueMode, circular_hue, hue_sat_max};
use crate::frame::Frame;
use crate::geometry::Point;

/// Channels summed per pixel: r, g, b, hue (or its cos), hue sin, s, max(r, g, b).
const CH: usize = 7;

/// If `points` starts with a lattice — rows of `cols` points with the same x positions
/// (non-decreasing along a row) and one y per row (non-decreasing from row to row) — its
/// `(cols, rows)`, the longest such prefix.
pub fn lattice_prefix(points: &[Point]) -> Option<(usize, usize)> {
    let first = points.first()?;
    let mut cols = 1;
    while cols < points.len()
        && points[cols][1] == first[1]
        && points[cols][0] >= points[cols - 1][0]
    {
        cols += 1;
    }
    let mut rows = 1;
    while (rows + 1) * cols <= points.len() {
        let row = &points[rows * cols..(rows + 1) * cols];
        let y = row[0][1];
        let fits = y >= points[(rows - 1) * cols][1]
            && row
                .iter()
                .zip(&points[..cols])
                .all(|(p, q)| p[1] == y && p[0] == q[0]);
        if !fits {
            break;
        }
        rows += 1;
    }
    Some((cols, rows))
}

/// One call of the lattice path: the `shape = (cols, rows)` lattice that starts `points` (as
/// [`lattice_prefix`] found it; its points inside the frame).
#[derive(Clone, Copy)]
pub struct Lattice<'a> {
    pub frame: &'a Frame,
    pub points: &'a [Point],
    pub shape: (usize, usize),
    pub params: &'a FeatureParams,
}

/// Reusable buffers of the lattice path (grown once, then reused: no allocation per frame).
#[derive(Debug, Default, Clone)]
pub struct LatticeSums {
    /// Per column: offset of its window's first pixel in a packed row, and its width.
    win: Vec<(usize, usize)>,
    /// Runs of frame columns a row converts: (first x, width, offset in the packed row).
    runs: Vec<(usize, usize, usize)>,
    /// Packed width: the pixels of a row the windows cover.
    packed: usize,
    /// One packed row's r, g, b.
    rgb: [Vec<u8>; 3],
    /// The ring of `2d + 1` converted packed rows: slot-major, then channel (see [`CH`]).
    ring: Vec<f32>,
    /// The frame row each slot holds (−1: none).
    ring_row: Vec<i64>,
    /// One point row's vertical window sums, channel-major over the packed row.
    vsum: Vec<f32>,
}

/// The channels summed: the hue-sin channel only for the circular hue.
fn channels(circular: bool) -> &'static [usize] {
    if circular {
        &[0, 1, 2, 3, 4, 5, 6]
    } else {
        &[0, 1, 2, 3, 5, 6]
    }
}

impl LatticeSums {
    /// Features at the points of `job`'s lattice, in their order, each passed to `emit`.
    /// Compiled for AVX2 too (the same operations in the same order: the same bits), used
    /// where the CPU has it.
    pub fn features(&mut self, job: &Lattice, emit: impl FnMut(Feature)) {
        let sums = self;
        crate::simd::dispatch!(fn(sums: &mut LatticeSums, job: &Lattice, emit: impl FnMut(Feature)) -> () {
            sums.features_body(job, emit)
        })
    }

    #[inline(always)]
    fn features_body(&mut self, job: &Lattice, mut emit: impl FnMut(Feature)) {
        let Lattice {
            frame,
            points,
            shape: (cols, rows),
            params,
        } = *job;
        debug_assert!(cols * rows <= points.len());
        debug_assert!(
            cols * rows == 0
                || (points[cols - 1][0] < frame.width
                    && points[(rows - 1) * cols][1] < frame.height)
        );
        if cols == 0 || rows == 0 {
            return;
        }
        let d = params.radius as i64;
        let (w, h) = (frame.width as i64, frame.height as i64);
        self.layout(&points[..cols], d, w);
        let np = self.packed;
        for v in &mut self.rgb {
            v.resize(np, 0);
        }
        let slots = (2 * d + 1) as usize;
        self.ring.resize(slots * CH * np, 0.0);
        self.ring_row.clear();
        self.ring_row.resize(slots, -1);
        self.vsum.resize(CH * np, 0.0);
        let circular = params.hue == HueMode::Circular;
        let chans = channels(circular);
        let mut last_row = -1i64;
        for j in 0..rows {
            let y = points[j * cols][1] as i64;
            let (y0, y1) = ((y - d).max(0), (y + d).min(h - 1));
            // rows are non-decreasing: each frame row is converted once, when first needed
            for r in (y0.max(last_row + 1))..=y1 {
                // the next row to convert, fetched from memory while this one converts
                // (the frame is usually cold in cache: rows of a large frame are far apart)
                let next = if r < y1 {
                    Some(r + 1)
                } else if j + 1 < rows {
                    let y = points[(j + 1) * cols][1] as i64;
                    Some((y - d).max(r + 1)).filter(|&n| n <= (y + d).min(h - 1))
                } else {
                    None
                };
                if let Some(n) = next {
                    self.prefetch_row(frame, n as usize);
                }
                let slot = r as usize % slots;
                self.convert_row(frame, r as usize, slot, circular);
                self.ring_row[slot] = r;
            }
            last_row = last_row.max(y1);
            self.vertical_sums(y0, y1, chans);
            self.emit_row((y1 - y0 + 1) as f32, circular, &mut emit);
        }
    }

    /// The vertical sums over frame rows `y0..=y1` (all in the ring), a packed row at a
    /// time, into `vsum`.
    #[inline(always)]
    fn vertical_sums(&mut self, y0: i64, y1: i64, chans: &[usize]) {
        let np = self.packed;
        let slots = self.ring_row.len();
        let first = (y0 as usize % slots) * CH * np;
        self.vsum
            .copy_from_slice(&self.ring[first..first + CH * np]);
        for r in y0 + 1..=y1 {
            let slot = r as usize % slots;
            debug_assert_eq!(self.ring_row[slot], r);
            let row = &self.ring[slot * CH * np..(slot + 1) * CH * np];
            for &c in chans {
                let (a, s) = (
                    &mut self.vsum[c * np..(c + 1) * np],
                    &row[c * np..(c + 1) * np],
                );
                for (a, s) in a.iter_mut().zip(s) {
                    *a += s;
                }
            }
        }
    }

    /// Each column's horizontal sum of `vsum` over its window (`n_rows` frame rows high):
    /// the features of one lattice row, in column order.
    #[inline(always)]
    fn emit_row(&self, n_rows: f32, circular: bool, emit: &mut impl FnMut(Feature)) {
        let np = self.packed;
        let vs = &self.vsum;
        for &(off, len) in &self.win {
            let v = |c: usize| -> f32 { vs[c * np + off..c * np + off + len].iter().sum() };
            let n = n_rows * len as f32;
            let hue = if circular {
                circular_hue(v(3) / n, v(4) / n)
            } else {
                v(3) / n
            };
            emit([
                v(0) / (255.0 * n),
                v(1) / (255.0 * n),
                v(2) / (255.0 * n),
                hue,
                v(5) / n,
                v(6) / (255.0 * n),
            ]);
        }
    }

    /// The columns' windows (`xs`: one lattice row), merged into runs of frame columns.
    fn layout(&mut self, xs: &[Point], d: i64, w: i64) {
        self.win.clear();
        self.runs.clear();
        let mut packed = 0usize;
        for p in xs {
            let x0 = (p[0] as i64 - d).max(0);
            let x1 = (p[0] as i64 + d).min(w - 1);
            match self.runs.last_mut() {
                Some(run) if x0 <= (run.0 + run.1) as i64 => {
                    // overlaps (or touches) the last run: extend it
                    let end = (x1 + 1) as usize;
                    if end > run.0 + run.1 {
                        packed += end - (run.0 + run.1);
                        run.1 = end - run.0;
                    }
                    self.win
                        .push((run.2 + (x0 as usize - run.0), (x1 - x0 + 1) as usize));
                }
                _ => {
                    let len = (x1 - x0 + 1) as usize;
                    self.runs.push((x0 as usize, len, packed));
                    self.win.push((packed, len));
                    packed += len;
                }
            }
        }
        self.packed = packed;
    }

    /// Ask for the cache lines of frame row `y`'s runs (a hint; no effect on the result).
    #[inline(always)]
    fn prefetch_row(&self, frame: &Frame, y: usize) {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
            let row = &frame.rgb[y * frame.width as usize * 3..];
            for &(x0, len, _) in &self.runs {
                let (a, b) = (x0 * 3, (x0 + len) * 3);
                let mut k = a & !63;
                while k < b {
                    // SAFETY: a prefetch is a hint that never faults; `k` lies in the row
                    unsafe { _mm_prefetch::<_MM_HINT_T0>(row.as_ptr().add(k) as *const i8) };
                    k += 64;
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = (frame, y);
    }

    /// Frame row `y`'s pixels of every run, converted, into ring slot `slot`.
    #[inline(always)]
    fn convert_row(&mut self, frame: &Frame, y: usize, slot: usize, circular: bool) {
        let fw = frame.width as usize;
        let np = self.packed;
        let row = &frame.rgb[y * fw * 3..(y + 1) * fw * 3];
        let [rr, gg, bb] = &mut self.rgb;
        let (r, g, b) = (&mut rr[..np], &mut gg[..np], &mut bb[..np]);
        // run by run: a run's pixels are contiguous in the frame row and in the packed row
        // (no index per pixel, no bounds check per pixel)
        for &(x0, len, off) in &self.runs {
            let px = row[3 * x0..3 * (x0 + len)].chunks_exact(3);
            let outs = r[off..off + len]
                .iter_mut()
                .zip(&mut g[off..off + len])
                .zip(&mut b[off..off + len]);
            for (((r, g), b), p) in outs.zip(px) {
                (*r, *g, *b) = (p[0], p[1], p[2]);
            }
        }
        let out = &mut self.ring[slot * CH * np..(slot + 1) * CH * np];
        hsv_row(&self.rgb, out, np);
        if circular {
            let (hc, rest) = out[3 * np..].split_at_mut(np);
            for (c, s) in hc.iter_mut().zip(&mut rest[..np]) {
                let a = *c * std::f32::consts::TAU;
                (*c, *s) = (a.cos(), a.sin());
            }
        }
    }
}

/// HSV of a packed row of `n` pixels, branch-free (vectorised), into `out` channel-major
/// (see [`CH`]): r, g, b unchanged, hue in `[0, 1)`, the hue-sin channel zeroed,
/// saturation, and `max(r, g, b)`.
#[inline(always)]
fn hsv_row(rgb: &[Vec<u8>; 3], out: &mut [f32], n: usize) {
    let (r, g, b) = (&rgb[0][..n], &rgb[1][..n], &rgb[2][..n]);
    let (pr, rest) = out.split_at_mut(n);
    let (pg, rest) = rest.split_at_mut(n);
    let (pb, rest) = rest.split_at_mut(n);
    let (ph, rest) = rest.split_at_mut(n);
    let (phs, rest) = rest.split_at_mut(n);
    let (ps, pv) = rest.split_at_mut(n);
    let pv = &mut pv[..n];
    for k in 0..n {
        let (r, g, b) = (r[k] as f32, g[k] as f32, b[k] as f32);
        let (hue, s, mx) = hue_sat_max(r, g, b);
        pr[k] = r;
        pg[k] = g;
        pb[k] = b;
        ph[k] = hue;
        phs[k] = 0.0;
        ps[k] = s;
        pv[k] = mx;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::feature_at;

    fn frame(w: u32, h: u32, seed: u32) -> Frame {
        let mut s = seed.wrapping_mul(2654435761).wrapping_add(1);
        let rgb = (0..w * h * 3)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                (s >> 24) as u8
            })
            .collect();
        Frame::from_rgb(w, h, rgb).unwrap()
    }

    fn grid(xs: &[u32], ys: &[u32]) -> Vec<Point> {
        ys.iter()
            .flat_map(|&y| xs.iter().map(move |&x| [x, y]))
            .collect()
    }

    #[test]
    fn finds_the_lattice_prefix() {
        let mut p = grid(&[1, 4, 7], &[2, 5, 5, 9]);
        assert_eq!(lattice_prefix(&p), Some((3, 4)));
        // a second grid appended: the prefix stops at the first
        p.extend(grid(&[0, 10], &[0, 3]));
        assert_eq!(lattice_prefix(&p), Some((3, 4)));
        assert_eq!(lattice_prefix(&p[12..]), Some((2, 2)));
        // a row whose x differ ends the lattice
        let mut q = grid(&[1, 4], &[2, 5, 8]);
        q[3][0] = 5;
        assert_eq!(lattice_prefix(&q), Some((2, 1)));
        assert_eq!(lattice_prefix(&[]), None);
    }

    /// Every stride (overlapping, touching and separate windows), the frame's borders,
    /// repeated clamped coordinates, both hue modes: the scalar feature.
    #[test]
    fn equals_the_scalar_feature() {
        let f = frame(61, 47, 7);
        let mut sums = LatticeSums::default();
        for (radius, hue) in [
            (2, HueMode::Plain),
            (2, HueMode::Circular),
            (1, HueMode::Plain),
            (0, HueMode::Plain),
            (4, HueMode::Circular),
        ] {
            let params = FeatureParams { radius, hue };
            for stride in [1u32, 2, 3, 5, 7, 13] {
                let xs: Vec<u32> = (0..61).step_by(stride as usize).chain([60, 60]).collect();
                let ys: Vec<u32> = (0..47).step_by(stride as usize).chain([46]).collect();
                let pts = grid(&xs, &ys);
                let lat = lattice_prefix(&pts).unwrap();
                assert_eq!(lat, (xs.len(), ys.len()));
                let mut got = Vec::new();
                let job = Lattice {
                    frame: &f,
                    points: &pts,
                    shape: lat,
                    params: &params,
                };
                sums.features(&job, |v| got.push(v));
                assert_eq!(got.len(), pts.len());
                // the baseline build gives the dispatched (AVX2 where there is) one's bits
                let mut base = Vec::new();
                sums.features_body(&job, |v| base.push(v));
                let bits = |v: &[Feature]| -> Vec<[u32; 6]> {
                    v.iter().map(|f| f.map(f32::to_bits)).collect()
                };
                assert_eq!(bits(&got), bits(&base));
                for (p, g) in pts.iter().zip(&got) {
                    let want = feature_at(&f, *p, &params);
                    for k in 0..6 {
                        let mut e = (g[k] - want[k]).abs();
                        if k == 3 {
                            e = e.min(1.0 - e); // hue on the circle
                        }
                        assert!(
                            e <= 2e-6,
                            "radius {radius} {hue:?} stride {stride} at {p:?}: {g:?} vs {want:?}"
                        );
                    }
                }
            }
        }
    }
}
