//! Instanced meshes (docs/architecture.md, "Instances"): a mesh defined once and placed many times renders on
//! the CPU reference bit for bit like the same meshes placed as separate objects (the same
//! triangles in the same order, so the same ties), with the same ray count; a wrong transform
//! is seen (the negative control); the GPU agrees with the reference within the default
//! bounds; and the loader refuses what it must, at the key at fault.

use crate::common;

use common::{differing_pixels, scene};
use whitted::glam::DVec3;
use whitted::{Instance, Material, MeshDef, MeshTransform, Object, Scene, Shape, mesh};

/// `s` with every instance replaced by its mesh placed as mesh objects are placed (what a
/// `mesh` object of the instance's transform adds), after the scene's own objects and in
/// the order of the instances: the primitive order the tie rule reads. `nudge` moves the
/// placement of instance `k` by `by` (the negative control).
fn flattened(s: &Scene, nudge: Option<(usize, DVec3)>) -> Scene {
    let mut f = s.clone();
    f.instances.clear();
    f.meshes.clear();
    for (k, i) in s.instances.iter().enumerate() {
        let def = &s.meshes[i.mesh.0];
        let mut t = i.transform;
        if let Some((n, by)) = nudge
            && n == k
        {
            t.translate += by;
        }
        let shapes = match &def.normals {
            Some(n) => t.place_smooth(&def.triangles, n).unwrap(),
            None => t.place(&def.triangles),
        };
        for (j, shape) in shapes.into_iter().enumerate() {
            let material = i.material.unwrap_or(def.materials[j]);
            f.objects.push(Object { shape, material });
        }
    }
    f
}

fn cpu(s: &Scene) -> (whitted::Image, u64) {
    let r = whitted::cpu::render(s).unwrap_or_else(|e| panic!("{e}"));
    (r.image, r.stats.rays)
}

fn shelf() -> Scene {
    scene("instances/shelf.toml")
}

#[test]
fn the_shelf_loads_its_meshes_once_and_places_them_eight_times() {
    let s = shelf();
    assert_eq!(s.meshes.len(), 2);
    assert_eq!(s.instances.len(), 8);
    assert_eq!(s.meshes[0].name, "ball");
    assert_eq!(s.meshes[0].triangles.len(), 1280);
    assert!(s.meshes[0].normals.is_some(), "the icosphere has vn");
    assert!(s.meshes[1].normals.is_none(), "tetra is flat");
    assert_eq!(s.instanced_triangles(), 6 * 1280 + 2 * 4);
    // The walls: five quads.
    assert_eq!(s.object_count(), 10);
}

#[test]
fn instances_render_bit_for_bit_like_the_same_meshes_placed_as_objects() {
    let s = shelf();
    let f = flattened(&s, None);
    assert_eq!(f.object_count(), 10 + 6 * 1280 + 8);
    let (a, rays_a) = cpu(&s);
    let (b, rays_b) = cpu(&f);
    assert_eq!(differing_pixels(&a, &b), 0, "instances against objects");
    assert_eq!(rays_a, rays_b, "the same rays");
    // The image is not the background: the instances are seen (the back wall is behind
    // them, so a scene that dropped them would differ too: see the control below).
    let mut without = s.clone();
    without.instances.clear();
    let (c, _) = cpu(&without);
    assert!(
        differing_pixels(&a, &c) > 1000,
        "the instances are in the image"
    );
}

#[test]
fn a_wrong_instance_transform_is_seen() {
    // The negative control of the test above: one instance moved by 1e-3 (under a pixel's
    // width at this size, 0.0125) changes pixels, so that bit-for-bit agreement is not the
    // comparison of two images that cannot differ.
    let s = shelf();
    let (a, _) = cpu(&s);
    for k in [0, 2, 7] {
        let (b, _) = cpu(&flattened(&s, Some((k, DVec3::new(1e-3, 0.0, 0.0)))));
        let n = differing_pixels(&a, &b);
        assert!(n > 0, "instance {k} moved by 1e-3 changed no pixel");
    }
}

