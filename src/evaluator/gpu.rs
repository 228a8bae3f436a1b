//! The GPU evaluator: `shaders/features.wgsl` and `shaders/llnf.wgsl` on wgpu compute.
//!
//! One [`GpuContext`] owns instance, adapter, device, queue, both pipelines, the bind
//! group and every buffer. They are created once with a capacity and grown (by doubling)
//! only when a call needs more; [`GpuContext::creations`] counts every buffer, bind group and
//! pipeline it ever made, so a test can prove that the per-frame path creates none. Per call:
//! upload the frame crop that the points' windows touch (not the frame), the points, the
//! targets and the rules; one dispatch; one copy to the staging buffer; one submit; one
//! readback.
//!
//! The batch entry point [`GpuContext::evaluate_batch`] evaluates many targets (each with
//! its own frame crop, points and model) in one dispatch: every point carries its target's
//! index.

use super::Evaluator;
use crate::colour::map_pixel;
use crate::error::{Error, Result};
use crate::features::{FEAT_DIM, Feature, FeatureParams, HueMode};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::Llnf;
use bytemuck::{Pod, Zeroable};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// The WGSL module: common bindings + features kernel + LLNF kernel.
pub const SHADER_SOURCE: &str = concat!(
    include_str!("../../shaders/common.wgsl"),
    "\n",
    include_str!("../../shaders/features.wgsl"),
    "\n",
    include_str!("../../shaders/llnf.wgsl")
);

/// Invocations per workgroup: `WORKGROUP` of `shaders/common.wgsl` (tests/shaders.rs reads it
/// from the source and compares).
pub const WORKGROUP: u32 = 64;

// States of the staging buffer's map request.
const MAP_IDLE: u8 = 0;
const MAP_PENDING: u8 = 1;
const MAP_DONE: u8 = 2;
const MAP_FAILED: u8 = 3;

/// Keep in sync with `struct Globals` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct GpuGlobals {
    n_points: u32,
    _pad: [u32; 3],
}

/// Keep in sync with `struct Target` in `shaders/common.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct GpuTarget {
    pixel_base: u32,
    crop_x0: u32,
    crop_y0: u32,
    crop_w: u32,
    crop_h: u32,
    frame_w: u32,
    frame_h: u32,
    rule_base: u32,
    n_rules: u32,
    radius: u32,
    hue_mode: u32,
    _pad: u32,
}

/// Keep in sync with `struct Rule` in `shaders/common.wgsl`: c[6], pad[2], Σ⁻¹[6], pad[2],
/// a[6], a0, pad.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
struct GpuRule([f32; 24]);

impl GpuRule {
    fn from_rule(r: &crate::model::llnf::Rule) -> GpuRule {
        let mut v = [0f32; 24];
        v[..6].copy_from_slice(&r.centre);
        v[8..14].copy_from_slice(&r.inv_var);
        v[16..22].copy_from_slice(&r.a);
        v[22] = r.a0;
        GpuRule(v)
    }
}

/// Which adapters are acceptable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdapterChoice {
    /// Any adapter, software (lavapipe) included.
    Any,
    /// Only a discrete or integrated GPU (what `--backend auto` wants).
    HardwareOnly,
}

/// One target of a batch.
pub struct BatchItem<'a> {
    pub frame: &'a Frame,
    pub points: &'a [Point],
    pub params: FeatureParams,
    pub model: &'a Llnf,
}

struct Buffers {
    globals: wgpu::Buffer,
    pixels: wgpu::Buffer,
    points: wgpu::Buffer,
    targets: wgpu::Buffer,
    rules: wgpu::Buffer,
    feats: wgpu::Buffer,
    ys: wgpu::Buffer,
    staging: wgpu::Buffer,
}

/// Capacities in elements.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Caps {
    pixels: u64,
    points: u64,
    targets: u64,
    rules: u64,
}

