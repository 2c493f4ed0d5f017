//! Triangle meshes: Wavefront OBJ files (through tobj, polygons triangulated; here), their MTL
//! materials (`mtl.rs`), vertex normals (`normals.rs`) and procedural meshes generated in code
//! for tests and benchmarks (`procedural.rs`: an icosphere, a torus), so that no large file has
//! to be shipped.

mod mtl;
mod normals;
mod procedural;

pub use normals::vertex_normals;
use normals::{angle_weighted, to_winding_side};
pub use procedural::{
    bumpy_sphere, cluster, icosphere, signed_volume, slivers, torus, torus_knot, torus_with,
};

use std::cell::RefCell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use glam::DVec3;

use crate::scene::shape;
use crate::{Error, Material, Result};

/// A triangle soup: three corners per triangle.
pub type Triangles = Vec<[DVec3; 3]>;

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
    /// and mapped as README.md ("MTL materials") says.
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
struct MtlLog {
    /// The first error, in words, naming the MTL file.
    error: Option<String>,
    /// Every MTL file read, as opened.
    files: Vec<PathBuf>,
    /// Which file each material name came from (the last, as in tobj's own map).
    source: HashMap<String, PathBuf>,
}

/// [`load_obj_mesh`], with what is wrong as a message that does not name the OBJ file.
fn obj_mesh(path: &Path, options: ObjOptions) -> Result<ObjMesh, String> {
    let tobj_options = tobj::LoadOptions {
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    // Refused before it is read if loading it would not fit.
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
    // The faces' triangles, counted before tobj makes them (the estimate by size above does
    // not see a file of few positions and long faces).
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
    .map_err(|e| e.to_string())?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let log = RefCell::new(MtlLog::default());
    let loaded = if options.materials {
        tobj::load_obj_buf(&mut bytes.as_slice(), &tobj_options, |p| {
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
        tobj::load_obj_buf(&mut bytes.as_slice(), &tobj_options, |_| {
            Ok(Default::default())
        })
    };
    let (models, tobj_materials) = loaded.map_err(|e| format!("malformed OBJ: {e}"))?;
    let log = log.into_inner();
    if let Some(e) = log.error {
        return Err(e);
    }
    // An MTL file's failure is in `log`; what is left here is a list, maybe empty.
    let tobj_materials = tobj_materials.unwrap_or_default();

    let mut out = ObjMesh {
        triangles: Triangles::new(),
        normals: None,
        face_materials: Vec::new(),
        materials: Vec::new(),
    };
    // Per triangle, its corners' normals where the file gives them (tobj's indices).
    let mut file_normals: Vec<Option<[DVec3; 3]>> = Vec::new();
    let mut used: HashMap<usize, usize> = HashMap::new();
    for m in &models {
        let mesh = &m.mesh;
        let at = |list: &[f64], i: u32, what: &str| -> Result<DVec3, String> {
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
        };
        let material = match (options.materials, mesh.material_id) {
            (true, Some(id)) => {
                let next = used.len();
                Some(*used.entry(id).or_insert(next))
            }
            _ => None,
        };
        let with_normals = mesh.normal_indices.len() == mesh.indices.len();
        for (k, f) in mesh.indices.chunks(3).enumerate() {
            if f.len() != 3 {
                continue;
            }
            out.triangles.push([
                at(&mesh.positions, f[0], "vertex")?,
                at(&mesh.positions, f[1], "vertex")?,
                at(&mesh.positions, f[2], "vertex")?,
            ]);
            if options.materials {
                out.face_materials.push(material);
            }
            let n = &mesh.normal_indices;
            file_normals.push(if with_normals {
                let k = 3 * k;
                Some([
                    at(&mesh.normals, n[k], "vertex normal")?,
                    at(&mesh.normals, n[k + 1], "vertex normal")?,
                    at(&mesh.normals, n[k + 2], "vertex normal")?,
                ])
            } else {
                None
            });
        }
    }
    if out.triangles.iter().flatten().any(|v| !v.is_finite()) {
        return Err("malformed OBJ: a vertex is not a finite number".into());
    }
    if out.triangles.is_empty() {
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
        Some(scan(&bytes, out.triangles.len())?)
    } else {
        None
    };
    if options.materials {
        let names: std::collections::HashSet<&str> =
            tobj_materials.iter().map(|m| m.name.as_str()).collect();
        for name in scan.iter().flat_map(|s| &s.usemtl) {
            if !names.contains(name.as_str()) {
                let name = crate::escape(name, 60);
                return Err(if log.files.is_empty() {
                    format!(
                        "usemtl `{name}` names a material, but the OBJ names no MTL file (mtllib)"
                    )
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
        for (id, _) in order {
            let m = tobj_materials
                .get(id)
                .ok_or("malformed OBJ: a face's material is not among those loaded")?;
            let file = log
                .source
                .get(&m.name)
                .map_or_else(String::new, |f| f.display().to_string());
            out.materials.push(mtl::material(m, &file)?);
        }
    }

    if let Some(scan) = scan.filter(|_| options.smooth != Some(false)) {
        let any_vn = scan.has_vn.iter().any(|&v| v);
        if options.smooth.unwrap_or(any_vn) {
            // Sums over shared positions: about 100 bytes per triangle beyond a flat mesh.
            crate::memory::check(
                &format!(
                    "computing the vertex normals of this {}-triangle mesh",
                    out.triangles.len()
                ),
                out.triangles.len() as u64 * 128,
            )
            .map_err(|e| e.to_string())?;
            let mut normals = angle_weighted(&out.triangles, &scan.corners, scan.positions);
            for ((n, file), has) in normals.iter_mut().zip(&file_normals).zip(&scan.has_vn) {
                if let (Some(file), true) = (file, has) {
                    for (to, from) in n.iter_mut().zip(file) {
                        *to = shape::direction(*from).ok_or_else(|| {
                            format!(
                                "a vertex normal (vn) is zero or not finite: [{}, {}, {}]",
                                from.x, from.y, from.z
                            )
                        })?;
                    }
                }
            }
            for (n, t) in normals.iter_mut().zip(&out.triangles) {
                to_winding_side(n, t);
            }
            out.normals = Some(normals);
        }
    }
    Ok(out)
}

/// What a read error says, without the path (the caller names the file).
fn reason(e: Error) -> String {
    match e {
        Error::Io { source, .. } => source.to_string(),
        Error::Output { message, .. } => message,
        other => other.to_string(),
    }
}

/// The faces of an OBJ file as its text has them, one entry per triangle in tobj's order
/// (file order, polygons fanned from their first corner): what tobj does not keep.
struct Scan {
    /// The OBJ position index (0-based) of each corner, shared between the groups tobj
    /// splits a file into, so that normals are summed across them.
    corners: Vec<[usize; 3]>,
    /// Whether the face gives every corner a normal (`f 1//1 2//2 3//3`).
    has_vn: Vec<bool>,
    /// How many positions (`v` lines) the file has.
    positions: usize,
    /// The name of every `usemtl` line.
    usemtl: Vec<String>,
}

/// [`Scan`] of the OBJ text, which tobj has read already (so it is well-formed); `triangles`
/// is how many tobj made, which the scan must match.
fn scan(bytes: &[u8], triangles: usize) -> Result<Scan, String> {
    let mut s = Scan {
        corners: Vec::with_capacity(triangles),
        has_vn: Vec::with_capacity(triangles),
        positions: 0,
        usemtl: Vec::new(),
    };
    let mismatch = || "malformed OBJ: its faces could not be read a second time alike".to_string();
    let mut corner = Vec::new();
    for line in bytes.split(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(line);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => s.positions += 1,
            // tobj reads `l` lines as faces too (those of three or more corners).
            Some("f") | Some("l") => {
                corner.clear();
                for w in words {
                    let mut parts = w.split('/');
                    let v: isize = parts
                        .next()
                        .and_then(|v| v.parse().ok())
                        .ok_or_else(mismatch)?;
                    let vn = parts.nth(1).is_some_and(|n| !n.is_empty());
                    // Negative indices count back from the last position read, as in tobj.
                    let v = if v < 0 {
                        s.positions as isize + v
                    } else {
                        v - 1
                    };
                    corner.push((usize::try_from(v).map_err(|_| mismatch())?, vn));
                }
                for k in 2..corner.len() {
                    // (A positive index may name a position written further down, as tobj
                    // allows: every index is checked once the file is read.)
                    let c = [corner[0], corner[k - 1], corner[k]];
                    s.corners.push(c.map(|(v, _)| v));
                    s.has_vn.push(c.iter().all(|(_, vn)| *vn));
                }
            }
            Some("usemtl") => {
                let name = line.split_once(' ').map_or("", |(_, n)| n.trim());
                s.usemtl.push(name.to_string());
            }
            _ => {}
        }
    }
    if s.corners.len() != triangles || s.corners.iter().flatten().any(|&v| v >= s.positions) {
        return Err(mismatch());
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every edge of a closed mesh is shared by exactly two triangles, in opposite directions.
    fn assert_closed(tris: &Triangles) {
        use std::collections::HashMap;
        let key = |p: DVec3| p.to_array().map(f64::to_bits);
        let mut edges: HashMap<([u64; 3], [u64; 3]), i32> = HashMap::new();
        for t in tris {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *edges.entry((a, b)).or_default() += 1;
            }
        }
        for ((a, b), n) in &edges {
            assert_eq!(*n, 1, "edge used twice in one direction");
            assert_eq!(edges.get(&(*b, *a)), Some(&1), "edge without its twin");
        }
    }

    #[test]
    fn procedural_meshes_are_closed_and_sized() {
        let s = icosphere(3);
        assert_eq!(s.len(), 20 * 64);
        assert_closed(&s);
        for t in &s {
            // Outward winding: the normal points away from the centre.
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            assert!(n.dot(t[0] + t[1] + t[2]) > 0.0);
        }
        let t = torus(1.0, 0.3, 24, 12);
        assert_eq!(t.len(), 2 * 24 * 12);
        assert_closed(&t);
        let b = bumpy_sphere(2);
        assert_eq!(b.len(), 320);
        assert_closed(&b);
        let k = torus_knot(60, 8);
        assert_eq!(k.len(), 2 * 60 * 8);
        assert_closed(&k);
        // (The knot is flipped until its volume is positive; the bumpy sphere is not.)
        assert!(signed_volume(&b) > 0.0);
        assert!((signed_volume(&icosphere(4)) - 4.0 / 3.0 * std::f64::consts::PI).abs() < 0.05);
        assert_eq!(slivers(100).len(), 100);
        assert_eq!(cluster(100).len(), 100);
        assert!((torus_with(10_000).len() as f64 / 10_000.0 - 1.0).abs() < 0.1);
    }

    #[test]
    fn icosphere_vertex_normals_point_along_the_radius() {
        let s = icosphere(3);
        let normals = vertex_normals(&s);
        assert_eq!(normals.len(), s.len());
        let mut worst_face: f64 = 0.0;
        for (t, n) in s.iter().zip(&normals) {
            let face = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            for k in 0..3 {
                assert!((n[k].length() - 1.0).abs() < 1e-12);
                assert!((n[k] - t[k].normalize()).length() < 1e-2, "{:?}", n[k]);
                worst_face = worst_face.max((face - t[k].normalize()).length());
            }
        }
        // The negative control: the flat normals are off by more, so the bound above can fail.
        assert!(worst_face > 5e-2, "{worst_face}");
    }

    #[test]
    fn vertex_normals_weight_by_angle_and_skip_degenerate_faces() {
        // A corner shared by a right-angled face in z = 0 and two 45-degree faces in x = 0
        // (the same 90 degrees in all): the sum is the bisector, whatever the split.
        let o = DVec3::ZERO;
        let tris = [
            [o, DVec3::X, DVec3::Y],
            [o, DVec3::new(0.0, 1.0, -1.0), DVec3::Y],
            [o, -DVec3::Z, DVec3::new(0.0, 1.0, -1.0)],
            [o, o, DVec3::X], // no area: adds nothing, takes its neighbours' sum at `o`
        ];
        let n = vertex_normals(&tris);
        let want = DVec3::new(1.0, 0.0, 1.0).normalize();
        assert!((n[0][0] - want).length() < 1e-12, "{:?}", n[0][0]);
        assert!((n[3][0] - want).length() < 1e-12);
        // A corner of the degenerate face alone (its third) has nothing but +Y.
        let lone = vertex_normals(&[[o, o, DVec3::X]]);
        assert_eq!(lone[0], [DVec3::Y; 3]);
    }

    fn obj_dir() -> tempfile::TempDir {
        tempfile::Builder::new()
            .prefix("whitted-obj-")
            .tempdir()
            .unwrap()
    }

    const SQUARE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";

    #[test]
    fn smooth_follows_the_files_vertex_normals() {
        let dir = obj_dir();
        let with_vn = dir.path().join("vn.obj");
        std::fs::write(
            &with_vn,
            format!("{SQUARE}vn 0 0 2\nvn 0 1 1\nf 1//1 2//1 3//2\nf 1 3 4\n"),
        )
        .unwrap();
        let auto = load_obj_mesh(&with_vn, ObjOptions::default()).unwrap();
        let n = auto.normals.expect("smooth by default: the file has vn");
        // The file's, normalised, where the face has them; computed (flat here) elsewhere.
        assert_eq!(n[0][0], DVec3::Z);
        assert!((n[0][2] - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-15);
        assert_eq!(n[1], [DVec3::Z; 3]);
        let flat = ObjOptions {
            smooth: Some(false),
            ..Default::default()
        };
        assert_eq!(load_obj_mesh(&with_vn, flat).unwrap().normals, None);
        let plain = dir.path().join("plain.obj");
        std::fs::write(&plain, format!("{SQUARE}f 1 2 3 4\n")).unwrap();
        assert_eq!(
            load_obj_mesh(&plain, ObjOptions::default())
                .unwrap()
                .normals,
            None
        );
        let on = ObjOptions {
            smooth: Some(true),
            ..Default::default()
        };
        assert_eq!(
            load_obj_mesh(&plain, on).unwrap().normals,
            Some(vec![[DVec3::Z; 3]; 2])
        );
        // Normals against the winding are turned to its side.
        let inverted = dir.path().join("inverted.obj");
        std::fs::write(&inverted, format!("{SQUARE}vn 0 0 -1\nf 1//1 2//1 3//1\n")).unwrap();
        let n = load_obj_mesh(&inverted, ObjOptions::default())
            .unwrap()
            .normals;
        assert_eq!(n, Some(vec![[DVec3::Z; 3]]));
        // A zero normal is an error, when normals are read.
        let zero = dir.path().join("zero.obj");
        std::fs::write(&zero, format!("{SQUARE}vn 0 0 0\nf 1//1 2//1 3//1\n")).unwrap();
        let e = load_obj_mesh(&zero, ObjOptions::default())
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            format!(
                "mesh file {}: a vertex normal (vn) is zero or not finite: [0, 0, 0]",
                zero.display()
            )
        );
        assert!(load_obj_mesh(&zero, flat).is_ok());
    }

    #[test]
    fn normals_are_summed_across_usemtl_groups_by_obj_index() {
        // Two faces of a tent, in two groups; tobj numbers their vertices apart.
        let dir = obj_dir();
        std::fs::write(dir.path().join("m.mtl"), "newmtl a\nnewmtl b\n").unwrap();
        let tent = dir.path().join("tent.obj");
        std::fs::write(
            &tent,
            "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 1\nv 0 1 -1\nusemtl a\nf 1 3 2\nusemtl b\nf 2 4 1\n",
        )
        .unwrap();
        let options = ObjOptions {
            smooth: Some(true),
            materials: true,
        };
        let m = load_obj_mesh(&tent, options).unwrap();
        assert_eq!(m.face_materials, vec![Some(0), Some(1)]);
        let n = m.normals.unwrap();
        // At the shared edge, both faces' normals summed: the tent's ridge points up (+Y).
        assert!((n[0][0] - DVec3::Y).length() < 1e-12, "{:?}", n[0][0]);
        assert!((n[1][0] - DVec3::Y).length() < 1e-12);
        assert!((n[1][2] - DVec3::Y).length() < 1e-12);
        // The unshared corners keep their face's normal.
        assert!((n[0][1] - DVec3::new(0.0, 1.0, -1.0).normalize()).length() < 1e-12);
        assert!((n[1][1] - DVec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-12);
    }

    #[test]
    fn mtl_files_are_read_beside_the_obj_and_their_faults_named() {
        let dir = obj_dir();
        let d = dir.path();
        let options = ObjOptions {
            smooth: None,
            materials: true,
        };
        let load = |obj: &str| {
            let p = d.join("t.obj");
            std::fs::write(&p, format!("{SQUARE}{obj}")).unwrap();
            load_obj_mesh(&p, options).map_err(|e| {
                let e = e.to_string();
                let prefix = format!("mesh file {}: ", p.display());
                e.strip_prefix(&prefix).map(str::to_string).unwrap_or(e)
            })
        };
        std::fs::write(d.join("ok.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
        let m = load("mtllib ok.mtl\nusemtl red\nf 1 2 3\nf 1 3 4\n").unwrap();
        assert_eq!(m.materials.len(), 1);
        assert_eq!(
            (m.materials[0].name.as_str(), m.materials[0].color),
            ("red", DVec3::X)
        );
        assert_eq!(m.face_materials, vec![Some(0), Some(0)]);
        // Faces before any usemtl have none; the scene loader refuses them.
        let m = load("mtllib ok.mtl\nf 1 2 3\nusemtl red\nf 1 3 4\n").unwrap();
        assert_eq!(m.face_materials, vec![None, Some(0)]);
        let missing = d.join("gone.mtl");
        assert_eq!(
            load("mtllib gone.mtl\nusemtl red\nf 1 2 3\n").unwrap_err(),
            format!(
                "MTL file {}: No such file or directory (os error 2)",
                missing.display()
            )
        );
        assert_eq!(
            load("mtllib ok.mtl\nusemtl blue\nf 1 2 3\n").unwrap_err(),
            format!(
                "usemtl `blue` names a material that its MTL files lack ({})",
                d.join("ok.mtl").display()
            )
        );
        assert_eq!(
            load("usemtl blue\nf 1 2 3\n").unwrap_err(),
            "usemtl `blue` names a material, but the OBJ names no MTL file (mtllib)"
        );
        std::fs::write(d.join("bad.mtl"), "newmtl red\nKd 1 0\n").unwrap();
        assert_eq!(
            load("mtllib bad.mtl\nusemtl red\nf 1 2 3\n").unwrap_err(),
            format!(
                "MTL file {}: line 2: `Kd` needs 1 or 3 numbers, got 2",
                d.join("bad.mtl").display()
            )
        );
        // An MTL file that fails is named even when another gave materials.
        let e = load("mtllib ok.mtl\nmtllib bad.mtl\nusemtl red\nf 1 2 3\n").unwrap_err();
        assert!(
            e.starts_with(&format!("MTL file {}:", d.join("bad.mtl").display())),
            "{e}"
        );
        // Not asked for: not opened, so nothing of this is seen.
        let p = d.join("t.obj");
        std::fs::write(&p, format!("{SQUARE}mtllib gone.mtl\nusemtl x\nf 1 2 3\n")).unwrap();
        assert!(load_obj_mesh(&p, ObjOptions::default()).is_ok());
    }

    #[test]
    fn obj_files_load_and_bad_ones_are_refused() {
        let dir = std::env::temp_dir().join(format!("whitted-obj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("quad.obj");
        std::fs::write(&good, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n").unwrap();
        let tris = load_obj(&good).unwrap();
        assert_eq!(tris.len(), 2, "a quad face is fanned into two triangles");
        let bad = dir.join("bad.obj");
        std::fs::write(&bad, "v 0 0 0\nv 1 0 0\nf 1 2 9\n").unwrap();
        let e = load_obj(&bad).unwrap_err().to_string();
        assert!(e.contains("malformed") && e.contains("bad.obj"), "{e}");
        let empty = dir.join("empty.obj");
        std::fs::write(&empty, "# nothing\n").unwrap();
        let e = load_obj(&empty).unwrap_err().to_string();
        assert_eq!(
            e,
            format!("mesh file {}: the OBJ file has no faces", empty.display())
        );
        assert!(load_obj(dir.join("missing.obj")).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
