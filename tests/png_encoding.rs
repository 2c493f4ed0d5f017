//! PNG encoding (docs/command-line.md, "render", and docs/scene-format.md, "Output values"),
//! through the real binary: sRGB by default, with the PNG's sRGB chunk, and linear on request
//! (`--linear`, or `png = "linear"`, which `--srgb` overrides); `Image::open` reads a default
//! PNG back near the linear values; both flags at once, and a bad `png` value, are refused.
//! The two encodings differ (the negative control).

use crate::common;

use common::binary::{BALL, dir, fails_with, stderr, whitted, within, write};
use std::path::Path;

/// The 8-bit RGB bytes of a PNG, as the file holds them.
fn png_bytes(p: &Path) -> Vec<u8> {
    let img = image::open(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    img.to_rgb8().into_raw()
}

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
