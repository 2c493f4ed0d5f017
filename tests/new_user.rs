//! What a new user expects (issue 27), through the real binary and the library as users call
//! them: sRGB PNGs by default, per-type material defaults, camera paths, checker floors,
//! `compare A B` of two images, progress lines in a log, and messages that point the right
//! way. Each image check has its negative control.

use crate::common;

use common::binary::{dir, fails_with, gpu_skipped, stderr, whitted, within};
use std::path::{Path, PathBuf};

fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The 8-bit RGB bytes of a PNG, as the file holds them.
fn png_bytes(p: &Path) -> Vec<u8> {
    let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    img.to_rgb8().into_raw()
}

const BALL: &str = "[render]\nwidth = 32\nheight = 24\n[camera]\nposition = [0, 0.5, 4]\n\
    [materials.m]\ncolor = [0.8, 0.3, 0.2]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
    radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n";

#[test]
fn pngs_are_srgb_by_default_and_linear_on_request() {
    let d = dir("png-encoding");
    let scene = write(&d, "ball.toml", BALL);
    let linear_scene = write(
        &d,
        "lin.toml",
        &BALL.replace("[render]\n", "[render]\npng = \"linear\"\n"),
    );
    let render = |scene: &Path, out: &str, extra: &[&str]| {
        let o = within(
            whitted()
                .args(["render", "--backend", "cpu"])
                .arg(scene)
                .arg("-o")
                .arg(d.join(out))
                .args(extra),
            60,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        d.join(out)
    };
    let exr = whitted::Image::open(render(&scene, "ball.exr", &[])).unwrap();
    let default = png_bytes(&render(&scene, "default.png", &[]));
    let srgb = png_bytes(&render(&scene, "srgb.png", &["--srgb"]));
    let linear = png_bytes(&render(&scene, "linear.png", &["--linear"]));
    let by_key = png_bytes(&render(&linear_scene, "key.png", &[]));
    let key_overridden = png_bytes(&render(&linear_scene, "key-srgb.png", &["--srgb"]));
    // The default is the sRGB encoding of the EXR's values, --linear (or the key) the old one.
    assert_eq!(default, exr.to_srgb8());
    assert_eq!(srgb, default);
    assert_eq!(linear, exr.to_rgb8());
    assert_eq!(by_key, linear);
    assert_eq!(key_overridden, default);
    // Negative control: the two encodings differ (mid-greys most).
    assert_ne!(linear, default);
    // An sRGB PNG says so in its sRGB chunk, for viewers that read it; a linear one has none.
    let chunk = |name: &str| {
        let bytes = std::fs::read(d.join(name)).unwrap();
        bytes.windows(4).any(|w| w == b"sRGB")
    };
    assert!(chunk("default.png") && !chunk("linear.png"));
    // Image::open reads a default PNG back near the linear values (8-bit sRGB steps).
    let back = whitted::Image::open(d.join("default.png")).unwrap();
    let worst = back
        .pixels
        .iter()
        .zip(&exr.pixels)
        .flat_map(|(a, b)| (0..3).map(move |c| (a[c] - b[c].clamp(0.0, 1.0)).abs()))
        .fold(0.0f32, f32::max);
    assert!(worst < 0.01, "{worst}");
    // Both flags at once is a usage error; a bad key value names the line.
    let o = whitted()
        .args(["render", "--srgb", "--linear", "--backend", "cpu"])
        .arg(&scene)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let bad = write(
        &d,
        "bad.toml",
        &BALL.replace("[render]\n", "[render]\npng = \"gamma\"\n"),
    );
    let o = within(whitted().args(["render", "--backend", "cpu"]).arg(&bad), 60);
    fails_with(
        &o,
        &[
            "bad.toml:2:7",
            "png must be one of srgb, linear, got `gamma`",
        ],
    );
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

const ORBIT: &str = "[render]\nwidth = 32\nheight = 24\n[animation]\nframes = 5\n\
    interpolation = \"catmull-rom\"\n[camera]\nposition = [0, 0.5, 4]\n[[camera.keys]]\n\
    frame = 0\nposition = [-2, 0.5, 3.5]\n[[camera.keys]]\nframe = 2\nposition = [0, 1, 4]\n\
    [[camera.keys]]\nframe = 4\nposition = [2, 0.5, 3.5]\nfov = 50\n[materials.m]\n\
    color = [0.8, 0.3, 0.2]\n[materials.g]\ntype = \"mirror\"\n[[objects]]\ntype = \"sphere\"\n\
    center = [0, 0, 0]\nradius = 1\nmaterial = \"g\"\n[[objects]]\ntype = \"plane\"\n\
    point = [0, -1, 0]\nnormal = [0, 1, 0]\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n";

/// The scene file of one frame of ORBIT: its camera written out (Rust prints f64 so that it
/// reads back to the same bits).
fn frame_file(scene: &whitted::Scene, k: u32) -> String {
    let c = scene.animation.as_ref().unwrap().camera_at(k);
    let v = |v: whitted::glam::DVec3| format!("[{:?}, {:?}, {:?}]", v.x, v.y, v.z);
    let render = &ORBIT[..ORBIT.find("[animation]").unwrap()];
    let rest = &ORBIT[ORBIT.find("[materials.m]").unwrap()..];
    format!(
        "{render}[camera]\nposition = {}\nlook_at = {}\nup = {}\nfov = {:?}\n{rest}",
        v(c.position),
        v(c.look_at),
        v(c.up),
        c.fov,
    )
}

#[test]
fn a_camera_path_renders_each_frame_like_its_own_scene_file() {
    let d = dir("orbit");
    let orbit = write(&d, "orbit.toml", ORBIT);
    let scene = whitted::Scene::load(&orbit).unwrap();
    let mut backends = vec!["cpu"];
    if !gpu_skipped("a_camera_path_renders_each_frame_like_its_own_scene_file") {
        backends.push("gpu");
    }
    for backend in backends {
        let out = d.join(format!("{backend}-{{frame}}.exr"));
        let o = within(
            whitted()
                .args(["render", "--backend", backend])
                .arg(&orbit)
                .arg("-o")
                .arg(&out),
            120,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("total: 5 frames"));
        let mut frames = Vec::new();
        for k in 0..5u32 {
            let file = write(&d, &format!("frame{k}.toml"), &frame_file(&scene, k));
            let single = d.join(format!("{backend}-single{k}.exr"));
            let o = within(
                whitted()
                    .args(["render", "--backend", backend])
                    .arg(&file)
                    .arg("-o")
                    .arg(&single),
                60,
            );
            assert!(o.status.success(), "{}", stderr(&o));
            let framed = whitted::Image::open(d.join(format!("{backend}-{k}.exr"))).unwrap();
            let alone = whitted::Image::open(&single).unwrap();
            let bits = |i: &whitted::Image| -> Vec<u32> {
                i.pixels.iter().flatten().map(|v| v.to_bits()).collect()
            };
            assert!(bits(&framed) == bits(&alone), "{backend} frame {k}");
            frames.push(framed);
        }
        // Negative control: the frames differ from each other (the camera moves).
        assert_ne!(frames[0], frames[1]);
        assert_ne!(frames[1], frames[4]);
    }
    // A range of frames, inclusive or not; one frame needs no {frame}.
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu", "--frames", "3..=4"])
            .arg(&orbit)
            .arg("-o")
            .arg(d.join("r{frame}.png")),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(d.join("r3.png").exists() && d.join("r4.png").exists() && !d.join("r2.png").exists());
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu", "--frames", "2"])
            .arg(&orbit)
            .arg("-o")
            .arg(d.join("two.png")),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Errors: several frames without {frame}, a range past the end, keys without a table.
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&orbit)
            .arg("-o")
            .arg(d.join("x.png")),
        60,
    );
    fails_with(&o, &["5 frames need `{frame}` in the output path"]);
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu", "--frames", "3..9"])
            .arg(&orbit)
            .arg("-o")
            .arg(d.join("y{frame}.png")),
        60,
    );
    fails_with(&o, &["--frames 3..9 reaches past its animation's 5 frames"]);
    let keys_alone = write(
        &d,
        "keys.toml",
        &ORBIT
            .replace("[animation]\nframes = 5\n", "")
            .replace("interpolation = \"catmull-rom\"\n", ""),
    );
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&keys_alone),
        60,
    );
    fails_with(
        &o,
        &[
            "keys.toml:",
            "[[camera.keys]] need an [animation] table with `frames`",
        ],
    );
    let backwards = write(
        &d,
        "back.toml",
        &ORBIT.replace("frame = 2\n", "frame = 0\n"),
    );
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&backwards),
        60,
    );
    fails_with(
        &o,
        &[
            "back.toml:",
            "camera keys must be at increasing frames: 0 comes after 0",
        ],
    );
    // The frame count at its limit loads; one past it, and a key past the last frame, do not.
    for (frames, last_key, error) in [
        ("1000000", "999999", None),
        (
            "1000001",
            "4",
            Some("frames must be in 1..=1000000, got 1000001"),
        ),
        (
            "5",
            "5",
            Some("a key's frame must be in 0..5 (0 to frames - 1), got 5"),
        ),
    ] {
        let text = ORBIT
            .replace("frames = 5\n", &format!("frames = {frames}\n"))
            .replace("frame = 4\n", &format!("frame = {last_key}\n"));
        let f = write(&d, "limit.toml", &text);
        let o = within(
            whitted()
                .args(["render", "--backend", "cpu", "--frames", "1", "-o"])
                .arg(d.join("limit.png"))
                .arg(&f),
            60,
        );
        match error {
            None => assert!(o.status.success(), "{frames}: {}", stderr(&o)),
            Some(e) => fails_with(&o, &["limit.toml:", e]),
        }
    }
}

