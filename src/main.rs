//! The `whitted` command line: render a scene to PNG or EXR on the GPU or the CPU reference,
//! and compare the two.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use whitted::gpu::ShaderChoice;
use whitted::scene::Work;
use whitted::scene::limits;
use whitted::{GpuRenderer, Numerics, RayOffset, Scene, SphereFormula, cpu};

/// Recursive (Whitted-style) ray tracing on the GPU, checked against a CPU reference.
///
/// SCENE is a path to a .toml scene file (format: README.md) or the name of a built-in scene
/// (`cornell`, the default: a matte Cornell box with a mirror sphere and a glass sphere).
#[derive(Parser)]
#[command(
    name = "whitted",
    version,
    about,
    long_about,
    after_long_help = "Environment:\n  \
    WHITTED_MAX_RAYS     the most rays a render may trace (a count such as 5e11; 0: no limit; \
    default 1e11); a render estimated past it is refused at once\n  \
    WHITTED_MAX_MEMORY   the memory a render may plan to use (bytes, or with K, M or G; default: \
    what the kernel reports as available)\n  \
    WGPU_BACKEND         which wgpu backend the GPU backend uses (vulkan, gl)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG (8-bit, clamped, no gamma) or EXR (linear 32-bit float) file.
    Render(RenderArgs),
    /// Render a scene on the GPU and on the CPU reference and print how far apart they are.
    ///
    /// The table gives the largest channel error, RMSE, PSNR, mean FLIP, the 99th and 99.9th
    /// percentile of the per-pixel error, the pixels over 1/255 and over 0.1, NaN/Inf counts
    /// and each backend's time. With a --max-... or --min-psnr threshold the exit status is 3
    /// when a measure misses it (1 is kept for errors), so scripts and CI can use it.
    Compare(CompareArgs),
    /// Measure speed against error: every configuration timed (a warm-up, then the median of
    /// --runs renders; compile time apart) and measured against a converged f64 CPU reference.
    ///
    /// Families: samples per pixel 1, 4, 16, 64 (against 1024), max_depth 1, 2, 3, 5, 8
    /// (against 64), min_weight 0, 1/1024, 1/255, 1/64 at depth 8 or more (against
    /// min_weight 0), GPU f32 against CPU f64, the generic / specialised / baked shader
    /// variants, and on the Cornell box (and the box moved by 1e5) robust numerics against the
    /// naive sphere formula, fixed epsilons and world-space f32 coordinates. Prints a table
    /// and writes it as CSV, and an error-against-time plot as PNG or SVG.
    Bench(BenchArgs),
}

#[derive(Args)]
struct BenchArgs {
    /// Scene files or built-in names; default: cornell, tir_dense, grazing_plane.
    scenes: Vec<String>,
    /// Width of every render.
    #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(1..=4096))]
    width: u32,
    /// Height of every render (160x135 keeps width - height odd, so that no pixel centre lies
    /// exactly on an edge of the Cornell box, where two walls tie).
    #[arg(long, default_value_t = 135, value_parser = clap::value_parser!(u32).range(1..=4096))]
    height: u32,
    /// Timed renders per configuration, after one warm-up.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=100))]
    runs: u64,
    /// Samples per pixel of the converged reference for the sample-count family.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SAMPLES as i64))]
    reference_samples: u32,
    /// Where to write the table as CSV.
    #[arg(long, default_value = "bench.csv")]
    csv: PathBuf,
    /// Where to write the error-against-time plot: SVG when the name ends in .svg, else PNG.
    #[arg(long, default_value = "bench.png")]
    plot: PathBuf,
    /// Instead of the families: the scaling run, a mesh of about 1e3, 1e4, 1e5 and 1e6
    /// triangles (at --width x --height, e.g. 512 x 512) with BVH build time, GPU and CPU
    /// render time and GPU memory per triangle, written to --csv.
    #[arg(long, conflicts_with = "meshes")]
    scaling: bool,
    /// Instead of the families: meshes with the statistics of real models (a bumpy sphere of 2e4
    /// and 8e4 triangles, a torus knot of 1e4 and 1e5, 1e4 slivers, a dense cluster of 1e4) in
    /// the Cornell box, diffuse, mirror and glass: BVH build, GPU memory and loop budget per
    /// ray, GPU and CPU render time and their image difference, written to --csv.
    #[arg(long)]
    meshes: bool,
    /// With --meshes: also write each scene into a folder of this one (an OBJ file per
    /// material and scene.json), for another renderer to render the same scenes
    /// (tests/peers/mitsuba_whitted.py).
    #[arg(long, value_name = "DIR", requires = "meshes")]
    export: Option<PathBuf>,
}

