//! Geometry: the shapes both backends intersect, the objects made of them, and the quads that
//! the scene file expands into triangles (placed meshes: `transform.rs`).

use glam::DVec3;

use super::MaterialId;
use super::aabb::Aabb;
use super::check::{FieldError, Kind, check_finite, check_vec};

/// The geometry of an object.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere; radius > 0.
    Sphere {
        /// Centre.
        center: DVec3,
        /// Radius, > 0.
        radius: f64,
    },
    /// An infinite plane through `point` with the (non-zero, not necessarily unit) `normal`.
    Plane {
        /// A point on the plane.
        point: DVec3,
        /// The plane's normal; must not be zero.
        normal: DVec3,
    },
    /// A triangle (quads and meshes are expanded into these: [`Shape::quad`],
    /// [`MeshTransform::place`](super::MeshTransform::place)).
    Triangle {
        /// The three corners.
        vertices: [DVec3; 3],
    },
    /// A triangle shaded with interpolated normals (a `smooth` mesh's): where a ray meets it,
    /// the shading normal is the barycentric interpolation of the three vertex normals, while
    /// its geometry (and the side that is outside, its winding) is the flat triangle's.
    /// Boxed, so that an object of a scene without smooth triangles stays as small as
    /// before (88 bytes): [`Shape::smooth_triangle`] makes one.
    SmoothTriangle(Box<SmoothTriangle>),
}

/// The corners and vertex normals of a [`Shape::SmoothTriangle`].
#[derive(Clone, Debug, PartialEq)]
pub struct SmoothTriangle {
    /// The three corners.
    pub vertices: [DVec3; 3],
    /// The normal at each corner (normalised where it is used), on the winding's side of the
    /// surface.
    pub normals: [DVec3; 3],
}

impl Shape {
    /// A [`Shape::SmoothTriangle`] with these corners and vertex normals.
    pub fn smooth_triangle(vertices: [DVec3; 3], normals: [DVec3; 3]) -> Shape {
        Shape::SmoothTriangle(Box::new(SmoothTriangle { vertices, normals }))
    }

    /// The two triangles of the parallelogram `corner`, `corner + u`, `corner + u + v`,
    /// `corner + v`, as a `quad` object of the scene file makes them (both wound like
    /// `u x v`, so that is the side "outside" is on).
    pub fn quad(corner: DVec3, u: DVec3, v: DVec3) -> [Shape; 2] {
        let c = corner;
        [
            Shape::Triangle {
                vertices: [c, c + u, c + u + v],
            },
            Shape::Triangle {
                vertices: [c, c + u + v, c + v],
            },
        ]
    }

    /// The corners of a triangle, flat or smooth; `None` for a sphere or a plane.
    pub fn triangle(&self) -> Option<&[DVec3; 3]> {
        match self {
            Shape::Triangle { vertices } => Some(vertices),
            Shape::SmoothTriangle(t) => Some(&t.vertices),
            Shape::Sphere { .. } | Shape::Plane { .. } => None,
        }
    }

