//! Where an image came from, recorded in it (issue 39): a render's PNG (tEXt chunks) and EXR
//! (header attributes) name the program and version, the backend, the adapter and driver, the
//! scene, its hash and the settings, and `stitch` keeps them, refusing tiles of different
//! renders (the EXR's `whittedRender`: docs/command-line.md, "render", `--region`); and
//! `compare` names its worst pixel and takes several scenes, a table each, failing if any
//! misses a threshold.

use std::collections::BTreeMap;
use std::path::Path;

use crate::common::binary::{cpu_render, dir, fails_with, gpu_skipped, stderr, whitted, within};

fn png_text(path: &Path) -> BTreeMap<String, String> {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    (reader.info().uncompressed_latin1_text.iter())
        .map(|t| (t.keyword.clone(), t.text.clone()))
        .collect()
}

fn exr_text(path: &Path) -> BTreeMap<String, String> {
    use exr::prelude::{AttributeValue, ReadChannels, ReadLayers, RgbChannels, Vec2, read};
    let img = read()
        .no_deep_data()
        .largest_resolution_level()
        .rgb_channels(
            |_: Vec2<usize>, _: &RgbChannels| (),
            |_: &mut (), _: Vec2<usize>, _: (f32, f32, f32)| (),
        )
        .first_valid_layer()
        .all_attributes()
        .from_file(path)
        .unwrap();
    let mut out = BTreeMap::new();
    for (k, v) in img
        .attributes
        .other
        .iter()
        .chain(img.layer_data.attributes.other.iter())
    {
        if let AttributeValue::Text(t) = v {
            out.insert(k.to_string(), t.to_string());
        }
    }
    out
}

fn assert_provenance(what: &str, t: &BTreeMap<String, String>, backend: &str) {
    assert_eq!(
        t.get("Software").map(String::as_str),
        Some(concat!("whitted ", env!("CARGO_PKG_VERSION"))),
        "{what}: {t:?}"
    );
    assert_eq!(
        t.get("whittedBackend").map(String::as_str),
        Some(backend),
        "{what}: {t:?}"
    );
    assert_eq!(
        t.get("whittedScene").map(String::as_str),
        Some("cornell"),
        "{what}: {t:?}"
    );
    assert_eq!(
        t.get("whittedSceneHash").map(String::len),
        Some(16),
        "{what}: {t:?}"
    );
    assert!(
        t.get("whittedSettings")
            .is_some_and(|s| s.starts_with("32x16 1 spp depth 5")),
        "{what}: {t:?}"
    );
    match backend {
        "gpu" => assert!(
            t.get("whittedAdapter")
                .is_some_and(|a| a.contains(", Vulkan, ") || a.contains(", GL, ")),
            "{what}: {t:?}"
        ),
        _ => assert!(!t.contains_key("whittedAdapter"), "{what}: {t:?}"),
    }
}

#[test]
fn every_image_records_where_it_came_from_and_stitch_keeps_it() {
    let d = dir("provenance");
    let size = ["--width", "32", "--height", "16"];
    let render = |backend: &str, out: &str, extra: &[&str]| {
        let o = within(
            whitted()
                .args(["render", "--backend", backend])
                .args(size)
                .args(extra)
                .arg("-o")
                .arg(d.join(out)),
            120,
        );
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let backends: &[&str] = if gpu_skipped("provenance") {
        &["cpu"]
    } else {
        &["cpu", "gpu"]
    };
    for backend in backends {
        render(backend, "a.png", &[]);
        assert_provenance(
            &format!("{backend} png"),
            &png_text(&d.join("a.png")),
            backend,
        );
        render(backend, "a.exr", &[]);
        assert_provenance(
            &format!("{backend} exr"),
            &exr_text(&d.join("a.exr")),
            backend,
        );
        render(backend, "top.exr", &["--region", "0,0,32,8"]);
        render(backend, "bottom.exr", &["--region", "0,8,32,8"]);
        for out in ["s.exr", "s.png"] {
            let o = within(
                whitted()
                    .arg("stitch")
                    .arg(d.join(out))
                    .arg(d.join("top.exr"))
                    .arg(d.join("bottom.exr")),
                60,
            );
            assert!(o.status.success(), "{}", stderr(&o));
        }
        assert_provenance(
            &format!("{backend} stitched exr"),
            &exr_text(&d.join("s.exr")),
            backend,
        );
        assert_provenance(
            &format!("{backend} stitched png"),
            &png_text(&d.join("s.png")),
            backend,
        );
        // The scene's hash names the scene and its settings, not the backend.
        let hash = |p: &str| exr_text(&d.join(p))["whittedSceneHash"].clone();
        assert_eq!(
            hash("a.exr"),
            png_text(&d.join("a.png"))["whittedSceneHash"]
        );
        assert_eq!(hash("s.exr"), hash("top.exr"));
    }
    // The negative control: another scene has another hash.
    let o = within(
        whitted()
            .args([
                "render",
                "--backend",
                "cpu",
                "--width",
                "32",
                "--height",
                "17",
                "-o",
            ])
            .arg(d.join("b.png")),
        60,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert_ne!(
        png_text(&d.join("b.png"))["whittedSceneHash"],
        png_text(&d.join("a.png"))["whittedSceneHash"]
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn compare_names_its_worst_pixel_and_takes_several_scenes() {
    if gpu_skipped("compare_several") {
        return;
    }
    let scenes = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/parity/");
    let (glass, chain) = (
        format!("{scenes}glass_in_out.toml"),
        format!("{scenes}mirror_chain.toml"),
    );
    // glass_in_out's largest error is about 1e-4, the mirror chain's 0.026: at 0.01 the chain
    // misses the threshold and the run fails; each scene has its table.
    let o = within(
        whitted().args(["compare", &glass, &chain, "--max-abs", "0.01"]),
        120,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(3), "{out}{}", stderr(&o));
    assert_eq!(
        out.lines().filter(|l| l.starts_with("compare ")).count(),
        2,
        "{out}"
    );
    assert_eq!(
        out.lines()
            .filter(|l| l.contains("worst pixel")
                && l.contains("): cpu [")
                && l.contains("], gpu ["))
            .count(),
        2,
        "{out}"
    );
    let err = stderr(&o);
    assert_eq!(
        err.lines()
            .filter(|l| l.starts_with("threshold exceeded: max abs error"))
            .count(),
        1,
        "{err}"
    );
    let o = within(
        whitted().args(["compare", &glass, &glass, "--max-abs", "0.01"]),
        120,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    // Two images: the worst pixel of a known difference.
    let d = dir("compare-worst");
    let mut a = whitted::Image::new(4, 3);
    a.save(d.join("a.exr")).unwrap();
    a.pixels[4 * 2 + 1] = [0.0, 0.5, 0.0];
    a.save(d.join("b.exr")).unwrap();
    let o = within(
        whitted()
            .arg("compare")
            .arg(d.join("a.exr"))
            .arg(d.join("b.exr")),
        60,
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("worst pixel                  (1, 2): a [0.000000, 0.000000, 0.000000], b [0.000000, 0.500000, 0.000000]"), "{out}");
    let o = within(
        whitted()
            .arg("compare")
            .arg(&glass)
            .arg(&chain)
            .arg("--diff")
            .arg(d.join("s.png")),
        60,
    );
    crate::common::binary::fails_with(&o, &["--diff takes one scene", "check"]);
    std::fs::remove_dir_all(&d).unwrap();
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
