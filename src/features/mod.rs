//! Local colour features, paper §4.1, eq. 3 — the CPU twin of `shaders/features.wgsl`.
//!
//! For a pixel `(x, y)` the neighbourhood is the square
//! `D(x, y) = {(x+i, y+j) : −d ≤ i, j ≤ d}` (eq. 3), clamped at the frame border: pixels
//! outside the frame are left out, so the window shrinks there (the mean is over the pixels
//! that exist). The feature vector is the mean of `r, g, b, h, s, v` over `D`, every channel
//! in `[0, 1]`:
//!
//! `f(x, y) = (1/|D|) Σ_{(u,v) ∈ D} (r, g, b, h, s, v)(u, v)`
//!
//! Hue is circular (h ≈ 0 ≈ 1 is red), so a plain mean of hue is wrong around red.
//! [`HueMode::Plain`] is the paper's plain mean; [`HueMode::Circular`] averages the unit
//! vectors `(cos 2πh, sin 2πh)` and folds the mean angle back to a hue in `[0, 1)`
//! (0 when the vectors cancel).
//!
//! The HSV conversion picks its branch on the integer channel values, so the CPU and the
//! GPU always take the same branch; keep the arithmetic in the same order as the shader.

pub mod lattice;

use crate::frame::Frame;
use crate::geometry::Point;

/// Number of feature dimensions (r, g, b, h, s, v).
pub const FEAT_DIM: usize = 6;
/// One feature vector.
pub type Feature = [f32; FEAT_DIM];

/// How hue is averaged over the neighbourhood.
/// Index of hue in a [`Feature`].
pub const HUE: usize = 3;

/// A hue difference on the circle: `t` folded to `[−½, ½]` (the nearest integer taken off by
/// adding and subtracting 1.5·2²³, which rounds half to even for |t| < 2²², as WGSL's
/// `round`). With [`HueMode::Circular`] every distance in feature space (eq. 6's and eq. 8's)
/// takes hue's difference through it, so 0.02 and 0.98 are 0.04 apart, not 0.96.
#[inline(always)]
pub fn wrap_hue(t: f32) -> f32 {
    const ROUND: f32 = 12_582_912.0;
    t - ((t + ROUND) - ROUND)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum HueMode {
    /// The paper's plain arithmetic mean of hue.
    Plain,
    /// Mean of `(cos 2πh, sin 2πh)`, folded back to a hue.
    Circular,
}

impl std::fmt::Display for HueMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            HueMode::Plain => "plain",
            HueMode::Circular => "circular",
        })
    }
}

impl std::str::FromStr for HueMode {
    type Err = crate::Error;

    /// `plain` or `circular`; the error lists the choices.
    fn from_str(s: &str) -> crate::Result<HueMode> {
        match s {
            "plain" => Ok(HueMode::Plain),
            "circular" => Ok(HueMode::Circular),
            _ => Err(crate::Error::Config(format!(
                "unknown hue mode {s:?}; the hue modes are: plain, circular"
            ))),
        }
    }
}

/// Parameters of eq. 3.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FeatureParams {
    /// Half-width `d` of the square neighbourhood (window `(2d+1)²`), pixels, 0..=15.
    pub radius: u32,
    /// How hue is averaged.
    pub hue: HueMode,
}

impl Default for FeatureParams {
    fn default() -> Self {
        FeatureParams {
            radius: 2,
            hue: HueMode::Circular,
        }
    }
}

/// HSV of one 8-bit RGB pixel, each in `[0, 1]` (h in `[0, 1)`).
/// Twin of `rgb_to_hsv` in `shaders/features.wgsl`.
#[inline]
pub fn rgb_to_hsv(p: [u8; 3]) -> [f32; 3] {
    let (h, s, mx) = hue_sat_max(p[0] as f32, p[1] as f32, p[2] as f32);
    [h, s, mx / 255.0]
}

/// Hue, saturation and `max(r, g, b)` of a pixel whose channels are 8-bit values held in
/// f32 (exact, so the compares pick the shader's branch): the shader's divisions, in its
/// order, written without branches so that it vectorises in [`lattice`]'s row loop. The one
/// definition every CPU path uses.
#[inline(always)]
pub(crate) fn hue_sat_max(r: f32, g: f32, b: f32) -> (f32, f32, f32) {
    let mx = if r > g { r } else { g };
    let mx = if mx > b { mx } else { b };
    let mn = if r < g { r } else { g };
    let mn = if mn < b { mn } else { b };
    let delta = mx - mn;
    let s = delta / if mx > 0.0 { mx } else { 1.0 };
    let (num, off) = if mx == r {
        (g - b, 0.0)
    } else if mx == g {
        (b - r, 1.0 / 3.0)
    } else {
        (r - g, 2.0 / 3.0)
    };
    let h = num / (6.0 * if delta > 0.0 { delta } else { 1.0 }) + off;
    let h = if h < 0.0 { h + 1.0 } else { h };
    (if delta > 0.0 { h } else { 0.0 }, s, mx)
}

