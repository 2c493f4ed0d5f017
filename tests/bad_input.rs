//! Every row of the "Bad input" table of docs/command-line.md, run through the real binary: the exit status,
//! one line on stderr (naming the file, line and column where there is one), no panic, and an
//! output file that was there before left byte for byte as it was. After them, the rows of
//! "What a new user trips over" and of "Hostile and unlucky inputs" that are a refusal (or a
//! note) in one line: messages that point the right way, a misspelt key, a bad progress
//! interval, baking too large a scene, `compare` of one image, flags that are ignored. The
//! rows about files are tests/files.rs, those about the GPU's f32 tests/f32_limits.rs, odd
//! values and text tests/odd_values.rs.

use crate::common;

use common::binary::mtl_mesh_scene as mesh_scene;
use common::binary::{
    BALL, cpu_render, dir, fails_with, gpu_skipped, stderr, whitted, within, write,
};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

const PRECIOUS: &[u8] = b"an earlier render that must survive";

struct Case {
    dir: PathBuf,
    out: PathBuf,
}

impl Case {
    fn new(name: &str) -> Case {
        let dir = std::env::temp_dir().join(format!("whitted-bad-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("out.png");
        std::fs::write(&out, PRECIOUS).unwrap();
        Case { dir, out }
    }

    fn scene(&self, text: &str) -> PathBuf {
        let p = self.dir.join("scene.toml");
        std::fs::write(&p, text).unwrap();
        p
    }

    fn run(&self, args: &[&str], env: &[(&str, &str)]) -> Output {
        let mut c = Command::new(env!("CARGO_BIN_EXE_whitted"));
        c.args(args);
        for (k, v) in env {
            c.env(k, v);
        }
        c.output().expect("the binary runs")
    }

    /// `render FLAG=VALUE`: a usage error (exit status 2) naming the flag, in one line.
    fn refuses_flag(&self, flag: &str, value: &str) {
        let arg = format!("{flag}={value}");
        let o = self.run(&["render", &arg, "-o", self.out.to_str().unwrap()], &[]);
        let err = one_line_failure(&o, &self.out);
        assert!(err.contains(flag), "{err}");
        assert_eq!(o.status.code(), Some(2));
    }

    /// `[render] KEY = VALUE` refused at its value (line 3), with `words`.
    fn refuses_render_key(&self, key: &str, value: &str, words: &str) {
        let text = format!("[camera]\n[render]\n{key} = {value}\n");
        self.refuses(&text, Some((3, key.len() + 4)), &[words]);
    }

    /// Renders `text` to the precious output; expects failure with one line containing
    /// `at` (a "file:line:column:" prefix, or "" for none) and every one of `words`.
    fn refuses(&self, text: &str, at: Option<(usize, usize)>, words: &[&str]) {
        let (scene, err) = self.failure(text);
        if let Some((line, col)) = at {
            let prefix = format!("error: {}:{line}:{col}: ", scene.display());
            assert!(err.starts_with(&prefix), "expected {prefix:?} in {err:?}");
        }
        for w in words {
            assert!(err.contains(w), "{w:?} missing from {err:?}");
        }
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Non-zero exit, exactly one line on stderr, no panic, the old output unchanged.
fn one_line_failure(o: &Output, out: &Path) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "expected a failure; stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line on stderr: {err:?}"
    );
    assert_eq!(
        std::fs::read(out).unwrap(),
        PRECIOUS,
        "the earlier output was touched"
    );
    err
}

const MAT: &str = "[camera]\n[materials.m]\n";

fn sphere(extra: &str) -> String {
    format!("{MAT}[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nmaterial = \"m\"\n{extra}\n")
}

#[test]
fn malformed_toml() {
    Case::new("malformed").refuses("[camera\nfov = 3\n", Some((1, 8)), &[]);
}

#[test]
fn unknown_keys() {
    Case::new("unknown").refuses("[camera]\nzoom = 2\n", Some((2, 1)), &["zoom"]);
}

#[test]
fn wrong_types() {
    Case::new("types").refuses(
        "[camera]\nfov = \"wide\"\n",
        Some((2, 7)),
        &["invalid type"],
    );
}

#[test]
fn missing_camera() {
    Case::new("camera").refuses("[render]\nwidth = 8\n", Some((1, 1)), &["[camera]"]);
}

#[test]
fn a_material_that_does_not_exist() {
    let text = "[camera]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"gold\"\n";
    Case::new("material").refuses(text, Some((6, 12)), &["`gold` is not defined"]);
}

#[test]
fn duplicate_material_names() {
    Case::new("dup").refuses(
        "[camera]\n[materials.m]\n[materials.m]\n",
        Some((3, 12)),
        &["duplicate"],
    );
}

#[test]
fn radius_zero_or_negative() {
    let c = Case::new("radius");
    c.refuses(
        &sphere("radius = 0"),
        Some((7, 10)),
        &["radius must be > 0"],
    );
    c.refuses(
        &sphere("radius = -2"),
        Some((7, 10)),
        &["radius must be > 0"],
    );
}

#[test]
fn zero_plane_normal_and_zero_up() {
    let c = Case::new("zero");
    let plane = format!(
        "{MAT}[[objects]]\ntype = \"plane\"\npoint = [0, 0, 0]\nnormal = [0, 0, 0]\nmaterial = \"m\"\n"
    );
    c.refuses(&plane, Some((6, 10)), &["normal must not be zero"]);
    c.refuses("[camera]\nup = [0, 0, 0]\n", Some((2, 6)), &["up is zero"]);
}

#[test]
fn camera_position_equal_to_look_at() {
    Case::new("lookat").refuses(
        "[camera]\nposition = [1, 1, 1]\nlook_at = [1, 1, 1]\n",
        Some((3, 11)),
        &["look_at equals"],
    );
}

#[test]
fn up_parallel_to_the_view_direction() {
    Case::new("parallel").refuses("[camera]\nup = [0, 0, 5]\n", Some((2, 6)), &["parallel"]);
}

#[test]
fn fov_outside_0_to_180() {
    let c = Case::new("fov");
    for fov in ["0", "180", "-10", "400"] {
        c.refuses(
            &format!("[camera]\nfov = {fov}\n"),
            Some((2, 7)),
            &["fov must be in (0, 180)"],
        );
    }
}

#[test]
fn sizes_samples_and_depth_out_of_range_in_the_file() {
    let c = Case::new("ranges");
    for (key, value, words) in [
        ("width", "0", "width must be in 1..=16384"),
        ("width", "-3", "width must be a non-negative integer"),
        ("height", "1000000000", "height must be in 1..=16384"),
        ("samples", "0", "samples must be in 1..=4096"),
        ("samples", "100000", "samples must be in 1..=4096"),
        ("max_depth", "65", "max_depth must be in 0..=64"),
        (
            "max_depth",
            "-1",
            "max_depth must be a non-negative integer",
        ),
    ] {
        c.refuses_render_key(key, value, words);
    }
}

#[test]
fn sizes_samples_and_depth_out_of_range_as_flags() {
    let c = Case::new("flags");
    for (flag, value) in [
        ("--width", "0"),
        ("--height", "-5"),
        ("--width", "99999"),
        ("--samples", "0"),
        ("--samples", "5000"),
        ("--max-depth", "65"),
        ("--min-weight", "-0.5"),
        ("--min-weight", "1e-300"),
    ] {
        c.refuses_flag(flag, value);
    }
}

#[test]
fn a_render_that_needs_more_memory_than_there_is() {
    let c = Case::new("memory");
    let o = c.run(
        &[
            "render",
            "--width",
            "16384",
            "--height",
            "16384",
            "-o",
            c.out.to_str().unwrap(),
        ],
        &[("WHITTED_MAX_MEMORY", "512M")],
    );
    let err = one_line_failure(&o, &c.out);
    assert!(err.contains("needs about") && err.contains("GiB"), "{err}");
}

#[test]
fn ior_zero_or_negative() {
    let c = Case::new("ior");
    for ior in ["0", "-1.5"] {
        let text = format!("[camera]\n[materials.g]\ntype = \"refractive\"\nior = {ior}\n");
        c.refuses(&text, Some((4, 7)), &["ior must be > 0"]);
    }
}

#[test]
fn min_weight_negative() {
    let c = Case::new("min_weight");
    c.refuses(
        "[render]\nmin_weight = -0.01\n[camera]\n",
        Some((2, 14)),
        &["min_weight must be >= 0, got -0.01"],
    );
    c.refuses(
        "[render]\nmin_weight = nan\n[camera]\n",
        Some((2, 14)),
        &["min_weight must be a finite number"],
    );
    c.refuses(
        "[render]\nmin_weight = 1e-300\n[camera]\n",
        Some((2, 14)),
        &["min_weight must be 0 (off) or at least 1.1754944e-38, got 1e-300"],
    );
}

#[test]
fn nan_and_infinite_numbers() {
    let c = Case::new("nan");
    c.refuses(&sphere("radius = nan"), Some((7, 10)), &["finite"]);
    c.refuses(&sphere("radius = inf"), Some((7, 10)), &["finite"]);
    c.refuses(
        "[camera]\nlook_at = [0, -inf, 0]\n",
        Some((2, 11)),
        &["finite"],
    );
    c.refuses(
        "[camera]\n[[lights]]\nposition = [0, 1, 0]\ncolor = [nan, 1, 1]\n",
        Some((4, 9)),
        &["finite"],
    );
}

#[test]
fn a_missing_or_malformed_obj_file() {
    let c = Case::new("obj");
    let mesh = |file: &str| {
        format!("{MAT}[[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\nmaterial = \"m\"\n")
    };
    c.refuses(&mesh("nowhere.obj"), Some((5, 8)), &["nowhere.obj"]);
    std::fs::write(c.dir.join("broken.obj"), "v 0 0\nf 1 2 3\n").unwrap();
    c.refuses(
        &mesh("broken.obj"),
        Some((5, 8)),
        &["broken.obj", "malformed"],
    );
}

impl Case {
    /// Renders `text` to the precious output on the CPU; its scene file and the one line of
    /// its failure (which leaves the output as it was).
    fn failure(&self, text: &str) -> (PathBuf, String) {
        let scene = self.scene(text);
        let o = self.run(
            &[
                "render",
                scene.to_str().unwrap(),
                "--backend",
                "cpu",
                "-o",
                self.out.to_str().unwrap(),
            ],
            &[],
        );
        let err = one_line_failure(&o, &self.out);
        (scene, err)
    }

    /// Renders `text` to the precious output; expects failure with exactly the line `line`
    /// on stderr after `error: `, where `{scene}` stands for the scene file's path and
    /// `{dir}` for its folder.
    fn refuses_with(&self, text: &str, line: &str) {
        let (scene, err) = self.failure(text);
        let want = line
            .replace("{scene}", &scene.display().to_string())
            .replace("{dir}", &self.dir.display().to_string());
        assert_eq!(err.trim_end(), format!("error: {want}"));
    }
}

/// A mesh object of `file` with the extra keys `extra`, after `[materials.m]`.
fn mesh_with(file: &str, extra: &str) -> String {
    format!("{MAT}[[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\n{extra}\n")
}

const TRIANGLE: &str = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

#[test]
fn a_bad_rotate_scale_or_smooth_on_a_mesh() {
    let c = Case::new("transform");
    std::fs::write(c.dir.join("t.obj"), format!("{TRIANGLE}f 1 2 3\n")).unwrap();
    let m = "material = \"m\"";
    for (extra, line) in [
        (
            "rotate = [0, 90]",
            "{scene}:7:10: invalid length 2, expected exactly 3 elements",
        ),
        (
            "rotate = \"y\"",
            "{scene}:7:10: invalid type: string \"y\", expected a sequence",
        ),
        (
            "scale = [1, 0, 1]",
            "{scene}:7:9: scale must hold finite, non-zero numbers, got [1, 0, 1]",
        ),
        (
            "scale = 0",
            "{scene}:7:9: scale must be a finite, non-zero number, got 0",
        ),
        (
            "scale = \"big\"",
            "{scene}:7:9: invalid type: string \"big\", expected a number or an array of 3 numbers",
        ),
        (
            "smooth = \"yes\"",
            "{scene}:7:10: invalid type: string \"yes\", expected a boolean",
        ),
    ] {
        c.refuses_with(&mesh_with("t.obj", &format!("{m}\n{extra}")), line);
    }
    c.refuses_with(
        &sphere("radius = 1\nsmooth = true"),
        "{scene}:8:10: `smooth` is not a key of a sphere object (its keys: type, material, center, radius)",
    );
}

#[test]
fn instances_of_meshes_that_are_not_defined_or_badly_defined() {
    let c = Case::new("instances");
    std::fs::write(c.dir.join("t.obj"), format!("{TRIANGLE}f 1 2 3\n")).unwrap();
    let def = "[meshes.tri]\nfile = \"t.obj\"\nmaterial = \"m\"\n";
    let instance = |mesh: &str| format!("[[objects]]\ntype = \"instance\"\nmesh = \"{mesh}\"\n");
    c.refuses_with(
        &format!("{MAT}{def}{}", instance("bunny")),
        "{scene}:8:8: mesh `bunny` is not defined (defined in [meshes.NAME] tables: tri)",
    );
    c.refuses_with(
        &format!("{MAT}{}", instance("bunny")),
        "{scene}:5:8: mesh `bunny` is not defined (defined in [meshes.NAME] tables: none)",
    );
    c.refuses_with(
        &format!("{MAT}{def}type = \"mesh\"\n"),
        "{scene}:6:1: unknown field `type`, expected one of `file`, `material`, `smooth`, `scale`, `rotate`, `translate`",
    );
    c.refuses_with(
        &format!("{MAT}[meshes.tri]\nfile = \"none.obj\"\nmaterial = \"m\"\n"),
        "{scene}:4:8: mesh file {dir}/none.obj: No such file or directory (os error 2)",
    );
    c.refuses_with(
        &format!("{MAT}{def}{}scale = [1, 0, 1]\n", instance("tri")),
        "{scene}:9:9: scale must hold finite, non-zero numbers, got [1, 0, 1]",
    );
    c.refuses_with(
        &format!("{MAT}{def}{}translate = [-2e15, 0, 0]\n", instance("tri")),
        "{scene}:6:1: this instance places mesh `tri` 2e15 from the origin, past the limit of 1e15",
    );
}

#[test]
fn mtl_materials_that_are_missing_unknown_or_malformed() {
    let c = Case::new("mtl");
    let obj = |name: &str, mtl: &str, usemtl: &str| {
        std::fs::write(
            c.dir.join(name),
            format!("mtllib {mtl}\n{TRIANGLE}usemtl {usemtl}\nf 1 2 3\n"),
        )
        .unwrap();
    };
    std::fs::write(c.dir.join("ok.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    std::fs::write(c.dir.join("bad.mtl"), "newmtl red\nKd 1 0\n").unwrap();
    std::fs::write(c.dir.join("value.mtl"), "newmtl red\nNs -5\n").unwrap();
    std::fs::write(c.dir.join("plain.obj"), format!("{TRIANGLE}f 1 2 3\n")).unwrap();
    obj("nomtl.obj", "none.mtl", "red");
    obj("gold.obj", "ok.mtl", "gold");
    obj("bad.obj", "bad.mtl", "red");
    obj("value.obj", "value.mtl", "red");
    // docs/command-line.md, "Hostile and unlucky inputs": an mtllib that is a device is refused unread (as
    // outside the OBJ's folder; tests/files.rs has one inside it).
    obj("device.obj", "/dev/zero", "red");
    for (file, line) in [
        (
            "nomtl.obj",
            "{scene}:5:8: mesh file {dir}/nomtl.obj: MTL file {dir}/none.mtl: No such file or directory (os error 2)",
        ),
        (
            "gold.obj",
            "{scene}:5:8: mesh file {dir}/gold.obj: usemtl `gold` names a material that its MTL files lack ({dir}/ok.mtl)",
        ),
        (
            "plain.obj",
            "{scene}:5:8: mesh file {dir}/plain.obj: the mesh object has no `material`, and 1 of the OBJ's 1 faces name none (usemtl)",
        ),
        (
            "bad.obj",
            "{scene}:5:8: mesh file {dir}/bad.obj: MTL file {dir}/bad.mtl: line 2: `Kd` needs 1 or 3 numbers, got 2",
        ),
        (
            "value.obj",
            "{scene}:5:8: mesh file {dir}/value.obj: material `red` of {dir}/value.mtl, Ns: shininess must be >= 0, got -5",
        ),
        (
            "device.obj",
            "{scene}:5:8: mesh file {dir}/device.obj: mtllib `/dev/zero` is outside the OBJ's folder: MTL files are read only from the OBJ's folder and below (set WHITTED_MTL_ANYWHERE=1 to allow others)",
        ),
    ] {
        c.refuses_with(&mesh_with(file, ""), line);
    }
    // A zero vertex normal in a smooth mesh (the mesh names its material: no MTL involved).
    std::fs::write(
        c.dir.join("zero_vn.obj"),
        format!("{TRIANGLE}vn 0 0 0\nf 1//1 2//1 3//1\n"),
    )
    .unwrap();
    c.refuses_with(
        &mesh_with("zero_vn.obj", "material = \"m\""),
        "{scene}:5:8: mesh file {dir}/zero_vn.obj: a vertex normal (vn) is zero or not finite: [0, 0, 0]",
    );
    // The control: with a material in the scene, the same OBJ files render (MTL not read).
    let scene = c.scene(&format!(
        "{}[[lights]]\nposition = [0, 0, 3]\n",
        mesh_with("nomtl.obj", "material = \"m\"")
    ));
    let o = c.run(
        &[
            "render",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            c.out.to_str().unwrap(),
        ],
        &[],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Renders that succeed with a warning: exit 0, the warning on stderr, the image written.
fn warns(name: &str, text: &str, warning: &str) {
    let c = Case::new(name);
    let scene = c.scene(text);
    let o = c.run(
        &[
            "render",
            scene.to_str().unwrap(),
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "6",
            "-o",
            c.out.to_str().unwrap(),
        ],
        &[],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(err.contains("warning") && err.contains(warning), "{err}");
    let img = whitted::Image::open(&c.out).unwrap();
    assert_eq!((img.width, img.height), (8, 6));
}

#[test]
fn an_empty_scene_renders_the_background_with_a_warning() {
    warns(
        "empty",
        "[camera]\n[render]\nbackground = [0.2, 0.4, 0.6]\n",
        "no objects",
    );
}

#[test]
fn no_lights_renders_the_ambient_term_with_a_warning() {
    warns("dark", &sphere("radius = 1"), "no lights");
}

#[test]
fn an_output_folder_that_does_not_exist_or_is_not_writable() {
    let c = Case::new("folder");
    for path in [
        "/no/such/folder/x.png",
        "/proc/whitted-cannot-write-here.png",
    ] {
        let o = c.run(
            &[
                "render",
                "--backend",
                "cpu",
                "--width",
                "4",
                "--height",
                "4",
                "-o",
                path,
            ],
            &[],
        );
        let err = one_line_failure(&o, &c.out);
        assert!(err.contains(path), "{err}");
        assert!(!Path::new(path).exists());
    }
    // A file where the folder should be.
    let path = c.out.join("x.png");
    let o = c.run(
        &["render", "--backend", "cpu", "-o", path.to_str().unwrap()],
        &[],
    );
    one_line_failure(&o, &c.out);
}

#[test]
fn an_unknown_output_extension() {
    let c = Case::new("ext");
    let jpg = c.dir.join("x.jpg");
    let o = c.run(
        &["render", "--backend", "cpu", "-o", jpg.to_str().unwrap()],
        &[],
    );
    let err = one_line_failure(&o, &c.out);
    assert!(err.contains(".png or .exr"), "{err}");
    assert!(!jpg.exists());
}

#[test]
fn no_gpu_adapter() {
    let c = Case::new("adapter");
    let o = c.run(
        &["render", "-o", c.out.to_str().unwrap()],
        &[("WGPU_BACKEND", "metal")],
    );
    let err = one_line_failure(&o, &c.out);
    assert!(
        err.contains("no GPU adapter") && err.contains("mesa-vulkan-drivers"),
        "{err}"
    );
}

#[test]
fn a_device_lost_mid_render_is_reported_and_leaves_no_file() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("device_lost: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    let c = Case::new("lost");
    // Several dispatches, so that the device goes after the first.
    let o = c.run(
        &[
            "render",
            "--width",
            "400",
            "--height",
            "300",
            "--samples",
            "64",
            "-o",
            c.out.to_str().unwrap(),
        ],
        &[("WHITTED_FAULT", "device-lost")],
    );
    let err = one_line_failure(&o, &c.out);
    assert!(err.contains("GPU device was lost"), "{err}");
    let names: Vec<_> = std::fs::read_dir(&c.dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "no temporary or partial file: {names:?}");
}

#[test]
fn numbers_too_large_for_the_gpus_f32() {
    let c = Case::new("huge");
    c.refuses(
        &sphere("radius = 1e16"),
        Some((7, 10)),
        &["magnitude at most 1e15"],
    );
    c.refuses(
        "[camera]\n[[lights]]\nposition = [0, 1, 0]\nintensity = 1e39\n",
        Some((4, 13)),
        &["magnitude at most 1e6"],
    );
    c.refuses(
        "[camera]\n[materials.m]\ncolor = [1, 2e6, 1]\n",
        Some((3, 9)),
        &["magnitude at most 1e6"],
    );
}

#[test]
fn tints_that_overflow_f32_along_a_deep_path_give_no_nan() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("overflowing_tints: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    // Two facing mirrors of tint 1e6 at depth 64: weights reach 1e6^64 long before the end.
    // The GPU's f32 cannot hold them: refused in one line (it used to drop the rays, an image
    // other than the CPU's: round three's fuzzer). The CPU renders it, without NaN.
    let c = Case::new("tints");
    let text = "[render]\nmax_depth = 64\n[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, -1]\nfov = 10\n\
        [materials.m]\ntype = \"mirror\"\ntint = [1e6, 1e6, 0]\n\
        [[objects]]\ntype = \"plane\"\npoint = [0, 0, -1]\nnormal = [0, 0, 1]\nmaterial = \"m\"\n\
        [[objects]]\ntype = \"plane\"\npoint = [0, 0, 1]\nnormal = [0, 0, -1]\nmaterial = \"m\"\n";
    let scene = c.scene(text);
    let exr = c.dir.join("t.exr");
    let args = |backend: &'static str| {
        let s = scene.to_str().unwrap().to_string();
        let e = exr.to_str().unwrap().to_string();
        [
            "render",
            &s,
            "--backend",
            backend,
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            &e,
        ]
        .map(String::from)
    };
    let gpu = args("gpu");
    let o = c.run(&gpu.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("material `m` has a tint of 1e6, which over max_depth 64 bounces"),
        "{err}"
    );
    assert!(!exr.exists());
    let cpu = args("cpu");
    let o = c.run(&cpu.iter().map(String::as_str).collect::<Vec<_>>(), &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = whitted::Image::open(&exr).unwrap();
    assert!(
        img.pixels.iter().flatten().all(|v| !v.is_nan()),
        "NaN on the CPU"
    );
}

/// The rows of "Bad input" for several scenes, shards and regions: each refused before any
/// render, in one line, with the exact text.
#[test]
fn several_scenes_without_name_a_bad_shard_and_a_bad_region() {
    let c = Case::new("many");
    let out = c.out.to_str().unwrap();
    let dup = c.dir.join("cornell.toml");
    std::fs::write(&dup, "").unwrap();
    let named = c.dir.join("{name}.png");
    let named = named.to_str().unwrap();
    let cpu = ["--backend", "cpu"];
    let rows: [(Vec<&str>, i32, String); 7] = [
        (
            vec!["render", "cornell", "tir_dense", "-o", out],
            1,
            format!(
                "error: 2 scenes need `{{name}}` in the output path, e.g. -o out/{{name}}.png \
                 (got `{out}`): otherwise each would overwrite the one before"
            ),
        ),
        (
            vec!["render", "cornell", dup.to_str().unwrap(), "-o", named],
            1,
            format!(
                "error: scenes 1 (`cornell`) and 2 (`{}`) would both be written to {}: give \
                 them different file names",
                dup.display(),
                c.dir.join("cornell.png").display()
            ),
        ),
        (
            vec!["render", "--shard", "4/4", "-o", out],
            2,
            "error: invalid value '4/4' for '--shard <I/N>': `4/4`: I must be less than N (the \
             shards of 4 are 0 to 3) (see whitted render --help)"
                .into(),
        ),
        (
            vec!["render", "--shard", "0/0", "-o", out],
            2,
            "error: invalid value '0/0' for '--shard <I/N>': `0/0`: N must be at least 1 (see \
             whitted render --help)"
                .into(),
        ),
        (
            vec!["render", "--shard", "1:2", "-o", out],
            2,
            "error: invalid value '1:2' for '--shard <I/N>': expected I/N (whole numbers with 0 \
             <= I < N, e.g. 0/4), got `1:2` (see whitted render --help)"
                .into(),
        ),
        (
            vec!["render", "--region", "1,2,3", "-o", out],
            2,
            "error: invalid value '1,2,3' for '--region <X,Y,W,H>': expected X,Y,W,H (four whole \
             numbers from 0 to 4294967295, e.g. 0,0,32,32), got `1,2,3` (see whitted render \
             --help)"
                .into(),
        ),
        (
            [
                &[
                    "render",
                    "--region",
                    "40,0,32,32",
                    "--width",
                    "64",
                    "--height",
                    "64",
                    "-o",
                    out,
                ][..],
                &cpu[..],
            ]
            .concat(),
            1,
            "error: cornell: --region 40,0,32,32 is outside the 64x64 image: it reaches column \
             71 and row 31, the image's last are 63 and 63"
                .into(),
        ),
    ];
    for (args, code, line) in rows {
        let o = c.run(&args, &[]);
        let err = one_line_failure(&o, &c.out);
        assert_eq!(err.trim_end(), line, "{args:?}");
        assert_eq!(o.status.code(), Some(code), "{args:?}");
    }
    let o = c.run(&["render", "--region", "0,0,0,4", "-o", out], &[]);
    let err = one_line_failure(&o, &c.out);
    assert!(
        err.contains("`0,0,0,4` is empty: W and H must be at least 1"),
        "{err}"
    );
}

#[test]
fn accel_that_is_not_a_traversal() {
    let c = Case::new("accel");
    c.refuses(
        "[render]\naccel = \"gpu\"\n[camera]\n",
        Some((2, 9)),
        &["accel must be one of auto, software, hardware, got `gpu`"],
    );
}

#[test]
fn adaptive_threshold_and_depth_out_of_range() {
    let c = Case::new("adaptive");
    for (key, value, words) in [
        (
            "adaptive",
            "-0.01",
            "adaptive must be 0 (off) or a threshold in (0, 1]",
        ),
        ("adaptive", "nan", "got NaN"),
        ("adaptive", "1.5", "got 1.5"),
        (
            "adaptive_depth",
            "0",
            "adaptive_depth must be in 1..=4, got 0",
        ),
        (
            "adaptive_depth",
            "5",
            "adaptive_depth must be in 1..=4, got 5",
        ),
        (
            "adaptive_depth",
            "-1",
            "adaptive_depth must be a non-negative integer",
        ),
    ] {
        c.refuses_render_key(key, value, words);
    }
    for (flag, value) in [
        ("--adaptive", "-0.1"),
        ("--adaptive", "nan"),
        ("--adaptive", "2"),
        ("--adaptive", "1/0"),
        ("--adaptive-depth", "0"),
        ("--adaptive-depth", "5"),
    ] {
        c.refuses_flag(flag, value);
    }
    // A region whose corners lie outside the image (its last column at 67 of 64).
    let adaptive_region = |region: &str, extra: &[&str]| {
        let size = ["--backend", "cpu", "--width", "64", "--height", "64"];
        let mut args = vec!["render", "--adaptive", "1/64", "--region", region];
        args.extend(size.iter().chain(extra));
        args.extend(["-o", c.out.to_str().unwrap()]);
        c.run(&args, &[])
    };
    let o = adaptive_region("60,0,8,8", &[]);
    let err = one_line_failure(&o, &c.out);
    assert!(
        err.contains("--region 60,0,8,8 is outside the 64x64 image"),
        "{err}"
    );
    assert_eq!(o.status.code(), Some(1));
    // The last pixels' corners lie on the image's edge: that region renders.
    let o = adaptive_region("56,56,8,8", &["--samples", "4"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("samples = 4 is unused: adaptive sampling"),
        "{err}"
    );
}

// The rows of "What a new user trips over" and "Hostile and unlucky inputs" that are a
// refusal or a note in one line.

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
fn small_ones_of_the_second_round() {
    // Issue 26 (8), each failing on the code before.
    let d = dir("small-ones");
    // A scene named `...toml`: {name} would be `..`, out/{name}/img.png out/../img.png.
    let dots = d.join("...toml");
    std::fs::write(&dots, "[camera]\n").unwrap();
    std::fs::create_dir_all(d.join("out")).unwrap();
    let o = within(cpu_render(&d.join("out/{name}/img.png"), 8).arg(&dots), 60);
    fails_with(&o, &["cannot stand for {name}", "`..`"]);
    assert!(!d.join("img.png").exists());
    // The summary line escapes an output path's control characters, as the errors do.
    let out = d.join("o\u{1b}[31m.png");
    let o = within(&mut cpu_render(&out, 8), 60);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        !stdout.contains('\u{1b}') && stdout.contains("\\u{1b}"),
        "{stdout:?}"
    );
    // A width past u32 says the range, not "non-negative".
    let wide = d.join("wide.toml");
    std::fs::write(&wide, "[render]\nwidth = 4294967296\n[camera]\n").unwrap();
    let o = within(cpu_render(&d.join("w.png"), 8).arg(&wide), 60);
    fails_with(
        &o,
        &["wide.toml:2:9: width must be in 1..=16384, got 4294967296"],
    );
    // A small memory limit is written in MiB, not as "0.0 GiB".
    let o = within(
        whitted()
            .args(["render", "cornell", "--backend", "cpu", "-o"])
            .arg(d.join("m.png"))
            .env("WHITTED_MAX_MEMORY", "10M"),
        60,
    );
    fails_with(&o, &["more than the 10.0 MiB available"]);
    // `stitch OUT` alone names the missing argument.
    let o = within(whitted().args(["stitch", "OUT.exr"]), 60);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("<TILE.exr>"), "{}", stderr(&o));
    // A Latin-1 byte in an OBJ comment: the line is named.
    let latin = b"v -1 -1 0\n# caf\xe9\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n";
    let scene = mesh_scene(&d, latin);
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(
        &scene,
        text.replace("type = \"mesh\"", "type = \"mesh\"\nmaterial = \"m\"")
            .replace("[[objects]]", "[materials.m]\n[[objects]]"),
    )
    .unwrap();
    let o = within(cpu_render(&d.join("l.png"), 8).arg(&scene), 60);
    fails_with(&o, &["t.obj", "line 2 is not UTF-8 text"]);
    // Faces before the positions they name (tobj allows it) render with smooth = true as
    // they do flat, and as the same mesh written in order.
    let smooth_text = std::fs::read_to_string(&scene)
        .unwrap()
        .replace("material = \"m\"", "material = \"m\"\nsmooth = true");
    std::fs::write(&scene, &smooth_text).unwrap();
    let mut images = Vec::new();
    for (name, obj) in [
        ("forward", "f 1 2 3\nv -1 -1 0\nv 1 -1 0\nv 0 1 0\n"),
        ("in_order", "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nf 1 2 3\n"),
    ] {
        std::fs::write(d.join("t.obj"), obj).unwrap();
        let out = d.join(format!("{name}.png"));
        let o = within(cpu_render(&out, 16).arg(&scene), 60);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        images.push(std::fs::read(&out).unwrap());
    }
    assert_eq!(images[0], images[1]);
    // A dangling link as the scene is a file that is missing, not an unknown built-in.
    let link = d.join("dangling");
    std::os::unix::fs::symlink(d.join("nowhere.toml"), &link).unwrap();
    let o = within(cpu_render(&d.join("x.png"), 8).arg(&link), 60);
    fails_with(&o, &["dangling", "No such file"]);
    assert!(!stderr(&o).contains("built-in"), "{}", stderr(&o));
}

#[test]
fn baking_a_large_scene_is_refused_at_once() {
    // Issue 26 (6): `--shader baked` on a 968-triangle mesh was still compiling after 90 s at
    // 2.15 GB. Past MAX_BAKED primitives and lights it is refused before any compile.
    if gpu_skipped("baking_a_large_scene_is_refused_at_once") {
        return;
    }
    let d = dir("bake-limit");
    let mut s = String::from(
        "[render]\nwidth = 16\nheight = 16\n[camera]\nposition = [0, 0, 4]\n[materials.m]\n",
    );
    for i in 0..968 {
        let x = (i % 44) as f64 * 0.05 - 1.1;
        let y = (i / 44) as f64 * 0.1 - 1.1;
        s.push_str(&format!(
            "[[objects]]\ntype = \"triangle\"\nvertices = [[{x}, {y}, 0], [{}, {y}, 0], [{x}, {}, 0]]\nmaterial = \"m\"\n",
            x + 0.04,
            y + 0.08
        ));
    }
    s.push_str("[[lights]]\nposition = [0, 0, 4]\n");
    let scene = d.join("mesh.toml");
    std::fs::write(&scene, s).unwrap();
    let start = Instant::now();
    let o = within(
        whitted()
            .args(["render", "--shader", "baked", "-o"])
            .arg(d.join("o.png"))
            .arg(&scene),
        60,
    );
    fails_with(
        &o,
        &[
            "--shader baked",
            "969 primitives and lights",
            "past the 256",
        ],
    );
    assert!(
        start.elapsed() < Duration::from_secs(30),
        "{:?}",
        start.elapsed()
    );
    assert!(!d.join("o.png").exists());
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

/// Odd values and odd text (rows of the same kind, kept in a module of their own for their
/// table of cases), run through the real binary on the CPU backend (docs/command-line.md, "Hostile
/// inputs"): scene text that is not UTF-8, vectors of the wrong length, escapes in names, a typo
/// among thousands of names, thresholds and flags out of range, and environment variables that
/// cannot be read. Each must give one clear line.
mod odd_values {
    use crate::common;

    use common::binary::{dir, fails_with, stderr, whitted};
    use std::path::Path;

    #[test]
    fn text_that_is_not_utf8_is_refused_with_its_position() {
        let d = dir("utf8");
        let latin1 = d.join("latin1.toml");
        std::fs::write(&latin1, b"[camera]\n# caf\xe9\n").unwrap();
        let o = whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&latin1)
            .output()
            .unwrap();
        fails_with(&o, &["latin1.toml:2:6:", "not UTF-8"]);
        let utf16 = d.join("utf16.toml");
        std::fs::write(&utf16, b"\xff\xfe[\x00c\x00").unwrap();
        let o = whitted()
            .args(["render", "--backend", "cpu"])
            .arg(&utf16)
            .output()
            .unwrap();
        fails_with(&o, &["utf16.toml:1:1:", "UTF-16"]);
    }

    /// One odd value: the command's arguments, its environment, its exit status and the words its
    /// one line must hold.
    type Case<'a> = (Vec<&'a str>, Vec<(&'a str, &'a str)>, i32, Vec<&'a str>);

    /// The odd scene files, written into `d`: an extra element, an RGBA colour, a four-vertex
    /// triangle, escapes in names, a typo among 20,000 names.
    fn odd_scenes(d: &Path) -> [String; 5] {
        let scene = |name: &str, text: &str| {
            let p = d.join(name);
            std::fs::write(&p, text).unwrap();
            p.to_str().unwrap().to_string()
        };
        let head = "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n";
        let sphere = "[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\n";
        let extra = scene(
            "extra.toml",
            "[camera]\nposition = [0, 0, 5, \"x\", true]\nlook_at = [0, 0, 0]\n",
        );
        let rgba = scene(
            "rgba.toml",
            &format!("{head}[materials.w]\ntype = \"diffuse\"\ncolor = [1, 1, 1, 1]\n"),
        );
        let quad_tri = scene(
            "tri.toml",
            &format!(
                "{head}[materials.w]\ntype = \"diffuse\"\n[[objects]]\ntype = \"triangle\"\n\
                 vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]\nmaterial = \"w\"\n"
            ),
        );
        let escapes = scene(
            "escapes.toml",
            &format!(
                "{head}[materials.\"\\u001b[31mred\\u202e\"]\ntype = \"diffuse\"\n{sphere}\
                 material = \"x\\u001b[2J\"\n"
            ),
        );
        let mut many = head.to_string();
        for i in 0..20_000 {
            many.push_str(&format!("[materials.m{i}]\ntype = \"diffuse\"\n"));
        }
        many.push_str(&format!("{sphere}material = \"typo\"\n"));
        let many = scene("many.toml", &many);
        [extra, rgba, quad_tri, escapes, many]
    }

    /// The cases of [`odd_scenes`], flags out of range and environment variables that cannot be
    /// read.
    fn odd_cases(scenes: &[String; 5]) -> Vec<Case<'_>> {
        let [extra, rgba, quad_tri, escapes, many] = scenes;
        vec![
            (
                vec!["render", &extra],
                vec![],
                1,
                vec!["extra.toml:2:", "expected f64"],
            ),
            (
                vec!["render", &rgba],
                vec![],
                1,
                vec!["rgba.toml:6:", "exactly 3 elements"],
            ),
            (
                vec!["render", &quad_tri],
                vec![],
                1,
                vec!["tri.toml:", "length 4"],
            ),
            (
                vec!["render", &escapes],
                vec![],
                1,
                vec!["\\u{1b}[2J", "\\u{202e}"],
            ),
            (
                vec!["render", &many],
                vec![],
                1,
                vec!["typo", "and 19980 more"],
            ),
            (
                vec!["compare", "--max-abs", "nan"],
                vec![],
                2,
                vec!["--max-abs", "finite"],
            ),
            (
                vec!["compare", "--min-psnr", "inf"],
                vec![],
                2,
                vec!["--min-psnr", "finite"],
            ),
            (
                vec!["render", "--ray-offset", "1e39"],
                vec![],
                2,
                vec!["--ray-offset", "1e39"],
            ),
            (
                vec!["render"],
                vec![("WHITTED_MAX_MEMORY", "\u{7f}x")],
                1,
                vec!["WHITTED_MAX_MEMORY"],
            ),
            (
                vec!["render"],
                vec![("WHITTED_MAX_RAYS", "lots")],
                1,
                vec!["WHITTED_MAX_RAYS=lots", "0 for no limit"],
            ),
            (
                vec!["render"],
                vec![("WHITTED_MAX_RAYS", "-1")],
                1,
                vec!["WHITTED_MAX_RAYS=-1"],
            ),
        ]
    }

    /// Runs each case (a render on the CPU with `cpu`'s arguments) and checks its one clear line.
    fn assert_one_clear_line_each(cases: Vec<Case>, cpu: [&str; 8]) {
        for (args, env, code, words) in cases {
            let mut c = whitted();
            c.args(&args);
            if args[0] == "render" {
                c.args(cpu);
            }
            for (k, v) in env {
                c.env(k, v);
            }
            let o = c.output().unwrap();
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(code), "{args:?}: {err}");
            assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
            assert!(err.len() < 2_200, "{args:?}: a line of {} bytes", err.len());
            assert!(
                !err.contains('\u{1b}') && !err.contains('\u{202e}'),
                "{err:?}"
            );
            for w in words {
                assert!(err.contains(w), "{args:?}: {w:?} in {err:?}");
            }
        }
    }

    #[test]
    fn odd_values_are_refused_in_one_clear_line() {
        let d = dir("values");
        let scenes = odd_scenes(&d);
        let out = d.join("out.png");
        let out = out.to_str().unwrap();
        let cpu = [
            "--backend",
            "cpu",
            "--width",
            "8",
            "--height",
            "8",
            "-o",
            out,
        ];
        assert_one_clear_line_each(odd_cases(&scenes), cpu);
        // Not UTF-8 at all.
        use std::os::unix::ffi::OsStrExt;
        let o = whitted()
            .args(["render"])
            .args(cpu)
            .env("WHITTED_MAX_MEMORY", std::ffi::OsStr::from_bytes(b"\xff"))
            .output()
            .unwrap();
        fails_with(&o, &["WHITTED_MAX_MEMORY", "not UTF-8"]);
        // A misspelt fault is an error, not a render with no fault injected; the GPU path reads
        // it, so the check needs no adapter to fail first: with none it fails on the adapter.
        let o = whitted()
            .args(["render", "--width", "8", "--height", "8", "-o", out])
            .env("WHITTED_FAULT", "garbage")
            .output()
            .unwrap();
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(1), "{err}");
        assert!(
            err.contains("WHITTED_FAULT=garbage") || err.contains("no GPU adapter"),
            "{err}"
        );
        let o = whitted()
            .args(["render", "--width", "8", "--height", "8", "-o", out])
            .env("WGPU_BACKEND", "dx12")
            .output()
            .unwrap();
        fails_with(&o, &["WGPU_BACKEND=dx12"]);
    }
}
