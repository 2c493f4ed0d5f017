//! Meshes as users bring them, loaded from scene files: `rotate` and a per-axis or mirroring
//! `scale` against the same mesh moved in its OBJ file, normals that follow the inverse
//! transpose, the `smooth` key, and MTL materials against the scene materials they map to.

use crate::common;

use common::differing_pixels;
use whitted::glam::DVec3;
use whitted::{Image, MeshTransform, Scene, Shape, mesh};

/// An OBJ file of `tris` (each corner its own vertex), with `normals` as `vn` if given;
/// numbers written so that they read back exactly (Rust's shortest round-trip form).
fn obj_text(tris: &[[DVec3; 3]], normals: Option<&[[DVec3; 3]]>) -> String {
    let mut s = String::new();
    for t in tris {
        for p in t {
            s.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        }
    }
    for n in normals.into_iter().flatten().flatten() {
        s.push_str(&format!("vn {} {} {}\n", n.x, n.y, n.z));
    }
    for i in 0..tris.len() {
        let (a, b, c) = (3 * i + 1, 3 * i + 2, 3 * i + 3);
        if normals.is_some() {
            s.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}\n"));
        } else {
            s.push_str(&format!("f {a} {b} {c}\n"));
        }
    }
    s
}

/// A folder of its own for one test, created exclusively, removed when dropped.
fn folder() -> tempfile::TempDir {
    tempfile::Builder::new()
        .prefix("whitted-mesh-loading-")
        .tempdir()
        .unwrap()
}

/// A small Cornell-like scene around the mesh objects `objects` (TOML text).
fn scene_text(materials: &str, objects: &str) -> String {
    format!(
        "[render]\nwidth = 40\nheight = 40\n[camera]\nposition = [0, 0, 3.9]\n\
         [materials.white]\ncolor = [0.75, 0.75, 0.75]\n{materials}\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-1, -1, -1]\nu = [2, 0, 0]\nv = [0, 0, 2]\nmaterial = \"white\"\n\
         [[objects]]\ntype = \"quad\"\ncorner = [-1, -1, -1]\nu = [2, 0, 0]\nv = [0, 2, 0]\nmaterial = \"white\"\n\
         {objects}\n[[lights]]\nposition = [0.3, 0.9, 0.8]\n"
    )
}

fn mesh_object(file: &str, extra: &str) -> String {
    format!("[[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\n{extra}\n")
}

