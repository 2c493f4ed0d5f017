//! Where a mesh's triangles go: the scale, rotation and move of a `mesh` object or an
//! instance ([`MeshTransform`]), with the exact arithmetic that keeps quarter turns and
//! unrotated placements bit for bit.

use glam::{DMat3, DVec3};

use super::check::{FieldError, Kind, check_vec};
use super::shape::Shape;

/// Where a mesh's triangles go, as the `scale`, `rotate` and `translate` keys of a `mesh`
/// object of the scene file place them: each corner p becomes `R_z R_y R_x (S p) + T` (scaled
/// about the origin first, then rotated about the X, Y and Z axes in that order, then moved).
/// Vertex normals go by the inverse transpose of the linear part, `R S^-1`, then are
/// normalised. A transform that mirrors (an odd number of negative scale components) swaps
/// corners 1 and 2 of every triangle, so that the side the winding calls outside stays
/// outside. The default leaves the mesh where it is.
///
/// ```
/// use whitted::MeshTransform;
/// use whitted::glam::DVec3;
///
/// let t = MeshTransform::new(2.0, DVec3::new(0.0, 0.0, -1.0));
/// let placed = t.place(&[[DVec3::ZERO, DVec3::X, DVec3::Y]]);
/// assert_eq!(placed.len(), 1);
/// assert!(MeshTransform::new(0.0, DVec3::ZERO).validate().is_err()); // a scale of zero
/// // A quarter turn about +Y takes +X to -Z, exactly.
/// let turn = MeshTransform::default().with_rotate(DVec3::new(0.0, 90.0, 0.0));
/// assert_eq!(turn.apply(DVec3::X), -DVec3::Z);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTransform {
    /// Multiplies each coordinate (x by `scale.x`, ...); finite and non-zero. The scene file's
    /// default is 1 (a number there is the same on all three axes).
    pub scale: DVec3,
    /// Degrees about X, then Y, then Z (right-handed: counter-clockwise when the axis points
    /// at the viewer), applied after scaling; finite. The scene file's default is [0, 0, 0].
    pub rotate: DVec3,
    /// Added last; finite. The scene file's default is [0, 0, 0].
    pub translate: DVec3,
}

impl Default for MeshTransform {
    fn default() -> Self {
        MeshTransform::new(1.0, DVec3::ZERO)
    }
}

/// `sin` and `cos` of an angle in degrees, exact (0, 1 or -1) at multiples of 90 degrees, so
/// that a quarter turn moves coordinates without rounding them.
fn sin_cos_degrees(degrees: f64) -> (f64, f64) {
    let r = degrees.rem_euclid(360.0);
    // rem_euclid of a tiny negative angle rounds up to 360.
    if r == 0.0 || r == 360.0 {
        (0.0, 1.0)
    } else if r == 90.0 {
        (1.0, 0.0)
    } else if r == 180.0 {
        (0.0, -1.0)
    } else if r == 270.0 {
        (-1.0, 0.0)
    } else {
        r.to_radians().sin_cos()
    }
}

/// `m v`, leaving out the terms of the entries that are exactly zero: where `m` is a scaled
/// permutation (scales, quarter turns) each coordinate is then one exact product, with no
/// `+ 0` to change the sign of a zero; elsewhere it is the usual sum, in the usual order.
fn sparse_mul(m: &DMat3, v: DVec3) -> DVec3 {
    let row = |i: usize| {
        let mut sum: Option<f64> = None;
        for j in 0..3 {
            let a = m.col(j)[i];
            if a != 0.0 {
                let t = a * v[j];
                sum = Some(sum.map_or(t, |s| s + t));
            }
        }
        sum.unwrap_or(0.0)
    };
    DVec3::new(row(0), row(1), row(2))
}

/// `v` scaled to unit length, without overflow or underflow on the way; `None` for a zero or
/// non-finite vector.
pub(crate) fn direction(v: DVec3) -> Option<DVec3> {
    let m = v.abs().max_element();
    if !(m.is_finite() && m > 0.0) {
        return None;
    }
    let w = v / m;
    Some(w / w.length())
}

