//! Per call: grow the buffers when a call needs more, pack the frame crops, points,
//! targets and rules, dispatch, and read the outputs back (one submit, one readback).

use super::kernels::{self, Access, BINDINGS, GLOBALS, KernelId, PIXELS, POINTS, RULES, TARGETS};
use super::layout::{Buffers, Caps, Crop, GpuGlobals, GpuRule, GpuTarget};
use super::{BatchItem, GpuContext, WORKGROUP, gpu_err};
use crate::error::{Error, Result};
use crate::features::HueMode;
use std::sync::atomic::Ordering;

// States of the staging buffer's map request.
pub(super) const MAP_IDLE: u8 = 0;
pub(super) const MAP_PENDING: u8 = 1;
pub(super) const MAP_DONE: u8 = 2;
pub(super) const MAP_FAILED: u8 = 3;

impl GpuContext {
    /// Every buffer of the context: one per row of [`BINDINGS`], its size and usage from
    /// the row, and the staging buffer sized for the widest kernel's output; each counted.
    pub(super) fn make_buffers(device: &wgpu::Device, c: Caps, count: &mut usize) -> Buffers {
        let mut buffer = |label: &str, bytes: u64, usage: wgpu::BufferUsages| {
            *count += 1;
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16),
                usage,
                mapped_at_creation: false,
            })
        };
        use wgpu::BufferUsages as U;
        let bound = BINDINGS
            .iter()
            .map(|b| {
                let usage = match b.access {
                    Access::Uniform => U::UNIFORM | U::COPY_DST,
                    Access::Read => U::STORAGE | U::COPY_DST,
                    Access::ReadWrite => U::STORAGE | U::COPY_DST | U::COPY_SRC,
                };
                buffer(b.name, c.bytes(b), usage)
            })
            .collect();
        let widest = kernels::KERNELS.iter().map(|k| k.floats_per_point).max();
        let out_bytes = c.points * widest.unwrap_or(1) as u64 * 4;
        Buffers {
            bound,
            staging: buffer("staging", out_bytes, U::MAP_READ | U::COPY_DST),
        }
    }

    /// The bind group over `b`, one entry per row of [`BINDINGS`] (counted).
    pub(super) fn make_bind_group(
        device: &wgpu::Device,
        layout: &wgpu::BindGroupLayout,
        b: &Buffers,
        count: &mut usize,
    ) -> wgpu::BindGroup {
        *count += 1;
        let entries: Vec<wgpu::BindGroupEntry> = BINDINGS
            .iter()
            .map(|x| wgpu::BindGroupEntry {
                binding: x.index,
                resource: b.by_binding(x.index).as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("llnf bind group"),
            layout,
            entries: &entries,
        })
    }

    /// Grow the buffers (doubling) when `need` exceeds the capacity; rebinds once.
    pub(super) fn ensure(&mut self, need: Caps) -> Result<()> {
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
        let biggest = BINDINGS.iter().map(|b| caps.bytes(b)).max().unwrap_or(0);
        if biggest > self.max_storage {
            return Err(Error::Gpu(format!(
                "a batch needs a {biggest}-byte storage buffer, above this adapter's limit of {} bytes: use fewer points or targets per call",
                self.max_storage
            )));
        }
        log::debug!("GPU buffers grown to {caps:?} (from {:?})", self.caps);
        self.bufs = Self::make_buffers(&self.device, caps, &mut self.creations);
        self.bind_group =
            Self::make_bind_group(&self.device, &self.layout, &self.bufs, &mut self.creations);
        self.caps = caps;
        Ok(())
    }

    /// Pack the items: crops, points with their target index, targets, rules. Items on the
    /// same frame (the same `Frame` in memory: the targets of one video) share one crop, the
    /// bounding box of all their windows, so the frame goes up once.
    pub(super) fn pack(&mut self, items: &[BatchItem]) -> Result<()> {
        self.pixel_data.clear();
        self.point_data.clear();
        self.target_data.clear();
        self.rule_data.clear();
        self.plan_crops(items)?;
        self.pack_crops(items);
        self.pack_targets(items);
        Ok(())
    }

    /// The frames of the batch (by address) and the union of their items' windows: one
    /// [`Crop`] per frame in `crops`, each item's crop index in `frame_of`.
    fn plan_crops(&mut self, items: &[BatchItem]) -> Result<()> {
        self.crops.clear();
        let mut frame_of = std::mem::take(&mut self.frame_of);
        frame_of.clear();
        for it in items {
            let f = it.frame;
            crate::evaluator::check_points(f, it.points)?;
            let same = |c: &Crop| std::ptr::eq(items[c.item].frame, f);
            let g = match self.crops.iter().position(same) {
                Some(g) => g,
                None => {
                    self.crops.push(Crop {
                        item: frame_of.len(),
                        x0: u32::MAX,
                        y0: u32::MAX,
                        x1: 0,
                        y1: 0,
                        base: 0,
                    });
                    self.crops.len() - 1
                }
            };
            frame_of.push(g);
            let c = &mut self.crops[g];
            let d = it.params.radius;
            for p in it.points {
                c.x0 = c.x0.min(p[0].saturating_sub(d));
                c.y0 = c.y0.min(p[1].saturating_sub(d));
                c.x1 = c.x1.max((p[0] + d).min(f.width - 1));
                c.y1 = c.y1.max((p[1] + d).min(f.height - 1));
            }
        }
        self.frame_of = frame_of;
        Ok(())
    }

    /// Every crop's pixels into `pixel_data`, one `u32` per pixel (r | g << 8 | b << 16).
    fn pack_crops(&mut self, items: &[BatchItem]) {
        for c in self.crops.iter_mut() {
            if c.x0 > c.x1 || c.y0 > c.y1 {
                // no points on this frame: a one-pixel crop keeps the indices valid
                (c.x0, c.y0, c.x1, c.y1) = (0, 0, 0, 0);
            }
            c.base = self.pixel_data.len() as u32;
            let f = items[c.item].frame;
            for y in c.y0..=c.y1 {
                let row = &f.rgb[3 * (y as usize * f.width as usize + c.x0 as usize)
                    ..3 * (y as usize * f.width as usize + c.x1 as usize + 1)];
                self.pixel_data.extend(
                    row.chunks_exact(3)
                        .map(|p| p[0] as u32 | (p[1] as u32) << 8 | (p[2] as u32) << 16),
                );
            }
        }
    }

    /// Each item's rules, target record and points.
    fn pack_targets(&mut self, items: &[BatchItem]) {
        for (ti, it) in items.iter().enumerate() {
            let c = &self.crops[self.frame_of[ti]];
            let rule_base = self.rule_data.len() as u32;
            self.rule_data
                .extend(it.model.rules.iter().map(GpuRule::from_rule));
            self.target_data.push(GpuTarget {
                pixel_base: c.base,
                crop_x0: c.x0,
                crop_y0: c.y0,
                crop_w: c.x1 - c.x0 + 1,
                crop_h: c.y1 - c.y0 + 1,
                frame_w: it.frame.width,
                frame_h: it.frame.height,
                rule_base,
                n_rules: it.model.rules.len() as u32,
                radius: it.params.radius,
                hue_mode: match it.params.hue {
                    HueMode::Plain => 0,
                    HueMode::Circular => 1,
                },
                circular_hue: it.model.circular_hue as u32,
            });
            self.point_data
                .extend(it.points.iter().map(|p| [p[0], p[1], ti as u32, 0]));
        }
    }

    /// Write the packed data of `n` points to the buffers (queued for the next submit).
    fn upload(&self, n: u64) {
        let q = &self.queue;
        q.write_buffer(
            self.bufs.by_binding(GLOBALS),
            0,
            bytemuck::bytes_of(&GpuGlobals {
                n_points: n as u32,
                _pad: [0; 3],
            }),
        );
        q.write_buffer(
            self.bufs.by_binding(PIXELS),
            0,
            bytemuck::cast_slice(&self.pixel_data),
        );
        q.write_buffer(
            self.bufs.by_binding(POINTS),
            0,
            bytemuck::cast_slice(&self.point_data),
        );
        q.write_buffer(
            self.bufs.by_binding(TARGETS),
            0,
            bytemuck::cast_slice(&self.target_data),
        );
        if !self.rule_data.is_empty() {
            q.write_buffer(
                self.bufs.by_binding(RULES),
                0,
                bytemuck::cast_slice(&self.rule_data),
            );
        }
    }

    /// Upload, dispatch `kernel`, read back its output (`floats_per_point` floats per point).
    pub(super) fn run(
        &mut self,
        items: &[BatchItem],
        kernel: KernelId,
        out: &mut Vec<f32>,
    ) -> Result<()> {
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
        self.upload(n);
        let groups = (n as u32).div_ceil(WORKGROUP);
        let (gx, gy) = if groups <= 65535 {
            (groups, 1)
        } else {
            (65535, groups.div_ceil(65535))
        };
        let k = kernel.kernel();
        let pipeline = &self.pipelines[kernel as usize];
        let src = self.bufs.by_binding(k.output);
        let per = k.floats_per_point as u64;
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
        self.queue.submit(Some(enc.finish()));
        self.read_back(bytes, out)
    }

    /// Map the first `bytes` of the staging buffer, wait for the GPU, copy them to `out`.
    fn read_back(&mut self, bytes: u64, out: &mut Vec<f32>) -> Result<()> {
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
}