#[derive(Args)]
struct CompareArgs {
    /// Scene file (.toml) or built-in scene name.
    #[arg(default_value = "cornell")]
    scene: String,
    /// Write a PNG sheet: CPU image | GPU image | heat map of the per-pixel error (log scale,
    /// black <= 1e-4, then blue, green, yellow, red at 1; magenta for NaN/Inf) with a legend.
    #[arg(long, value_name = "DIFF.png")]
    diff: Option<PathBuf>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    shader: ShaderArgs,
    /// Fail (exit 3) if the largest channel error exceeds this.
    #[arg(long, value_name = "X", value_parser = parse_finite)]
    max_abs: Option<f64>,
    /// Fail if the RMSE exceeds this.
    #[arg(long, value_name = "X", value_parser = parse_finite)]
    max_rmse: Option<f64>,
    /// Fail if the PSNR (dB) is below this.
    #[arg(long, value_name = "DB", value_parser = parse_finite)]
    min_psnr: Option<f64>,
    /// Fail if the mean FLIP error exceeds this.
    #[arg(long, value_name = "X", value_parser = parse_finite)]
    max_flip: Option<f64>,
    /// Fail if the share of pixels (0..1) with a channel over 1/255 exceeds this.
    #[arg(long, value_name = "SHARE", value_parser = parse_finite)]
    max_over_1_255: Option<f64>,
    /// Fail if the share of pixels (0..1) with a channel over 0.1 exceeds this.
    #[arg(long, value_name = "SHARE", value_parser = parse_finite)]
    max_over_0_1: Option<f64>,
    /// Fail if the two backends' ray counts differ by more than this share of the CPU's. Both
    /// trace the same ray trees; f32 and f64 put a few rays on different sides of an edge (at
    /// most 0.055% measured, a cloud of 74 glass spheres at depth 8; with many lights one such
    /// ray brings a shadow ray per light: raise this there). Rays lost to a driver's loop limit
    /// are caught by the GPU's own check, which fails the render.
    #[arg(long, value_name = "SHARE", default_value_t = 0.001, value_parser = parse_finite)]
    max_ray_diff: f64,
}

#[derive(Args)]
struct RenderArgs {
    /// Scene file (.toml) or built-in scene name.
    #[arg(default_value = "cornell")]
    scene: String,
    /// Output file; the extension (.png or .exr) picks the format. Written whole or not at all.
    #[arg(short, long, default_value = "render.png")]
    output: PathBuf,
    /// Which renderer: the WGSL compute shader, or the f64 CPU reference.
    #[arg(long, value_enum, default_value_t = Backend::Gpu)]
    backend: Backend,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    shader: ShaderArgs,
}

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
    /// Ray-sphere solver, for measurements: the stable default or the textbook formula.
    #[arg(long, value_enum, default_value_t = SphereArg::Stable)]
    sphere_formula: SphereArg,
    /// Self-intersection guard, for measurements: `scaled` (the default, proportional to the
    /// hit point's magnitude) or a fixed distance such as 1e-4.
    #[arg(long, default_value = "scaled", value_parser = parse_offset)]
    ray_offset: RayOffset,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum SphereArg {
    /// Haines et al., Ray Tracing Gems ch. 7.
    Stable,
    /// (-b +- sqrt(b^2 - 4ac)) / 2a.
    Naive,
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

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The WGSL compute shader through wgpu.
    Gpu,
    /// The f64 reference renderer on all CPU cores.
    Cpu,
}

/// Prints a line on standard output without panicking: when the reader has gone (a closed
/// pipe: `whitted ... | head -1`) nothing more is printed and the work goes on quietly, so
/// that its files are written and its exit status (compare's thresholds) is still the real
/// one; another failure (a full device) ends it with one line on standard error and status 1.
macro_rules! say {
    ($($arg:tt)*) => {
        say_line(format_args!($($arg)*))
    };
}

/// Prints a line on standard error, ignoring failure (there is nowhere left to report it).
macro_rules! tell {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

static STDOUT_GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn say_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    use std::sync::atomic::Ordering;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            STDOUT_GONE.store(true, Ordering::Relaxed);
            return;
        }
        tell!("error: writing to standard output: {e}");
        std::process::exit(1);
    }
}

