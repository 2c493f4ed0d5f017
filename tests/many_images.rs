//! Many images from one command line: batches on one device, shards, regions stitched back bit
//! for bit on both backends, sRGB PNGs, and the GNU parallel recipes of docs/many-machines.md run for real.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use whitted::Image;
use whitted::image::PngEncoding;

fn dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("whitted-many-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn ok(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "failed: {err}");
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const SIZE: [&str; 6] = ["--width", "32", "--height", "24", "--samples", "4"];
const MIRRORS: &str = "tests/scenes/parity/mirror_chain.toml";

/// A single render of `scene` on `backend` to `out`, with extra flags.
fn single(scene: &str, backend: &str, out: &Path, extra: &[&str]) -> Image {
    let args = [
        &["render", scene, "--backend", backend, "-o", s(out)][..],
        &SIZE,
        extra,
    ]
    .concat();
    ok(&run(&args));
    Image::open(out).unwrap()
}

#[test]
fn a_batch_renders_every_scene_and_a_bad_one_does_not_stop_the_rest() {
    common::with_gpu("batch", |_| {
        let d = dir("batch");
        let bad = d.join("bad.toml");
        std::fs::write(&bad, "[camera\n").unwrap();
        let out = d.join("{name}.exr");
        let args = [
            &["render", "cornell", s(&bad), MIRRORS, "-o", s(&out)][..],
            &SIZE,
        ]
        .concat();
        let o = run(&args);
        let (stdout, stderr) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert_eq!(o.status.code(), Some(1), "{stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 2, "{stderr}");
        assert!(
            lines[0].starts_with(&format!("error: {}:1:", bad.display())),
            "{stderr}"
        );
        assert_eq!(
            lines[1],
            format!("error: 1 of 3 scenes failed: {}", bad.display())
        );
        assert_eq!(stdout.lines().count(), 3, "{stdout}");
        assert!(
            stdout
                .lines()
                .last()
                .unwrap()
                .starts_with("total: 3 scenes in "),
            "{stdout}"
        );
        // Each output as a single render makes it; and the two differ (the control that the
        // comparison can fail).
        let cornell = single("cornell", "gpu", &d.join("one-cornell.exr"), &[]);
        let mirrors = single(MIRRORS, "gpu", &d.join("one-mirrors.exr"), &[]);
        assert_eq!(Image::open(d.join("cornell.exr")).unwrap(), cornell);
        assert_eq!(Image::open(d.join("mirror_chain.exr")).unwrap(), mirrors);
        assert_ne!(cornell, mirrors);
        assert!(!d.join("bad.exr").exists());
    });
}

#[test]
fn shards_cover_every_scene_exactly_once() {
    let d = dir("shards");
    let scenes = [
        "cornell",
        "tir_dense",
        "grazing_plane",
        MIRRORS,
        "tests/scenes/parity/fresnel.toml",
    ];
    let names = [
        "cornell",
        "tir_dense",
        "grazing_plane",
        "mirror_chain",
        "fresnel",
    ];
    let mut count = vec![0; scenes.len()];
    for i in 0..3 {
        let sub = d.join(i.to_string());
        std::fs::create_dir_all(&sub).unwrap();
        let shard = format!("{i}/3");
        let out = sub.join("{name}.png");
        let tiny = ["--width", "8", "--height", "8", "--samples", "1"];
        let args = [
            &["render"][..],
            &scenes,
            &["--backend", "cpu", "--shard", &shard, "-o", s(&out)],
            &tiny,
        ]
        .concat();
        ok(&run(&args));
        for (k, n) in names.iter().enumerate() {
            if sub.join(format!("{n}.png")).exists() {
                count[k] += 1;
                assert_eq!(k % 3, i, "{n} rendered by shard {i}");
            }
        }
    }
    assert_eq!(count, vec![1; scenes.len()]);
    // More shards than scenes: an empty shard says so and succeeds.
    let o = run(&[
        &["render"][..],
        &scenes,
        &["--shard", "6/7", "-o", s(&d.join("{name}.png"))],
    ]
    .concat());
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr).trim_end(),
        "shard 6/7: no scenes to render (5 given): nothing to do"
    );
}

/// The regions of a 32x24 image (uneven on purpose) that cover it once.
const REGIONS: [&str; 3] = ["0,0,13,24", "13,0,19,11", "13,11,19,13"];