impl MeshTransform {
    /// Scale by `scale` (the same on every axis), then move by `translate`.
    pub fn new(scale: f64, translate: DVec3) -> MeshTransform {
        MeshTransform {
            scale: DVec3::splat(scale),
            rotate: DVec3::ZERO,
            translate,
        }
    }

    /// This transform with a scale of its own on each axis (the scene file's `scale = [x, y, z]`).
    pub fn with_scale3(self, scale: DVec3) -> MeshTransform {
        MeshTransform { scale, ..self }
    }

    /// This transform with the rotation `degrees` about X, then Y, then Z (the scene file's
    /// `rotate`), applied between the scale and the move.
    pub fn with_rotate(self, degrees: DVec3) -> MeshTransform {
        MeshTransform {
            rotate: degrees,
            ..self
        }
    }

    /// Checks the rules of the format: finite, non-zero `scale` components and a finite
    /// `rotate` and `translate`.
    pub fn validate(&self) -> Result<(), FieldError> {
        let s = self.scale;
        if !(s.is_finite() && s.x != 0.0 && s.y != 0.0 && s.z != 0.0) {
            let message = if s.x.to_bits() == s.y.to_bits() && s.y.to_bits() == s.z.to_bits() {
                format!("scale must be a finite, non-zero number, got {}", s.x)
            } else {
                format!(
                    "scale must hold finite, non-zero numbers, got [{}, {}, {}]",
                    s.x, s.y, s.z
                )
            };
            return Err(FieldError::new("scale", message));
        }
        check_vec("rotate", self.rotate, Kind::Geometry)?;
        if !self.translate.is_finite() {
            return Err(FieldError::new(
                "translate",
                "translate must hold finite numbers",
            ));
        }
        Ok(())
    }

    /// The rotation `R_z R_y R_x` of `rotate`.
    pub fn rotation(&self) -> DMat3 {
        let (sx, cx) = sin_cos_degrees(self.rotate.x);
        let (sy, cy) = sin_cos_degrees(self.rotate.y);
        let (sz, cz) = sin_cos_degrees(self.rotate.z);
        // Columns: each matrix is the images of the unit axes.
        let rx = DMat3::from_cols(DVec3::X, DVec3::new(0.0, cx, sx), DVec3::new(0.0, -sx, cx));
        let ry = DMat3::from_cols(DVec3::new(cy, 0.0, -sy), DVec3::Y, DVec3::new(sy, 0.0, cy));
        let rz = DMat3::from_cols(DVec3::new(cz, sz, 0.0), DVec3::new(-sz, cz, 0.0), DVec3::Z);
        rz * ry * rx
    }

    /// The linear part `R S` that a corner goes through before `translate` is added.
    pub fn matrix(&self) -> DMat3 {
        let r = self.rotation();
        DMat3::from_cols(
            r.x_axis * self.scale.x,
            r.y_axis * self.scale.y,
            r.z_axis * self.scale.z,
        )
    }

    /// Whether the transform mirrors (its determinant is negative): an odd number of negative
    /// scale components. Counted rather than multiplied, which could underflow to zero.
    pub fn mirrors(&self) -> bool {
        self.scale.to_array().iter().filter(|s| **s < 0.0).count() % 2 == 1
    }

    /// Where the point `p` goes.
    pub fn apply(&self, p: DVec3) -> DVec3 {
        self.apply_with(&self.matrix(), p)
    }

    fn apply_with(&self, m: &DMat3, p: DVec3) -> DVec3 {
        sparse_mul(m, p) + self.translate
    }

    /// Where the normal `n` goes: `R S^-1 n`, normalised (`None` if that is zero or not finite).
    pub fn apply_normal(&self, n: DVec3) -> Option<DVec3> {
        self.apply_normal_with(&self.rotation(), n)
    }

    fn apply_normal_with(&self, r: &DMat3, n: DVec3) -> Option<DVec3> {
        // S^-1 n up to a positive factor: each component times min|s| / s_i, a ratio of at most
        // 1 in magnitude, so that no tiny scale overflows it.
        let m = self.scale.abs().min_element();
        direction(sparse_mul(r, n * (m / self.scale)))
    }