/// A failed allocation is one line and exit status 1, not an abort ([`whitted::oom`]).
#[global_allocator]
static ALLOCATOR: whitted::oom::OneLine = whitted::oom::OneLine;

fn main() -> ExitCode {
    quiet_headless_vulkan();
    // Ctrl-C or SIGTERM: no temporary output file is left behind.
    let _ = ctrlc::set_handler(|| {
        whitted::fsio::remove_pending();
        tell!("interrupted: no output was written");
        std::process::exit(130);
    });
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print as usual.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // A usage error in one line (the contract is one line on stderr): its first line,
        // with clap's tip and list of possible values where it gives them, and the help of
        // the subcommand it is about.
        Err(e) => {
            tell!("{}", usage_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };

    let result = match cli.command {
        Command::Render(args) => render(args).map(|()| ExitCode::SUCCESS),
        Command::Compare(args) => compare(args),
        Command::Bench(args) => bench(args).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            // One line: the chain of causes joined, skipping a cause that an outer message
            // already quotes (the library's errors include their source in their text).
            let mut msg = String::new();
            for c in e.chain() {
                let c = c.to_string();
                if msg.contains(&c) {
                    continue;
                }
                if !msg.is_empty() {
                    msg.push_str(": ");
                }
                msg.push_str(&c);
            }
            // Escaped: names from a scene may hold terminal escapes; one line of at most
            // 2,000 characters.
            tell!("error: {}", whitted::escape(&msg.replace('\n', " "), 2000));
            ExitCode::FAILURE
        }
    }
}

/// clap's usage error `text` (several lines) as one line: the error, its `tip:` and
/// `[possible values: ...]` lines, and where to look (`whitted render --help`).
fn usage_line(text: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for line in text.lines().map(str::trim) {
        let first = parts.is_empty() && !line.is_empty();
        if first || line.starts_with("tip:") || line.starts_with("[possible values:") {
            parts.push(line);
        }
    }
    if parts.is_empty() {
        parts.push("error: invalid arguments");
    }
    let sub = std::env::args()
        .nth(1)
        .filter(|a| ["render", "compare", "bench"].contains(&a.as_str()));
    let help = match sub {
        Some(s) => format!("whitted {s} --help"),
        None => "whitted --help".to_string(),
    };
    format!("{} (see {help})", parts.join("; "))
}

/// Mesa's implicit Vulkan layer `device_select` probes for a Wayland display while adapters are
/// enumerated; without XDG_RUNTIME_DIR (a headless machine, CI) that probe can only fail, and
/// libwayland prints "error: XDG_RUNTIME_DIR is invalid" twice on stderr, which would break the
/// one-line error contract. There the layer has no display to choose for, so it is switched
/// off (its documented NODEVICE_SELECT switch), unless the user has set that variable.
fn quiet_headless_vulkan() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: called first thing in main, before any other thread exists.
        #[allow(unsafe_code)]
        unsafe {
            std::env::set_var("NODEVICE_SELECT", "1");
        }
    }
}

