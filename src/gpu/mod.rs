//! The GPU host: adapter and device (created once), buffers packed from the scene, a pipeline
//! cache keyed by the shader specialisation, tiled dispatch and readback.

pub mod bake;
pub mod budget;
pub mod layout;
pub mod shader;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use wgpu::util::DeviceExt;

use crate::{Error, Image, RenderStats, Result, Scene};
use layout::{Packed, Params};
pub use shader::{ShaderChoice, ShaderKey};

/// The work one dispatch may do, in estimated shader loop iterations (pixels x samples x
/// iterations per sample). On lavapipe with 2 cores that is about 0.1 s (measured: the baked
/// Cornell box runs 3e8 of them a second): far from any driver watchdog, often enough to move
/// a progress bar, and long enough that the per-dispatch overhead is small.
pub const WORK_PER_DISPATCH: u64 = 1 << 25;

/// See [`GpuRenderer::loop_cap`].
pub const LLVMPIPE_LOOP_CAP: u32 = 65535;

/// How a render is cut into dispatches: tiles of pixels, each dispatched until every pixel has
/// traced all its samples, and the loop budget of one invocation per dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Tile width in pixels.
    pub tile_w: u32,
    /// Tile height in pixels.
    pub tile_h: u32,
    /// What one invocation may spend on loop iterations in one dispatch ([`budget`]); one that
    /// needs more saves its state and goes on in the tile's next dispatch.
    pub budget: u32,
    /// The adapter's loop cap, if it has one ([`GpuRenderer::loop_cap`]).
    pub loop_cap: Option<u32>,
    /// Invocations that share the loop cap (one SIMD vector), where there is a cap.
    pub lanes: u32,
    /// Bytes of one pixel's resume record.
    pub record_bytes: u64,
    /// The fault WHITTED_FAULT asks to inject, read once per render.
    pub fault: Option<Fault>,
}

/// Faults injected for tests through the WHITTED_FAULT environment variable (README, "Bad
/// input").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// `device-lost`: the device is destroyed after the first dispatch.
    DeviceLost,
    /// `unbounded-loops`: no loop budget, which brings back what it prevents (rays lost under
    /// llvmpipe's loop cap), and the self-check that then fails the render;
    /// `unbounded-loops-unchecked`: the same without the self-check, which writes the image
    /// with rays missing as releases before the budget did. The negative controls of the tests
    /// that rely on the budget and on the check.
    UnboundedLoops {
        /// The self-check stays on.
        checked: bool,
    },
}

impl Fault {
    /// The fault WHITTED_FAULT names (none when it is unset or empty); any other value is an
    /// error, so that a misspelt fault is not a test that silently injects nothing.
    pub fn from_env() -> Result<Option<Fault>> {
        let Some(v) = std::env::var_os("WHITTED_FAULT") else {
            return Ok(None);
        };
        match v.to_str() {
            Some("") => Ok(None),
            Some("device-lost") => Ok(Some(Fault::DeviceLost)),
            Some("unbounded-loops") => Ok(Some(Fault::UnboundedLoops { checked: true })),
            Some("unbounded-loops-unchecked") => Ok(Some(Fault::UnboundedLoops { checked: false })),
            _ => Err(Error::Invalid(format!(
                "WHITTED_FAULT={}: expected device-lost, unbounded-loops or unbounded-loops-unchecked",
                crate::escape(&v.to_string_lossy(), 60)
            ))),
        }
    }
}

/// A generous guess of the loop iterations one sample costs (every ray tests every object,
/// every light casts a shadow ray that tests every object), used to size tiles so that one
/// dispatch takes about [`WORK_PER_DISPATCH`].
fn loops_per_sample(p: &Packed, key: &ShaderKey) -> u64 {
    // Baked shaders test their objects in straight-line code, without a loop; a BVH visits
    // about two nodes per level and a few leaves.
    let objects = if key.baked.is_some() {
        0
    } else if key.bvh.is_some() {
        p.planes.len() as u64 + 4 * p.wide_depth as u64 + 16
    } else {
        (p.spheres.len() + p.planes.len() + p.triangles.len()) as u64
    };
    let lights = p.lights.len() as u64;
    let per_ray = 1 + objects + lights * (1 + objects);
    let depth = p.params.max_depth as u64;
    let rays = match (key.secondary, key.fresnel) {
        (false, _) => 1,
        (true, false) => depth + 1,
        (true, true) => 2 * (depth + 1),
    };
    8 + rays * per_ray
}

