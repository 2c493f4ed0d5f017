//! `whitted`: recursive (Whitted-style) ray tracing on the GPU through a WGSL compute shader,
//! checked against a CPU reference renderer in the same crate.
//!
//! The pieces, in the order data flows through them:
//!
//! - [`Scene`]: the neutral model (objects, lights, materials, camera, render settings), loaded
//!   from the TOML scene format (docs/scene-format.md) or built in code.
//! - `GpuRenderer` (feature `gpu`, on by default): the product. It packs the scene into
//!   storage buffers (`src/gpu/layout/`), composes a compute shader that holds only what the
//!   scene uses (`src/gpu/shader/`, from the files of `shaders/`), and evaluates every pixel's
//!   ray tree iteratively with an explicit bounce stack, in f32, in tiles of dispatches that no
//!   driver loop limit can cut short (`src/gpu/budget.rs`).
//! - [`Backend`] and [`Render`]: either backend called the same way, and what a render gives.
//! - [`cpu::render`]: the reference renderer, a recursive `trace` in f64 on all cores, which
//!   the GPU's images are measured against ([`metrics::difference`]).
//! - [`raytree`] and [`memory`]: what a render may cost, checked before it starts.
//! - [`Image`]: a linear float RGB image, written as PNG (8-bit, sRGB-encoded unless asked
//!   linear) or EXR (linear f32).
//!
//! ```no_run
//! // On the GPU (needs an adapter: lavapipe will do), against the reference.
//! use whitted::{Backend, GpuRenderer, Render, Scene, metrics};
//!
//! let mut scene = Scene::builtin("cornell").unwrap();
//! scene.render.width = 64;
//! scene.render.height = 64;
//! let gpu = GpuRenderer::new()?;
//! // Either backend, called the same way; a render is its image and its stats.
//! let Render { image: gpu_image, .. } = Backend::Gpu(&gpu, Default::default()).render(&scene, &|_, _| {})?;
//! let Render { image: cpu_image, .. } = Backend::Cpu.render(&scene, &|_, _| {})?;
//! let d = metrics::difference(&cpu_image, &gpu_image)?;
//! println!("max abs error {}", d.max_abs);
//! # Ok::<(), whitted::Error>(())
//! ```
//!
//! ```
//! use whitted::{Render, Scene, cpu};
//!
//! let mut scene = Scene::builtin("cornell").unwrap();
//! scene.render.width = 32;
//! scene.render.height = 32;
//! let Render { image, stats } = cpu::render(&scene).unwrap();
//! assert_eq!((image.width, image.height), (32, 32));
//! assert!(stats.rays >= 32 * 32);
//! ```

/// The vector type of the library's API ([`glam::DVec3`]), re-exported so that a user need
/// not add glam and match its version.
pub use glam;

pub mod adaptive;
mod backend;
#[cfg(feature = "bench")]
pub mod bench;
pub mod bvh;
pub mod cpu;
#[cfg(feature = "bench")]
mod font;
#[doc(hidden)] // for the binary and the tests, not part of the library's API
pub mod fsio;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod image;
pub mod memory;
pub use scene::mesh;
pub mod metrics;
#[doc(hidden)] // the binary's allocator
pub mod oom;
pub mod parity;
pub mod raytree;
mod region;
mod render;
#[doc(hidden)] // what the command line shows of two images (compare's sheet and heat map)
#[cfg(feature = "bench")]
pub mod report;
mod request;
pub mod rules;
#[doc(hidden)] // for the tests that check the GPU's sample positions against it
pub mod sample;
pub mod scene;
pub mod tracer;

pub use crate::backend::Backend;
#[cfg(feature = "gpu")]
pub use crate::gpu::GpuRenderer;
pub use crate::region::Region;
pub use crate::render::{AdaptiveStats, Render, RenderStats, Traversal, Work, render_id};
pub use crate::request::{Progress, Rendered, Request};

/// `text` as it may be shown in a one-line message: control characters (ANSI escapes, line
/// breaks) and the Unicode bidirectional controls written as `\u{..}` escapes, and text past
/// `max` characters cut short with the count of what was left out.
pub fn escape(text: &str, max: usize) -> String {
    let mut out = String::new();
    let total = text.chars().count();
    for (shown, c) in text.chars().enumerate() {
        if shown == max {
            out.push_str(&format!("... ({} more characters)", total - max));
            break;
        }
        let bidi = matches!(c, '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{200e}' | '\u{200f}' | '\u{061c}');
        if c.is_control() || bidi {
            out.push_str(&format!("\\u{{{:x}}}", c as u32));
        } else {
            out.push(c);
        }
    }
    out
}

/// A number as a one-line message writes it: four significant digits, in plain decimals from
/// 0.001 to below 1e6 (`65536`, `0.5`, `33.45`), else in exponent form without trailing zeros
/// (`1e9`, `1.175e-38`).
pub fn short(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let e = format!("{v:.3e}");
    let Some((m, x)) = e.split_once('e') else {
        return e;
    };
    let x: i32 = x.parse().unwrap_or(0);
    if v.fract() == 0.0 && v.abs() < 1e6 {
        return format!("{v}");
    }
    if (-3..6).contains(&x) {
        return format!("{}", e.parse::<f64>().unwrap_or(v));
    }
    let m = if m.contains('.') {
        m.trim_end_matches('0').trim_end_matches('.')
    } else {
        m
    };
    format!("{m}e{x}")
}

pub use crate::image::Image;
pub use crate::scene::{
    Accel, Camera, Instance, Light, Material, MaterialId, MaterialKind, MeshDef, MeshId,
    MeshTransform, Numerics, Object, RayOffset, RenderSettings, Scene, Shape, SphereFormula,
};

/// Everything that can go wrong in the library. Each variant says what and where.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene file (or string) is malformed or invalid; `line` and `column` are 1-based.
    #[error("{origin}:{line}:{column}: {message}")]
    Scene {
        /// The file path, or a name such as `<string>` or `builtin:cornell`.
        origin: String,
        /// 1-based line of the offending text.
        line: usize,
        /// 1-based column (in characters) of the offending text.
        column: usize,
        /// What is wrong.
        message: String,
    },
    /// A scene built in code breaks a rule (there is no file position to report).
    #[error("invalid scene: {0}")]
    Invalid(String),
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file involved.
        path: String,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A mesh file could not be read or is malformed (tobj reports no line numbers).
    #[error("mesh file {path}: {message}")]
    Mesh {
        /// The OBJ file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// Encoding an image failed, or the output path is not usable.
    #[error("{path}: {message}")]
    Output {
        /// The output file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// An environment variable of the library's (WHITTED_MAX_RAYS, WHITTED_MAX_MEMORY,
    /// WHITTED_FAULT) holds what it cannot read; the message names it and what it expects.
    #[error("{0}")]
    Environment(String),
    /// No GPU adapter could be found (the message says how to install one).
    #[error("{0}")]
    NoAdapter(String),
    /// The GPU failed: shader compilation, a device loss, a readback.
    #[error("{0}")]
    Gpu(String),
    /// The scene needs more than the device allows.
    #[error("{0}")]
    Limits(String),
    /// There is no scene built in under that name.
    #[error("unknown built-in scene `{0}` (built in: {names})", names = scene::BUILTIN_NAMES.join(", "))]
    UnknownBuiltin(String),
}

/// Shorthand for results whose error is [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