    /// The triangles of `mesh` moved into place, as shapes (not checked: see
    /// [`MeshTransform::validate`] and [`Shape::validate`]).
    pub fn place(&self, mesh: &[[DVec3; 3]]) -> Vec<Shape> {
        let p = Placement::new(self);
        mesh.iter()
            .map(|t| Shape::Triangle {
                vertices: p.vertices(t),
            })
            .collect()
    }

    /// The triangles of `mesh`, with the normals `normals[i]` at the corners of triangle i,
    /// moved into place as [`Shape::SmoothTriangle`]s: the normals transformed by the inverse
    /// transpose and normalised (a normal that is zero or not finite, before or after, is left
    /// zero, which [`Shape::validate`] refuses). An error if the two lists differ in length.
    pub fn place_smooth(
        &self,
        mesh: &[[DVec3; 3]],
        normals: &[[DVec3; 3]],
    ) -> Result<Vec<Shape>, FieldError> {
        if mesh.len() != normals.len() {
            return Err(FieldError::new(
                "normals",
                format!(
                    "{} triangles but {} triples of vertex normals",
                    mesh.len(),
                    normals.len()
                ),
            ));
        }
        let p = Placement::new(self);
        Ok(mesh
            .iter()
            .zip(normals)
            .map(|(t, n)| Shape::smooth_triangle(p.vertices(t), p.normals(n)))
            .collect())
    }
}

/// A [`MeshTransform`] with its matrices worked out, which places one triangle at a time the
/// way [`MeshTransform::place`] and [`MeshTransform::place_smooth`] place a list (they call
/// it): an instance's triangles, placed where a ray meets them, are then bit for bit those of
/// the same mesh placed as objects. `offset` is added after the transform (a scene moved by
/// [`crate::Scene::translated`]), as it is added to placed objects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Placement {
    transform: MeshTransform,
    m: DMat3,
    r: DMat3,
    mirrors: bool,
    pub(crate) offset: DVec3,
}

impl Placement {
    pub(crate) fn new(t: &MeshTransform) -> Placement {
        Placement {
            transform: *t,
            m: t.matrix(),
            r: t.rotation(),
            mirrors: t.mirrors(),
            offset: DVec3::ZERO,
        }
    }

    /// The linear part `R S` (see [`MeshTransform::matrix`]).
    pub(crate) fn matrix(&self) -> DMat3 {
        self.m
    }

    /// Where a point goes, `offset` included.
    pub(crate) fn point(&self, p: DVec3) -> DVec3 {
        let q = self.transform.apply_with(&self.m, p);
        if self.offset == DVec3::ZERO {
            q
        } else {
            q + self.offset
        }
    }

    /// The corners of a triangle placed, corners 1 and 2 swapped where the transform mirrors.
    pub(crate) fn vertices(&self, t: &[DVec3; 3]) -> [DVec3; 3] {
        let mut v = t.map(|p| self.point(p));
        if self.mirrors {
            v.swap(1, 2);
        }
        v
    }

