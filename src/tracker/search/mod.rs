//! The search estimator (default preset): a dense grid of about `M` points over the search
//! region (stride `s` pixels), its outputs summed in an integral image ([`Grid`]). Every grid
//! position × every scale `s_k` of the last size is a candidate box `B`, scored
//! `(mean_B y − mean_ring y) − λ_m d²/(2σ²) − λ_s (ln s_k)²` with the ring
//! `= ring_scale · B` minus `B`, `d` the distance to the predicted centre. Comparing means
//! (not sums) means the box cannot win by growing over background; the priors break ties
//! towards the prediction and the last size. The confidence is the contrast `mean_B − mean_ring` of the
//! winner; below `lost_ratio ×` the first frame's contrast the target is lost (the motion
//! prior is then off until it is found again, above `reacquire_ratio ×`).
//!
//! On top of the box search, with the correlation filters: the fused estimate
//! ([`FusedEstimator`]), whose peak is then the confidence.

use super::estimator::{Estimate, Observation, Start};
use super::fused::{FusedEstimator, Fusion};
use super::grid::{Grid, contrast_of};
use crate::config::{CfConfig, LossConfig, SearchConfig, TrackerConfig};
use crate::geometry::{BBox, Point};

/// The search estimator's state and the slices of the configuration it reads.
pub(super) struct Search {
    cfg: SearchConfig,
    loss: LossConfig,
    cf: CfConfig,
    /// (width, height) scale pairs of the box search (isotropic).
    scale_pairs: Vec<(f32, f32)>,
    grid: Grid,
    /// The first frame's contrast at its box.
    init_score: f32,
    /// The correlation filters of the fused estimate (`cf`), from `init`.
    fused: Option<FusedEstimator>,
}

impl Search {
    pub(super) fn new(cfg: &TrackerConfig) -> Search {
        Search {
            cfg: cfg.search,
            loss: cfg.loss,
            cf: cfg.cf,
            scale_pairs: cfg.search.scales().iter().map(|&a| (a, a)).collect(),
            grid: Grid::default(),
            init_score: 0.0,
            fused: None,
        }
    }

    /// The first frame's contrast at the box, and the filters learnt there.
    pub(super) fn init(&mut self, s: Start) -> crate::Result<f32> {
        self.grid.build(&s.region, self.cfg.frame_samples, s.points);
        s.eval.evaluate(s.frame, s.points, s.params, s.ys)?;
        self.grid.integrate(s.ys, 0);
        self.init_score = self.grid.contrast(&s.bbox, self.cfg.ring_scale);
        self.fused = None;
        if self.cf.enabled {
            let (grid, ring) = (&self.grid, self.cfg.ring_scale);
            let first = Fusion {
                frame: s.frame,
                pred: s.bbox,
                llnf_box: s.bbox,
                contrast: &|b: &BBox| grid.contrast(b, ring),
                init_score: self.init_score,
                lost: false,
                width: s.frame.width,
                height: s.frame.height,
            };
            self.fused = Some(FusedEstimator::new(self.cf, &first, &s.bbox));
        }
        Ok(self.init_score)
    }

    /// The grid over the region.
    pub(super) fn lay_out(&mut self, region: &BBox, points: &mut Vec<Point>) {
        self.grid.build(region, self.cfg.frame_samples, points);
    }

    /// The confidence reported for the box given to `init`: the fused estimate's
    /// ([`FusedEstimator::first_confidence`]), None without the filters.
    pub(super) fn first_confidence(&self) -> Option<f32> {
        self.fused
            .as_ref()
            .and_then(FusedEstimator::first_confidence)
    }

    /// The correlation filters' training the last estimate left (see
    /// [`FusedEstimator::train_pending`]).
    pub(super) fn train_pending(&mut self) {
        if let Some(app) = self.fused.as_mut() {
            app.train_pending();
        }
    }

    pub(super) fn estimate(&mut self, o: &Observation) -> Estimate {
        let (b, contrast, found) = self.search(o);
        match self.fused.as_mut() {
            None => Estimate {
                bbox: b,
                score: contrast,
                confidence: contrast,
                found,
                follows: false,
                shown: found,
            },
            Some(app) => {
                let (grid, ring) = (&self.grid, self.cfg.ring_scale);
                app.estimate(&Fusion {
                    frame: o.frame,
                    pred: o.pred,
                    llnf_box: b,
                    contrast: &|b: &BBox| grid.contrast(b, ring),
                    init_score: self.init_score,
                    lost: o.lost,
                    width: o.width,
                    height: o.height,
                })
            }
        }
    }

    /// The LLNF box search: (box, contrast, found).
    fn search(&mut self, o: &Observation) -> (BBox, f32, bool) {
        let (pred, lost) = (&o.pred, o.lost);
        let sigma = self.cfg.motion_sigma * (pred.w * pred.h).sqrt().max(1.0);
        let inv2s2 = if lost {
            0.0
        } else {
            self.cfg.motion_prior / (2.0 * sigma * sigma)
        };
        let local = Query {
            scale_pairs: &self.scale_pairs,
            cfg: &self.cfg,
            last: o.last,
            pred: *pred,
            inv2s2,
            within: if lost {
                Within::Box(self.cfg.lost_inside)
            } else {
                Within::All
            },
        };
        self.grid.integrate(o.ys, local.pad(self.grid.stride));
        let (_, b, contrast) = search_grid(&mut self.grid, &local);
        // hysteresis: once lost, a higher contrast is needed to take a box again
        let ratio = self.loss.ratio(lost);
        let found = contrast > 0.0 && contrast >= ratio * self.init_score;
        let b = b.keep_center_inside(o.width, o.height);
        (b, contrast, found)
    }
}

