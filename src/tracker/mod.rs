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
//!   similar-coloured background and its size feeds back on itself (docs/method.md §7).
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
use crate::features::{Feature, FeatureParams, HueMode};
use crate::frame::Frame;
use crate::geometry::{BBox, Point};
use crate::model::ga::Ga;
use crate::model::kmeans::KMeans;
use crate::model::llnf::Llnf;
use crate::model::pso::Pso;
use crate::model::sampling::initial_samples;
use crate::model::{ClusterData, Clusterer, ClustererKind, assign};
use crate::predictor::PredictorSwarm;
use appearance::Appearance;
pub use appearance::CfConfig;
use rand::{Rng as _, SeedableRng};
use recheck::Recheck;
use refresh::RefreshState;
use search::Grid;

mod appearance;
mod centroid;
mod recheck;
mod refresh;
mod search;

/// The result of one `update`: "not found" is a result, not an error.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// (width, height) scale pairs of the LLNF search (isotropic).
    scale_pairs: Vec<(f32, f32)>,
    points: Vec<Point>,
    ys: Vec<f32>,
    grid: Grid,
    info: InitInfo,
    /// The predicted box between `prepare` and `finish`.
    pending: Option<BBox>,
    /// The model refresh's sample pool and schedule.
    refresh: RefreshState,
    /// The first frame's colour statistics (colour correction).
    colour_ref: ColourStats,
    /// The next frame's statistics, when the caller already has them.
    stats_hint: Option<ColourStats>,
    /// The re-check's probation and its whole-frame grid.
    recheck: Recheck,
    /// The feature parameters of the current frame: the configuration's, with this frame's
    /// colour correction.
    fparams: FeatureParams,
    /// The correlation filters of the fused estimator (`cfg.cf.enabled`).
    appearance: Option<Appearance>,
    /// Seconds spent in the evaluator by `update` so far.
    eval_secs: f64,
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
            scale_pairs: cfg.scales().iter().map(|&a| (a, a)).collect(),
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
            refresh: RefreshState::default(),
            colour_ref: ColourStats::default(),
            stats_hint: None,
            recheck: Recheck::default(),
            fparams: cfg_features,
            appearance: None,
            eval_secs: 0.0,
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

    /// Seconds `update` has spent in the evaluator (features + LLNF outputs) so far.
    pub fn evaluate_secs(&self) -> f64 {
        self.eval_secs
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

    /// The level the confidence is compared with: the fused peak's running level with the
    /// correlation filters (until the first update, the first frame's LLNF contrast is all
    /// there is), else the first frame's LLNF contrast.
    fn confidence_level(&self) -> f32 {
        match &self.appearance {
            Some(a) if a.level > 0.0 => a.level,
            _ => self.init_score,
        }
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
            circular_hue: cfg.features.hue == HueMode::Circular,
        };
        let clusterer: &dyn Clusterer = match cfg.clusterer {
            ClustererKind::Pso => &cfg.pso as &Pso,
            ClustererKind::Ga => &cfg.ga as &Ga,
            ClustererKind::Kmeans => &cfg.kmeans as &KMeans,
        };
        let centres = clusterer.cluster(&data, &mut self.rng);
        let t_cluster = t0.elapsed().as_secs_f64() * 1e3 - t_feat;
        let circ = cfg.features.hue == HueMode::Circular;
        let asg = assign(&feats, &centres, circ);
        self.model = Llnf::from_clusters(
            &feats,
            &labels,
            &centres,
            &asg,
            cfg.sigma,
            cfg.sigma_floor,
            circ,
        );
        self.model.weight_dimensions(&self.cfg.feature_weights);
        self.eval.set_model(&self.model)?;
        self.refresh.centres = centres;
        if self.cfg.refresh_interval > 0 {
            self.refresh.anchor_len = feats.len();
            self.refresh.ring_pos = 0;
            self.refresh.pool_feats = feats;
            self.refresh.pool_labels = labels.clone();
        }
        self.refresh.since = 0;
        self.refresh.due = false;
        self.swarm = Some(PredictorSwarm::new(
            cfg.predictor,
            &b,
            frame.width,
            frame.height,
            &mut self.rng,
        ));
        self.bbox = b;
        self.lost_frames = 0;
        self.recheck.weak_frames = 0;
        self.recheck.probation = false;
        self.recheck.checking = false;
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
        self.appearance = (self.cfg.cf.enabled && self.cfg.estimator == Estimator::Search)
            .then(|| Appearance::new(self.cfg.cf, frame, &b));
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
        let t0 = std::time::Instant::now();
        let r = self
            .eval
            .evaluate(frame, &self.points, &self.fparams, &mut ys);
        self.eval_secs += t0.elapsed().as_secs_f64();
        let t = r.and_then(|_| self.finish(frame, &ys));
        self.ys = ys;
        t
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
            return Err(Error::Input(format!(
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
        // position from the swarm; the size too as eq. 10 has it (paper preset), or the last
        // estimate's (default: a velocity on the size amplifies noise)
        let pred = if self.cfg.predict_size {
            predicted
        } else {
            BBox::from_center(predicted.cx(), predicted.cy(), self.bbox.w, self.bbox.h)
        };
        self.recheck.checking = self.recheck.weak_frames > 0
            && self.cfg.recheck_interval > 0
            && self.recheck.weak_frames % self.cfg.recheck_interval == 0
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
                if self.recheck.checking {
                    let whole = BBox::new(0.0, 0.0, self.width as f32, self.height as f32);
                    self.recheck.global.build(
                        &whole,
                        self.cfg.frame_samples,
                        &mut self.recheck.global_points,
                    );
                }
            }
        }
        self.recheck.n_local = self.points.len();
        if self.recheck.checking {
            self.points.extend_from_slice(&self.recheck.global_points);
        }
        self.pending = Some(pred);
        Ok(&self.points)
    }

    /// Second half of `update`, on the frame `prepare` had: the LLNF outputs at the points
    /// `prepare` returned → box, confidence, found/lost; the swarm learns the observation,
    /// and the model is refreshed when due.
    pub fn finish(&mut self, frame: &Frame, ys: &[f32]) -> Result<Track> {
        let t = self.estimate(frame, ys)?;
        self.refresh_if_due(frame)?;
        Ok(t)
    }

    fn estimate(&mut self, frame: &Frame, ys: &[f32]) -> Result<Track> {
        let Some(pred) = self.pending.take() else {
            return Err(Error::Api("finish() without a prepare() before it".into()));
        };
        if ys.len() != self.points.len() {
            return Err(Error::Api(format!(
                "finish(): {} outputs for {} points",
                ys.len(),
                self.points.len()
            )));
        }
        let (estimate, score, found) = match self.cfg.estimator {
            Estimator::Centroid => self.estimate_centroid(ys),
            Estimator::Search => {
                let (b, contrast, found) = self.estimate_search(ys, &pred);
                if self.appearance.is_some() {
                    self.estimate_fused(frame, &pred, &b)
                } else {
                    (b, contrast, found)
                }
            }
        };
        let level = self.confidence_level();
        let swarm = self.swarm.as_mut().expect("prepare checked it");
        // A box taken again after a loss may be a look-alike: the track is on probation
        // until its confidence is no longer weak, and every `recheck_interval` frames of
        // probation the whole frame is searched for a clearly better candidate. A track
        // followed since the first frame is trusted (re-checking it measured harmful on
        // Crossing, whose look-alikes elsewhere outscore the true target).
        if found && self.lost_frames > 0 {
            self.recheck.probation = true;
        }
        if !found || score >= self.cfg.recheck_ratio * level {
            self.recheck.probation = false;
        }
        if self.recheck.probation {
            self.recheck.weak_frames += 1;
        } else {
            self.recheck.weak_frames = 0;
        }
        let restart =
            self.recheck.jumped || (found && self.lost_frames > 0 && self.cfg.restart_on_reacquire);
        self.recheck.jumped = false;
        if found {
            self.bbox = estimate;
            self.lost_frames = 0;
            if restart {
                // the velocity into a re-detected box is not the target's motion
                swarm.jump_to(&estimate);
            } else {
                swarm.observe(Some(&estimate), &mut self.rng);
            }
            self.refresh.since += 1;
            self.refresh.due = self.cfg.refresh_interval > 0
                && self.refresh.since >= self.cfg.refresh_interval
                && self.cfg.estimator == Estimator::Search
                && score >= self.cfg.refresh_min_ratio * level;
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
}
