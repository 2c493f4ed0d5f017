//! The GPU host: [`GpuRenderer`], one device that renders any number of scenes. Its parts,
//! one concern each: the device and its pipeline cache (`device.rs`), the data the shaders
//! share with the host (`layout/`, `bindings.rs`), the composed shader (`shader/`,
//! `bake.rs`), the pure dispatch planner (`plan.rs`, `budget.rs`), running the dispatches
//! (`dispatch.rs`) and the accumulation of their results (`accumulate.rs`).

// The host's parts are public for the tests (layout, composition, planning), not part of the
// library's API: they are hidden from its documentation.
#[doc(hidden)]
pub mod accel;
mod accumulate;
#[doc(hidden)]
pub mod bake;
#[doc(hidden)]
pub mod bindings;
#[doc(hidden)]
pub mod budget;
mod device;
mod dispatch;
#[doc(hidden)]
pub mod key;
#[doc(hidden)]
pub mod layout;
#[doc(hidden)]
pub mod plan;
#[doc(hidden)]
pub mod primitive;
#[doc(hidden)]
pub mod shader;

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use wgpu::util::DeviceExt;

use crate::{Error, Render, RenderStats, Result, Scene};
use device::Output;
pub use key::{ShaderChoice, ShaderKey};
use layout::Packed;
pub use plan::{MAX_RECORD_BYTES, Plan, WORK_PER_DISPATCH, WORKGROUP, tile_size};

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

/// The narrowest angle between neighbouring camera samples the GPU renders: 2^-22 radians,
/// four units of f32's rounding of a unit direction. Measured on lavapipe, a 64x64 view of a
/// sphere's silhouette: fov 0.001 degrees (2.7e-7 between pixels) 0 pixels over 1/255 against
/// the CPU; 1e-4 (2.7e-8) 64 pixels, rays 1% apart; 1e-7 half the image, rays 33% apart.
pub const MIN_SAMPLE_ANGLE: f64 = 1.0 / 4_194_304.0;

/// Refuses a camera whose neighbouring samples are closer than [`MIN_SAMPLE_ANGLE`]: f32
/// directions cannot tell them apart, and the GPU's image would silently be another.
fn narrow_enough(scene: &Scene) -> Result<()> {
    crate::rules::samples_resolved(
        scene,
        MIN_SAMPLE_ANGLE,
        "the GPU's f32",
        "; widen the fov or render with --backend cpu",
    )
}

/// How many times the reach of the rest of the scene a mirror or refractive sphere around the
/// camera may be on the GPU: 2^17. Such a sphere sends rays back past the camera, where they
/// see the rest of the scene magnified, so its hit points' f32 rounding (2^-24 of its radius)
/// lands in the image as a shift of what they see. Measured on lavapipe, a 64x64 view of a
/// floor and a ball (reach 3.7) inside a mirror sphere centred on the camera: radius 1e5 0
/// pixels over 1/255 against the CPU, 3e5 (8e4 times the reach) 0 with the largest error
/// 0.0036, 1e6 77 pixels, 1e7 16% of the image; a fresnel glass sphere 0 up to 1e6, 18% at 1e9.
pub const MAX_ENCLOSING_RATIO: f64 = 131_072.0;

