//! The commands of the `whitted` command line, one file each, and what they share: how the
//! scene reaches the GPU, the flags that override a scene's `[render]` table, loading a scene
//! with its memory checks, the summary of a render's time and the progress bar.

use anyhow::Result;
use clap::{Args, ValueEnum};

use whitted::Work;
use whitted::gpu::ShaderChoice;
use whitted::scene::limits;
use whitted::{Accel, Numerics, RayOffset, Scene, SphereFormula};

mod adapters;
mod bench;
mod check;
mod compare;
mod progress;
mod render;
mod stitch;

pub(crate) use adapters::{AdaptersArgs, adapters};
pub(crate) use bench::{BenchArgs, bench};
pub(crate) use check::{CheckArgs, check};
pub(crate) use compare::{CompareArgs, compare};
use progress::Progress;
pub(crate) use progress::{QUIET, check_environment};
pub(crate) use render::{RenderArgs, render};
pub(crate) use stitch::{StitchArgs, stitch};

/// How the scene reaches the GPU.
#[derive(Args)]
struct ShaderArgs {
    /// The shader variant: `baked` writes a small scene's primitives into the shader as
    /// constants (fastest on lavapipe, one compile per scene), `specialised` keeps them in
    /// storage buffers with only the code the scene needs, `generic` is one shader for every
    /// scene; `auto` bakes scenes of at most 64 primitives and specialises the rest.
    #[arg(long, value_enum, default_value_t = ShaderArg::Auto)]
    shader: ShaderArg,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ShaderArg {
    Auto,
    Generic,
    Specialised,
    Baked,
}

impl ShaderArgs {
    /// Whether `--shader` chose other than its default.
    fn given(&self) -> bool {
        self.shader != ShaderArg::Auto
    }

    fn choice(&self) -> ShaderChoice {
        match self.shader {
            ShaderArg::Auto => ShaderChoice::Auto,
            ShaderArg::Generic => ShaderChoice::Generic,
            ShaderArg::Specialised => ShaderChoice::Specialised,
            ShaderArg::Baked => ShaderChoice::Baked,
        }
    }
}

/// Flags that override the scene file's `[render]` table.
#[derive(Args)]
struct Overrides {
    /// Image width in pixels.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DIMENSION as i64))]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DIMENSION as i64))]
    height: Option<u32>,
    /// Rays per pixel (1 = through the pixel centre; more = stratified, the same on both backends).
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SAMPLES as i64))]
    samples: Option<u32>,
    /// Secondary (mirror / refraction) rays allowed along one camera path.
    #[arg(long, allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(0..=limits::MAX_DEPTH as i64))]
    max_depth: Option<u32>,
    /// Adaptive tree depth: a secondary ray whose weight (the product of the tints and Fresnel
    /// factors along its path, largest RGB magnitude) is below this is not traced; 0 = off.
    #[arg(long, value_name = "W", value_parser = parse_min_weight)]
    min_weight: Option<f64>,
    /// Adaptive supersampling: each pixel takes its corner samples and a square whose corners'
    /// 8-bit codes differ by more than T in some channel is split into four (T in (0, 1],
    /// written as a number or a fraction such as 1/64; 0 = off, `--samples` then applies).
    #[arg(long, value_name = "T", allow_negative_numbers = true, value_parser = parse_adaptive)]
    adaptive: Option<f64>,
    /// How many times an adaptive pixel may be split (1..=4; default 2).
    #[arg(long, value_name = "D", allow_negative_numbers = true, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_ADAPTIVE_DEPTH as i64))]
    adaptive_depth: Option<u32>,
    /// Ray-sphere solver, for measurements: the stable default or the textbook formula.
    #[arg(long, value_enum, default_value_t = SphereArg::Stable)]
    sphere_formula: SphereArg,
    /// Self-intersection guard, for measurements: `scaled` (the default, proportional to the
    /// hit point's magnitude) or a fixed distance such as 1e-4.
    #[arg(long, default_value = "scaled", value_parser = parse_offset)]
    ray_offset: RayOffset,
    /// The GPU's traversal: `auto` (ray queries on an adapter that has them, is not a CPU
    /// and has no loop cap, else software), `software` (the shader's own BVH) or `hardware`
    /// (ray queries; an error where the adapter has none). Overrides the scene's
    /// `[render] accel`.
    #[arg(long, value_enum)]
    accel: Option<AccelArg>,
}

