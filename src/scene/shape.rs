//! Geometry: the shapes both backends intersect, the objects made of them, and the quads and
//! placed meshes that the scene file expands into triangles.

use glam::DVec3;

use super::MaterialId;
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
    /// [`MeshTransform::place`]).
    Triangle {
        /// The three corners.
        vertices: [DVec3; 3],
    },
    /// A triangle shaded with interpolated normals (a `smooth` mesh's): where a ray meets it,
    /// the shading normal is the barycentric interpolation of the three vertex normals, while
    /// its geometry (and the side that is outside, its winding) is the flat triangle's.
    SmoothTriangle {
        /// The three corners.
        vertices: [DVec3; 3],
        /// The unit normal at each corner, on the winding's side of the surface (boxed, so
        /// that an object of a scene without smooth triangles stays as small as before).
        normals: Box<[DVec3; 3]>,
    },
}

impl Shape {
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
            Shape::Triangle { vertices } | Shape::SmoothTriangle { vertices, .. } => Some(vertices),
            _ => None,
        }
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
            Shape::SmoothTriangle { vertices, normals } => {
                for v in vertices {
                    check_vec("vertices", *v, Kind::Geometry)?;
                }
                for n in normals.iter() {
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

/// One object: a shape and the material it is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`](super::Scene::materials).
    pub material: MaterialId,
}

/// Where a mesh's triangles go, as the `scale` and `translate` keys of a `mesh` object of the
/// scene file place them: each corner p becomes `p * scale + translate` (scaled about the
/// origin first, then moved). The default leaves the mesh where it is.
///
/// ```
/// use whitted::MeshTransform;
/// use whitted::glam::DVec3;
///
/// let t = MeshTransform::new(2.0, DVec3::new(0.0, 0.0, -1.0));
/// let placed = t.place(&[[DVec3::ZERO, DVec3::X, DVec3::Y]]);
/// assert_eq!(placed.len(), 1);
/// assert!(MeshTransform::new(0.0, DVec3::ZERO).validate().is_err()); // a scale of zero
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshTransform {
    /// Multiplies every coordinate; finite and non-zero. The scene file's default is 1.
    pub scale: f64,
    /// Added after scaling; finite. The scene file's default is [0, 0, 0].
    pub translate: DVec3,
}

impl Default for MeshTransform {
    fn default() -> Self {
        MeshTransform::new(1.0, DVec3::ZERO)
    }
}

impl MeshTransform {
    /// Scale by `scale`, then move by `translate`.
    pub fn new(scale: f64, translate: DVec3) -> MeshTransform {
        MeshTransform { scale, translate }
    }

    /// Checks the rules of the format: a finite, non-zero `scale` and a finite `translate`.
    pub fn validate(&self) -> Result<(), FieldError> {
        if !(self.scale.is_finite() && self.scale != 0.0) {
            return Err(FieldError::new(
                "scale",
                format!(
                    "scale must be a finite, non-zero number, got {}",
                    self.scale
                ),
            ));
        }
        if !self.translate.is_finite() {
            return Err(FieldError::new(
                "translate",
                "translate must hold finite numbers",
            ));
        }
        Ok(())
    }

    /// The triangles of `mesh` moved into place, as shapes (not checked: see
    /// [`MeshTransform::validate`] and [`Shape::validate`]).
    pub fn place(&self, mesh: &[[DVec3; 3]]) -> Vec<Shape> {
        mesh.iter()
            .map(|t| Shape::Triangle {
                vertices: t.map(|p| p * self.scale + self.translate),
            })
            .collect()
    }
}