/// Refuses a mirror or refractive sphere around the camera that is more than
/// [`MAX_ENCLOSING_RATIO`] times the reach of the rest of the scene (the farthest light,
/// plane, or corner of another bounded object from the camera): the GPU's image of what it
/// reflects back would silently be another.
fn enclosing_resolved(scene: &Scene) -> Result<()> {
    let eye = scene.camera.position;
    let secondary = |m: crate::MaterialId| {
        scene
            .materials
            .get(m.0)
            .is_some_and(|m| m.kind != crate::MaterialKind::Diffuse)
    };
    let encloses = |o: &crate::Object| match o.shape {
        crate::Shape::Sphere { center, radius } => {
            secondary(o.material) && center.distance(eye) < radius
        }
        _ => false,
    };
    let far = |b: crate::scene::aabb::Aabb| (b.min - eye).abs().max((b.max - eye).abs()).length();
    let mesh_bounds: Vec<crate::scene::aabb::Aabb> =
        scene.meshes.iter().map(|m| m.bounds()).collect();
    let reach = scene
        .objects
        .iter()
        .filter(|o| !encloses(o))
        .map(|o| match o.shape {
            crate::Shape::Plane { point, normal } => {
                ((eye - point).dot(normal) / normal.length()).abs()
            }
            _ => crate::scene::aabb::bounds(&o.shape).map_or(0.0, far),
        })
        .chain(
            scene
                .instances
                .iter()
                .filter_map(|i| mesh_bounds.get(i.mesh.0).map(|b| far(i.bounds(b)))),
        )
        .chain(scene.lights.iter().map(|l| l.position.distance(eye)))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    if reach <= 0.0 {
        return Ok(());
    }
    for (i, o) in scene.objects.iter().enumerate() {
        let crate::Shape::Sphere { radius, .. } = o.shape else {
            continue;
        };
        if encloses(o) && radius > MAX_ENCLOSING_RATIO * reach {
            return Err(Error::Limits(format!(
                "object {} is a {} sphere of radius {radius:.3e} around the camera, {:.1e} \
                 times the reach of the rest of the scene ({reach:.3e}, its farthest light, \
                 plane or object from the camera): the rays it sends back land up to \
                 {:.1e} off in the GPU's f32, which the image would show; keep its radius at \
                 most {:.3e} ({MAX_ENCLOSING_RATIO} times the reach) or render with --backend cpu",
                i + 1,
                if matches!(
                    scene.materials.get(o.material.0).map(|m| &m.kind),
                    Some(crate::MaterialKind::Mirror)
                ) {
                    "mirror"
                } else {
                    "refractive"
                },
                radius / reach,
                radius * f32::EPSILON as f64 / 2.0,
                MAX_ENCLOSING_RATIO * reach,
            )));
        }
    }
    Ok(())
}

