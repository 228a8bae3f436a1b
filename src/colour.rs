//! Colour constancy for the features: a per-channel affine correction of every pixel,
//! estimated per frame from the frame's colour statistics, that maps this frame's light
//! back to the first frame's before eq. 3 is computed.
//!
//! A global change of light — dimming, a warmer or colder cast, a camera's auto-exposure —
//! acts on each channel roughly as `c' = a·c + b`. The object model is learnt on the first
//! frame's colours, so without correction every feature drifts away from the rules as the
//! light changes. With per-channel mean `μ` and standard deviation `σ` of a subsampled
//! frame (first frame: `μ₀`, `σ₀`), the correction
//!
//! `c ↦ round(clamp((c − μ)·σ₀/σ + μ₀, 0, 255))` ([`ColourNorm::Affine`])
//!
//! undoes any per-channel affine change exactly (up to clipping and noise);
//! [`ColourNorm::Gain`] uses only the mean ratio `c ↦ c·μ₀/μ` (a von Kries gain).
//! The map is applied to the 8-bit pixels before they enter the features, identically by
//! the CPU evaluator and by the host when it packs the crop for the GPU, so both backends
//! see the same corrected bytes.

use crate::frame::Frame;

/// Which colour correction the tracker applies per frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ColourNorm {
    /// No correction (the paper).
    Off,
    /// Per-channel gain from the mean ratio.
    Gain,
    /// Per-channel gain and offset from mean and standard deviation.
    Affine,
}

/// A per-channel affine map of 8-bit values: `c ↦ round(clamp(c·gain + offset, 0, 255))`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ColourMap {
    pub gain: [f32; 3],
    pub offset: [f32; 3],
}

impl Default for ColourMap {
    fn default() -> Self {
        ColourMap::IDENTITY
    }
}

impl ColourMap {
    /// The map that changes nothing.
    pub const IDENTITY: ColourMap = ColourMap {
        gain: [1.0; 3],
        offset: [0.0; 3],
    };

    /// Whether the map changes nothing (then it is skipped).
    pub fn is_identity(&self) -> bool {
        *self == ColourMap::IDENTITY
    }

    /// Channel `c` (0 = r, 1 = g, 2 = b) of one value.
    #[inline]
    pub fn apply(&self, c: usize, v: u8) -> u8 {
        (v as f32 * self.gain[c] + self.offset[c])
            .clamp(0.0, 255.0)
            .round() as u8
    }

    /// The map as three 256-entry tables (the same values as [`apply`](Self::apply)); `None`
    /// for the identity. Every user of the map (the CPU features: window by window, summed-area
    /// tables, the lattice path; the GPU's pixel packing) maps pixels through this one table.
    pub fn lut(&self) -> Option<ColourLut> {
        (!self.is_identity()).then(|| {
            ColourLut(std::array::from_fn(|c| {
                std::array::from_fn(|v| self.apply(c, v as u8))
            }))
        })
    }

    /// The map that takes colours with statistics `now` to colours with statistics
    /// `reference` (per channel `(mean, standard deviation)`), by `mode`.
    /// Degenerate statistics (a black or flat frame) give the identity for that channel,
    /// and the gain is limited to `[1/4, 4]`.
    pub fn between(
        now: &ColourStats,
        reference: &ColourStats,
        mode: ColourNorm,
        band: (f32, f32),
    ) -> ColourMap {
        let mut m = ColourMap::IDENTITY;
        for c in 0..3 {
            let ((mu, sd), (mu0, sd0)) = (now.0[c], reference.0[c]);
            match mode {
                ColourNorm::Off => {}
                ColourNorm::Gain => {
                    if mu > 1.0 && mu0 > 1.0 {
                        m.gain[c] = 1.0 + soft((mu0 / mu).clamp(0.25, 4.0) - 1.0, band.1);
                    }
                }
                ColourNorm::Affine => {
                    if sd > 0.5 && sd0 > 0.5 {
                        // c' = g·(c − μ) + μ + Δ, both parts shrunk by the dead band
                        let g = 1.0 + soft((sd0 / sd).clamp(0.25, 4.0) - 1.0, band.1);
                        let shift = soft(mu0 - mu, band.0);
                        m.gain[c] = g;
                        m.offset[c] = mu + shift - g * mu;
                    }
                }
            }
        }
        m
    }
}

/// Soft threshold: `x` moved towards 0 by `t`, 0 inside `[−t, t]`.
fn soft(x: f32, t: f32) -> f32 {
    x.signum() * (x.abs() - t).max(0.0)
}

/// A [`ColourMap`] tabled per channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourLut(pub [[u8; 256]; 3]);

