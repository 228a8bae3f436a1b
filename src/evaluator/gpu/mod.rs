//! The GPU evaluator: the kernels of the table [`KERNELS`] (`shaders/features.wgsl`,
//! `shaders/llnf.wgsl`, with `shaders/common.wgsl` before them) on wgpu compute. How to add
//! a kernel, the CPU/GPU contract and the buffers: docs/gpu.md.
//!
//! One [`GpuContext`] owns instance, adapter, device, queue, every pipeline, the bind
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
use crate::error::{Error, Result};
use crate::features::{FEAT_DIM, Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::Llnf;
use dispatch::MAP_IDLE;
use layout::{Buffers, Caps, GpuRule, GpuTarget};

mod dispatch;
mod kernels;
mod layout;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

pub use kernels::{
    Access, BINDINGS, Binding, COMMON_FILE, Count, KERNELS, Kernel, KernelId, shader_source,
};

/// Invocations per workgroup: `WORKGROUP` of `shaders/common.wgsl` (tests/shaders.rs reads it
/// from the source and compares).
pub const WORKGROUP: u32 = 64;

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

/// Device, pipelines and buffers, created once and reused for every call.
pub struct GpuContext {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    layout: wgpu::BindGroupLayout,
    /// One per row of [`KERNELS`], in [`KernelId`] order.
    pipelines: Vec<wgpu::ComputePipeline>,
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
    crops: Vec<layout::Crop>,
    frame_of: Vec<usize>,
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("{what}: {e}"))
}

impl GpuContext {
    /// Find an adapter (honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`), create the device,
    /// compile the kernels of [`KERNELS`], and allocate buffers for a first capacity.
    pub fn new(choice: AdapterChoice) -> Result<GpuContext> {
        let adapter = pick_adapter(choice)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let (device, queue, lost) = open_device(&adapter, &info)?;
        let mut creations = 0usize;
        let (layout, pipelines) = make_pipelines(&device, &mut creations)?;
        let caps = Caps {
            pixels: 256 * 256,
            points: 4096,
            targets: 16,
            rules: 256,
        };
        let bufs = Self::make_buffers(&device, caps, &mut creations);
        let bind_group = Self::make_bind_group(&device, &layout, &bufs, &mut creations);
        log::debug!(
            "GPU adapter {} ({:?}, {:?}): {} kernel(s), buffers for {} points",
            info.name,
            info.backend,
            info.device_type,
            pipelines.len(),
            caps.points
        );
        Ok(GpuContext {
            device,
            queue,
            info,
            layout,
            pipelines,
            caps,
            bufs,
            bind_group,
            creations,
            map_state: Arc::new(AtomicU8::new(MAP_IDLE)),
            lost,
            max_storage: limits.max_storage_buffer_binding_size,
            pixel_data: Vec::new(),
            point_data: Vec::new(),
            target_data: Vec::new(),
            rule_data: Vec::new(),
            crops: Vec::new(),
            frame_of: Vec::new(),
        })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// The 32-bit words the last call uploaded to the pixel buffer: the crops (one per
    /// distinct frame of the batch).
    pub fn last_upload_words(&self) -> usize {
        self.pixel_data.len()
    }

    /// How many buffers, bind groups and pipelines this context has created so far.
    pub fn creations(&self) -> usize {
        self.creations
    }

    /// eq. 3 then eq. 7–9 for many targets in one dispatch. `out` receives the outputs of
    /// every item's points, item after item.
    pub fn evaluate_batch(&mut self, items: &[BatchItem], out: &mut Vec<f32>) -> Result<()> {
        self.run(items, KernelId::Llnf, out)
    }

    /// eq. 3 for many targets in one dispatch, `FEAT_DIM` floats per point, item after item.
    pub fn features_batch(&mut self, items: &[BatchItem], out: &mut Vec<f32>) -> Result<()> {
        self.run(items, KernelId::Features, out)
    }
}

/// The adapter `choice` allows, the best first: discrete, integrated, virtual, other, CPU.
fn pick_adapter(choice: AdapterChoice) -> Result<wgpu::Adapter> {
    // WGPU_BACKEND decides when set; else the primary backends (Vulkan, Metal, DX12) and
    // GL only where they have no adapter at all and any adapter will do: GL's EGL loader
    // is then never opened when Vulkan settles the choice (its exit-time destructor raced
    // worker threads: aborts at exit)
    let enumerate = |backends: wgpu::Backends| {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        pollster::block_on(instance.enumerate_adapters(backends))
    };
    let mut adapters = match wgpu::Backends::from_env() {
        Some(b) => enumerate(b),
        None => {
            let primary = enumerate(wgpu::Backends::PRIMARY);
            if primary.is_empty() && choice == AdapterChoice::Any {
                enumerate(wgpu::Backends::GL)
            } else {
                primary
            }
        }
    };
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
    adapters.into_iter().next().ok_or_else(|| {
        Error::Gpu(match choice {
            AdapterChoice::Any => "no GPU adapter found (install a Vulkan driver, e.g. Mesa's lavapipe: apt-get install mesa-vulkan-drivers libvulkan1), or use --backend cpu".into(),
            AdapterChoice::HardwareOnly => "no discrete or integrated GPU found".into(),
        })
    })
}

/// The device and queue on `adapter`, and the flag its device-lost callback sets.
fn open_device(
    adapter: &wgpu::Adapter,
    info: &wgpu::AdapterInfo,
) -> Result<(wgpu::Device, wgpu::Queue, Arc<AtomicBool>)> {
    let desc = wgpu::DeviceDescriptor {
        label: Some("llnf-track"),
        required_features: wgpu::Features::empty(),
        required_limits: wgpu::Limits {
            max_storage_buffers_per_shader_stage: BINDINGS
                .iter()
                .filter(|b| b.access != Access::Uniform)
                .count() as u32,
            ..wgpu::Limits::downlevel_defaults()
        }
        .using_resolution(adapter.limits()),
        ..Default::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc))
        .map_err(|e| gpu_err(&format!("cannot open the device on {}", info.name), e))?;
    let lost = Arc::new(AtomicBool::new(false));
    let lost_flag = lost.clone();
    device.set_device_lost_callback(move |_reason, _msg| lost_flag.store(true, Ordering::SeqCst));
    Ok((device, queue, lost))
}

