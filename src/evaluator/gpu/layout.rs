//! The host side of the shaders' storage buffers: the `#[repr(C)]` structs the WGSL
//! structs mirror (their `size_of` is in the binding table, which tests/shaders.rs checks
//! against the shader source; their fields' offsets are checked against naga's layout of
//! the WGSL structs below), the buffers and their capacities.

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
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use std::mem::offset_of;

    /// The byte offset of every member of WGSL struct `name` (padding members left out), as
    /// naga lays it out.
    fn wgsl_offsets(name: &str) -> Vec<(String, usize)> {
        let src = super::super::shader_source();
        let module = naga::front::wgsl::parse_str(&src).unwrap();
        let ty = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name} in the WGSL"))
            .1;
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .filter(|(n, _)| !n.starts_with('_'))
            .collect()
    }

    fn assert_offsets(name: &str, host: &[(&str, usize)]) {
        let host: Vec<(String, usize)> = host.iter().map(|(n, o)| (n.to_string(), *o)).collect();
        assert_eq!(
            wgsl_offsets(name),
            host,
            "struct {name}: (member, byte offset) in the WGSL vs the host struct"
        );
    }

    /// Each WGSL struct's members at the byte offsets of the host struct's fields of the
    /// same name (the rule, an array, at the offsets `from_rule` writes): two fields of the
    /// same size swapped on one side keep the sizes equal and fail here.
    #[test]
    fn wgsl_structs_have_the_host_field_offsets() {
        assert_offsets("Globals", &[("n_points", offset_of!(GpuGlobals, n_points))]);
        assert_offsets(
            "Target",
            &[
                ("pixel_base", offset_of!(GpuTarget, pixel_base)),
                ("crop_x0", offset_of!(GpuTarget, crop_x0)),
                ("crop_y0", offset_of!(GpuTarget, crop_y0)),
                ("crop_w", offset_of!(GpuTarget, crop_w)),
                ("crop_h", offset_of!(GpuTarget, crop_h)),
                ("frame_w", offset_of!(GpuTarget, frame_w)),
                ("frame_h", offset_of!(GpuTarget, frame_h)),
                ("rule_base", offset_of!(GpuTarget, rule_base)),
                ("n_rules", offset_of!(GpuTarget, n_rules)),
                ("radius", offset_of!(GpuTarget, radius)),
                ("hue_mode", offset_of!(GpuTarget, hue_mode)),
                ("circular_hue", offset_of!(GpuTarget, circular_hue)),
            ],
        );
        // from_rule's layout, read back from a rule whose every number says where it is
        let r = crate::model::llnf::Rule {
            centre: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
            inv_var: [11.0, 12.0, 13.0, 14.0, 15.0, 16.0],
            a: [21.0, 22.0, 23.0, 24.0, 25.0, 26.0],
            a0: 30.0,
        };
        let v = GpuRule::from_rule(&r).0;
        let at = |want: f32| 4 * v.iter().position(|&x| x == want).unwrap();
        assert_offsets(
            "Rule",
            &[
                ("c_lo", at(1.0)),
                ("c_hi", at(5.0)),
                ("iv_lo", at(11.0)),
                ("iv_hi", at(15.0)),
                ("a_lo", at(21.0)),
                ("a_hi", at(25.0)),
            ],
        );
        // a0 in a_hi.z
        assert_eq!(at(30.0), at(25.0) + 8);
    }
}