#[test]
fn a_scene_moved_far_away_renders_its_instances_where_its_objects_go() {
    // Placed at its own origin before it is traced (rules::placed): the instances' offsets
    // move with the objects, so the moved scene renders like the one at the origin, within
    // the rounding of the move (1e5 is exact for these coordinates' binary fractions only
    // approximately: a few pixels may differ).
    let s = shelf();
    let far = s.translated(DVec3::new(1e5, -2e5, 3e5));
    let (a, rays_a) = cpu(&s);
    let (b, rays_b) = cpu(&far);
    let n = differing_pixels(&a, &b);
    assert!(n < 40, "{n} pixels differ after the move");
    let d = (rays_a as f64 - rays_b as f64).abs() / rays_a as f64;
    assert!(d < 1e-3, "rays {rays_a} against {rays_b}");
}

#[test]
fn instances_built_in_code() {
    let mut scene = Scene::new();
    scene.render.width = 32;
    scene.render.height = 32;
    let white = scene.add_material(Material::diffuse("white", DVec3::splat(0.75)));
    let mirror = scene.add_material(Material::mirror("mirror", DVec3::ONE));
    let ball = mesh::icosphere(1);
    let id = scene.add_mesh_def(
        MeshDef::new("ball", ball.clone(), white).with_normals(mesh::vertex_normals(&ball)),
    );
    for k in 0..4 {
        let t = MeshTransform::new(0.2, DVec3::new(k as f64 * 0.5 - 0.75, 0.0, 0.0));
        let i = Instance::new(id, t);
        scene
            .add_instance(if k % 2 == 1 {
                i.with_material(mirror)
            } else {
                i
            })
            .unwrap();
    }
    scene.add_light(whitted::Light::new(DVec3::new(0.0, 2.0, 3.0)));
    scene.validate().unwrap();
    let (a, _) = cpu(&scene);
    let (b, _) = cpu(&flattened(&scene, None));
    assert_eq!(differing_pixels(&a, &b), 0);
    // The mirror is only an instance's material: the GPU's variant must still trace
    // secondary rays (its key reads the instances' materials too); and the only smooth
    // triangles are instanced ones: the GPU must still shade them smooth.
    common::with_gpu("instances_mirror_override", |gpu| {
        common::assert_parity_within(
            gpu,
            "instances_mirror_override",
            &scene,
            common::Bounds::DEFAULT,
        );
    });
    // A mesh id that does not exist, a transform the format refuses, an instance beyond the
    // format's range: refused by validate and add_instance.
    let mut bad = scene.clone();
    bad.instances[0].mesh = whitted::MeshId(9);
    assert!(
        bad.validate()
            .unwrap_err()
            .to_string()
            .contains("mesh id 9")
    );
    let zero = MeshTransform {
        scale: DVec3::ZERO,
        ..MeshTransform::default()
    };
    assert!(scene.clone().add_instance(Instance::new(id, zero)).is_err());
    let mut far = scene.clone();
    far.instances[0].transform.scale = DVec3::splat(1e16);
    assert!(
        far.validate()
            .unwrap_err()
            .to_string()
            .contains("past the limit")
    );
}

#[test]
fn a_mesh_defined_with_its_own_transform_is_placed_by_both() {
    // [meshes.tetra] has scale 0.5, rotate [0, 30, 0], translate [0, 0.1, 0]: its triangles
    // are stored placed by it, and each instance's transform applies after.
    let s = shelf();
    let tetra = &s.meshes[1];
    let file = mesh::load_obj(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/instances/tetra.obj"
    ))
    .unwrap();
    let own = MeshTransform {
        scale: DVec3::splat(0.5),
        rotate: DVec3::new(0.0, 30.0, 0.0),
        translate: DVec3::new(0.0, 0.1, 0.0),
    };
    let placed: Vec<[DVec3; 3]> = own
        .place(&file)
        .iter()
        .map(|s| *s.triangle().unwrap())
        .collect();
    assert_eq!(tetra.triangles, placed);
    assert!(matches!(
        flattened(&s, None).objects.last().unwrap().shape,
        Shape::Triangle { .. }
    ));
}

fn load_err(text: &str) -> String {
    match Scene::from_toml_str(text, "t.toml") {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => e.to_string(),
    }
}

const HEAD: &str = "[camera]\n[materials.m]\n";