impl Overrides {
    /// The flags given (or, for those with a default, given other than it), by name.
    fn given(&self) -> Vec<&'static str> {
        let options = [
            ("--width", self.width.is_some()),
            ("--height", self.height.is_some()),
            ("--samples", self.samples.is_some()),
            ("--max-depth", self.max_depth.is_some()),
            ("--min-weight", self.min_weight.is_some()),
            ("--adaptive", self.adaptive.is_some()),
            ("--adaptive-depth", self.adaptive_depth.is_some()),
            ("--sphere-formula", self.sphere_formula != SphereArg::Stable),
            ("--ray-offset", self.ray_offset != RayOffset::Scaled),
            ("--accel", self.accel.is_some()),
        ];
        (options.into_iter()).filter(|o| o.1).map(|o| o.0).collect()
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub(crate) enum AccelArg {
    /// Hardware where it is expected to pay (never on a CPU adapter such as lavapipe), else
    /// software.
    Auto,
    /// The shader's own BVH traversal.
    Software,
    /// The adapter's ray queries and acceleration structures.
    Hardware,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SphereArg {
    /// Haines et al., Ray Tracing Gems ch. 7.
    Stable,
    /// (-b +- sqrt(b^2 - 4ac)) / 2a.
    Naive,
}

impl From<AccelArg> for Accel {
    fn from(a: AccelArg) -> Accel {
        match a {
            AccelArg::Auto => Accel::Auto,
            AccelArg::Software => Accel::Software,
            AccelArg::Hardware => Accel::Hardware,
        }
    }
}

fn parse_min_weight(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(w)
            if w == 0.0
                || (w.is_finite()
                    && (f32::MIN_POSITIVE as f64..=limits::MAX_RADIOMETRIC).contains(&w)) =>
        {
            Ok(w)
        }
        _ => Err(format!(
            "expected 0 (off) or a weight from {:e} to {:e}, got `{s}`",
            f32::MIN_POSITIVE,
            limits::MAX_RADIOMETRIC
        )),
    }
}

/// `--adaptive T`: a number or a fraction `A/B` in [0, 1].
fn parse_adaptive(s: &str) -> Result<f64, String> {
    let value = match s.split_once('/') {
        Some((a, b)) => a
            .trim()
            .parse::<f64>()
            .ok()
            .zip(b.trim().parse::<f64>().ok())
            .map(|(a, b)| a / b),
        None => s.trim().parse::<f64>().ok(),
    };
    match value {
        Some(t) if t.is_finite() && (0.0..=1.0).contains(&t) => Ok(t),
        _ => Err(format!(
            "expected 0 (off) or a threshold in (0, 1] such as 0.02 or 1/64, got `{s}`"
        )),
    }
}

/// A threshold of `compare`: a finite number (NaN never passes a comparison, and an infinite
/// bound is no bound).
fn parse_finite(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(x) if x.is_finite() => Ok(x),
        _ => Err(format!("expected a finite number, got `{s}`")),
    }
}

fn parse_offset(s: &str) -> Result<RayOffset, String> {
    if s == "scaled" {
        return Ok(RayOffset::Scaled);
    }
    match s.parse::<f64>() {
        // The shader takes the distance as an f32 constant.
        Ok(e) if e.is_finite() && e >= 0.0 && e <= f32::MAX as f64 => Ok(RayOffset::Fixed(e)),
        _ => Err(format!(
            "expected `scaled` or a distance from 0 to {:e}, got `{s}`",
            f32::MAX
        )),
    }
}

/// `--region X,Y,W,H`: four whole numbers; whether it fits the image is checked against each
/// scene's size ([`whitted::Region::check`]).
fn parse_region(s: &str) -> Result<whitted::Region, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let numbers: Option<Vec<u32>> = parts.iter().map(|p| p.parse::<u32>().ok()).collect();
    match numbers.as_deref() {
        Some(&[x, y, width, height]) if parts.len() == 4 => {
            let region = whitted::Region {
                x,
                y,
                width,
                height,
            };
            if width == 0 || height == 0 {
                return Err(format!("`{s}` is empty: W and H must be at least 1"));
            }
            Ok(region)
        }
        _ => Err(format!(
            "expected X,Y,W,H (four whole numbers from 0 to {}, e.g. 0,0,32,32), got `{s}`",
            u32::MAX
        )),
    }
}

/// Refuses, before allocating anything, a render that would need more memory than there is.
fn check_memory(scene: &Scene, work: Work) -> Result<()> {
    let what = format!(
        "a {}x{} render of this scene",
        scene.render.width, scene.render.height
    );
    Ok(whitted::memory::check(&what, work.memory_estimate(scene))?)
}

