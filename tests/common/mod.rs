//! Shared test helpers: the one GPU of a test binary (or a loud failure without one), and the
//! CPU-vs-GPU parity check with its thresholds and failure images.
#![allow(dead_code)] // each test binary uses its own subset

/// Running the real binary on hostile inputs: a bounded wait and the one-line failure contract.
pub mod binary;
/// The pixels on a box's corner edges, and acne measures there.
pub mod edges;
/// The hard scenes: each backend's image, both against an expected one, a closed-form renderer.
pub mod hard;

use std::path::PathBuf;
use std::sync::OnceLock;

use whitted::gpu::ShaderChoice;
use whitted::image::{Difference, difference, difference_image};
use whitted::{Backend, GpuRenderer, Image, Render, Scene};

/// Share of pixels that must be within 1/255 of the CPU reference on every channel. Set on
/// llvmpipe (LLVM 15.0.6, 256 bits), Mesa 22.3.6, Vulkan, wgpu 30: the rest are the discrete
/// flips where f32 and f64 round to different sides of a silhouette, a shadow edge or a
/// total-internal-reflection boundary.
pub const MIN_SHARE_WITHIN_1_255: f64 = 0.999;

/// The largest relative difference between the CPU's and the GPU's ray counts on the parity
/// scenes: f32 and f64 put a few shadow rays and secondary rays on different sides of an edge
/// (the most measured on these scenes is 0.0195%, the mirror chain; generated glass clouds go
/// to 0.055%, tests/gpu_properties.rs). Rays lost to llvmpipe's loop cap showed as -0.069% (a
/// glass mesh at 256x256) to -50%.
pub const MAX_RAY_DIFF: f64 = 0.0005;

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

/// Whether `d` meets the parity thresholds; the reason when not.
pub fn parity_verdict(d: &Difference) -> Result<(), String> {
    if d.non_finite_a > 0 || d.non_finite_b > 0 {
        return Err(format!(
            "{} NaN/Inf pixels in the reference, {} on the GPU",
            d.non_finite_a, d.non_finite_b
        ));
    }
    if d.share_within_1_255() < MIN_SHARE_WITHIN_1_255 {
        return Err(format!(
            "only {:.4}% of pixels within 1/255 (need {:.1}%)",
            100.0 * d.share_within_1_255(),
            100.0 * MIN_SHARE_WITHIN_1_255
        ));
    }
    Ok(())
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

/// Asserts GPU-vs-CPU parity on `scene`, images and ray counts, printing the figures; on
/// failure writes the images.
pub fn assert_parity(gpu: &GpuRenderer, name: &str, scene: &Scene) -> Difference {
    let (expected, actual, d, (cpu_rays, gpu_rays)) = render_both(gpu, scene);
    report(name, &d);
    assert_rays_agree(name, cpu_rays, gpu_rays);
    if let Err(why) = parity_verdict(&d) {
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
