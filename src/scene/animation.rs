//! Camera paths: the `[animation]` table and `[[camera.keys]]` of a scene file. Frame k of a
//! path is the scene with the camera [`Animation::camera_at`] gives for k, and renders bit for
//! bit like a scene file with that camera ([`Scene::frame`]).
//!
//! The rule, for frame f (an integer, 0 <= f < frames) and keys at frames k_0 < k_1 < ... <
//! k_m (m >= 1), each value (position, look_at, up, fov) on its own:
//!
//! - at or before k_0 the value of key 0, at or after k_m that of key m;
//! - between k_i and k_(i+1), with s = (f - k_i) / (k_(i+1) - k_i) in [0, 1]:
//!   - `linear`: P_i + s (P_(i+1) - P_i);
//!   - `catmull-rom` (uniform, over the key's index, passing through every key):
//!     0.5 (2 P_i + (P_(i+1) - P_(i-1)) s + (2 P_(i-1) - 5 P_i + 4 P_(i+1) - P_(i+2)) s^2 +
//!     (3 P_i - P_(i-1) - 3 P_(i+1) + P_(i+2)) s^3), where P_(-1) = P_0 and P_(m+1) = P_m
//!     (the end keys repeated).
//!
//! All in f64, in this order of operations, so that outside tests can compute the same camera.

use glam::DVec3;

use super::{Camera, Scene};

/// How values between keys are interpolated (`[animation] interpolation`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Interpolation {
    /// Straight lines between keys (the default).
    #[default]
    Linear,
    /// A uniform Catmull-Rom spline through the keys: smooth at every key.
    CatmullRom,
}

impl Interpolation {
    /// The scene file's names, in order.
    pub const NAMES: [&'static str; 2] = ["linear", "catmull-rom"];

    /// The interpolation a name means.
    pub fn from_name(name: &str) -> Option<Interpolation> {
        match name {
            "linear" => Some(Interpolation::Linear),
            "catmull-rom" => Some(Interpolation::CatmullRom),
            _ => None,
        }
    }
}

/// One `[[camera.keys]]` table: the camera at `frame`, the values it leaves out taken from
/// `[camera]`.
#[derive(Clone, Debug, PartialEq)]
pub struct CameraKey {
    /// The frame, 0 <= frame < frames.
    pub frame: u32,
    /// The camera at it.
    pub camera: Camera,
}

/// A camera path (`[animation]` with `[[camera.keys]]`).
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Frames 0..frames.
    pub frames: u32,
    /// At least two keys, at increasing frames.
    pub keys: Vec<CameraKey>,
    /// Between keys.
    pub interpolation: Interpolation,
}

/// The most frames an animation may have.
pub const MAX_FRAMES: u32 = 1_000_000;

impl Animation {
    /// The camera at `frame` (the module's rule).
    pub fn camera_at(&self, frame: u32) -> Camera {
        let keys = &self.keys;
        let Some(first) = keys.first() else {
            return Camera::default();
        };
        let last = &keys[keys.len() - 1];
        if frame <= first.frame {
            return first.camera.clone();
        }
        if frame >= last.frame {
            return last.camera.clone();
        }
        // The segment [k_i, k_(i+1)) holding frame, by bisection (a path may have 1e5 keys and
        // a million frames, each checked at load): k_0 < frame < k_m here, so 1 <= j <= m - 1.
        let j = keys.partition_point(|k| k.frame <= frame);
        let i = j.saturating_sub(1).min(keys.len() - 2);
        let (a, b) = (&keys[i], &keys[i + 1]);
        let s = (frame - a.frame) as f64 / (b.frame - a.frame) as f64;
        let prev = &keys[i.saturating_sub(1)].camera;
        let next = &keys[(i + 2).min(keys.len() - 1)].camera;
        let (p0, p1, p2, p3) = (prev, &a.camera, &b.camera, next);
        match self.interpolation {
            Interpolation::Linear => Camera {
                position: lerp(p1.position, p2.position, s),
                look_at: lerp(p1.look_at, p2.look_at, s),
                up: lerp(p1.up, p2.up, s),
                fov: p1.fov + s * (p2.fov - p1.fov),
            },
            Interpolation::CatmullRom => {
                let v = |f: fn(&Camera) -> DVec3| catmull_rom(f(p0), f(p1), f(p2), f(p3), s);
                let fov = catmull_rom(
                    DVec3::splat(p0.fov),
                    DVec3::splat(p1.fov),
                    DVec3::splat(p2.fov),
                    DVec3::splat(p3.fov),
                    s,
                )
                .x;
                Camera {
                    position: v(|c| c.position),
                    look_at: v(|c| c.look_at),
                    up: v(|c| c.up),
                    fov,
                }
            }
        }
    }
}

fn lerp(a: DVec3, b: DVec3, s: f64) -> DVec3 {
    a + s * (b - a)
}

fn catmull_rom(p0: DVec3, p1: DVec3, p2: DVec3, p3: DVec3, s: f64) -> DVec3 {
    let s2 = s * s;
    let s3 = s2 * s;
    0.5 * (2.0 * p1
        + (p2 - p0) * s
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * s2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * s3)
}

impl Scene {
    /// Frame `k` of the scene's camera path: the scene with the camera of that frame and no
    /// path, which renders bit for bit like a scene file with that camera. Without a path, the
    /// scene itself.
    pub fn frame(&self, k: u32) -> Scene {
        let mut s = self.clone();
        if let Some(a) = s.animation.take() {
            s.camera = a.camera_at(k);
        }
        s
    }

    /// The frames of the scene's camera path (1 without one).
    pub fn frame_count(&self) -> u32 {
        self.animation.as_ref().map_or(1, |a| a.frames)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn path(interpolation: Interpolation) -> Animation {
        let key = |frame, x: f64, fov| CameraKey {
            frame,
            camera: Camera {
                position: DVec3::new(x, 0.0, 4.0),
                fov,
                ..Camera::default()
            },
        };
        Animation {
            frames: 10,
            keys: vec![key(0, 0.0, 40.0), key(4, 2.0, 60.0), key(8, 2.0, 40.0)],
            interpolation,
        }
    }

    #[test]
    fn keys_are_passed_through_and_ends_are_held() {
        for i in [Interpolation::Linear, Interpolation::CatmullRom] {
            let a = path(i);
            assert_eq!(a.camera_at(0), a.keys[0].camera);
            assert_eq!(a.camera_at(4), a.keys[1].camera);
            assert_eq!(a.camera_at(8), a.keys[2].camera);
            assert_eq!(a.camera_at(9), a.keys[2].camera);
        }
    }

    #[test]
    fn linear_is_a_straight_line_and_catmull_rom_is_smooth() {
        let a = path(Interpolation::Linear);
        assert_eq!(a.camera_at(2).position.x, 1.0);
        assert_eq!(a.camera_at(2).fov, 50.0);
        assert_eq!(a.camera_at(6).position.x, 2.0);
        // Catmull-Rom overshoots past the middle key (the curve keeps its slope through it)
        // where the linear path stays flat.
        let c = path(Interpolation::CatmullRom);
        assert!(c.camera_at(5).position.x > 2.0, "{:?}", c.camera_at(5));
        // At s = 1/2 of the first segment: 0.5 (2 P1 + (P2 - P0) / 2 + ...) by hand.
        let x = 0.5 * (0.0 + 2.0 * 0.5 + (0.0 - 0.0 + 8.0 - 2.0) * 0.25 + (-6.0 + 2.0) * 0.125);
        assert_eq!(c.camera_at(2).position.x, x);
    }
}
