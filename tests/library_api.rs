//! The library as a new user meets it: README.md's ten lines ("The library") run, and a
//! Cornell box with a mesh built in code with the calls of docs/library.md renders bit for bit
//! like the same scene loaded from its TOML file, and a changed material or mesh transform in
//! the file gives a different image. Both pages show the code here as it is.

use crate::common;

use common::differing_pixels;
use whitted::{Image, Scene};

/// README.md's ten lines, word for word (`the_manual_shows_this_code` checks it).
fn readme_example() -> whitted::Result<()> {
    // README begin
    use whitted::{GpuRenderer, Render, Scene, cpu, metrics::difference};

    let mut scene = Scene::builtin("cornell")?; // or Scene::load("balls.toml"), Scene::from_toml_str
    scene.render.width = 128; // the [render] table, as plain fields
    scene.render.height = 128;
    let gpu = GpuRenderer::new()?; // create once, render many scenes
    let Render { image, stats } = gpu.render(&scene)?; // linear f32 RGB, rays, times
    let reference = cpu::render(&scene)?.image; // the f64 reference, no GPU needed
    let d = difference(&reference, &image)?; // max_abs, rmse, pixels over 1/255, NaNs
    image.save(std::env::temp_dir().join("cornell.exr"))?; // PNG (sRGB) or EXR by the extension
    println!("{} rays, largest error {}", stats.rays, d.max_abs);
    // README end
    Ok(())
}

#[test]
fn the_readme_example_runs() {
    if common::binary::gpu_skipped("the_readme_example_runs") {
        return;
    }
    readme_example().expect("README.md's example (a GPU adapter, or WHITTED_SKIP_GPU=1)");
}

/// docs/library.md's example, word for word (`the_manual_shows_this_code` checks it).
fn cornell_in_code() -> whitted::Result<(Scene, Image)> {
    // docs/library.md begin
    use whitted::glam::DVec3;
    use whitted::{Light, Material, MeshTransform, Render, Scene, Shape, cpu};

    // The default camera looks at the box [-1, 1]^3 from +z (docs/scene-format.md).
    let mut scene = Scene::new();
    scene.render.width = 32;
    scene.render.height = 32;

    // Materials with the scene file's defaults: ka 0.1, kd 0.7, ks 0, shininess 32.
    let blue = scene.add_material(Material::diffuse("blue", DVec3::new(0.2, 0.3, 0.8)));
    let glass = scene.add_material(Material::glass("glass", 1.5).with_phong(0.0, 0.0, 0.5, 50.0));
    let green = scene.add_material(Material::diffuse("green", DVec3::new(0.15, 0.75, 0.15)));
    let mirror = Material::mirror("mirror", DVec3::ONE).with_phong(0.0, 0.0, 0.5, 50.0);
    let mirror = scene.add_material(mirror);
    let red = scene.add_material(Material::diffuse("red", DVec3::new(0.75, 0.15, 0.15)));
    let white = scene.add_material(Material::diffuse("white", DVec3::splat(0.75)));

    // Quads (two triangles each), as `type = "quad"`: corner, u, v.
    let (x, y, z) = (2.0 * DVec3::X, 2.0 * DVec3::Y, 2.0 * DVec3::Z);
    scene.add_quad(DVec3::new(-1.0, -1.0, -1.0), x, z, white); // floor
    scene.add_quad(DVec3::new(-1.0, 1.0, -1.0), x, z, white); // ceiling
    scene.add_quad(DVec3::new(-1.0, -1.0, -1.0), x, y, white); // back wall
    scene.add_quad(DVec3::new(-1.0, -1.0, -1.0), z, y, red); // left wall
    scene.add_quad(DVec3::new(1.0, -1.0, -1.0), z, y, green); // right wall
    let ball = |center| Shape::Sphere {
        center,
        radius: 0.4,
    };
    scene.add_object(ball(DVec3::new(-0.45, -0.6, -0.35)), mirror);
    scene.add_object(ball(DVec3::new(0.5, -0.6, 0.3)), glass);

    // An OBJ file scaled by 0.3, then moved, as `type = "mesh"` with `scale` and `translate`.
    let place = MeshTransform::new(0.3, DVec3::new(0.05, 0.25, -0.3));
    scene.add_obj("tests/scenes/bunny.obj", place, blue)?;

    scene.add_light(Light::new(DVec3::new(0.0, 0.9, 0.0))); // white, intensity 1
    let Render { image, .. } = cpu::render(&scene)?; // or whitted::GpuRenderer::new()?.render(&scene)?
    // docs/library.md end
    Ok((scene, image))
}

const TOML_PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/scenes/library_cornell.toml"
);

fn render(scene: &Scene) -> Image {
    whitted::cpu::render(scene).unwrap().image
}

#[test]
fn a_scene_built_in_code_renders_like_its_toml_file() {
    let (built, image) = cornell_in_code().unwrap();
    let loaded = Scene::load(TOML_PATH).unwrap();
    // 5 quads of 2 triangles, 2 spheres, the 8 faces of bunny.obj.
    assert_eq!(built.object_count(), 20);
    assert_eq!(
        built, loaded,
        "the same materials, objects, lights, camera and settings"
    );
    let from_file = render(&loaded);
    assert_eq!(
        differing_pixels(&image, &from_file),
        0,
        "bit-identical images"
    );
    // Not a blank image: the walls, spheres and mesh all show.
    let distinct: std::collections::HashSet<[u32; 3]> =
        image.pixels.iter().map(|p| p.map(f32::to_bits)).collect();
    assert!(distinct.len() > 100, "{} distinct colours", distinct.len());
}

