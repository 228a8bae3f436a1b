//! The host side of the shaders' storage buffers: the `#[repr(C)]` structs the WGSL
//! structs mirror (their `size_of` is in the binding table, which tests/shaders.rs checks
//! against the shader source), the buffers and their capacities.

use bytemuck::{Pod, Zeroable};

/// `struct Globals` of `shaders/common.wgsl` (tests/shaders.rs checks the size).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuGlobals {
    pub(super) n_points: u32,
    pub(super) _pad: [u32; 3],
}

/// `struct Target` of `shaders/common.wgsl` (tests/shaders.rs checks the size).
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuTarget {
    pub(super) pixel_base: u32,
    pub(super) crop_x0: u32,
    pub(super) crop_y0: u32,
    pub(super) crop_w: u32,
    pub(super) crop_h: u32,
    pub(super) frame_w: u32,
    pub(super) frame_h: u32,
    pub(super) rule_base: u32,
    pub(super) n_rules: u32,
    pub(super) radius: u32,
    pub(super) hue_mode: u32,
    pub(super) circular_hue: u32,
    /// Index in `pixels` of the target's colour table, or `NO_LUT`.
    pub(super) lut_base: u32,
    pub(super) _pad: [u32; 3],
}

/// `NO_LUT` of `shaders/common.wgsl`: the target's colour map is the identity.
pub(super) const NO_LUT: u32 = u32::MAX;

/// `struct Rule` of `shaders/common.wgsl` (tests/shaders.rs checks the size): c[6], pad[2], Σ⁻¹[6], pad[2],
/// a[6], a0, pad.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub(super) struct GpuRule(pub(super) [f32; 24]);

impl GpuRule {
    pub(super) fn from_rule(r: &crate::model::llnf::Rule) -> GpuRule {
        let mut v = [0f32; 24];
        v[..6].copy_from_slice(&r.centre);
        v[8..14].copy_from_slice(&r.inv_var);
        v[16..22].copy_from_slice(&r.a);
        v[22] = r.a0;
        GpuRule(v)
    }
}

/// One buffer per row of [`BINDINGS`](super::kernels::BINDINGS), in binding order, and
/// the staging buffer.
pub(super) struct Buffers {
    pub(super) bound: Vec<wgpu::Buffer>,
    pub(super) staging: wgpu::Buffer,
}

impl Buffers {
    /// The buffer bound at `binding`.
    pub(super) fn by_binding(&self, binding: u32) -> &wgpu::Buffer {
        &self.bound[binding as usize]
    }
}

/// Capacities in elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Caps {
    pub(super) pixels: u64,
    pub(super) points: u64,
    pub(super) targets: u64,
    pub(super) rules: u64,
}

impl Caps {
    /// The bytes of a binding's buffer at these capacities.
    pub(super) fn bytes(&self, b: &super::kernels::Binding) -> u64 {
        use super::kernels::Count;
        let n = match b.count {
            Count::One => 1,
            Count::Pixels => self.pixels,
            Count::PerPoint(k) => self.points * k as u64,
            Count::Targets => self.targets,
            Count::Rules => self.rules,
        };
        n * b.host_bytes as u64
    }
}

/// One frame's crop in a batch: the union of the windows of the items on that frame (the
/// first of them is `item`), and where its pixels start in the upload.
#[derive(Debug, Clone, Copy)]
pub(super) struct Crop {
    pub(super) item: usize,
    pub(super) x0: u32,
    pub(super) y0: u32,
    pub(super) x1: u32,
    pub(super) y1: u32,
    pub(super) base: u32,
}
