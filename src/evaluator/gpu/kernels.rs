//! The kernel table: every compute kernel (its name, entry point, shader file, the
//! bindings it uses) and every binding of the one bind group they share. The WGSL module,
//! the bind group layout, the bind group and the pipelines are all made from these two
//! tables, and tests/shaders.rs checks them against the WGSL source (names, binding
//! numbers, access, element sizes against the Rust twins' `size_of`, which globals each
//! entry point really uses). Adding a kernel: docs/gpu.md.

use super::layout::{GpuGlobals, GpuRule, GpuTarget};
use crate::features::FEAT_DIM;

/// How a binding is declared in `shaders/common.wgsl`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// `var<uniform>`.
    Uniform,
    /// `var<storage, read>`: an input uploaded every call.
    Read,
    /// `var<storage, read_write>`: a kernel's output, copied to the staging buffer.
    ReadWrite,
}

/// One binding of `@group(0)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Binding {
    /// `@binding(N)`.
    pub index: u32,
    /// The WGSL variable's name.
    pub name: &'static str,
    pub access: Access,
    /// Bytes of one element on the host: the Rust twin's `size_of` (for an array, the WGSL
    /// array stride; for the uniform, the struct's size).
    pub host_bytes: usize,
    /// How many elements its buffer holds: the buffer is made from this row alone.
    pub count: Count,
}

/// The elements of a binding's buffer, in the capacities the buffers grow by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Count {
    /// One (the uniform).
    One,
    /// One per pixel of the uploaded crops.
    Pixels,
    /// `n` per sample point.
    PerPoint(usize),
    /// One per target of the batch.
    Targets,
    /// One per rule of all the batch's models.
    Rules,
}

/// Binding numbers, by name (indices into [`BINDINGS`]).
pub const GLOBALS: u32 = 0;
pub const PIXELS: u32 = 1;
pub const POINTS: u32 = 2;
pub const TARGETS: u32 = 3;
pub const RULES: u32 = 4;
pub const FEATS_OUT: u32 = 5;
pub const Y_OUT: u32 = 6;

/// Every binding of the bind group, in binding order (`BINDINGS[i].index == i`).
pub const BINDINGS: [Binding; 7] = [
    Binding {
        index: GLOBALS,
        name: "globals",
        access: Access::Uniform,
        host_bytes: size_of::<GpuGlobals>(),
        count: Count::One,
    },
    Binding {
        index: PIXELS,
        name: "pixels",
        access: Access::Read,
        host_bytes: size_of::<u32>(),
        count: Count::Pixels,
    },
    Binding {
        index: POINTS,
        name: "points",
        access: Access::Read,
        host_bytes: size_of::<[u32; 4]>(),
        count: Count::PerPoint(1),
    },
    Binding {
        index: TARGETS,
        name: "targets",
        access: Access::Read,
        host_bytes: size_of::<GpuTarget>(),
        count: Count::Targets,
    },
    Binding {
        index: RULES,
        name: "rules",
        access: Access::Read,
        host_bytes: size_of::<GpuRule>(),
        count: Count::Rules,
    },
    Binding {
        index: FEATS_OUT,
        name: "feats_out",
        access: Access::ReadWrite,
        host_bytes: size_of::<f32>(),
        count: Count::PerPoint(FEAT_DIM),
    },
    Binding {
        index: Y_OUT,
        name: "y_out",
        access: Access::ReadWrite,
        host_bytes: size_of::<f32>(),
        count: Count::PerPoint(1),
    },
];

/// One compute kernel: a `@compute` entry point in its own shader file.
#[derive(Debug, Clone, Copy)]
pub struct Kernel {
    /// Short name (pipeline label, messages).
    pub name: &'static str,
    /// The `@compute fn`'s name.
    pub entry: &'static str,
    /// The shader file, from the crate root.
    pub file: &'static str,
    /// Its text (embedded at build time).
    pub source: &'static str,
    /// The bindings the entry point reads or writes, the output among them.
    pub uses: &'static [u32],
    /// The binding it writes, read back after the dispatch.
    pub output: u32,
    /// Floats it writes per point.
    pub floats_per_point: usize,
}

/// The kernels, by [`KernelId`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KernelId {
    Features = 0,
    Llnf = 1,
}

/// The shared prelude of every kernel: constants, structs, the bindings.
pub const COMMON_FILE: &str = "shaders/common.wgsl";
const COMMON: &str = include_str!("../../../shaders/common.wgsl");

/// Every kernel, in [`KernelId`] order.
pub const KERNELS: [Kernel; 2] = [
    Kernel {
        name: "features",
        entry: "features_main",
        file: "shaders/features.wgsl",
        source: include_str!("../../../shaders/features.wgsl"),
        uses: &[GLOBALS, PIXELS, POINTS, TARGETS, FEATS_OUT],
        output: FEATS_OUT,
        floats_per_point: FEAT_DIM,
    },
    Kernel {
        name: "llnf",
        entry: "llnf_main",
        file: "shaders/llnf.wgsl",
        source: include_str!("../../../shaders/llnf.wgsl"),
        uses: &[GLOBALS, PIXELS, POINTS, TARGETS, RULES, Y_OUT],
        output: Y_OUT,
        floats_per_point: 1,
    },
];

impl KernelId {
    /// Its row of [`KERNELS`].
    pub fn kernel(self) -> &'static Kernel {
        &KERNELS[self as usize]
    }
}

/// The one WGSL module: `shaders/common.wgsl`, then every kernel's file in table order
/// (WGSL has no includes; one module, one bind group layout for all kernels).
pub fn shader_source() -> String {
    let mut s = String::from(COMMON);
    for k in &KERNELS {
        s.push('\n');
        s.push_str(k.source);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tables_are_in_order_and_each_kernel_writes_what_it_uses() {
        for (i, b) in BINDINGS.iter().enumerate() {
            assert_eq!(b.index as usize, i, "{b:?}");
        }
        for id in [KernelId::Features, KernelId::Llnf] {
            let k = id.kernel();
            assert!(k.uses.contains(&k.output), "{}", k.name);
            assert_eq!(BINDINGS[k.output as usize].access, Access::ReadWrite);
            assert!(k.source.contains(&format!("fn {}(", k.entry)), "{}", k.name);
        }
    }
}