/// The negative controls: the comparison above sees a changed wall colour, a changed mesh
/// scale and translation, and a changed glass ior.
#[test]
fn a_changed_material_or_transform_gives_a_different_image() {
    let (_, image) = cornell_in_code().unwrap();
    let text = std::fs::read_to_string(TOML_PATH).unwrap();
    let dir = std::env::temp_dir().join(format!("whitted-library-api-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/bunny.obj"),
        dir.join("bunny.obj"),
    )
    .unwrap();
    let variants = [
        (
            "[materials.red]\ncolor = [0.75, 0.15, 0.15]",
            "[materials.red]\ncolor = [0.7, 0.15, 0.15]",
        ),
        ("scale = 0.3", "scale = 0.31"),
        (
            "translate = [0.05, 0.25, -0.3]",
            "translate = [0.05, 0.2, -0.3]",
        ),
        (
            "[materials.glass]\ntype = \"refractive\"\nior = 1.5",
            "[materials.glass]\ntype = \"refractive\"\nior = 1.45",
        ),
    ];
    for (from, to) in variants {
        assert!(text.contains(from), "{from}");
        let path = dir.join("variant.toml");
        std::fs::write(&path, text.replace(from, to)).unwrap();
        let changed = render(&Scene::load(&path).unwrap());
        let n = differing_pixels(&image, &changed);
        eprintln!("`{to}`: {n} of {} pixels differ", image.pixels.len());
        assert!(n > 0, "`{to}` changed no pixel");
    }
    // The same file unchanged from the other folder still agrees (the control of the control).
    let path = dir.join("variant.toml");
    std::fs::write(&path, &text).unwrap();
    assert_eq!(
        differing_pixels(&image, &render(&Scene::load(&path).unwrap())),
        0
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_mesh_transform_the_file_refuses_is_refused_in_code() {
    use whitted::glam::DVec3;
    use whitted::{Error, Material, MeshTransform};
    let mut scene = Scene::new();
    let m = scene.add_material(Material::diffuse("m", DVec3::ONE));
    let tri = [[DVec3::ZERO, DVec3::X, DVec3::Y]];
    let e = scene.add_mesh(&tri, MeshTransform::new(0.0, DVec3::ZERO), m);
    assert!(
        matches!(&e, Err(Error::Invalid(msg)) if msg == "mesh: scale must be a finite, non-zero number, got 0"),
        "{e:?}"
    );
    let e = scene.add_obj(
        "tests/scenes/bunny.obj",
        MeshTransform::new(1.0, DVec3::NAN),
        m,
    );
    assert!(
        matches!(&e, Err(Error::Invalid(msg)) if msg.contains("translate")),
        "{e:?}"
    );
    assert_eq!(scene.object_count(), 0, "nothing was added");
    let e = scene
        .add_obj("tests/scenes/none.obj", MeshTransform::default(), m)
        .unwrap_err();
    assert!(
        matches!(&e, Error::Mesh { path, .. } if path == "tests/scenes/none.obj"),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("mesh file tests/scenes/none.obj: "),
        "{e}"
    );
    scene
        .add_mesh(&tri, MeshTransform::new(-2.0, DVec3::Z), m)
        .unwrap();
    // A negative scale mirrors the mesh: corners 1 and 2 swap, so that the winding's outside
    // stays outside (docs/scene-format.md, "Meshes").
    let placed = [
        DVec3::Z,
        DVec3::new(0.0, -2.0, 1.0),
        DVec3::new(-2.0, 0.0, 1.0),
    ];
    assert_eq!(
        scene.objects[0].shape,
        whitted::Shape::Triangle { vertices: placed }
    );
}

/// The code between each pair of markers in this file, unindented, as a Rust block.
fn shown(begin: &str, end: &str) -> String {
    let source = include_str!("library_api.rs");
    let b = source.find(begin).unwrap() + begin.len();
    let e = b + source[b..].find(end).unwrap();
    let example: String = source[b..e]
        .lines()
        .map(|l| l.strip_prefix("    ").unwrap_or(l))
        .map(|l| format!("{l}\n"))
        .collect();
    format!("```rust\n{example}```\n")
}

/// README.md shows `readme_example` and docs/library.md shows `cornell_in_code`, line for
/// line, so that the code a user copies is code that compiles and passes; the negative
/// control: a changed line is not found.
#[test]
fn the_manual_shows_this_code() {
    let readme = include_str!("../README.md");
    let block = shown("// README begin\n", "    // README end");
    assert!(
        readme.contains(&block),
        "README.md's \"The library\" section must show, as is:\n{block}"
    );
    assert!(!readme.contains(&block.replace("128", "129")));
    let library = include_str!("../docs/library.md");
    let block = shown("// docs/library.md begin\n", "    // docs/library.md end");
    assert!(
        library.contains(&block),
        "docs/library.md must show, as is:\n{block}"
    );
    assert!(!library.contains(&block.replace("0.3", "0.31")));
}
