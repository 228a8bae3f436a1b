//! The search estimator: a dense grid of LLNF outputs over the search region, its integral
//! image, and the box search over grid positions × scales (see the module docs of
//! [`crate::tracker`]).

use super::Tracker;
use crate::config::TrackerConfig;
use crate::geometry::{BBox, Point};

/// The grid of the search estimator and its integral image (reused, never reallocated
/// once grown).
#[derive(Debug, Default)]
pub(super) struct Grid {
    x0: f32,
    y0: f32,
    stride: f32,
    /// A cell's sample pixel is `⌊stride/2⌋` into it; its centre, `off = ⌊stride/2⌋ + ½`
    /// (for an even stride half a pixel past the cell's middle): where the scores put it.
    off: f32,
    gw: usize,
    gh: usize,
    integral: Vec<f64>,
    /// How many entries `integral` is padded by on every side (replicating its border, see
    /// `search_grid_body`); the integral of cell `(i, j)` is at `(j + pad, i + pad)`.
    pad: usize,
    /// Scratch of the search.
    box_widths: Vec<f64>,
    ring_widths: Vec<f64>,
    row_contrast: Vec<f32>,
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
            (((v - o - self.off) / self.stride).ceil().max(0.0) as usize).min(n)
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

/// `mean inside − mean in the ring` from the (sum, cell count) of the box and of the box
/// with its ring; −1 for an empty box, a ring mean of 0 for an empty ring. Branch-free (it
/// vectorises in the box search's row loop; the counts are exact small integers).
#[inline(always)]
fn contrast_of((si, ni): (f64, f64), (so, no): (f64, f64)) -> f32 {
    let nr = no - ni;
    let mean_in = si / if ni > 0.0 { ni } else { 1.0 };
    let mean_ring = if nr > 0.0 { (so - si) / nr } else { 0.0 };
    if ni > 0.0 {
        (mean_in - mean_ring) as f32
    } else {
        -1.0
    }
}

impl Tracker {
    pub(super) fn estimate_search(&mut self, ys: &[f32], pred: &BBox) -> (BBox, f32, bool) {
        let n_local = self.recheck.n_local.min(ys.len());
        let cfg = &self.cfg;
        let lost = self.lost_frames > 0;
        let sigma = cfg.motion_sigma * (pred.w * pred.h).sqrt().max(1.0);
        let inv2s2 = if lost {
            0.0
        } else {
            cfg.motion_prior / (2.0 * sigma * sigma)
        };
        let local = Search {
            scale_pairs: &self.scale_pairs,
            cfg,
            last: self.bbox,
            pred: *pred,
            inv2s2,
            inside: false,
        };
        self.grid
            .integrate(&ys[..n_local], local.pad(self.grid.stride));
        let (_, mut b, mut contrast) = search_grid(&mut self.grid, &local);
        if self.recheck.checking && n_local < ys.len() {
            // re-check frame: the whole-frame grid, without the motion prior; a clearly
            // better candidate elsewhere means the track had drifted onto a look-alike
            let whole = Search {
                inv2s2: 0.0,
                inside: true,
                ..local
            };
            self.recheck
                .global
                .integrate(&ys[n_local..], whole.pad(self.recheck.global.stride));
            let (_, gb, gc) = search_grid(&mut self.recheck.global, &whole);
            if gc > cfg.recheck_margin * contrast.max(0.0)
                && gc >= cfg.recheck_accept * self.init_score
            {
                (b, contrast) = (gb, gc);
                self.recheck.jumped = true;
            }
        }
        // hysteresis: once lost, a higher contrast is needed to take a box again
        let ratio = if lost {
            cfg.reacquire_ratio.max(cfg.lost_ratio)
        } else {
            cfg.lost_ratio
        };
        let found = contrast > 0.0 && contrast >= ratio * self.init_score;
        let b = b.keep_center_inside(self.width, self.height);
        (b, contrast, found)
    }
}

/// What [`search_grid`] searches for.
#[derive(Clone, Copy)]
struct Search<'a> {
    /// (width, height) scale pairs of the last box.
    scale_pairs: &'a [(f32, f32)],
    cfg: &'a TrackerConfig,
    last: BBox,
    pred: BBox,
    /// Weight of the motion prior (0: none).
    inv2s2: f32,
    /// Only boxes whose ring lies wholly on the grid.
    inside: bool,
}

impl Search<'_> {
    /// A box's and its ring's extents in cells of `stride` pixels, per axis, from the centre
    /// cell (a box centred on a cell covers the cells whose centre lies inside it), for the
    /// scale pair `(sw, sh)`.
    #[inline(always)]
    #[allow(clippy::type_complexity)]
    fn extents(
        &self,
        stride: f32,
        (sw, sh): (f32, f32),
    ) -> (
        (isize, isize),
        (isize, isize),
        (isize, isize),
        (isize, isize),
    ) {
        let half = |len: f32| {
            let r = len / (2.0 * stride);
            (r.floor() as isize, r.ceil() as isize)
        };
        let (w, h) = (self.last.w * sw, self.last.h * sh);
        let ring = self.cfg.ring_scale;
        (half(w), half(h), half(w * ring), half(h * ring))
    }

    /// The integral padding the search reads at most (see `Grid::integrate`).
    fn pad(&self, stride: f32) -> usize {
        self.scale_pairs
            .iter()
            .map(|&p| {
                let (bx, by, rx, ry) = self.extents(stride, p);
                [bx.0, bx.1, by.0, by.1, rx.0, rx.1, ry.0, ry.1]
                    .into_iter()
                    .max()
                    .unwrap_or(0)
            })
            .max()
            .unwrap_or(0)
            .max(0) as usize
    }
}

