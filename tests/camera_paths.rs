//! Camera paths (docs/scene-format.md, "Camera paths"), through the real binary and the
//! library: each frame of a path renders bit for bit like its own scene file, on both
//! backends; every frame reuses one pipeline; `--frames` ranges, `{frame}` outputs (every
//! frame's folder checked before any frame renders) and `compare --frame`; the path's limits
//! and errors; and a path of 100,000 keys loads at once. Each image check has its negative
//! control.

use crate::common;

use common::binary::{
    cpu_render, dir, fails_with, gpu_skipped, orbit, stderr, whitted, within, write,
};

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
