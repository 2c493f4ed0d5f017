//! Shared test helpers: the one GPU of a test binary (or a loud failure without one), and the
//! CPU-vs-GPU parity check with its thresholds and failure images.

/// Running the real binary on hostile inputs: a bounded wait and the one-line failure contract.
pub mod binary;
/// The pixels on a box's corner edges, and acne measures there.
pub mod edges;
/// The hard scenes: each backend's image, both against an expected one, a closed-form renderer.
pub mod hard;
/// Every shader key, for the tests that validate every variant.
pub mod keys;
/// Deterministic randomness for generated scenes.
pub mod rng;

use std::path::PathBuf;
use std::sync::OnceLock;

use whitted::gpu::ShaderChoice;
use whitted::metrics::{Difference, difference};
use whitted::report::difference_image;
use whitted::{Backend, GpuRenderer, Image, Render, Scene};

/// What a parity check allows between the GPU's image and the CPU reference. The pixels it
/// lets through are the discrete flips where f32 and f64 round to different sides of a
/// silhouette, a shadow edge or a total-internal-reflection boundary; exact ties (a ray
/// through the edge where two walls meet) are no longer among them (the tie rule). Each scene
/// has its own bounds, set from what llvmpipe (LLVM 15.0.6, 256 bits), Mesa 22.3.6, Vulkan,
/// wgpu 30 measured, and a scene that measured 0 is held at 0 ([`Bounds::EXACT`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    /// Pixels with some channel more than 1/255 off, as a share of the image.
    pub share_over_1_255: f64,
    /// Pixels with some channel more than 0.1 off.
    pub over_0_1: usize,
    /// The largest channel difference.
    pub max_abs: f32,
}

impl Bounds {
    /// For any scene: at most 0.02% of the pixels over 1/255 and 2 over 0.1 (issue 14's
    /// bound on the Cornell box at 512x512).
    pub const DEFAULT: Bounds = Bounds {
        share_over_1_255: 0.0002,
        over_0_1: 2,
        max_abs: f32::INFINITY,
    };

    /// No pixel over 1/255 (so nothing over 0.1 either).
    pub const EXACT: Bounds = Bounds {
        share_over_1_255: 0.0,
        over_0_1: 0,
        max_abs: 1.0 / 255.0,
    };

    /// At most `over_1_255` pixels of an image of `pixels` over 1/255, `over_0_1` over 0.1,
    /// and no error above `max_abs`.
    pub fn at_most(pixels: u32, over_1_255: u32, over_0_1: usize, max_abs: f32) -> Bounds {
        Bounds {
            share_over_1_255: over_1_255 as f64 / pixels as f64,
            over_0_1,
            max_abs,
        }
    }
}

/// The largest relative difference between the CPU's and the GPU's ray counts on the parity
/// scenes: f32 and f64 put a few shadow rays and secondary rays on different sides of an edge
/// (the most measured on these scenes is 0.0195%, the mirror chain; generated glass clouds go
/// to 0.055%, tests/gpu_properties.rs). Rays lost to llvmpipe's loop cap showed as -0.069% (a
/// glass mesh at 256x256) to -50%.
pub const MAX_RAY_DIFF: f64 = 0.0005;

/// Whether the ray counts of a generated scene agree: within 0.1%, or within three path
/// flips per light, whichever is more. Where f32 and f64 send one deep ray to different sides
/// of a silhouette, it hits or misses, and a hit brings its shadow rays, one per light (the
/// figures are in tests/gpu_properties.rs).
pub fn generated_rays_agree(cpu: u64, gpu: u64, lights: u64) -> bool {
    const MAX_RAY_DIFF: f64 = 0.001;
    const FLIPS: u64 = 3;
    let apart = cpu.abs_diff(gpu);
    apart as f64 <= MAX_RAY_DIFF * cpu as f64 || apart <= FLIPS * (1 + lights)
}

/// Asserts that the two backends traced the same rays, up to [`MAX_RAY_DIFF`].
pub fn assert_rays_agree(name: &str, cpu: u64, gpu: u64) {
    let diff = cpu.abs_diff(gpu) as f64 / cpu.max(1) as f64;
    eprintln!(
        "{name}: rays cpu {cpu} gpu {gpu} ({:+.4}%)",
        100.0 * (gpu as f64 - cpu as f64) / cpu.max(1) as f64
    );
    assert!(
        diff <= MAX_RAY_DIFF,
        "{name}: the GPU traced {gpu} rays, the CPU {cpu}: {:.4}% apart (at most {:.3}%)",
        100.0 * diff,
        100.0 * MAX_RAY_DIFF
    );
}