#[test]
fn regions_stitch_bit_for_bit_on_both_backends() {
    let d = dir("regions");
    let check = |backend: &str| {
        let full = single(
            "cornell",
            backend,
            &d.join(format!("full-{backend}.exr")),
            &[],
        );
        let mut tiles = Vec::new();
        for (k, r) in REGIONS.iter().enumerate() {
            let t = d.join(format!("{backend}-{k}.exr"));
            let part = single("cornell", backend, &t, &["--region", r]);
            let n: Vec<u32> = r.split(',').map(|v| v.parse().unwrap()).collect();
            assert_eq!((part.width, part.height), (n[2], n[3]));
            assert_eq!(part, crop(&full, n[0], n[1], n[2], n[3]), "{backend} {r}");
            // Negative control: the same region against the full render one column over.
            assert_ne!(
                part,
                crop(&full, n[0] + 1, n[1], n[2], n[3]),
                "{backend} {r}: shifted"
            );
            tiles.push(t);
        }
        let stitched = d.join(format!("stitched-{backend}.exr"));
        let args = [
            &["stitch", s(&stitched)][..],
            &tiles.iter().map(|t| s(t)).collect::<Vec<_>>(),
        ]
        .concat();
        ok(&run(&args));
        let back = Image::open(&stitched).unwrap();
        assert!(
            bits(&back) == bits(&full),
            "{backend}: the stitched image differs"
        );
        // Negative controls: a missing tile and a tile given twice are refused.
        let o = run(&["stitch", s(&d.join("x.exr")), s(&tiles[0]), s(&tiles[1])]);
        assert!(String::from_utf8_lossy(&o.stderr).contains("uncovered, the first at (13, 11)"));
        let o = run(&[
            "stitch",
            s(&d.join("x.exr")),
            s(&tiles[0]),
            s(&tiles[1]),
            s(&tiles[2]),
            s(&tiles[1]),
        ]);
        assert!(String::from_utf8_lossy(&o.stderr).contains("overlap at pixel (13, 0)"));
    };
    check("cpu");
    common::with_gpu("regions", |_| check("gpu"));
}

fn crop(img: &Image, x: u32, y: u32, w: u32, h: u32) -> Image {
    // Clamped at the right edge, for the crop shifted one column over.
    let mut out = Image::new(w, h);
    for r in 0..h {
        for c in 0..w {
            out.pixels[(r * w + c) as usize] = img.get((x + c).min(img.width - 1), y + r);
        }
    }
    out
}

fn bits(img: &Image) -> Vec<[u32; 3]> {
    img.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

#[test]
fn srgb_pngs_follow_the_curve_within_one_level() {
    let d = dir("srgb");
    let linear = single("cornell", "cpu", &d.join("lin.exr"), &[]);
    let srgb = single("cornell", "cpu", &d.join("srgb.png"), &["--srgb"]);
    single("cornell", "cpu", &d.join("plain.png"), &["--linear"]);
    // sRGB is the default now (issue 27): the same bytes without the flag.
    let default = single("cornell", "cpu", &d.join("default.png"), &[]);
    assert_eq!(default, srgb);
    // The PNGs' own 8-bit codes (Image::open would decode the sRGB ones).
    let codes = |name: &str| Image::open_with(d.join(name), PngEncoding::Linear).unwrap();
    let (srgb, plain) = (codes("srgb.png"), codes("plain.png"));
    let worst = |png: &Image| {
        let mut worst = 0.0f64;
        for (l, p) in linear.pixels.iter().zip(&png.pixels) {
            for c in 0..3 {
                let v = l[c].clamp(0.0, 1.0) as f64;
                let curve = if v < 0.0031308 {
                    12.92 * v
                } else {
                    1.055 * v.powf(1.0 / 2.4) - 0.055
                };
                worst = worst.max((curve * 255.0 - p[c] as f64 * 255.0).abs());
            }
        }
        worst
    };
    assert!(worst(&srgb) <= 1.0, "{}", worst(&srgb));
    // Negative control: the linear PNG (--linear) is far from the curve.
    assert!(worst(&plain) > 20.0, "{}", worst(&plain));
    // EXR stays linear, and says so.
    let o = run(&[
        &[
            "render",
            "--backend",
            "cpu",
            "--srgb",
            "-o",
            s(&d.join("s.exr")),
        ][..],
        &SIZE,
    ]
    .concat());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("warning: --srgb applies to PNG files only"),
        "{err}"
    );
    assert_eq!(Image::open(d.join("s.exr")).unwrap(), linear);
}

