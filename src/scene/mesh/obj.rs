//! Wavefront OBJ files read through tobj (polygons triangulated): the checks before tobj
//! reads a file, the faces it gives, their MTL materials and their shading normals.

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::DVec3;

use super::Triangles;
use super::mtl;
use super::normals::{angle_weighted, to_winding_side};
use super::scan::{Scan, scan};
use crate::scene::transform::direction;
use crate::{Error, Material, Result};

/// The triangles of every object in an OBJ file, polygons fanned into triangles, flat (vertex
/// normals and materials are not read; MTL files are not opened). An error is an
/// [`Error::Mesh`] naming the file and what is wrong with it (tobj reports no line numbers).
///
/// ```
/// let mesh = whitted::mesh::load_obj("tests/scenes/bunny.obj")?;
/// assert_eq!(mesh.len(), 8);
/// let err = whitted::mesh::load_obj("no/such.obj").unwrap_err();
/// assert!(err.to_string().starts_with("mesh file no/such.obj: "), "{err}");
/// # Ok::<(), whitted::Error>(())
/// ```
pub fn load_obj(path: impl AsRef<Path>) -> Result<Triangles> {
    let options = ObjOptions {
        smooth: Some(false),
        materials: false,
    };
    Ok(load_obj_mesh(path, options)?.triangles)
}

/// What [`load_obj_mesh`] reads besides the corners.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ObjOptions {
    /// Shading normals, as the scene file's `smooth`: `None` = smooth when some face has
    /// vertex normals (`vn`), flat otherwise; `Some(true)` = the file's `vn` where a face has
    /// them on every corner, angle-weighted normals computed from the faces elsewhere;
    /// `Some(false)` = flat (`vn` not read).
    pub smooth: Option<bool>,
    /// Read the MTL files the OBJ names (`mtllib`, relative to the OBJ's folder) and give each
    /// face the material its `usemtl` names; `false`: MTL files are not opened at all.
    pub materials: bool,
}

/// A mesh as an OBJ file gives it ([`load_obj_mesh`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ObjMesh {
    /// Three corners per triangle, in file order (polygons fanned).
    pub triangles: Triangles,
    /// The unit normal at each corner of each triangle, on the side its winding calls
    /// outside; `None` for a flat mesh.
    pub normals: Option<Vec<[DVec3; 3]>>,
    /// For each triangle, the index into `materials` of the material its `usemtl` names, or
    /// `None` where it names none; empty when materials were not read.
    pub face_materials: Vec<Option<usize>>,
    /// The MTL materials the faces use, in order of first use, each named as in its MTL file
    /// and mapped as docs/scene-format.md ("MTL materials") says.
    pub materials: Vec<Material>,
}

/// Loads an OBJ file with what `options` asks for. An error is an [`Error::Mesh`] naming the
/// OBJ file and what is wrong: with it, with an MTL file it names (that file named too), or
/// with a value there.
///
/// ```
/// use whitted::mesh::{ObjOptions, load_obj_mesh};
///
/// let smooth = ObjOptions { smooth: Some(true), materials: false };
/// let mesh = load_obj_mesh("tests/scenes/bunny.obj", smooth)?;
/// assert_eq!(mesh.normals.map(|n| n.len()), Some(8)); // computed: the file has no vn
/// # Ok::<(), whitted::Error>(())
/// ```
pub fn load_obj_mesh(path: impl AsRef<Path>, options: ObjOptions) -> Result<ObjMesh> {
    let path = path.as_ref();
    obj_mesh(path, options).map_err(|message| Error::Mesh {
        path: path.display().to_string(),
        message,
    })
}

/// What the loader of MTL files learnt, kept outside tobj, which drops an MTL file's error
/// once another file gave materials and never says which file failed.
#[derive(Default)]
pub(super) struct MtlLog {
    /// The first error, in words, naming the MTL file.
    pub(super) error: Option<String>,
    /// Every MTL file read, as opened.
    pub(super) files: Vec<PathBuf>,
    /// Which file each material name came from (the last, as in tobj's own map).
    pub(super) source: HashMap<String, PathBuf>,
}