#[test]
fn every_frame_of_a_path_reuses_one_pipeline() {
    if gpu_skipped("every_frame_of_a_path_reuses_one_pipeline") {
        return;
    }
    let scene = whitted::Scene::from_toml_str(ORBIT, "orbit.toml").unwrap();
    let gpu = whitted::GpuRenderer::new().expect("a GPU adapter (or WHITTED_SKIP_GPU=1)");
    for choice in [
        whitted::gpu::ShaderChoice::Auto,
        whitted::gpu::ShaderChoice::Specialised,
    ] {
        let before = gpu.pipeline_count();
        for k in 0..scene.frame_count() {
            gpu.run(&whitted::Request::new(&scene.frame(k)).shader(choice))
                .map(|r| r.render)
                .unwrap();
        }
        assert_eq!(gpu.pipeline_count() - before, 1, "{choice:?}");
    }
    // compare takes a frame of the path (its first by default), and refuses one past its end.
    let d = dir("compare-frame");
    let orbit = write(&d, "orbit.toml", ORBIT);
    let o = within(
        whitted()
            .args(["compare", "--frame", "4", "--max-over-0-1", "0"])
            .arg(&orbit),
        120,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("frame 4 of its 5"));
    let o = within(whitted().args(["compare", "--frame", "5"]).arg(&orbit), 60);
    fails_with(&o, &["--frame 5 is past its animation's 5 frames"]);
}