/// Mesa's implicit Vulkan layer `device_select` probes for a Wayland display while adapters are
/// enumerated, and without XDG_RUNTIME_DIR (CI, a headless machine) libwayland prints "error:
/// XDG_RUNTIME_DIR is invalid or not set" on stderr for every device opened. There is no display
/// to select for, so the layer is switched off (its NODEVICE_SELECT switch) as the binary does
/// (src/main.rs, quiet_headless_vulkan). Every test that opens a GPU calls this first.
pub fn quiet_headless_vulkan() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("XDG_RUNTIME_DIR").is_none()
            && std::env::var_os("NODEVICE_SELECT").is_none()
        {
            // SAFETY: the only code of a test binary that reads the environment outside std's
            // lock is the Vulkan driver, and every test opens its device after this Once
            // has completed (other threads calling it wait for it).
            #[allow(unsafe_code)]
            unsafe {
                std::env::set_var("NODEVICE_SELECT", "1");
            }
        }
    });
}

/// The GPU renderer shared by the tests of one binary; `None` only when WHITTED_SKIP_GPU=1
/// asks to skip (the caller then prints "skipped"). Without an adapter the test fails.
pub fn gpu() -> Option<&'static GpuRenderer> {
    static GPU: OnceLock<Result<GpuRenderer, String>> = OnceLock::new();
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        return None;
    }
    quiet_headless_vulkan();
    match GPU.get_or_init(|| GpuRenderer::new().map_err(|e| e.to_string())) {
        Ok(g) => Some(g),
        Err(e) => panic!(
            "no GPU adapter for the GPU tests: {e}\n(set WHITTED_SKIP_GPU=1 to skip them explicitly)"
        ),
    }
}

/// Whether the hardware traversal's tests can run on `gpu` (it has ray queries). Without them
/// the caller checks the one-line refusal instead, and this says so once for the whole run, in
/// one line naming the adapter; unless WHITTED_EXPECT_MESA names a Mesa that has them (25 and
/// later), where a lost capability fails the test (CI pins what it expects).
pub fn has_ray_queries(gpu: &GpuRenderer) -> bool {
    if gpu.has_ray_queries() {
        return true;
    }
    if let Ok(v) = std::env::var("WHITTED_EXPECT_MESA")
        && !v.starts_with("22.")
    {
        panic!(
            "WHITTED_EXPECT_MESA={v} expects ray queries, and the adapter ({}) has none",
            gpu.adapter_summary()
        );
    }
    static ONCE: std::sync::Once = std::sync::Once::new();
    // Straight to the process's stderr, which the test harness does not capture: the run
    // shows it whether or not a test fails.
    ONCE.call_once(|| {
        use std::io::Write as _;
        let _ = writeln!(
            std::io::stderr(),
            "note: the adapter ({}) has no ray queries: each hardware-traversal test checks its \
             one-line refusal instead",
            gpu.adapter_summary()
        );
    });
    false
}

/// Runs `body` with the GPU, or prints that the test was skipped on request.
pub fn with_gpu(test: &str, body: impl FnOnce(&GpuRenderer)) {
    match gpu() {
        Some(g) => body(g),
        None => eprintln!("{test}: skipped (WHITTED_SKIP_GPU=1)"),
    }
}

/// Where failure images go: `target/tmp/parity/`.
pub fn artifacts_dir() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("parity");
    let _ = std::fs::create_dir_all(&dir);
    dir
}

/// Whether `d` meets the default parity bounds ([`Bounds::DEFAULT`]); the reason when not.
pub fn parity_verdict(d: &Difference) -> Result<(), String> {
    verdict_within(d, &Bounds::DEFAULT)
}

/// Whether `d` is within `b` and has no NaN or Inf; the reason when not.
pub fn verdict_within(d: &Difference, b: &Bounds) -> Result<(), String> {
    if d.non_finite_a > 0 || d.non_finite_b > 0 {
        return Err(format!(
            "{} NaN/Inf pixels in the reference, {} on the GPU",
            d.non_finite_a, d.non_finite_b
        ));
    }
    let share = 1.0 - d.share_within_1_255();
    // The share compared as a pixel count, so that a bound set from a count holds it exactly.
    let allowed = (b.share_over_1_255 * d.pixels as f64 + 1e-9).floor() as usize;
    if d.over_1_255 > allowed {
        return Err(format!(
            "{} pixels ({:.4}%) over 1/255 (at most {allowed}, {:.4}%)",
            d.over_1_255,
            100.0 * share,
            100.0 * b.share_over_1_255
        ));
    }
    if d.over_0_1 > b.over_0_1 {
        return Err(format!(
            "{} pixels over 0.1 (at most {})",
            d.over_0_1, b.over_0_1
        ));
    }
    if d.max_abs > b.max_abs {
        return Err(format!(
            "largest error {} (at most {})",
            d.max_abs, b.max_abs
        ));
    }
    Ok(())
}

