//! One result type for both backends, [`Render`], and one way to call either, [`Backend`].

#[cfg(feature = "gpu")]
use crate::gpu::{GpuRenderer, ShaderChoice};
use std::time::Duration;

use crate::{Image, Result, Scene};

/// A finished render, on either backend: the image and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// The image: linear RGB, each pixel the mean of its samples.
    pub image: Image,
    /// Rays traced and where the time went.
    pub stats: RenderStats,
}

/// Which backend renders a scene, called the same way for both: the command line, `bench` and
/// the tests choose one and call [`Backend::render`].
///
/// ```
/// use whitted::{Backend, Scene};
///
/// let mut scene = Scene::builtin("cornell").unwrap();
/// (scene.render.width, scene.render.height) = (16, 16);
/// let render = Backend::Cpu.render(&scene, &|_, _| {}).unwrap();
/// assert_eq!(render.image.width, 16);
/// assert!(render.stats.rays >= 16 * 16);
/// ```
#[derive(Clone, Copy)]
pub enum Backend<'a> {
    /// The f64 reference on all cores ([`crate::cpu::render`]).
    Cpu,
    /// A GPU, with a choice of shader variant ([`GpuRenderer::render_with`]).
    #[cfg(feature = "gpu")]
    Gpu(&'a GpuRenderer, ShaderChoice),
    /// Never made: holds the lifetime when the crate is built without its GPU backend.
    #[cfg(not(feature = "gpu"))]
    #[doc(hidden)]
    NoGpu(std::convert::Infallible, std::marker::PhantomData<&'a ()>),
}

impl Backend<'_> {
    /// Renders `scene`, calling `progress(done, total)` in camera samples as work finishes.
    pub fn render(&self, scene: &Scene, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<Render> {
        match self {
            Backend::Cpu => crate::cpu::render_with_progress(scene, progress),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu, choice) => gpu.render_with(scene, *choice, progress),
            #[cfg(not(feature = "gpu"))]
            Backend::NoGpu(never, _) => match *never {},
        }
    }

    /// `cpu`, or `gpu [adapter, backend, driver]`.
    pub fn describe(&self) -> String {
        match self {
            Backend::Cpu => "cpu".to_string(),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu, _) => format!("gpu [{}]", gpu.adapter_summary()),
            #[cfg(not(feature = "gpu"))]
            Backend::NoGpu(never, _) => match *never {},
        }
    }
}

/// What a render did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderStats {
    /// Every ray traced: camera rays, secondary (mirror and refraction) rays and shadow rays.
    pub rays: u64,
    /// Wall-clock time of the whole render, preparation included.
    pub elapsed: Duration,
    /// Of `elapsed`, the time spent compiling shaders and creating pipelines (zero on the CPU
    /// and when the pipeline came from the cache).
    pub setup: Duration,
    /// Of `elapsed`, the time spent preparing the scene: building its BVH, on the GPU packing
    /// it into buffers, and where the bound of [`crate::raytree`] does not settle it, probing
    /// the size of its ray tree.
    pub build: Duration,
    /// GPU dispatches the render took (0 on the CPU): a tile takes one more for each time one
    /// of its pixels ran out of loop budget and had to be resumed.
    pub dispatches: u64,
    /// The loop budget the GPU's invocations spent, summed (0 on the CPU): a node visit of
    /// the BVH counts 2 plus the primitives of its leaf, a flat primitive test, a light and a
    /// step of the ray tree 1 each and more ([`crate::gpu::budget`]); divided by `rays`, the
    /// traversal work per ray.
    pub loops: u64,
    /// BVH nodes the GPU visited (0 on the CPU; the 4-wide tree's nodes).
    pub nodes: u64,
    /// Primitives the GPU tested for an intersection, in BVH leaves, flat loops and baked code
    /// (0 on the CPU).
    pub prims: u64,
}

impl RenderStats {
    /// The time spent tracing: `elapsed` less `setup` and `build`.
    pub fn trace_time(&self) -> Duration {
        self.elapsed.saturating_sub(self.setup + self.build)
    }

    /// Millions of rays per second over [`RenderStats::trace_time`].
    pub fn mrays_per_s(&self) -> f64 {
        self.rays as f64 / self.trace_time().as_secs_f64().max(1e-9) / 1e6
    }
}
