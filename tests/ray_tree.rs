//! The ray-tree bound (src/raytree.rs), through the real binary on both backends: a tree that
//! would run for hours is refused at once with a line naming what would fit, the estimate
//! behind it is close to the rays a render really traces, what it names does fit, and a tree
//! the estimate misses is stopped as it runs.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/scenes/{name}.toml"))
}

fn out(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ray_tree");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    let _ = std::fs::remove_file(&p);
    p
}

/// `whitted render SCENE --backend BACKEND -o OUT` with WHITTED_MAX_RAYS=`limit` and `extra`.
fn render(
    scene: &Path,
    backend: &str,
    out: &Path,
    limit: &str,
    extra: &[&str],
) -> (Output, Duration) {
    let start = Instant::now();
    let mut child = Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(["render", "--backend", backend, "-o"])
        .arg(out)
        .arg(scene)
        .args(extra)
        .env("WHITTED_MAX_RAYS", limit)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // A tree that is not bounded runs for hours: that fails here instead of hanging the test.
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            let _ = child.wait();
            panic!(
                "{backend} render of {} still running after 60 s",
                scene.display()
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    (child.wait_with_output().unwrap(), start.elapsed())
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// The backends to try: both, or the CPU alone when WHITTED_SKIP_GPU=1 asks (said).
fn backends(test: &str) -> Vec<&'static str> {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("{test}: GPU half skipped (WHITTED_SKIP_GPU=1)");
        vec!["cpu"]
    } else {
        vec!["cpu", "gpu"]
    }
}

/// The number after `before` in `text`, up to `after`.
fn number(text: &str, before: &str, after: &str) -> f64 {
    let i = text
        .find(before)
        .unwrap_or_else(|| panic!("{before:?} in {text:?}"))
        + before.len();
    let rest = &text[i..];
    let j = rest
        .find(after)
        .unwrap_or_else(|| panic!("{after:?} in {rest:?}"));
    rest[..j]
        .trim()
        .parse()
        .unwrap_or_else(|_| panic!("a number in {:?}", &rest[..j]))
}

/// The ray count of a render's summary line (`... 0.2 s, 898886 rays, 8.4 Mrays/s -> ...`).
fn rays_of(o: &Output) -> f64 {
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let words: Vec<&str> = text.split_whitespace().collect();
    words
        .windows(2)
        .find(|w| w[1] == "rays,")
        .and_then(|w| w[0].parse().ok())
        .unwrap_or_else(|| panic!("a ray count in {text:?}"))
}

/// One line on stderr, status 1, no panic, no output file.
fn refused(o: &Output, out: &Path) -> String {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err:?}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!out.exists(), "{} written", out.display());
    err
}

#[test]
fn a_tree_too_big_is_refused_at_once_on_both_backends() {
    // Without the bound, the CPU ran this for hours and the GPU refused it after 16 s.
    for b in backends("a_tree_too_big_is_refused_at_once_on_both_backends") {
        let o = out(&format!("deep-{b}.png"));
        let (r, took) = render(&scene("ray_tree/mirror_trap"), b, &o, "1e11", &[]);
        let err = refused(&r, &o);
        for w in [
            "would trace about",
            "WHITTED_MAX_RAYS",
            "lower max_depth to",
            "min_weight =",
        ] {
            assert!(err.contains(w), "{w:?} in {err}");
        }
        assert!(
            took < Duration::from_secs(20),
            "{b}: refused after {took:?}"
        );
        assert!(number(&err, "about ", " rays") > 1e11, "{err}");
    }
}

#[test]
fn the_estimate_is_close_to_the_rays_traced() {
    // WHITTED_MAX_RAYS=1 makes every render print its estimate; the same render without a
    // limit counts its rays. The trap is probed to about depth 18 and carried on from there;
    // the fresnel parity scene is probed to its full depth in 16 x 16 of its 96 x 96 pixels.
    for (name, extra) in [
        ("ray_tree/mirror_trap", ["--max-depth", "24"]),
        ("parity/fresnel", ["--max-depth", "64"]),
    ] {
        let o = out("estimate.png");
        let (r, _) = render(&scene(name), "cpu", &o, "1", &extra);
        let estimate = number(&refused(&r, &o), "about ", " rays");
        let (r, _) = render(&scene(name), "cpu", &o, "0", &extra);
        assert!(r.status.success(), "{}", stderr(&r));
        let traced = rays_of(&r);
        let ratio = estimate / traced;
        eprintln!("{name} {extra:?}: estimated {estimate:.3e}, traced {traced:.3e} ({ratio:.3})");
        assert!(
            (0.9..1.1).contains(&ratio),
            "{name} {extra:?}: {estimate} vs {traced}"
        );
    }
}

