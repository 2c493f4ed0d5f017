//! Axis-aligned boxes: the geometry of the scene model (a shape's bounds,
//! [`super::Shape::bounds`]) that the BVH, the rules (which size the scene by them) and the
//! GPU layout build on.

use glam::DVec3;

/// An axis-aligned box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    /// Smallest corner.
    pub min: DVec3,
    /// Largest corner.
    pub max: DVec3,
}

impl Aabb {
    /// The empty box (grows from nothing).
    pub const EMPTY: Aabb = Aabb {
        min: DVec3::INFINITY,
        max: DVec3::NEG_INFINITY,
    };

    pub(crate) fn grow(&mut self, b: &Aabb) {
        self.min = self.min.min(b.min);
        self.max = self.max.max(b.max);
    }

    pub(crate) fn grow_point(&mut self, p: DVec3) {
        self.min = self.min.min(p);
        self.max = self.max.max(p);
    }

    pub(crate) fn area(&self) -> f64 {
        let d = (self.max - self.min).max(DVec3::ZERO);
        2.0 * (d.x * d.y + d.y * d.z + d.z * d.x)
    }

    /// Entry and exit distances of the ray (origin `o`, reciprocal direction `inv`) within
    /// (0, t_max), if it meets the box. The exit is widened by 1 + 2 gamma(3) (pbrt's bound on
    /// the rounding error of the slab computation), so that no ray that meets the box is lost
    /// to rounding.
    ///
    /// A ray parallel to an axis (its reciprocal infinite) is inside that slab or misses the
    /// box, decided directly: the slab formula would compute 0 * inf = NaN for an origin that
    /// lies exactly on a face, as rays through mesh vertices often do.
    pub fn hit(&self, o: DVec3, inv: DVec3, t_max: f64) -> Option<f64> {
        let (mut near, mut far) = (0.0f64, t_max);
        for k in 0..3 {
            if inv[k].is_infinite() {
                if o[k] < self.min[k] || o[k] > self.max[k] {
                    return None;
                }
                continue;
            }
            let a = (self.min[k] - o[k]) * inv[k];
            let b = (self.max[k] - o[k]) * inv[k];
            let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
            near = near.max(lo);
            far = far.min(hi * (1.0 + 2.0 * gamma(3)));
        }
        (near <= far).then_some(near)
    }
}

/// pbrt's gamma(n) = n eps / (1 - n eps) for f64.
fn gamma(n: i32) -> f64 {
    let e = f64::EPSILON * 0.5 * n as f64;
    e / (1.0 - e)
}
