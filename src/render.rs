//! One result type for both backends, [`Render`] (the way to call either is
//! [`crate::Backend`], a region of the image [`crate::Region`]), and what a command loads a
//! scene for, [`Work`], with the memory that takes.

use std::time::Duration;

use crate::scene::Shape;
use crate::{Image, Scene};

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
    /// What an adaptive render's sampler did (None for the `samples` positions).
    pub adaptive: Option<AdaptiveStats>,
}

/// What an adaptive render's sampler did ([`crate::adaptive`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AdaptiveStats {
    /// Pixels rendered.
    pub pixels: u64,
    /// Of them, those split at least once.
    pub split: u64,
    /// Camera samples traced (lattice points).
    pub samples: u64,
    /// The most rays one pixel owns ([`crate::adaptive::Outcome::pixel_rays`]).
    pub max_pixel_rays: u64,
}

impl AdaptiveStats {
    /// The statistics of `o`.
    pub fn of(o: &crate::adaptive::Outcome) -> AdaptiveStats {
        AdaptiveStats {
            pixels: o.masks.len() as u64,
            split: o.split_pixels() as u64,
            samples: o.samples,
            max_pixel_rays: o.max_pixel_rays(),
        }
    }

    /// Its words in a summary line, with the render's `rays`: rays per pixel (mean and max),
    /// camera samples per pixel and the share of pixels split.
    pub fn words(&self, rays: u64) -> String {
        let px = self.pixels.max(1) as f64;
        format!(
            "rays/px {:.2} mean {} max, {:.3} camera samples/px, {:.1}% of pixels split",
            rays as f64 / px,
            self.max_pixel_rays,
            self.samples as f64 / px,
            100.0 * self.split as f64 / px
        )
    }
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
    /// mesh of 1e6 triangles (docs/command-line.md, "Memory"), with about a quarter more for safety.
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
        // Adaptive sampling keeps each pixel's sums, decisions and rays, the corner grid,
        // every level's points and a level's decisions: measured (the box at 1024x1024,
        // 1/255) 83 B a pixel on the CPU and 99 on the GPU at depth 2 (1.3 samples a pixel),
        // 159 and 170 at depth 4 (2.3); 128 and 16 per lattice step of a pixel's side allow
        // for the splitting of busier images.
        let per_pixel = if scene.render.is_adaptive() {
            per_pixel + 128 + 16 * scene.render.samples_per_side() as u64
        } else {
            per_pixel
        };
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

/// What identifies a render, as `whitted stitch` compares tiles: a 64-bit FNV-1a hash of the
/// scene as loaded (every object, material, light and setting that changes pixels, the image's
/// full size among them; not the region) and of `backend`, the renderer's own words (for the
/// GPU its adapter, driver, shader choice and traversal: tiles of two drivers differ in
/// their last bits).
pub fn render_id(scene: &Scene, backend: &str) -> u64 {
    /// FNV-1a fed with text as it is formatted (a mesh's scene is never held as text).
    struct Fnv(u64);
    impl std::fmt::Write for Fnv {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for b in s.bytes() {
                self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
            Ok(())
        }
    }
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    // Writing into the hash cannot fail.
    // The scene as its derived Debug wrote it before `check` (which changes no pixel) was
    // added, so that tiles of earlier binaries stitch with these.
    let Scene {
        render,
        camera,
        materials,
        objects,
        lights,
        meshes,
        instances,
        animation,
        check: _,
    } = scene;
    let _ = std::fmt::Write::write_fmt(
        &mut h,
        format_args!(
            "Scene {{ render: {render:?}, camera: {camera:?}, materials: {materials:?}, \
             objects: {objects:?}, lights: {lights:?}, meshes: {meshes:?}, instances: \
             {instances:?}, animation: {animation:?} }}\n{backend}"
        ),
    );
    h.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The id hashes the scene as its derived Debug wrote it before `check` was added: the
    /// text it formats is that Debug less the `check` field.
    #[test]
    fn a_render_id_does_not_see_the_check_table() {
        let mut s = Scene::builtin("cornell").unwrap();
        let derived = format!("{s:?}\ncpu");
        let old = derived.replace(", check: None }", " }");
        let fnv = |t: &str| {
            t.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
                (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
            })
        };
        assert_eq!(render_id(&s, "cpu"), fnv(&old));
        s.check = Some(crate::scene::bounds::Bounds::EXACT);
        assert_eq!(render_id(&s, "cpu"), fnv(&old));
    }
}
