//! One result type for both backends, [`Render`] (the way to call either is
//! [`crate::Backend`], a region of the image [`crate::Region`]).

use std::time::Duration;

use crate::Image;

/// A finished render, on either backend: the image and what it cost.
#[derive(Clone, Debug, PartialEq)]
pub struct Render {
    /// The image: linear RGB, each pixel the mean of its samples.
    pub image: Image,
    /// Rays traced and where the time went.
    pub stats: RenderStats,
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
