//! The entry points before [`GpuRenderer::run`], kept as thin wrappers for one release.

use super::{GpuRenderer, ShaderChoice};
use crate::{Render, Result, Scene};

impl GpuRenderer {
    /// Like [`GpuRenderer::render`], calling `progress(done, total)` after each dispatch, in
    /// camera samples (pixels times samples per pixel).
    #[deprecated(note = "use GpuRenderer::run with a Request")]
    pub fn render_with_progress(
        &self,
        scene: &Scene,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        Ok(self
            .run(&crate::Request::new(scene).progress(progress))?
            .render)
    }

    /// Renders with a chosen shader variant (see [`ShaderChoice`]), reporting progress as
    /// [`GpuRenderer::render_with_progress`] does.
    #[deprecated(note = "use GpuRenderer::run with a Request")]
    pub fn render_with(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        let request = crate::Request::new(scene).shader(choice).progress(progress);
        Ok(self.run(&request)?.render)
    }

    /// Renders only `region` of the scene's image ([`crate::Region`]): the plan's tiles are
    /// cut from the region alone, and each pixel keeps its place in the full image (its sample
    /// positions), so the result is that part of the full render, bit for bit.
    #[deprecated(note = "use GpuRenderer::run with a Request")]
    pub fn render_region(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        region: crate::Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<Render> {
        let request = crate::Request::new(scene).shader(choice).region(region);
        Ok(self.run(&request.progress(progress))?.render)
    }

    /// Like [`GpuRenderer::render_region`], with an adaptive render's decisions and rays per
    /// pixel ([`crate::adaptive::Outcome`]; None when the scene is not adaptive).
    #[deprecated(note = "use GpuRenderer::run with a Request")]
    pub fn render_outcome(
        &self,
        scene: &Scene,
        choice: ShaderChoice,
        region: crate::Region,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
        let request = crate::Request::new(scene).shader(choice).region(region);
        crate::request::pair(self.run(&request.progress(progress)))
    }
}