/// Fold a mean unit vector of hue angles back to a hue in `[0, 1)`.
#[inline]
pub fn circular_hue(c: f32, s: f32) -> f32 {
    if c * c + s * s < 1e-12 {
        return 0.0;
    }
    let mut h = s.atan2(c) / std::f32::consts::TAU;
    if h < 0.0 {
        h += 1.0;
    }
    if h >= 1.0 { 0.0 } else { h }
}

/// The feature vector at one point (eq. 3). Twin of `features_at` in `shaders/features.wgsl`.
pub fn feature_at(frame: &Frame, p: Point, params: &FeatureParams) -> Feature {
    let d = params.radius as i64;
    let (w, h) = (frame.width as i64, frame.height as i64);
    let x0 = (p[0] as i64 - d).max(0);
    let x1 = (p[0] as i64 + d).min(w - 1);
    let y0 = (p[1] as i64 - d).max(0);
    let y1 = (p[1] as i64 + d).min(h - 1);
    let mut acc = [0.0f32; 7]; // r g b hue(plain or cos) hue-sin s v
    for y in y0..=y1 {
        let row = &frame.rgb[(y * w) as usize * 3..((y + 1) * w) as usize * 3];
        for x in x0..=x1 {
            let px = [
                row[x as usize * 3],
                row[x as usize * 3 + 1],
                row[x as usize * 3 + 2],
            ];
            let hsv = rgb_to_hsv(px);
            acc[0] += px[0] as f32;
            acc[1] += px[1] as f32;
            acc[2] += px[2] as f32;
            match params.hue {
                HueMode::Plain => acc[3] += hsv[0],
                HueMode::Circular => {
                    let a = hsv[0] * std::f32::consts::TAU;
                    acc[3] += a.cos();
                    acc[4] += a.sin();
                }
            }
            acc[5] += hsv[1];
            acc[6] += hsv[2];
        }
    }
    let n = ((x1 - x0 + 1) * (y1 - y0 + 1)) as f32;
    let hue = match params.hue {
        HueMode::Plain => acc[3] / n,
        HueMode::Circular => circular_hue(acc[3] / n, acc[4] / n),
    };
    [
        acc[0] / (255.0 * n),
        acc[1] / (255.0 * n),
        acc[2] / (255.0 * n),
        hue,
        acc[5] / n,
        acc[6] / n,
    ]
}

/// eq. 3 at many points whose windows overlap (a dense grid), through summed-area tables
/// of the crop the windows touch: each pixel of the crop is converted to HSV once instead
/// of once per window that covers it. The same means as [`feature_at`] (integer channels
/// summed exactly, hue and saturation in f64, so they agree with it to f32 rounding); used by
/// the CPU evaluator when it is cheaper.
#[derive(Debug, Default, Clone)]
pub struct CropTables {
    x0: i64,
    y0: i64,
    w: usize,
    h: usize,
    /// `(w+1)·(h+1)` prefix sums of the integer channels r, g, b and `max(r, g, b)` (= 255·v),
    /// exact in u32 (at most 2²⁰ pixels × 255).
    isat: Vec<[u32; 4]>,
    /// The same for hue (or its cos), its sin, and s, in f64.
    fsat: Vec<[f64; 3]>,
}

/// The largest crop (pixels) the tables are built for; beyond it the direct path is used
/// (memory stays bounded at 1080p).
pub const CROP_TABLE_MAX_PIXELS: usize = 1 << 20;

impl CropTables {
    /// Whether the tables beat the direct window sums for these points.
    pub fn pays(
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
    ) -> Option<(i64, i64, i64, i64)> {
        if points.is_empty() {
            return None;
        }
        let d = params.radius as i64;
        let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for p in points {
            x0 = x0.min(p[0] as i64 - d);
            y0 = y0.min(p[1] as i64 - d);
            x1 = x1.max(p[0] as i64 + d);
            y1 = y1.max(p[1] as i64 + d);
        }
        let (x0, y0) = (x0.max(0), y0.max(0));
        let (x1, y1) = (
            x1.min(frame.width as i64 - 1),
            y1.min(frame.height as i64 - 1),
        );
        let area = ((x1 - x0 + 1) * (y1 - y0 + 1)) as usize;
        let window = ((2 * d + 1) * (2 * d + 1)) as usize;
        (area <= CROP_TABLE_MAX_PIXELS && 2 * area < points.len() * window)
            .then_some((x0, y0, x1, y1))
    }