/// What tobj read of an OBJ file: its models, the materials of its MTL files (empty when
/// they were not read) and what the MTL loader learnt.
struct Parsed {
    models: Vec<tobj::Model>,
    materials: Vec<tobj::Material>,
    log: MtlLog,
}

/// The faces tobj gave, before their materials and normals are resolved.
struct Faces {
    /// Three corners per triangle, in tobj's order.
    triangles: Triangles,
    /// Per triangle, the slot in `used`'s numbering of its material (empty when materials
    /// are not read).
    face_materials: Vec<Option<usize>>,
    /// Per triangle, its corners' normals where the file gives them (tobj's indices).
    file_normals: Vec<Option<[DVec3; 3]>>,
    /// tobj's material id of each material a face uses, to its slot in order of first use.
    used: HashMap<usize, usize>,
}

/// [`load_obj_mesh`], with what is wrong as a message that does not name the OBJ file.
fn obj_mesh(path: &Path, options: ObjOptions) -> Result<ObjMesh, String> {
    let bytes = read_obj_text(path)?;
    check_triangle_memory(&bytes, options)?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let parsed = parse(&bytes, folder, options)?;
    let faces = faces(&parsed.models, options)?;
    if faces.triangles.iter().flatten().any(|v| !v.is_finite()) {
        return Err("malformed OBJ: a vertex is not a finite number".into());
    }
    if faces.triangles.is_empty() {
        return Err("the OBJ file has no faces".into());
    }

    // The second pass over the text is needed for MTL materials and for vertex normals: only
    // when `smooth` asks for them, or when it is not given and the file has `vn` lines (an
    // old scene's mesh without either costs no more than before).
    let has_vn_lines = || {
        bytes
            .split(|b| *b == b'\n')
            .any(|l| l.trim_ascii_start().starts_with(b"vn"))
    };
    let want_scan = options.materials
        || options.smooth == Some(true)
        || (options.smooth.is_none() && has_vn_lines());
    let scan = if want_scan {
        Some(scan(&bytes, faces.triangles.len())?)
    } else {
        None
    };
    let materials = if options.materials {
        let usemtl = scan.iter().flat_map(|s| &s.usemtl);
        resolve_materials(usemtl, &parsed, faces.used)?
    } else {
        Vec::new()
    };
    let normals = match scan.filter(|_| options.smooth != Some(false)) {
        Some(scan) => shading_normals(&faces.triangles, &faces.file_normals, &scan, options)?,
        None => None,
    };
    Ok(ObjMesh {
        triangles: faces.triangles,
        normals,
        face_materials: faces.face_materials,
        materials,
    })
}

/// The OBJ file's bytes, byte-order mark dropped, refused before it is read if loading it
/// would not fit, and refused where it is not UTF-8 (naming the line).
fn read_obj_text(path: &Path) -> Result<Vec<u8>, String> {
    if let Ok(meta) = std::fs::metadata(path)
        && meta.is_file()
    {
        let need = meta
            .len()
            .saturating_mul(crate::memory::MESH_BYTES_PER_BYTE);
        crate::memory::check(
            &format!("loading this {:.0} MB mesh file", meta.len() as f64 / 1e6),
            need,
        )
        .map_err(|e| e.to_string())?;
    }
    let mut bytes = crate::fsio::read_regular(path, crate::fsio::MAX_MESH_BYTES, "mesh file")
        .map_err(reason)?;
    // A byte-order mark (some Windows exporters write one) is not part of the first line.
    if bytes.starts_with(b"\xef\xbb\xbf") {
        bytes.drain(..3);
    }
    // tobj reads text and says only "read error" of a byte that is not UTF-8 (a Latin-1
    // letter in a comment): the line is named here.
    if let Err(e) = std::str::from_utf8(&bytes) {
        let line = 1 + bytes[..e.valid_up_to()]
            .iter()
            .filter(|&&b| b == b'\n')
            .count();
        return Err(format!(
            "line {line} is not UTF-8 text (a byte of another encoding, such as Latin-1): \
             save the OBJ file as UTF-8 or ASCII"
        ));
    }
    Ok(bytes)
}

