//! The search estimator's grid: about `M` sample points laid out over a region with a
//! stride of whole pixels, the integral image of their LLNF outputs, and box sums and
//! inside-vs-ring contrasts read from it.

use crate::geometry::{BBox, Point};

/// The grid of the search estimator and its integral image (reused, never reallocated
/// once grown).
#[derive(Debug, Default)]
pub(super) struct Grid {
    pub(super) x0: f32,
    pub(super) y0: f32,
    pub(super) stride: f32,
    /// A cell's sample pixel is `⌊stride/2⌋` into it; its centre, `off = ⌊stride/2⌋ + ½`
    /// (for an even stride half a pixel past the cell's middle): where the scores put it.
    pub(super) off: f32,
    pub(super) gw: usize,
    pub(super) gh: usize,
    pub(super) integral: Vec<f64>,
    /// How many entries `integral` is padded by on every side (replicating its border, see
    /// `search_grid_body`); the integral of cell `(i, j)` is at `(j + pad, i + pad)`.
    pub(super) pad: usize,
    /// Scratch of the search.
    pub(super) box_widths: Vec<f64>,
    pub(super) ring_widths: Vec<f64>,
    pub(super) row_contrast: Vec<f32>,
}

impl Grid {
    pub(super) fn build(&mut self, region: &BBox, m: usize, points: &mut Vec<Point>) {
        let area = (region.w * region.h).max(1.0);
        let stride = (area / m as f32).sqrt().ceil().max(1.0);
        self.x0 = region.x.floor();
        self.y0 = region.y.floor();
        self.stride = stride;
        let x1 = (region.x + region.w).ceil();
        let y1 = (region.y + region.h).ceil();
        self.gw = (((x1 - self.x0) / stride).ceil() as usize).max(1);
        self.gh = (((y1 - self.y0) / stride).ceil() as usize).max(1);
        points.clear();
        let half = (stride * 0.5).floor();
        self.off = half + 0.5;
        for j in 0..self.gh {
            let y = (self.y0 + j as f32 * stride + half).min(y1 - 1.0).max(0.0) as u32;
            for i in 0..self.gw {
                let x = (self.x0 + i as f32 * stride + half).min(x1 - 1.0).max(0.0) as u32;
                points.push([x, y]);
            }
        }
    }

    /// The integral image of the outputs `ys` (one per cell), padded by `pad` entries on
    /// every side that repeat its border: the top rows and left columns are its zero first
    /// row and column, the right columns repeat each row's last entry, the bottom rows its
    /// last row — so a sum read at unclamped indices is the sum at the clamped ones.
    pub(super) fn integrate(&mut self, ys: &[f32], pad: usize) {
        let (w1, h1) = (self.gw + 1, self.gh + 1);
        let pw = w1 + 2 * pad;
        self.pad = pad;
        self.integral.clear();
        self.integral.resize(pw * (h1 + 2 * pad), 0.0);
        for j in 0..self.gh {
            let (up, at) = ((j + pad) * pw + pad, (j + 1 + pad) * pw + pad);
            let mut row = 0.0f64;
            for i in 0..self.gw {
                row += ys[j * self.gw + i] as f64;
                self.integral[at + i + 1] = self.integral[up + i + 1] + row;
            }
            let last = self.integral[at + w1 - 1];
            self.integral[at + w1..at + w1 + pad].fill(last);
        }
        let last_row = (h1 - 1 + pad) * pw;
        for j in h1 + pad..h1 + 2 * pad {
            self.integral.copy_within(last_row..last_row + pw, j * pw);
        }
    }

    /// Cells whose centre lies inside `b`: `[i0, i1) × [j0, j1)`.
    fn cells(&self, b: &BBox) -> (usize, usize, usize, usize) {
        let f = |v: f32, o: f32, n: usize| {
            ((ceil_inline((v - o - self.off) / self.stride).max(0.0)) as usize).min(n)
        };
        (
            f(b.x, self.x0, self.gw),
            f(b.x + b.w, self.x0, self.gw),
            f(b.y, self.y0, self.gh),
            f(b.y + b.h, self.y0, self.gh),
        )
    }