#[test]
fn the_loader_refuses_bad_instances_at_their_keys() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/instances");
    let def = format!("[meshes.t]\nfile = \"{dir}/tetra.obj\"\nmaterial = \"m\"\n");
    // An instance of a mesh that is not defined: at its `mesh` key, naming those that are.
    let e = load_err(&format!(
        "{HEAD}{def}[[objects]]\ntype = \"instance\"\nmesh = \"bunny\"\n"
    ));
    assert!(e.starts_with("t.toml:8:8:"), "{e}");
    assert!(
        e.contains("mesh `bunny` is not defined") && e.contains(": t)"),
        "{e}"
    );
    // No `mesh`.
    let e = load_err(&format!("{HEAD}{def}[[objects]]\ntype = \"instance\"\n"));
    assert!(e.contains("instance object needs `mesh`"), "{e}");
    // A key a mesh table does not take.
    let e = load_err(&format!("{HEAD}{def}colour = 1\n"));
    assert!(e.starts_with("t.toml:6:1:") && e.contains("colour"), "{e}");
    // A mesh table without `file`.
    let e = load_err(&format!("{HEAD}[meshes.t]\nmaterial = \"m\"\n"));
    assert!(e.contains("mesh `t` needs `file`"), "{e}");
    // A geometry key an instance does not take.
    let e = load_err(&format!(
        "{HEAD}{def}[[objects]]\ntype = \"instance\"\nmesh = \"t\"\nfile = \"x.obj\"\n"
    ));
    assert!(
        e.contains("`file` is not a key of an instance object"),
        "{e}"
    );
    // A scale of zero, and an instance placed past the format's range.
    let e = load_err(&format!(
        "{HEAD}{def}[[objects]]\ntype = \"instance\"\nmesh = \"t\"\nscale = 0\n"
    ));
    assert!(e.starts_with("t.toml:9:9:") && e.contains("scale"), "{e}");
    let e = load_err(&format!(
        "{HEAD}{def}[[objects]]\ntype = \"instance\"\nmesh = \"t\"\ntranslate = [2e15, 0, 0]\n"
    ));
    assert!(e.contains("past the limit"), "{e}");
    // A material override that does not exist.
    let e = load_err(&format!(
        "{HEAD}{def}[[objects]]\ntype = \"instance\"\nmesh = \"t\"\nmaterial = \"gold\"\n"
    ));
    assert!(e.contains("material `gold` is not defined"), "{e}");
}

#[test]
fn instances_count_in_the_memory_estimate_and_the_primitive_limit() {
    // Each instance adds a record to the estimate the memory check reads before anything is
    // built (Work::memory_estimate), and its mesh's triangles count once.
    let mut s = shelf();
    let base = whitted::Work::Compare.memory_estimate(&s);
    let ball = s.instances[0];
    for k in 0..1000 {
        let mut i = ball;
        i.transform.translate.x += k as f64 * 1e-3;
        s.instances.push(i);
    }
    let more = whitted::Work::Compare.memory_estimate(&s);
    assert!(more - base >= 1000 * 200, "{base} -> {more}");
    assert!(
        more - base <= 1000 * 1024,
        "{base} -> {more}: an instance is a small record"
    );
    // Past 2^29 - 1 primitives (objects and placed triangles together) a scene is refused:
    // 2^20 triangles placed 512 times.
    let mut big = Scene::new();
    let m = big.add_material(Material::diffuse("m", DVec3::ONE));
    let tri = [DVec3::ZERO, DVec3::X, DVec3::Y];
    let id = big.add_mesh_def(MeshDef::new("big", vec![tri; 1 << 20], m));
    for _ in 0..512 {
        big.add_instance(Instance::new(id, MeshTransform::default()))
            .unwrap();
    }
    let e = big.validate().unwrap_err().to_string();
    assert!(
        e.contains("536870912 primitives") && e.contains("past the limit"),
        "{e}"
    );
    big.instances.pop();
    big.validate().unwrap();
}

#[test]
fn instances_on_the_gpu_agree_with_the_reference() {
    common::with_gpu("instances_shelf", |gpu| {
        common::assert_parity_within(gpu, "instances_shelf", &shelf(), common::Bounds::DEFAULT);
    });
}
