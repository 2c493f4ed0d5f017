//! The OBJ loader against small files written here: normals, MTL materials, faults.

use super::*;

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
