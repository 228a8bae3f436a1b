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
use crate::error::{Error, Result};
use crate::features::{FEAT_DIM, Feature, FeatureParams};
use crate::frame::Frame;
use crate::geometry::Point;
use crate::model::llnf::Llnf;
use dispatch::MAP_IDLE;
use layout::{Buffers, Caps, GpuRule, GpuTarget};

mod dispatch;
mod layout;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// The WGSL module: common bindings + features kernel + LLNF kernel.
pub const SHADER_SOURCE: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    "\n",
    include_str!("../../../shaders/features.wgsl"),
    "\n",
    include_str!("../../../shaders/llnf.wgsl")
);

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
    crops: Vec<layout::Crop>,
    frame_of: Vec<usize>,
}

fn gpu_err(what: &str, e: impl std::fmt::Display) -> Error {
    Error::Gpu(format!("{what}: {e}"))
}

impl GpuContext {
    /// Find an adapter (honouring `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`), create the device,
    /// compile the shaders, and allocate buffers for a first capacity.
    pub fn new(choice: AdapterChoice) -> Result<GpuContext> {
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
            crops: Vec::new(),
            frame_of: Vec::new(),
        })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// The 32-bit words the last call uploaded to the pixel buffer: the crops (one per
    /// distinct frame of the batch) and the colour tables.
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