/// The most bytes of resume records one dispatch binds: tiles of heavy scenes (deep fresnel
/// stacks, deep BVHs) shrink to keep to it.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// Workgroup size of the trace entry point (composed into trace.wgsl as WG_X, WG_Y).
pub const WORKGROUP: [u32; 2] = [8, 8];

/// A GPU device that renders any number of scenes; create it once and reuse it.
///
/// ```no_run
/// // no_run: the doctest binary cannot count on a GPU adapter; tests/parity.rs runs this on
/// // lavapipe and fails loudly when no adapter is found.
/// let gpu = whitted::gpu::GpuRenderer::new()?;
/// println!("{}", gpu.adapter_summary());
/// let scene = whitted::Scene::builtin("cornell")?;
/// let (image, stats) = gpu.render(&scene)?;
/// image.save("cornell.png")?;
/// println!("{:.2} Mrays/s", stats.mrays_per_s());
/// # Ok::<(), whitted::Error>(())
/// ```
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    pipelines: Mutex<HashMap<ShaderKey, wgpu::ComputePipeline>>,
    samples_pipeline: Mutex<Option<wgpu::ComputePipeline>>,
    /// Errors wgpu reports outside an error scope (it would panic by default).
    errors: Arc<Mutex<Vec<String>>>,
    /// Set when the device is lost (driver reset, out of memory).
    lost: Arc<Mutex<Option<String>>>,
    /// A loop budget chosen by [`GpuRenderer::with_loop_budget`] instead of the plan's.
    budget_override: Option<u32>,
}

impl GpuRenderer {
    /// Opens a GPU following wgpu's environment conventions: `WGPU_BACKEND` (e.g. `vulkan`)
    /// picks the backends, `WGPU_ADAPTER_NAME` a substring of the adapter's name, and
    /// `WGPU_POWER_PREF` (`low` / `high`) the preference otherwise.
    pub fn new() -> Result<GpuRenderer> {
        GpuRenderer::with_limits(|limits| limits)
    }

