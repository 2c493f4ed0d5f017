//! `compare A B` of two existing images (docs/command-line.md, "compare"), through the real
//! binary: an EXR against its sRGB PNG, named in the order given and the EXR clamped as the
//! PNG is, the sheet written; another image misses the threshold (exit status 3, the negative
//! control), as does the PNG read as linear; images of two sizes are refused. `compare` of
//! scenes is tests/cli.rs and tests/provenance.rs; its one-line refusals tests/bad_input.rs.

use crate::common;
use common::binary::{BALL, dir, fails_with, stderr, whitted, within, write};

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
