//! Discriminative correlation filters on the [`hog`](super::hog) features: a translation
//! filter over a padded window around the target (multi-channel MOSSE/DSST form: numerator
//! `conj(G)·F_l` and denominator `Σ_l |F_l|²` as running averages, response
//! `IFFT(Σ_l conj(A_l)·Z_l / (B + λ))`), and a one-dimensional scale filter over a pyramid
//! of target-sized patches (DSST, Danelljan et al., BMVC 2014).

use super::fft::Fft2;
use super::hog::{self, CHANNELS, GreyPlane, HogScratch, PatchGeom};
use crate::frame::Frame;
use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// A Hann window of `n` points (all ones for `n < 3`).
fn hann(n: usize) -> Vec<f32> {
    if n < 3 {
        return vec![1.0; n];
    }
    (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f32::consts::PI * i as f32 / (n - 1) as f32).cos())
        .collect()
}

/// Signed circular offset of index `i` in `0..n`: `i` up to `n/2`, else `i − n` (the
/// offset of a cell of a circular correlation response from its origin).
#[inline]
pub fn signed(i: usize, n: usize) -> f32 {
    if i <= n / 2 {
        i as f32
    } else {
        i as f32 - n as f32
    }
}

/// The vertex of the parabola through `(−1, a)`, `(0, b)`, `(1, c)`, within ±½.
#[inline]
pub fn parabola_offset(a: f32, b: f32, c: f32) -> f32 {
    let d = a - 2.0 * b + c;
    if d < 0.0 {
        (0.5 * (a - c) / d).clamp(-0.5, 0.5)
    } else {
        0.0
    }
}

/// The translation filter over a `cells_w × cells_h` window.
pub struct Translation {
    fft: Fft2,
    pub cells_w: usize,
    pub cells_h: usize,
    window: Vec<f32>,
    label: Vec<Complex32>,
    num: Vec<Complex32>,
    den: Vec<f32>,
    lambda: f32,
    feats: Vec<f32>,
    buf: Vec<Complex32>,
    /// The spectrum of the last [`observe`](Self::observe)d patch.
    spec: Vec<Complex32>,
    resp: Vec<Complex32>,
    tmp: Vec<Complex32>,
    response: Vec<f32>,
    scratch: HogScratch,
    /// Scratch of `train`: the label's shift as phasors per column and per row.
    ramp_u: Vec<Complex32>,
    ramp_v: Vec<Complex32>,
    /// Scratch of `train`: the shifted label's conjugate and the energy, per cell.
    gc: Vec<Complex32>,
    energy: Vec<f32>,
    trained: bool,
}

impl Translation {
    /// A filter over `cells_w × cells_h` cells whose Gaussian label has `sigma` cells.
    pub fn new(cells_w: usize, cells_h: usize, sigma: f32, lambda: f32) -> Translation {
        let (wx, wy) = (hann(cells_w), hann(cells_h));
        let window = (0..cells_h)
            .flat_map(|y| {
                let wyy = wy[y];
                wx.iter().map(move |&x| x * wyy)
            })
            .collect();
        let mut fft = Fft2::new(cells_w, cells_h);
        let mut g: Vec<Complex32> = (0..cells_h)
            .flat_map(|y| {
                (0..cells_w).map(move |x| {
                    let (dx, dy) = (signed(x, cells_w), signed(y, cells_h));
                    Complex32::new((-(dx * dx + dy * dy) / (2.0 * sigma * sigma)).exp(), 0.0)
                })
            })
            .collect();
        let mut label = Vec::new();
        fft.forward(&mut g, &mut label);
        Translation {
            fft,
            cells_w,
            cells_h,
            window,
            label,
            num: Vec::new(),
            den: Vec::new(),
            lambda,
            feats: Vec::new(),
            buf: Vec::new(),
            spec: Vec::new(),
            resp: Vec::new(),
            tmp: Vec::new(),
            response: Vec::new(),
            scratch: HogScratch::default(),
            ramp_u: Vec::new(),
            ramp_v: Vec::new(),
            gc: Vec::new(),
            energy: Vec::new(),
            trained: false,
        }
    }