/// Device, pipelines and buffers, created once and reused for every call.
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    layout: wgpu::BindGroupLayout,
    features_pipeline: wgpu::ComputePipeline,
    llnf_pipeline: wgpu::ComputePipeline,
    caps: Caps,
    bufs: Buffers,
    bind_group: wgpu::BindGroup,
    creations: usize,
    /// State of the staging buffer's map request, set by the `map_async` callback (shared,
    /// so the readback allocates no channel per frame).
    map_state: Arc<AtomicU8>,
    lost: Arc<AtomicBool>,
    max_storage: u64,
    // host-side scratch, reused
    pixel_data: Vec<u32>,
    point_data: Vec<[u32; 4]>,
    target_data: Vec<GpuTarget>,
    rule_data: Vec<GpuRule>,
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("{what}: {e}"))
}

impl GpuContext {
    /// Find an adapter (honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`), create the device,
    /// compile the shaders, and allocate buffers for a first capacity.
    pub fn new(choice: AdapterChoice) -> Result<GpuContext> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let backends = wgpu::Backends::from_env().unwrap_or(wgpu::Backends::all());
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        if let Ok(name) = std::env::var("WGPU_ADAPTER_NAME") {
            let name = name.to_lowercase();
            adapters.retain(|a| a.get_info().name.to_lowercase().contains(&name));
            if adapters.is_empty() {
                return Err(Error::Gpu(format!(
                    "no adapter's name contains WGPU_ADAPTER_NAME={name:?}; unset it or pick another"
                )));
            }
        }
        let rank = |a: &wgpu::Adapter| match a.get_info().device_type {
            wgpu::DeviceType::DiscreteGpu => 0,
            wgpu::DeviceType::IntegratedGpu => 1,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 3,
            wgpu::DeviceType::Cpu => 4,
        };
        adapters.sort_by_key(rank);
        if choice == AdapterChoice::HardwareOnly {
            adapters.retain(|a| rank(a) <= 1);
        }
        let Some(adapter) = adapters.into_iter().next() else {
            return Err(Error::Gpu(match choice {
                AdapterChoice::Any => "no GPU adapter found (install a Vulkan driver, e.g. Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1), or use --backend cpu".into(),
                AdapterChoice::HardwareOnly => "no discrete or integrated GPU found".into(),
            }));
        };
        let info = adapter.get_info();
        let limits = adapter.limits();
        let desc = wgpu::DeviceDescriptor {
            label: Some("llnf-track"),
            required_features: wgpu::Features::empty(),
            required_limits: wgpu::Limits {
                max_storage_buffers_per_shader_stage: 6,
                ..wgpu::Limits::downlevel_defaults()
            }
            .using_resolution(limits.clone()),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))
            .map_err(|e| gpu_err(&format!("cannot open the device on {}", info.name), e))?;
        let lost = Arc::new(AtomicBool::new(false));
        let lost_flag = lost.clone();
        device
            .set_device_lost_callback(move |_reason, _msg| lost_flag.store(true, Ordering::SeqCst));
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("llnf kernels"),
            source: wgpu::ShaderSource::Wgsl(SHADER_SOURCE.into()),
        });
        let storage = |binding: u32, read_only: bool| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("llnf bindings"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1, true),
                storage(2, true),
                storage(3, true),
                storage(4, true),
                storage(5, false),
                storage(6, false),
            ],
        });
        let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("llnf"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let mut creations = 0usize;
        let mut pipeline = |entry: &str| {
            creations += 1;
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        let features_pipeline = pipeline("features_main");
        let llnf_pipeline = pipeline("llnf_main");
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err(
                "the WGSL kernels failed to compile (a bug: please report it)",
                e,
            ));
        }
        let caps = Caps {
            pixels: 256 * 256,
            points: 4096,
            targets: 16,
            rules: 256,
        };
        let bufs = Self::make_buffers(&device, caps, &mut creations);
        let bind_group = Self::make_bind_group(&device, &layout, &bufs, &mut creations);
        let max_storage = limits.max_storage_buffer_binding_size;
        Ok(GpuContext {
            device,
            queue,
            info,
            layout,
            features_pipeline,
            llnf_pipeline,
            caps,
            bufs,
            bind_group,
            creations,
            map_state: Arc::new(AtomicU8::new(MAP_IDLE)),
            lost,
            max_storage,
            pixel_data: Vec::new(),
            point_data: Vec::new(),
            target_data: Vec::new(),
            rule_data: Vec::new(),
        })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// How many buffers, bind groups and pipelines this context has created so far.
    pub fn creations(&self) -> usize {
        self.creations
    }

    /// Every buffer of the context, each created through `buffer`, which counts it.
    fn make_buffers(device: &wgpu::Device, c: Caps, count: &mut usize) -> Buffers {
        let mut buffer = |label: &str, bytes: u64, usage: wgpu::BufferUsages| {
            *count += 1;
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let out_bytes = c.points * FEAT_DIM as u64 * 4;
        Buffers {
            globals: buffer(
                "globals",
                std::mem::size_of::<GpuGlobals>() as u64,
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            ),
            pixels: buffer("pixels", c.pixels * 4, storage),
            points: buffer("points", c.points * 16, storage),
            targets: buffer(
                "targets",
                c.targets * std::mem::size_of::<GpuTarget>() as u64,
                storage,
            ),
            rules: buffer(
                "rules",
                c.rules * std::mem::size_of::<GpuRule>() as u64,
                storage,
            ),
            feats: buffer("feats", out_bytes, storage | wgpu::BufferUsages::COPY_SRC),
            ys: buffer("ys", c.points * 4, storage | wgpu::BufferUsages::COPY_SRC),
            staging: buffer(
                "staging",
                out_bytes,
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
        }
    }

    /// The bind group over `b` (counted).
    fn make_bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        b: &Buffers,
        count: &mut usize,
    ) -> wgpu::BindGroup {
        *count += 1;
        fn e(binding: u32, buf: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
            wgpu::BindGroupEntry {
                binding,
                resource: buf.as_entire_binding(),
            }
        }
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("llnf bind group"),
            layout,
            entries: &[
                e(0, &b.globals),
                e(1, &b.pixels),
                e(2, &b.points),
                e(3, &b.targets),
                e(4, &b.rules),
                e(5, &b.feats),
                e(6, &b.ys),
            ],
        })
    }

    /// Grow the buffers (doubling) when `need` exceeds the capacity; rebinds once.
    fn ensure(&mut self, need: Caps) -> Result<()> {
        let grow = |have: u64, want: u64| {
            if want <= have {
                have
            } else {
                want.next_power_of_two().max(have * 2)
            }
        };
        let caps = Caps {
            pixels: grow(self.caps.pixels, need.pixels),
            points: grow(self.caps.points, need.points),
            targets: grow(self.caps.targets, need.targets),
            rules: grow(self.caps.rules, need.rules),
        };
        if caps == self.caps {
            return Ok(());
        }
        let biggest = (caps.pixels * 4).max(caps.points * FEAT_DIM as u64 * 4);
        if biggest > self.max_storage {
            return Err(Error::Gpu(format!(
                "a batch needs a {biggest}-byte storage buffer, above this adapter's limit of {} bytes: use fewer points or targets per call",
                self.max_storage
            )));
        }
        self.bufs = Self::make_buffers(&self.device, caps, &mut self.creations);
        self.bind_group =
            Self::make_bind_group(&self.device, &self.layout, &self.bufs, &mut self.creations);
        self.caps = caps;
        Ok(())
    }

    /// Pack the items: crops, points with their target index, targets, rules.
    fn pack(&mut self, items: &[BatchItem]) -> Result<()> {
        self.pixel_data.clear();
        self.point_data.clear();
        self.target_data.clear();
        self.rule_data.clear();
        for (ti, it) in items.iter().enumerate() {
            let f = it.frame;
            let d = it.params.radius;
            // the crop: bounding box of the points' windows, clamped to the frame
            let (mut x0, mut y0, mut x1, mut y1) = (u32::MAX, u32::MAX, 0u32, 0u32);
            super::check_points(f, it.points)?;
            for p in it.points {
                x0 = x0.min(p[0].saturating_sub(d));
                y0 = y0.min(p[1].saturating_sub(d));
                x1 = x1.max((p[0] + d).min(f.width - 1));
                y1 = y1.max((p[1] + d).min(f.height - 1));
            }
            if it.points.is_empty() {
                (x0, y0, x1, y1) = (0, 0, 0, 0);
            }
            let (cw, ch) = (x1 - x0 + 1, y1 - y0 + 1);
            let base = self.pixel_data.len() as u32;
            // the colour correction is applied here, on the host, to the same bytes the
            // CPU evaluator maps (crate::colour)
            let lut = it.params.colour.lut();
            for y in y0..=y1 {
                let row = &f.rgb[3 * (y as usize * f.width as usize + x0 as usize)
                    ..3 * (y as usize * f.width as usize + x1 as usize + 1)];
                self.pixel_data.extend(row.chunks_exact(3).map(|c| {
                    let [r, g, b] = map_pixel(lut.as_ref(), [c[0], c[1], c[2]]);
                    r as u32 | (g as u32) << 8 | (b as u32) << 16
                }));
            }
            let rule_base = self.rule_data.len() as u32;
            self.rule_data
                .extend(it.model.rules.iter().map(GpuRule::from_rule));
            self.target_data.push(GpuTarget {
                pixel_base: base,
                crop_x0: x0,
                crop_y0: y0,
                crop_w: cw,
                crop_h: ch,
                frame_w: f.width,
                frame_h: f.height,
                rule_base,
                n_rules: it.model.rules.len() as u32,
                radius: d,
                hue_mode: match it.params.hue {
                    HueMode::Plain => 0,
                    HueMode::Circular => 1,
                },
                _pad: 0,
            });
            self.point_data
                .extend(it.points.iter().map(|p| [p[0], p[1], ti as u32, 0]));
        }
        Ok(())
    }

    /// Upload, dispatch `pipeline`, read back `floats_per_point` floats per point.
    fn run(&mut self, items: &[BatchItem], features: bool, out: &mut Vec<f32>) -> Result<()> {
        out.clear();
        if self.lost.load(Ordering::SeqCst) {
            return Err(Error::Gpu(
                "the GPU device was lost; rerun, or use --backend cpu".into(),
            ));
        }
        self.pack(items)?;
        let n = self.point_data.len() as u64;
        if n == 0 {
            return Ok(());
        }
        self.ensure(Caps {
            pixels: self.pixel_data.len() as u64,
            points: n,
            targets: self.target_data.len() as u64,
            rules: self.rule_data.len().max(1) as u64,
        })?;
        let q = &self.queue;
        q.write_buffer(
            &self.bufs.globals,
            0,
            bytemuck::bytes_of(&GpuGlobals {
                n_points: n as u32,
                _pad: [0; 3],
            }),
        );
        q.write_buffer(&self.bufs.pixels, 0, bytemuck::cast_slice(&self.pixel_data));
        q.write_buffer(&self.bufs.points, 0, bytemuck::cast_slice(&self.point_data));
        q.write_buffer(
            &self.bufs.targets,
            0,
            bytemuck::cast_slice(&self.target_data),
        );
        if !self.rule_data.is_empty() {
            q.write_buffer(&self.bufs.rules, 0, bytemuck::cast_slice(&self.rule_data));
        }
        let groups = (n as u32).div_ceil(WORKGROUP);
        let (gx, gy) = if groups <= 65535 {
            (groups, 1)
        } else {
            (65535, groups.div_ceil(65535))
        };
        let (pipeline, src, per) = if features {
            (&self.features_pipeline, &self.bufs.feats, FEAT_DIM as u64)
        } else {
            (&self.llnf_pipeline, &self.bufs.ys, 1)
        };
        let bytes = n * per * 4;
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("llnf frame"),
            });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("llnf"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        enc.copy_buffer_to_buffer(src, 0, &self.bufs.staging, 0, bytes);
        q.submit(Some(enc.finish()));
        let slice = self.bufs.staging.slice(..bytes);
        self.map_state.store(MAP_PENDING, Ordering::SeqCst);
        let state = self.map_state.clone();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            state.store(
                if r.is_ok() { MAP_DONE } else { MAP_FAILED },
                Ordering::SeqCst,
            );
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(std::time::Duration::from_secs(30)),
            })
            .map_err(|e| gpu_err("waiting for the GPU (device lost or hung)", e))?;
        match self.map_state.load(Ordering::SeqCst) {
            MAP_DONE => {}
            MAP_FAILED => return Err(Error::Gpu("reading results back: mapping the staging buffer failed; rerun, or use --backend cpu".into())),
            _ => return Err(Error::Gpu(
                "the GPU did not finish the readback (device lost?); rerun, or use --backend cpu"
                    .into(),
            )),
        }
        {
            let view = slice
                .get_mapped_range()
                .map_err(|e| gpu_err("reading results back", e))?;
            out.extend_from_slice(bytemuck::cast_slice(&view));
        }
        self.bufs.staging.unmap();
        Ok(())
    }

    /// eq. 3 then eq. 7–9 for many targets in one dispatch. `out` receives the outputs of
    /// every item's points, item after item.
    pub fn evaluate_batch(&mut self, items: &[BatchItem], out: &mut Vec<f32>) -> Result<()> {
        self.run(items, false, out)
    }

    /// eq. 3 for many targets in one dispatch, `FEAT_DIM` floats per point, item after item.
    pub fn features_batch(&mut self, items: &[BatchItem], out: &mut Vec<f32>) -> Result<()> {
        self.run(items, true, out)
    }
}

