//! Hostile and unlucky inputs beyond the bad-input table (docs/command-line.md, "Hostile and unlucky inputs"), run
//! through the real binary on the CPU backend: planted temporary files, FIFOs and devices as
//! inputs, interrupted renders, closed pipes and full devices. Each must give one clear line
//! (or none where a tool gives none), in bounded time, with no file touched that should not be.

use crate::common;

use common::binary::{
    cpu_render, dir, fails_with, gpu_skipped, stderr, temporaries, whitted, within,
};
use std::os::unix::fs::PermissionsExt;
use std::path::Path;
use std::process::{Output, Stdio};
use std::time::{Duration, Instant};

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
fn an_interrupted_render_leaves_no_temporary_file_and_the_old_output() {
    let d = dir("interrupt");
    let out = d.join("out.exr");
    std::fs::write(&out, b"an earlier render").unwrap();
    for signal in ["INT", "TERM"] {
        let child = cpu_render(&out, 4096)
            .args(["--samples", "64"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the temporary file exists (it is created before the render starts).
        let start = Instant::now();
        while temporaries(&d).is_empty() && start.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert_eq!(temporaries(&d).len(), 1, "the output is prepared first");
        let signo = if signal == "INT" {
            libc::SIGINT
        } else {
            libc::SIGTERM
        };
        // SAFETY: signals a child of this process that has not been waited for.
        #[allow(unsafe_code)]
        let rc = unsafe { libc::kill(child.id() as libc::pid_t, signo) };
        assert_eq!(rc, 0);
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {}", stderr(&o));
        assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
        assert!(
            temporaries(&d).is_empty(),
            "SIG{signal}: {:?}",
            temporaries(&d)
        );
        assert_eq!(std::fs::read(&out).unwrap(), b"an earlier render");
    }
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
fn stitch_refuses_tiles_of_different_renders() {
    // Issue 26 (5): stitch put together tiles of different scenes, sample counts or backends,
    // though the manual said it refused tiles of different images. Each region's EXR now
    // records its render (a hash of the scene as loaded and of the backend).
    let d = dir("stitch-mixed");
    let tile = |name: &str, region: &str, extra: &[&str]| {
        let out = d.join(format!("{name}.exr"));
        let o = within(
            cpu_render(&out, 16).args(["--region", region]).args(extra),
            60,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        out
    };
    let left = tile("left", "0,0,8,16", &[]);
    let right = tile("right", "8,0,8,16", &[]);
    let right4 = tile("right4", "8,0,8,16", &["--samples", "4"]);
    let right_d1 = tile("right_d1", "8,0,8,16", &["--max-depth", "1"]);
    let o = within(
        whitted()
            .arg("stitch")
            .arg(d.join("ok.exr"))
            .arg(&left)
            .arg(&right),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for other in [&right4, &right_d1] {
        let out = d.join("mixed.exr");
        let o = within(whitted().arg("stitch").arg(&out).arg(&left).arg(other), 60);
        fails_with(
            &o,
            &["a tile of another render than", "left.exr", "whittedRender"],
        );
        assert!(!out.exists());
    }
    // Another backend: the GPU's tile of the same scene and region.
    if !gpu_skipped("stitch_refuses_tiles_of_different_renders") {
        let gpu = d.join("right_gpu.exr");
        let o = within(
            whitted()
                .args(["render", "cornell", "--width", "16", "--height", "16"])
                .args(["--region", "8,0,8,16", "-o"])
                .arg(&gpu),
            120,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let o = within(
            whitted()
                .arg("stitch")
                .arg(d.join("m.exr"))
                .arg(&left)
                .arg(&gpu),
            60,
        );
        fails_with(&o, &["a tile of another render than"]);
    }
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