fn load(dir: &std::path::Path, text: &str) -> Scene {
    let path = dir.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn render(scene: &Scene) -> Image {
    whitted::cpu::render(scene).unwrap().image
}

fn bits(shapes: &[Shape]) -> Vec<[[u64; 3]; 3]> {
    shapes
        .iter()
        .filter_map(|s| s.triangle())
        .map(|t| t.map(|p| p.to_array().map(f64::to_bits)))
        .collect()
}

/// A lumpy closed body, asymmetric enough that a wrong turn shows, 0.5 across.
fn body() -> Vec<[DVec3; 3]> {
    mesh::bumpy_sphere(1)
        .into_iter()
        .map(|t| t.map(|p| p * DVec3::new(0.35, 0.3, 0.25)))
        .collect()
}

#[test]
fn a_quarter_turn_equals_the_mesh_turned_in_its_file_bit_for_bit() {
    let dir = folder();
    let d = dir.path();
    let tris = body();
    // R_y(90): (x, y, z) -> (z, y, -x); R_x(90) then: (x, y, z) -> (x, -z, y).
    let turned: Vec<[DVec3; 3]> = tris
        .iter()
        .map(|t| t.map(|p| DVec3::new(p.z, p.y, -p.x)))
        .collect();
    std::fs::write(d.join("body.obj"), obj_text(&tris, None)).unwrap();
    std::fs::write(d.join("turned.obj"), obj_text(&turned, None)).unwrap();
    let mats = "[materials.blue]\ncolor = [0.2, 0.3, 0.8]\nspecular = 0.4";
    let m = "material = \"blue\"\ntranslate = [0.1, -0.4, 0]";
    let rotated = load(
        d,
        &scene_text(
            mats,
            &mesh_object("body.obj", &format!("{m}\nrotate = [0, 90, 0]")),
        ),
    );
    let in_file = load(d, &scene_text(mats, &mesh_object("turned.obj", m)));
    let shapes = |s: &Scene| {
        s.objects
            .iter()
            .map(|o| o.shape.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(bits(&shapes(&rotated)), bits(&shapes(&in_file)));
    assert_eq!(rotated, in_file);
    let image = render(&rotated);
    assert_eq!(differing_pixels(&image, &render(&in_file)), 0);
    // The negative control: the other way round is another mesh and another image.
    let other = load(
        d,
        &scene_text(
            mats,
            &mesh_object("body.obj", &format!("{m}\nrotate = [0, -90, 0]")),
        ),
    );
    assert_ne!(bits(&shapes(&other)), bits(&shapes(&in_file)));
    let n = differing_pixels(&image, &render(&other));
    assert!(n > 20, "{n} pixels differ");
}

#[test]
fn any_rotation_is_x_then_y_then_z_within_1e_12() {
    let dir = folder();
    let d = dir.path();
    let tris = body();
    std::fs::write(d.join("body.obj"), obj_text(&tris, None)).unwrap();
    let (a, b, c) = (
        30f64.to_radians(),
        (-47.5f64).to_radians(),
        200f64.to_radians(),
    );
    // Each rotation written out by hand, applied one after another.
    let rx = |p: DVec3| {
        DVec3::new(
            p.x,
            a.cos() * p.y - a.sin() * p.z,
            a.sin() * p.y + a.cos() * p.z,
        )
    };
    let ry = |p: DVec3| {
        DVec3::new(
            b.cos() * p.x + b.sin() * p.z,
            p.y,
            -b.sin() * p.x + b.cos() * p.z,
        )
    };
    let rz = |p: DVec3| {
        DVec3::new(
            c.cos() * p.x - c.sin() * p.y,
            c.sin() * p.x + c.cos() * p.y,
            p.z,
        )
    };
    let s = DVec3::new(1.5, 0.5, 2.0);
    let t = DVec3::new(0.1, 0.2, -0.3);
    let placed = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object(
                "body.obj",
                "material = \"m\"\nscale = [1.5, 0.5, 2]\nrotate = [30, -47.5, 200]\ntranslate = [0.1, 0.2, -0.3]",
            ),
        ),
    );
    let mesh_shapes = &placed.objects[4..];
    assert_eq!(mesh_shapes.len(), tris.len());
    let mut worst: f64 = 0.0;
    for (o, t0) in mesh_shapes.iter().zip(&tris) {
        let got = o.shape.triangle().unwrap();
        for k in 0..3 {
            let want = rz(ry(rx(t0[k] * s))) + t;
            worst = worst.max((got[k] - want).length());
        }
    }
    assert!(worst < 1e-12, "{worst}");
    // The control: the order Z, Y, X is far off.
    let wrong = rx(ry(rz(tris[0][0] * s))) + t;
    assert!((mesh_shapes[0].shape.triangle().unwrap()[0] - wrong).length() > 1e-2);
}

#[test]
fn a_per_axis_scale_equals_the_mesh_scaled_in_its_file() {
    let dir = folder();
    let d = dir.path();
    let tris = body();
    let s = DVec3::new(1.0, 2.0, 0.5);
    let scaled: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|p| p * s)).collect();
    std::fs::write(d.join("body.obj"), obj_text(&tris, None)).unwrap();
    std::fs::write(d.join("scaled.obj"), obj_text(&scaled, None)).unwrap();
    let a = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object("body.obj", "material = \"m\"\nscale = [1, 2, 0.5]"),
        ),
    );
    let b = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object("scaled.obj", "material = \"m\""),
        ),
    );
    assert_eq!(a, b);
    assert_eq!(differing_pixels(&render(&a), &render(&b)), 0);
    let c = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object("body.obj", "material = \"m\"\nscale = [1, 2, 0.4]"),
        ),
    );
    assert_ne!(a, c, "the control: another scale is another mesh");
}