/// The GPU evaluator of one tracker: a [`GpuContext`] and the model.
pub struct GpuEvaluator {
    ctx: GpuContext,
    model: Llnf,
    scratch: Vec<f32>,
}

impl GpuEvaluator {
    /// Open a device; see [`GpuContext::new`].
    pub fn new(choice: AdapterChoice) -> Result<GpuEvaluator> {
        Ok(GpuEvaluator {
            ctx: GpuContext::new(choice)?,
            model: Llnf::default(),
            scratch: Vec::new(),
        })
    }

    /// The context (for resource counts).
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The context (for batch calls).
    pub fn context_mut(&mut self) -> &mut GpuContext {
        &mut self.ctx
    }
}

impl Evaluator for GpuEvaluator {
    fn backend_name(&self) -> &'static str {
        "gpu"
    }

    fn adapter(&self) -> Option<String> {
        Some(self.ctx.adapter_name())
    }

    fn features(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<Feature>,
    ) -> Result<()> {
        let empty = Llnf::default();
        let item = BatchItem {
            frame,
            points,
            params: *params,
            model: &empty,
        };
        self.ctx.features_batch(&[item], &mut self.scratch)?;
        out.clear();
        out.extend(
            self.scratch
                .chunks_exact(FEAT_DIM)
                .map(|c| std::array::from_fn(|i| c[i])),
        );
        Ok(())
    }

    fn set_model(&mut self, model: &Llnf) -> Result<()> {
        self.model.clone_from(model);
        Ok(())
    }

    fn evaluate(
        &mut self,
        frame: &Frame,
        points: &[Point],
        params: &FeatureParams,
        out: &mut Vec<f32>,
    ) -> Result<()> {
        let item = BatchItem {
            frame,
            points,
            params: *params,
            model: &self.model,
        };
        self.ctx.evaluate_batch(&[item], out)
    }

    fn resource_creations(&self) -> Option<usize> {
        Some(self.ctx.creations())
    }
}
