//! Correlation-filter appearance model: shape and texture, fused with the LLNF's colour.
//!
//! The LLNF says *which colours* belong to the target; it cannot say *where* in the box they
//! belong, so a smaller box over its most distinctive part, or a passer-by wearing the same
//! colours, scores as well as the target. A discriminative correlation filter on gradient
//! orientation histograms ([`hog`]) learns the target's layout and texture, and a scale
//! filter over a pyramid of target-sized patches follows its extent ([`filter`]; DSST). The
//! tracker fuses the filter's response with the LLNF contrast map (Staple, Bertinetto et al.,
//! CVPR 2016: each cue's failures are the other's strengths).
//!
//! These run on the CPU, not as WGSL kernels: per frame they touch one patch of about a
//! thousand cells (and a pyramid of small patches) and a few small FFTs — some 0.1–0.3 ms of
//! sequential work per target, less than one GPU submit-and-readback round trip (about
//! 0.18 ms measured on lavapipe), so a kernel would cost more than it saves. The LLNF
//! evaluation at thousands of points stays the GPU's.

pub mod fft;
pub mod filter;
pub mod hog;

use crate::config::CfConfig;
use crate::geometry::BBox;

/// The sizes both filters are built with for a first box `b`: the translation filter's
/// window (`b` padded by `padding × ` its mean side, resampled to about `cells²` cells of
/// `cell` pixels, even counts of at least 8), its label's `σ` in cells, and the scale
/// filter's patch of about `scale_cells` cells of the box's aspect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Translation window in cells.
    pub cells_w: usize,
    pub cells_h: usize,
    /// Pixels per cell at the first size.
    pub cell: f32,
    /// The translation label's standard deviation in cells.
    pub sigma: f32,
    /// Scale-filter patch in cells.
    pub scale_w: usize,
    pub scale_h: usize,
}

impl Layout {
    pub fn new(cfg: &CfConfig, b: &BBox) -> Layout {
        let avg = 0.5 * (b.w + b.h);
        let (ww, wh) = (b.w + cfg.padding * avg, b.h + cfg.padding * avg);
        let cell = (ww * wh).sqrt() / cfg.cells;
        let even = |v: f32| ((v / 2.0).round() as usize * 2).max(8);
        let sigma = cfg.sigma * ((b.w / cell) * (b.h / cell)).sqrt();
        let scale_w = ((cfg.scale_cells * b.w / b.h).sqrt().round() as usize).max(2);
        Layout {
            cells_w: even(ww / cell),
            cells_h: even(wh / cell),
            cell,
            sigma: sigma.max(0.5),
            scale_w,
            scale_h: ((cfg.scale_cells / scale_w as f32).round() as usize).max(2),
        }
    }

    /// The translation filter of this layout.
    pub fn translation(&self, cfg: &CfConfig) -> filter::Translation {
        filter::Translation::new(self.cells_w, self.cells_h, self.sigma, cfg.lambda)
    }

    /// The scale filter of this layout.
    pub fn scale(&self, cfg: &CfConfig) -> filter::ScaleFilter {
        filter::ScaleFilter::new(
            cfg.scale_steps.max(1),
            cfg.scale_samples,
            cfg.scale_step,
            self.scale_w,
            self.scale_h,
            cfg.lambda,
        )
    }

    /// The translation window's pixels at the first size.
    pub fn window(&self) -> (f32, f32) {
        (
            self.cells_w as f32 * self.cell,
            self.cells_h as f32 * self.cell,
        )
    }
}
