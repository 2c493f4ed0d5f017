//! Input and output files, through the real binary on the CPU backend (docs/command-line.md,
//! "Hostile and unlucky inputs"; src/fsio.rs holds the file handling): a link at the output
//! and files planted at the old temporary names never followed, a stale temporary removed,
//! permissions kept, FIFOs, devices and folders as inputs, size caps, outputs refused before
//! the render, closed pipes and full devices, a file named like a built-in scene; and the
//! files an OBJ names: mtllib paths confined to the OBJ's folder, a file that is not MTL never
//! quoted, byte-order marks. Each must give one clear line (or none where a tool gives none),
//! in bounded time, with no file touched that should not be.

use crate::common;

use common::binary::{cpu_render, dir, fails_with, stderr, temporaries, whitted, within};
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::{Output, Stdio};

/// A small CPU render of the built-in box into `out`, with `extra` arguments.
fn render(out: &Path, extra: &[&str]) -> Output {
    within(cpu_render(out, 16).args(extra), 60)
}

#[test]
fn a_link_at_the_output_is_replaced_never_followed() {
    let d = dir("link");
    let target = d.join("precious.txt");
    std::fs::write(&target, "keep me").unwrap();
    std::fs::set_permissions(&target, std::fs::Permissions::from_mode(0o600)).unwrap();
    let out = d.join("out.png");
    std::os::unix::fs::symlink(&target, &out).unwrap();
    let o = render(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    assert!(
        !std::fs::symlink_metadata(&out)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    // The new file takes nothing from the link's target: not its mode (0600 here).
    let mode = std::fs::metadata(&out).unwrap().permissions().mode() & 0o777;
    assert_ne!(mode, 0o600, "mode {mode:o}");
    assert!(temporaries(&d).is_empty());
}

#[test]
fn planted_files_at_the_old_temporary_names_are_never_opened() {
    // The temporary name used to be predictable (.out.png.PID.tmp): links and FIFOs planted
    // there for the next few hundred process ids must be left alone, and the render must not
    // hang on a FIFO.
    let d = dir("planted");
    let target = d.join("precious.txt");
    std::fs::write(&target, "keep me").unwrap();
    let me = std::process::id();
    for pid in me..me + 200 {
        let name = d.join(format!(".out.png.{pid}.tmp"));
        if pid % 2 == 0 {
            std::os::unix::fs::symlink(&target, &name).unwrap();
        } else {
            mkfifo(&name);
        }
    }
    let o = render(&d.join("out.png"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep me");
    // The planted names are still there, untouched (not owned as regular files of ours).
    assert_eq!(temporaries(&d).len(), 200);
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::mkfifo(c.as_ptr(), 0o600) };
    assert_eq!(rc, 0, "mkfifo {path:?}");
}

#[test]
fn a_stale_temporary_of_a_killed_run_is_removed_and_a_live_ones_kept() {
    let d = dir("stale");
    // No process has this id (above Linux's pid_max limit of 2^22).
    let dead = d.join(".out.png.4194999.x1y2z3.tmp");
    std::fs::write(&dead, vec![0u8; 4096]).unwrap();
    // This test's own process is alive.
    let live = d.join(format!(".out.png.{}.abcdef.tmp", std::process::id()));
    std::fs::write(&live, b"in use").unwrap();
    // The temporary file of another output (`out.png.5`), whose name starts the same way.
    let other = d.join(".out.png.5.4194999.abcdef.tmp");
    std::fs::write(&other, b"another output's").unwrap();
    let o = render(&d.join("out.png"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dead.exists(), "the killed run's temporary file is removed");
    assert!(live.exists(), "a running process's temporary file is kept");
    assert!(other.exists(), "another output's temporary file is kept");
}

#[test]
fn a_replaced_output_keeps_its_permissions() {
    let d = dir("mode");
    let out = d.join("out.png");
    std::fs::write(&out, b"old").unwrap();
    std::fs::set_permissions(&out, std::fs::Permissions::from_mode(0o640)).unwrap();
    let o = render(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let meta = std::fs::metadata(&out).unwrap();
    assert_eq!(meta.permissions().mode() & 0o777, 0o640);
    assert_ne!(std::fs::read(&out).unwrap(), b"old");
    // A new file gets the usual mode (0666 less the umask), not a temporary file's 0600.
    let fresh = d.join("fresh.png");
    let o = render(&fresh, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mode = std::fs::metadata(&fresh).unwrap().permissions().mode() & 0o777;
    assert_ne!(mode, 0o600, "mode {mode:o}");
}

#[test]
fn inputs_that_are_not_regular_files_are_refused_at_once() {
    let d = dir("inputs");
    let fifo = d.join("scene.toml");
    mkfifo(&fifo);
    let out = d.join("out.png");
    for (scene, words) in [
        (
            "/dev/zero",
            &["/dev/zero", "a device, not a regular file"][..],
        ),
        ("/dev/urandom", &["a device"][..]),
        (fifo.to_str().unwrap(), &["a FIFO, not a regular file"][..]),
        ("/tmp", &["/tmp", "a folder"][..]),
    ] {
        let o = within(
            whitted()
                .args(["render", scene, "--backend", "cpu", "-o"])
                .arg(&out),
            10,
        );
        fails_with(&o, words);
        assert!(!out.exists());
    }
    // A mesh file that is a device, and an OBJ whose mtllib names a FIFO (materials from MTL
    // files are not read, so the FIFO is never opened).
    std::fs::write(
        d.join("t.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nmtllib scene.toml\nf 1 2 3\n",
    )
    .unwrap();
    let scene = |file: &str| {
        let p = d.join("mesh.toml");
        std::fs::write(
            &p,
            format!(
                "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
                 [[objects]]\ntype = \"mesh\"\nfile = \"{file}\"\nmaterial = \"w\"\n\
                 [[lights]]\nposition = [0, 0, 3]\n"
            ),
        )
        .unwrap();
        p
    };
    let o = within(cpu_render(&out, 8).arg(scene("/dev/zero")), 10);
    fails_with(&o, &["mesh.toml:", "mesh file /dev/zero", "a device"]);
    let o = within(cpu_render(&out, 8).arg(scene("t.obj")), 10);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn inputs_past_their_size_caps_are_refused_unread() {
    // Sparse files: one byte past each cap (src/fsio.rs), and the cap itself, which is read.
    let d = dir("caps");
    let big = |name: &str, len: u64| {
        let p = d.join(name);
        std::fs::File::create(&p).unwrap().set_len(len).unwrap();
        p
    };
    let out = d.join("out.png");
    let scene = big("big.toml", whitted::fsio::MAX_SCENE_BYTES + 1);
    let o = within(cpu_render(&out, 8).arg(&scene), 20);
    fails_with(&o, &["big.toml", "larger than the limit of 256 MiB"]);
    // At the cap the file is read (and is no TOML: 256 MiB of zero bytes).
    let at_cap = big("cap.toml", whitted::fsio::MAX_SCENE_BYTES);
    let o = within(cpu_render(&out, 8).arg(&at_cap), 60);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("larger than the limit"), "{err}");
    big("big.obj", whitted::fsio::MAX_MESH_BYTES + 1);
    let mesh = d.join("mesh.toml");
    std::fs::write(
        &mesh,
        "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"big.obj\"\nmaterial = \"w\"\n",
    )
    .unwrap();
    let o = within(cpu_render(&out, 8).arg(&mesh), 20);
    fails_with(
        &o,
        &["mesh file", "big.obj", "larger than the limit of 1024 MiB"],
    );
    assert!(!out.exists());
}

#[test]
fn outputs_that_cannot_be_written_are_refused_before_the_render() {
    let d = dir("early");
    let folder = d.join("out.png");
    std::fs::create_dir(&folder).unwrap();
    let long = d.join(format!("{}.png", "x".repeat(250)));
    for (out, words) in [
        (folder.clone(), &["out.png", "a folder"][..]),
        (d.join("no/such/out.png"), &["does not exist"][..]),
        (long, &["cannot create a file"][..]),
    ] {
        // A render that would take minutes: refused at once.
        let o = within(cpu_render(&out, 8192).args(["--samples", "64"]), 10);
        fails_with(&o, words);
    }
    assert!(temporaries(&d).is_empty());
    // bench checks its table before it runs (a whole bench takes half a minute).
    let o = within(
        whitted()
            .args(["bench", "--csv"])
            .arg(d.join("no/such/x.csv")),
        10,
    );
    fails_with(&o, &["x.csv", "does not exist"]);
}

#[test]
fn a_closed_pipe_is_quiet_and_a_full_device_one_line() {
    let d = dir("pipe");
    let out = d.join("out.png");
    // stdout a pipe whose reader has gone.
    let mut child = cpu_render(&out, 16)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    assert!(out.exists(), "the image is written before the summary line");
    // stdout on a full device.
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = cpu_render(&out, 16).stdout(full).output().unwrap();
    fails_with(&o, &["writing to standard output", "No space left"]);
    // stderr on a full device: a scene warning (no lights) does not abort the render.
    let scene = d.join("dark.toml");
    std::fs::write(
        &scene,
        "[camera]\nposition = [0, 0, 3]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"w\"\n",
    )
    .unwrap();
    let o = render(&out, &[scene.to_str().unwrap()]);
    assert!(
        stderr(&o).contains("warning:"),
        "the scene warns: {}",
        stderr(&o)
    );
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let o = cpu_render(&out, 16)
        .arg(&scene)
        .stderr(full)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn a_file_named_like_a_built_in_scene_does_not_take_its_place() {
    // A stray file `cornell` in the working directory used to be read instead of the built-in
    // box (and fail to parse); a built-in name now always means the built-in, said in a
    // warning, and ./cornell reads the file.
    let d = dir("shadow");
    std::fs::write(d.join("cornell"), "not a scene\n").unwrap();
    std::fs::create_dir(d.join("tir_dense")).unwrap();
    for name in ["cornell", "tir_dense"] {
        let o = within(
            cpu_render(&d.join("out.png"), 8).arg(name).current_dir(&d),
            60,
        );
        let err = stderr(&o);
        assert!(o.status.success(), "{name}: {err}");
        assert!(
            err.contains("is the built-in scene") && err.contains("./"),
            "{err}"
        );
    }
    let o = within(
        cpu_render(&d.join("out.png"), 8)
            .arg("./cornell")
            .current_dir(&d),
        60,
    );
    fails_with(&o, &["./cornell:1:"]);
}

use common::binary::mtl_mesh_scene as mesh_scene;

const TRIANGLE: &str = "v -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl red\nf 1 2 3\n";

#[test]
fn an_mtllib_that_is_not_mtl_is_never_quoted() {
    // Issue 26 (1): the parser quoted the offending value of any line starting with an MTL
    // keyword, so an OBJ could make the renderer print lines of any readable file.
    let d = dir("mtl-echo");
    for (secret, keyword) in [
        ("Kd hunter2-SECRET-TOKEN\n", "Kd"),
        ("d /run/postgresql 2775 postgres postgres -\n", "d"),
        ("illum root:x:0:0:root:/root:/bin/bash\n", "illum"),
        ("newmtl red\nNs 12 34 secret-digits\n", "Ns"),
    ] {
        std::fs::write(d.join("secret.txt"), secret).unwrap();
        let obj = format!("mtllib secret.txt\n{TRIANGLE}");
        let scene = mesh_scene(&d, obj.as_bytes());
        let o = within(cpu_render(&d.join("out.png"), 16).arg(&scene), 60);
        fails_with(&o, &["secret.txt", "line", keyword]);
        let err = stderr(&o);
        for word in ["hunter2", "postgres", "root:x", "secret-digits", "12 34"] {
            assert!(!err.contains(word), "{word} echoed: {err}");
        }
    }
}

#[test]
fn an_mtllib_outside_the_objs_folder_is_refused_unless_allowed() {
    // Issue 26 (1): an mtllib may name any readable file; it is now confined to the OBJ's
    // folder and below (links resolved), WHITTED_MTL_ANYWHERE=1 lifting the rule.
    let d = dir("mtl-outside");
    let inner = d.join("mesh");
    std::fs::create_dir_all(&inner).unwrap();
    std::fs::write(d.join("red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    std::os::unix::fs::symlink(d.join("red.mtl"), inner.join("link.mtl")).unwrap();
    for mtllib in ["../red.mtl", "/etc/passwd", "link.mtl"] {
        let obj = format!("mtllib {mtllib}\n{TRIANGLE}");
        let scene = mesh_scene(&inner, obj.as_bytes());
        let o = within(cpu_render(&inner.join("out.png"), 16).arg(&scene), 60);
        fails_with(&o, &["outside the OBJ's folder", "WHITTED_MTL_ANYWHERE"]);
        assert!(!inner.join("out.png").exists());
    }
    let obj = format!("mtllib ../red.mtl\n{TRIANGLE}");
    let scene = mesh_scene(&inner, obj.as_bytes());
    let o = within(
        cpu_render(&inner.join("out.png"), 16)
            .arg(&scene)
            .env("WHITTED_MTL_ANYWHERE", "1"),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // In the folder, and in a folder below it: read as before.
    std::fs::create_dir_all(inner.join("mtl")).unwrap();
    std::fs::write(inner.join("mtl/red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let obj = format!("mtllib mtl/red.mtl\n{TRIANGLE}");
    let scene = mesh_scene(&inner, obj.as_bytes());
    let o = within(cpu_render(&inner.join("in.png"), 16).arg(&scene), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    // A FIFO in the folder is refused unread, as before (nothing blocks).
    mkfifo(&inner.join("fifo.mtl"));
    let obj = format!("mtllib fifo.mtl\n{TRIANGLE}");
    let scene = mesh_scene(&inner, obj.as_bytes());
    let o = within(cpu_render(&inner.join("f.png"), 16).arg(&scene), 10);
    fails_with(&o, &["fifo.mtl", "a FIFO, not a regular file"]);
}

#[test]
fn a_byte_order_mark_never_drops_a_line() {
    // Issue 26 (3): a UTF-8 BOM before an OBJ's first line made it unreadable, and the mesh
    // rendered another triangle with exit 0; before `newmtl` or `mtllib` it misled.
    let d = dir("bom");
    let bom = "\u{feff}";
    std::fs::write(d.join("red.mtl"), "newmtl red\nKd 1 0 0\n").unwrap();
    let plain = format!("mtllib red.mtl\n{TRIANGLE}");
    let scene = mesh_scene(&d, plain.as_bytes());
    let o = within(cpu_render(&d.join("plain.png"), 16).arg(&scene), 60);
    assert!(o.status.success(), "{}", stderr(&o));
    let want = std::fs::read(d.join("plain.png")).unwrap();
    // A BOM before the OBJ's first vertex, before its mtllib, and before the MTL's newmtl.
    for (name, obj, mtl) in [
        (
            "vertex",
            format!("{bom}v -1 -1 0\nv 1 -1 0\nv 0 1 0\nmtllib red.mtl\nusemtl red\nf 1 2 3\n"),
            "newmtl red\nKd 1 0 0\n".to_string(),
        ),
        (
            "mtllib",
            format!("{bom}{plain}"),
            "newmtl red\nKd 1 0 0\n".to_string(),
        ),
        (
            "newmtl",
            plain.clone(),
            format!("{bom}newmtl red\nKd 1 0 0\n"),
        ),
    ] {
        std::fs::write(d.join("red.mtl"), mtl).unwrap();
        let scene = mesh_scene(&d, obj.as_bytes());
        let out = d.join(format!("{name}.png"));
        let o = within(cpu_render(&out, 16).arg(&scene), 60);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        assert_eq!(std::fs::read(&out).unwrap(), want, "{name}: another image");
    }
    // The scene file itself.
    let text = std::fs::read_to_string(&scene).unwrap();
    std::fs::write(&scene, format!("{bom}{text}")).unwrap();
    let out = d.join("toml.png");
    let o = within(cpu_render(&out, 16).arg(&scene), 60);
    assert!(
        o.status.success(),
        "a scene file with a BOM: {}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&out).unwrap(), want);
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