#[test]
fn what_the_refusal_names_fits() {
    // Each way out the line names renders within the limit.
    let limit = 1e7;
    let o = out("fits.png");
    let (r, _) = render(&scene("ray_tree/mirror_trap"), "cpu", &o, "1e7", &[]);
    let err = refused(&r, &o);
    let depth = number(&err, "lower max_depth to ", ",") as u32;
    let weight = number(&err, "min_weight = ", " (");
    for extra in [
        vec!["--max-depth".to_string(), depth.to_string()],
        vec!["--min-weight".to_string(), weight.to_string()],
    ] {
        let extra: Vec<&str> = extra.iter().map(|s| s.as_str()).collect();
        let (r, _) = render(&scene("ray_tree/mirror_trap"), "cpu", &o, "1e7", &extra);
        assert!(r.status.success(), "{extra:?}: {}", stderr(&r));
        let traced = rays_of(&r);
        eprintln!("{extra:?}: {traced} rays");
        assert!(traced <= limit, "{extra:?}: {traced}");
    }
    // One more bounce than it names would not fit (so the depth is the deepest that does).
    std::fs::remove_file(&o).unwrap();
    let (r, _) = render(
        &scene("ray_tree/mirror_trap"),
        "cpu",
        &o,
        "1e7",
        &["--max-depth", &(depth + 1).to_string()],
    );
    refused(&r, &o);
}

#[test]
fn a_tree_the_estimate_misses_is_stopped_as_it_runs() {
    // The probe sees about 5e3 rays in this box; its three window pixels take 2.7e7. With a
    // limit of 2e4, the estimate lets the render start and the count stops it (the GPU, which
    // checks between dispatches, after about 2.5 s: on llvmpipe a dispatch takes 16 ms and
    // each of the three pixels gets about 45 rays further in one).
    for b in backends("a_tree_the_estimate_misses_is_stopped_as_it_runs") {
        let o = out(&format!("slit-{b}.png"));
        // -q: on a loaded machine the render may pass the 10 s of a progress line.
        let (r, took) = render(&scene("ray_tree/slit_box"), b, &o, "2e4", &["-q"]);
        let err = refused(&r, &o);
        assert!(err.contains("was stopped after"), "{b}: {err}");
        let rays = number(&err, "stopped after ", " rays");
        assert!(rays > 2e4, "{b}: {err}");
        eprintln!("{b}: stopped after {rays} rays, {took:?}");
    }
    // The same render without the limit's count would have gone on: the estimate alone is
    // below the limit.
    let o = out("slit-estimate.png");
    let (r, _) = render(&scene("ray_tree/slit_box"), "cpu", &o, "1", &[]);
    assert!(number(&refused(&r, &o), "about ", " rays") < 2e4);
}

#[test]
fn many_lights_that_spend_the_probe_at_once_still_get_a_growth() {
    // 17,000 lights: the probe's first pass alone (64 camera rays of 17,001 rays each)
    // spends its 2^20 rays, so no growth can be measured; it must then assume the branching,
    // not none (which called this tree of about 1e17 rays a million, and ran it).
    let mut text = std::fs::read_to_string(scene("ray_tree/mirror_trap")).unwrap();
    for i in 0..17_000 {
        let a = i as f64 * 0.0003;
        text.push_str(&format!(
            "[[lights]]\nposition = [{:.4}, {:.4}, 0]\nintensity = 0.00006\n",
            a.cos(),
            a.sin()
        ));
    }
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("ray_tree");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("many_lights.toml");
    std::fs::write(&path, text).unwrap();
    for b in backends("many_lights_that_spend_the_probe_at_once_still_get_a_growth") {
        let o = out(&format!("lights-{b}.png"));
        let (r, took) = render(&path, b, &o, "1e11", &["--max-depth", "40"]);
        let err = refused(&r, &o);
        assert!(err.contains("would trace about"), "{b}: {err}");
        eprintln!("{b}: refused after {took:?}: {err}");
    }
}
