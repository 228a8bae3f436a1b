//! The tracker: `init` learns the object model on the first frame, `update` runs
//! predict → evaluate → estimate box → update swarm on every following frame.
//!
//! **init** (paper §4–6): `N` labelled samples (eq. 4) → features (eq. 3, through the
//! [`Evaluator`]) → clustering (eq. 5–6, PSO / GA / k-means) → one LLNF rule per non-empty
//! cluster (eq. 7–9) → the predictor swarm (eq. 10) starts at the box.
//!
//! **update**: the swarm predicts the box; the search region is the predicted box scaled by
//! `search_scale` plus `search_margin` pixels, grown by `lost_growth` per lost frame until it
//! covers the frame. The evaluator computes the LLNF output at sample points in the region,
//! and the box estimator forms the box:
//!
//! - [`Estimator::Centroid`] (paper preset): `M` random points; the object points are those
//!   with `y > threshold`; the centre is their mean position and the size `√12 · std` per
//!   axis (the width of a uniform spread), kept within ½…2× the last size. Fewer than
//!   `min_object_samples` object points ⇒ not found. Simple, but it drifts onto
//!   similar-coloured background and its size feeds back on itself (DESIGN.md §1b).
//! - [`Estimator::Search`] (default): a dense grid of about `M` points over the region
//!   (stride `s` pixels), its outputs summed in an integral image. Every grid position ×
//!   every scale `s_k` of the last size is a candidate box `B`, scored
//!   `(mean_B y − mean_ring y) · (s_k²)^γ − λ_m d²/(2σ²) − λ_s (ln s_k)²` with the ring
//!   `= ring_scale · B` minus `B`, `d` the distance to the predicted centre. Comparing means
//!   (not sums) means the box cannot win by growing over background; the `s^2γ` factor
//!   stops it from shrinking onto the most confident part; the priors break ties towards
//!   the prediction and the last size. The confidence is the contrast `mean_B − mean_ring`
//!   of the winner; below `lost_ratio ×` the first frame's contrast the target is lost: the
//!   box is held, the swarm coasts, the motion prior is switched off and the region grows
//!   until the target is found again.
//!
//! The swarm's prediction sets the position of the search; its size is the last estimate's
//! (a velocity on the size amplifies noise).

use crate::Rng;
use crate::colour::{ColourMap, ColourNorm, ColourStats};
use crate::config::{Estimator, TrackerConfig};
use crate::error::{Error, Result};
use crate::evaluator::{Evaluator, cpu::CpuEvaluator};
use crate::features::{Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::{BBox, Point};
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::Llnf;
use crate::model::pso::Pso;
use crate::model::sampling::initial_samples;
use crate::model::{ClusterData, Clusterer, ClustererKind, assign};
use crate::predictor::PredictorSwarm;
use rand::{Rng as _, SeedableRng};

/// The result of one `update`: "not found" is a result, not an error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Track {
    /// The box (held at the last estimate while the target is lost).
    pub bbox: BBox,
    /// Whether the target was found in this frame.
    pub found: bool,
    /// Confidence: the inside-vs-ring contrast (search estimator) or the share of object
    /// samples (centroid estimator).
    pub score: f32,
}

/// What `init` learnt, for reports.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct InitInfo {
    /// Rules in the LLNF (non-empty clusters).
    pub rules: usize,
    /// Share of the initial samples inside the box.
    pub inside_share: f32,
    /// Contrast of the first frame at the given box (search estimator).
    pub init_score: f32,
    /// Milliseconds spent on features, clustering, the rest.
    pub features_ms: f64,
    pub cluster_ms: f64,
    pub total_ms: f64,
}

