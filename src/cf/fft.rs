//! Planned 2-D FFTs of multi-channel maps (rustfft along rows, a transpose, rustfft along
//! columns). The spectrum is kept transposed (`[channel][x][y]`): the filters only multiply
//! spectra element by element, so the layout never needs undoing except for the response.

use rustfft::num_complex::Complex32;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Forward and inverse 2-D transforms of `w × h` maps.
pub struct Fft2 {
    pub w: usize,
    pub h: usize,
    row_f: Arc<dyn Fft<f32>>,
    row_i: Arc<dyn Fft<f32>>,
    col_f: Arc<dyn Fft<f32>>,
    col_i: Arc<dyn Fft<f32>>,
    scratch: Vec<Complex32>,
}

impl Fft2 {
    pub fn new(w: usize, h: usize) -> Fft2 {
        let mut p = FftPlanner::new();
        let (row_f, row_i) = (p.plan_fft_forward(w), p.plan_fft_inverse(w));
        let (col_f, col_i) = (p.plan_fft_forward(h), p.plan_fft_inverse(h));
        let n = [&row_f, &row_i, &col_f, &col_i]
            .iter()
            .map(|f| f.get_inplace_scratch_len())
            .max()
            .unwrap_or(0);
        Fft2 {
            w,
            h,
            row_f,
            row_i,
            col_f,
            col_i,
            scratch: vec![Complex32::ZERO; n],
        }
    }

    /// The spectra of the channels of `maps` (`[c][y][x]`, overwritten) into `out`
    /// (`[c][x][y]`).
    pub fn forward(&mut self, maps: &mut [Complex32], out: &mut Vec<Complex32>) {
        let (w, h) = (self.w, self.h);
        self.row_f.process_with_scratch(maps, &mut self.scratch);
        out.resize(maps.len(), Complex32::ZERO);
        for (m, o) in maps.chunks_exact(w * h).zip(out.chunks_exact_mut(w * h)) {
            transpose(m, o, w, h);
        }
        self.col_f.process_with_scratch(out, &mut self.scratch);
    }

    /// The real part of the inverse transform of one spectrum (`[x][y]`, overwritten) into
    /// `out` (`[y][x]`), scaled by `1 / (w h)`.
    pub fn inverse_real(
        &mut self,
        spec: &mut [Complex32],
        tmp: &mut Vec<Complex32>,
        out: &mut Vec<f32>,
    ) {
        let (w, h) = (self.w, self.h);
        self.col_i.process_with_scratch(spec, &mut self.scratch);
        tmp.resize(w * h, Complex32::ZERO);
        transpose(spec, tmp, h, w);
        self.row_i.process_with_scratch(tmp, &mut self.scratch);
        let k = 1.0 / (w * h) as f32;
        out.clear();
        out.extend(tmp.iter().map(|c| c.re * k));
    }
}

/// `src` is `rows × cols`... stored as `h` rows of `w`; `dst` gets `w` rows of `h`.
fn transpose(src: &[Complex32], dst: &mut [Complex32], w: usize, h: usize) {
    for y in 0..h {
        let row = &src[y * w..][..w];
        for (x, &v) in row.iter().enumerate() {
            dst[x * h + y] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_then_inverse_is_the_identity_and_matches_a_direct_dft() {
        let (w, h) = (6, 5);
        let map: Vec<f32> = (0..w * h).map(|i| ((i * 7) % 11) as f32 - 3.0).collect();
        let mut c: Vec<Complex32> = map.iter().map(|&v| Complex32::new(v, 0.0)).collect();
        let mut f = Fft2::new(w, h);
        let mut spec = Vec::new();
        f.forward(&mut c, &mut spec);
        // one coefficient against the definition: F(u, v) = Σ x(y, x) e^{-2πi(ux/w + vy/h)}
        let (u, v) = (2usize, 3usize);
        let mut d = Complex32::ZERO;
        for y in 0..h {
            for x in 0..w {
                let a = -2.0 * std::f32::consts::PI * (u * x) as f32 / w as f32
                    - 2.0 * std::f32::consts::PI * (v * y) as f32 / h as f32;
                d += Complex32::new(a.cos(), a.sin()) * map[y * w + x];
            }
        }
        let got = spec[u * h + v];
        assert!((got - d).norm() < 1e-3, "{got} vs {d}");
        let (mut tmp, mut back) = (Vec::new(), Vec::new());
        f.inverse_real(&mut spec, &mut tmp, &mut back);
        for (a, b) in back.iter().zip(&map) {
            assert!((a - b).abs() < 1e-4);
        }
    }
}