    /// Sum and count of the outputs of the cells inside `b`.
    fn sum(&self, b: &BBox) -> (f64, usize) {
        let (i0, i1, j0, j1) = self.cells(b);
        self.sum_cells(i0 as isize, i1 as isize, j0 as isize, j1 as isize)
    }

    /// `mean inside b − mean in the ring (ring·b minus b)`.
    pub(super) fn contrast(&self, b: &BBox, ring: f32) -> f32 {
        let (si, ni) = self.sum(b);
        let (so, no) = self.sum(&b.scaled(ring));
        contrast_of((si, ni as f64), (so, no as f64))
    }

    /// Sum and count over cells `[i0, i1) × [j0, j1)` (clamped to the grid).
    #[inline]
    fn sum_cells(&self, i0: isize, i1: isize, j0: isize, j1: isize) -> (f64, usize) {
        let cl = |v: isize, n: usize| v.clamp(0, n as isize) as usize;
        let (i0, i1, j0, j1) = (
            cl(i0, self.gw),
            cl(i1, self.gw),
            cl(j0, self.gh),
            cl(j1, self.gh),
        );
        if i1 <= i0 || j1 <= j0 {
            return (0.0, 0);
        }
        let (p, pw) = (self.pad, self.gw + 1 + 2 * self.pad);
        let at = |j: usize, i: usize| self.integral[(j + p) * pw + i + p];
        let s = at(j1, i1) - at(j0, i1) - at(j1, i0) + at(j0, i0);
        (s, (i1 - i0) * (j1 - j0))
    }
}

/// `v.ceil()` where a cell index is taken from it, without a call: the baseline x86-64
/// build has no rounding instruction, so `f32::ceil` calls libm's `ceilf`, eight times for
/// each box contrast of the fused window (0.85 % of `track`'s instructions). The same
/// bits for every `v` of magnitude below 2³¹; beyond, and for NaN, a value that the
/// callers' clamps (`max(0)`, `min(n)`) map to the same index.
#[inline(always)]
fn ceil_inline(v: f32) -> f32 {
    let t = v as i32 as f32;
    if t < v { t + 1.0 } else { t.copysign(v) }
}

/// `x.round()` (half away from zero) without a call, as [`ceil_inline`]; the same bits for
/// every `x`, the sign of a zero included.
#[inline(always)]
pub(super) fn round_inline(x: f32) -> f32 {
    // 2²³: from there on every f32 is an integer (NaN and ±∞ go this way too)
    if x.abs() >= 8_388_608.0 || x.is_nan() {
        return x.round();
    }
    let t = x as i32 as f32;
    // the fraction is exact: t and x share their integer part
    let d = x - t;
    if d >= 0.5 {
        t + 1.0
    } else if d <= -0.5 {
        t - 1.0
    } else {
        t.copysign(x)
    }
}