    /// Build the tables over the crop `[x0, x1] × [y0, y1]` (inclusive, inside the frame).
    pub fn build(&mut self, frame: &Frame, crop: (i64, i64, i64, i64), params: &FeatureParams) {
        let (x0, y0, x1, y1) = crop;
        self.x0 = x0;
        self.y0 = y0;
        self.w = (x1 - x0 + 1) as usize;
        self.h = (y1 - y0 + 1) as usize;
        let w1 = self.w + 1;
        let len = w1 * (self.h + 1);
        // every entry but the zero first row and column is written below: no clearing
        if self.isat.len() < len {
            self.isat.resize(len, [0; 4]);
            self.fsat.resize(len, [0.0; 3]);
        }
        self.isat[..w1].fill([0; 4]);
        self.fsat[..w1].fill([0.0; 3]);
        let fw = frame.width as usize;
        for j in 0..self.h {
            let (mut irow, mut frow) = ([0u32; 4], [0.0f64; 3]);
            self.isat[(j + 1) * w1] = [0; 4];
            self.fsat[(j + 1) * w1] = [0.0; 3];
            let base = ((y0 as usize + j) * fw + x0 as usize) * 3;
            for i in 0..self.w {
                let k = base + 3 * i;
                let px = [frame.rgb[k], frame.rgb[k + 1], frame.rgb[k + 2]];
                let hsv = rgb_to_hsv(px);
                let (hc, hs) = match params.hue {
                    HueMode::Plain => (hsv[0], 0.0),
                    HueMode::Circular => {
                        let a = hsv[0] * std::f32::consts::TAU;
                        (a.cos(), a.sin())
                    }
                };
                let iv = [
                    px[0] as u32,
                    px[1] as u32,
                    px[2] as u32,
                    px[0].max(px[1]).max(px[2]) as u32,
                ];
                let fv = [hc as f64, hs as f64, hsv[1] as f64];
                let up = (j * w1 + i + 1, (j + 1) * w1 + i + 1);
                let above = self.isat[up.0];
                for c in 0..4 {
                    irow[c] += iv[c];
                }
                self.isat[up.1] = std::array::from_fn(|c| above[c] + irow[c]);
                let above = self.fsat[up.0];
                for c in 0..3 {
                    frow[c] += fv[c];
                }
                self.fsat[up.1] = std::array::from_fn(|c| above[c] + frow[c]);
            }
        }
    }