const CHECKER: &str = "[render]\nwidth = 96\nheight = 64\n[camera]\nposition = [0, 1.2, 4]\n\
    [materials.floor]\ncolor = [0.9, 0.9, 0.9]\nchecker = { color = [0.1, 0.1, 0.1], size = 0.5 }\n\
    [materials.m]\ntype = \"mirror\"\n[materials.b]\ncolor = [0.8, 0.3, 0.2]\n\
    checker = { color = [0.2, 0.3, 0.8], size = 0.25 }\n[[objects]]\ntype = \"plane\"\n\
    point = [0, -1, 0]\nnormal = [0, 1, 0]\nmaterial = \"floor\"\n[[objects]]\ntype = \"sphere\"\n\
    center = [-0.6, 0, 0]\nradius = 0.7\nmaterial = \"m\"\n[[objects]]\ntype = \"sphere\"\n\
    center = [0.9, -0.3, 0.5]\nradius = 0.6\nmaterial = \"b\"\n[[lights]]\nposition = [2, 3, 3]\n";

#[test]
fn a_checker_floor_is_the_same_on_both_backends_and_where_the_world_puts_it() {
    let d = dir("checker");
    let scene = write(&d, "chk.toml", CHECKER);
    let s = whitted::Scene::load(&scene).unwrap();
    // The rule at points a test can work out: the floor at y = -1 lies on a cube face and
    // takes the cube below it; x in [0, 0.5) and z in [0, 0.5) with y in [-1.5, -1): cube
    // (0, -3, 0), odd: the second colour.
    let floor = &s.materials[s.material_id("floor").unwrap().0];
    let up = whitted::glam::DVec3::Y;
    let at = |x, z| floor.color_at(whitted::glam::DVec3::new(x, -1.0, z), up);
    assert_eq!(at(0.25, 0.25), whitted::glam::DVec3::splat(0.1));
    assert_eq!(at(0.75, 0.25), whitted::glam::DVec3::splat(0.9));
    assert_eq!(at(-0.25, 0.25), whitted::glam::DVec3::splat(0.9));
    // The CPU moved by 1e5 renders the same pixels (the checker stays in the world).
    let cpu = |s: &whitted::Scene| whitted::cpu::render(s).unwrap().image.to_rgb8();
    let moved = s.translated(whitted::glam::DVec3::splat(1e5));
    let here = cpu(&s);
    assert_eq!(cpu(&moved), here);
    // Negative control: one colour changed changes the image.
    let mut other = s.clone();
    let id = other.material_id("b").unwrap();
    other.materials[id.0].checker.as_mut().unwrap().color.z = 0.2;
    assert_ne!(cpu(&other), here);
    if gpu_skipped("a_checker_floor") {
        return;
    }
    // GPU against CPU: measured 24 of 6144 pixels over 1/255 (0.4%) at 128x96, all on cube
    // edges near the horizon where cubes are smaller than a pixel; none over 0.1.
    let moved = write(&d, "moved.toml", &moved_file());
    for (f, shader) in [(&scene, "auto"), (&moved, "auto"), (&scene, "generic")] {
        let o = within(
            whitted()
                .args(["compare", "--max-over-0-1", "0", "--max-over-1-255", "0.01"])
                .args(["--shader", shader])
                .arg(f),
            120,
        );
        assert!(
            o.status.success(),
            "{} {shader}: {}",
            f.display(),
            stderr(&o)
        );
    }
}