    /// Extract the windowed features of the patch `g` and take their spectrum (kept for
    /// [`detect`](Self::detect) and [`train`](Self::train)).
    pub fn observe(&mut self, frame: &Frame, grey: &mut GreyPlane, g: &PatchGeom) {
        debug_assert!(g.cells_w == self.cells_w && g.cells_h == self.cells_h);
        hog::features(frame, grey, g, &mut self.scratch, &mut self.feats);
        let nc = self.cells_w * self.cells_h;
        // sized first and filled map by map (a `flat_map` has no exact length: `extend`
        // pushed element by element)
        self.buf.clear();
        self.buf.resize(self.feats.len(), Complex32::ZERO);
        for (dst, m) in self
            .buf
            .chunks_exact_mut(nc)
            .zip(self.feats.chunks_exact(nc))
        {
            for ((d, &v), &w) in dst.iter_mut().zip(m).zip(&self.window) {
                *d = Complex32::new(v * w, 0.0);
            }
        }
        self.fft.forward(&mut self.buf, &mut self.spec);
    }

    /// Learn the observed patch with the target at its centre shifted by `(dx, dy)` cells,
    /// at rate `lr` (the first training replaces the model whatever `lr`).
    pub fn train(&mut self, lr: f32, dx: f32, dy: f32) {
        let nc = self.cells_w * self.cells_h;
        let lr = if self.trained { lr } else { 1.0 };
        self.trained = true;
        self.num.resize(CHANNELS * nc, Complex32::ZERO);
        self.den.resize(nc, 0.0);
        let (cw, ch) = (self.cells_w, self.cells_h);
        // the label shifted by (dx, dy): a phase ramp, separable into a phasor per column
        // and one per row (cw + ch sines and cosines, not cw·ch); spectrum layout is [u][v]
        let tau = 2.0 * std::f32::consts::PI;
        let phasor = |p: f32| Complex32::new(p.cos(), p.sin());
        self.ramp_u.clear();
        self.ramp_u
            .extend((0..cw).map(|u| phasor(-tau * signed(u, cw) * dx / cw as f32)));
        self.ramp_v.clear();
        self.ramp_v
            .extend((0..ch).map(|v| phasor(-tau * signed(v, ch) * dy / ch as f32)));
        self.gc.clear();
        for u in 0..cw {
            let ru = self.ramp_u[u];
            let row = &self.label[u * ch..][..ch];
            self.gc.extend(
                row.iter()
                    .zip(&self.ramp_v)
                    .map(|(&l, &rv)| (l * (ru * rv)).conj()),
            );
        }
        // channel by channel over contiguous cells; each cell's energy sums its channels in
        // the same order as a loop over channels per cell would
        self.energy.clear();
        self.energy.resize(nc, 0.0);
        for (num, spec) in self
            .num
            .chunks_exact_mut(nc)
            .zip(self.spec.chunks_exact(nc))
        {
            for (((n, &f), &gc), e) in num.iter_mut().zip(spec).zip(&self.gc).zip(&mut self.energy)
            {
                *e += f.norm_sqr();
                *n = *n * (1.0 - lr) + gc * f * lr;
            }
        }
        for (d, &e) in self.den.iter_mut().zip(&self.energy) {
            *d = *d * (1.0 - lr) + e * lr;
        }
    }

    /// The response of the model to the observed patch, `cells_w × cells_h` row-major, its
    /// origin (index 0) the window's centre, offsets circular.
    pub fn detect(&mut self) -> &[f32] {
        let nc = self.cells_w * self.cells_h;
        self.resp.clear();
        self.resp.resize(nc, Complex32::ZERO);
        for l in 0..CHANNELS {
            let (a, z) = (&self.num[l * nc..][..nc], &self.spec[l * nc..][..nc]);
            for ((r, a), z) in self.resp.iter_mut().zip(a).zip(z) {
                *r += a.conj() * z;
            }
        }
        for (r, &d) in self.resp.iter_mut().zip(&self.den) {
            *r /= d + self.lambda;
        }
        self.fft
            .inverse_real(&mut self.resp, &mut self.tmp, &mut self.response);
        &self.response
    }
}

