//! Scene loading: the format's own example parses, every invalid case gives its own clear error
//! at the right line and column, the Scene API counts what it holds, and each material type
//! has its own defaults (docs/scene-format.md, "Every key, with its default": a mirror or
//! glass has no local colour).

use glam::DVec3;
use whitted::{Error, Light, Material, MaterialKind, Scene, Shape};

const MINIMAL: &str = "[camera]\n[materials.m]\n";

/// Loads `text` expecting an error; returns (line, column, message).
fn error_of(text: &str) -> (usize, usize, String) {
    match Scene::from_toml_str(text, "case.toml") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(Error::Scene {
            origin,
            line,
            column,
            message,
        }) => {
            assert_eq!(origin, "case.toml");
            (line, column, message)
        }
        Err(other) => panic!("expected a positioned scene error, got {other}"),
    }
}

fn sphere(extra: &str) -> String {
    format!(
        "{MINIMAL}[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nmaterial = \"m\"\n{extra}\n"
    )
}

#[test]
fn the_format_example_parses_with_its_defaults() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/format_example.toml"
    );
    let scene = Scene::load(path).unwrap();
    // sphere + plane + triangle + quad (two triangles) + the eight faces of bunny.obj
    assert_eq!(scene.object_count(), 13);
    assert_eq!(scene.light_count(), 1);
    assert_eq!(scene.render.width, 512);
    assert_eq!(scene.render.max_depth, 5);
    assert_eq!(scene.render.min_weight, 0.0);
    assert_eq!(scene.camera.fov, 40.0);
    let cut = Scene::from_toml_str("[render]\nmin_weight = 0.004\n[camera]\n", "s.toml").unwrap();
    assert_eq!(cut.render.min_weight, 0.004);
    let white = &scene.materials[scene.material_id("white").unwrap().0];
    assert_eq!(white.kind, MaterialKind::Diffuse);
    assert!(!white.shadow);
    let glass = &scene.materials[scene.material_id("glass").unwrap().0];
    assert_eq!(
        glass.kind,
        MaterialKind::Refractive {
            ior: 1.5,
            fresnel: false
        }
    );
    assert!(
        !glass.shadow,
        "refractive materials do not block shadows by default"
    );
    // The defaults of its type (issue 27): no local colour, the spheres' highlight.
    assert_eq!((glass.ambient, glass.diffuse), (0.0, 0.0));
    assert_eq!((glass.specular, glass.shininess), (0.5, 50.0));
    match &scene.objects[3].shape {
        Shape::Triangle { vertices } => {
            assert_eq!(vertices[0], DVec3::new(-1.0, -1.0, -1.0));
            assert_eq!(vertices[2], DVec3::new(1.0, -1.0, 1.0));
        }
        other => panic!("quad should expand to triangles, got {other:?}"),
    }
}

#[test]
fn defaults_apply_when_tables_are_left_out() {
    let scene = Scene::from_toml_str("[camera]\n", "x").unwrap();
    assert_eq!(scene.render, whitted::RenderSettings::default());
    assert_eq!(scene.camera, whitted::Camera::default());
    assert_eq!(
        scene.warnings().len(),
        2,
        "no objects and no lights are warned about"
    );
}