impl ColourLut {
    /// One RGB pixel through the table.
    #[inline(always)]
    pub fn map(&self, px: [u8; 3]) -> [u8; 3] {
        [
            self.0[0][px[0] as usize],
            self.0[1][px[1] as usize],
            self.0[2][px[2] as usize],
        ]
    }
}

/// An RGB pixel through an optional table (`None` = identity).
#[inline(always)]
pub fn map_pixel(lut: Option<&ColourLut>, px: [u8; 3]) -> [u8; 3] {
    match lut {
        Some(l) => l.map(px),
        None => px,
    }
}

/// Per-channel `(mean, standard deviation)` of a frame's 8-bit values.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ColourStats(pub [(f32, f32); 3]);

/// About how many pixels [`ColourStats::of`] reads (a regular subsample of the frame).
pub const STATS_PIXELS: usize = 4096;

impl ColourStats {
    /// Statistics of a regular subsample of about [`STATS_PIXELS`] pixels of a frame.
    pub fn of(frame: &Frame) -> ColourStats {
        let (w, h, rgb) = (frame.width as usize, frame.height as usize, &frame.rgb);
        let step = (((w * h) as f64 / STATS_PIXELS as f64).sqrt().floor() as usize).max(1);
        let (mut s, mut ss, mut n) = ([0u64; 3], [0u64; 3], 0u64);
        for y in (step / 2..h).step_by(step) {
            let row = &rgb[y * w * 3..(y + 1) * w * 3];
            // pixels as 3-byte chunks: no index arithmetic or bounds check per byte
            for p in row.chunks_exact(3).skip(step / 2).step_by(step) {
                for c in 0..3 {
                    let v = p[c] as u64;
                    s[c] += v;
                    ss[c] += v * v;
                }
                n += 1;
            }
        }
        let n = n.max(1) as f64;
        ColourStats(std::array::from_fn(|c| {
            let mu = s[c] as f64 / n;
            let var = (ss[c] as f64 / n - mu * mu).max(0.0);
            (mu as f32, var.sqrt() as f32)
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A per-channel affine change of a frame is undone by the affine map (to rounding),
    /// and the identity is recognised.
    #[test]
    fn affine_map_undoes_an_affine_change() {
        use rand::{Rng as _, SeedableRng};
        let mut rng = crate::Rng::seed_from_u64(5);
        let (w, h) = (64u32, 48u32);
        let base: Vec<u8> = (0..w * h * 3).map(|_| rng.random_range(40..200)).collect();
        let (g, o) = ([0.6f32, 0.8, 0.55], [25.0f32, 0.0, -10.0]);
        let changed: Vec<u8> = base
            .iter()
            .enumerate()
            .map(|(i, &v)| (v as f32 * g[i % 3] + o[i % 3]).round().clamp(0.0, 255.0) as u8)
            .collect();
        let frame = |rgb: Vec<u8>| Frame::from_rgb(w, h, rgb).unwrap();
        let (s0, s1) = (
            ColourStats::of(&frame(base.clone())),
            ColourStats::of(&frame(changed.clone())),
        );
        let m = ColourMap::between(&s1, &s0, ColourNorm::Affine, (0.0, 0.0));
        let lut = m.lut().expect("not the identity");
        let mut worst = 0i32;
        for (i, (&a, &b)) in base.iter().zip(&changed).enumerate() {
            worst = worst.max((lut.0[i % 3][b as usize] as i32 - a as i32).abs());
        }
        assert!(ColourMap::IDENTITY.lut().is_none());
        assert!(worst <= 2, "worst error {worst}");
        assert!(ColourMap::between(&s0, &s0, ColourNorm::Affine, (0.0, 0.0)).is_identity());
        assert!(ColourMap::between(&s1, &s0, ColourNorm::Off, (0.0, 0.0)).is_identity());
        // gain only: the mean comes back
        let gm = ColourMap::between(&s1, &s0, ColourNorm::Gain, (0.0, 0.0));
        assert!((s1.0[1].0 * gm.gain[1] - s0.0[1].0).abs() < 1e-3);
    }

    /// A black frame gives the identity, not a division by zero.
    #[test]
    fn degenerate_frames_give_the_identity() {
        let black = ColourStats::of(&Frame::from_rgb(8, 8, vec![0; 8 * 8 * 3]).unwrap());
        let grey = ColourStats::of(&Frame::from_rgb(8, 8, vec![100; 8 * 8 * 3]).unwrap());
        for mode in [ColourNorm::Gain, ColourNorm::Affine] {
            assert!(ColourMap::between(&black, &grey, mode, (0.0, 0.0)).is_identity());
            assert!(ColourMap::between(&grey, &black, mode, (0.0, 0.0)).is_identity());
        }
    }
}
