//! Scenes at the edges of f32 (docs/numerics.md, "Things too far or too small for f32"), through
//! the real binary: where the GPU's image was silently another than the CPU's, it now agrees
//! within the project's bounds (on both traversals where the adapter has ray queries), or the
//! GPU refuses the scene in one line that names the limit and the CPU renders it: far lights
//! and objects, small far objects, checker cubes too small where they are seen, instance
//! scales below f32's normal numbers, mirror spheres and meshes around the camera, a field of
//! view too narrow, and what the differential fuzzer (tests/differential.rs) found. The
//! bounds have their negative control.

use crate::common;

use common::binary::{
    AGREES, agrees, cpu_render, dir, fails_with, gpu_skipped, stderr, whitted, within, write,
};
use std::path::Path;

/// A checker floor at y = 0 with cubes of `size`, the camera at `camera` looking at the
/// world's origin and one light at `light`, then `extra` (TOML of more objects), at `px`
/// pixels square: the scene of round three's probe.
fn floor(size: &str, camera: &str, light: &str, px: u32, extra: &str) -> String {
    format!(
        "[render]\nwidth = {px}\nheight = {px}\n[camera]\nposition = {camera}\n\
         look_at = [0, 0, 0]\nfov = 50\n[materials.floor]\ncolor = [0.9, 0.9, 0.9]\n\
         checker = {{ color = [0.1, 0.1, 0.1], size = {size} }}\n[materials.red]\n\
         color = [0.8, 0.2, 0.2]\n[materials.mirror]\ntype = \"mirror\"\n[[objects]]\n\
         type = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 1, 0]\nmaterial = \"floor\"\n\
         [[lights]]\nposition = {light}\n{extra}"
    )
}

fn sphere(center: &str, radius: &str, material: &str) -> String {
    format!(
        "[[objects]]\ntype = \"sphere\"\ncenter = {center}\nradius = {radius}\n\
         material = \"{material}\"\n"
    )
}

/// The tetrahedron of tests/scenes/instances as a mesh `t` and one instance of it with the
/// `placement` keys given.
fn tetra(d: &Path, material: &str, placement: &str) -> String {
    let obj = d.join("tetra.obj");
    if !obj.exists() {
        std::fs::copy(
            concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/tests/scenes/instances/tetra.obj"
            ),
            &obj,
        )
        .unwrap();
    }
    format!(
        "[meshes.t]\nfile = \"tetra.obj\"\nmaterial = \"{material}\"\n[[objects]]\n\
         type = \"instance\"\nmesh = \"t\"\n{placement}\n"
    )
}

/// [`floor`] of cubes 0.5 seen from (0, 3, 6), lit from (0, 10, 0), with [`tetra`]'s instance.
fn tetra_floor(d: &Path, material: &str, placement: &str, px: u32) -> String {
    floor(
        "0.5",
        "[0, 3, 6]",
        "[0, 10, 0]",
        px,
        &tetra(d, material, placement),
    )
}

/// `compare` of `scene` fails in one line with `words`, on both traversals (the refusal comes
/// before either is chosen), and the CPU renders it.
fn refused(scene: &Path, words: &[&str]) {
    for accel in ["software", "hardware"] {
        let o = within(whitted().args(["compare", "--accel", accel]).arg(scene), 60);
        fails_with(&o, words);
        assert!(stderr(&o).contains("--backend cpu"), "{}", stderr(&o));
    }
    let png = scene.with_extension("png");
    let o = within(cpu_render(&png, 16).arg(scene), 60);
    assert!(o.status.success(), "{}", stderr(&o));
}