    /// Like [`GpuRenderer::new`], with the device's limits chosen by `adjust` from everything
    /// the adapter offers (say, to try how a smaller GPU would refuse a large scene).
    pub fn with_limits(adjust: impl FnOnce(wgpu::Limits) -> wgpu::Limits) -> Result<GpuRenderer> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        let adapter = pollster::block_on(pick_adapter(&instance))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("whitted"),
            required_features: wgpu::Features::empty(),
            // Everything the adapter offers: large scenes need its full storage-buffer size.
            required_limits: adjust(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("could not open the device of {}: {e}", info.name)))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            if let Ok(mut v) = sink.lock() {
                v.push(e.to_string());
            }
        }));
        let lost = Arc::new(Mutex::new(None));
        let flag = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut l) = flag.lock() {
                *l = Some(format!("{reason:?}: {message}"));
            }
        });
        Ok(GpuRenderer {
            device,
            queue,
            info,
            pipelines: Mutex::new(HashMap::new()),
            samples_pipeline: Mutex::new(None),
            errors,
            lost,
            budget_override: None,
        })
    }

    /// This renderer with every invocation's loop budget per dispatch set to `budget` (raised
    /// to the least that lets every state make progress) instead of what the adapter's loop
    /// cap allows: a small one makes every pixel suspend and resume many times, which must not
    /// change the image (tests/loop_budget.rs).
    pub fn with_loop_budget(mut self, budget: u32) -> GpuRenderer {
        self.budget_override = Some(budget);
        self
    }

    /// The adapter's name, backend and driver.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// One line naming the adapter, its backend and driver, e.g.
    /// `llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, llvmpipe Mesa 22.3.6 (LLVM 15.0.6)`.
    pub fn adapter_summary(&self) -> String {
        let i = &self.info;
        format!(
            "{}, {:?}, {} {}",
            i.name, i.backend, i.driver, i.driver_info
        )
    }

    /// The device's limits (what [`GpuRenderer::render`] checks a scene against).
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Renders `scene` on the GPU.
    pub fn render(&self, scene: &Scene) -> Result<(Image, RenderStats)> {
        self.render_with_progress(scene, &|_, _| {})
    }

    /// Like [`GpuRenderer::render`], calling `progress(done, total)` after each dispatch, in
    /// camera samples (pixels times samples per pixel).
    pub fn render_with_progress(
        &self,
        scene: &Scene,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Image, RenderStats)> {
        self.render_with(scene, ShaderChoice::Auto, progress)
    }

    /// Renders with a chosen shader variant (see [`ShaderChoice`]), reporting progress as
    /// [`GpuRenderer::render_with_progress`] does.
    pub fn render_with(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Image, RenderStats)> {
        let start = Instant::now();
        // The ray tree is judged before the scene is packed: a refused render of a large mesh
        // then costs no packing (2.4 s for 1e6 triangles). pack validates again, in O(objects).
        scene.validate()?;
        crate::raytree::check(scene, None)?;
        let packed = layout::pack(scene)?;
        let build = start.elapsed();
        let key = ShaderKey::choose(&packed, choice);
        let setup_start = Instant::now();
        let pipeline = self.trace_pipeline(&key, &packed)?;
        let setup = setup_start.elapsed();
        let run = self.dispatch_tiles(&pipeline, &packed, &key, progress)?;
        Ok((
            run.image,
            RenderStats {
                rays: run.rays,
                elapsed: start.elapsed(),
                setup: setup + run.setup,
                build,
                dispatches: run.dispatches,
                loops: run.loops,
                nodes: run.nodes,
                prims: run.prims,
            },
        ))
    }

    fn check(&self, what: &str) -> Result<()> {
        if let Some(reason) = self.lost.lock().ok().and_then(|l| l.clone()) {
            return Err(Error::Gpu(format!(
                "the GPU device was lost during {what} ({reason})"
            )));
        }
        let errors: Vec<String> = self
            .errors
            .lock()
            .map(|mut e| std::mem::take(&mut *e))
            .unwrap_or_default();
        if let Some(first) = errors.first() {
            return Err(Error::Gpu(format!(
                "{what} failed: {}",
                first.lines().collect::<Vec<_>>().join(" ")
            )));
        }
        Ok(())
    }

    fn compile(&self, label: &str, source: String) -> Result<wgpu::ComputePipeline> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = trusted_module(
            &self.device,
            wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            },
        );
        let pipeline = self
            .device
            .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(label),
                layout: None,
                module: &module,
                entry_point: Some("main"),
                compilation_options: Default::default(),
                cache: None,
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "compiling the {label} shader failed: {e}"
            )));
        }
        self.check("shader compilation")?;
        Ok(pipeline)
    }

    fn trace_pipeline(&self, key: &ShaderKey, packed: &Packed) -> Result<wgpu::ComputePipeline> {
        if let Some(p) = self.pipelines.lock().ok().and_then(|m| m.get(key).cloned()) {
            return Ok(p);
        }
        let composed = shader::compose_trace(key, Some(packed)).map_err(Error::Gpu)?;
        let pipeline = self
            .compile("trace", composed.source.clone())
            .map_err(|e| match shader::locate_error(&composed) {
                Some(at) => Error::Gpu(format!("{e} (first error at {at})")),
                None => e,
            })?;
        if let Ok(mut m) = self.pipelines.lock() {
            m.insert(*key, pipeline.clone());
        }
        Ok(pipeline)
    }

    fn storage<T: bytemuck::Pod>(&self, label: &str, data: &[T]) -> Result<wgpu::Buffer> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        let limits = self.device.limits();
        if bytes.len() as u64 > limits.max_storage_buffer_binding_size
            || bytes.len() as u64 > limits.max_buffer_size
        {
            return Err(Error::Limits(format!(
                "the scene's {label} take {} bytes, more than this GPU's storage-buffer limit of {} bytes ({})",
                bytes.len(),
                limits
                    .max_storage_buffer_binding_size
                    .min(limits.max_buffer_size),
                self.info.name
            )));
        }
        Ok(self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents: bytes,
                usage: wgpu::BufferUsages::STORAGE,
            }))
    }

    /// How renders of `scene` are cut into dispatches on this adapter.
    pub fn plan(&self, scene: &Scene, choice: ShaderChoice) -> Result<Plan> {
        let packed = layout::pack(scene)?;
        self.plan_packed(&packed, &ShaderKey::choose(&packed, choice))
    }

    fn plan_packed(&self, p: &Packed, key: &ShaderKey) -> Result<Plan> {
        let loop_cap = self.loop_cap();
        let lanes = budget::llvmpipe_lanes(&self.info.name);
        let fault = Fault::from_env()?;
        let lane_budget = match (fault, self.budget_override, loop_cap) {
            (Some(Fault::UnboundedLoops { .. }), _, _) => u32::MAX,
            // A chosen budget, never above what the adapter's cap allows.
            (_, Some(b), Some(cap)) => b.min(budget::lane_budget(key, cap, lanes)),
            (_, Some(b), None) => b,
            (_, None, Some(cap)) => budget::lane_budget(key, cap, lanes),
            (_, None, None) => budget::UNCAPPED_BUDGET,
        }
        // Enough for any state to get one step further, so that every dispatch of a tile
        // makes progress.
        .max(budget::min_budget(key, p.params.samples));
        let per_pixel = p.params.samples as u64 * loops_per_sample(p, key);
        let (mut tile_w, mut tile_h) = tile_size(p.params.width, p.params.height, per_pixel);
        // The tile's output and resume records must fit the device's largest storage binding,
        // and the records MAX_RECORD_BYTES.
        let record_bytes = budget::resume_record_bytes(key);
        let limits = self.device.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let out_bytes = std::mem::size_of::<layout::PixelOut>() as u64;
        let max_pixels = (binding / out_bytes)
            .min(binding / record_bytes)
            .min(MAX_RECORD_BYTES / record_bytes)
            .max(1);
        while tile_w as u64 * tile_h as u64 > max_pixels {
            if tile_h > 1 {
                tile_h = tile_h.div_ceil(2);
            } else {
                tile_w = tile_w.div_ceil(2);
            }
        }
        Ok(Plan {
            tile_w,
            tile_h,
            budget: lane_budget,
            loop_cap,
            lanes,
            record_bytes,
            fault,
        })
    }

    /// The number of loop iterations after which this adapter's driver silently ends a shader
    /// invocation's loops, if it has such a cap.
    ///
    /// llvmpipe, the CPU driver behind Mesa's lavapipe, stops every loop of a SIMD vector of
    /// invocations once all its loops together have run 65535 iterations
    /// (LP_MAX_TGSI_LOOP_ITERATIONS, one counter for every loop of a shader): the image simply
    /// comes out darker. The loop budget ([`budget`]) keeps every vector under half of it.
    pub fn loop_cap(&self) -> Option<u32> {
        let i = &self.info;
        (i.driver.to_lowercase().contains("llvmpipe") || i.name.to_lowercase().contains("llvmpipe"))
            .then_some(LLVMPIPE_LOOP_CAP)
    }

    fn dispatch_tiles(
        &self,
        pipeline: &wgpu::ComputePipeline,
        p: &Packed,
        key: &ShaderKey,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Run> {
        let (width, height) = (p.params.width, p.params.height);
        let samples = p.params.samples;
        let plan = self.plan_packed(p, key)?;
        // The variant that resumes suspended pixels, compiled when a pixel first suspends.
        let mut resumable: Option<wgpu::ComputePipeline> = None;
        let mut resumable_setup = Duration::ZERO;
        let lose_device = plan.fault == Some(Fault::DeviceLost);
        let checked = plan.fault != Some(Fault::UnboundedLoops { checked: false });
        let (tile_w, tile_h) = (plan.tile_w, plan.tile_h);
        let tile_pixels = tile_w as u64 * tile_h as u64;
        let out_size = std::mem::size_of::<layout::PixelOut>() as u64;
        let tile_bytes = tile_pixels * out_size;

        // A binding may not be empty: a scene without materials still gets one (never read).
        let materials = if p.materials.is_empty() {
            vec![layout::Material::default()]
        } else {
            p.materials.clone()
        };
        let mut buffers: Vec<(u32, wgpu::Buffer)> = Vec::new();
        // The bindings the shader declares: none for a baked one; for a generic one all of
        // them, an empty list getting one zeroed element (a binding may not be empty; the
        // counts in `params` keep it unread).
        if key.baked.is_none() {
            buffers.push((1, self.storage("materials", &materials)?));
            fn or_one<T: Copy + Default>(v: &[T]) -> Vec<T> {
                if v.is_empty() {
                    vec![T::default()]
                } else {
                    v.to_vec()
                }
            }
            if key.lights {
                buffers.push((2, self.storage("lights", &or_one(&p.lights))?));
            }
            if key.spheres {
                buffers.push((3, self.storage("spheres", &or_one(&p.spheres))?));
            }
            if key.planes {
                buffers.push((4, self.storage("planes", &or_one(&p.planes))?));
            }
            if key.triangles {
                buffers.push((5, self.storage("triangles", &or_one(&p.triangles))?));
            }
            if key.bvh.is_some() {
                buffers.push((7, self.storage("BVH nodes", &or_one(&p.wide))?));
                if key.spheres {
                    buffers.push((8, self.storage("BVH references", &or_one(&p.refs))?));
                }
            }
        }
        // Dispatches in flight: on a GPU two, so that one runs while the previous one's results
        // are read back and added up; on a CPU adapter (lavapipe) one, since there the two
        // compete for the same cores (measured: 36 against 33-34 Mrays/s, Cornell 1024x1024x16).
        let in_flight_max = if self.info.device_type == wgpu::DeviceType::Cpu {
            1
        } else {
            2
        };
        let entries: Vec<(u32, &wgpu::Buffer)> = buffers.iter().map(|(b, buf)| (*b, buf)).collect();
        let mut slots: Vec<Slot> = (0..in_flight_max)
            .map(|_| {
                let params = self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: std::mem::size_of::<Params>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                });
                let output = Output::new(&self.device, "output", tile_bytes);
                // A tile's first dispatch has no resume records: their buffer is made only for
                // a tile that has pixels to resume, since wgpu clears a buffer before its first
                // use (63 MB for a 512x512 tile).
                let first = self.trace_bind_group(pipeline, &params, &entries, &output, None);
                Slot {
                    params,
                    output,
                    first,
                    records: None,
                }
            })
            .collect();
        self.check("creating the scene's buffers")?;

        // Sums of each pixel's samples over all dispatches, in f64 like the reference.
        let mut sums = vec![[0.0f64; 3]; width as usize * height as usize];
        let mut rays = 0u64;
        let ray_limit = crate::raytree::max_rays()?.unwrap_or(u64::MAX);
        let total = width as u64 * height as u64 * samples as u64;
        let mut done = 0u64;
        let tiles: Vec<(u32, u32)> = (0..height)
            .step_by(tile_h as usize)
            .flat_map(|y0| (0..width).step_by(tile_w as usize).map(move |x0| (x0, y0)))
            .collect();
        let mut next_tile = 0usize;
        let mut dispatches = 0u64;
        let mut loops = 0u64;
        let (mut nodes, mut prims) = (0u64, 0u64);
        // A tile whose pixels are not all done goes on in its slot, whose output and resume
        // records it needs: `resume[slot]` holds it until then.
        let mut resume: Vec<Option<Work>> = vec![None; in_flight_max];
        let mut in_flight: std::collections::VecDeque<(Work, usize, wgpu::SubmissionIndex)> =
            Default::default();
        let mut free: Vec<usize> = (0..in_flight_max).rev().collect();
        loop {
            while let Some(&slot) = free.last() {
                let work = if let Some(w) = resume[slot].take() {
                    w
                } else if next_tile < tiles.len() {
                    let (x0, y0) = tiles[next_tile];
                    next_tile += 1;
                    Work {
                        x0,
                        y0,
                        w: tile_w.min(width - x0),
                        h: tile_h.min(height - y0),
                        resume: RESUME_NONE,
                    }
                } else {
                    break;
                };
                if work.resume != RESUME_NONE && slots[slot].records.is_none() {
                    if resumable.is_none() {
                        let t = Instant::now();
                        let k = ShaderKey {
                            resumable: true,
                            ..*key
                        };
                        resumable = Some(self.trace_pipeline(&k, p)?);
                        resumable_setup += t.elapsed();
                    }
                    let Some(second) = &resumable else {
                        return Err(Error::Gpu("no resumable pipeline".into()));
                    };
                    let buffer = self.records_buffer(tile_pixels * plan.record_bytes);
                    let s = &slots[slot];
                    let group = self.trace_bind_group(
                        second,
                        &s.params,
                        &entries,
                        &s.output,
                        Some(&buffer),
                    );
                    slots[slot].records = Some((buffer, group));
                }
                free.pop();
                let params = Params {
                    tile_x: work.x0,
                    tile_y: work.y0,
                    tile_w: work.w,
                    tile_h: work.h,
                    sample_start: 0,
                    sample_count: samples,
                    budget: plan.budget,
                    resume: work.resume,
                    ..p.params
                };
                let s = &slots[slot];
                self.queue
                    .write_buffer(&s.params, 0, bytemuck::bytes_of(&params));
                let groups = [work.w.div_ceil(WORKGROUP[0]), work.h.div_ceil(WORKGROUP[1])];
                dispatches += 1;
                let index = match (&s.records, &resumable) {
                    (Some((_, group)), Some(second)) if work.resume != RESUME_NONE => {
                        self.submit(second, group, groups, &s.output, work.bytes())
                    }
                    _ => self.submit(pipeline, &s.first, groups, &s.output, work.bytes()),
                };
                in_flight.push_back((work, slot, index));
            }
            let Some((work, slot, index)) = in_flight.pop_front() else {
                break;
            };
            let out: Vec<layout::PixelOut> =
                self.collect(&slots[slot].output.staging, work.bytes(), index)?;
            if lose_device {
                self.device.destroy();
            }
            let mut suspended = false;
            for row in 0..work.h {
                for col in 0..work.w {
                    let o = &out[(row * work.w + col) as usize];
                    if o.suspended == 0 {
                        // The pixel is finished: its sum is final (a suspended pixel carries
                        // its sum on, to be added to in the same order as without suspending).
                        let s = &mut sums[((work.y0 + row) as usize) * width as usize
                            + (work.x0 + col) as usize];
                        for (acc, v) in s.iter_mut().zip(o.sum) {
                            *acc += v as f64;
                        }
                    }
                    rays += o.rays as u64;
                    done += o.done as u64;
                    loops += o.loops as u64;
                    nodes += o.nodes as u64;
                    prims += o.prims as u64;
                    if o.lost > 0 && checked {
                        return Err(Error::Gpu(format!(
                            "the GPU gave up rays of pixel ({}, {}) (a full ray or BVH stack, or \
                             its loops cut short by the driver); no image was written",
                            work.x0 + col,
                            work.y0 + row
                        )));
                    }
                    if o.suspended != 0 {
                        // Each dispatch with records of a suspended pixel must get somewhere,
                        // or the tile would be dispatched for ever.
                        if o.loops == 0 && work.resume != RESUME_NONE {
                            return Err(Error::Gpu(format!(
                                "pixel ({}, {}) made no progress within a loop budget of {}",
                                work.x0 + col,
                                work.y0 + row,
                                plan.budget
                            )));
                        }
                        suspended = true;
                    }
                }
            }
            if suspended {
                resume[slot] = Some(Work {
                    resume: if work.resume == RESUME_NONE {
                        RESUME_RESTART
                    } else {
                        RESUME_RECORD
                    },
                    ..work
                });
            }
            // The backstop of the ray-tree estimate (raytree::check), between dispatches.
            if rays > ray_limit {
                return Err(crate::raytree::over_limit(rays, ray_limit));
            }
            free.push(slot);
            progress(done.min(total), total);
        }
        if done != total && checked {
            return Err(Error::Gpu(format!(
                "the GPU finished {done} of {total} camera samples; no image was written"
            )));
        }
        let n = samples as f64;
        let image = Image {
            width,
            height,
            pixels: sums.iter().map(|s| s.map(|v| (v / n) as f32)).collect(),
        };
        Ok(Run {
            image,
            rays,
            setup: resumable_setup,
            dispatches,
            loops,
            nodes,
            prims,
        })
    }

    /// A buffer of resume records, written and read only by the shader.
    fn records_buffer(&self, size: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("resume records"),
            size,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    }

    /// The trace shader's bindings: the parameters, the scene's buffers, the output and the
    /// resume records.
    fn trace_bind_group(
        &self,
        pipeline: &wgpu::ComputePipeline,
        params: &wgpu::Buffer,
        scene: &[(u32, &wgpu::Buffer)],
        output: &Output,
        records: Option<&wgpu::Buffer>,
    ) -> wgpu::BindGroup {
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: params.as_entire_binding(),
        }];
        for (binding, buf) in scene {
            entries.push(wgpu::BindGroupEntry {
                binding: *binding,
                resource: buf.as_entire_binding(),
            });
        }
        entries.push(wgpu::BindGroupEntry {
            binding: 6,
            resource: output.buffer.as_entire_binding(),
        });
        if let Some(records) = records {
            entries.push(wgpu::BindGroupEntry {
                binding: 9,
                resource: records.as_entire_binding(),
            });
        }
        self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("trace"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        })
    }

    /// Submits one dispatch of `groups` workgroups and the copy of the first `len` bytes of
    /// its output to the mappable buffer, which it starts mapping; see [`Self::collect`].
    fn submit(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        groups: [u32; 2],
        out: &Output,
        len: u64,
    ) -> wgpu::SubmissionIndex {
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        }
        encoder.copy_buffer_to_buffer(&out.buffer, 0, &out.staging, 0, len);
        self.queue.submit([encoder.finish()])
    }

    /// Waits for submission `index`, then maps `len` bytes of `buf` and copies them out.
    fn collect<T: bytemuck::Pod>(
        &self,
        buf: &wgpu::Buffer,
        len: u64,
        index: wgpu::SubmissionIndex,
    ) -> Result<Vec<T>> {
        let slice = buf.slice(0..len);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| {
                // A lost device shows up here first; say so rather than what wgpu says.
                self.check("rendering").err().unwrap_or_else(|| {
                    Error::Gpu(format!(
                        "the GPU device was lost or stopped answering during rendering: {e}"
                    ))
                })
            })?;
        self.check("rendering")?;
        match rx.recv_timeout(Duration::from_secs(60)) {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(Error::Gpu(format!("reading the image back failed: {e}"))),
            Err(_) => return Err(Error::Gpu("reading the image back timed out".into())),
        }
        let words = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| Error::Gpu(format!("reading the image back failed: {e}")))?;
            bytemuck::pod_collect_to_vec::<u8, T>(&view)
        };
        buf.unmap();
        Ok(words)
    }

    /// The sample positions the GPU computes for `samples` samples in each of `pixels`
    /// (row-major pixel indices), in order: for checking them against [`crate::sample`].
    pub fn sample_offsets(&self, pixels: &[u32], samples: u32) -> Result<Vec<(f32, f32)>> {
        // The shader's cycle walks end only for the sample counts of the format (its loops
        // are compiled without wgpu's loop counter, see trusted_module).
        let max = crate::scene::limits::MAX_SAMPLES;
        if !(1..=max).contains(&samples) {
            return Err(Error::Invalid(format!(
                "samples must be in 1..={max}, got {samples}"
            )));
        }
        let n = u32::try_from(pixels.len())
            .ok()
            .and_then(|p| p.checked_mul(samples))
            .ok_or_else(|| Error::Invalid("too many sample positions asked for".into()))?;
        let pipeline = {
            let mut slot = self
                .samples_pipeline
                .lock()
                .map_err(|_| Error::Gpu("pipeline cache poisoned".into()))?;
            if slot.is_none() {
                *slot = Some(self.compile("samples", shader::samples_source())?);
            }
            slot.clone()
                .ok_or_else(|| Error::Gpu("no pipeline".into()))?
        };
        if n == 0 {
            return Ok(Vec::new());
        }
        let query = [pixels.len() as u32, samples, 0, 0];
        let query_buf = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("query"),
                contents: bytemuck::cast_slice(&query),
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let pixel_buf = self.storage("pixels", pixels)?;
        let bytes = n as u64 * 8;
        let out = Output::new(&self.device, "positions", bytes);
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("samples"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: query_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: pixel_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: out.buffer.as_entire_binding(),
                },
            ],
        });
        let index = self.submit(&pipeline, &bind_group, [n.div_ceil(64), 1], &out, bytes);
        let words: Vec<u32> = self.collect(&out.staging, bytes, index)?;
        Ok(words
            .chunks_exact(2)
            .map(|w| (f32::from_bits(w[0]), f32::from_bits(w[1])))
            .collect())
    }
}

