//! The GPU host: [`GpuRenderer`], one device that renders any number of scenes. Its parts,
//! one concern each: the device and its pipeline cache (`device.rs`), the data the shaders
//! share with the host (`layout/`, `bindings.rs`), the composed shader (`shader/`,
//! `bake.rs`), the pure dispatch planner (`plan.rs`, `budget.rs`), running the dispatches
//! (`dispatch.rs`) and the accumulation of their results (`accumulate.rs`); the hardware
//! traversal's acceleration structures (`accel.rs`), the refusals of a scene the GPU's f32
//! would draw wrongly (`refuse.rs`), the faults tests inject (`fault.rs`) and the camera
//! sample positions it reports for checking (`samples.rs`).

// The host's parts are public for the tests (layout, composition, planning), not part of the
// library's API: they are hidden from its documentation.
#[doc(hidden)]
pub mod accel;
mod accumulate;
mod adapters;
mod adaptive;
#[doc(hidden)]
pub mod bake;
#[doc(hidden)]
pub mod bindings;
#[doc(hidden)]
pub mod budget;
mod device;
mod dispatch;
mod fault;
#[doc(hidden)]
pub mod key;
#[doc(hidden)]
pub mod layout;
#[doc(hidden)]
pub mod plan;
#[doc(hidden)]
pub mod primitive;
mod refuse;
mod samples;
#[doc(hidden)]
pub mod shader;
#[doc(hidden)]
pub mod state;

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::{Error, Render, RenderStats, Result, Scene};
pub use adapters::{
    AdapterChoice, AdapterEntry, api_name, brief, device_type_name, list as list_adapters,
    parse_api,
};
pub use fault::Fault;
pub use key::{ShaderChoice, ShaderKey};
use layout::Packed;
pub use plan::{MAX_RECORD_BYTES, Plan, WORK_PER_DISPATCH, WORKGROUP, tile_size};
pub use refuse::{
    MAX_CHECKER_RATIO, MAX_DISTANCE_RATIO, MAX_ENCLOSING_RATIO, MAX_IOR, MAX_TRIANGLE_RATIO,
    MIN_PLANE_HEIGHT, MIN_SAMPLE_ANGLE,
};

/// Keeps Mesa's Vulkan drivers quiet on a headless machine: its implicit layer
/// `device_select` probes for a Wayland display while adapters are enumerated, and without
/// XDG_RUNTIME_DIR (a server, CI, a container) libwayland prints "error: XDG_RUNTIME_DIR is
/// invalid" twice on stderr. There the layer has no display to choose for, so this switches
/// it off (its documented NODEVICE_SELECT=1), unless XDG_RUNTIME_DIR or NODEVICE_SELECT is
/// set. The `whitted` binary calls it first thing; a program of its own calls it the same
/// way, or sets NODEVICE_SELECT=1 in its environment.
///
/// ```
/// // SAFETY: first thing in main, before any other thread exists.
/// unsafe { whitted::gpu::quiet_headless_vulkan() };
/// ```
///
/// # Safety
///
/// It sets an environment variable, so no other thread may read or write the environment
/// at the same time ([`std::env::set_var`]): call it before any thread is started.
#[allow(unsafe_code)]
pub unsafe fn quiet_headless_vulkan() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: the caller's promise that no other thread uses the environment.
        unsafe {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
    }
}

/// See [`GpuRenderer::loop_cap`].
pub const LLVMPIPE_LOOP_CAP: u32 = 65535;

