//! Running a render's dispatches: the scene's buffers bound by the binding table, a few
//! dispatches in flight, each tile dispatched again until none of its pixels is suspended,
//! and every dispatch's output handed to the [`Accumulator`].

use std::borrow::Cow;
use std::collections::VecDeque;
use std::time::Duration;

use super::accumulate::{Accumulator, Counts};
use super::bindings::{self, Resource};
use super::device::Output;
use super::key::ShaderKey;
use super::layout::{Packed, Params, PixelOut};
use super::plan::{Plan, WORKGROUP, Work};
use super::{Fault, GpuRenderer};
use crate::{Error, Image, Result};

/// What the dispatches of a render produced.
pub(super) struct Run {
    pub(super) image: Image,
    pub(super) counts: Counts,
    /// Each pixel's rays, for an adaptive pass (its pixels are samples).
    pub(super) pixel_rays: Option<Vec<u64>>,
    /// Time spent compiling the resumable variant (wgpu and naga).
    pub(super) setup: Duration,
    /// Time the driver spent compiling the pipelines' code ([`GpuRenderer::warm_up`]).
    pub(super) driver: Duration,
    pub(super) dispatches: u64,
}

/// The resources of one dispatch in flight.
struct Slot {
    params: wgpu::Buffer,
    output: Output,
    /// The bindings of a tile's first dispatch (the variant without resume records).
    first: wgpu::BindGroup,
    /// The tile's resume records and the resumable variant's bindings, made when first needed.
    records: Option<(wgpu::Buffer, wgpu::BindGroup)>,
}

/// The scene's buffers, and its top-level acceleration structure on the hardware traversal;
/// an adaptive pass's points.
pub(super) struct SceneBuffers<'a> {
    buffers: Vec<(Resource, wgpu::Buffer)>,
    tlas: Option<&'a wgpu::Tlas>,
    pub(super) points: Option<wgpu::Buffer>,
}

/// One run of dispatches over the tiles of an image: a render's region, or an adaptive pass
/// over points laid out as an image of one sample a pixel ([`crate::adaptive`]).
pub(super) struct Pass {
    /// The pixels to render.
    pub(super) region: crate::Region,
    /// The size to tile, where it is not the scene's image (an adaptive pass).
    pub(super) size: Option<(u32, u32)>,
    /// The parameters every dispatch begins from.
    pub(super) params: Params,
    /// Rays of the render's earlier passes (the ray limit counts them).
    pub(super) rays_before: u64,
}

impl Pass {
    /// The pass of a render of `region` with `p`'s parameters.
    pub(super) fn of(region: crate::Region, p: &Packed) -> Pass {
        Pass {
            region,
            size: None,
            params: p.params,
            rays_before: 0,
        }
    }
}

/// The bytes of `v`, or of one zeroed element when it is empty (a binding may not be empty;
/// the counts in `params` keep it unread).
fn bytes_or_one<T: bytemuck::Pod>(v: &[T]) -> Cow<'_, [u8]> {
    if v.is_empty() {
        Cow::Owned(vec![0; std::mem::size_of::<T>()])
    } else {
        Cow::Borrowed(bytemuck::cast_slice(v))
    }
}

/// Bytes of records of `size` bytes, or one zeroed record when there are none.
fn record_bytes_or_one(bytes: &[u8], size: usize) -> Cow<'_, [u8]> {
    if bytes.is_empty() {
        Cow::Owned(vec![0; size])
    } else {
        Cow::Borrowed(bytes)
    }
}

/// The label and bytes of a scene resource; None for those the renderer makes per dispatch.
fn scene_data(resource: Resource, p: &Packed) -> Option<(&'static str, Cow<'_, [u8]>)> {
    Some(match resource {
        Resource::Materials => ("materials", bytes_or_one(&p.materials)),
        Resource::Lights => ("lights", bytes_or_one(&p.lights)),
        Resource::Primitives(k) => (k.buffer(), record_bytes_or_one(k.bytes(p), k.record_size())),
        Resource::BvhNodes => ("BVH nodes", bytes_or_one(&p.wide)),
        Resource::BvhRefs => ("BVH references", bytes_or_one(&p.refs)),
        Resource::SmoothNormals => ("vertex normals", bytes_or_one(&p.smooth)),
        Resource::Instances => ("instances", bytes_or_one(&p.instances)),
        Resource::Params
        | Resource::Output
        | Resource::Resume
        | Resource::Tlas
        | Resource::Points => return None,
    })
}

/// The pipeline for the tiles' later dispatches, compiled when a pixel first suspends.
#[derive(Default)]
struct Resumable {
    pipeline: Option<wgpu::ComputePipeline>,
    setup: Duration,
    driver: Duration,
}

