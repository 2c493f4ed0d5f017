//! The `whitted` command line: render a scene to PNG or EXR on the GPU or the CPU reference.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use whitted::scene::limits;
use whitted::{Scene, cpu};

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
    let (image, stats) = match args.backend {
        Backend::Cpu => {
            let bar = Progress::new(r.height as u64, "rows");
            cpu::render_with_progress(&scene, &|done, _| bar.set(done as u64))
                .context("CPU render failed")?
        }
        Backend::Gpu => {
            bail!("the GPU backend is not available in this version yet; use --backend cpu")
        }
    };
    image.save(&args.output)?;
    println!(
        "{} {}x{} {} spp depth {}: {:.3} s, {} rays, {:.2} Mrays/s -> {}",
        match args.backend {
            Backend::Gpu => "gpu",
            Backend::Cpu => "cpu",
        },
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        stats.elapsed.as_secs_f64(),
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
    fn new(total: u64, unit: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::hidden());
        if let Ok(style) =
            ProgressStyle::with_template(&format!("{{bar:40}} {{pos}}/{{len}} {unit} {{eta}}"))
        {
            bar.set_style(style);
        }
        Progress {
            bar,
            start: Instant::now(),
            show: Once::new(),
        }
    }

    fn set(&self, pos: u64) {
        if self.start.elapsed() > Duration::from_secs(1) && std::io::stderr().is_terminal() {
            self.show
                .call_once(|| self.bar.set_draw_target(ProgressDrawTarget::stderr()));
        }
        self.bar.set_position(pos);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
