//! The `[[objects]]` tables: which keys each type takes, the material it names, and the shapes
//! it adds (a quad's two triangles, a mesh file's triangles placed by its transform).

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;

use glam::DVec3;

use super::keys::{Geometry, SHAPES, check_keys, type_names, unknown_object_type};
use super::raw::{RawMesh, RawObject, S, Scale, V3, v3};
use super::source::{Source, Spans};
use crate::scene::aabb::Aabb;
use crate::scene::mesh::ObjOptions;
use crate::scene::{Instance, Material, MaterialId, MeshDef, MeshTransform, Scene, Shape};
use crate::{Error, Result};

/// Adds the shapes of one object table to `scene`, each checked, every error at its key.
/// `own` is how many materials the scene file defines: the first of `scene.materials`, the
/// only ones an object may name (those after them came from meshes' MTL files).
pub(super) fn object(
    src: &Source,
    scene: &mut Scene,
    own: usize,
    o: Spanned<RawObject>,
    base_dir: Option<&Path>,
    mesh_bounds: &[Aabb],
) -> Result<()> {
    let mut sp = Spans::new(o.span());
    let mut o = o.into_inner();
    let Some(kind) = o.kind.take() else {
        return Err(src.error(
            sp.table,
            format!("an object needs `type` ({})", type_names()),
        ));
    };
    let kind_span = kind.span();
    let kind = kind.into_inner();
    let material_name = o.material.take();
    // A mesh may take its materials from the MTL files its OBJ names, an instance its mesh's.
    if material_name.is_none() && kind != "mesh" && kind != "instance" {
        return Err(src.error(sp.table, format!("{kind} object needs `material`")));
    }
    check_keys(src, &o, &kind, kind_span)?;
    let material = match material_name {
        Some(name) => Some(material_id(src, scene, own, name)?),
        None => None,
    };
    if kind == "mesh" {
        return mesh(src, scene, own, &mut sp, o, material, base_dir);
    }
    if kind == "instance" {
        return instance(src, scene, &mut sp, o, material, mesh_bounds);
    }
    let Some(material) = material else {
        return Err(src.error(sp.table, format!("{kind} object needs `material`")));
    };
    for shape in shapes(src, &mut sp, o, &kind)? {
        shape.validate().map_err(|e| {
            // A quad's triangles are checked as `vertices`; point at the quad's own keys.
            let key = if kind == "quad" && e.key == "vertices" {
                "corner"
            } else {
                e.key
            };
            src.error(sp.of(key), e.message)
        })?;
        scene.add_object(shape, material);
    }
    Ok(())
}

/// The id of the material an object names, or an error listing (some of) those defined.
pub(super) fn material_id(
    src: &Source,
    scene: &Scene,
    own: usize,
    name: Spanned<String>,
) -> Result<MaterialId> {
    let span = name.span();
    let name = name.into_inner();
    let own = &scene.materials[..own.min(scene.materials.len())];
    if let Some(i) = own.iter().position(|m| m.name == name) {
        return Ok(MaterialId(i));
    }
    Err(src.error(
        span,
        format!(
            "material `{}` is not defined (defined: {})",
            crate::escape(&name, 40),
            some_names(own.iter().map(|m| m.name.as_str()), own.len())
        ),
    ))
}

/// At most 20 of `count` names, each shown escaped and cut short (a scene may define 100k),
/// or `none`.
fn some_names<'a>(names: impl Iterator<Item = &'a str>, count: usize) -> String {
    let mut known: Vec<String> = names.take(20).map(|n| crate::escape(n, 40)).collect();
    if count > 20 {
        known.push(format!("and {} more", count - 20));
    }
    if known.is_empty() {
        "none".to_string()
    } else {
        known.join(", ")
    }
}

/// The shapes of an object of type `kind` (checked by [`check_keys`]), not yet validated.
fn shapes(src: &Source, sp: &mut Spans, o: RawObject, kind: &str) -> Result<Vec<Shape>> {
    // check_keys refused every other type already; a new one in OBJECT_KEYS without its
    // line in SHAPES is this error, never another type's shape.
    let Some(&(_, build)) = SHAPES.iter().find(|(name, _)| *name == kind) else {
        return Err(src.error(sp.table.clone(), unknown_object_type(kind)));
    };
    build(&mut Geometry { src, sp, o, kind })
}