/// Refuses the file if the triangles its faces make would not fit in memory, counted before
/// tobj makes them (the estimate by size in [`read_obj_text`] does not see a file of few
/// positions and long faces).
fn check_triangle_memory(bytes: &[u8], options: ObjOptions) -> Result<(), String> {
    let triangles: u64 = bytes
        .split(|&b| b == b'\n')
        .filter(|l| l.starts_with(b"f ") || l.starts_with(b"l ") || l.starts_with(b"f\t"))
        .map(|l| {
            let refs = l
                .split(|b| b.is_ascii_whitespace())
                .filter(|w| !w.is_empty())
                .count();
            refs.saturating_sub(3) as u64
        })
        .sum();
    let smooth = options.smooth.unwrap_or_else(|| {
        bytes
            .split(|&b| b == b'\n')
            .any(|l| l.starts_with(b"vn ") || l.starts_with(b"vn\t"))
    });
    let per = if smooth {
        crate::memory::SMOOTH_MESH_BYTES_PER_TRIANGLE
    } else {
        crate::memory::MESH_BYTES_PER_TRIANGLE
    };
    crate::memory::check(
        &format!("loading this mesh file's {triangles} triangles"),
        triangles.saturating_mul(per),
    )
    .map_err(|e| e.to_string())
}

/// The OBJ text read by tobj, with the MTL files it names (from `folder` and below) when
/// `options` asks for materials; an MTL file's failure is the error, naming that file.
fn parse(bytes: &[u8], folder: &Path, options: ObjOptions) -> Result<Parsed, String> {
    let tobj_options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let log = RefCell::new(MtlLog::default());
    let loaded = if options.materials {
        tobj::load_obj_buf(&mut &*bytes, &tobj_options, |p| {
            let mut log = log.borrow_mut();
            match mtl::confined(folder, p) {
                Ok(file) => mtl::load(&file, &mut log),
                Err(why) => {
                    if log.error.is_none() {
                        log.error = Some(why);
                    }
                    Err(tobj::LoadError::OpenFileFailed)
                }
            }
        })
    } else {
        // Materials come from the scene, so MTL files are not opened at all.
        tobj::load_obj_buf(&mut &*bytes, &tobj_options, |_| Ok(Default::default()))
    };
    let (models, materials) = loaded.map_err(|e| format!("malformed OBJ: {e}"))?;
    let log = log.into_inner();
    if let Some(e) = log.error {
        return Err(e);
    }
    // An MTL file's failure is in `log`; what is left here is a list, maybe empty.
    Ok(Parsed {
        models,
        materials: materials.unwrap_or_default(),
        log,
    })
}

/// The triangles of tobj's models in order, with each one's material slot and the normals
/// the file gives its corners; an index past its list is malformed.
fn faces(models: &[tobj::Model], options: ObjOptions) -> Result<Faces, String> {
    let mut out = Faces {
        triangles: Triangles::new(),
        face_materials: Vec::new(),
        file_normals: Vec::new(),
        used: HashMap::new(),
    };
    for m in models {
        let mesh = &m.mesh;
        let material = match (options.materials, mesh.material_id) {
            (true, Some(id)) => {
                let next = out.used.len();
                Some(*out.used.entry(id).or_insert(next))
            }
            _ => None,
        };
        let with_normals = mesh.normal_indices.len() == mesh.indices.len();
        for (k, f) in mesh.indices.chunks(3).enumerate() {
            if f.len() != 3 {
                continue;
            }
            out.triangles.push([
                corner(&mesh.positions, f[0], "vertex")?,
                corner(&mesh.positions, f[1], "vertex")?,
                corner(&mesh.positions, f[2], "vertex")?,
            ]);
            if options.materials {
                out.face_materials.push(material);
            }
            let n = &mesh.normal_indices;
            out.file_normals.push(if with_normals {
                let k = 3 * k;
                Some([
                    corner(&mesh.normals, n[k], "vertex normal")?,
                    corner(&mesh.normals, n[k + 1], "vertex normal")?,
                    corner(&mesh.normals, n[k + 2], "vertex normal")?,
                ])
            } else {
                None
            });
        }
    }
    Ok(out)
}

