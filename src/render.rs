//! One result type for both backends, [`Render`], one way to call either, [`Backend`], and
//! what a command loads a scene for, [`Work`], with the memory that takes.

#[cfg(feature = "gpu")]
use crate::gpu::{GpuRenderer, ShaderChoice};
use std::time::Duration;

use crate::scene::Shape;
use crate::{Error, Image, Result, Scene};

/// A rectangle of an image's pixels: columns `x .. x + width`, rows `y .. y + height` of the
/// full `scene.render.width` x `scene.render.height` image. A render of a region is that part
/// of the full render, bit for bit: every pixel keeps the sample positions of its place in
/// the full image (its sample positions are keyed by `y * full width + x`), so regions rendered
/// anywhere put together give the whole image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// The left column.
    pub x: u32,
    /// The top row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Region {
    /// The whole of a `width` x `height` image.
    pub fn full(width: u32, height: u32) -> Region {
        Region {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// Whether this is the whole of a `width` x `height` image.
    pub fn is_full(&self, width: u32, height: u32) -> bool {
        *self == Region::full(width, height)
    }

    /// Refuses an empty region or one that reaches outside a `width` x `height` image,
    /// with the numbers ([`Region::problem`]).
    pub fn check(&self, width: u32, height: u32) -> Result<()> {
        match self.problem(width, height) {
            Some(p) => Err(Error::Invalid(format!("region {p}"))),
            None => Ok(()),
        }
    }

    /// What is wrong with this region of a `width` x `height` image, if anything, in words
    /// that begin with the region: `40,0,32,32 is outside the 64x64 image: ...`.
    pub fn problem(&self, width: u32, height: u32) -> Option<String> {
        let r = self;
        let at = format!("{},{},{},{}", r.x, r.y, r.width, r.height);
        if r.width == 0 || r.height == 0 {
            return Some(format!(
                "{at} is empty: its width and height must be at least 1"
            ));
        }
        let right = r.x as u64 + r.width as u64;
        let bottom = r.y as u64 + r.height as u64;
        if right > width as u64 || bottom > height as u64 {
            return Some(format!(
                "{at} is outside the {width}x{height} image: it reaches column {} and row {}, \
                 the image's last are {} and {}",
                right - 1,
                bottom - 1,
                width.saturating_sub(1),
                height.saturating_sub(1)
            ));
        }
        None
    }
}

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

    /// Renders only `region` of `scene`'s image (see [`Region`]): the image is
    /// `region.width` x `region.height`, equal to that part of [`Backend::render`]'s.
    ///
    /// ```
    /// use whitted::{Backend, Region, Scene};
    ///
    /// let mut scene = Scene::builtin("cornell").unwrap();
    /// (scene.render.width, scene.render.height) = (16, 16);
    /// let full = Backend::Cpu.render(&scene, &|_, _| {}).unwrap().image;
    /// let region = Region { x: 4, y: 8, width: 8, height: 4 };
    /// let part = Backend::Cpu.render_region(&scene, region, &|_, _| {}).unwrap().image;
    /// assert_eq!((part.width, part.height), (8, 4));
    /// assert_eq!(part.get(0, 0), full.get(4, 8));
    /// ```
    pub fn render_region(
        &self,
        scene: &Scene,
        region: Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        match self {
            Backend::Cpu => crate::cpu::render_region(scene, region, progress),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu, choice) => gpu.render_region(scene, *choice, region, progress),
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
    /// and when the pipeline came from the cache), the driver's own compilation included.
    pub setup: Duration,
    /// Of `setup`, the driver's compilation of the pipelines' code, measured by a warm-up
    /// dispatch of each new pipeline (llvmpipe compiles at a pipeline's first dispatch, and
    /// from its on-disk cache when it has the code already: see `MESA_SHADER_CACHE_DIR`).
    pub driver_compile: Duration,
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
    /// How the closest hits and shadows were found: the software BVH (the CPU reference's
    /// and the GPU's own traversal) or the GPU's ray queries ([`crate::Accel`]).
    pub traversal: Traversal,
}

/// The traversal a render used ([`RenderStats::traversal`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Traversal {
    /// The project's own BVH (and flat loops), traversed by the renderer's own code.
    #[default]
    Software,
    /// The GPU adapter's acceleration structures, through ray queries.
    Hardware,
}

impl Traversal {
    /// Its name in the summary line and the bench tables.
    pub fn name(self) -> &'static str {
        match self {
            Traversal::Software => "software",
            Traversal::Hardware => "hardware",
        }
    }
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

/// What a scene is loaded for, which sets how much memory it takes
/// ([`Work::memory_estimate`]): a backend and an output format, which the render layer
/// knows and the scene model does not.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// A render on the CPU reference, into a PNG or (`exr`) an EXR.
    Cpu {
        /// Whether the output is an EXR file.
        exr: bool,
    },
    /// A render on the GPU, into either format.
    Gpu,
    /// Both backends and their difference (`compare`, and `bench`).
    Compare,
}

impl Work {
    /// A generous estimate of the peak memory of this work on `scene`, in bytes: a fixed part,
    /// and parts per pixel and per object, as measured at 1024x1024 and 4096x4096 and with a
    /// mesh of 1e6 triangles (README, "Memory"), with about a quarter more for safety.
    pub fn memory_estimate(self, scene: &Scene) -> u64 {
        // Measured peaks: CPU 15.2 B/px (PNG), 34.4 (EXR), plus about 10 MB; GPU 36.6 B/px
        // plus 157 MB (lavapipe and LLVM); compare 111 B/px at 4096x4096. Per object: CPU
        // about 200 B, and a copy of the objects (88 B each) where the reference moves the
        // scene to its far origin; GPU and compare about 410, and the CPU tracer of the
        // ray-tree probe where it runs.
        const MIB: u64 = 1 << 20;
        let (fixed, per_pixel, per_object) = match self {
            Work::Cpu { exr: false } => (64 * MIB, 20, 352),
            Work::Cpu { exr: true } => (64 * MIB, 44, 352),
            Work::Gpu => (256 * MIB, 48, 640),
            Work::Compare => (256 * MIB, 128, 640),
        };
        let pixels = scene.render.width as u64 * scene.render.height as u64;
        // A smooth triangle's vertex normals live in a box of their own (72 bytes and the
        // allocator's share), copied with the scene where the reference moves it, and 12
        // bytes more on the GPU: 256 bytes, not measured, as generous as the rest.
        let smooth = scene
            .objects
            .iter()
            .filter(|o| matches!(o.shape, Shape::SmoothTriangle { .. }))
            .count() as u64;
        // A mesh defined for instances costs what its triangles cost as objects, once (and
        // a tree of its own); each instance a record and a node of the top-level tree, 256
        // bytes generous.
        let defined: u64 = scene
            .meshes
            .iter()
            .map(|m| {
                let n = m.triangles.len() as u64;
                n * per_object + if m.normals.is_some() { n * 256 } else { 0 }
            })
            .sum();
        fixed
            + pixels * per_pixel
            + scene.objects.len() as u64 * per_object
            + smooth * 256
            + defined
            + scene.instances.len() as u64 * 256
    }
}
