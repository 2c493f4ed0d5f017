//! The `whitted` command line: render a scene to PNG or EXR on the GPU or the CPU reference.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use whitted::scene::limits;
use whitted::{GpuRenderer, Scene, cpu};

/// Recursive (Whitted-style) ray tracing on the GPU, checked against a CPU reference.
///
/// SCENE is a path to a .toml scene file (format: README.md) or the name of a built-in scene
/// (`cornell`, the default: a matte Cornell box with a mirror sphere and a glass sphere).
#[derive(Parser)]
#[command(name = "whitted", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene to a PNG (8-bit, clamped, no gamma) or EXR (linear 32-bit float) file.
    Render(RenderArgs),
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
}

/// Flags that override the scene file's `[render]` table.
#[derive(Args)]
struct Overrides {
    /// Image width in pixels.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DIMENSION as i64))]
    width: Option<u32>,
    /// Image height in pixels.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_DIMENSION as i64))]
    height: Option<u32>,
    /// Rays per pixel (1 = through the pixel centre; more = stratified, the same on both backends).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SAMPLES as i64))]
    samples: Option<u32>,
    /// Secondary (mirror / refraction) rays allowed along one camera path.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=limits::MAX_DEPTH as i64))]
    max_depth: Option<u32>,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The WGSL compute shader through wgpu.
    Gpu,
    /// The f64 reference renderer on all CPU cores.
    Cpu,
}

fn main() -> ExitCode {
    quiet_headless_vulkan();
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Render(args) => render(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // One line: the chain of causes joined, the innermost names the file and position.
            let msg: Vec<String> = e.chain().map(|c| c.to_string()).collect();
            eprintln!("error: {}", msg.join(": "));
            ExitCode::FAILURE
        }
    }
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

fn load(spec: &str, overrides: &Overrides) -> Result<Scene> {
    let mut scene = Scene::open(spec)?;
    let r = &mut scene.render;
    r.width = overrides.width.unwrap_or(r.width);
    r.height = overrides.height.unwrap_or(r.height);
    r.samples = overrides.samples.unwrap_or(r.samples);
    r.max_depth = overrides.max_depth.unwrap_or(r.max_depth);
    for w in scene.warnings() {
        eprintln!("warning: {spec}: {w}");
    }
    Ok(scene)
}

fn render(args: RenderArgs) -> Result<()> {
    // Refuse a bad output path before spending time on the render.
    whitted::image::check_output_path(&args.output)?;
    let scene = load(&args.scene, &args.overrides)?;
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
            let gpu = GpuRenderer::new()?;
            let bar = Progress::new();
            let (image, stats) =
                gpu.render_with_progress(&scene, &|done, total| bar.set(done, total))?;
            (image, stats, format!("gpu [{}]", gpu.adapter_summary()))
        }
    };
    image.save(&args.output)?;
    println!(
        "{backend} {}x{} {} spp depth {}: {:.3} s{}, {} rays, {:.2} Mrays/s -> {}",
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        stats.elapsed.as_secs_f64(),
        if args.backend == Backend::Gpu {
            format!(" (shader compile {:.3} s)", stats.setup.as_secs_f64())
        } else {
            String::new()
        },
        stats.rays,
        stats.mrays_per_s(),
        args.output.display()
    );
    Ok(())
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
