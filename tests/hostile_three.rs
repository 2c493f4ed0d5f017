//! The third round of hostile inputs (issue 38), through the real binary: scenes where the
//! GPU's image was silently another than the CPU's (now the same, or refused in one line that
//! names the limit: docs/numerics.md, "Things too far or too small for f32"), and messages
//! that said what was not true (docs/command-line.md).

use crate::common;

use common::binary::{cpu_render, dir, fails_with, gpu_skipped, stderr, whitted, within};
use std::path::{Path, PathBuf};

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

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The bounds the issue holds an agreeing image to: no pixel over 0.1, at most 0.5% over 1/255.
const AGREES: [&str; 4] = ["--max-over-0-1", "0", "--max-over-1-255", "0.005"];

/// `compare` of `scene` within [`AGREES`] on the software traversal, and on the hardware one
/// where the adapter has ray queries (Mesa 25's lavapipe; 22.3 has none, and says so).
fn agrees(scene: &Path) {
    let hardware = common::gpu().is_some_and(|g| g.has_ray_queries());
    let accels: &[&str] = if hardware {
        &["software", "hardware"]
    } else {
        eprintln!(
            "{}: no ray queries here, the software traversal only",
            scene.display()
        );
        &["software"]
    };
    for accel in accels {
        let o = within(
            whitted()
                .arg("compare")
                .args(AGREES)
                .args(["--accel", accel])
                .arg(scene),
            120,
        );
        assert!(
            o.status.success(),
            "{} ({accel}): {}{}",
            scene.display(),
            String::from_utf8_lossy(&o.stdout),
            stderr(&o)
        );
    }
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

// Wrong words (items 9-14 and the cheap ones): what a message or an output said that was not
// true.

/// The camera path of tests/new_user.rs's orbit, 3 frames at `px` pixels square.
fn orbit(px: u32) -> String {
    format!(
        "[render]\nwidth = {px}\nheight = {px}\n[animation]\nframes = 3\n[camera]\n\
         position = [0, 0.5, 4]\n[[camera.keys]]\nframe = 0\nposition = [-2, 0.5, 3.5]\n\
         [[camera.keys]]\nframe = 2\nposition = [2, 0.5, 3.5]\n[materials.m]\n\
         color = [0.8, 0.3, 0.2]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
         radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n"
    )
}

/// [`orbit`]'s scene without its camera path.
fn still(px: u32) -> String {
    let text = orbit(px).replace("[animation]\nframes = 3\n", "");
    let keys = text.find("[[camera.keys]]").unwrap();
    let end = text.find("[materials.m]").unwrap();
    format!("{}{}", &text[..keys], &text[end..])
}

#[test]
fn every_frames_folder_is_checked_before_any_frame_is_rendered() {
    // Item 9: `-o fo/{frame}/x.png` was refused for its literal folder `fo/{frame}`; with that
    // folder there, frames 0 and 1 rendered and frame 2 failed after them.
    let d = dir("three-frame-folders");
    let scene = write(&d, "orbit.toml", &orbit(8));
    for k in 0..3 {
        std::fs::create_dir_all(d.join(format!("fo/{k}"))).unwrap();
    }
    let template = d.join("fo/{frame}/x.png");
    let o = within(cpu_render(&template, 8).arg(&scene), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 0..3 {
        assert!(d.join(format!("fo/{k}/x.png")).exists(), "frame {k}");
    }
    // A literal `fo/{frame}` folder, and frame 2's missing: refused before frame 0.
    std::fs::create_dir_all(d.join("fe/{frame}")).unwrap();
    std::fs::create_dir_all(d.join("fe/0")).unwrap();
    std::fs::create_dir_all(d.join("fe/1")).unwrap();
    let o = within(cpu_render(&d.join("fe/{frame}/x.png"), 8).arg(&scene), 60);
    fails_with(&o, &["fe/2", "does not exist"]);
    assert!(!d.join("fe/0/x.png").exists(), "frame 0 was rendered first");
}

#[test]
fn compare_of_one_image_says_it_takes_two() {
    // Item 10: "the scene file is not UTF-8 text".
    let d = dir("three-compare-one");
    let png = d.join("r.png");
    let o = within(&mut cpu_render(&png, 8), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = within(whitted().arg("compare").arg(&png), 60);
    fails_with(
        &o,
        &["r.png: compare takes two images (compare A.png B.png), or a scene; this is one"],
    );
    // Its sheet may not be written over an input.
    let o = within(
        whitted()
            .args(["compare", "--diff"])
            .arg(&png)
            .arg(&png)
            .arg(d.join("./r.png")),
        60,
    );
    fails_with(&o, &["--diff", "that is the input", "would overwrite it"]);
    assert!(whitted::Image::open(&png).is_ok(), "the input is intact");
    // Flags of a scene's renders are said to be ignored, once.
    let o = within(
        whitted()
            .args([
                "compare", "--width", "9", "--frame", "1", "--shader", "baked",
            ])
            .arg(&png)
            .arg(&png),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert_eq!(
        err.matches("note: --width, --frame, --shader apply to a scene's renders")
            .count(),
        1,
        "{err}"
    );
    // Without them, no note.
    let o = within(whitted().arg("compare").arg(&png).arg(&png), 60);
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
}

#[test]
fn a_bad_progress_interval_is_refused() {
    // Item 11: WHITTED_PROGRESS_SECONDS=text (or -1, nan, inf, "", 1s) was taken as 10.
    let d = dir("three-progress");
    for bad in ["text", "-1", "nan", "inf", "", "1s", "1e9"] {
        let o = within(
            cpu_render(&d.join("p.png"), 8).env("WHITTED_PROGRESS_SECONDS", bad),
            60,
        );
        fails_with(
            &o,
            &[
                &format!("WHITTED_PROGRESS_SECONDS={bad}: expected a number of seconds"),
                "at least 0 and below 1e9",
            ],
        );
        assert!(!d.join("p.png").exists());
    }
    let o = within(
        cpu_render(&d.join("p.png"), 8).env("WHITTED_PROGRESS_SECONDS", "0.5"),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn an_absolute_mtllib_into_the_objs_folder_is_read() {
    // Item 12: refused as "outside the OBJ's folder"; canonical paths are compared.
    let d = dir("three-mtl-absolute");
    std::fs::write(d.join("red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let red = d.join("red.mtl").canonicalize().unwrap();
    let obj = format!(
        "mtllib {}\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl red\nf 1 2 3\n",
        red.display()
    );
    let scene = common::binary::mtl_mesh_scene(&d, obj.as_bytes());
    let o = within(cpu_render(&d.join("in.png"), 16).arg(&scene), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    let image = whitted::Image::open(d.join("in.png")).unwrap();
    let centre = image.pixels[(8 * 16 + 8) as usize];
    assert!(centre[0] > 0.1 && centre[1] < 0.01, "red: {centre:?}");
    // One outside it still is refused.
    let obj = "mtllib /etc/hostname\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";
    let scene = common::binary::mtl_mesh_scene(&d, obj.as_bytes());
    let o = within(cpu_render(&d.join("out.png"), 16).arg(&scene), 60);
    fails_with(&o, &["outside the OBJ's folder"]);
}

#[test]
fn an_interrupted_batch_names_the_outputs_it_keeps() {
    // Item 13: SIGTERM in the third scene of a batch said "no output was written", while the
    // first two were written and kept.
    let d = dir("three-interrupt");
    let small = write(&d, "a.toml", &still(8));
    std::fs::copy(&small, d.join("b.toml")).unwrap();
    let slow = write(
        &d,
        "c.toml",
        &still(2048).replace("[render]\n", "[render]\nsamples = 64\n"),
    );
    let child = whitted()
        .args(["render", "--backend", "cpu", "-o"])
        .arg(d.join("{name}.png"))
        .arg(&small)
        .arg(d.join("b.toml"))
        .arg(&slow)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    // Until b.png is in place and c.png's temporary file is there: the third scene runs.
    let third_runs = || d.join("b.png").exists() && !common::binary::temporaries(&d).is_empty();
    while !third_runs() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SAFETY: signals a child of this process that has not been waited for.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    assert_eq!(rc, 0);
    let o = common::binary::wait_within(child, 60).expect("it stops");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("interrupted: 2 outputs written before it are kept (")
            && err.contains("a.png, ")
            && err.contains("b.png); the work in progress was not written"),
        "{err}"
    );
    assert!(!d.join("c.png").exists() && common::binary::temporaries(&d).is_empty());
}

#[test]
fn bench_rows_are_what_was_rendered_whatever_the_file_samples() {
    // Item 14: `bench --families samples` of a scene whose file sets `adaptive` rendered the
    // adaptive configuration in every row, labelled "1 spp" to "64 spp".
    if gpu_skipped("bench_rows_are_what_was_rendered") {
        return;
    }
    let d = dir("three-bench-adaptive");
    let plain = still(8);
    let rays = |name: &str, text: &str| -> Vec<String> {
        let scene = write(&d, name, text);
        let csv = d.join("b.csv");
        let o = within(
            whitted()
                .args(["bench", "--width", "16", "--height", "16", "--runs", "1"])
                .args(["--reference-samples", "4", "--families", "samples"])
                .arg("--csv")
                .arg(&csv)
                .arg(&scene),
            300,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let table = std::fs::read_to_string(&csv).unwrap();
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let at = |c: &str| header.iter().position(|h| *h == c).unwrap();
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{} {} {}", f[at("backend")], f[at("config")], f[at("rays")])
            })
            .collect()
    };
    let sampled = plain.replace(
        "[render]\n",
        "[render]\nadaptive = 0.01\nadaptive_depth = 3\n",
    );
    let (a, b) = (rays("plain.toml", &plain), rays("adaptive.toml", &sampled));
    assert_eq!(a.len(), 8, "{a:?}");
    assert_eq!(
        a, b,
        "the rows of a file with `adaptive` are the rows without"
    );
}

#[test]
fn ignored_flags_self_overwrites_and_odd_numbers_are_said_as_they_are() {
    let d = dir("three-cheap");
    // --adaptive-depth without adaptive sampling: said once.
    let png = d.join("r.png");
    let o = within(cpu_render(&png, 8).args(["--adaptive-depth", "3"]), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o)
            .matches("note: --adaptive-depth 3 applies to adaptive sampling")
            .count(),
        1,
        "{}",
        stderr(&o)
    );
    let o = within(
        cpu_render(&png, 8).args(["--adaptive-depth", "3", "--adaptive", "1/64"]),
        60,
    );
    assert!(!stderr(&o).contains("note:"), "{}", stderr(&o));
    // stitch over its own tile.
    let top = d.join("top.exr");
    let o = within(cpu_render(&top, 8).args(["--region", "0,0,8,8"]), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(&top).unwrap();
    let o = within(whitted().arg("stitch").arg(&top).arg(&top), 60);
    fails_with(&o, &["top.exr: that is the tile", "would overwrite it"]);
    assert_eq!(std::fs::read(&top).unwrap(), before);
    // A threshold of 1e300 in its shortest form, not 301 digits.
    let other = d.join("o.png");
    let mut dark = whitted::Image::open(&png).unwrap();
    dark.pixels.iter_mut().for_each(|p| *p = [0.0; 3]);
    dark.save(&other).unwrap();
    let o = within(
        whitted()
            .args(["compare", "--min-psnr", "1e300"])
            .arg(&png)
            .arg(&other),
        60,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("below 1e300"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("000000000000"), "{}", stderr(&o));
    // An all-NaN image: its max abs error is no number, not 0.
    let nan = d.join("nan.exr");
    let mut n = dark.clone();
    n.pixels.iter_mut().for_each(|p| *p = [f32::NAN; 3]);
    n.save(&nan).unwrap();
    let e = d.join("e.exr");
    dark.save(&e).unwrap();
    let o = within(whitted().arg("compare").arg(&e).arg(&nan), 60);
    let out = String::from_utf8_lossy(&o.stdout);
    let line = out
        .lines()
        .find(|l| l.contains("max abs error"))
        .unwrap_or("");
    assert!(
        line.contains("NaN (no pixel is finite in both images)"),
        "{out}"
    );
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

#[test]
fn checker_faces_take_one_cube_on_both_backends() {
    // Item 3: README's balls.toml with adaptive sampling at 1/64, whose corner samples land
    // on cube faces, had 3 pixels over 0.1 and 181 over 1/255: f64 put a sample on a face and
    // f32 just below it. The checker's tie rule (docs/numerics.md, "Ties") gives both one cube.
    let d = dir("three-checker-faces");
    if gpu_skipped("checker_faces_take_one_cube_on_both_backends") {
        return;
    }
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("<!-- file: balls.toml -->\n```toml\n").unwrap();
    let body = &readme[start..];
    let body = &body[body.find("[render]").unwrap()..];
    let balls = &body[..body.find("```").unwrap()];
    assert!(balls.contains("size = 0.5"));
    let adaptive = balls.replace("[render]\n", "[render]\nadaptive = 0.015625\n");
    agrees(&write(&d, "balls.toml", &adaptive));
}
