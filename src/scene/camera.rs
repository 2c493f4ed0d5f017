//! The pinhole camera (the `[camera]` table) and the frame its rays are cast in.

use glam::DVec3;

use super::check::{FieldError, Kind, check_finite, check_vec};

/// A pinhole camera (the `[camera]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: DVec3,
    /// Point the camera looks at.
    pub look_at: DVec3,
    /// Approximate up direction; must not be parallel to the view direction.
    pub up: DVec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            position: DVec3::new(0.0, 0.0, 3.9),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov: 40.0,
        }
    }
}

/// The orthonormal frame of a camera: forward, right and true up, as docs/scene-format.md defines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// normalize(look_at - position).
    pub forward: DVec3,
    /// normalize(forward x up).
    pub right: DVec3,
    /// right x forward.
    pub up: DVec3,
    /// tan(fov / 2).
    pub tan_half_fov: f64,
}

impl CameraBasis {
    /// The unit direction of the camera ray through the point (px, py) of a `width` x
    /// `height` image, in pixels from its top-left corner (a pixel's centre is x + 0.5), as the
    /// scene format defines it (docs/scene-format.md, "Camera rays and sampling"). The one formula of the
    /// reference and of the tests; the shader has its own in f32.
    pub fn direction(&self, px: f64, py: f64, width: u32, height: u32) -> DVec3 {
        let (w, h) = (width as f64, height as f64);
        let sx = (2.0 * px / w - 1.0) * self.tan_half_fov * w / h;
        let sy = (1.0 - 2.0 * py / h) * self.tan_half_fov;
        (sx * self.right + sy * self.up + self.forward).normalize()
    }
}

impl Camera {
    /// The camera's frame, or why it has none (position equal to look_at, up parallel to the
    /// view direction or zero, fov out of range, non-finite numbers).
    pub fn basis(&self) -> Result<CameraBasis, FieldError> {
        check_vec("position", self.position, Kind::Geometry)?;
        check_vec("look_at", self.look_at, Kind::Geometry)?;
        check_vec("up", self.up, Kind::Geometry)?;
        check_finite("fov", self.fov, Kind::Geometry)?;
        let to = self.look_at - self.position;
        if !to.is_finite() || to.length() == 0.0 {
            return Err(FieldError::new(
                "look_at",
                "camera look_at equals its position: there is no view direction",
            ));
        }
        let forward = to.normalize();
        let side = forward.cross(self.up);
        // Relative test: |f x up| = |up| sin(angle); below 1e-9 |up| the frame is meaningless.
        if side.length() <= 1e-9 * self.up.length() || self.up.length_squared() == 0.0 {
            return Err(FieldError::new(
                "up",
                "camera up is zero or parallel to the view direction",
            ));
        }
        if !(self.fov > 0.0 && self.fov < 180.0) {
            return Err(FieldError::new(
                "fov",
                format!("camera fov must be in (0, 180) degrees, got {}", self.fov),
            ));
        }
        let right = side.normalize();
        Ok(CameraBasis {
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (self.fov.to_radians() * 0.5).tan(),
        })
    }
}