    /// A triangle's vertex normals placed (zero where that fails), swapped with the corners.
    pub(crate) fn normals(&self, n: &[DVec3; 3]) -> [DVec3; 3] {
        let mut n = n.map(|n| {
            self.transform
                .apply_normal_with(&self.r, n)
                .unwrap_or(DVec3::ZERO)
        });
        if self.mirrors {
            n.swap(1, 2);
        }
        n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corners(shapes: &[Shape]) -> Vec<[DVec3; 3]> {
        shapes
            .iter()
            .filter_map(|s| s.triangle().copied())
            .collect()
    }

    #[test]
    fn quarter_turns_are_exact_and_in_the_order_x_y_z() {
        let p = DVec3::new(0.3, -1.7, 2.9);
        let t = |r: [f64; 3]| MeshTransform::default().with_rotate(DVec3::from_array(r));
        // Right-handed: +Y about X goes to +Z, +Z about Y to +X, +X about Z to +Y.
        assert_eq!(t([90.0, 0.0, 0.0]).apply(DVec3::Y), DVec3::Z);
        assert_eq!(t([0.0, 90.0, 0.0]).apply(DVec3::Z), DVec3::X);
        assert_eq!(t([0.0, 0.0, 90.0]).apply(DVec3::X), DVec3::Y);
        assert_eq!(t([0.0, -90.0, 0.0]).apply(p), DVec3::new(-p.z, p.y, p.x));
        assert_eq!(t([0.0, 450.0, 0.0]).apply(p), DVec3::new(p.z, p.y, -p.x));
        assert_eq!(t([180.0, 0.0, 0.0]).apply(p), DVec3::new(p.x, -p.y, -p.z));
        // X first, then Y: X (90) takes +Y to +Z, then Y (90) takes +Z to +X.
        assert_eq!(t([90.0, 90.0, 0.0]).apply(DVec3::Y), DVec3::X);
        // The reverse order would give +Z; a control that the order shows.
        assert_ne!(t([90.0, 90.0, 0.0]).apply(DVec3::Y), DVec3::Z);
        // Other angles agree with the composition of single rotations closely.
        let r = t([30.0, 45.0, 60.0]);
        let step =
            t([0.0, 0.0, 60.0]).apply(t([0.0, 45.0, 0.0]).apply(t([30.0, 0.0, 0.0]).apply(p)));
        assert!((r.apply(p) - step).length() < 1e-14);
    }

    #[test]
    fn without_rotation_placing_is_the_old_scale_then_translate_bit_for_bit() {
        let tri = [[
            DVec3::new(0.1, -0.0, 3.3),
            DVec3::new(-7.0, 1e-300, 2.0),
            DVec3::ONE,
        ]];
        let (s, t) = (0.3, DVec3::new(0.05, 0.25, -0.3));
        let placed = corners(&MeshTransform::new(s, t).place(&tri));
        let old = tri[0].map(|p| p * s + t);
        let bits = |v: &[DVec3; 3]| v.map(|p| p.to_array().map(f64::to_bits));
        assert_eq!(bits(&placed[0]), bits(&old));
    }

    #[test]
    fn a_mirroring_scale_swaps_corners_and_normals_go_by_the_inverse_transpose() {
        let tri = [[DVec3::ZERO, DVec3::X, DVec3::Y]];
        let normals = [[
            DVec3::Z,
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ]];
        let m = MeshTransform::default().with_scale3(DVec3::new(-1.0, 2.0, 4.0));
        assert!(m.mirrors());
        let placed = m.place_smooth(&tri, &normals).unwrap();
        let Shape::SmoothTriangle(t) = &placed[0] else {
            panic!("{placed:?}")
        };
        let (vertices, n) = (&t.vertices, &t.normals);
        assert_eq!(
            *vertices,
            [DVec3::ZERO, DVec3::new(0.0, 2.0, 0.0), -DVec3::X]
        );
        // Winding (0, 2, 0) x (-1, 0, 0) = (0, 0, 2): still +Z, the side of the normals.
        let winding = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
        assert!(winding.dot(n[0]) > 0.0);
        // Corner 1 is the old corner 2: its normal (0, 1, 1) goes to S^-1 n = (0, 1/2, 1/4).
        assert!((n[1] - DVec3::new(0.0, 0.5, 0.25).normalize()).length() < 1e-15);
        assert!((n[2] - DVec3::new(-1.0, 0.0, 0.25).normalize()).length() < 1e-15);
        // Two negative components do not mirror.
        assert!(
            !MeshTransform::new(-1.0, DVec3::ZERO)
                .with_scale3(DVec3::new(-1.0, -1.0, 1.0))
                .mirrors()
        );
        assert!(MeshTransform::new(-2.0, DVec3::ZERO).mirrors());
        assert!(m.place_smooth(&tri, &[]).is_err());
    }

    #[test]
    fn bad_transforms_are_named() {
        let e = |m: MeshTransform| m.validate().unwrap_err().to_string();
        assert_eq!(
            e(MeshTransform::new(0.0, DVec3::ZERO)),
            "scale must be a finite, non-zero number, got 0"
        );
        assert_eq!(
            e(MeshTransform::default().with_scale3(DVec3::new(1.0, 0.0, 1.0))),
            "scale must hold finite, non-zero numbers, got [1, 0, 1]"
        );
        assert_eq!(
            e(MeshTransform::default().with_rotate(DVec3::new(f64::NAN, 0.0, 0.0))),
            "rotate must hold finite numbers, got [NaN, 0, 0]"
        );
    }
}