/// What the dispatches of a render produced.
struct Run {
    image: Image,
    rays: u64,
    /// Time spent compiling the resumable variant.
    setup: Duration,
    dispatches: u64,
    loops: u64,
    nodes: u64,
    prims: u64,
}

/// One dispatch's share of a render: a tile, first dispatched or resumed.
#[derive(Clone, Copy, Debug)]
struct Work {
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
    /// How the dispatch begins each pixel (`Params::resume`).
    resume: u32,
}

/// `Params::resume`: every pixel at its first sample.
const RESUME_NONE: u32 = 0;
/// The suspended pixels from their resume records.
const RESUME_RECORD: u32 = 1;
/// The suspended pixels at their sample in progress (the dispatch before had no records).
const RESUME_RESTART: u32 = 2;

impl Work {
    fn bytes(&self) -> u64 {
        self.w as u64 * self.h as u64 * std::mem::size_of::<layout::PixelOut>() as u64
    }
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

/// A storage buffer a shader writes and the mappable buffer it is copied to for reading.
struct Output {
    buffer: wgpu::Buffer,
    staging: wgpu::Buffer,
}

impl Output {
    fn new(device: &wgpu::Device, label: &str, size: u64) -> Output {
        let make = |usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        };
        Output {
            buffer: make(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC),
            staging: make(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST),
        }
    }
}