/// Faults injected for tests ([`GpuRenderer::with_fault`]; the binary takes them from the
/// WHITTED_FAULT environment variable, README "Bad input").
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
    /// `shifted-placements`: the hardware traversal's top level places every instance's
    /// structure a tenth of the scene's extent off where its instance record (which the
    /// shader's own tests use) puts it: the negative control of the hardware parity tests.
    ShiftedPlacements,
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
            Some("shifted-placements") => Ok(Some(Fault::ShiftedPlacements)),
            _ => Err(Error::Environment(format!(
                "WHITTED_FAULT={}: expected device-lost, unbounded-loops, unbounded-loops-unchecked or shifted-placements",
                crate::escape(&v.to_string_lossy(), 60)
            ))),
        }
    }
}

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
        let adapter = pollster::block_on(device::pick_adapter(&instance))?;
        let info = adapter.get_info();
        // Ray queries wherever the adapter has them (wgpu marks them experimental); only the
        // renders that take the hardware traversal use them.
        let ray_queries = adapter
            .features()
            .contains(wgpu::Features::EXPERIMENTAL_RAY_QUERY);
        let (required_features, experimental_features) = if ray_queries {
            // SAFETY: wgpu asks the caller to accept that its experimental ray-query API may
            // have bugs. The project uses it only through src/gpu/accel.rs (structures built
            // from validated, finite boxes) and rq_query in intersect.wgsl, and every hardware
            // render is checked like any other (ray counts, lost rays, parity tests).
            #[allow(unsafe_code)]
            let token = unsafe { wgpu::ExperimentalFeatures::enabled() };
            (wgpu::Features::EXPERIMENTAL_RAY_QUERY, token)
        } else {
            (
                wgpu::Features::empty(),
                wgpu::ExperimentalFeatures::disabled(),
            )
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("whitted"),
            required_features,
            // Everything the adapter offers: large scenes need its full storage-buffer size,
            // and the hardware traversal its acceleration-structure limits (0 by default).
            required_limits: adjust(adapter.limits()),
            experimental_features,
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
            warmed: Mutex::new(HashSet::new()),
            samples_pipeline: Mutex::new(None),
            errors,
            lost,
            budget_override: None,
            fault: None,
            ray_queries,
        })
    }

    /// A new renderer on a new device of the same adapter, with this one's limits, loop budget
    /// and fault, and none of its pipelines: its first render of a scene compiles the shader
    /// again (in the driver too, where the driver's own cache is off or empty), as a new
    /// process would. `whitted bench` times cold first renders with it.
    pub fn fresh(&self) -> Result<GpuRenderer> {
        let limits = self.device.limits();
        let mut g = GpuRenderer::with_limits(|_| limits)?;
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
        self.render_with_progress(scene, &|_, _| {})
    }

    /// Like [`GpuRenderer::render`], calling `progress(done, total)` after each dispatch, in
    /// camera samples (pixels times samples per pixel).
    pub fn render_with_progress(
        &self,
        scene: &Scene,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        self.render_with(scene, ShaderChoice::Auto, progress)
    }

    /// Renders with a chosen shader variant (see [`ShaderChoice`]), reporting progress as
    /// [`GpuRenderer::render_with_progress`] does.
    pub fn render_with(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        let full = crate::Region::full(scene.render.width, scene.render.height);
        self.render_region(scene, choice, full, progress)
    }

    /// Renders only `region` of the scene's image ([`crate::Region`]): the plan's tiles are
    /// cut from the region alone, and each pixel keeps its place in the full image (its sample
    /// positions), so the result is that part of the full render, bit for bit.
    pub fn render_region(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        region: crate::Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        let start = Instant::now();
        region.check(scene.render.width, scene.render.height)?;
        // The ray tree is judged before the scene is packed: a refused render of a large mesh
        // then costs no packing (2.4 s for 1e6 triangles). pack validates again, in O(objects).
        scene.validate()?;
        narrow_enough(scene)?;
        enclosing_resolved(scene)?;
        crate::raytree::check(scene, None)?;
        let mut hardware = self.takes_hardware(scene, choice)?;
        let mut packed = layout::pack_tree(scene, hardware)?;
        let structures = if hardware {
            match self.build_structures(&packed) {
                Ok(s) => Some(s),
                // Auto takes the software traversal where the adapter's limits refuse the
                // structures (checked before anything is built).
                Err(Error::Limits(_)) if scene.render.accel == crate::Accel::Auto => {
                    hardware = false;
                    packed = layout::pack(scene)?;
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
        let run = self.dispatch_tiles(&pipeline, &packed, &key, region, tlas, progress)?;
        Ok(Render {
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
            },
        })
    }

    /// How renders of `scene` are cut into dispatches on this adapter.
    pub fn plan(&self, scene: &Scene, choice: ShaderChoice) -> Result<Plan> {
        let hardware = self.takes_hardware(scene, choice)?;
        let packed = layout::pack_tree(scene, hardware)?;
        Ok(self.plan_packed(&packed, &self.key(&packed, choice, hardware)))
    }

    /// Whether this adapter has ray queries (the hardware traversal can run here).
    pub fn has_ray_queries(&self) -> bool {
        self.ray_queries
    }

    /// Whether a render with `accel` takes the hardware traversal here: `Hardware` where the
    /// adapter has ray queries (an error where it has none, or where its driver caps loops:
    /// a hardware query cannot be suspended), `Auto` where it has them and is not a CPU
    /// (lavapipe's ray queries run slower than the software traversal: README, "Traversals").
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

    fn plan_packed(&self, p: &Packed, key: &ShaderKey) -> Plan {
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

    /// The sample positions the GPU computes for `samples` samples in each of `pixels`
    /// (row-major pixel indices), in order: for checking them against the CPU's sample
    /// positions.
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
