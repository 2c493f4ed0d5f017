//! Helpers for the tests that run the real binary (tests/files.rs, tests/bad_input.rs,
//! tests/memory.rs, tests/f32_limits.rs and others): a scratch folder, the
//! command, a bounded wait, the one-line failure contract, small scenes several files render,
//! and `compare` within the bounds of an agreeing image.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn whitted() -> Command {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
}

/// A CPU render of `size` x `size` pixels into `out` (of the built-in box unless a scene is
/// added).
pub fn cpu_render(out: &Path, size: u32) -> Command {
    let mut c = whitted();
    c.args(["render", "--backend", "cpu", "-o"]).arg(out).args([
        "--width",
        &size.to_string(),
        "--height",
        &size.to_string(),
    ]);
    c
}

/// Runs `c` to its end within `seconds`, or kills it and fails the test: a render that
/// blocks (on a planted FIFO) or runs long (an output refused only at the end) is a failure
/// here, not a test that hangs.
pub fn within(c: &mut Command, seconds: u64) -> Output {
    let child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_within(child, seconds).unwrap_or_else(|| panic!("still running after {seconds} s: {c:?}"))
}

/// Waits for `child` to end within `seconds` and gives its output, or kills it (None).
pub fn wait_within(mut child: std::process::Child, seconds: u64) -> Option<Output> {
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(seconds) {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    Some(child.wait_with_output().unwrap())
}

pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The failure contract: status 1, one line on stderr holding every one of `words`, no panic.
pub fn fails_with(o: &Output, words: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "status of {err:?}");
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "{w:?} in {err:?}");
    }
}

pub fn temporaries(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
}

/// A scene of one mesh `obj` (written into `d` as t.obj) whose materials come from its MTL
/// files (tests/files.rs, tests/memory.rs).
pub fn mtl_mesh_scene(d: &Path, obj: &[u8]) -> PathBuf {
    std::fs::write(d.join("t.obj"), obj).unwrap();
    let scene = d.join("s.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 3]\n[[objects]]\ntype = \"mesh\"\nfile = \"t.obj\"\n\
         [[lights]]\nposition = [0, 0, 3]\n",
    )
    .unwrap();
    scene
}

/// Whether WHITTED_SKIP_GPU=1 asks to skip the GPU part of `test` (then it says so).
pub fn gpu_skipped(test: &str) -> bool {
    let skip = std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1");
    if skip {
        eprintln!("{test}: GPU part skipped (WHITTED_SKIP_GPU=1)");
    }
    skip
}

/// Writes `text` to `d`/`name` and gives its path.
pub fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// A small lit ball, 32x24.
pub const BALL: &str = "[render]\nwidth = 32\nheight = 24\n[camera]\nposition = [0, 0.5, 4]\n\
    [materials.m]\ncolor = [0.8, 0.3, 0.2]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
    radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n";

/// The camera path of tests/camera_paths.rs's ORBIT, 3 frames at `px` pixels square.
pub fn orbit(px: u32) -> String {
    format!(
        "[render]\nwidth = {px}\nheight = {px}\n[animation]\nframes = 3\n[camera]\n\
         position = [0, 0.5, 4]\n[[camera.keys]]\nframe = 0\nposition = [-2, 0.5, 3.5]\n\
         [[camera.keys]]\nframe = 2\nposition = [2, 0.5, 3.5]\n[materials.m]\n\
         color = [0.8, 0.3, 0.2]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
         radius = 1\nmaterial = \"m\"\n[[lights]]\nposition = [2, 3, 3]\n"
    )
}

/// [`orbit`]'s scene without its camera path.
pub fn still(px: u32) -> String {
    let text = orbit(px).replace("[animation]\nframes = 3\n", "");
    let keys = text.find("[[camera.keys]]").unwrap();
    let end = text.find("[materials.m]").unwrap();
    format!("{}{}", &text[..keys], &text[end..])
}

/// The bounds issue 38 holds an agreeing image to: no pixel over 0.1, at most 0.5% over 1/255.
pub const AGREES: [&str; 4] = ["--max-over-0-1", "0", "--max-over-1-255", "0.005"];

/// `compare` of `scene` within [`AGREES`] on the software traversal, and on the hardware one
/// where the adapter has ray queries (Mesa 25's lavapipe; 22.3 has none, and says so).
pub fn agrees(scene: &Path) {
    let hardware = super::gpu().is_some_and(|g| g.has_ray_queries());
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