#[test]
fn a_mirroring_scale_keeps_the_outside_outside() {
    let tris = mesh::icosphere(2);
    let centre = DVec3::new(0.2, 0.0, 0.0);
    let outward = |shapes: &[Shape]| {
        shapes
            .iter()
            .map(|s| {
                let v = s.triangle().unwrap();
                let n = (v[1] - v[0]).cross(v[2] - v[0]);
                n.dot((v[0] + v[1] + v[2]) / 3.0 - centre) > 0.0
            })
            .filter(|&out| out)
            .count()
    };
    for scale in [
        DVec3::new(-1.0, 1.0, 1.0),
        DVec3::new(0.5, -2.0, 1.0),
        DVec3::splat(-0.7),
    ] {
        let t = MeshTransform::new(1.0, centre).with_scale3(scale);
        let placed = t.place(&tris);
        assert_eq!(outward(&placed), tris.len(), "scale {scale}");
        // The control: the same corners without the swap face inwards, every one.
        let unswapped: Vec<Shape> = tris
            .iter()
            .map(|v| Shape::Triangle {
                vertices: v.map(|p| p * scale + centre),
            })
            .collect();
        assert_eq!(outward(&unswapped), 0, "scale {scale}");
    }
}

#[test]
fn normals_of_a_smooth_mesh_go_by_the_inverse_transpose() {
    let dir = folder();
    let d = dir.path();
    let tris = mesh::icosphere(2);
    // A unit sphere's normals are its points; in the file as vn.
    let normals: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|p| p.normalize())).collect();
    std::fs::write(d.join("ball.obj"), obj_text(&tris, Some(&normals))).unwrap();
    let s = DVec3::new(2.0, 1.0, -0.5);
    let scene = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object(
                "ball.obj",
                "material = \"m\"\nscale = [2, 1, -0.5]\nrotate = [0, 0, 90]",
            ),
        ),
    );
    let turn = |p: DVec3| DVec3::new(-p.y, p.x, p.z);
    let (mut worst, mut worst_wrong): (f64, f64) = (0.0, 0.0);
    for (o, (t, n)) in scene.objects[4..].iter().zip(tris.iter().zip(&normals)) {
        let Shape::SmoothTriangle(smooth) = &o.shape else {
            panic!("not smooth: {:?}", o.shape)
        };
        let (vertices, got) = (&smooth.vertices, &smooth.normals);
        // Mirrored (one negative component): corners 1 and 2 swapped, normals with them.
        let order = [0, 2, 1];
        for k in 0..3 {
            let j = order[k];
            assert_eq!(vertices[k], turn(t[j] * s));
            let want = turn(n[j] / s).normalize();
            worst = worst.max((got[k] - want).length());
            // The control: by the matrix itself, the normals would be off.
            worst_wrong = worst_wrong.max((got[k] - turn(n[j] * s).normalize()).length());
        }
        // On the winding's side.
        let w = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
        assert!(w.dot(got[0] + got[1] + got[2]) > 0.0);
    }
    assert!(worst < 1e-12, "{worst}");
    assert!(worst_wrong > 0.1, "{worst_wrong}");
}