#[test]
fn mesh_objects_load_relative_to_the_scene_file_scaled_then_translated() {
    let dir = std::env::temp_dir().join(format!("whitted-mesh-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::write(
        dir.join("models/tri.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let scene_path = dir.join("s.toml");
    let text =
        |extra: &str| format!("{MINIMAL}[[objects]]\ntype = \"mesh\"\nmaterial = \"m\"\n{extra}\n");
    std::fs::write(
        &scene_path,
        text("file = \"models/tri.obj\"\nscale = 2\ntranslate = [0, 0, -1]"),
    )
    .unwrap();
    let s = Scene::load(&scene_path).unwrap();
    assert_eq!(
        s.objects[0].shape,
        Shape::Triangle {
            vertices: [
                DVec3::new(0.0, 0.0, -1.0),
                DVec3::new(2.0, 0.0, -1.0),
                DVec3::new(0.0, 2.0, -1.0)
            ]
        }
    );
    // A missing file names itself and the scene line that asked for it.
    std::fs::write(&scene_path, text("file = \"models/none.obj\"")).unwrap();
    let e = Scene::load(&scene_path).unwrap_err().to_string();
    assert!(e.contains(":6:8:") && e.contains("none.obj"), "{e}");
    // A malformed file says so.
    std::fs::write(dir.join("models/bad.obj"), "v 0 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(&scene_path, text("file = \"models/bad.obj\"")).unwrap();
    let e = Scene::load(&scene_path).unwrap_err().to_string();
    assert!(e.contains("bad.obj") && e.contains("malformed"), "{e}");
    // Scale zero is refused; a mesh needs its file.
    std::fs::write(&scene_path, text("file = \"models/tri.obj\"\nscale = 0")).unwrap();
    let e = Scene::load(&scene_path).unwrap_err().to_string();
    assert!(e.contains(":7:9:") && e.contains("scale"), "{e}");
    let (line, _, msg) = error_of(&text(""));
    assert_eq!(line, 3);
    assert!(msg.contains("needs `file`"), "{msg}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn malformed_toml() {
    let (line, col, msg) = error_of("[camera]\nfov = = 3\n");
    assert_eq!(line, 2);
    assert!(col >= 5, "{col}");
    assert!(!msg.is_empty());
}

#[test]
fn missing_camera() {
    let (line, _, msg) = error_of("[render]\nwidth = 4\n");
    assert_eq!(line, 1);
    assert!(msg.contains("[camera]"), "{msg}");
}

#[test]
fn unknown_keys_at_every_level() {
    let (line, _, msg) = error_of("[camera]\n[renderer]\n");
    assert_eq!(line, 2);
    assert!(msg.contains("renderer"), "{msg}");
    let (line, _, msg) = error_of("[camera]\nfocus = 3\n");
    assert_eq!(line, 2);
    assert!(msg.contains("focus"), "{msg}");
    let (line, col, msg) = error_of(&sphere("radius = 1\nradios = 2"));
    assert_eq!((line, col), (8, 1));
    assert!(msg.contains("radios"), "{msg}");
    let (line, col, msg) = error_of(&sphere("radius = 1\nnormal = [0, 1, 0]"));
    assert_eq!((line, col), (8, 10));
    assert!(msg.contains("normal") && msg.contains("sphere"), "{msg}");
}

#[test]
fn wrong_types() {
    let (line, col, msg) = error_of("[camera]\nfov = \"wide\"\n");
    assert_eq!((line, col), (2, 7));
    assert!(msg.contains("invalid type"), "{msg}");
    let (line, _, msg) = error_of(&sphere("radius = [1]"));
    assert_eq!(line, 7);
    assert!(msg.contains("invalid type"), "{msg}");
    let (line, _, msg) = error_of("[camera]\nposition = [0, 0]\n");
    assert_eq!(line, 2);
    assert!(msg.contains("length"), "{msg}");
}

#[test]
fn missing_material_names_what_is_defined() {
    let (line, col, msg) = error_of(&format!(
        "{MINIMAL}[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"glass\"\n"
    ));
    assert_eq!((line, col), (7, 12));
    assert!(
        msg.contains("`glass` is not defined") && msg.contains("m"),
        "{msg}"
    );
}

#[test]
fn missing_geometry_key() {
    let (line, _, msg) = error_of(&sphere(""));
    assert_eq!(line, 3, "points at the object's table");
    assert!(msg.contains("needs `radius`"), "{msg}");
}

#[test]
fn radius_must_be_positive() {
    for r in ["0", "-1.5"] {
        let (line, col, msg) = error_of(&sphere(&format!("radius = {r}")));
        assert_eq!((line, col), (7, 10));
        assert!(msg.contains("radius must be > 0"), "{msg}");
    }
}

#[test]
fn zero_plane_normal() {
    let (line, col, msg) = error_of(&format!(
        "{MINIMAL}[[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\nmaterial = \"m\"\n"
    ));
    assert_eq!((line, col), (6, 10));
    assert!(msg.contains("normal must not be zero"), "{msg}");
}

#[test]
fn ior_must_be_positive() {
    for ior in ["0", "-1"] {
        let (line, col, msg) = error_of(&format!(
            "[camera]\n[materials.g]\ntype = \"refractive\"\nior = {ior}\n"
        ));
        assert_eq!((line, col), (4, 7));
        assert!(msg.contains("ior must be > 0"), "{msg}");
    }
}

#[test]
fn non_finite_numbers() {
    let (line, col, msg) = error_of(&sphere("radius = nan"));
    assert_eq!((line, col), (7, 10));
    assert!(msg.contains("finite"), "{msg}");
    let (line, col, msg) = error_of("[camera]\nposition = [0, inf, 3]\n");
    assert_eq!((line, col), (2, 12));
    assert!(msg.contains("finite"), "{msg}");
    let (line, _, msg) = error_of("[camera]\n[[lights]]\nposition = [0, 1, 0]\nintensity = -inf\n");
    assert_eq!(line, 4);
    assert!(msg.contains("finite"), "{msg}");
    let (line, _, msg) = error_of("[camera]\n[materials.m]\ncolor = [nan, 0, 0]\n");
    assert_eq!(line, 3);
    assert!(msg.contains("finite"), "{msg}");
}

#[test]
fn out_of_range_settings() {
    let cases = [
        ("width = 0", "width must be in 1..=16384"),
        ("height = 16385", "height must be in 1..=16384"),
        ("samples = 0", "samples must be in 1..=4096"),
        ("samples = 5000", "samples must be in 1..=4096"),
        ("max_depth = 65", "max_depth must be in 0..=64"),
        ("max_depth = -1", "max_depth must be a non-negative integer"),
        ("min_weight = -1", "min_weight must be >= 0"),
        (
            "min_weight = 1e-300",
            "min_weight must be 0 (off) or at least",
        ),
        (
            "min_weight = 1e7",
            "min_weight must be a finite number of magnitude",
        ),
        (
            "width = 99999999999",
            "width must be in 1..=16384, got 99999999999",
        ),
        ("width = -3", "width must be a non-negative integer, got -3"),
    ];
    for (line_text, expected) in cases {
        let (line, col, msg) = error_of(&format!("[camera]\n[render]\n{line_text}\n"));
        assert_eq!(line, 3, "{line_text}");
        assert_eq!(col, line_text.find('=').unwrap() + 3, "{line_text}");
        assert!(msg.contains(expected), "{line_text}: {msg}");
    }
    for fov in ["0", "180", "-5"] {
        let (line, _, msg) = error_of(&format!("[camera]\nfov = {fov}\n"));
        assert_eq!(line, 2);
        assert!(msg.contains("fov must be in (0, 180)"), "{msg}");
    }
}

#[test]
fn degenerate_cameras() {
    let (line, _, msg) = error_of("[camera]\nposition = [1, 2, 3]\nlook_at = [1, 2, 3]\n");
    assert_eq!(line, 3);
    assert!(msg.contains("look_at equals its position"), "{msg}");
    let (line, _, msg) = error_of("[camera]\nup = [0, 0, -2]\n");
    assert_eq!(line, 2);
    assert!(msg.contains("parallel"), "{msg}");
    let (line, _, msg) = error_of("[camera]\nup = [0, 0, 0]\n");
    assert_eq!(line, 2);
    assert!(msg.contains("up is zero"), "{msg}");
}

#[test]
fn unknown_types() {
    let (line, col, msg) = error_of("[camera]\n[materials.m]\ntype = \"glossy\"\n");
    assert_eq!((line, col), (3, 8));
    assert!(msg.contains("unknown material type `glossy`"), "{msg}");
    let (line, col, msg) = error_of(&format!(
        "{MINIMAL}[[objects]]\ntype = \"cone\"\nmaterial = \"m\"\n"
    ));
    assert_eq!((line, col), (4, 8));
    assert!(msg.contains("unknown object type `cone`"), "{msg}");
}

#[test]
fn duplicate_material_names_are_refused() {
    let (line, _, msg) = error_of("[camera]\n[materials.m]\n[materials.m]\n");
    assert_eq!(line, 3);
    assert!(msg.to_lowercase().contains("duplicate"), "{msg}");
}

#[test]
fn errors_name_the_file_on_disk() {
    let dir = std::env::temp_dir().join(format!("whitted-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "[camera]\n\nfov = 999\n").unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    assert!(e.starts_with(&format!("{}:3:7: ", path.display())), "{e}");
    let e = Scene::load("/no/such/scene.toml").unwrap_err().to_string();
    assert!(e.starts_with("/no/such/scene.toml: "), "{e}");
    let e = Scene::open("no-such-builtin").unwrap_err().to_string();
    assert!(e.contains("cornell"), "{e}");
}

#[test]
fn scene_api_adds_and_counts() {
    let mut scene = Scene::new();
    assert_eq!((scene.object_count(), scene.light_count()), (0, 0));
    let m = scene.add_material(Material::new("m", MaterialKind::Mirror));
    let again = scene.add_material(Material::new("m", MaterialKind::Diffuse));
    assert_eq!(m, again, "same name replaces");
    assert_eq!(scene.materials.len(), 1);
    scene.add_object(
        Shape::Sphere {
            center: DVec3::ZERO,
            radius: 1.0,
        },
        m,
    );
    scene.add_object(
        Shape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Y,
        },
        m,
    );
    scene.add_light(Light::new(DVec3::ONE));
    assert_eq!((scene.object_count(), scene.light_count()), (2, 1));
    scene.validate().unwrap();
    scene.add_object(
        Shape::Sphere {
            center: DVec3::ZERO,
            radius: -1.0,
        },
        m,
    );
    let e = scene.validate().unwrap_err().to_string();
    assert!(e.contains("object 2") && e.contains("radius"), "{e}");
}

#[test]
fn the_builtin_cornell_box_is_as_specified() {
    let s = Scene::builtin("cornell").unwrap();
    assert_eq!(s.object_count(), 12);
    assert_eq!(s.light_count(), 1);
    assert_eq!(s.lights[0].position, DVec3::new(0.0, 0.9, 0.0));
    let spheres: Vec<_> = s
        .objects
        .iter()
        .filter_map(|o| match o.shape {
            Shape::Sphere { center, radius } => Some((center, radius, s.material_of(o).kind)),
            _ => None,
        })
        .collect();
    assert_eq!(
        spheres,
        vec![
            (DVec3::new(-0.45, -0.6, -0.35), 0.4, MaterialKind::Mirror),
            (
                DVec3::new(0.5, -0.6, 0.3),
                0.4,
                MaterialKind::Refractive {
                    ior: 1.5,
                    fresnel: false
                }
            ),
        ]
    );
    // Every wall vertex lies on the box [-1, 1]^3 and no wall closes the front (z = 1 only at edges).
    for o in &s.objects {
        if let Shape::Triangle { vertices } = &o.shape {
            for v in vertices {
                assert!(v.abs().max_element() == 1.0);
            }
            assert!(!vertices.iter().all(|v| v.z == 1.0), "the front is open");
        }
    }
}

#[test]
fn a_key_left_in_the_wrong_table_says_which_table_it_belongs_in() {
    // The `[camera]` header deleted: its keys fall into [render], where they are unknown.
    let text = "[render]\nwidth = 8\nlook_at = [0, 0, 0]\n";
    let e = whitted::Scene::from_toml_str(text, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("s.toml:3:"), "{e}");
    assert!(e.contains("`look_at` belongs in [camera]"), "{e}");
    assert!(e.contains("table header missing"), "{e}");
    // A key of two tables names both; a key of none gets no hint.
    let e = whitted::Scene::from_toml_str("[render]\nposition = [0, 0, 1]\n", "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("[camera] or [[lights]]"), "{e}");
    let e = whitted::Scene::from_toml_str("[render]\nwidht = 8\n", "s.toml")
        .unwrap_err()
        .to_string();
    assert!(!e.contains("belongs in"), "{e}");
}

#[test]
fn mirror_and_glass_default_to_no_local_colour() {
    let glass = |extra: &str| {
        format!(
            "[camera]\n[materials.g]\ntype = \"refractive\"\nior = 1.5\n{extra}[[objects]]\n\
             type = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"g\"\n"
        )
    };
    let s = whitted::Scene::from_toml_str(&glass(""), "g.toml").unwrap();
    let m = &s.materials[0];
    assert_eq!(
        (m.ambient, m.diffuse, m.specular, m.shininess),
        (0.0, 0.0, 0.5, 50.0)
    );
    let mirror = whitted::Material::mirror("m", whitted::glam::DVec3::ONE);
    assert_eq!((mirror.ambient, mirror.diffuse), (0.0, 0.0));
    // The diffuse defaults are unchanged, and the old ones are a call (or four keys) away.
    let diffuse = whitted::Material::diffuse("d", whitted::glam::DVec3::ONE);
    assert_eq!(
        (diffuse.ambient, diffuse.diffuse, diffuse.specular),
        (0.1, 0.7, 0.0)
    );
    let classic = whitted::Material::classic("g", m.kind);
    let old = whitted::Scene::from_toml_str(
        &glass("ambient = 0.1\ndiffuse = 0.7\nspecular = 0\nshininess = 32\n"),
        "old.toml",
    )
    .unwrap();
    assert_eq!(old.materials[0], classic);
    // Negative control: the two glasses render differently (the old one milky).
    let render = |s: &whitted::Scene| {
        let mut s = s.clone();
        s.render.width = 16;
        s.render.height = 16;
        s.lights.push(whitted::Light::new(whitted::glam::DVec3::new(
            2.0, 3.0, 3.0,
        )));
        whitted::cpu::render(&s).unwrap().image
    };
    assert_ne!(render(&s), render(&old));
}