/// Entry `i` of a flat list of triples (tobj's positions or normals), or what a face that
/// refers past it is (`what`: "vertex", "vertex normal").
fn corner(list: &[f64], i: u32, what: &str) -> Result<DVec3, String> {
    let i = i as usize * 3;
    list.get(i..i + 3)
        .map(|v| DVec3::new(v[0], v[1], v[2]))
        .ok_or_else(|| {
            format!(
                "malformed OBJ: a face refers to {what} {} of {}",
                i / 3 + 1,
                list.len() / 3
            )
        })
}

/// The scene materials of the MTL materials the faces use, in the order of `used`'s slots;
/// a `usemtl` that names no loaded material is refused first, naming the MTL files read.
fn resolve_materials<'a>(
    usemtl: impl Iterator<Item = &'a String>,
    parsed: &Parsed,
    used: HashMap<usize, usize>,
) -> Result<Vec<Material>, String> {
    let log = &parsed.log;
    let names: std::collections::HashSet<&str> =
        parsed.materials.iter().map(|m| m.name.as_str()).collect();
    for name in usemtl {
        if !names.contains(name.as_str()) {
            let name = crate::escape(name, 60);
            return Err(if log.files.is_empty() {
                format!("usemtl `{name}` names a material, but the OBJ names no MTL file (mtllib)")
            } else {
                let files: Vec<String> =
                    log.files.iter().map(|f| f.display().to_string()).collect();
                format!(
                    "usemtl `{name}` names a material that its MTL files lack ({})",
                    files.join(", ")
                )
            });
        }
    }
    let mut order: Vec<(usize, usize)> = used.into_iter().collect();
    order.sort_by_key(|(_, slot)| *slot);
    let mut materials = Vec::with_capacity(order.len());
    for (id, _) in order {
        let m = parsed
            .materials
            .get(id)
            .ok_or("malformed OBJ: a face's material is not among those loaded")?;
        let file = log
            .source
            .get(&m.name)
            .map_or_else(String::new, |f| f.display().to_string());
        materials.push(mtl::material(m, &file)?);
    }
    Ok(materials)
}

/// The unit shading normals of the triangles, if `options` (or, when it does not say, the
/// file's `vn`) makes the mesh smooth: the file's normals where a face gives all three,
/// angle-weighted ones summed over shared positions elsewhere, all on the winding's side.
fn shading_normals(
    triangles: &Triangles,
    file_normals: &[Option<[DVec3; 3]>],
    scan: &Scan,
    options: ObjOptions,
) -> Result<Option<Vec<[DVec3; 3]>>, String> {
    let any_vn = scan.has_vn.iter().any(|&v| v);
    if !options.smooth.unwrap_or(any_vn) {
        return Ok(None);
    }
    // Sums over shared positions: about 100 bytes per triangle beyond a flat mesh.
    crate::memory::check(
        &format!(
            "computing the vertex normals of this {}-triangle mesh",
            triangles.len()
        ),
        triangles.len() as u64 * 128,
    )
    .map_err(|e| e.to_string())?;
    let mut normals = angle_weighted(triangles, &scan.corners, scan.positions);
    for ((n, file), has) in normals.iter_mut().zip(file_normals).zip(&scan.has_vn) {
        if let (Some(file), true) = (file, has) {
            for (to, from) in n.iter_mut().zip(file) {
                *to = direction(*from).ok_or_else(|| {
                    format!(
                        "a vertex normal (vn) is zero or not finite: [{}, {}, {}]",
                        from.x, from.y, from.z
                    )
                })?;
            }
        }
    }
    for (n, t) in normals.iter_mut().zip(triangles) {
        to_winding_side(n, t);
    }
    Ok(Some(normals))
}

/// What a read error says, without the path (the caller names the file).
pub(super) fn reason(e: Error) -> String {
    match e {
        Error::Io { source, .. } => source.to_string(),
        Error::Output { message, .. } => message,
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests;