    /// The bounds of a finite shape (None for planes).
    pub fn bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Sphere { center, radius } => Some(Aabb {
                min: *center - DVec3::splat(*radius),
                max: *center + DVec3::splat(*radius),
            }),
            Shape::Triangle { .. } | Shape::SmoothTriangle(..) => {
                let vertices = self.triangle()?;
                let mut b = Aabb::EMPTY;
                vertices.iter().for_each(|v| b.grow_point(*v));
                Some(b)
            }
            Shape::Plane { .. } => None,
        }
    }

    /// The point and normal of an infinite plane; None for a finite shape (which has
    /// [`Shape::bounds`] instead).
    pub fn plane(&self) -> Option<(DVec3, DVec3)> {
        match self {
            Shape::Plane { point, normal } => Some((*point, *normal)),
            Shape::Sphere { .. } | Shape::Triangle { .. } | Shape::SmoothTriangle(..) => None,
        }
    }

    /// The shape moved by `by` (in f64).
    pub fn translate(&mut self, by: DVec3) {
        match self {
            Shape::Sphere { center, .. } => *center += by,
            Shape::Plane { point, .. } => *point += by,
            Shape::Triangle { vertices } => vertices.iter_mut().for_each(|v| *v += by),
            Shape::SmoothTriangle(t) => t.vertices.iter_mut().for_each(|v| *v += by),
        }
    }

    /// Its kind, of the one list both backends share.
    pub fn kind(&self) -> Primitive {
        match self {
            Shape::Sphere { .. } => Primitive::Sphere,
            Shape::Plane { .. } => Primitive::Plane,
            Shape::Triangle { .. } | Shape::SmoothTriangle(..) => Primitive::Triangle,
        }
    }

    /// Whether the shape is finite: it has bounds ([`Shape::bounds`]) and goes into the BVH;
    /// an infinite one (a plane) is tested in the flat loop on both backends
    /// ([`Primitive::bounded`]).
    pub fn is_bounded(&self) -> bool {
        self.kind().bounded()
    }

    /// Whether the surface is flat: a shadow ray that leaves it at a concave edge
    /// ([`crate::rules::Leaving`]) passes it ([`Primitive::flat`]).
    pub fn is_flat(&self) -> bool {
        self.kind().flat()
    }

    /// Checks the rules of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self {
            Shape::Sphere { center, radius } => {
                check_vec("center", *center, Kind::Geometry)?;
                check_finite("radius", *radius, Kind::Geometry)?;
                if *radius <= 0.0 {
                    return Err(FieldError::new(
                        "radius",
                        format!("radius must be > 0, got {radius}"),
                    ));
                }
            }
            Shape::Plane { point, normal } => {
                check_vec("point", *point, Kind::Geometry)?;
                check_vec("normal", *normal, Kind::Geometry)?;
                if normal.length_squared() == 0.0 {
                    return Err(FieldError::new("normal", "plane normal must not be zero"));
                }
            }
            Shape::Triangle { vertices } => {
                for v in vertices {
                    check_vec("vertices", *v, Kind::Geometry)?;
                }
            }
            Shape::SmoothTriangle(t) => {
                for v in &t.vertices {
                    check_vec("vertices", *v, Kind::Geometry)?;
                }
                for n in &t.normals {
                    if !(n.is_finite() && n.length_squared() > 0.0) {
                        return Err(FieldError::new(
                            "normals",
                            "a vertex normal must be finite and not zero",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A kind of primitive, of the one list both backends share: every [`Shape`] is of one
/// ([`Shape::kind`]), and what a kind is on either side is declared here once: whether it is
/// finite (in the BVH on the CPU, a tree reference on the GPU) and whether it is flat (a
/// shadow ray leaving it at a concave edge passes it: the CPU's [`crate::rules::Leaving`], the
/// GPU's `NAME_passes`). The GPU's per-kind table (its buffers, snippets, codes:
/// src/gpu/primitive.rs) extends this enum.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// Spheres.
    Sphere,
    /// Infinite planes.
    Plane,
    /// Flat and smooth triangles.
    Triangle,
}

impl Primitive {
    /// Every kind, in the order of the GPU shader's flat loops, the key's bits and the
    /// bindings.
    pub const ALL: [Primitive; 3] = [Primitive::Sphere, Primitive::Plane, Primitive::Triangle];

    /// Whether a shape of this kind is finite: it has bounds and goes into the BVH on both
    /// backends; an infinite one is tested in the flat loop on both.
    pub fn bounded(self) -> bool {
        match self {
            Primitive::Sphere | Primitive::Triangle => true,
            Primitive::Plane => false,
        }
    }

    /// Whether its surface is flat: a shadow ray that leaves it at a concave edge passes it.
    pub fn flat(self) -> bool {
        match self {
            Primitive::Plane | Primitive::Triangle => true,
            Primitive::Sphere => false,
        }
    }
}

/// One object: a shape and the material it is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`](super::Scene::materials).
    pub material: MaterialId,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_triangles_leave_every_object_its_old_size() {
        // 88 bytes before SmoothTriangle: its normals are boxed so that a scene of a million
        // flat triangles does not grow by 64 MB for a variant it never uses.
        assert!(
            std::mem::size_of::<Object>() <= 88,
            "{}",
            std::mem::size_of::<Object>()
        );
    }
}