/// Refuses, before reading it, a scene file whose parsing would need more memory than there is
/// (a file that is not there or not regular is left to the loader to report).
fn check_parse_memory(spec: &str) -> Result<()> {
    if whitted::scene::BUILTIN_NAMES.contains(&spec) {
        return Ok(());
    }
    let Ok(meta) = std::fs::metadata(spec) else {
        return Ok(());
    };
    if !meta.is_file() {
        return Ok(());
    }
    let what = format!(
        "{}: reading this {:.0} MB scene file (a large mesh is lighter as an OBJ file)",
        whitted::escape(spec, 200),
        meta.len() as f64 / 1e6
    );
    // (A file that cannot be read here is left to the loader, which says why.)
    let estimate = Scene::parse_memory_estimate_of(std::path::Path::new(spec))
        .unwrap_or_else(|_| Scene::parse_memory_estimate(meta.len()));
    Ok(whitted::memory::check(&what, estimate)?)
}

fn load(spec: &str, overrides: &Overrides, work: Work) -> Result<Scene> {
    check_parse_memory(spec)?;
    let mut scene = Scene::open(spec)?;
    let r = &mut scene.render;
    r.width = overrides.width.unwrap_or(r.width);
    r.height = overrides.height.unwrap_or(r.height);
    r.samples = overrides.samples.unwrap_or(r.samples);
    r.max_depth = overrides.max_depth.unwrap_or(r.max_depth);
    r.min_weight = overrides.min_weight.unwrap_or(r.min_weight);
    r.adaptive = overrides.adaptive.unwrap_or(r.adaptive);
    r.adaptive_depth = overrides.adaptive_depth.unwrap_or(r.adaptive_depth);
    r.accel = overrides.accel.map_or(r.accel, Accel::from);
    r.numerics = Numerics {
        sphere: match overrides.sphere_formula {
            SphereArg::Stable => SphereFormula::Stable,
            SphereArg::Naive => SphereFormula::Naive,
        },
        offset: overrides.ray_offset,
        camera_relative: true,
    };
    check_memory(&scene, work)?;
    if let Some(d) = overrides.adaptive_depth
        && scene.render.adaptive == 0.0
    {
        tell!(
            "note: --adaptive-depth {d} applies to adaptive sampling, which this render does not \
             use (give --adaptive T, or `adaptive` in [render])"
        );
    }
    if whitted::scene::BUILTIN_NAMES.contains(&spec) && std::path::Path::new(spec).exists() {
        tell!(
            "warning: `{spec}` is the built-in scene, not the file or folder of that name here \
             (write ./{spec} for that)"
        );
    }
    for w in scene.warnings() {
        tell!(
            "warning: {}: {}",
            whitted::escape(spec, 200),
            whitted::escape(&w, 500)
        );
    }
    Ok(scene)
}

/// A measure (`given` false: six decimals) or a threshold as given (its shortest form) for a
/// line; outside the range such figures have, the shortest exponent form that reads back as
/// the same number (round three: a threshold of 1e300 was printed in 301 digits).
pub(crate) fn number(v: f64, given: bool) -> String {
    match (
        v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()),
        given,
    ) {
        (true, false) => format!("{v:.6}"),
        (true, true) => format!("{v}"),
        (false, _) => format!("{v:e}"),
    }
}

/// The rows of the measures of `rep` alone: how two images differ (`non_finite` names the row
/// of their NaN/Inf counts).
pub(crate) fn table_of_images(
    rep: &whitted::metrics::ErrorReport,
    non_finite: &'static str,
) -> Vec<(&'static str, String)> {
    let d = &rep.difference;
    let share = |n: usize| 100.0 * n as f64 / d.pixels.max(1) as f64;
    // Over the pixels finite on both sides: where none is, there is no such figure (round
    // three: an all-NaN image read "max abs error 0.000000").
    let none = d.non_finite_a == d.pixels || d.non_finite_b == d.pixels;
    let some = d.non_finite_a + d.non_finite_b > 0;
    let finite = |v: String, partly: &str| match (none, some) {
        (true, _) => "NaN (no pixel is finite in both images)".to_string(),
        (false, true) => format!("{v} ({partly})"),
        (false, false) => v,
    };
    vec![
        (
            "max abs error",
            finite(
                format!("{:.6}", d.max_abs),
                "over the pixels finite in both images",
            ),
        ),
        (
            "RMSE",
            finite(format!("{:.6}", d.rmse), "NaN/Inf pixels counted as 0"),
        ),
        (
            "PSNR",
            finite(format!("{:.2} dB", rep.psnr), "NaN/Inf pixels counted as 0"),
        ),
        ("mean FLIP", format!("{:.6}", rep.flip_mean)),
        ("99th percentile error", format!("{:.6}", rep.p99)),
        ("99.9th percentile error", format!("{:.6}", rep.p999)),
        (
            "pixels over 1/255",
            format!(
                "{} of {} ({:.4}%)",
                d.over_1_255,
                d.pixels,
                share(d.over_1_255)
            ),
        ),
        (
            "pixels over 0.1",
            format!("{} ({:.4}%)", d.over_0_1, share(d.over_0_1)),
        ),
        (
            non_finite,
            format!("{} / {}", d.non_finite_a, d.non_finite_b),
        ),
    ]
}

