//! Instanced meshes: a mesh defined once ([`MeshDef`], the scene file's `[meshes.NAME]`) and
//! placed many times ([`Instance`], an object of type `instance`), each placement a small
//! record. Both backends trace an instance's triangles where they are, without a copy per
//! placement: the CPU reference places each triangle it tests exactly as a mesh object's
//! triangles are placed (so an instance renders bit for bit like the same mesh placed as
//! objects), the GPU moves the ray into the mesh's space instead.

use glam::DVec3;

use super::check::FieldError;
use super::transform::Placement;
use super::{MaterialId, MeshTransform, Shape};
use crate::scene::aabb::Aabb;

/// The index of a [`MeshDef`] in [`crate::Scene::meshes`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct MeshId(pub usize);

/// A mesh defined once and placed by [`Instance`]s; not rendered by itself.
#[derive(Clone, Debug, PartialEq)]
pub struct MeshDef {
    /// Its name (the scene file's `[meshes.NAME]`), which instances name it by.
    pub name: String,
    /// The triangles, in the mesh's own space (after the definition's own transform, where
    /// it has one).
    pub triangles: Vec<[DVec3; 3]>,
    /// The vertex normals of each triangle, for smooth shading; `None` for a flat mesh.
    pub normals: Option<Vec<[DVec3; 3]>>,
    /// The material of each triangle (an instance may override them all).
    pub materials: Vec<MaterialId>,
}

impl MeshDef {
    /// A flat mesh of one material.
    pub fn new(name: &str, triangles: Vec<[DVec3; 3]>, material: MaterialId) -> MeshDef {
        let materials = vec![material; triangles.len()];
        MeshDef {
            name: name.to_string(),
            triangles,
            normals: None,
            materials,
        }
    }

    /// This mesh shaded with the vertex normals `normals[i]` of triangle i.
    pub fn with_normals(self, normals: Vec<[DVec3; 3]>) -> MeshDef {
        MeshDef {
            normals: Some(normals),
            ..self
        }
    }

    /// The box around its triangles (empty for a mesh of none).
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for t in &self.triangles {
            for v in t {
                b.min = b.min.min(*v);
                b.max = b.max.max(*v);
            }
        }
        b
    }

    /// Checks the lists' lengths and that every corner is finite.
    pub fn validate(&self) -> Result<(), FieldError> {
        let n = self.triangles.len();
        if n == 0 {
            return Err(FieldError::new(
                "triangles",
                "a mesh needs at least one triangle",
            ));
        }
        if self.materials.len() != n {
            return Err(FieldError::new(
                "materials",
                format!("{n} triangles but {} materials", self.materials.len()),
            ));
        }
        if let Some(normals) = &self.normals
            && normals.len() != n
        {
            return Err(FieldError::new(
                "normals",
                format!(
                    "{n} triangles but {} triples of vertex normals",
                    normals.len()
                ),
            ));
        }
        for (i, t) in self.triangles.iter().enumerate() {
            if !t.iter().all(|v| v.is_finite()) {
                return Err(FieldError::new(
                    "triangles",
                    format!("triangle {} has a corner that is not finite", i + 1),
                ));
            }
        }
        Ok(())
    }
}

/// One placement of a [`MeshDef`]: its transform and, optionally, a material for all of its
/// triangles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instance {
    /// The mesh placed.
    pub mesh: MeshId,
    /// Where its triangles go (as a mesh object's `scale`, `rotate`, `translate`).
    pub transform: MeshTransform,
    /// The material of every triangle, instead of the mesh's own.
    pub material: Option<MaterialId>,
    /// Added after the transform: where [`crate::Scene::translated`] moved the scene (kept
    /// apart so that the placed corners round as a moved mesh object's do).
    pub offset: DVec3,
}

impl Instance {
    /// `mesh` placed by `transform`, with the mesh's own materials.
    pub fn new(mesh: MeshId, transform: MeshTransform) -> Instance {
        Instance {
            mesh,
            transform,
            material: None,
            offset: DVec3::ZERO,
        }
    }

    /// This instance with every triangle made of `material`.
    pub fn with_material(self, material: MaterialId) -> Instance {
        Instance {
            material: Some(material),
            ..self
        }
    }

    /// The box around the mesh's triangles placed by this instance, given the box `mesh`
    /// around them in the mesh's space ([`MeshDef::bounds`]): the placed corners of that box,
    /// widened by a few ulps of their magnitude for the rounding of the placement.
    pub fn bounds(&self, mesh: &Aabb) -> Aabb {
        let b = self.placed_box(mesh);
        if b.min.x > b.max.x {
            return b;
        }
        let pad = DVec3::splat(b.min.abs().max(b.max.abs()).max_element() * 1e-12);
        Aabb {
            min: b.min - pad,
            max: b.max + pad,
        }
    }

    /// The box around the placed corners of `mesh`, the box of a mesh in its own space, not
    /// widened: what the format's range is checked against.
    pub fn placed_box(&self, mesh: &Aabb) -> Aabb {
        if mesh.min.x > mesh.max.x {
            return Aabb::EMPTY;
        }
        let p = self.placement();
        let mut b = Aabb::EMPTY;
        for k in 0..8 {
            let c = DVec3::new(
                if k & 1 == 0 { mesh.min.x } else { mesh.max.x },
                if k & 2 == 0 { mesh.min.y } else { mesh.max.y },
                if k & 4 == 0 { mesh.min.z } else { mesh.max.z },
            );
            let q = p.point(c);
            b.min = b.min.min(q);
            b.max = b.max.max(q);
        }
        b
    }

    /// The placement that moves the mesh's triangles into the scene.
    pub(crate) fn placement(&self) -> Placement {
        let mut p = Placement::new(&self.transform);
        p.offset = self.offset;
        p
    }
}

/// One instance ready to be traced: its placement, the inverse of its linear part and the
/// first primitive index of its triangles (they follow the scene's objects, instance after
/// instance, each in the order of its mesh: the order that decides ties).
#[derive(Clone, Debug)]
pub(crate) struct Placed {
    pub(crate) placement: Placement,
    /// The inverse of the linear part, which takes a ray into the mesh's space.
    pub(crate) inverse: glam::DMat3,
    /// Where the origin of the mesh's space goes (translate plus offset).
    pub(crate) translate: DVec3,
    pub(crate) base: usize,
    pub(crate) mesh: usize,
    pub(crate) material: Option<MaterialId>,
}

impl Placed {
    /// Every instance of `scene`, with the first primitive index of each.
    pub(crate) fn all(scene: &crate::Scene) -> Vec<Placed> {
        let mut base = scene.objects.len();
        scene
            .instances
            .iter()
            .map(|i| {
                let placement = i.placement();
                let p = Placed {
                    placement,
                    inverse: placement.matrix().inverse(),
                    translate: i.transform.translate + i.offset,
                    base,
                    mesh: i.mesh.0,
                    material: i.material,
                };
                base += scene.meshes[i.mesh.0].triangles.len();
                p
            })
            .collect()
    }

    /// The shape of triangle `j` of the mesh `def` as this instance places it: what a mesh
    /// object of the same transform would have added.
    pub(crate) fn shape(&self, def: &MeshDef, j: usize) -> Shape {
        let vertices = self.placement.vertices(&def.triangles[j]);
        match &def.normals {
            Some(n) => Shape::smooth_triangle(vertices, self.placement.normals(&n[j])),
            None => Shape::Triangle { vertices },
        }
    }

    /// The material of triangle `j` of `def`.
    pub(crate) fn material(&self, def: &MeshDef, j: usize) -> MaterialId {
        self.material.unwrap_or(def.materials[j])
    }
}