#[test]
fn the_smooth_key_and_its_default() {
    let dir = folder();
    let d = dir.path();
    let tris = mesh::icosphere(1);
    let normals: Vec<[DVec3; 3]> = tris.iter().map(|t| t.map(|p| p.normalize())).collect();
    std::fs::write(d.join("vn.obj"), obj_text(&tris, Some(&normals))).unwrap();
    std::fs::write(d.join("plain.obj"), obj_text(&tris, None)).unwrap();
    let count = |file: &str, extra: &str| {
        let s = load(
            d,
            &scene_text(
                "[materials.m]",
                &mesh_object(file, &format!("material = \"m\"\n{extra}")),
            ),
        );
        let smooth = s.objects[4..]
            .iter()
            .filter(|o| matches!(o.shape, Shape::SmoothTriangle { .. }))
            .count();
        let flat = s.objects[4..]
            .iter()
            .filter(|o| matches!(o.shape, Shape::Triangle { .. }))
            .count();
        (smooth, flat)
    };
    let n = tris.len();
    assert_eq!(
        count("vn.obj", ""),
        (n, 0),
        "default: smooth, the file has vn"
    );
    assert_eq!(count("vn.obj", "smooth = false"), (0, n));
    assert_eq!(count("plain.obj", ""), (0, n), "default: flat, no vn");
    assert_eq!(count("plain.obj", "smooth = true"), (n, 0), "computed");
    // Computed normals of a welded sphere are close to the radius; this one is unwelded (each
    // corner its own vertex), so they are its faces' normals: flat, but smooth triangles.
    let s = load(
        d,
        &scene_text(
            "[materials.m]",
            &mesh_object("plain.obj", "material = \"m\"\nsmooth = true"),
        ),
    );
    let Shape::SmoothTriangle(smooth) = &s.objects[4].shape else {
        panic!()
    };
    let (v, got) = (&smooth.vertices, &smooth.normals);
    let face = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
    assert!((got[0] - face).length() < 1e-12);
}

/// A box of two groups: the red faces diffuse, the others a tinted mirror.
const TWO_GROUPS_MTL: &str = "# two materials\nnewmtl red\nKa 0.2 0.1 0.05\nKd 0.8 0.1 0.1\nKs 0.5 0.4 0.3\nNs 20\nillum 2\n\nnewmtl chrome\nillum 3\nKd 0.1 0.1 0.1\nKs 0.9 0.8 0.7\nNs 80\n";

/// The scene materials those two map to (docs/scene-format.md, "MTL materials").
const MAPPED: &str = "[materials.red]\ncolor = [0.8, 0.1, 0.1]\nambient = 0.2\ndiffuse = 1\nspecular = 0.5\nshininess = 20\n\
    [materials.chrome]\ntype = \"mirror\"\ncolor = [0.1, 0.1, 0.1]\nambient = 0.1\ndiffuse = 1\nspecular = 0.9\nshininess = 80\ntint = [0.9, 0.8, 0.7]\n";