/// CHECKER moved by 1e5 along every axis, as a file.
fn moved_file() -> String {
    CHECKER
        .replace(
            "position = [0, 1.2, 4]",
            "position = [100000, 100001.2, 100004]\nlook_at = [100000, 100000, 100000]",
        )
        .replace("point = [0, -1, 0]", "point = [100000, 99999, 100000]")
        .replace(
            "center = [-0.6, 0, 0]",
            "center = [99999.4, 100000, 100000]",
        )
        .replace(
            "center = [0.9, -0.3, 0.5]",
            "center = [100000.9, 99999.7, 100000.5]",
        )
        .replace(
            "position = [2, 3, 3]",
            "position = [100002, 100003, 100003]",
        )
}

#[test]
fn compare_takes_two_existing_images() {
    let d = dir("compare-images");
    let scene = write(&d, "ball.toml", BALL);
    let other = write(
        &d,
        "other.toml",
        &BALL.replace("0.8, 0.3, 0.2", "0.8, 0.3, 0.25"),
    );
    for (s, out) in [(&scene, "a.exr"), (&scene, "a.png"), (&other, "b.exr")] {
        let o = within(
            whitted()
                .args(["render", "--backend", "cpu"])
                .arg(s)
                .arg("-o")
                .arg(d.join(out)),
            60,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    }
    // An image against itself (EXR against its sRGB PNG: 8-bit steps), then against another.
    let o = within(
        whitted()
            .args(["compare", "--max-abs", "0.01"])
            .arg(d.join("a.exr"))
            .arg(d.join("a.png"))
            .arg("--diff")
            .arg(d.join("sheet.png")),
        60,
    );
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(o.status.success(), "{out}{}", stderr(&o));
    assert!(
        out.contains("(PNG read as srgb)") && out.contains("(EXR, linear)"),
        "{out}"
    );
    // In the order given, and the EXR clamped as the PNG is.
    assert!(
        out.starts_with("compare a = ") && out.contains("a.exr (EXR, linear) with b = "),
        "{out}"
    );
    assert!(out.contains("the EXR clamped to [0, 1]"), "{out}");
    assert!(
        out.contains("pixels over 1/255") && !out.contains("rays"),
        "{out}"
    );
    assert!(d.join("sheet.png").exists());
    // Negative control: the other image misses the threshold, exit status 3.
    let o = within(
        whitted()
            .args(["compare", "--max-abs", "0.01"])
            .arg(d.join("a.exr"))
            .arg(d.join("b.exr")),
        60,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    // Read as linear, the sRGB PNG is far from the EXR.
    let o = within(
        whitted()
            .args(["compare", "--linear", "--max-abs", "0.01"])
            .arg(d.join("a.exr"))
            .arg(d.join("a.png")),
        60,
    );
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    // Sizes must match.
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu", "--width", "16"])
            .arg(&scene)
            .arg("-o")
            .arg(d.join("small.exr")),
        60,
    );
    assert!(o.status.success());
    let o = within(
        whitted()
            .arg("compare")
            .arg(d.join("a.exr"))
            .arg(d.join("small.exr")),
        60,
    );
    fails_with(
        &o,
        &["is 32x24 and", "is 16x24: compare takes images of one size"],
    );
}

#[test]
fn a_long_render_in_a_log_prints_progress_lines_unless_quiet() {
    let d = dir("progress");
    let render = |quiet: bool| {
        let mut c = whitted();
        c.env("WHITTED_PROGRESS_SECONDS", "0.05")
            .args([
                "render",
                "--backend",
                "cpu",
                "--width",
                "256",
                "--height",
                "256",
            ])
            .args(["--samples", "16", "-o"])
            .arg(d.join("p.png"));
        if quiet {
            c.arg("--quiet");
        }
        within(&mut c, 120)
    };
    let o = render(false);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.lines().any(|l| l.starts_with("progress: ")
            && l.contains("% of the samples")
            && l.contains("s elapsed")),
        "{err}"
    );
    let o = render(true);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "", "--quiet");
}