/// A mesh object: its transform checked, then its file (relative to the scene file's folder)
/// loaded and placed, as [`Scene::add_mesh`] places it, each face made of `material` or, where
/// that is `None`, of the MTL material its OBJ names.
#[allow(clippy::too_many_arguments)]
fn mesh(
    src: &Source,
    scene: &mut Scene,
    own: usize,
    sp: &mut Spans,
    o: RawObject,
    material: Option<MaterialId>,
    base_dir: Option<&Path>,
) -> Result<()> {
    let transform = transform(src, sp, o.scale, o.rotate, o.translate)?;
    let file = MeshFile {
        file: o.file,
        smooth: o.smooth,
        material,
    };
    let loaded = file.load(src, scene, own, sp, "mesh object", base_dir)?;
    let shapes = match &loaded.normals {
        Some(normals) => transform
            .place_smooth(&loaded.triangles, normals)
            .map_err(|e| src.error(loaded.file_span.clone(), e.message))?,
        None => transform.place(&loaded.triangles),
    };
    for (k, (shape, id)) in shapes.into_iter().zip(&loaded.ids).enumerate() {
        loaded.check(src, k, &shape)?;
        scene.add_object(shape, *id);
    }
    Ok(())
}

/// A `[meshes.NAME]` table: its file loaded as a mesh object's is, placed by its own
/// transform (where it has one) and kept for instances to place ([`Scene::add_mesh_def`]).
pub(super) fn mesh_def(
    src: &Source,
    scene: &mut Scene,
    own: usize,
    name: &str,
    m: Spanned<RawMesh>,
    base_dir: Option<&Path>,
) -> Result<()> {
    let mut sp = Spans::new(m.span());
    let m = m.into_inner();
    let material = match m.material {
        Some(name) => Some(material_id(src, scene, own, name)?),
        None => None,
    };
    let transform = transform(src, &mut sp, m.scale, m.rotate, m.translate)?;
    let file = MeshFile {
        file: m.file,
        smooth: m.smooth,
        material,
    };
    let what = format!("mesh `{}`", crate::escape(name, 40));
    let loaded = file.load(src, scene, own, &mut sp, &what, base_dir)?;
    // Without a transform of its own the file's corners are kept as they are, so that an
    // instance places them exactly as a mesh object of its transform would.
    let (triangles, normals) = if transform == MeshTransform::default() {
        (loaded.triangles.clone(), loaded.normals.clone())
    } else {
        let p = crate::scene::transform::Placement::new(&transform);
        let t = loaded.triangles.iter().map(|t| p.vertices(t)).collect();
        let n = loaded
            .normals
            .as_ref()
            .map(|n| n.iter().map(|n| p.normals(n)).collect());
        (t, n)
    };
    for k in 0..triangles.len() {
        let shape = match &normals {
            Some(n) => Shape::smooth_triangle(triangles[k], n[k]),
            None => Shape::Triangle {
                vertices: triangles[k],
            },
        };
        loaded.check(src, k, &shape)?;
    }
    let mut def = MeshDef::new(name, triangles, MaterialId(0));
    def.normals = normals;
    def.materials = loaded.ids;
    scene.add_mesh_def(def);
    Ok(())
}

/// An `instance` object: the mesh it names, placed by its transform, of `material` or of the
/// mesh's own materials. Its placed corners must stay within the format's range.
fn instance(
    src: &Source,
    scene: &mut Scene,
    sp: &mut Spans,
    o: RawObject,
    material: Option<MaterialId>,
    mesh_bounds: &[Aabb],
) -> Result<()> {
    let mesh_span = o.mesh.as_ref().map_or(sp.table.clone(), |m| m.span());
    let Some(name) = sp.take("mesh", o.mesh) else {
        return Err(src.error(sp.table.clone(), "instance object needs `mesh`"));
    };
    let Some(mesh) = scene.mesh_id(&name) else {
        let names = scene.meshes.iter().map(|m| m.name.as_str());
        return Err(src.error(
            mesh_span,
            format!(
                "mesh `{}` is not defined (defined in [meshes.NAME] tables: {})",
                crate::escape(&name, 40),
                some_names(names, scene.meshes.len())
            ),
        ));
    };
    let transform = transform(src, sp, o.scale, o.rotate, o.translate)?;
    if scene.instances.len() >= crate::scene::limits::MAX_INSTANCES {
        return Err(src.error(
            sp.table.clone(),
            format!(
                "more than {} instances, past the limit",
                crate::scene::limits::MAX_INSTANCES
            ),
        ));
    }
    let mut instance = Instance::new(mesh, transform);
    instance.material = material;
    let b = instance.placed_box(&mesh_bounds[mesh.0]);
    let far = b.min.abs().max(b.max.abs()).max_element();
    if far.is_nan() || far > crate::scene::limits::MAX_COORDINATE {
        return Err(src.error(
            sp.table.clone(),
            format!(
                "this instance places mesh `{}` {far:e} from the origin, past the limit of {:e}",
                crate::escape(&name, 40),
                crate::scene::limits::MAX_COORDINATE
            ),
        ));
    }
    scene.instances.push(instance);
    Ok(())
}