/// The scale filter: `n` target-sized patches at scales `step^(k − n/2)`, each resampled to
/// `cells_w × cells_h` cells, their features a column of a `d × n` sample whose rows are
/// transformed along the scales.
///
/// With fewer samples than scales (`samples < n`, fDSST, Danelljan et al., TPAMI 2017), the
/// patches are taken at `samples` scales spread over the same range, and the response is
/// interpolated to the `n` scales by zero-padding its spectrum: the same steps out, at
/// `samples / n` of the patches' cost.
pub struct ScaleFilter {
    /// Scales of the response (steps of `step`).
    pub n: usize,
    pub step: f32,
    /// Patches observed (`n` without interpolation), at steps of `sample_step`.
    samples: usize,
    /// `step^(n / samples)`: the `samples` patches span what the response's `n` steps do.
    sample_step: f32,
    /// The inverse transform of the padded response, when `samples < n`.
    inv_n: Option<Arc<dyn Fft<f32>>>,
    /// The padded response.
    padded: Vec<Complex32>,
    cells_w: usize,
    cells_h: usize,
    window: Vec<f32>,
    label: Vec<Complex32>,
    num: Vec<Complex32>,
    den: Vec<f32>,
    lambda: f32,
    fwd: Arc<dyn Fft<f32>>,
    inv: Arc<dyn Fft<f32>>,
    scratch_fft: Vec<Complex32>,
    sample: Vec<Complex32>,
    feats: Vec<f32>,
    resp: Vec<Complex32>,
    scratch: HogScratch,
    /// Scratch of `train`: the shifted label's conjugate, the energy per scale.
    gc: Vec<Complex32>,
    energy: Vec<f32>,
    trained: bool,
}