/// Negative control of [`AGREES`]: the CPU's image of `scene` against the CPU's image of
/// `wrong` (what the GPU used to draw: the checker's colours swapped) fails the same bounds.
fn bounds_see(d: &Path, scene: &str, wrong: &str) {
    let (a, b) = (d.join("right.png"), d.join("wrong.png"));
    for (text, png) in [(scene, &a), (wrong, &b)] {
        let f = write(d, "control.toml", text);
        let o = within(
            whitted()
                .args(["render", "--backend", "cpu", "-o"])
                .arg(png)
                .arg(&f),
            60,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let o = within(whitted().arg("compare").args(AGREES).arg(&a).arg(&b), 60);
    assert!(!o.status.success(), "the bounds passed a wrong image");
    assert!(stderr(&o).contains("threshold exceeded"), "{}", stderr(&o));
}

/// The checker's two colours swapped, as round three's GPU drew them.
fn swapped(scene: &str) -> String {
    scene
        .replace("color = [0.9, 0.9, 0.9]", "color = [0.5, 0.5, 0.5]")
        .replace("color = [0.1, 0.1, 0.1]", "color = [0.9, 0.9, 0.9]")
        .replace("color = [0.5, 0.5, 0.5]", "color = [0.1, 0.1, 0.1]")
}

#[test]
fn a_field_of_view_too_narrow_for_f32_is_refused_on_the_gpu() {
    // Issue 26 (4, the tiny fov): at fov 1e-5 degrees the GPU's rays were 14% apart from the
    // CPU's, at 1e-300 half the pixels. Where neighbouring samples are closer than f32
    // directions resolve (MIN_SAMPLE_ANGLE) the GPU refuses; the CPU (f64) renders.
    if gpu_skipped("a_field_of_view_too_narrow") {
        return;
    }
    let d = dir("narrow-fov");
    let scene = |fov: &str| {
        let p = d.join(format!("fov{fov}.toml"));
        std::fs::write(
            &p,
            format!(
                "[render]\nwidth = 64\nheight = 64\n[camera]\nposition = [0, 0, 3]\n\
                 look_at = [1.0606601717798212, 0, 0]\nfov = {fov}\n[materials.m]\n\
                 color = [0.8, 0.3, 0.2]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
                 radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n"
            ),
        )
        .unwrap();
        p
    };
    for fov in ["1e-5", "1e-300"] {
        let o = within(whitted().arg("compare").arg(scene(fov)), 60);
        fails_with(&o, &["too narrow for the GPU's f32", "--backend cpu"]);
    }
    // The CPU renders 1e-5, and refuses 1e-300, where f64 directions cannot tell its samples
    // apart either (its image was one colour).
    let o = within(cpu_render(&d.join("cpu.png"), 64).arg(scene("1e-5")), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = within(cpu_render(&d.join("cpu.png"), 64).arg(scene("1e-300")), 60);
    fails_with(&o, &["too narrow for the CPU's f64", "widen the fov"]);
    // The silhouette at 0.001 degrees (2.7e-7 radians a pixel) still agrees.
    let o = within(
        whitted()
            .args(["compare", "--max-over-1-255", "0"])
            .arg(scene("0.001")),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_mirror_sphere_around_the_camera_agrees_or_is_refused() {
    // Issue 26 (4, the huge sphere): a mirror or fresnel glass sphere centred on the camera
    // sends its rays back past the camera onto the floor. Two causes put the GPU's image apart:
    // the shadow ray's moved origin used for shading, and the ray offset's sideways slide
    // (256 ulps of each coordinate); at radius 1e5 the mirror's image had 23% of its pixels
    // over 1/255 (max 0.17). Both are fixed; past 2^17 times the scene's reach, where f32's
    // own rounding of the sphere shows (1e7: 16% of the pixels), the GPU refuses.
    if gpu_skipped("a_mirror_sphere_around_the_camera") {
        return;
    }
    let d = dir("enclosing-sphere");
    let scene = |kind: &str, radius: &str| {
        let p = d.join(format!("{kind}{radius}.toml"));
        let material = match kind {
            "mirror" => "type = \"mirror\"",
            _ => "type = \"refractive\"\nior = 1.5\nfresnel = true",
        };
        std::fs::write(
            &p,
            format!(
                "[render]\nwidth = 64\nheight = 64\nmax_depth = 5\n[camera]\n\
                 position = [0, 0, 0]\nlook_at = [0, -0.3, -1]\nfov = 60\n\
                 [materials.dome]\n{material}\nambient = 0\ndiffuse = 0\n\
                 [materials.floor]\ncolor = [0.8, 0.3, 0.2]\n[materials.ball]\n\
                 color = [0.2, 0.8, 0.3]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
                 radius = {radius}\nmaterial = \"dome\"\n[[objects]]\ntype = \"plane\"\n\
                 point = [0, -1, 0]\nnormal = [0, 1, 0]\nmaterial = \"floor\"\n[[objects]]\n\
                 type = \"sphere\"\ncenter = [0.5, -0.5, -3]\nradius = 0.5\nmaterial = \"ball\"\n\
                 [[lights]]\nposition = [2, 3, 1]\n"
            ),
        )
        .unwrap();
        p
    };
    for (kind, radius) in [("mirror", "1e5"), ("fresnel", "1e5"), ("fresnel", "1e4")] {
        let o = within(
            whitted()
                .args(["compare", "--max-over-1-255", "0"])
                .arg(scene(kind, radius)),
            60,
        );
        assert!(o.status.success(), "{kind} {radius}: {}", stderr(&o));
    }
    // Refused past the ratio (reach 3.775: the far corner of the ball's box), with the radius
    // it may have; the CPU renders it.
    let o = within(whitted().arg("compare").arg(scene("mirror", "1e7")), 60);
    fails_with(
        &o,
        &[
            "object 1 is a mirror sphere of radius 1.000e7 around the camera",
            "keep its radius at most 4.948e5",
            "--backend cpu",
        ],
    );
    let o = within(
        cpu_render(&d.join("cpu.png"), 64).arg(scene("mirror", "1e7")),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn a_far_light_or_object_leaves_the_checker_where_it_is() {
    // Item 1: the only light at (0, 1e5, 0), a sun, moved the GPU's origin and with it the
    // checker's: all 256 pixels of a 16x16 image had the two colours swapped (0.64 off). The
    // origin now comes from what the camera sees near it; lights never count.
    let d = dir("three-far-light");
    let sun = floor("0.5", "[0, 10, 10]", "[0, 1e5, 0]", 16, "");
    bounds_see(&d, &sun, &swapped(&sun));
    if gpu_skipped("a_far_light_or_object_leaves_the_checker_where_it_is") {
        return;
    }
    agrees(&write(&d, "sun.toml", &sun));
    agrees(&write(&d, "sun2e4.toml", &sun.replace("1e5", "2e4")));
    let off_screen = floor(
        "0.5",
        "[0, 10, 10]",
        "[0, 10, 0]",
        16,
        &sphere("[0, 1, 100000]", "1", "red"),
    );
    agrees(&write(&d, "far-sphere.toml", &off_screen));
}

#[test]
fn a_small_far_object_is_refused_and_the_near_scene_keeps_its_precision() {
    // Item 2: a sphere of radius 0.5 at x = 1e9 pulled the GPU's origin to 5e8, where the
    // floor near the camera was known to 30 units: 200 of 256 pixels off. It is left out of
    // the placement now, and refused, being too far from it for f32 to resolve it.
    let d = dir("three-far-object");
    let far = floor(
        "0.5",
        "[0, 3, 6]",
        "[0, 10, 0]",
        16,
        &sphere("[1e9, 0, 0]", "0.5", "red"),
    );
    if gpu_skipped("a_small_far_object_is_refused") {
        return;
    }
    refused(
        &write(&d, "far.toml", &far),
        &[
            "object 2 (a sphere of radius 0.5 at [1e9, 0, 0]) is 1 across and 1e9 from where \
             the GPU places the scene (among what the camera sees near it, [0, 0, 0])",
            "f32 resolves 59.6 there, more than 1/256 of its size",
            "keep it within 65536 of that point (65536 times that), make it larger",
        ],
    );
    // An instance translated to 9e14 (old: 195 of 256 pixels off).
    let inst = tetra_floor(&d, "red", "translate = [9e14, 0, 0]", 16);
    refused(
        &write(&d, "instance.toml", &inst),
        &["instance 1 (of mesh `t` at [9e14, 0.1, -0.1]) is 1 across and 9e14 from where"],
    );
    // The fresnel parity scene with its orange ball moved up to y = 16385 (old: 214 pixels over
    // 0.1) or 1000 (16): the ball is left out of the placement and still drawn.
    let fresnel = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/parity/fresnel.toml"
    ))
    .unwrap();
    assert!(fresnel.contains("center = [1.1, -0.7, -0.8]"));
    for y in ["16385", "1000"] {
        let moved = fresnel.replace(
            "center = [1.1, -0.7, -0.8]",
            &format!("center = [1.1, {y}, -0.8]"),
        );
        agrees(&write(&d, &format!("fresnel{y}.toml"), &moved));
    }
}

#[test]
fn checker_cubes_the_gpu_cannot_resolve_are_refused_and_huge_ones_agree() {
    // Item 4. Cubes of 1e9 beside a ball at (-3.3, 0.5, -2.7): the checker's shift was reduced
    // to [0, 2 size), 2e9 - 3.3, which f32 rounds to 2e9: half of a 64x64 image off (1e6: 38
    // pixels). The shift nearest zero keeps it exact.
    let d = dir("three-checker");
    let ball = sphere("[-3.3, 0.5, -2.7]", "0.5", "red");
    let huge = floor("1e9", "[0, 10, 10]", "[0, 10, 0]", 64, &ball);
    bounds_see(&d, &huge, &swapped(&huge));
    if gpu_skipped("checker_cubes_the_gpu_cannot_resolve") {
        return;
    }
    agrees(&write(&d, "huge.toml", &huge));
    agrees(&write(
        &d,
        "large.toml",
        &huge.replace("size = 1e9", "size = 1e6"),
    ));
    // Cubes of 1e-5 on a floor 14 away (old: 224 of 256 pixels off), and cubes of 0.5 seen
    // from (0, 1e5, 1e5) (234 of 256): f32 cannot tell where a cell ends.
    let tiny = floor("1e-5", "[0, 10, 10]", "[0, 10, 0]", 16, "");
    refused(
        &write(&d, "tiny.toml", &tiny),
        &[
            "object 1 (a plane through [0, 0, 0]) has a checker of cubes 1e-5 across, seen \
             34.14 from where the GPU places the scene ([0, 0, 0])",
            "make the cubes at least 0.008335 (1/4096 of that distance)",
        ],
    );
    let far = floor("0.5", "[0, 1e5, 1e5]", "[0, 1e5, 0]", 16, "");
    refused(
        &write(&d, "far.toml", &far),
        &["has a checker of cubes 0.5 across, seen 341400 from where"],
    );
    // The same cubes from 100 away agree.
    agrees(&write(&d, "near.toml", &far.replace("1e5", "100")));
}

#[test]
fn an_instance_scaled_below_f32s_normal_numbers_is_refused() {
    // Item 5: `scale = [1, 1, 1e-39]` flattened the tetrahedron to a triangle facing the
    // camera, which the GPU flushed to nothing. Refused on the GPU; the CPU draws it.
    let d = dir("three-subnormal");
    if gpu_skipped("an_instance_scaled_below_f32s_normal_numbers") {
        return;
    }
    for s in ["1e-39", "1e-45", "1e-300"] {
        let scene = tetra_floor(&d, "red", &format!("scale = [1, 1, {s}]"), 16);
        refused(
            &write(&d, &format!("s{s}.toml"), &scene),
            &[
                &format!("instance 1 (of mesh `t`): its scale {s} is below f32's smallest"),
                "normal number (1.175e-38), which the GPU flushes to 0",
            ],
        );
    }
    // At f32's smallest normal number it is drawn the same.
    let edge = tetra_floor(&d, "red", "scale = [1, 1, 1.2e-38]", 16);
    agrees(&write(&d, "edge.toml", &edge));
}

#[test]
fn a_mirror_mesh_scaled_around_the_camera_is_refused() {
    // Item 6: a mirror tetrahedron scaled by 1e14 around the camera (old: 255 of 256 pixels
    // over 1/255). Round two's rule for a sphere around the camera now holds for triangles and
    // instances whose box is nearer the camera than their size.
    let d = dir("three-enclosing");
    if gpu_skipped("a_mirror_mesh_scaled_around_the_camera") {
        return;
    }
    let inst = tetra_floor(&d, "mirror", "scale = 1e14", 16);
    refused(
        &write(&d, "instance.toml", &inst),
        &[
            "instance 1 is a mirror instance of size 1.000e14 around the camera",
            "keep its size at most",
        ],
    );
    let mesh = inst.replace(
        "type = \"instance\"\nmesh = \"t\"",
        "type = \"mesh\"\nfile = \"tetra.obj\"\nmaterial = \"mirror\"",
    );
    let mesh = mesh.replace(
        "[meshes.t]\nfile = \"tetra.obj\"\nmaterial = \"mirror\"\n",
        "",
    );
    refused(
        &write(&d, "mesh.toml", &mesh),
        &["is a mirror triangle of size", "around the camera"],
    );
    // Scaled by 1e5 it agrees (a mirror room around the floor).
    agrees(&write(
        &d,
        "small.toml",
        &inst.replace("scale = 1e14", "scale = 1e5"),
    ));
}

#[test]
fn what_the_differential_fuzzer_found_is_refused() {
    // Item 8's fuzzer found, past this round's eight: a quad 1e5 long through the glass_in_out
    // scene (11 of 4096 pixels over 0.1 at 64x64), a mirror chain tinted 1e5 at depth 8, past
    // f32's range (181 of 576 pixels off), extreme iors and a camera on a floor. All are
    // refused now; a quad of 3e4, an ior of 50 and a camera 1e-6 above the floor agree.
    let d = dir("three-fuzzer");
    if gpu_skipped("what_the_differential_fuzzer_found_is_refused") {
        return;
    }
    let scene = |rel: &str| {
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/scenes")
                .join(rel),
        )
        .unwrap()
    };
    let glass = scene("parity/glass_in_out.toml");
    assert!(glass.contains("v = [0, 0, 0.8]"));
    let long = |v: &str| glass.replace("v = [0, 0, 0.8]", &format!("v = [{v}, 0, 0.8]"));
    refused(
        &write(&d, "quad1e5.toml", &long("1e5")),
        &[
            "(a triangle at [50000, -0.95, 0.7]) has a triangle 100000 across, 18180 times the \
             size of the scene near the camera (5.5)",
            "keep its triangles at most 45056 across (8192 times that size)",
        ],
    );
    agrees(&write(&d, "quad3e4.toml", &long("3e4")));
    let chain = scene("parity/mirror_chain.toml");
    assert!(chain.contains("tint = [0.9, 0.95, 0.9]"));
    let tinted = chain.replace("tint = [0.9, 0.95, 0.9]", "tint = [0.9, 1e5, 0.9]");
    refused(
        &write(&d, "tint.toml", &tinted),
        &["has a tint of 100000, which over max_depth 8 bounces carries a colour to about 2^"],
    );
    // An ior of 1000 in the total_internal scene (old: 40 of 4096 pixels over 0.1); 50 agrees.
    let dense = scene("parity/total_internal.toml");
    assert!(dense.contains("ior = 2.42"));
    refused(
        &write(&d, "ior.toml", &dense.replace("ior = 2.42", "ior = 1000")),
        &["material `diamond` has an ior of 1000, outside the 1/128 to 128 the GPU's f32"],
    );
    agrees(&write(
        &d,
        "ior50.toml",
        &dense.replace("ior = 2.42", "ior = 50"),
    ));
    // A camera 1e-7 or 1e-45 above a checker floor (old: 153 and 288 of 576 pixels off); 1e-6
    // agrees.
    let ball = sphere("[0.5, 0.5, 0]", "0.5", "red");
    let low = |h: &str| floor("0.5", &format!("[0, {h}, 10]"), "[0, 10, 0]", 24, &ball);
    for h in ["1e-7", "1e-45"] {
        refused(
            &write(&d, &format!("low{h}.toml"), &low(h)),
            &[
                &format!("the camera is {h} from the plane of object 1 (a plane through"),
                "move it at least 4.768e-7 off the plane",
            ],
        );
    }
    agrees(&write(&d, "low1e-6.toml", &low("1e-6")));
    // A tetrahedron instance stretched by 1e11 around the camera over a floor (old: 258 of
    // 576 pixels over 1/255, a shading gradient): its triangles against the camera's distance.
    let stretched = tetra_floor(&d, "red", "scale = [1, 1e11, 1e8]", 24);
    refused(
        &write(&d, "stretched.toml", &stretched),
        &["instance 1 (of mesh `t` at [0, 1e10, -1e7]) has a triangle 8e10 across"],
    );
}