/// A GPU device that renders any number of scenes; create it once and reuse it.
///
/// ```no_run
/// // no_run: the doctest binary cannot count on a GPU adapter; tests/parity.rs runs this on
/// // lavapipe and fails loudly when no adapter is found.
/// let gpu = whitted::gpu::GpuRenderer::new()?;
/// println!("{}", gpu.adapter_summary());
/// let scene = whitted::Scene::builtin("cornell")?;
/// let whitted::Render { image, stats } = gpu.render(&scene)?;
/// image.save("cornell.png")?;
/// println!("{:.2} Mrays/s", stats.mrays_per_s());
/// // Many scenes: the same renderer, one after another (what `whitted render A B ...` does);
/// // pipelines compiled for one scene serve every later scene of the same shader key.
/// for name in whitted::scene::BUILTIN_NAMES {
///     let scene = whitted::Scene::builtin(name)?;
///     gpu.render(&scene)?.image.save(format!("{name}.png"))?;
/// }
/// # Ok::<(), whitted::Error>(())
/// ```
pub struct GpuRenderer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    pipelines: Mutex<HashMap<ShaderKey, wgpu::ComputePipeline>>,
    /// The pipelines the driver has compiled already ([`GpuRenderer::warm_up`]).
    warmed: Mutex<HashSet<ShaderKey>>,
    samples_pipeline: Mutex<Option<wgpu::ComputePipeline>>,
    /// Errors wgpu reports outside an error scope (it would panic by default).
    errors: Arc<Mutex<Vec<String>>>,
    /// Set when the device is lost (driver reset, out of memory).
    lost: Arc<Mutex<Option<String>>>,
    /// A loop budget chosen by [`GpuRenderer::with_loop_budget`] instead of the plan's.
    budget_override: Option<u32>,
    /// The fault [`GpuRenderer::with_fault`] asks to inject.
    fault: Option<Fault>,
    /// The device was opened with ray queries (the adapter has them): the hardware traversal
    /// is available.
    ray_queries: bool,
    /// The adapter asked for ([`GpuRenderer::open`]), which [`GpuRenderer::fresh`] opens again.
    choice: AdapterChoice,
    /// The warning that wgpu fell back from Vulkan to GL unasked ([`GpuRenderer::fallback`]).
    fallback: Option<String>,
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
        GpuRenderer::open_with_limits(&AdapterChoice::default(), adjust)
    }

    /// Opens the adapter `choice` names (`--adapter`, `--api`); where it names none, what
    /// [`GpuRenderer::new`] opens. An adapter or API it names that is not there is an
    /// [`Error::NoAdapter`] listing those there are.
    pub fn open(choice: &AdapterChoice) -> Result<GpuRenderer> {
        GpuRenderer::open_with_limits(choice, |limits| limits)
    }

    /// [`GpuRenderer::open`] with the device's limits chosen by `adjust`.
    pub fn open_with_limits(
        choice: &AdapterChoice,
        adjust: impl FnOnce(wgpu::Limits) -> wgpu::Limits,
    ) -> Result<GpuRenderer> {
        let (adapter, fallback) = pollster::block_on(adapters::pick(choice))?;
        let info = adapter.get_info();
        let (device, queue, ray_queries) = device::open_device(&adapter, &info, adjust)?;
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
            warmed: Mutex::new(HashSet::new()),
            samples_pipeline: Mutex::new(None),
            errors,
            lost,
            budget_override: None,
            fault: None,
            ray_queries,
            choice: choice.clone(),
            fallback,
        })
    }

    /// A new renderer on a new device of the same adapter, with this one's limits, loop budget
    /// and fault, and none of its pipelines: its first render of a scene compiles the shader
    /// again (in the driver too, where the driver's own cache is off or empty), as a new
    /// process would. `whitted bench` times cold first renders with it.
    pub fn fresh(&self) -> Result<GpuRenderer> {
        let limits = self.device.limits();
        let mut g = GpuRenderer::open_with_limits(&self.choice, |_| limits)?;
        g.budget_override = self.budget_override;
        g.fault = self.fault;
        Ok(g)
    }

    /// This renderer with every invocation's loop budget per dispatch set to `budget` (raised
    /// to the least that lets every state make progress) instead of what the adapter's loop
    /// cap allows: a small one makes every pixel suspend and resume many times, which must not
    /// change the image (tests/loop_budget.rs).
    pub fn with_loop_budget(mut self, budget: u32) -> GpuRenderer {
        self.budget_override = Some(budget);
        self
    }

    /// This renderer injecting `fault` into every render (for tests of what the faults
    /// break and of the checks that catch it; None: no fault).
    pub fn with_fault(mut self, fault: Option<Fault>) -> GpuRenderer {
        self.fault = fault;
        self
    }

    /// One line saying that no Vulkan adapter was found and wgpu fell back to another API
    /// (GL) that nobody named, and why; None when the API is the one asked for or preferred.
    pub fn fallback(&self) -> Option<&str> {
        self.fallback.as_deref()
    }

    /// The adapter's name, backend and driver.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// One line naming the adapter, its backend and driver, e.g.
    /// `llvmpipe (LLVM 15.0.6, 256 bits), Vulkan, llvmpipe Mesa 22.3.6 (LLVM 15.0.6)`.
    pub fn adapter_summary(&self) -> String {
        let i = &self.info;
        // GL adapters name no driver, only its info (`4.5 (Core Profile) Mesa 25.0.7`).
        let driver = [i.driver.as_str(), i.driver_info.as_str()]
            .into_iter()
            .filter(|s| !s.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        format!("{}, {}, {driver}", i.name, api_name(i.backend))
    }

    /// The pipelines this renderer has compiled so far (its cache: one per shader key, the
    /// resumable variant of a key counted apart).
    pub fn pipeline_count(&self) -> usize {
        self.pipelines.lock().map(|m| m.len()).unwrap_or(0)
    }

    /// The device's limits (what [`GpuRenderer::render`] checks a scene against).
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// Renders `scene` on the GPU.
    pub fn render(&self, scene: &Scene) -> Result<Render> {
        Ok(self.run(&crate::Request::new(scene))?.render)
    }

    /// The one entry point: renders what `request` asks ([`crate::Request`]: a region, a
    /// frame, the shader variant, progress after each dispatch in camera samples), with an
    /// adaptive render's decisions and rays per pixel.
    pub fn run(&self, request: &crate::Request) -> Result<crate::Rendered> {
        let (scene, region) = request.resolved();
        self.render_outcome_of(&scene, request.shader, region, request.progress)
            .map(crate::Rendered::of)
    }

    fn render_outcome_of(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        region: crate::Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
        let start = Instant::now();
        region.check(scene.render.width, scene.render.height)?;
        // The ray tree is judged before the scene is packed: a refused render of a large mesh
        // then costs no packing (2.4 s for 1e6 triangles). pack validates again, in O(objects).
        scene.validate()?;
        refuse::narrow_enough(scene)?;
        let origin = refuse::placeable(scene)?;
        crate::raytree::check(scene, None)?;
        let mut hardware = self.takes_hardware(scene, choice)?;
        let mut packed = layout::pack_at(scene, hardware, origin)?;
        let structures = if hardware {
            match self.build_structures(&packed) {
                Ok(s) => Some(s),
                // Auto takes the software traversal where the adapter's limits refuse the
                // structures (checked before anything is built).
                Err(Error::Limits(_)) if scene.render.accel == crate::Accel::Auto => {
                    hardware = false;
                    packed = layout::pack_at(scene, false, origin)?;
                    None
                }
                Err(e) => return Err(e),
            }
        } else {
            None
        };
        if choice == ShaderChoice::Baked {
            shader::bakeable(&packed).map_err(Error::Limits)?;
        }
        let build = start.elapsed();
        let key = self.key(&packed, choice, hardware);
        let (pipeline, setup) = self.trace_pipeline(&key, &packed)?;
        let tlas = structures.as_ref().map(|s| &s.tlas);
        let mut buffers = self.scene_buffers(&packed, &key, tlas)?;
        let with = (&pipeline, &packed, &key);
        let (run, outcome) = match crate::adaptive::Rule::of(&scene.render) {
            Some(rule) => {
                let (run, outcome) = self.adaptive(with, rule, region, &mut buffers, progress)?;
                (run, Some(outcome))
            }
            None => {
                let pass = dispatch::Pass::of(region, &packed);
                (self.dispatch_tiles(with, &pass, &buffers, progress)?, None)
            }
        };
        let render = Render {
            image: run.image,
            stats: RenderStats {
                rays: run.counts.rays,
                elapsed: start.elapsed(),
                setup: setup + run.setup + run.driver,
                driver_compile: run.driver,
                build,
                dispatches: run.dispatches,
                loops: run.counts.loops,
                nodes: run.counts.nodes,
                prims: run.counts.prims,
                traversal: if hardware {
                    crate::Traversal::Hardware
                } else {
                    crate::Traversal::Software
                },
                adaptive: outcome.as_ref().map(crate::AdaptiveStats::of),
            },
        };
        Ok((render, outcome))
    }

    /// How renders of `scene` are cut into dispatches on this adapter.
    pub fn plan(&self, scene: &Scene, choice: ShaderChoice) -> Result<Plan> {
        let hardware = self.takes_hardware(scene, choice)?;
        let packed = layout::pack_tree(scene, hardware)?;
        Ok(self.plan_packed(&packed, &self.key(&packed, choice, hardware), None))
    }

    /// Whether this adapter has ray queries (the hardware traversal can run here).
    pub fn has_ray_queries(&self) -> bool {
        self.ray_queries
    }

    /// Whether a render with `accel` takes the hardware traversal here: `Hardware` where the
    /// adapter has ray queries (an error where it has none, or where its driver caps loops:
    /// a hardware query cannot be suspended), `Auto` where it has them and is not a CPU
    /// (lavapipe's ray queries run slower than the software traversal: docs/speed-and-parity.md, "The hardware traversal").
    pub fn hardware(&self, accel: crate::Accel) -> Result<bool> {
        match accel {
            crate::Accel::Software => Ok(false),
            crate::Accel::Auto => Ok(self.ray_queries
                && self.loop_cap().is_none()
                && self.info.device_type != wgpu::DeviceType::Cpu),
            crate::Accel::Hardware if !self.ray_queries => Err(Error::Limits(format!(
                "accel = \"hardware\" needs ray queries, which this adapter does not offer \
                 ({}: no VK_KHR_ray_query / VK_KHR_acceleration_structure through wgpu); \
                 use accel = \"software\" or \"auto\" (on lavapipe, Mesa 25 has them and \
                 Mesa 22 does not)",
                self.adapter_summary()
            ))),
            crate::Accel::Hardware if self.loop_cap().is_some() => Err(Error::Limits(format!(
                "accel = \"hardware\" cannot run under this driver's loop cap ({}): a \
                     ray query cannot be suspended; use accel = \"software\"",
                self.adapter_summary()
            ))),
            crate::Accel::Hardware => Ok(true),
        }
    }

    /// Whether a render of `scene` with `choice` takes the hardware traversal ([`Self::hardware`]
    /// of its `accel`): never with a baked shader, whose scene is written into its code (an
    /// error where the scene asks for hardware).
    fn takes_hardware(&self, scene: &Scene, choice: ShaderChoice) -> Result<bool> {
        let accel = scene.render.accel;
        if choice == ShaderChoice::Baked {
            if accel == crate::Accel::Hardware {
                return Err(Error::Limits(
                    "accel = \"hardware\" cannot run a baked shader (its scene is written into \
                     its code, with no acceleration structures): choose another shader variant \
                     or accel = \"software\""
                        .into(),
                ));
            }
            return Ok(false);
        }
        self.hardware(accel)
    }

    /// The shader key a render of `p` with `choice` runs on this adapter: the scene's
    /// ([`ShaderKey::choose`]) and what this adapter and renderer decide, on the hardware
    /// traversal where `hardware` is set.
    fn key(&self, p: &Packed, choice: ShaderChoice, hardware: bool) -> ShaderKey {
        let key = ShaderKey::choose(p, choice);
        if hardware {
            return ShaderKey {
                restart: self.loop_cap().is_some() || self.budget_override.is_some(),
                ..key.with_ray_query()
            };
        }
        ShaderKey {
            // Pixels are expected to suspend under a loop cap or a chosen budget.
            restart: self.loop_cap().is_some() || self.budget_override.is_some(),
            // One copy of the BVH traversal where it pays (ShaderKey::one_query).
            one_query: key.bvh.is_some() && key.baked.is_none() && self.one_query_pays(),
            ..key
        }
    }

    fn plan_packed(&self, p: &Packed, key: &ShaderKey, size: Option<(u32, u32)>) -> Plan {
        let limits = self.device.limits();
        let adapter = plan::Adapter {
            loop_cap: self.loop_cap(),
            lanes: budget::llvmpipe_lanes(&self.info.name),
            max_binding: limits
                .max_storage_buffer_binding_size
                .min(limits.max_buffer_size),
        };
        let over = plan::Overrides {
            budget: self.budget_override,
            unbounded: matches!(self.fault, Some(Fault::UnboundedLoops { .. })),
            size,
        };
        plan::plan(p, key, &adapter, over)
    }

    /// The number of loop iterations after which this adapter's driver silently ends a shader
    /// invocation's loops, if it has such a cap.
    ///
    /// llvmpipe, the CPU driver behind Mesa's lavapipe, stops every loop of a SIMD vector of
    /// invocations once all its loops together have run 65535 iterations
    /// (LP_MAX_TGSI_LOOP_ITERATIONS, one counter for every loop of a shader): the image simply
    /// comes out darker. The loop budget (src/gpu/budget.rs) keeps every vector under half of it.
    /// Mesa 25's llvmpipe has no such cap (examples/loop_cap_probe.rs: loops of 10^6 run to
    /// their end, where Mesa 22.3 ends them at 65535); see [`budget::llvmpipe_loop_cap`].
    pub fn loop_cap(&self) -> Option<u32> {
        let i = &self.info;
        budget::llvmpipe_loop_cap(&i.name, &i.driver, &i.driver_info)
    }

    /// Whether this adapter takes ShaderKey::one_query: measured to pay on Mesa 25's llvmpipe
    /// (a second of compile time on a 100k-triangle mesh, the same warm speed) and to cost on
    /// Mesa 22's (25% warm); other adapters keep the two query call sites until measured.
    fn one_query_pays(&self) -> bool {
        let i = &self.info;
        let llvmpipe = [&i.name, &i.driver]
            .iter()
            .any(|s| s.to_lowercase().contains("llvmpipe"));
        llvmpipe && budget::llvmpipe_loop_cap(&i.name, &i.driver, &i.driver_info).is_none()
    }
}
