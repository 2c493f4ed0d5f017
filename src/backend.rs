//! One way to call either backend, [`Backend`].

#[cfg(feature = "gpu")]
use crate::gpu::{GpuRenderer, ShaderChoice};
use crate::{Region, Render, Result, Scene};

/// Which backend renders a scene, called the same way for both: the command line, `bench` and
/// the tests choose one and call [`Backend::run`] (or [`Backend::render`] for a whole image).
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
    /// A GPU, with a choice of shader variant ([`GpuRenderer::run`]).
    #[cfg(feature = "gpu")]
    Gpu(&'a GpuRenderer, ShaderChoice),
    /// Never made: holds the lifetime when the crate is built without its GPU backend.
    #[cfg(not(feature = "gpu"))]
    #[doc(hidden)]
    NoGpu(std::convert::Infallible, std::marker::PhantomData<&'a ()>),
}

impl Backend<'_> {
    /// The one call both backends take: renders what `request` asks ([`crate::Request`]). A
    /// GPU renders with this backend's shader variant, whatever the request's.
    pub fn run(&self, request: &crate::Request) -> Result<crate::Rendered> {
        match self {
            Backend::Cpu => crate::cpu::run(request),
            #[cfg(feature = "gpu")]
            Backend::Gpu(gpu, choice) => gpu.run(&crate::Request {
                shader: *choice,
                ..*request
            }),
            #[cfg(not(feature = "gpu"))]
            Backend::NoGpu(never, _) => match *never {},
        }
    }

    /// Renders `scene`, calling `progress(done, total)` in camera samples as work finishes
    /// ([`Backend::run`] of a request for all of it).
    pub fn render(&self, scene: &Scene, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<Render> {
        Ok(self
            .run(&crate::Request::new(scene).progress(progress))?
            .render)
    }

    /// Renders only `region` of `scene`'s image (see [`Region`]).
    #[deprecated(note = "use Backend::run with a Request")]
    pub fn render_region(
        &self,
        scene: &Scene,
        region: Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        let request = crate::Request::new(scene).region(region).progress(progress);
        Ok(self.run(&request)?.render)
    }

    /// Like [`Backend::render_region`], with an adaptive render's decisions.
    #[deprecated(note = "use Backend::run with a Request")]
    pub fn render_outcome(
        &self,
        scene: &Scene,
        region: Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
        let request = crate::Request::new(scene).region(region).progress(progress);
        crate::request::pair(self.run(&request))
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