/// `mean inside − mean in the ring` from the (sum, cell count) of the box and of the box
/// with its ring; −1 for an empty box, a ring mean of 0 for an empty ring. Branch-free (it
/// vectorises in the box search's row loop; the counts are exact small integers).
#[inline(always)]
pub(super) fn contrast_of((si, ni): (f64, f64), (so, no): (f64, f64)) -> f32 {
    let nr = no - ni;
    let mean_in = si / if ni > 0.0 { ni } else { 1.0 };
    let mean_ring = if nr > 0.0 { (so - si) / nr } else { 0.0 };
    if ni > 0.0 {
        (mean_in - mean_ring) as f32
    } else {
        -1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inline roundings give `f32::ceil`'s and `f32::round`'s bits: halves, values just
    /// either side of them, negative values and zeros, the ends of the exact range, and
    /// beyond it.
    #[test]
    fn the_inline_roundings_are_the_librarys() {
        let mut xs = vec![
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.49999997,
            -0.49999997,
        ];
        xs.extend([
            1e-30,
            -1e-30,
            8_388_607.5,
            -8_388_607.5,
            8_388_608.0,
            3e9,
            -3e9,
            1e20,
        ]);
        xs.extend([f32::INFINITY, f32::NEG_INFINITY, f32::MIN_POSITIVE]);
        let mut v = 12_345u32;
        for _ in 0..20_000 {
            v = v.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            xs.push((v as f32 / u32::MAX as f32 - 0.5) * 4096.0);
            xs.push(f32::from_bits(v) % 1e6);
        }
        for &x in &xs {
            assert_eq!(
                round_inline(x).to_bits(),
                x.round().to_bits(),
                "round {x:e}"
            );
            if x.abs() < 2e9 {
                assert_eq!(ceil_inline(x).to_bits(), x.ceil().to_bits(), "ceil {x:e}");
            }
        }
        assert!(round_inline(f32::NAN).is_nan());
        // beyond 2³¹, ±∞ and NaN `ceil_inline` gives another value, but `cells` takes the
        // same index from it
        let index = |c: f32, n: usize| (c.max(0.0) as usize).min(n);
        let far = [3e9f32, -3e9, 1e20, -1e20, 2_147_483_648.0, 2_147_483_904.0];
        for x in far
            .into_iter()
            .chain([f32::INFINITY, f32::NEG_INFINITY, f32::NAN])
        {
            for n in [0usize, 7, 1000, 1 << 20] {
                assert_eq!(
                    index(ceil_inline(x), n),
                    index(x.ceil(), n),
                    "ceil {x:e}, {n}"
                );
            }
        }
    }

    /// A 10×10 grid of 1-pixel cells over (0, 0, 10, 10), outputs 1 inside the 4×4 square at
    /// (3, 3) and 0 elsewhere.
    fn square() -> Grid {
        let mut g = Grid::default();
        let mut pts = Vec::new();
        g.build(&BBox::new(0.0, 0.0, 10.0, 10.0), 100, &mut pts);
        assert_eq!((g.gw, g.gh, g.stride), (10, 10, 1.0));
        assert_eq!(pts.len(), 100);
        assert_eq!((pts[0], pts[13]), ([0, 0], [3, 1]));
        let ys: Vec<f32> = pts
            .iter()
            .map(|p| f32::from((3..7).contains(&p[0]) && (3..7).contains(&p[1])))
            .collect();
        g.integrate(&ys, 0);
        g
    }

    #[test]
    fn sums_and_contrasts_count_the_cells_whose_centre_is_inside() {
        let g = square();
        assert_eq!(g.sum(&BBox::new(3.0, 3.0, 4.0, 4.0)), (16.0, 16));
        // the cells of the box (2, 2, 6, 6): 6×6, of which the 4×4 square is inside
        assert_eq!(g.sum(&BBox::new(2.0, 2.0, 6.0, 6.0)), (16.0, 36));
        // inside the square: mean 1; its 1.5× ring (6×6 around it, minus it): mean 0
        assert_eq!(g.contrast(&BBox::new(3.0, 3.0, 4.0, 4.0), 1.5), 1.0);
        // a box on the background next to it: inside 0, the ring partly on the square
        assert!(g.contrast(&BBox::new(7.0, 3.0, 2.0, 4.0), 1.5) < 0.0);
        // outside the grid: an empty box
        assert_eq!(g.contrast(&BBox::new(20.0, 20.0, 2.0, 2.0), 1.5), -1.0);
    }

    #[test]
    fn the_padded_integral_reads_as_the_clamped_one() {
        let (mut plain, mut padded) = (square(), square());
        let ys: Vec<f32> = (0..100).map(|k| (k * 7 % 11) as f32).collect();
        plain.integrate(&ys, 0);
        padded.integrate(&ys, 3);
        for (i0, i1, j0, j1) in [
            (-3, 4, -2, 13),
            (0, 10, 0, 10),
            (5, 12, -3, 2),
            (4, 4, 0, 9),
        ] {
            assert_eq!(
                plain.sum_cells(i0, i1, j0, j1),
                padded.sum_cells(i0, i1, j0, j1),
                "{i0} {i1} {j0} {j1}"
            );
        }
        // an unclamped read of the padded integral is the clamped sum
        let (p, pw) = (padded.pad, padded.gw + 1 + 2 * padded.pad);
        let at = |j: isize, i: isize| {
            padded.integral[(j + p as isize) as usize * pw + (i + p as isize) as usize]
        };
        let s = at(12, 13) - at(-3, 13) - at(12, -3) + at(-3, -3);
        assert_eq!(s, plain.sum_cells(0, 10, 0, 10).0);
    }
}
