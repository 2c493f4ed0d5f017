//! Hostile and unlucky inputs beyond the bad-input table (README, "Hostile inputs"), run
//! through the real binary on the CPU backend: planted temporary files, FIFOs and devices as
//! inputs, interrupted renders, closed pipes and full devices. Each must give one clear line
//! (or none where a tool gives none), in bounded time, with no file touched that should not be.

use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-hostile-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn whitted() -> Command {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
}

/// A CPU render of `size` x `size` pixels into `out` (of the built-in box unless a scene is
/// added).
fn cpu_render(out: &Path, size: u32) -> Command {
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
fn within(c: &mut Command, seconds: u64) -> Output {
    let mut child = c
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(seconds) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("still running after {seconds} s: {c:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    child.wait_with_output().unwrap()
}

/// A small CPU render of the built-in box into `out`, with `extra` arguments.
fn render(out: &Path, extra: &[&str]) -> Output {
    within(cpu_render(out, 16).args(extra), 60)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The failure contract: status 1, one line on stderr holding every one of `words`, no panic.
fn fails_with(o: &Output, words: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "status of {err:?}");
    assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    assert!(!err.contains("panicked"), "{err}");
    for w in words {
        assert!(err.contains(w), "{w:?} in {err:?}");
    }
}

fn temporaries(d: &Path) -> Vec<String> {
    std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect()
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
fn odd_values_are_refused_in_one_clear_line() {
    let d = dir("values");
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
    type Case<'a> = (Vec<&'a str>, Vec<(&'a str, &'a str)>, i32, Vec<&'a str>);
    let cases: Vec<Case> = vec![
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
    ];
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

/// Runs `c` (a render or compare) to its end and returns its output with the peak resident
/// memory it reports (`peak 23.4 MB` on its summary line, `peak memory` in compare's table:
/// VmHWM of its own /proc status). wait4's figure would not do: a child spawned by vfork
/// inherits the high-water mark of this test process, which holds the other tests' data.
fn with_peak(c: &mut Command) -> (Output, u64) {
    let o = within(c, 120);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let peak = ["peak ", "peak memory"]
        .iter()
        .find_map(|k| {
            let i = text.find(k)? + k.len();
            let rest = text[i..].trim_start();
            rest.split_whitespace().next()?.parse::<f64>().ok()
        })
        .map_or(0, |mb| (mb * 1e6) as u64);
    (o, peak)
}

/// A scene of `n` small spheres (about 90 bytes of text each).
fn many_spheres(path: &Path, n: usize) {
    let mut s = String::from(
        "[camera]\nposition = [0, 0, 50]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[lights]]\nposition = [0, 10, 10]\n",
    );
    for i in 0..n {
        s.push_str(&format!(
            "[[objects]]\ntype = \"sphere\"\ncenter = [{:.3}, {:.3}, {:.3}]\nradius = 0.1\nmaterial = \"w\"\n",
            (i % 100) as f64 * 0.3 - 15.0,
            (i / 100 % 100) as f64 * 0.3 - 15.0,
            -((i / 10000) as f64) * 0.3
        ));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn a_scene_too_big_to_parse_is_refused_before_it_is_read() {
    // 100k spheres, 9 MB of text: parsing takes about 340 MB. Under a limit of 300M it used
    // to be parsed anyway (the estimate came after, at 200 B an object).
    let d = dir("parse-memory");
    let scene = d.join("many.toml");
    many_spheres(&scene, 100_000);
    let bytes = std::fs::metadata(&scene).unwrap().len();
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "300M"),
    );
    // The refusal comes from the check before the file is opened: its line, not the
    // parser's, and no summary (no render).
    fails_with(&o, &["many.toml", "reading this", "WHITTED_MAX_MEMORY"]);
    assert_eq!(peak, 0);
    // With room, it renders, within the estimate of parsing it.
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "4G"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let estimate = whitted::Scene::parse_memory_estimate(bytes);
    eprintln!("{bytes} bytes of scene: peak {peak}, estimate {estimate}");
    assert!(peak <= estimate, "peak {peak} > estimate {estimate}");
    // A mesh file is refused before it is read in the same way (9 MB: about 72 MB to load).
    let mut obj = String::new();
    for i in 0..400_000 {
        obj.push_str(&format!("v {} {} 0\n", i % 300, i / 300));
    }
    for i in 0..200_000 {
        obj.push_str(&format!("f {} {} {}\n", i + 1, i + 2, i + 301));
    }
    std::fs::write(d.join("big.obj"), obj).unwrap();
    let mesh_scene = d.join("mesh.toml");
    std::fs::write(
        &mesh_scene,
        "[camera]\nposition = [0, 0, 500]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"big.obj\"\nmaterial = \"w\"\n",
    )
    .unwrap();
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&mesh_scene)
            .env("WHITTED_MAX_MEMORY", "40M"),
    );
    fails_with(
        &o,
        &[
            "mesh.toml:",
            "loading this",
            "mesh file",
            "WHITTED_MAX_MEMORY",
        ],
    );
    assert_eq!(peak, 0);
}

#[test]
fn the_memory_estimates_bound_the_peaks() {
    use whitted::scene::Work;
    let d = dir("image-memory");
    let mut scene = whitted::Scene::builtin("cornell").unwrap();
    scene.render.width = 1024;
    scene.render.height = 1024;
    let mut cases: Vec<(Vec<&str>, Work)> = vec![
        (
            vec!["render", "--backend", "cpu", "-o", "o.png"],
            Work::Cpu { exr: false },
        ),
        (
            vec!["render", "--backend", "cpu", "-o", "o.exr"],
            Work::Cpu { exr: true },
        ),
    ];
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("the_memory_estimates_bound_the_peaks: GPU half skipped (WHITTED_SKIP_GPU=1)");
    } else {
        cases.push((vec!["render", "--backend", "gpu", "-o", "o.exr"], Work::Gpu));
        cases.push((vec!["compare", "--diff", "d.png"], Work::Compare));
    }
    for (args, work) in cases {
        let (o, peak) = with_peak(
            whitted()
                .args(&args)
                .args(["--width", "1024", "--height", "1024"])
                .current_dir(&d),
        );
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let estimate = scene.memory_estimate_for(work);
        eprintln!("{args:?}: peak {peak}, estimate {estimate}");
        // The GPU's fixed part was measured on lavapipe; another driver's is its own.
        let stdout = String::from_utf8_lossy(&o.stdout);
        let cpu = matches!(work, Work::Cpu { .. });
        if !cpu && !stdout.contains("llvmpipe") {
            eprintln!("{args:?}: not lavapipe, the estimate not checked: {stdout}");
            continue;
        }
        assert!(
            peak <= estimate,
            "{args:?}: peak {peak} > estimate {estimate}"
        );
    }
}

#[test]
fn a_failed_allocation_is_one_line() {
    // Under ulimit -v, beyond what the estimates see, an allocation fails: one line and
    // status 1 (it used to abort with Rust's message, status 134), no temporary file left.
    let d = dir("oom");
    let scene = d.join("many.toml");
    many_spheres(&scene, 100_000);
    let o = within(
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 250000 && exec \"$0\" render --backend cpu --width 8 --height 8 -o \"$1\" \"$2\"")
            .arg(env!("CARGO_BIN_EXE_whitted"))
            .arg(d.join("out.png"))
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "10G"),
        60,
    );
    fails_with(
        &o,
        &["out of memory", "bytes failed", "no output was written"],
    );
    assert_eq!(temporaries(&d), Vec::<String>::new());
}