/// A shader module of ours, compiled without the loop counter that wgpu otherwise adds to every
/// loop (`force_loop_bounding`; measured: 2-7% of the GPU time on the mesh bench, 5 ms of the
/// Cornell box's shader compilation), every other check kept (bounds checks off measured no
/// faster).
#[allow(unsafe_code)]
fn trusted_module(
    device: &wgpu::Device,
    desc: wgpu::ShaderModuleDescriptor<'_>,
) -> wgpu::ShaderModule {
    let mut checks = wgpu::ShaderRuntimeChecks::checked();
    checks.force_loop_bounding = false;
    // SAFETY: wgpu requires that no loop of the shader runs for ever. Every loop of the trace
    // shader pays from a finite budget before each iteration (src/gpu/budget.rs; checked in
    // naga's IR by tests/shader_structure.rs) or is bounded: the stack copies by the stack
    // sizes, the sample grid's and cycle walks' loops for sample counts of 1..=4096 (the
    // scene's, validated by pack; sample_offsets checks its own) and indices below them.
    unsafe { device.create_shader_module_trusted(desc, checks) }
}

/// The tile a dispatch covers when each pixel costs `work` loop iterations: whole rows where
/// they fit [`WORK_PER_DISPATCH`], otherwise part of a row (at least one workgroup).
pub fn tile_size(width: u32, height: u32, work: u64) -> (u32, u32) {
    let pixels = (WORK_PER_DISPATCH / work.max(1))
        .clamp((WORKGROUP[0] * WORKGROUP[1]) as u64, u32::MAX as u64) as u32;
    let tile_w = width.min(pixels);
    let tile_h = height.min((pixels / tile_w).max(1));
    (tile_w, tile_h)
}