/// A mesh's `scale`, `rotate` and `translate`, checked.
fn transform(
    src: &Source,
    sp: &mut Spans,
    scale: S<Scale>,
    rotate: S<V3>,
    translate: S<V3>,
) -> Result<MeshTransform> {
    let d = MeshTransform::default();
    let scale = match sp.take("scale", scale) {
        None => d.scale,
        Some(Scale::Uniform(s)) => DVec3::splat(s),
        Some(Scale::PerAxis(s)) => {
            let v = DVec3::from_array(s);
            if !(v.is_finite() && s.iter().all(|c| *c != 0.0)) {
                return Err(src.error(
                    sp.of("scale"),
                    format!(
                        "scale must hold finite, non-zero numbers, got [{}, {}, {}]",
                        v.x, v.y, v.z
                    ),
                ));
            }
            v
        }
    };
    let transform = MeshTransform {
        scale,
        rotate: sp.take("rotate", rotate).map_or(d.rotate, v3),
        translate: sp.take("translate", translate).map_or(d.translate, v3),
    };
    transform
        .validate()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok(transform)
}

/// The keys that name a mesh file, of a mesh object or a `[meshes.NAME]` table.
struct MeshFile {
    file: S<String>,
    smooth: S<bool>,
    material: Option<MaterialId>,
}

/// A mesh file loaded, in its own space: each face with its material.
struct Loaded {
    path: PathBuf,
    file_span: Range<usize>,
    triangles: Vec<[DVec3; 3]>,
    normals: Option<Vec<[DVec3; 3]>>,
    ids: Vec<MaterialId>,
}

impl MeshFile {
    /// Loads the file (relative to the scene file's folder), each face made of `material` or,
    /// where that is `None`, of the MTL material its OBJ names. `what` names the table.
    fn load(
        self,
        src: &Source,
        scene: &mut Scene,
        own: usize,
        sp: &mut Spans,
        what: &str,
        base_dir: Option<&Path>,
    ) -> Result<Loaded> {
        let file_span = self.file.as_ref().map_or(sp.table.clone(), |f| f.span());
        let Some(file) = sp.take("file", self.file) else {
            return Err(src.error(sp.table.clone(), format!("{what} needs `file`")));
        };
        let smooth = sp.take("smooth", self.smooth);
        let path = base_dir.map_or_else(|| PathBuf::from(&file), |d| d.join(&file));
        let options = ObjOptions {
            smooth,
            materials: self.material.is_none(),
        };
        let at_file = |e: Error| src.error(file_span.clone(), e.to_string());
        let obj = crate::scene::mesh::load_obj_mesh(&path, options).map_err(at_file)?;
        let ids: Vec<MaterialId> = match self.material {
            Some(id) => vec![id; obj.triangles.len()],
            None => {
                let none = obj.face_materials.iter().filter(|m| m.is_none()).count();
                if none > 0 {
                    return Err(at_file(Error::Mesh {
                        path: path.display().to_string(),
                        message: format!(
                            "the {what} has no `material`, and {none} of the OBJ's {} faces name none (usemtl)",
                            obj.triangles.len()
                        ),
                    }));
                }
                let mtl: Vec<MaterialId> = obj
                    .materials
                    .into_iter()
                    .map(|m| add_mtl_material(scene, own, &file, m))
                    .collect();
                obj.face_materials
                    .iter()
                    .map(|m| m.and_then(|i| mtl.get(i).copied()).unwrap_or(MaterialId(0)))
                    .collect()
            }
        };
        Ok(Loaded {
            path,
            file_span,
            triangles: obj.triangles,
            normals: obj.normals,
            ids,
        })
    }
}

impl Loaded {
    /// A placed face's own rule broken (a vertex beyond the format's range, a vertex normal
    /// the transform turned to zero): named by the OBJ and the triangle, at the `file` key.
    fn check(&self, src: &Source, k: usize, shape: &Shape) -> Result<()> {
        shape.validate().map_err(|e| {
            src.error(
                self.file_span.clone(),
                format!(
                    "mesh file {}: triangle {}: {}",
                    self.path.display(),
                    k + 1,
                    e.message
                ),
            )
        })
    }
}

/// Adds an MTL material of the mesh file `file` (as the scene file writes it) under the name
/// `FILE/NAME`, so that it cannot replace one of the scene file's own. The same material of
/// the same file used by two meshes is added once; a name taken by another material gets
/// ` (2)`, ` (3)`, ... after it.
fn add_mtl_material(scene: &mut Scene, own: usize, file: &str, m: Material) -> MaterialId {
    let base = format!("{file}/{}", m.name);
    let mut name = base.clone();
    for k in 2.. {
        match scene.material_id(&name) {
            None => break,
            Some(id)
                if id.0 >= own
                    && scene.materials[id.0]
                        == Material {
                            name: name.clone(),
                            ..m.clone()
                        } =>
            {
                return id;
            }
            Some(_) => name = format!("{base} ({k})"),
        }
    }
    scene.add_material(Material { name, ..m })
}