/// The grid of the search estimator and its integral image (reused, never reallocated
/// once grown).
#[derive(Debug, Default)]
struct Grid {
    x0: f32,
    y0: f32,
    stride: f32,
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
    fn build(&mut self, region: &BBox, m: usize, points: &mut Vec<Point>) {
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
    fn integrate(&mut self, ys: &[f32], pad: usize) {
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
            (((v - o) / self.stride - 0.5).ceil().max(0.0) as usize).min(n)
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
    fn contrast(&self, b: &BBox, ring: f32) -> f32 {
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

/// The tracker. See the module docs for what `init` and `update` do.
pub struct Tracker {
    cfg: TrackerConfig,
    rng: Rng,
    eval: Box<dyn Evaluator>,
    model: Llnf,
    swarm: Option<PredictorSwarm>,
    width: u32,
    height: u32,
    bbox: BBox,
    init_score: f32,
    lost_frames: u32,
    /// (width, height) scale pairs of the search: isotropic, or every pair with `anisotropic`.
    scale_pairs: Vec<(f32, f32)>,
    points: Vec<Point>,
    ys: Vec<f32>,
    grid: Grid,
    info: InitInfo,
    /// The predicted box between `prepare` and `finish`.
    pending: Option<BBox>,
    /// The samples the model is learnt from (refresh replaces a share of them).
    pool_feats: Vec<Feature>,
    pool_labels: Vec<f32>,
    centres: Vec<Feature>,
    since_refresh: usize,
    refresh_due: bool,
    anchor_len: usize,
    ring_pos: usize,
    /// The first frame's colour statistics (colour correction).
    colour_ref: ColourStats,
    /// The next frame's statistics, when the caller already has them.
    stats_hint: Option<ColourStats>,
    /// Frames on probation so far (re-check).
    weak_frames: usize,
    /// Re-acquired after a loss, and not yet confidently found.
    probation: bool,
    /// This frame's box came from the whole-frame re-check, away from the track.
    jumped: bool,
    /// This frame is a whole-frame re-check: `points` holds the local grid's points, then
    /// those of the whole-frame grid `global`.
    checking: bool,
    global: Grid,
    global_points: Vec<Point>,
    /// How many of `points` belong to the local grid.
    n_local: usize,
    /// The feature parameters of the current frame: the configuration's, with this frame's
    /// colour correction.
    fparams: FeatureParams,
}

impl Tracker {
    /// A tracker on the CPU evaluator. Validates the configuration.
    pub fn new(cfg: TrackerConfig) -> Result<Tracker> {
        Tracker::with_evaluator(cfg, Box::new(CpuEvaluator::default()))
    }

    /// A tracker whose hot path runs on `eval` (CPU or GPU).
    pub fn with_evaluator(cfg: TrackerConfig, eval: Box<dyn Evaluator>) -> Result<Tracker> {
        cfg.validate()?;
        let cfg_features = cfg.features;
        Ok(Tracker {
            rng: Rng::seed_from_u64(cfg.seed),
            scale_pairs: {
                let sc = cfg.scales();
                if cfg.anisotropic {
                    sc.iter()
                        .flat_map(|&a| sc.iter().map(move |&b| (a, b)))
                        .collect()
                } else {
                    sc.iter().map(|&a| (a, a)).collect()
                }
            },
            cfg,
            eval,
            model: Llnf::default(),
            swarm: None,
            width: 0,
            height: 0,
            bbox: BBox::new(0.0, 0.0, 0.0, 0.0),
            init_score: 0.0,
            lost_frames: 0,
            points: Vec::new(),
            ys: Vec::new(),
            grid: Grid::default(),
            info: InitInfo::default(),
            pending: None,
            pool_feats: Vec::new(),
            pool_labels: Vec::new(),
            centres: Vec::new(),
            since_refresh: 0,
            refresh_due: false,
            anchor_len: 0,
            ring_pos: 0,
            colour_ref: ColourStats::default(),
            stats_hint: None,
            weak_frames: 0,
            probation: false,
            jumped: false,
            checking: false,
            global: Grid::default(),
            global_points: Vec::new(),
            n_local: 0,
            fparams: cfg_features,
        })
    }

    /// The colour statistics of the frame the next `update`/`prepare` gets, computed by the
    /// caller ([`ColourStats::of`] on that frame, e.g. on the thread that decoded it): saves
    /// the tracker reading the frame for them. Used once.
    pub fn hint_colour_stats(&mut self, stats: ColourStats) {
        self.stats_hint = Some(stats);
    }

    /// The feature parameters for the current frame (the configuration's, with the
    /// frame's colour correction): what an external evaluator must use after `prepare`.
    pub fn feature_params(&self) -> &FeatureParams {
        &self.fparams
    }

    /// The configuration.
    pub fn config(&self) -> &TrackerConfig {
        &self.cfg
    }

    /// The sample points of the last `prepare` (or `update`).
    pub fn points(&self) -> &[Point] {
        &self.points
    }

    /// The learnt model (after `init`).
    pub fn model(&self) -> &Llnf {
        &self.model
    }

    /// What `init` learnt and how long it took.
    pub fn init_info(&self) -> &InitInfo {
        &self.info
    }

    /// `"cpu"` or `"gpu"`.
    pub fn backend_name(&self) -> &'static str {
        self.eval.backend_name()
    }

    /// GPU only: buffers, bind groups and pipelines created so far.
    pub fn resource_creations(&self) -> Option<usize> {
        self.eval.resource_creations()
    }

    /// The GPU adapter's name, if any.
    pub fn adapter(&self) -> Option<String> {
        self.eval.adapter()
    }

    /// Learn the object model from the first frame and the target's box. A box partly
    /// outside the frame is clipped; one of zero, negative or NaN size, or wholly outside,
    /// is an error.
    pub fn init(&mut self, frame: &Frame, bbox: BBox) -> Result<()> {
        let t0 = std::time::Instant::now();
        if !bbox.is_valid() {
            return Err(Error::InitBox {
                bbox: bbox.to_string(),
                reason: "width and height must be positive finite numbers".into(),
            });
        }
        let b = bbox.clip_to(frame.width, frame.height);
        if b.w < 1.0 || b.h < 1.0 {
            return Err(Error::InitBox {
                bbox: bbox.to_string(),
                reason: format!(
                    "the box lies outside the {}x{} frame (less than one pixel inside)",
                    frame.width, frame.height
                ),
            });
        }
        self.width = frame.width;
        self.height = frame.height;
        self.rng = Rng::seed_from_u64(self.cfg.seed);
        self.fparams = self.cfg.features;
        self.fparams.colour = ColourMap::IDENTITY;
        if self.cfg.colour_norm != ColourNorm::Off {
            self.colour_ref = ColourStats::of(frame);
        }
        let cfg = &self.cfg;
        let (pts, labels) = initial_samples(
            frame.width,
            frame.height,
            &b,
            cfg.init_samples,
            cfg.sampling,
            &mut self.rng,
        );
        let mut feats: Vec<Feature> = Vec::with_capacity(pts.len());
        self.eval.features(frame, &pts, &cfg.features, &mut feats)?;
        let t_feat = t0.elapsed().as_secs_f64() * 1e3;
        let data = ClusterData {
            feats: &feats,
            labels: &labels,
            r: cfg.clusters,
            weights: cfg.fitness,
        };
        let clusterer: &dyn Clusterer = match cfg.clusterer {
            ClustererKind::Pso => &cfg.pso as &Pso,
            ClustererKind::Ga => &cfg.ga as &Ga,
            ClustererKind::Kmeans => &cfg.kmeans as &KMeans,
        };
        let centres = clusterer.cluster(&data, &mut self.rng);
        let t_cluster = t0.elapsed().as_secs_f64() * 1e3 - t_feat;
        let asg = assign(&feats, &centres);
        self.model = Llnf::from_clusters(
            &feats,
            &labels,
            &centres,
            &asg,
            cfg.sigma,
            cfg.sigma_floor,
            cfg.consequents,
        );
        self.model.weight_dimensions(&self.cfg.feature_weights);
        self.eval.set_model(&self.model)?;
        self.centres = centres;
        if self.cfg.refresh_interval > 0 {
            self.anchor_len = feats.len();
            self.ring_pos = 0;
            self.pool_feats = feats;
            self.pool_labels = labels.clone();
        }
        self.since_refresh = 0;
        self.refresh_due = false;
        self.swarm = Some(PredictorSwarm::new(
            cfg.predictor,
            &b,
            frame.width,
            frame.height,
            &mut self.rng,
        ));
        self.bbox = b;
        self.lost_frames = 0;
        self.weak_frames = 0;
        self.probation = false;
        self.checking = false;
        self.init_score = 0.0;
        if self.cfg.estimator == Estimator::Search {
            let region = self.search_region(&b);
            self.grid
                .build(&region, self.cfg.frame_samples, &mut self.points);
            self.eval
                .evaluate(frame, &self.points, &self.fparams, &mut self.ys)?;
            self.grid.integrate(&self.ys, 0);
            self.init_score = self.grid.contrast(&b, self.cfg.ring_scale);
        }
        self.info = InitInfo {
            rules: self.model.rules.len(),
            inside_share: labels.iter().sum::<f32>() / labels.len() as f32,
            init_score: self.init_score,
            features_ms: t_feat,
            cluster_ms: t_cluster,
            total_ms: t0.elapsed().as_secs_f64() * 1e3,
        };
        Ok(())
    }

    /// The search region around a predicted box, grown while the target is lost.
    fn search_region(&self, pred: &BBox) -> BBox {
        let grow = self.cfg.lost_growth.powi(self.lost_frames.min(64) as i32);
        let s = self.cfg.search_scale * grow;
        let m = self.cfg.search_margin * grow;
        let r = BBox::from_center(
            pred.cx(),
            pred.cy(),
            pred.w * s + 2.0 * m,
            pred.h * s + 2.0 * m,
        );
        let c = r.clip_to(self.width, self.height);
        if c.w < 1.0 || c.h < 1.0 {
            BBox::new(0.0, 0.0, self.width as f32, self.height as f32)
        } else {
            c
        }
    }

    /// Track the target into the next frame: [`prepare`](Self::prepare), the evaluator,
    /// [`finish`](Self::finish).
    pub fn update(&mut self, frame: &Frame) -> Result<Track> {
        self.prepare(frame)?;
        let mut ys = std::mem::take(&mut self.ys);
        let r = self
            .eval
            .evaluate(frame, &self.points, &self.fparams, &mut ys);
        let t = r.and_then(|_| self.finish(&ys));
        self.ys = ys;
        let t = t?;
        self.refresh_if_due(frame)?;
        Ok(t)
    }

    /// The cautious model refresh (after `finish`, on the same frame): when the last frame
    /// was confidently found and `refresh_interval` frames have passed, `refresh_share × N`
    /// samples of this frame — half inside the inner 80 % of the box (label 1), half in the
    /// band between 1.3× and 3× the box (label 0), leaving out the uncertain edge — join the
    /// sample pool, and the clusters are refined by a few Lloyd iterations from the current
    /// centres before the LLNF is rebuilt. The first frame's `N` samples are an anchor that
    /// is never replaced; the refreshed samples form a ring of the last two refreshes. So
    /// the model follows slow appearance change (illumination) without forgetting the
    /// target, and a wrong refresh is forgotten two refreshes later. A refreshed model is kept
    /// only if it separates the box from its ring on this frame at least as well as the old
    /// one (else everything is restored).
    pub fn refresh_if_due(&mut self, frame: &Frame) -> Result<bool> {
        if !self.refresh_due || self.pool_feats.is_empty() {
            return Ok(false);
        }
        self.refresh_due = false;
        self.since_refresh = 0;
        let n_new = ((self.anchor_len as f32) * self.cfg.refresh_share).round() as usize;
        if n_new < 2 {
            return Ok(false);
        }
        let saved = (
            self.model.clone(),
            self.centres.clone(),
            self.pool_feats.clone(),
            self.pool_labels.clone(),
            self.ring_pos,
        );
        let b = self.bbox;
        let inner = b.scaled(0.8).clip_to(self.width, self.height);
        let outer = b.scaled(3.0).clip_to(self.width, self.height);
        let near = b.scaled(1.3);
        let mut pts = Vec::with_capacity(n_new);
        let mut labels = Vec::with_capacity(n_new);
        let pick = |r: &BBox, rng: &mut Rng| -> Point {
            let x0 = r.x.floor().max(0.0) as u32;
            let y0 = r.y.floor().max(0.0) as u32;
            let x1 = ((r.x + r.w).ceil() as u32).max(x0 + 1);
            let y1 = ((r.y + r.h).ceil() as u32).max(y0 + 1);
            [rng.random_range(x0..x1), rng.random_range(y0..y1)]
        };
        if inner.w < 1.0 || inner.h < 1.0 {
            return Ok(false);
        }
        for _ in 0..n_new / 2 {
            pts.push(pick(&inner, &mut self.rng));
            labels.push(1.0);
        }
        let mut tries = 0;
        while pts.len() < n_new && tries < 50 * n_new {
            tries += 1;
            let p = pick(&outer, &mut self.rng);
            if !crate::model::sampling::inside(&near, p) {
                pts.push(p);
                labels.push(0.0);
            }
        }
        let mut feats = Vec::with_capacity(pts.len());
        self.eval.features(frame, &pts, &self.fparams, &mut feats)?;
        // the first frame's samples are the anchor and stay; the recent part is a ring
        let cap = self.anchor_len + n_new * 2;
        for (f, l) in feats.into_iter().zip(labels) {
            if self.pool_feats.len() < cap {
                self.pool_feats.push(f);
                self.pool_labels.push(l);
            } else {
                let k = self.anchor_len + self.ring_pos % (cap - self.anchor_len);
                self.pool_feats[k] = f;
                self.pool_labels[k] = l;
                self.ring_pos += 1;
            }
        }
        crate::model::kmeans::lloyd(&self.pool_feats, &mut self.centres, 5);
        let asg = assign(&self.pool_feats, &self.centres);
        let cfg = &self.cfg;
        self.model = Llnf::from_clusters(
            &self.pool_feats,
            &self.pool_labels,
            &self.centres,
            &asg,
            cfg.sigma,
            cfg.sigma_floor,
            cfg.consequents,
        );
        self.model.weight_dimensions(&self.cfg.feature_weights);
        // validate on this frame: keep the new model only if it separates the box from its
        // ring at least as well as the old one did
        let region = self.search_region(&b);
        let new_model = std::mem::replace(&mut self.model, saved.0.clone());
        let c_old = self.contrast_with(frame, &region, &b, &saved.0)?;
        let c_new = self.contrast_with(frame, &region, &b, &new_model)?;
        if c_new >= c_old {
            self.model = new_model;
            Ok(true)
        } else {
            (
                self.model,
                self.centres,
                self.pool_feats,
                self.pool_labels,
                self.ring_pos,
            ) = saved;
            self.eval.set_model(&self.model)?;
            Ok(false)
        }
    }

    /// The contrast of box `b` on `frame` under `model` (which stays set in the evaluator).
    fn contrast_with(
        &mut self,
        frame: &Frame,
        region: &BBox,
        b: &BBox,
        model: &Llnf,
    ) -> Result<f32> {
        self.eval.set_model(model)?;
        self.grid
            .build(region, self.cfg.frame_samples, &mut self.points);
        let mut ys = std::mem::take(&mut self.ys);
        let r = self
            .eval
            .evaluate(frame, &self.points, &self.fparams, &mut ys);
        self.grid.integrate(&ys, 0);
        self.ys = ys;
        r?;
        Ok(self.grid.contrast(b, self.cfg.ring_scale))
    }

    /// First half of `update`: predict the box, lay out the sample points of this frame in
    /// the search region, and return them. Evaluate them (features + LLNF with
    /// [`model`](Self::model)), e.g. many trackers in one GPU batch, then call
    /// [`finish`](Self::finish) with the outputs.
    pub fn prepare(&mut self, frame: &Frame) -> Result<&[Point]> {
        let hint = self.stats_hint.take();
        let Some(swarm) = self.swarm.as_mut() else {
            return Err(Error::NotInitialised);
        };
        if frame.width != self.width || frame.height != self.height {
            return Err(Error::Config(format!(
                "frame is {}x{}, but the tracker was initialised on {}x{}",
                frame.width, frame.height, self.width, self.height
            )));
        }
        if self.cfg.colour_norm != ColourNorm::Off {
            let now = hint.unwrap_or_else(|| ColourStats::of(frame));
            self.fparams.colour = ColourMap::between(
                &now,
                &self.colour_ref,
                self.cfg.colour_norm,
                (self.cfg.colour_band_mean, self.cfg.colour_band_gain),
            );
        }
        let predicted = swarm.predict();
        // position from the swarm, size from the last estimate
        let pred = BBox::from_center(predicted.cx(), predicted.cy(), self.bbox.w, self.bbox.h);
        self.checking = self.weak_frames > 0
            && self.cfg.recheck_interval > 0
            && self.weak_frames % self.cfg.recheck_interval == 0
            && self.cfg.estimator == Estimator::Search;
        let region = self.search_region(&pred);
        match self.cfg.estimator {
            Estimator::Centroid => {
                let m = self.cfg.frame_samples;
                self.points.clear();
                let (x0, y0) = (region.x.floor() as u32, region.y.floor() as u32);
                let x1 = ((region.x + region.w).ceil() as u32).clamp(x0 + 1, self.width);
                let y1 = ((region.y + region.h).ceil() as u32).clamp(y0 + 1, self.height);
                for _ in 0..m {
                    self.points
                        .push([self.rng.random_range(x0..x1), self.rng.random_range(y0..y1)]);
                }
            }
            Estimator::Search => {
                self.grid
                    .build(&region, self.cfg.frame_samples, &mut self.points);
                if self.checking {
                    let whole = BBox::new(0.0, 0.0, self.width as f32, self.height as f32);
                    self.global
                        .build(&whole, self.cfg.frame_samples, &mut self.global_points);
                }
            }
        }
        self.n_local = self.points.len();
        if self.checking {
            self.points.extend_from_slice(&self.global_points);
        }
        self.pending = Some(pred);
        Ok(&self.points)
    }

    /// Second half of `update`: the LLNF outputs at the points `prepare` returned → box,
    /// confidence, found/lost; the swarm learns the observation.
    pub fn finish(&mut self, ys: &[f32]) -> Result<Track> {
        let Some(pred) = self.pending.take() else {
            return Err(Error::Config(
                "finish() without a prepare() before it".into(),
            ));
        };
        if ys.len() != self.points.len() {
            return Err(Error::Config(format!(
                "finish(): {} outputs for {} points",
                ys.len(),
                self.points.len()
            )));
        }
        let (estimate, score, found) = match self.cfg.estimator {
            Estimator::Centroid => self.estimate_centroid(ys),
            Estimator::Search => self.estimate_search(ys, &pred),
        };
        let swarm = self.swarm.as_mut().expect("prepare checked it");
        // A box taken again after a loss may be a look-alike: the track is on probation
        // until its confidence is no longer weak, and every `recheck_interval` frames of
        // probation the whole frame is searched for a clearly better candidate. A track
        // followed since the first frame is trusted (re-checking it measured harmful on
        // Crossing, whose look-alikes elsewhere outscore the true target).
        if found && self.lost_frames > 0 {
            self.probation = true;
        }
        if !found || score >= self.cfg.recheck_ratio * self.init_score {
            self.probation = false;
        }
        if self.probation {
            self.weak_frames += 1;
        } else {
            self.weak_frames = 0;
        }
        let restart =
            self.jumped || (found && self.lost_frames > 0 && self.cfg.restart_on_reacquire);
        self.jumped = false;
        if found {
            self.bbox = estimate;
            self.lost_frames = 0;
            if restart {
                // the velocity into a re-detected box is not the target's motion
                swarm.jump_to(&estimate);
            } else {
                swarm.observe(Some(&estimate), &mut self.rng);
            }
            self.since_refresh += 1;
            self.refresh_due = self.cfg.refresh_interval > 0
                && self.since_refresh >= self.cfg.refresh_interval
                && self.cfg.estimator == Estimator::Search
                && score >= self.cfg.refresh_min_ratio * self.init_score;
        } else {
            // not found: the best guess is the prediction (the swarm coasts or holds)
            self.lost_frames += 1;
            self.bbox = pred.keep_center_inside(self.width, self.height);
            swarm.observe(None, &mut self.rng);
        }
        Ok(Track {
            bbox: self.bbox,
            found,
            score,
        })
    }

    fn estimate_centroid(&self, ys: &[f32]) -> (BBox, f32, bool) {
        let m = self.points.len().max(1);
        let (mut n, mut sx, mut sy, mut sxx, mut syy) = (0usize, 0f64, 0f64, 0f64, 0f64);
        for (p, &y) in self.points.iter().zip(ys) {
            if y > self.cfg.threshold {
                let (px, py) = (p[0] as f64 + 0.5, p[1] as f64 + 0.5);
                n += 1;
                sx += px;
                sy += py;
                sxx += px * px;
                syy += py * py;
            }
        }
        let score = n as f32 / m as f32;
        if n < self.cfg.min_object_samples {
            return (self.bbox, score, false);
        }
        let nf = n as f64;
        let (mx, my) = (sx / nf, sy / nf);
        let sdx = (sxx / nf - mx * mx).max(0.0).sqrt() as f32;
        let sdy = (syy / nf - my * my).max(0.0).sqrt() as f32;
        let w = (12f32.sqrt() * sdx)
            .clamp(0.5 * self.bbox.w, 2.0 * self.bbox.w)
            .max(1.0);
        let h = (12f32.sqrt() * sdy)
            .clamp(0.5 * self.bbox.h, 2.0 * self.bbox.h)
            .max(1.0);
        (BBox::from_center(mx as f32, my as f32, w, h), score, true)
    }

    fn estimate_search(&mut self, ys: &[f32], pred: &BBox) -> (BBox, f32, bool) {
        let n_local = self.n_local.min(ys.len());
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
        if self.checking && n_local < ys.len() {
            // re-check frame: the whole-frame grid, without the motion prior; a clearly
            // better candidate elsewhere means the track had drifted onto a look-alike
            let whole = Search {
                inv2s2: 0.0,
                inside: true,
                ..local
            };
            self.global
                .integrate(&ys[n_local..], whole.pad(self.global.stride));
            let (_, gb, gc) = search_grid(&mut self.global, &whole);
            if gc > cfg.recheck_margin * contrast.max(0.0)
                && gc >= cfg.recheck_accept * self.init_score
            {
                (b, contrast) = (gb, gc);
                self.jumped = true;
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
            let cy = g.y0 + (j as f32 + 0.5) * stride;
            let dy2 = (cy - pred.cy()).powi(2);
            for (t, &c) in contrast.iter().enumerate() {
                let cx = g.x0 + ((ilo + t) as f32 + 0.5) * stride;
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