/// What [`search_grid`] searches for.
#[derive(Clone, Copy)]
struct Query<'a> {
    /// (width, height) scale pairs of the last box.
    scale_pairs: &'a [(f32, f32)],
    cfg: &'a SearchConfig,
    last: BBox,
    pred: BBox,
    /// Weight of the motion prior (0: none).
    inv2s2: f32,
    /// Which boxes are scored, by how much of them lies on the grid.
    within: Within,
}

/// Which boxes [`search_grid`] scores: at the grid's edge, a box and ring clipped to the
/// grid flatter the box.
#[derive(Clone, Copy)]
enum Within {
    All,
    /// Those with at least this share of their width and of their height on the grid
    /// (`lost_inside`, while lost; a share up to ½ asks nothing).
    Box(f32),
}

impl Query<'_> {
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

    /// The cells scored, `[ilo, ihi) × [jlo, jhi)` of a `gw × gh` grid for the scale pair
    /// `(sw, sh)`, as `within` says: all, or those whose box has at least a share `a` of its
    /// width and of its height on it (its centre at least `(a − ½)` of a side from the
    /// grid's edge).
    #[inline(always)]
    fn span(
        &self,
        stride: f32,
        (sw, sh): (f32, f32),
        (gw, gh): (usize, usize),
    ) -> (usize, usize, usize, usize) {
        let within = |(ex, ey): ((isize, isize), (isize, isize))| {
            (
                ex.0.max(0) as usize,
                (gw as isize - ex.1).max(0) as usize,
                ey.0.max(0) as usize,
                (gh as isize - ey.1).max(0) as usize,
            )
        };
        match self.within {
            Within::Box(a) if a > 0.5 => {
                let k = 2.0 * a - 1.0;
                let (ex, ey, _, _) = self.extents(stride, (sw * k, sh * k));
                within((ex, ey))
            }
            Within::All | Within::Box(_) => (0, gw, 0, gh),
        }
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
/// scored by contrast − the motion prior `inv2s2 · d²` (distance to the prediction) − the
/// log-scale prior. Returns (score, box, contrast). Only the boxes
/// [`Within`] lets through are scored (at the frame's border a clipped box and ring would
/// flatter a box).
fn search_grid(g: &mut Grid, s: &Query) -> (f32, BBox, f32) {
    crate::simd::dispatch!(fn(g: &mut Grid, s: &Query) -> (f32, BBox, f32) { search_grid_body(g, s) })
}

/// [`search_grid`]'s code (compiled twice: the same IEEE operations, the same bits).
///
/// The contrasts of a row of cells are computed first, in a loop without branches that
/// vectorises: the integral image is padded by replicating its border, so a box's sums read
/// with unclamped indices are the clamped sums of `sum_cells`, bit for bit; the cell
/// counts come from per-column and per-row clamped extents. Then the scores are scanned in
/// order (the first of equal scores wins, as in a plain loop).
#[inline(always)]
fn search_grid_body(g: &mut Grid, s: &Query) -> (f32, BBox, f32) {
    let Query {
        scale_pairs,
        cfg,
        last,
        pred,
        inv2s2,
        ..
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
        let scale_pen = cfg.scale_prior * 0.5 * (sw.ln().powi(2) + sh.ln().powi(2));
        let (bx, by, rx, ry) = s.extents(stride, (sw, sh));
        let (ilo, ihi, jlo, jhi) = s.span(stride, (sw, sh), (gw, gh));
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
            row_contrasts(
                (row(-by.0), row(by.1), row(-ry.0), row(ry.1)),
                (bl, br, rl, rr),
                (&bw[..n], &rw[..n]),
                (bh, rh),
                &mut contrast[..n],
            );
            let cy = g.y0 + j as f32 * stride + g.off;
            let dy2 = (cy - pred.cy()).powi(2);
            for (t, &c) in contrast.iter().enumerate() {
                let cx = g.x0 + (ilo + t) as f32 * stride + g.off;
                let d2 = (cx - pred.cx()).powi(2) + dy2;
                let score = c - inv2s2 * d2 - scale_pen;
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

/// The contrasts of one row's boxes into `out`, from the integral's rows at the boxes' top
/// and bottom and the rings' (`b0, b1, r0, r1`), read from the columns `bl, br` (box left
/// and right) and `rl, rr` (ring's) on, with the columns' box and ring widths `bw, rw` and
/// the row's heights `bh, rh` in cells: `contrast_of(sum_cells(box), sum_cells(ring))`, the
/// same sums in the same order, in a loop without branches that vectorises.
#[inline(always)]
fn row_contrasts(
    (b0, b1, r0, r1): (&[f64], &[f64], &[f64], &[f64]),
    (bl, br, rl, rr): (usize, usize, usize, usize),
    (bw, rw): (&[f64], &[f64]),
    (bh, rh): (f64, f64),
    out: &mut [f32],
) {
    let n = out.len();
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
    let (bwn, rwn) = (&bw[..n], &rw[..n]);
    for t in 0..n {
        let si = b1r[t] - b0r[t] - b1l[t] + b0l[t];
        let so = r1r[t] - r0r[t] - r1l[t] + r0l[t];
        out[t] = contrast_of((si, bwn[t] * bh), (so, rwn[t] * rh));
    }
}

#[cfg(test)]
mod tests;
