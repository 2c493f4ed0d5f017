//! Per-render settings (the `[render]` table) and the numerical methods both renderers use.

use glam::DVec3;

use super::check::{FieldError, Kind, check_finite, check_range, check_vec};
use super::limits;

/// Per-render settings (the `[render]` table), read alike by both backends.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels, 1..=16384.
    pub width: u32,
    /// Image height in pixels, 1..=16384.
    pub height: u32,
    /// Rays per pixel, 1..=4096 (1 = through the pixel centre).
    pub samples: u32,
    /// Secondary rays allowed along one camera path, 0..=64.
    pub max_depth: u32,
    /// Colour returned by a ray that hits nothing (linear RGB).
    pub background: DVec3,
    /// Ambient light intensity Ia (linear RGB).
    pub ambient: DVec3,
    /// Adaptive tree depth (Hall and Greenberg 1983): a secondary ray whose weight - the
    /// product of the tints and Fresnel factors along its path, the largest magnitude of its
    /// RGB components - is below this is not traced (it contributes black). 0 traces every
    /// ray; otherwise at least f32's smallest normal number, 1.2e-38.
    pub min_weight: f64,
    /// How both renderers guard against rounding error. Not part of the scene file: the
    /// robust default is what the format means; the naive variants exist to measure what the
    /// care buys (`whitted compare` and `whitted bench` take them as flags).
    pub numerics: Numerics,
    /// How the GPU backend finds the closest hit and shadows: its own BVH in the shader, or
    /// the adapter's ray queries (`[render] accel`). The CPU reference ignores it.
    pub accel: Accel,
    /// How a PNG of the render encodes its values (`[render] png`; `--linear` and `--srgb`
    /// override it): sRGB by default. Does not change the render, only its PNG file.
    pub png: crate::image::PngEncoding,
}

/// The GPU's traversal (`[render] accel`, `--accel`): where the closest-hit and shadow queries
/// go. Both follow the same rules and agree with the CPU reference within the parity bounds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Accel {
    /// The hardware traversal where it is expected to pay: an adapter with ray queries that
    /// is not a CPU and has no loop cap (lavapipe has them, but runs them slower than the
    /// software traversal); else, and where the adapter's limits refuse the scene's
    /// structures, software.
    #[default]
    Auto,
    /// The shader's own traversal of the project's BVH, on every adapter.
    Software,
    /// Ray queries through the adapter's acceleration structures; an adapter without them is
    /// an error.
    Hardware,
}

impl Accel {
    /// The scene file's and command line's names, in order.
    pub const NAMES: [&'static str; 3] = ["auto", "software", "hardware"];

    /// The setting a name means.
    pub fn from_name(name: &str) -> Option<Accel> {
        match name {
            "auto" => Some(Accel::Auto),
            "software" => Some(Accel::Software),
            "hardware" => Some(Accel::Hardware),
            _ => None,
        }
    }
}

/// Numerical methods of intersection and ray spawning, on both backends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Numerics {
    /// How ray-sphere intersections are solved.
    pub sphere: SphereFormula,
    /// How a new ray's origin is moved off the surface it leaves.
    pub offset: RayOffset,
    /// Whether the GPU gets the scene moved (in f64) to its own origin
    /// ([`crate::rules::origin`]; the name is from when that was the camera), or in world
    /// coordinates rounded to f32. The CPU reference works in f64 either way (moved only far
    /// from the world's origin: [`crate::rules::placed`]).
    pub camera_relative: bool,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            sphere: SphereFormula::Stable,
            offset: RayOffset::Scaled,
            camera_relative: true,
        }
    }
}

impl Numerics {
    /// Whether these are the robust defaults.
    pub fn is_robust(&self) -> bool {
        *self == Numerics::default()
    }
}

/// The ray-sphere solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SphereFormula {
    /// Haines et al. (Ray Tracing Gems ch. 7): no catastrophic cancellation.
    #[default]
    Stable,
    /// The textbook (-b +- sqrt(b^2 - 4ac)) / 2a, which loses small far spheres in f32.
    Naive,
}

/// The self-intersection guard for secondary and shadow rays.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum RayOffset {
    /// Wachter & Binder (Ray Tracing Gems ch. 6): an offset proportional to the point's
    /// magnitude, along the geometric normal.
    #[default]
    Scaled,
    /// A fixed distance along the normal, whatever the scale of the scene.
    Fixed(f64),
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            samples: 1,
            max_depth: 5,
            background: DVec3::ZERO,
            ambient: DVec3::ONE,
            min_weight: 0.0,
            numerics: Numerics::default(),
            accel: Accel::Auto,
            png: crate::image::PngEncoding::Srgb,
        }
    }
}

impl RenderSettings {
    /// Checks the ranges of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        use limits::*;
        check_range("width", self.width, 1, MAX_DIMENSION)?;
        check_range("height", self.height, 1, MAX_DIMENSION)?;
        check_range("samples", self.samples, 1, MAX_SAMPLES)?;
        check_range("max_depth", self.max_depth, 0, MAX_DEPTH)?;
        check_vec("background", self.background, Kind::Radiometric)?;
        check_vec("ambient", self.ambient, Kind::Radiometric)?;
        check_finite("min_weight", self.min_weight, Kind::Radiometric)?;
        if self.min_weight < 0.0 {
            return Err(FieldError::new(
                "min_weight",
                format!("min_weight must be >= 0, got {}", self.min_weight),
            ));
        }
        // The GPU compares in f32: a smaller weight would round to 0 there, which means off.
        if self.min_weight > 0.0 && self.min_weight < f32::MIN_POSITIVE as f64 {
            return Err(FieldError::new(
                "min_weight",
                format!(
                    "min_weight must be 0 (off) or at least {:e}, got {:e}",
                    f32::MIN_POSITIVE,
                    self.min_weight
                ),
            ));
        }
        if let RayOffset::Fixed(e) = self.numerics.offset
            && !(e.is_finite() && e >= 0.0)
        {
            return Err(FieldError::new(
                "numerics",
                format!("a fixed ray offset must be finite and >= 0, got {e}"),
            ));
        }
        Ok(())
    }
}