/// The bind group layout of [`BINDINGS`] and one pipeline per row of [`KERNELS`], from the
/// one module [`shader_source`] (each pipeline counted in `creations`).
fn make_pipelines(
    device: &wgpu::Device,
    creations: &mut usize,
) -> Result<(wgpu::BindGroupLayout, Vec<wgpu::ComputePipeline>)> {
    let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("llnf kernels"),
        source: wgpu::ShaderSource::Wgsl(shader_source().into()),
    });
    let entries: Vec<wgpu::BindGroupLayoutEntry> = BINDINGS
        .iter()
        .map(|b| wgpu::BindGroupLayoutEntry {
            binding: b.index,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty: match b.access {
                    Access::Uniform => wgpu::BufferBindingType::Uniform,
                    Access::Read => wgpu::BufferBindingType::Storage { read_only: true },
                    Access::ReadWrite => wgpu::BufferBindingType::Storage { read_only: false },
                },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("llnf bindings"),
        entries: &entries,
    });
    let pl = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("llnf"),
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipelines = KERNELS
        .iter()
        .map(|k| {
            *creations += 1;
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(k.entry),
                layout: Some(&pl),
                module: &module,
                entry_point: Some(k.entry),
                compilation_options: Default::default(),
                cache: None,
            })
        })
        .collect();
    if let Some(e) = pollster::block_on(scope.pop()) {
        return Err(gpu_err(
            "the WGSL kernels failed to compile (a bug: please report it)",
            e,
        ));
    }
    Ok((layout, pipelines))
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
