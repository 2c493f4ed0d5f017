//! The commands of the `whitted` command line, one file each, and what they share: how the
//! scene reaches the GPU, the flags that override a scene's `[render]` table, loading a scene
//! with its memory checks, the summary of a render's time and the progress bar.

use std::io::IsTerminal;
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use whitted::Work;
use whitted::gpu::ShaderChoice;
use whitted::scene::limits;
use whitted::{Accel, Numerics, RayOffset, Scene, SphereFormula};

mod bench;
mod compare;
mod render;
mod stitch;

pub(crate) use bench::{BenchArgs, bench};
pub(crate) use compare::{CompareArgs, compare};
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

/// `--quiet`: no progress on stderr ([`Progress`]).
pub(crate) static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// How often a render whose stderr is not a terminal prints a progress line, and after how
/// long the first: a log of a long render shows it is alive and how far it is. The
/// environment's WHITTED_PROGRESS_SECONDS replaces it (the tests print them sooner).
fn progress_line_every() -> Duration {
    std::env::var("WHITTED_PROGRESS_SECONDS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0 && *s < 1e9)
        .map_or(Duration::from_secs(10), Duration::from_secs_f64)
}

/// Progress on stderr, unless `--quiet`: on a terminal a bar that appears only once the work
/// has taken about a second; otherwise (a log file, a pipe) a plain line every
/// [`progress_line_every`] of a long render, with the share done, the elapsed time and an
/// estimate of the time left.
struct Progress {
    bar: ProgressBar,
    start: Instant,
    show: Once,
    terminal: bool,
    /// The scenes of a batch's bar ([`Progress::batch`]).
    scenes: Option<usize>,
    /// When the last plain line was printed (or the work began).
    last_line: std::sync::Mutex<Instant>,
    /// How often a plain line is printed.
    every: Duration,
}

impl Progress {
    fn new() -> Progress {
        Progress::with_template("{bar:40} {percent:>3}% of the samples, {eta} left")
    }

    /// A bar over a batch of `scenes` scenes ([`Progress::set_in_batch`]).
    fn batch(scenes: usize) -> Progress {
        let mut p = Progress::with_template(&format!(
            "{{bar:40}} {{percent:>3}}% of {scenes} scenes, {{eta}} left"
        ));
        p.scenes = Some(scenes);
        p
    }

    /// Moves a batch's bar to `done` of `total` camera samples of its scene `index` of
    /// `scenes`: each scene is an equal share of the bar (the next scene's size is not known
    /// before it is loaded, and loading them all first would hold every one in memory).
    fn set_in_batch(&self, index: usize, scenes: usize, done: u64, total: u64) {
        const SHARE: u64 = 1 << 20;
        let part = (done as u128 * SHARE as u128 / total.max(1) as u128) as u64;
        self.set(
            index as u64 * SHARE + part.min(SHARE),
            scenes as u64 * SHARE,
        );
    }

    fn with_template(template: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        let start = Instant::now();
        Progress {
            bar,
            start,
            show: Once::new(),
            terminal: std::io::stderr().is_terminal(),
            scenes: None,
            last_line: std::sync::Mutex::new(start),
            every: progress_line_every(),
        }
    }

    /// Moves the bar to `done` of `total` camera samples (from any thread).
    fn set(&self, done: u64, total: u64) {
        if QUIET.load(std::sync::atomic::Ordering::Relaxed) {
            return;
        }
        let elapsed = self.start.elapsed();
        if !self.terminal {
            self.line(done, total, elapsed);
        } else if elapsed > Duration::from_secs(1) {
            self.show
                .call_once(|| self.bar.set_draw_target(ProgressDrawTarget::stderr()));
        }
        if self.bar.length() != Some(total) {
            self.bar.set_length(total);
        }
        self.bar.set_position(done);
    }
}

impl Progress {
    /// The plain progress line of a stderr that is not a terminal, when it is due.
    fn line(&self, done: u64, total: u64, elapsed: Duration) {
        let Ok(mut last) = self.last_line.try_lock() else {
            return;
        };
        if last.elapsed() < self.every || done >= total {
            return;
        }
        *last = Instant::now();
        let share = done as f64 / total.max(1) as f64;
        let left = if share > 0.0 {
            format!(
                ", about {:.0} s left",
                elapsed.as_secs_f64() * (1.0 - share) / share
            )
        } else {
            String::new()
        };
        let of = match self.scenes {
            Some(n) => format!("of {n} scenes"),
            None => format!("of the samples ({done} of {total})"),
        };
        tell!(
            "progress: {:.0}% {of}, {:.0} s elapsed{left}",
            100.0 * share,
            elapsed.as_secs_f64()
        );
    }

    /// Runs `f` (which prints) with the bar out of the way.
    fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.bar.suspend(f)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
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
fn open_gpu() -> Result<whitted::GpuRenderer> {
    let fault = whitted::gpu::Fault::from_env()?;
    Ok(whitted::GpuRenderer::new()?.with_fault(fault))
}