/// Refuses, before allocating anything, a render that would need more memory than there is.
fn check_memory(scene: &Scene, work: Work) -> Result<()> {
    let what = format!(
        "a {}x{} render of this scene",
        scene.render.width, scene.render.height
    );
    Ok(whitted::memory::check(
        &what,
        scene.memory_estimate_for(work),
    )?)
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
    Ok(whitted::memory::check(
        &what,
        Scene::parse_memory_estimate(meta.len()),
    )?)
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

fn render(args: RenderArgs) -> Result<()> {
    // Refuse a bad output path before spending time on the render: the output's temporary
    // file is created now.
    whitted::image::check_output_path(&args.output)?;
    let output = whitted::fsio::PendingFile::create(&args.output)?;
    let exr = args
        .output
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    let work = match args.backend {
        Backend::Cpu => Work::Cpu { exr },
        Backend::Gpu => Work::Gpu,
    };
    let scene = load(&args.scene, &args.overrides, work)?;
    let r = &scene.render;
    let (image, stats, backend) = match args.backend {
        Backend::Cpu => {
            let bar = Progress::new();
            let (image, stats) =
                cpu::render_with_progress(&scene, &|done, total| bar.set(done, total))
                    .context("CPU render failed")?;
            (image, stats, "cpu".to_string())
        }
        Backend::Gpu => {
            let gpu = open_gpu()?;
            let bar = Progress::new();
            let (image, stats) =
                gpu.render_with(&scene, args.shader.choice(), &|done, total| {
                    bar.set(done, total)
                })?;
            (image, stats, format!("gpu [{}]", gpu.adapter_summary()))
        }
    };
    image.save_to(output)?;
    say!(
        "{backend} {}x{} {} spp depth {}: {:.3} s{}, {} rays, {:.2} Mrays/s{} -> {}",
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        stats.elapsed.as_secs_f64(),
        time_parts(&stats, args.backend == Backend::Gpu),
        stats.rays,
        stats.mrays_per_s(),
        whitted::memory::peak_note(),
        args.output.display()
    );
    Ok(())
}

fn compare(args: CompareArgs) -> Result<ExitCode> {
    let diff_out = match &args.diff {
        Some(diff) => {
            whitted::image::check_output_path(diff)?;
            Some(whitted::fsio::PendingFile::create(diff)?)
        }
        None => None,
    };
    let scene = load(&args.scene, &args.overrides, Work::Compare)?;
    let gpu = open_gpu()?;
    let bar = Progress::new();
    let (gpu_image, gpu_stats) =
        gpu.render_with(&scene, args.shader.choice(), &|done, total| {
            bar.set(done, total)
        })?;
    let (cpu_image, cpu_stats) =
        cpu::render_with_progress(&scene, &|done, total| bar.set(done, total))?;
    drop(bar);
    let rep = whitted::image::error_report(&cpu_image, &gpu_image)?;
    let ray_diff =
        (gpu_stats.rays as f64 - cpu_stats.rays as f64) / (cpu_stats.rays as f64).max(1.0);
    let d = &rep.difference;
    let r = &scene.render;
    let share = |n: usize| 100.0 * n as f64 / d.pixels.max(1) as f64;
    say!(
        "compare {} {}x{} {} spp depth {}: gpu [{}] against the cpu reference (f64)",
        args.scene,
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        gpu.adapter_summary()
    );
    if !r.numerics.is_robust() {
        say!("numerics: {:?}", r.numerics);
    }
    let mut rows: Vec<(&str, String)> = vec![
        ("max abs error", format!("{:.6}", d.max_abs)),
        ("RMSE", format!("{:.6}", d.rmse)),
        ("PSNR", format!("{:.2} dB", rep.psnr)),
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
            "NaN/Inf pixels (cpu / gpu)",
            format!("{} / {}", d.non_finite_a, d.non_finite_b),
        ),
        (
            "rays (cpu / gpu)",
            format!(
                "{} / {} ({:+.4}%)",
                cpu_stats.rays,
                gpu_stats.rays,
                100.0 * ray_diff
            ),
        ),
        (
            "time cpu",
            format!(
                "{:.3} s{}, {} rays, {:.2} Mrays/s",
                cpu_stats.elapsed.as_secs_f64(),
                time_parts(&cpu_stats, false),
                cpu_stats.rays,
                cpu_stats.mrays_per_s()
            ),
        ),
        (
            "time gpu",
            format!(
                "{:.3} s{}, {} rays, {:.2} Mrays/s",
                gpu_stats.elapsed.as_secs_f64(),
                time_parts(&gpu_stats, true),
                gpu_stats.rays,
                gpu_stats.mrays_per_s()
            ),
        ),
    ];
    // The difference image is written before the table is printed, so that a reader of the
    // table that stops early (`| head -1`) does not lose it.
    if let Some(out) = diff_out {
        whitted::image::comparison_sheet(&cpu_image, &gpu_image)?.save_to(out)?;
    }
    if let Some(peak) = whitted::memory::peak() {
        rows.push(("peak memory", format!("{:.1} MB", peak as f64 / 1e6)));
    }
    for (k, v) in &rows {
        say!("  {k:<28} {v}");
    }
    if let Some(path) = &args.diff {
        say!(
            "  {:<28} {} (cpu | gpu | error heat map, log scale 1e-4 .. 1)",
            "difference image",
            path.display()
        );
    }
    let over = |n: usize| n as f64 / d.pixels.max(1) as f64;
    let checks = [
        ("max abs error", d.max_abs as f64, args.max_abs, false),
        ("RMSE", d.rmse, args.max_rmse, false),
        ("PSNR", rep.psnr, args.min_psnr, true),
        ("mean FLIP", rep.flip_mean as f64, args.max_flip, false),
        (
            "share over 1/255",
            over(d.over_1_255),
            args.max_over_1_255,
            false,
        ),
        ("share over 0.1", over(d.over_0_1), args.max_over_0_1, false),
    ];
    let mut failed = false;
    for (name, value, limit, is_min) in checks {
        let Some(limit) = limit else { continue };
        // A NaN measure never meets a threshold.
        let ok = if is_min {
            value.partial_cmp(&limit).is_some_and(|o| o.is_ge())
        } else {
            value.partial_cmp(&limit).is_some_and(|o| o.is_le())
        };
        let bad = !ok;
        if bad {
            failed = true;
            tell!(
                "threshold exceeded: {name} is {value:.6}, {} {limit}",
                if is_min { "below" } else { "above" }
            );
        }
    }
    // A ray count off by more than f32 against f64 explains means rays went missing (or
    // appeared): the image may still look close, so this fails even without thresholds.
    if ray_diff
        .abs()
        .partial_cmp(&args.max_ray_diff)
        .is_none_or(|o| o.is_gt())
    {
        failed = true;
        tell!(
            "threshold exceeded: rays differ by {:+.4}% (gpu {} against cpu {}), more than {}%",
            100.0 * ray_diff,
            gpu_stats.rays,
            cpu_stats.rays,
            100.0 * args.max_ray_diff
        );
    }
    // NaN or Inf on either side fails any threshold check.
    if (d.non_finite_a > 0 || d.non_finite_b > 0) && checks.iter().any(|c| c.2.is_some()) {
        failed = true;
        tell!("threshold exceeded: NaN/Inf pixels present");
    }
    Ok(if failed {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

fn bench(args: BenchArgs) -> Result<()> {
    if args.csv.extension().and_then(|e| e.to_str()) != Some("csv") {
        anyhow::bail!(
            "{}: the table file's name must end in .csv",
            args.csv.display()
        );
    }
    // Both outputs are prepared before the bench runs and written only at its end.
    let csv_out = whitted::fsio::PendingFile::create(&args.csv)?;
    let plot_out = if args.scaling || args.meshes {
        None
    } else {
        whitted::bench::check_plot_path(&args.plot)?;
        Some(whitted::fsio::PendingFile::create(&args.plot)?)
    };
    let names: Vec<String> = if args.scenes.is_empty() {
        ["cornell", "tir_dense", "grazing_plane"]
            .map(String::from)
            .to_vec()
    } else {
        args.scenes.clone()
    };
    let mut scenes = Vec::new();
    for n in &names {
        check_parse_memory(n)?;
        let mut scene = Scene::open(n)?;
        // Every render of the bench is at its own size.
        scene.render.width = args.width;
        scene.render.height = args.height;
        check_memory(&scene, Work::Compare)?;
        let short = std::path::Path::new(n)
            .file_stem()
            .map_or(n.clone(), |s| s.to_string_lossy().into_owned());
        scenes.push((short, scene));
    }
    let t = Instant::now();
    let gpu = open_gpu()?;
    let device_ms = t.elapsed().as_secs_f64() * 1e3;
    if args.scaling || args.meshes {
        let options = whitted::bench::Options {
            width: args.width,
            height: args.height,
            runs: args.runs as usize,
            reference_samples: 1,
        };
        say!(
            "{} on gpu [{}]: {}x{}, 1 sample, median of {} runs",
            if args.meshes { "meshes" } else { "scaling" },
            gpu.adapter_summary(),
            args.width,
            args.height,
            args.runs
        );
        say!(
            "{:<22} {:>9} {:>8} {:>8} {:>9} {:>9} {:>7} {:>10} {:>9} {:>10} {:>9} {:>9} {:>7}",
            "mesh",
            "triangles",
            "build ms",
            "pack ms",
            "gpu ms",
            "cpu ms",
            "speedup",
            "gpu Mray/s",
            "B/tri",
            "loops/ray",
            "nodes/ray",
            "prims/ray",
            ">1/255"
        );
        let mut print = |r: &whitted::bench::ScaleRow| {
            say!(
                "{:<22} {:>9} {:>8.1} {:>8.1} {:>9.1} {:>9.1} {:>7.2} {:>10.2} {:>9.1} {:>10.1} {:>9.1} {:>9.1} {:>6.2}%",
                r.name,
                r.triangles,
                r.build_ms,
                r.pack_ms,
                r.gpu_ms,
                r.cpu_ms,
                r.cpu_ms / r.gpu_ms.max(1e-9),
                r.rays as f64 / (r.gpu_ms * 1e-3) / 1e6,
                r.gpu_bytes_per_triangle,
                r.loops_per_ray,
                r.nodes_per_ray,
                r.prims_per_ray,
                100.0 * r.over_1_255
            )
        };
        let rows = if args.meshes {
            whitted::bench::meshes(&gpu, &options, args.export.as_deref(), &mut print)?
        } else {
            whitted::bench::scaling(
                &gpu,
                &[1_000, 10_000, 100_000, 1_000_000],
                &options,
                &mut print,
            )?
        };
        let csv = whitted::bench::scale_csv(&rows);
        csv_out.commit(csv.as_bytes())?;
        say!("wrote {}", args.csv.display());
        return Ok(());
    }
    let options = whitted::bench::Options {
        width: args.width,
        height: args.height,
        runs: args.runs as usize,
        reference_samples: args.reference_samples,
    };
    say!(
        "bench on gpu [{}]: device created in {device_ms:.0} ms; {}x{}, median of {} runs after a warm-up",
        gpu.adapter_summary(),
        options.width,
        options.height,
        options.runs
    );
    say!(
        "{:<14} {:<4} {:<9} {:<18} {:>9} {:>10} {:>9} {:>10} {:>9} {:>8}",
        "scene",
        "",
        "family",
        "config",
        "ms",
        "compile ms",
        "Mrays/s",
        "RMSE",
        "FLIP",
        ">1/255"
    );
    let rows = whitted::bench::run(&gpu, &scenes, &options, &mut |r| {
        say!(
            "{:<14} {:<4} {:<9} {:<18} {:>9.2} {:>10} {:>9.2} {:>10.2e} {:>9.2e} {:>7.3}%",
            r.scene,
            r.backend,
            r.family,
            r.config,
            r.ms,
            r.compile_ms.map_or("-".to_string(), |c| format!("{c:.0}")),
            r.mrays_per_s,
            r.rmse,
            r.flip,
            100.0 * r.over_1_255
        );
    })?;
    // The plot is encoded first: if that fails, neither file is replaced.
    let plot_bytes = whitted::bench::plot(&rows, &options, &args.plot)?;
    csv_out.commit(whitted::bench::csv(&rows).as_bytes())?;
    plot_out
        .ok_or_else(|| anyhow::anyhow!("{}: no plot output", args.plot.display()))?
        .commit(&plot_bytes)?;
    say!("wrote {} and {}", args.csv.display(), args.plot.display());
    Ok(())
}

/// The parts of a render's time that are not tracing, for the summary line: shader compilation
/// (GPU) and the scene's preparation (BVH, packing) when it is noticeable.
fn time_parts(stats: &whitted::RenderStats, gpu: bool) -> String {
    let mut parts = Vec::new();
    if gpu {
        parts.push(format!("shader compile {:.3} s", stats.setup.as_secs_f64()));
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

/// A progress bar on stderr that appears only once the work has taken about a second, and
/// never when stderr is not a terminal.
struct Progress {
    bar: ProgressBar,
    start: Instant,
    show: Once,
}

impl Progress {
    fn new() -> Progress {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        if let Ok(style) =
            ProgressStyle::with_template("{bar:40} {percent:>3}% of the samples, {eta} left")
        {
            bar.set_style(style);
        }
        Progress {
            bar,
            start: Instant::now(),
            show: Once::new(),
        }
    }

    /// Moves the bar to `done` of `total` camera samples (from any thread).
    fn set(&self, done: u64, total: u64) {
        if self.start.elapsed() > Duration::from_secs(1) && std::io::stderr().is_terminal() {
            self.show
                .call_once(|| self.bar.set_draw_target(ProgressDrawTarget::stderr()));
        }
        if self.bar.length() != Some(total) {
            self.bar.set_length(total);
        }
        self.bar.set_position(done);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// The GPU renderer, with the fault WHITTED_FAULT asks the tests to inject.
fn open_gpu() -> Result<GpuRenderer> {
    let fault = whitted::gpu::Fault::from_env()?;
    Ok(GpuRenderer::new()?.with_fault(fault))
}