#[test]
fn mtl_materials_render_like_the_scene_materials_they_map_to() {
    let dir = folder();
    let d = dir.path();
    let tris = body();
    let moved =
        |t: &[[DVec3; 3]], by: DVec3| t.iter().map(|t| t.map(|p| p + by)).collect::<Vec<_>>();
    // Two bodies side by side, so the mirror one shows the red one.
    let (a, b) = (
        moved(&tris, DVec3::new(-0.4, -0.5, 0.0)),
        moved(&tris, DVec3::new(0.4, -0.5, 0.0)),
    );
    let mut both = a.clone();
    both.extend(&b);
    let text = obj_text(&both, None);
    // The faces of `a` under usemtl red, those of `b` under usemtl chrome.
    let split = text.find(&format!("f {} ", 3 * a.len() + 1)).unwrap();
    let faces_at = text.find("f 1 ").unwrap();
    let grouped = format!(
        "mtllib shiny.mtl\n{}usemtl red\n{}usemtl chrome\n{}",
        &text[..faces_at],
        &text[faces_at..split],
        &text[split..]
    );
    std::fs::write(d.join("pair.obj"), grouped).unwrap();
    std::fs::write(d.join("shiny.mtl"), TWO_GROUPS_MTL).unwrap();
    std::fs::write(d.join("a.obj"), obj_text(&a, None)).unwrap();
    std::fs::write(d.join("b.obj"), obj_text(&b, None)).unwrap();

    let from_mtl = load(d, &scene_text("", &mesh_object("pair.obj", "")));
    let names: Vec<&str> = from_mtl.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["white", "pair.obj/red", "pair.obj/chrome"]);
    let split_scene = load(
        d,
        &scene_text(
            MAPPED,
            &format!(
                "{}{}",
                mesh_object("a.obj", "material = \"red\""),
                mesh_object("b.obj", "material = \"chrome\"")
            ),
        ),
    );
    assert_eq!(from_mtl.objects.len(), split_scene.objects.len());
    for (x, y) in from_mtl.objects.iter().zip(&split_scene.objects) {
        assert_eq!(x.shape, y.shape);
        let (mx, my) = (from_mtl.material_of(x), split_scene.material_of(y));
        assert_eq!(
            whitted::Material {
                name: String::new(),
                ..mx.clone()
            },
            whitted::Material {
                name: String::new(),
                ..my.clone()
            }
        );
    }
    let image = render(&from_mtl);
    assert_eq!(differing_pixels(&image, &render(&split_scene)), 0);
    let distinct: std::collections::HashSet<[u32; 3]> =
        image.pixels.iter().map(|p| p.map(f32::to_bits)).collect();
    assert!(distinct.len() > 50, "{} distinct colours", distinct.len());

    // The negative controls: another Kd, another Ks (the mirror's tint), another image.
    for (from, to) in [
        ("Kd 0.8 0.1 0.1", "Kd 0.7 0.1 0.1"),
        ("Ks 0.9 0.8 0.7", "Ks 0.9 0.8 0.6"),
    ] {
        std::fs::write(d.join("shiny.mtl"), TWO_GROUPS_MTL.replace(from, to)).unwrap();
        let changed = render(&load(d, &scene_text("", &mesh_object("pair.obj", ""))));
        let n = differing_pixels(&image, &changed);
        assert!(n > 0, "`{to}` changed no pixel");
    }
    // A material in the scene overrides the OBJ's: then the MTL file is not even opened.
    std::fs::remove_file(d.join("shiny.mtl")).unwrap();
    let overridden = load(
        d,
        &scene_text(MAPPED, &mesh_object("pair.obj", "material = \"red\"")),
    );
    assert!(
        overridden
            .objects
            .iter()
            .all(|o| overridden.material_of(o).name != "chrome")
    );
}

#[test]
fn one_obj_in_two_meshes_shares_its_materials_and_never_takes_a_scene_name() {
    let dir = folder();
    let d = dir.path();
    std::fs::write(d.join("shiny.mtl"), TWO_GROUPS_MTL).unwrap();
    std::fs::write(
        d.join("t.obj"),
        "mtllib shiny.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
    )
    .unwrap();
    // A scene material named like the MTL one would be, and used by nothing in the OBJ.
    let text = scene_text(
        "[materials.\"t.obj/red\"]\ncolor = [0, 1, 0]",
        &format!(
            "{}{}",
            mesh_object("t.obj", ""),
            mesh_object("t.obj", "translate = [0, 0, 0.1]")
        ),
    );
    let s = load(d, &text);
    let names: Vec<&str> = s.materials.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["t.obj/red", "white", "t.obj/red (2)"]);
    assert_eq!(s.objects[4].material, s.objects[5].material);
    assert_eq!(
        s.material_of(&s.objects[4]).color,
        DVec3::new(0.8, 0.1, 0.1)
    );
    // An object cannot name an MTL material: only the scene's own are names.
    let text = scene_text(
        "",
        &format!(
            "{}[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 0.1\nmaterial = \"t.obj/red\"\n",
            mesh_object("t.obj", "")
        ),
    );
    let path = d.join("scene.toml");
    std::fs::write(&path, text).unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(
        e.contains("material `t.obj/red` is not defined (defined: white)"),
        "{e}"
    );
}