impl GpuRenderer {
    /// The storage buffers of the scene bindings that `key` declares.
    pub(super) fn scene_buffers<'a>(
        &self,
        p: &Packed,
        key: &ShaderKey,
        tlas: Option<&'a wgpu::Tlas>,
    ) -> Result<SceneBuffers<'a>> {
        let mut buffers = Vec::new();
        for b in bindings::bindings(key) {
            if let Some((label, bytes)) = scene_data(b.resource, p) {
                buffers.push((b.resource, self.storage_bytes(label, &bytes)?));
            }
        }
        Ok(SceneBuffers {
            buffers,
            tlas,
            points: None,
        })
    }

    /// The bind group of `pipeline` (made for `key`) for a dispatch in `slot`, every entry
    /// taken from the binding table.
    fn bind_group(
        &self,
        pipeline: &wgpu::ComputePipeline,
        key: &ShaderKey,
        scene: &SceneBuffers,
        (params, output): (&wgpu::Buffer, &Output),
        records: Option<&wgpu::Buffer>,
    ) -> Result<wgpu::BindGroup> {
        let mut entries = Vec::new();
        for b in bindings::bindings(key) {
            if b.resource == Resource::Tlas {
                let tlas = scene.tlas.ok_or_else(|| {
                    Error::Gpu(format!(
                        "no acceleration structure for binding {}",
                        b.number
                    ))
                })?;
                entries.push(wgpu::BindGroupEntry {
                    binding: b.number,
                    resource: tlas.as_binding(),
                });
                continue;
            }
            let buffer = match b.resource {
                Resource::Params => Some(params),
                Resource::Output => Some(&output.buffer),
                Resource::Resume => records,
                Resource::Points => scene.points.as_ref(),
                r => scene
                    .buffers
                    .iter()
                    .find(|(s, _)| *s == r)
                    .map(|(_, buf)| buf),
            };
            let buffer = buffer.ok_or_else(|| {
                Error::Gpu(format!(
                    "no buffer for binding {} ({:?})",
                    b.number, b.resource
                ))
            })?;
            entries.push(wgpu::BindGroupEntry {
                binding: b.number,
                resource: buffer.as_entire_binding(),
            });
        }
        Ok(self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        }))
    }

    /// The slots of the dispatches in flight: on a GPU two, so that one runs while the
    /// previous one's results are read back and added up; on a CPU adapter (lavapipe) one,
    /// since there the two compete for the same cores (measured: 36 against 33-34 Mrays/s,
    /// Cornell 1024x1024x16).
    fn slots(
        &self,
        pipeline: &wgpu::ComputePipeline,
        key: &ShaderKey,
        scene: &SceneBuffers,
        tile_bytes: u64,
    ) -> Result<Vec<Slot>> {
        let count = if self.info.device_type == wgpu::DeviceType::Cpu {
            1
        } else {
            2
        };
        (0..count)
            .map(|_| {
                let params = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: std::mem::size_of::<Params>() as u64,
                    // Storage, not uniform: see bindings::Resource::Params.
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let output = Output::new(&self.device, "output", tile_bytes);
                // A tile's first dispatch has no resume records: their buffer is made only for
                // a tile that has pixels to resume, since wgpu clears a buffer before its first
                // use (63 MB for a 512x512 tile).
                let first = self.bind_group(pipeline, key, scene, (&params, &output), None)?;
                Ok(Slot {
                    params,
                    output,
                    first,
                    records: None,
                })
            })
            .collect()
    }

    /// Makes `slot`'s resume records and their bind group, compiling the resumable variant
    /// first if no tile has needed it yet.
    fn add_records(
        &self,
        slot: &mut Slot,
        resumable: &mut Resumable,
        (p, key, plan): (&Packed, &ShaderKey, &Plan),
        (scene, params): (&SceneBuffers, &Params),
    ) -> Result<()> {
        // (restart too: the resumable variant always has that code, so one key whatever
        // the first variant's.)
        let key = ShaderKey {
            resumable: true,
            restart: true,
            ..*key
        };
        if resumable.pipeline.is_none() {
            let (pipeline, took) = self.trace_pipeline(&key, p)?;
            resumable.pipeline = Some(pipeline);
            resumable.setup += took;
        }
        let Some(pipeline) = &resumable.pipeline else {
            return Err(Error::Gpu("no resumable pipeline".into()));
        };
        let tile_pixels = plan.tile_w as u64 * plan.tile_h as u64;
        let buffer = self.records_buffer(tile_pixels * plan.record_bytes);
        let outputs = (&slot.params, &slot.output);
        let group = self.bind_group(pipeline, &key, scene, outputs, Some(&buffer))?;
        resumable.driver += self.warm_up(pipeline, &key, &group, (&slot.params, params))?;
        slot.records = Some((buffer, group));
        Ok(())
    }

    /// Writes `work`'s parameters into `slot` and submits its dispatch.
    fn dispatch(
        &self,
        slot: &Slot,
        work: &Work,
        (first, resumable): (&wgpu::ComputePipeline, &Resumable),
        base: &Params,
        plan: &Plan,
    ) -> wgpu::SubmissionIndex {
        let params = Params {
            tile_x: work.x0,
            tile_y: work.y0,
            tile_w: work.w,
            tile_h: work.h,
            sample_start: 0,
            sample_count: base.samples,
            budget: plan.budget,
            resume: work.resume as u32,
            ..*base
        };
        self.queue
            .write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        let groups = [work.w.div_ceil(WORKGROUP[0]), work.h.div_ceil(WORKGROUP[1])];
        match (&slot.records, &resumable.pipeline) {
            (Some((_, group)), Some(second)) if work.records => {
                self.submit(second, group, groups, &slot.output, work.bytes())
            }
            _ => self.submit(first, &slot.first, groups, &slot.output, work.bytes()),
        }
    }

    /// Renders every tile of `pass` of `p` with `pipeline` (made for `key`) and `scene`'s
    /// buffers, reporting progress after each dispatch in camera samples.
    pub(super) fn dispatch_tiles(
        &self,
        (pipeline, p, key): (&wgpu::ComputePipeline, &Packed, &ShaderKey),
        pass: &Pass,
        scene: &SceneBuffers,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Run> {
        let plan = self.plan_packed(p, key, pass.size);
        let checked = self.fault != Some(Fault::UnboundedLoops { checked: false });
        let tile_bytes =
            plan.tile_w as u64 * plan.tile_h as u64 * std::mem::size_of::<PixelOut>() as u64;
        let mut slots = self.slots(pipeline, key, scene, tile_bytes)?;
        self.check("creating the scene's buffers")?;
        let driver = self.warm_up(
            pipeline,
            key,
            &slots[0].first,
            (&slots[0].params, &pass.params),
        )?;
        let mut resumable = Resumable::default();
        let mut acc = Accumulator::for_region(pass.region, pass.params.samples, checked);
        if pass.size.is_some() {
            acc = acc.with_pixel_rays();
        }
        let ray_limit = crate::raytree::max_rays()?.unwrap_or(u64::MAX);
        let mut tiles: VecDeque<Work> = super::plan::tiles_of(pass.region, &plan).into();
        // A tile whose pixels are not all done goes on in its slot, whose output and resume
        // records it needs: `resume[slot]` holds it until then.
        let mut resume: Vec<Option<Work>> = vec![None; slots.len()];
        let mut in_flight: VecDeque<(Work, usize, wgpu::SubmissionIndex)> = VecDeque::new();
        let mut free: Vec<usize> = (0..slots.len()).rev().collect();
        let mut dispatches = 0u64;
        loop {
            while let Some(&s) = free.last() {
                let Some(work) = resume[s].take().or_else(|| tiles.pop_front()) else {
                    break;
                };
                if work.records && slots[s].records.is_none() {
                    let with = (scene, &pass.params);
                    self.add_records(&mut slots[s], &mut resumable, (p, key, &plan), with)?;
                }
                free.pop();
                let pipelines = (pipeline, &resumable);
                let index = self.dispatch(&slots[s], &work, pipelines, &pass.params, &plan);
                dispatches += 1;
                in_flight.push_back((work, s, index));
            }
            let Some((work, s, index)) = in_flight.pop_front() else {
                break;
            };
            let out: Vec<PixelOut> = self.collect(&slots[s].output.staging, work.bytes(), index)?;
            if self.fault == Some(Fault::DeviceLost) {
                self.device.destroy();
            }
            if let Some(stuck) = acc.add(&work, &out, plan.budget)? {
                // Without the restart code the first variant cannot go on: records at once.
                resume[s] = Some(work.resumed(stuck || !key.restart));
            }
            // The backstop of the ray-tree estimate (raytree::check), between dispatches.
            let rays = acc.counts.rays.saturating_add(pass.rays_before);
            if rays > ray_limit {
                return Err(crate::raytree::over_limit(rays, ray_limit));
            }
            free.push(s);
            progress(acc.counts.done.min(acc.total()), acc.total());
        }
        let (image, counts, pixel_rays) = acc.finish()?;
        Ok(Run {
            image,
            counts,
            pixel_rays,
            setup: resumable.setup,
            driver: driver + resumable.driver,
            dispatches,
        })
    }
}