/// The bounds the built-in suite's table (whitted::parity::suite, which `whitted check` runs)
/// holds the scene `name` to, as this file's [`Bounds`] (its pixel shares as counts of its
/// image).
pub fn suite_bounds(name: &str) -> Bounds {
    let e = whitted::parity::suite::entry_named(name).unwrap_or_else(|e| panic!("{e}"));
    let s = e.scene().unwrap_or_else(|e| panic!("{e}"));
    let pixels = f64::from(s.render.width) * f64::from(s.render.height);
    let b = e.bounds;
    Bounds {
        share_over_1_255: b.max_over_1_255.unwrap_or(1.0),
        over_0_1: (b.max_over_0_1.unwrap_or(1.0) * pixels + 1e-9).floor() as usize,
        max_abs: b.max_abs.map_or(f32::INFINITY, |v| v as f32),
    }
}

/// Asserts GPU-vs-CPU parity on the built-in suite's scene `name` within the bounds its table
/// gives it, judged by the library's own verdict (what `whitted check` prints), rays
/// included; on failure writes the images.
pub fn assert_suite(gpu: &GpuRenderer, name: &str) -> Difference {
    let e = whitted::parity::suite::entry_named(name).unwrap_or_else(|e| panic!("{e}"));
    let s = e.scene().unwrap_or_else(|e| panic!("{e}"));
    let (cpu, g) = render_pair(gpu, &s, Default::default());
    let rep = whitted::metrics::error_report(&cpu.image, &g.image).expect("same size");
    report(name, &rep.difference);
    let m = whitted::parity::Measures {
        report: rep,
        cpu_rays: cpu.stats.rays,
        gpu_rays: g.stats.rays,
    };
    let v = whitted::parity::judge(&e.bounds, &m);
    if !v.pass {
        let paths = write_failure_images(name, &cpu.image, &g.image);
        panic!(
            "{name}: GPU differs from the CPU reference: {}; images: {paths:?}",
            v.describe(&m)
        );
    }
    rep.difference
}

/// Writes expected | actual | difference PNGs for `name` and returns their paths.
pub fn write_failure_images(name: &str, expected: &Image, actual: &Image) -> Vec<PathBuf> {
    let dir = artifacts_dir();
    let mut paths = Vec::new();
    let diff = difference_image(expected, actual).expect("same size");
    for (suffix, img) in [
        ("expected", expected),
        ("actual", actual),
        ("difference", &diff),
    ] {
        let p = dir.join(format!("{name}-{suffix}.png"));
        if img.save(&p).is_ok() {
            paths.push(p);
        }
    }
    paths
}

/// Renders `scene` on both backends and compares the GPU image with the reference; also the
/// rays each traced (CPU, GPU).
pub fn render_both(gpu: &GpuRenderer, scene: &Scene) -> (Image, Image, Difference, (u64, u64)) {
    let (cpu, g) = render_pair(gpu, scene, Default::default());
    let d = difference(&cpu.image, &g.image).expect("same size");
    (cpu.image, g.image, d, (cpu.stats.rays, g.stats.rays))
}

/// The CPU's and the GPU's renders of `scene`, the GPU with the shader variant `choice`.
pub fn render_pair(gpu: &GpuRenderer, scene: &Scene, choice: ShaderChoice) -> (Render, Render) {
    let both = |backend: Backend| backend.render(scene, &|_, _| {});
    let cpu = both(Backend::Cpu).expect("CPU render");
    let g = both(Backend::Gpu(gpu, choice)).expect("GPU render");
    (cpu, g)
}

/// Asserts GPU-vs-CPU parity on `scene`, images within `bounds` and ray counts, printing the
/// figures; on failure writes the images.
pub fn assert_parity_within(
    gpu: &GpuRenderer,
    name: &str,
    scene: &Scene,
    bounds: Bounds,
) -> Difference {
    let (expected, actual, d, (cpu_rays, gpu_rays)) = render_both(gpu, scene);
    report(name, &d);
    assert_rays_agree(name, cpu_rays, gpu_rays);
    if let Err(why) = verdict_within(&d, &bounds) {
        let paths = write_failure_images(name, &expected, &actual);
        panic!("{name}: GPU differs from the CPU reference: {why}; images: {paths:?}");
    }
    d
}

pub fn report(name: &str, d: &Difference) {
    eprintln!(
        "{name}: {} px, {} over 1/255 ({:.4}%), {} over 0.1, max {:.5}, rmse {:.6}",
        d.pixels,
        d.over_1_255,
        100.0 * (1.0 - d.share_within_1_255()),
        d.over_0_1,
        d.max_abs,
        d.rmse
    );
}

/// A scene file of tests/scenes/.
pub fn scene(rel: &str) -> Scene {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/").to_string() + rel;
    Scene::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// Pixels whose bits differ in any channel.
pub fn differing_pixels(a: &Image, b: &Image) -> usize {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let bits = |p: &[f32; 3]| p.map(f32::to_bits);
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, q)| bits(p) != bits(q))
        .count()
}
