// Bindings and structs shared by every kernel; the host puts common.wgsl, then each kernel
// file of the kernel table (src/evaluator/gpu/kernels.rs: KERNELS), into one module (WGSL
// has no includes). Each binding here is a row of that file's BINDINGS, and each struct has
// a Rust twin in src/evaluator/gpu/layout.rs (GpuGlobals, GpuTarget, GpuRule):
// tests/shaders.rs checks numbers, names, access and sizes. docs/gpu.md: adding a kernel.

const WORKGROUP: u32 = 64u;

struct Globals {
    n_points: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// One target of a batch: its crop of the frame in `pixels` (targets on the same frame share
// one crop: the frame goes up once), its rules in `rules`.
struct Target {
    pixel_base: u32,  // index of the crop's first pixel in `pixels`
    crop_x0: u32,     // crop origin in frame pixels
    crop_y0: u32,
    crop_w: u32,
    crop_h: u32,
    frame_w: u32,     // the frame's size: windows are clamped against it (eq. 3)
    frame_h: u32,
    rule_base: u32,   // index of the first rule in `rules`
    n_rules: u32,
    radius: u32,      // d of eq. 3
    hue_mode: u32,    // 0 = plain mean, 1 = circular
    circular_hue: u32, // 1: the rules' hue distances on the circle (the model's circular_hue)
}

// One LLNF rule: centre c, diagonal of Σ⁻¹, slope a (6 each, padded to 8), offset a0 in a_hi.z.
struct Rule {
    c_lo: vec4<f32>,
    c_hi: vec4<f32>,
    iv_lo: vec4<f32>,
    iv_hi: vec4<f32>,
    a_lo: vec4<f32>,
    a_hi: vec4<f32>,
}

@group(0) @binding(0) var<uniform> globals: Globals;
// The crops, one pixel per u32: r | g << 8 | b << 16.
@group(0) @binding(1) var<storage, read> pixels: array<u32>;
// Sample points: (x, y, target index, 0) in frame pixels.
@group(0) @binding(2) var<storage, read> points: array<vec4<u32>>;
@group(0) @binding(3) var<storage, read> targets: array<Target>;
@group(0) @binding(4) var<storage, read> rules: array<Rule>;
// 6 features per point (features_main).
@group(0) @binding(5) var<storage, read_write> feats_out: array<f32>;
// One LLNF output per point (llnf_main).
@group(0) @binding(6) var<storage, read_write> y_out: array<f32>;

// The point index of this invocation; 2-D dispatch for more than 65535 workgroups.
fn point_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.y * nwg.x * WORKGROUP + gid.x;
}
