//! What a render is asked for, one [`Request`] for both backends: the scene, and optionally
//! the part of its image, the frame of its camera path, the shader variant and a progress
//! callback. [`crate::cpu::run`], [`crate::GpuRenderer::run`] and [`crate::Backend::run`] take
//! it and give a [`Rendered`]: the render, and an adaptive render's decisions.
//!
//! ```
//! use whitted::{Backend, Region, Request, Scene};
//!
//! let mut scene = Scene::builtin("cornell").unwrap();
//! (scene.render.width, scene.render.height) = (16, 16);
//! let full = Backend::Cpu.run(&Request::new(&scene)).unwrap().render.image;
//! let part = Region { x: 4, y: 8, width: 8, height: 4 };
//! let rendered = Backend::Cpu.run(&Request::new(&scene).region(part)).unwrap();
//! assert_eq!((rendered.render.image.width, rendered.render.image.height), (8, 4));
//! assert_eq!(rendered.render.image.get(0, 0), full.get(4, 8));
//! ```

use std::borrow::Cow;

use crate::{Region, Render, Result, Scene};

/// Which shader variant renders a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShaderChoice {
    /// Baked for scenes of at most 64 primitives (the GPU's `key::BAKE_LIMIT`), specialised
    /// otherwise.
    #[default]
    Auto,
    /// One shader for every scene: every primitive kind and material feature, the deepest
    /// stack, the scene in storage buffers.
    Generic,
    /// Only the primitive kinds and material features the scene uses, the stacks it needs
    /// (the BVH's rounded up to a power of two), the scene in storage buffers.
    Specialised,
    /// Specialised, and the primitives and lights written into the source as constants.
    Baked,
}

/// A progress callback: `(done, total)` in camera samples, from any thread.
pub type Progress<'a> = &'a (dyn Fn(u64, u64) + Sync);

fn no_progress(_: u64, _: u64) {}

/// One render asked of a backend.
#[derive(Clone, Copy)]
pub struct Request<'a> {
    /// The scene.
    pub scene: &'a Scene,
    /// The part of the image to render (the image is its size); None: all of it.
    pub region: Option<Region>,
    /// The frame of the scene's camera path to render ([`Scene::frame`]); None: the scene as
    /// it is.
    pub frame: Option<u32>,
    /// The GPU's shader variant (the CPU has one).
    pub shader: ShaderChoice,
    /// Called as work finishes.
    pub progress: Progress<'a>,
}

impl<'a> Request<'a> {
    /// All of `scene`'s image, the automatic shader variant, no progress.
    pub fn new(scene: &'a Scene) -> Request<'a> {
        Request {
            scene,
            region: None,
            frame: None,
            shader: ShaderChoice::Auto,
            progress: &no_progress,
        }
    }

    /// Only `region` of the image.
    pub fn region(mut self, region: Region) -> Request<'a> {
        self.region = Some(region);
        self
    }

    /// Frame `k` of the scene's camera path.
    pub fn frame(mut self, k: u32) -> Request<'a> {
        self.frame = Some(k);
        self
    }

    /// The GPU's shader variant.
    pub fn shader(mut self, choice: ShaderChoice) -> Request<'a> {
        self.shader = choice;
        self
    }

    /// A progress callback.
    pub fn progress(mut self, progress: Progress<'a>) -> Request<'a> {
        self.progress = progress;
        self
    }

    /// The scene to render (its frame, where one is asked for) and the region of it.
    pub(crate) fn resolved(&self) -> (Cow<'a, Scene>, Region) {
        let scene = match self.frame {
            Some(k) => Cow::Owned(self.scene.frame(k)),
            None => Cow::Borrowed(self.scene),
        };
        let r = &scene.render;
        let region = self.region.unwrap_or(Region::full(r.width, r.height));
        (scene, region)
    }
}

/// What a backend gives back for a [`Request`].
#[derive(Clone, Debug)]
pub struct Rendered {
    /// The image and its statistics.
    pub render: Render,
    /// An adaptive render's decisions and rays per pixel; None when the scene is not adaptive.
    pub outcome: Option<crate::adaptive::Outcome>,
}

impl Rendered {
    pub(crate) fn of((render, outcome): (Render, Option<crate::adaptive::Outcome>)) -> Rendered {
        Rendered { render, outcome }
    }
}

/// A request's result as the old entry points return it.
pub(crate) fn pair(r: Result<Rendered>) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
    r.map(|r| (r.render, r.outcome))
}