impl ScaleFilter {
    /// The filter of `n` scales from `samples` patches (odd, at most `n`; 0 or `n`: one
    /// patch per scale).
    pub fn new(
        n: usize,
        samples: usize,
        step: f32,
        cells_w: usize,
        cells_h: usize,
        lambda: f32,
    ) -> ScaleFilter {
        let ns = if samples == 0 { n } else { samples.min(n) };
        let mut p = FftPlanner::new();
        let (fwd, inv) = (p.plan_fft_forward(ns), p.plan_fft_inverse(ns));
        let inv_n = (ns < n).then(|| p.plan_fft_inverse(n));
        // the label's width in scale, whatever the samples' spacing: 0.25·√n steps of `step`
        let sigma = 0.25 * (n as f32).sqrt() * ns as f32 / n as f32;
        let mut label: Vec<Complex32> = (0..ns)
            .map(|k| {
                let d = signed(k, ns);
                Complex32::new((-d * d / (2.0 * sigma * sigma)).exp(), 0.0)
            })
            .collect();
        let scratch_len = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len())
            .max(inv_n.as_ref().map_or(0, |f| f.get_inplace_scratch_len()));
        let mut scratch_fft = vec![Complex32::ZERO; scratch_len];
        fwd.process_with_scratch(&mut label, &mut scratch_fft);
        ScaleFilter {
            n,
            step,
            samples: ns,
            sample_step: if ns == n {
                step
            } else {
                step.powf(n as f32 / ns as f32)
            },
            inv_n,
            padded: Vec::new(),
            cells_w,
            cells_h,
            window: hann(ns),
            label,
            num: Vec::new(),
            den: Vec::new(),
            lambda,
            fwd,
            inv,
            scratch_fft,
            sample: Vec::new(),
            feats: Vec::new(),
            resp: Vec::new(),
            scratch: HogScratch::default(),
            gc: Vec::new(),
            energy: Vec::new(),
            trained: false,
        }
    }

    /// The pyramid around `(cx, cy)` for a target of `w × h` pixels, transformed.
    pub fn observe(
        &mut self,
        frame: &Frame,
        grey: &mut GreyPlane,
        cx: f32,
        cy: f32,
        w: f32,
        h: f32,
    ) {
        let d = CHANNELS * self.cells_w * self.cells_h;
        let n = self.samples;
        self.sample.clear();
        self.sample.resize(d * n, Complex32::ZERO);
        let step = self.sample_step;
        let geom = |k: usize| {
            let s = step.powf(k as f32 - (n / 2) as f32);
            PatchGeom {
                cx,
                cy,
                src_w: w * s,
                src_h: h * s,
                cells_w: self.cells_w,
                cells_h: self.cells_h,
            }
        };
        // the largest patch first: the plane grows once, not once per scale
        grey.cover(frame, &geom(n - 1));
        for k in 0..n {
            let g = geom(k);
            hog::features(frame, grey, &g, &mut self.scratch, &mut self.feats);
            // the pyramid's index 0 is the current scale: rotate so that k = n/2 goes there
            let at = (k + n - n / 2) % n;
            let wk = self.window[k];
            for (i, &v) in self.feats.iter().enumerate() {
                self.sample[i * n + at] = Complex32::new(v * wk, 0.0);
            }
        }
        self.fwd
            .process_with_scratch(&mut self.sample, &mut self.scratch_fft);
    }

    /// Learn the observed pyramid with the target at `shift` scale steps (of `step`) from
    /// its centre.
    pub fn train(&mut self, lr: f32, shift: f32) {
        let n = self.samples;
        // in the samples' steps
        let shift = if n == self.n {
            shift
        } else {
            shift * n as f32 / self.n as f32
        };
        let lr = if self.trained { lr } else { 1.0 };
        self.trained = true;
        self.num.resize(self.sample.len(), Complex32::ZERO);
        self.den.resize(n, 0.0);
        let tau = 2.0 * std::f32::consts::PI;
        self.gc.clear();
        self.gc.extend((0..n).map(|k| {
            let p = -tau * signed(k, n) * shift / n as f32;
            (self.label[k] * Complex32::new(p.cos(), p.sin())).conj()
        }));
        self.energy.clear();
        self.energy.resize(n, 0.0);
        let (gc, e) = (&self.gc, &mut self.energy);
        for (row, nrow) in self
            .sample
            .chunks_exact(n)
            .zip(self.num.chunks_exact_mut(n))
        {
            for k in 0..n {
                e[k] += row[k].norm_sqr();
                nrow[k] = nrow[k] * (1.0 - lr) + gc[k] * row[k] * lr;
            }
        }
        for k in 0..n {
            self.den[k] = self.den[k] * (1.0 - lr) + self.energy[k] * lr;
        }
    }

    /// The scale change of the observed pyramid, in steps (fractional, within ±n/2).
    pub fn detect(&mut self) -> f32 {
        let n = self.samples;
        self.resp.clear();
        self.resp.resize(n, Complex32::ZERO);
        for (row, nrow) in self.sample.chunks_exact(n).zip(self.num.chunks_exact(n)) {
            for k in 0..n {
                self.resp[k] += nrow[k].conj() * row[k];
            }
        }
        for k in 0..n {
            self.resp[k] = self.resp[k] / (self.den[k] + self.lambda);
        }
        let resp = match &self.inv_n {
            None => {
                self.inv
                    .process_with_scratch(&mut self.resp, &mut self.scratch_fft);
                &self.resp
            }
            Some(inv_n) => {
                // the spectrum's frequencies −n/2 … n/2 (n odd: no Nyquist term) in a
                // spectrum of self.n, the rest zero: the trigonometric interpolation
                let m = self.n;
                self.padded.clear();
                self.padded.resize(m, Complex32::ZERO);
                for (k, &v) in self.resp.iter().enumerate() {
                    let at = if k <= n / 2 { k } else { m - (n - k) };
                    self.padded[at] = v;
                }
                inv_n.process_with_scratch(&mut self.padded, &mut self.scratch_fft);
                &self.padded
            }
        };
        let n = resp.len();
        let (mut best, mut bi) = (f32::NEG_INFINITY, 0);
        for (k, r) in resp.iter().enumerate() {
            if r.re > best {
                (best, bi) = (r.re, k);
            }
        }
        let at = |k: isize| resp[k.rem_euclid(n as isize) as usize].re;
        let b = bi as isize;
        signed(bi, n) + parabola_offset(at(b - 1), at(b), at(b + 1))
    }
}

#[cfg(test)]
mod tests;