#[test]
fn messages_point_the_right_way() {
    let d = dir("messages");
    // An unknown object type with keys of its own is named as such.
    let boxed = write(
        &d,
        "box.toml",
        "[camera]\n[materials.m]\n[[objects]]\ntype = \"box\"\nmin = [0, 0, 0]\nmax = [1, 1, 1]\nmaterial = \"m\"\n",
    );
    let o = within(
        whitted().args(["render", "--backend", "cpu"]).arg(&boxed),
        60,
    );
    fails_with(
        &o,
        &[
            "box.toml:4:8",
            "unknown object type `box` (expected sphere, plane",
        ],
    );
    // An output given as a scene.
    let o = within(whitted().args(["render", "cornell", "out.png"]), 60);
    fails_with(
        &o,
        &["`out.png` is an image file name, not a scene", "-o out.png"],
    );
    // A PNG given to stitch.
    let png = d.join("tile.png");
    let o = within(&mut common::binary::cpu_render(&png, 8), 60);
    assert!(o.status.success());
    let o = within(
        whitted().arg("stitch").arg(d.join("full.exr")).arg(&png),
        60,
    );
    fails_with(
        &o,
        &[
            "tile.png",
            "it is a PNG: tiles are the EXR files of `whitted render --region",
        ],
    );
    // Colours in 0-255: a warning, and the render goes on.
    let bright = write(
        &d,
        "bright.toml",
        &BALL.replace("0.8, 0.3, 0.2", "255, 0, 0"),
    );
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&bright)
            .arg("-o")
            .arg(d.join("b.png")),
        60,
    );
    assert!(o.status.success());
    assert!(
        stderr(&o).contains("colours are linear values from 0 to 1"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn a_misspelt_key_or_a_checker_of_the_wrong_form_says_what_was_meant() {
    let d = dir("misspelt");
    let sphere = "[camera]\n[materials.m]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n";
    let typo = write(
        &d,
        "typo.toml",
        &format!("{sphere}raduis = 1\nmaterial = \"m\"\n"),
    );
    let o = within(
        whitted().args(["render", "--backend", "cpu"]).arg(&typo),
        60,
    );
    fails_with(
        &o,
        &[
            "typo.toml:6:1",
            "`raduis` is not a key of a sphere object (its keys: type, material, center, radius); did you mean `radius`?",
        ],
    );
    // A light's misspelt key keeps serde's list of the light's keys.
    let light = write(
        &d,
        "light.toml",
        &format!(
            "{sphere}radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [1, 1, 1]\nintensty = 2\n"
        ),
    );
    let o = within(
        whitted().args(["render", "--backend", "cpu"]).arg(&light),
        60,
    );
    fails_with(
        &o,
        &["unknown field `intensty`, expected one of `position`, `color`, `intensity`"],
    );
    let checker = write(
        &d,
        "checker.toml",
        &format!("{sphere}radius = 1\nmaterial = \"m\"\n").replace(
            "[materials.m]\n",
            "[materials.m]\nchecker = [0.2, 0.2, 0.6]\n",
        ),
    );
    let o = within(
        whitted().args(["render", "--backend", "cpu"]).arg(&checker),
        60,
    );
    fails_with(
        &o,
        &[
            "checker.toml:3:11",
            "checker must be a table { color = [r, g, b], size = s }",
        ],
    );
}

#[test]
fn a_path_of_a_hundred_thousand_keys_loads_at_once() {
    // Every frame's camera is checked at load: with a linear search for its keys, 1e5 keys
    // and a million frames would take 1e11 steps. Measured with the bisection: 0.9 s.
    let d = dir("many-keys");
    let mut text = String::from(
        "[render]\nwidth = 16\nheight = 16\n[animation]\nframes = 1000000\n[camera]\n",
    );
    for k in (0..1_000_000).step_by(10) {
        text += &format!(
            "[[camera.keys]]\nframe = {k}\nposition = [{}, 0, 4]\n",
            (k % 7) as f64 / 7.0
        );
    }
    text += "[materials.m]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n\
             material = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n";
    let scene = write(&d, "keys.toml", &text);
    let o = within(
        whitted()
            .args(["render", "--backend", "cpu", "--frames", "12345", "-o"])
            .arg(d.join("k.png"))
            .arg(&scene),
        30,
    );
    assert!(o.status.success(), "{}", stderr(&o));
}
