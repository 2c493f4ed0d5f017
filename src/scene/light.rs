//! Point lights (the `[[lights]]` tables).

use glam::DVec3;

use super::check::{FieldError, Kind, check_finite, check_vec};

/// A point light (a `[[lights]]` table); no distance attenuation.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Where it is.
    pub position: DVec3,
    /// Its colour (linear RGB).
    pub color: DVec3,
    /// Multiplies `color`.
    pub intensity: f64,
}

impl Light {
    /// A white light of intensity 1 at `position`.
    pub fn new(position: DVec3) -> Light {
        Light {
            position,
            color: DVec3::ONE,
            intensity: 1.0,
        }
    }

    /// Il = color * intensity.
    pub fn radiance(&self) -> DVec3 {
        self.color * self.intensity
    }

    /// Checks the rules of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_vec("position", self.position, Kind::Geometry)?;
        check_vec("color", self.color, Kind::Radiometric)?;
        check_finite("intensity", self.intensity, Kind::Radiometric)
    }
}
