//! One way to call either backend, [`Backend`].

#[cfg(feature = "gpu")]
use crate::gpu::{GpuRenderer, ShaderChoice};
use crate::{Region, Render, Result, Scene};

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

    /// Like [`Backend::render_region`], with an adaptive render's decisions and rays per
    /// pixel ([`crate::adaptive::Outcome`]; None when the scene is not adaptive).
    pub fn render_outcome(
        &self,
        scene: &Scene,
        region: Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
        match self {
            Backend::Cpu => crate::cpu::render_outcome(scene, region, progress),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu, choice) => gpu.render_outcome(scene, *choice, region, progress),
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
