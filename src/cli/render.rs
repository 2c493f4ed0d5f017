//! `whitted render`: a scene to a PNG or EXR file, on the GPU or the CPU reference.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};

use super::{Overrides, Progress, ShaderArgs, load, timing};
use whitted::Render;
use whitted::scene::Work;

#[derive(Args)]
pub(crate) struct RenderArgs {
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

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The WGSL compute shader through wgpu.
    Gpu,
    /// The f64 reference renderer on all CPU cores.
    Cpu,
}

pub(crate) fn render(args: RenderArgs) -> Result<()> {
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
    let gpu = match args.backend {
        Backend::Gpu => Some(super::open_gpu()?),
        Backend::Cpu => None,
    };
    let backend = match &gpu {
        Some(gpu) => whitted::Backend::Gpu(gpu, args.shader.choice()),
        None => whitted::Backend::Cpu,
    };
    let bar = Progress::new();
    let rendered = backend.render(&scene, &|done, total| bar.set(done, total));
    let Render { image, stats } = match backend {
        whitted::Backend::Cpu => rendered.context("CPU render failed")?,
        whitted::Backend::Gpu(..) => rendered?,
    };
    drop(bar);
    let backend = backend.describe();
    image.save_to(output)?;
    say!(
        "{backend} {}x{} {} spp depth {}: {}{} -> {}",
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        timing(&stats, args.backend == Backend::Gpu),
        whitted::memory::peak_note(),
        args.output.display()
    );
    Ok(())
}
