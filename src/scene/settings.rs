//! Per-render settings (the `[render]` table) and the numerical methods both renderers use.

use glam::DVec3;

use super::check::{FieldError, Kind, check_finite, check_range, check_vec};
use super::limits;

/// Per-render settings (the `[render]` table), read alike by both backends.
#[derive(Clone, PartialEq)]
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
    /// Adaptive supersampling (`[render] adaptive`): 0 is off (the `samples` positions);
    /// T in (0, 1] takes each pixel's corner samples and splits a square into four where
    /// its corners' 8-bit codes differ by more than T in some channel ([`crate::adaptive`]
    /// has the exact rule). `samples` is then unused.
    pub adaptive: f64,
    /// How many times an adaptive pixel may be split (`[render] adaptive_depth`), 1..=4.
    pub adaptive_depth: u32,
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
            adaptive: 0.0,
            adaptive_depth: 2,
            numerics: Numerics::default(),
            accel: Accel::Auto,
            png: crate::image::PngEncoding::Srgb,
        }
    }
}

/// As derived, but the adaptive settings are written only where adaptive sampling is on: so a
/// render's id ([`crate::render_id`], which hashes the scene's Debug text) is what it was
/// before they existed, and tiles of the same render by either version stitch.
impl std::fmt::Debug for RenderSettings {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut d = f.debug_struct("RenderSettings");
        d.field("width", &self.width)
            .field("height", &self.height)
            .field("samples", &self.samples)
            .field("max_depth", &self.max_depth)
            .field("background", &self.background)
            .field("ambient", &self.ambient)
            .field("min_weight", &self.min_weight);
        if self.is_adaptive() {
            d.field("adaptive", &self.adaptive)
                .field("adaptive_depth", &self.adaptive_depth);
        }
        d.field("numerics", &self.numerics)
            .field("accel", &self.accel)
            .field("png", &self.png)
            .finish()
    }
}

impl RenderSettings {
    /// Whether adaptive supersampling is on (`adaptive` > 0).
    pub fn is_adaptive(&self) -> bool {
        self.adaptive > 0.0
    }

    /// How pixels are sampled, in a summary line's words: `4 spp`, or `adaptive 1/64 levels 2`
    /// (the threshold as a fraction where it is one exactly).
    pub fn sampling(&self) -> String {
        if !self.is_adaptive() {
            return format!("{} spp", self.samples);
        }
        let n = (1.0 / self.adaptive).round();
        let t = if n >= 1.0 && 1.0 / n == self.adaptive {
            format!("1/{n}")
        } else {
            format!("{}", self.adaptive)
        };
        format!("adaptive {t} levels {}", self.adaptive_depth)
    }

    /// Camera samples along a pixel's side at the finest: 2^adaptive_depth when adaptive,
    /// else the side of the `samples` grid.
    pub fn samples_per_side(&self) -> u32 {
        if self.is_adaptive() {
            1 << self.adaptive_depth.min(limits::MAX_ADAPTIVE_DEPTH)
        } else {
            crate::sample::grid(self.samples).0
        }
    }

    /// The most camera samples a render can take: pixels times samples, or when adaptive the
    /// whole lattice of its finest squares' corners, (W 2^D + 1) (H 2^D + 1).
    pub fn camera_samples_bound(&self) -> f64 {
        let (w, h) = (self.width as f64, self.height as f64);
        if self.is_adaptive() {
            let s = self.samples_per_side() as f64;
            (w * s + 1.0) * (h * s + 1.0)
        } else {
            w * h * self.samples as f64
        }
    }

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
        check_range(
            "adaptive_depth",
            self.adaptive_depth,
            1,
            limits::MAX_ADAPTIVE_DEPTH,
        )?;
        if !(self.adaptive.is_finite() && (0.0..=1.0).contains(&self.adaptive)) {
            return Err(FieldError::new(
                "adaptive",
                format!(
                    "adaptive must be 0 (off) or a threshold in (0, 1] (1/255 is one step of \
                     an 8-bit channel), got {}",
                    self.adaptive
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
