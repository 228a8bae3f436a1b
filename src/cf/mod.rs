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