async fn pick_adapter(instance: &wgpu::Instance) -> Result<wgpu::Adapter> {
    const HOW: &str = "install a Vulkan driver (on Debian/Ubuntu without a GPU: \
                       `apt-get install mesa-vulkan-drivers` for the lavapipe software driver), \
                       or render with --backend cpu";
    if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
        let wanted = wanted.to_lowercase();
        let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
        let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
        return adapters
            .into_iter()
            .find(|a| a.get_info().name.to_lowercase().contains(&wanted))
            .ok_or_else(|| {
                Error::NoAdapter(format!(
                    "no GPU adapter's name contains WGPU_ADAPTER_NAME={wanted:?} (found: {})",
                    if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    }
                ))
            });
    }
    instance
        .request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::from_env().unwrap_or_default(),
            compatible_surface: None,
            ..Default::default()
        })
        .await
        .map_err(|e| {
            // A backend chosen by WGPU_BACKEND that this machine lacks is the likelier cause.
            let chosen = std::env::var("WGPU_BACKEND")
                .map(|b| {
                    format!(
                        " with WGPU_BACKEND={} (unset it, or name vulkan)",
                        crate::escape(&b, 40)
                    )
                })
                .unwrap_or_default();
            Error::NoAdapter(format!("no GPU adapter found{chosen} ({e}); {HOW}"))
        })
}