/// The GNU parallel recipes of docs/many-machines.md, run for real: two shards
/// of a list of scenes, and regions stitched; each result checked against a single render.
/// Needs GNU parallel (.ci/run installs it): without it this fails, it does not skip.
#[test]
fn the_gnu_parallel_recipe_matches_single_renders() {
    // The recipes checked here are those docs/many-machines.md shows (tests/docs.rs runs them
    // as written there; here they run on the CPU, at another size, against single renders).
    let doc = include_str!("../docs/many-machines.md");
    for shown in [
        "parallel -j 2 whitted render",
        "--shard {}/2 -o 'out/{name}.png' ::: 0 1",
        "--region {} -o tiles/{#}.exr",
        "whitted stitch cornell.exr tiles/*.exr",
    ] {
        assert!(
            doc.contains(shown),
            "docs/many-machines.md no longer shows `{shown}`"
        );
    }
    let found = Command::new("sh")
        .args(["-c", "command -v parallel"])
        .output()
        .unwrap();
    assert!(
        found.status.success(),
        "GNU parallel is not installed (apt-get install -y parallel)"
    );
    let d = dir("parallel");
    let bin = Path::new(env!("CARGO_BIN_EXE_whitted")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let sh = |script: &str| {
        let o = Command::new("sh")
            .args(["-c", script])
            .current_dir(&d)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{script}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    sh(
        "mkdir -p out && parallel -j 2 whitted render cornell tir_dense grazing_plane --backend cpu \
        --width 32 --height 24 --samples 4 --shard {}/2 -o 'out/{name}.exr' ::: 0 1",
    );
    for name in ["cornell", "tir_dense", "grazing_plane"] {
        let one = single(name, "cpu", &d.join(format!("{name}-one.exr")), &[]);
        assert_eq!(
            Image::open(d.join(format!("out/{name}.exr"))).unwrap(),
            one,
            "{name}"
        );
    }
    sh(
        "mkdir -p tiles && parallel -j 2 whitted render cornell --backend cpu --width 32 --height 24 \
        --samples 4 --region {} -o tiles/{#}.exr ::: 0,0,32,12 0,12,32,12 && \
        whitted stitch cornell.exr tiles/*.exr",
    );
    let full = single("cornell", "cpu", &d.join("full.exr"), &[]);
    assert!(bits(&Image::open(d.join("cornell.exr")).unwrap()) == bits(&full));
}

/// Not a check: the timing of docs/many-machines.md ("A batch"), printed. The parity
/// scenes and the built-ins at 64x64, once as 12 scenes in one process and once as 12
/// processes, both on the GPU, median of 5. Run with
/// `cargo test --release --test main -- many_images:: --ignored --nocapture`.
#[test]
#[ignore]
fn timing_of_one_process_against_many() {
    let mut scenes: Vec<String> = std::fs::read_dir("tests/scenes/parity")
        .unwrap()
        .map(|e| e.unwrap().path().display().to_string())
        .collect();
    scenes.sort();
    for b in ["cornell", "tir_dense", "grazing_plane"] {
        scenes.push(b.to_string());
    }
    scenes.truncate(12);
    while scenes.len() < 12 {
        scenes.push(scenes[scenes.len() % 9].clone());
    }
    let d = dir("timing");
    let size = ["--width", "64", "--height", "64"];
    let median = |f: &dyn Fn()| {
        let mut t: Vec<f64> = (0..5)
            .map(|_| {
                let s = std::time::Instant::now();
                f();
                s.elapsed().as_secs_f64()
            })
            .collect();
        t.sort_by(f64::total_cmp);
        t[2]
    };
    // Twelve names (some scenes twice) so that no two outputs collide.
    let one = median(&|| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_whitted"));
        c.arg("render");
        for (k, sc) in scenes.iter().enumerate() {
            let link = d.join(format!("s{k}.toml"));
            if !whitted::scene::BUILTIN_NAMES.contains(&sc.as_str()) {
                let _ = std::fs::copy(sc, &link);
                c.arg(&link);
            } else {
                c.arg(sc);
            }
        }
        let o = c
            .args(size)
            .arg("-o")
            .arg(d.join("{name}.png"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    });
    let many = median(&|| {
        for (k, sc) in scenes.iter().enumerate() {
            let out = d.join(format!("p{k}.png"));
            ok(&run(
                &[&["render", sc.as_str(), "-o", s(&out)][..], &size].concat()
            ));
        }
    });
    println!(
        "12 scenes at 64x64 on the GPU: one process {one:.3} s, 12 processes {many:.3} s ({:.2}x)",
        many / one
    );
}

/// `compare --region` compares just that part: both backends render it with the full image's
/// sample positions, and the table says which part it was; a region outside is refused.
#[test]
fn compare_takes_a_region_too() {
    common::with_gpu("compare_region", |_| {
        let out = ok(&run(&[
            "compare",
            "cornell",
            "--width",
            "32",
            "--height",
            "32",
            "--region",
            "8,16,16,8",
            "--max-over-1-255",
            "0.01",
        ]));
        assert!(out.contains("region 8,16,16,8 of the 32x32 image"), "{out}");
        let refused = run(&[
            "compare",
            "cornell",
            "--width",
            "32",
            "--height",
            "32",
            "--region",
            "24,0,16,8",
        ]);
        assert!(!refused.status.success());
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(err.contains("--region") && err.contains("outside"), "{err}");
    });
}

/// A tile whose recorded full image is larger than whitted renders (a corrupt or crafted
/// file: the size comes from its `whittedFullImage` attribute) is refused in one line before
/// anything that size is allocated; the untouched tile stitches (the control).
#[test]
fn stitch_refuses_a_tile_that_claims_a_huge_image() {
    let d = dir("huge_tile");
    let tile = d.join("tile.exr");
    ok(&run(&[
        "render",
        "cornell",
        "--backend",
        "cpu",
        "--width",
        "16",
        "--height",
        "16",
        "--region",
        "0,0,16,16",
        "-o",
        s(&tile),
    ]));
    ok(&run(&["stitch", s(&d.join("good.exr")), s(&tile)]));
    let mut bytes = std::fs::read(&tile).unwrap();
    let name = b"whittedFullImage\0box2i\0";
    let at = bytes
        .windows(name.len())
        .position(|w| w == name)
        .expect("the tile records its full image")
        + name.len()
        + 4;
    // xMax and yMax of the box (after xMin and yMin): a 40000 x 40000 image, which the EXR
    // reader accepts and whose stitch would need 45 GB.
    for k in [8, 12] {
        bytes[at + k..at + k + 4].copy_from_slice(&39_999i32.to_le_bytes());
    }
    let crafted = d.join("crafted.exr");
    std::fs::write(&crafted, &bytes).unwrap();
    let o = run(&["stitch", s(&d.join("huge.exr")), s(&crafted)]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains("larger than the 16384x16384"), "{err}");
    assert!(!d.join("huge.exr").exists());
}

/// Regions on the GPU where pixels suspend and resume again and again (a loop budget of 1):
/// each region, at odd offsets and 5 samples, is bit for bit its part of the full render of
/// the same renderer, and of the normal renderer's. The control: the region's part one column
/// over differs.
#[test]
fn gpu_regions_hold_through_suspended_pixels() {
    common::with_gpu("regions_resumed", |gpu| {
        common::quiet_headless_vulkan();
        let tiny = whitted::GpuRenderer::new().unwrap().with_loop_budget(1);
        let mut scene = whitted::Scene::builtin("cornell").unwrap();
        (
            scene.render.width,
            scene.render.height,
            scene.render.samples,
        ) = (40, 30, 5);
        let choice = whitted::gpu::ShaderChoice::Auto;
        let none = |_: u64, _: u64| {};
        let full = gpu.render(&scene).unwrap().image;
        for (x, y, w, h) in [(3, 5, 17, 11), (0, 0, 40, 1), (21, 13, 19, 17)] {
            let region = whitted::Region {
                x,
                y,
                width: w,
                height: h,
            };
            let request = whitted::Request::new(&scene)
                .shader(choice)
                .region(region)
                .progress(&none);
            let r = tiny.run(&request).map(|r| r.render).unwrap();
            let normal = gpu.run(&request).map(|r| r.render).unwrap();
            assert!(
                r.stats.dispatches > normal.stats.dispatches,
                "pixels suspended: {:?} against {:?}",
                r.stats,
                normal.stats
            );
            assert_eq!(bits(&normal.image), bits(&r.image), "{region:?}");
            assert_eq!(bits(&r.image), bits(&crop(&full, x, y, w, h)), "{region:?}");
            if x > 0 {
                assert_ne!(
                    bits(&r.image),
                    bits(&crop(&full, x - 1, y, w, h)),
                    "the control"
                );
            }
        }
    });
}