/// A render's time, rays and speed, as `render` and `compare` print them: "0.110 s (shader
/// compile 0.016 s), 586064 rays, 6.25 Mrays/s".
fn timing(stats: &whitted::RenderStats, gpu: bool) -> String {
    let adaptive = match &stats.adaptive {
        Some(a) => format!(", {}", a.words(stats.rays)),
        None => String::new(),
    };
    format!(
        "{:.3} s{}, {} rays, {:.2} Mrays/s{adaptive}",
        stats.elapsed.as_secs_f64(),
        time_parts(stats, gpu),
        stats.rays,
        stats.mrays_per_s()
    )
}

/// The parts of a render's time that are not tracing, for the summary line: shader compilation
/// (GPU) and the scene's preparation (BVH, packing) when it is noticeable.
fn time_parts(stats: &whitted::RenderStats, gpu: bool) -> String {
    let mut parts = Vec::new();
    if gpu {
        parts.push(format!(
            "shader compile {:.3} s, of which driver {:.3} s",
            stats.setup.as_secs_f64(),
            stats.driver_compile.as_secs_f64()
        ));
        parts.push(format!("{} traversal", stats.traversal.name()));
    }
    if stats.build.as_secs_f64() >= 0.0005 {
        parts.push(format!("scene build {:.3} s", stats.build.as_secs_f64()));
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(" ({})", parts.join(", "))
    }
}

/// How the driver's shader cache stands for `whitted bench`'s first renders (main's
/// cold_driver_cache): off, so that they are cold, or what the user chose.
fn driver_cache() -> String {
    match (
        std::env::var("MESA_SHADER_CACHE_DISABLE"),
        std::env::var_os("MESA_SHADER_CACHE_DIR"),
    ) {
        (Ok(v), _) if v == "true" || v == "1" => {
            "driver cache off (Mesa): first renders cold".into()
        }
        (_, Some(dir)) => format!(
            "driver cache MESA_SHADER_CACHE_DIR={}: first renders cold only if it is empty",
            dir.to_string_lossy()
        ),
        _ => "driver cache as the driver keeps it".into(),
    }
}

/// The GPU renderer, with the fault WHITTED_FAULT asks the tests to inject.
fn open_gpu(adapter: &AdapterArgs) -> Result<whitted::GpuRenderer> {
    let fault = whitted::gpu::Fault::from_env()?;
    let gpu = whitted::GpuRenderer::open(&adapter.choice())?.with_fault(fault);
    if let Some(w) = gpu.fallback() {
        tell!("{w}");
    }
    Ok(gpu)
}

/// Which GPU adapter a command opens (`whitted adapters` lists them).
#[derive(Args, Clone, Default)]
pub(crate) struct AdapterArgs {
    /// The GPU adapter to use: its index in `whitted adapters`, or a piece of its name (case
    /// does not matter). Default: WGPU_ADAPTER_NAME, else the adapter wgpu prefers.
    #[arg(long, value_name = "NAME|INDEX")]
    adapter: Option<String>,
    /// The graphics APIs to look on: vulkan, gl, metal, dx12 (several with commas). Default:
    /// WGPU_BACKEND, else every API, with a warning when no Vulkan adapter is found and
    /// another API is used instead. An API named that has no adapter is an error.
    #[arg(long, value_name = "API", value_parser = parse_api)]
    api: Option<(wgpu::Backends, String)>,
}

impl AdapterArgs {
    pub(crate) fn choice(&self) -> whitted::gpu::AdapterChoice {
        whitted::gpu::AdapterChoice {
            adapter: self.adapter.clone(),
            api: self.api.clone(),
        }
    }
}

fn parse_api(s: &str) -> Result<(wgpu::Backends, String), String> {
    whitted::gpu::parse_api(s).map(|b| (b, s.to_string()))
}