    /// eq. 3 at `p` from the tables; `p`'s window must lie in the crop.
    pub fn feature(&self, frame: &Frame, p: Point, params: &FeatureParams) -> Feature {
        let d = params.radius as i64;
        let x0 = (p[0] as i64 - d).max(0);
        let x1 = (p[0] as i64 + d).min(frame.width as i64 - 1);
        let y0 = (p[1] as i64 - d).max(0);
        let y1 = (p[1] as i64 + d).min(frame.height as i64 - 1);
        let w1 = self.w + 1;
        let (i0, i1) = ((x0 - self.x0) as usize, (x1 - self.x0 + 1) as usize);
        let (j0, j1) = ((y0 - self.y0) as usize, (y1 - self.y0 + 1) as usize);
        let (a, b, c, e) = (j1 * w1 + i1, j0 * w1 + i1, j1 * w1 + i0, j0 * w1 + i0);
        let n = ((x1 - x0 + 1) * (y1 - y0 + 1)) as f64;
        let (ia, ib, ic, ie) = (self.isat[a], self.isat[b], self.isat[c], self.isat[e]);
        // exact: the true window sum is ≥ 0 and < 2³², so wrapping arithmetic gives it
        let mi: [f64; 4] = std::array::from_fn(|k| {
            ia[k]
                .wrapping_sub(ib[k])
                .wrapping_sub(ic[k])
                .wrapping_add(ie[k]) as f64
                / n
        });
        let (fa, fb, fc, fe) = (self.fsat[a], self.fsat[b], self.fsat[c], self.fsat[e]);
        let mf: [f64; 3] = std::array::from_fn(|k| (fa[k] - fb[k] - fc[k] + fe[k]) / n);
        let hue = match params.hue {
            HueMode::Plain => mf[0] as f32,
            HueMode::Circular => circular_hue(mf[0] as f32, mf[1] as f32),
        };
        [
            (mi[0] / 255.0) as f32,
            (mi[1] / 255.0) as f32,
            (mi[2] / 255.0) as f32,
            hue,
            mf[2] as f32,
            (mi[3] / 255.0) as f32,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f32, b: f32) -> bool {
        (a - b).abs() < 1e-6
    }

    #[test]
    fn hsv_of_primaries_and_grey() {
        assert_eq!(rgb_to_hsv([255, 0, 0]), [0.0, 1.0, 1.0]);
        let g = rgb_to_hsv([0, 255, 0]);
        assert!(close(g[0], 1.0 / 3.0) && close(g[1], 1.0));
        let b = rgb_to_hsv([0, 0, 255]);
        assert!(close(b[0], 2.0 / 3.0));
        // magenta-ish red: r max, b > g → hue just below 1
        let m = rgb_to_hsv([255, 0, 51]);
        assert!(close(m[0], 1.0 - 51.0 / (6.0 * 255.0)));
        assert_eq!(rgb_to_hsv([128, 128, 128]), [0.0, 0.0, 128.0 / 255.0]);
        assert_eq!(rgb_to_hsv([0, 0, 0]), [0.0, 0.0, 0.0]);
    }

    /// A 3x3 frame by hand: window of the centre (d = 1) is the whole frame; at a corner
    /// the window is clamped to 2x2.
    #[test]
    fn eq3_neighbourhood_mean_and_border_clamp() {
        let mut rgb = vec![0u8; 27];
        for i in 0..9 {
            rgb[3 * i] = (i * 10) as u8; // r = 0,10,...,80
        }
        let f = Frame::from_rgb(3, 3, rgb).unwrap();
        let params = FeatureParams {
            radius: 1,
            hue: HueMode::Plain,
        };
        let c = feature_at(&f, [1, 1], &params);
        assert!(close(c[0], 40.0 / 255.0), "{c:?}");
        // top-left corner: pixels 0,1,3,4 → r = (0+10+30+40)/4 = 20
        let tl = feature_at(&f, [0, 0], &params);
        assert!(close(tl[0], 20.0 / 255.0), "{tl:?}");
        // pure reds: hue 0, s = 1 except the black pixel (s = 0): 3 of 4 have s = 1
        assert!(close(tl[4], 0.75), "{tl:?}");
        assert!(close(tl[5], 20.0 / 255.0));
    }

    /// The summed-area path gives the direct window means (to f32 rounding), borders too.
    #[test]
    fn crop_tables_equal_direct_means() {
        use rand::{Rng as _, SeedableRng};
        let mut rng = crate::Rng::seed_from_u64(3);
        let f = Frame::from_rgb(
            40,
            30,
            (0..40 * 30 * 3).map(|_| rng.random::<u8>()).collect(),
        )
        .unwrap();
        let pts: Vec<Point> = (0..30)
            .step_by(2)
            .flat_map(|y| (0..40).step_by(2).map(move |x| [x, y]))
            .collect();
        for hue in [HueMode::Plain, HueMode::Circular] {
            let p = FeatureParams { radius: 2, hue };
            let crop = CropTables::pays(&f, &pts, &p).expect("a dense grid pays");
            let mut t = CropTables::default();
            t.build(&f, crop, &p);
            for &q in &pts {
                let (a, b) = (feature_at(&f, q, &p), t.feature(&f, q, &p));
                for k in 0..FEAT_DIM {
                    let d = if k == 3 {
                        (a[k] - b[k]).abs().min(1.0 - (a[k] - b[k]).abs())
                    } else {
                        (a[k] - b[k]).abs()
                    };
                    assert!(d < 1e-5, "{q:?} {k}: {a:?} vs {b:?}");
                }
            }
        }
    }

    /// Around red the plain mean of hue is wrong: half h≈0.02, half h≈0.98 average to 0.5
    /// (cyan) in plain mode, to ≈0 (red) in circular mode.
    #[test]
    fn circular_hue_wraps_around_red() {
        let a = [255u8, 30, 0]; // h ≈ 0.0196
        let b = [255u8, 0, 30]; // h ≈ 0.9804
        let rgb: Vec<u8> = [a, b].iter().flatten().copied().collect();
        let f = Frame::from_rgb(2, 1, rgb).unwrap();
        let plain = feature_at(
            &f,
            [0, 0],
            &FeatureParams {
                radius: 1,
                hue: HueMode::Plain,
            },
        );
        let circ = feature_at(
            &f,
            [0, 0],
            &FeatureParams {
                radius: 1,
                hue: HueMode::Circular,
            },
        );
        assert!(close(plain[3], 0.5), "{plain:?}");
        assert!(circ[3] < 1e-4 || circ[3] > 1.0 - 1e-4, "{circ:?}");
    }
}