/// The best box on a grid: every cell centre × every scale pair of the last box `last`,
/// scored by contrast × `scale^area_gamma` − the motion prior `inv2s2 · d²` (distance to the
/// prediction) − the log-scale prior. Returns (score, box, contrast). With `inside`, only
/// boxes whose ring lies wholly on the grid are scored (at the frame's border a clipped
/// ring would flatter a box).
fn search_grid(g: &mut Grid, s: &Search) -> (f32, BBox, f32) {
    #[cfg(target_arch = "x86_64")]
    if crate::simd::avx2() {
        // SAFETY: the CPU has AVX2 (checked at run time)
        return unsafe { search_grid_avx2(g, s) };
    }
    search_grid_body(g, s)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn search_grid_avx2(g: &mut Grid, s: &Search) -> (f32, BBox, f32) {
    search_grid_body(g, s)
}

/// [`search_grid`]'s code (compiled twice: the same IEEE operations, the same bits).
///
/// The contrasts of a row of cells are computed first, in a loop without branches that
/// vectorises: the integral image is padded by replicating its border, so a box's sums read
/// with unclamped indices are the clamped sums of `sum_cells`, bit for bit; the cell
/// counts come from per-column and per-row clamped extents. Then the scores are scanned in
/// order (the first of equal scores wins, as in a plain loop).
#[inline(always)]
fn search_grid_body(g: &mut Grid, s: &Search) -> (f32, BBox, f32) {
    let Search {
        scale_pairs,
        cfg,
        last,
        pred,
        inv2s2,
        inside,
    } = *s;
    let stride = g.stride;
    let pad = g.pad;
    debug_assert!(
        pad >= s.pad(stride),
        "the integral is padded for this search"
    );
    let (gw, gh) = (g.gw, g.gh);
    let pw = gw + 1 + 2 * pad;
    let cl = |v: isize, n: usize| v.clamp(0, n as isize) as usize;
    let mut best = (f32::NEG_INFINITY, last, -1.0f32);
    let mut contrast = std::mem::take(&mut g.row_contrast);
    let mut bw = std::mem::take(&mut g.box_widths);
    let mut rw = std::mem::take(&mut g.ring_widths);
    for &(sw, sh) in scale_pairs {
        let (w, h) = (last.w * sw, last.h * sh);
        let scale_term = (sw * sh).powf(cfg.area_gamma);
        let scale_pen = cfg.scale_prior * 0.5 * (sw.ln().powi(2) + sh.ln().powi(2));
        let (bx, by, rx, ry) = s.extents(stride, (sw, sh));
        let (ilo, ihi, jlo, jhi) = if inside {
            (
                rx.0.max(0) as usize,
                (gw as isize - rx.1).max(0) as usize,
                ry.0.max(0) as usize,
                (gh as isize - ry.1).max(0) as usize,
            )
        } else {
            (0, gw, 0, gh)
        };
        let n = ihi.saturating_sub(ilo);
        // each column's box and ring widths in cells, clamped to the grid (the clamps of
        // `sum_cells`), once per scale
        bw.clear();
        rw.clear();
        for i in (ilo..ihi).map(|i| i as isize) {
            bw.push((cl(i + bx.1, gw) - cl(i - bx.0, gw)) as f64);
            rw.push((cl(i + rx.1, gw) - cl(i - rx.0, gw)) as f64);
        }
        contrast.resize(n, 0.0);
        let p = pad as isize;
        let col = |i: usize, d: isize| (i as isize + p + d) as usize;
        let (bl, br, rl, rr) = (
            col(ilo, -bx.0),
            col(ilo, bx.1),
            col(ilo, -rx.0),
            col(ilo, rx.1),
        );
        for j in jlo..jhi {
            let jj = j as isize;
            let bh = (cl(jj + by.1, gh) - cl(jj - by.0, gh)) as f64;
            let rh = (cl(jj + ry.1, gh) - cl(jj - ry.0, gh)) as f64;
            let row = |d: isize| &g.integral[(jj + p + d) as usize * pw..][..pw];
            let (b0, b1, r0, r1) = (row(-by.0), row(by.1), row(-ry.0), row(ry.1));
            let (b0l, b0r, b1l, b1r) = (
                &b0[bl..][..n],
                &b0[br..][..n],
                &b1[bl..][..n],
                &b1[br..][..n],
            );
            let (r0l, r0r, r1l, r1r) = (
                &r0[rl..][..n],
                &r0[rr..][..n],
                &r1[rl..][..n],
                &r1[rr..][..n],
            );
            let (bwn, rwn, out) = (&bw[..n], &rw[..n], &mut contrast[..n]);
            for t in 0..n {
                // `contrast_of(sum_cells(box), sum_cells(ring))`: the same sums, in the
                // same order
                let si = b1r[t] - b0r[t] - b1l[t] + b0l[t];
                let so = r1r[t] - r0r[t] - r1l[t] + r0l[t];
                out[t] = contrast_of((si, bwn[t] * bh), (so, rwn[t] * rh));
            }
            let cy = g.y0 + j as f32 * stride + g.off;
            let dy2 = (cy - pred.cy()).powi(2);
            for (t, &c) in contrast.iter().enumerate() {
                let cx = g.x0 + (ilo + t) as f32 * stride + g.off;
                let d2 = (cx - pred.cx()).powi(2) + dy2;
                let score = c * scale_term - inv2s2 * d2 - scale_pen;
                if score > best.0 {
                    best = (score, BBox::from_center(cx, cy, w, h), c);
                }
            }
        }
    }
    g.row_contrast = contrast;
    g.box_widths = bw;
    g.ring_widths = rw;
    best
}
