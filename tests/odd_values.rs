//! Odd values and odd text, run through the real binary on the CPU backend (docs/command-line.md, "Hostile
//! inputs"): scene text that is not UTF-8, vectors of the wrong length, escapes in names, a typo
//! among thousands of names, thresholds and flags out of range, and environment variables that
//! cannot be read. Each must give one clear line.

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
