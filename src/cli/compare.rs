//! `whitted compare`: the scene on the GPU and on the CPU reference, how far apart the two
//! images are, the sheet of both with their error, and the thresholds that make exit status 3.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

mod thresholds;

use super::{
    Overrides, Progress, ShaderArgs, load, parse_finite, parse_region, table_of_images, timing,
};
use thresholds::missed_thresholds;
use whitted::Region;
use whitted::Work;
use whitted::metrics::ErrorReport;
use whitted::{Backend, RenderStats};

#[derive(Args)]
pub(crate) struct CompareArgs {
    /// Scene files (.toml) or built-in scene names, each compared in a table of its own (exit
    /// status 3 if any misses a threshold); or two image files (.png or .exr, the same size),
    /// compared with each other instead of rendering (the first in the place of the CPU's
    /// image, the second of the GPU's).
    #[arg(default_value = "cornell", num_args = 1.., value_name = "SCENE... | A B")]
    scene: Vec<String>,
    /// Image inputs: a PNG holds the clamped linear value itself (written with --linear)
    /// rather than the sRGB encoding of it (the default). EXR is always linear.
    #[arg(long)]
    linear: bool,
    /// Of a scene with a camera path (`[animation]`): compare frame K (default 0).
    #[arg(long, value_name = "K")]
    frame: Option<u32>,
    /// Write a sheet (PNG, or EXR by the extension): CPU image | GPU image | heat map of the per-pixel error (log scale,
    /// black <= 1e-4, then blue, green, yellow, red at 1; magenta for NaN/Inf) with a legend.
    #[arg(long, value_name = "DIFF.png")]
    diff: Option<PathBuf>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    shader: ShaderArgs,
    #[command(flatten)]
    adapter: super::AdapterArgs,
    /// Compare only the pixels X <= x < X+W, Y <= y < Y+H of the full image (each backend
    /// renders just that part, with the full image's sample positions).
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_region)]
    region: Option<Region>,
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
    /// are caught by the GPU's own check, which fails the render. Default 0.001.
    #[arg(long, value_name = "SHARE", value_parser = parse_finite)]
    max_ray_diff: Option<f64>,
}

/// `whitted compare`: both renders (or two image files), the table of their difference, the
/// sheet, the thresholds.
pub(crate) fn compare(args: CompareArgs) -> Result<ExitCode> {
    let diff_out = match &args.diff {
        Some(diff) => {
            whitted::image::check_output_path(diff)?;
            Some(whitted::fsio::PendingFile::create(diff)?)
        }
        None => None,
    };
    let is_image = |s: &String| whitted::image::Format::from_path(std::path::Path::new(s)).is_ok();
    let specs = match args.scene.as_slice() {
        [a, b] if is_image(a) || is_image(b) => return compare_images(&args, a, b, diff_out),
        [spec] if is_image(spec) => {
            anyhow::bail!(
                "{}: compare takes two images (compare A.png B.png), or a scene; this is one \
                 image",
                whitted::escape(spec, 200)
            )
        }
        [] => vec!["cornell".to_string()],
        specs => specs.to_vec(),
    };
    if let Some(image) = specs.iter().find(|s| is_image(s)) {
        anyhow::bail!(
            "{}: compare takes scenes, or two images (compare A.png B.png), not both",
            whitted::escape(image, 200)
        );
    }
    if specs.len() > 1 && args.diff.is_some() {
        anyhow::bail!(
            "--diff takes one scene; for the sheets of several, use whitted check SCENE... \
             --artifacts DIR"
        );
    }
    if args.linear {
        anyhow::bail!(
            "--linear applies to image files (whitted compare A.png B.png), not to a scene"
        );
    }
    let gpu = super::open_gpu(&args.adapter)?;
    let mut diff_out = diff_out;
    let mut failed = false;
    for (k, spec) in specs.iter().enumerate() {
        if k > 0 {
            say!("");
        }
        let missed = compare_scene(&args, spec, &gpu, diff_out.take())?;
        if missed && specs.len() > 1 {
            tell!(
                "{}: missed a threshold (the lines above)",
                whitted::escape(spec, 200)
            );
        }
        failed |= missed;
    }
    Ok(if failed {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

/// One scene's comparison: its renders, table, sheet and thresholds; true when a threshold
/// was missed.
fn compare_scene(
    args: &CompareArgs,
    spec: &str,
    gpu: &whitted::GpuRenderer,
    diff_out: Option<whitted::fsio::PendingFile>,
) -> Result<bool> {
    let scene = load(spec, &args.overrides, Work::Compare)?;
    let scene = frame_of(args, spec, scene)?;
    let (w, h) = (scene.render.width, scene.render.height);
    let region = args.region.unwrap_or(Region::full(w, h));
    if let Some(problem) = region.problem(w, h) {
        anyhow::bail!("{}: --region {problem}", whitted::escape(spec, 200));
    }
    let bar = Progress::new();
    let progress = |done, total| bar.set(done, total);
    let gpu_backend = Backend::Gpu(gpu, args.shader.choice());
    let request = whitted::Request::new(&scene)
        .region(region)
        .progress(&progress);
    let gpu_run = gpu_backend.run(&request)?;
    let cpu_run = Backend::Cpu.run(&request)?;
    let (gpu_render, gpu_outcome) = (gpu_run.render, gpu_run.outcome);
    let (cpu_render, cpu_outcome) = (cpu_run.render, cpu_run.outcome);
    drop(bar);
    let (cpu_image, gpu_image) = (&cpu_render.image, &gpu_render.image);
    let rep = whitted::metrics::error_report(cpu_image, gpu_image)?;
    let stats = [cpu_render.stats, gpu_render.stats];
    say_what(spec, &scene, gpu, args.region);
    let sheet = (cpu_image, gpu_image, ["cpu (f64)", "gpu (f32)"]);
    let mut rows = table(&rep, &stats);
    rows.insert(
        rows.len() - 3,
        (
            "worst pixel",
            worst(
                &rep,
                (cpu_image, gpu_image),
                (region.x, region.y),
                ["cpu", "gpu"],
            ),
        ),
    );
    if let (Some(c), Some(g)) = (&cpu_outcome, &gpu_outcome) {
        rows.push((
            "split differently",
            format!(
                "{} of {} pixels (split: cpu {}, gpu {})",
                c.split_differently(g),
                c.masks.len(),
                c.split_pixels(),
                g.split_pixels()
            ),
        ));
    }
    report(args, rows, diff_out, sheet, "cpu | gpu")?;
    Ok(missed_thresholds(args, &rep, Some(&stats)))
}

/// The worst pixel's place in the full image (the images are the region at `at`) and both
/// values (named by `names`), or that no pixel differs.
fn worst(
    rep: &ErrorReport,
    (ia, ib): (&whitted::Image, &whitted::Image),
    at: (u32, u32),
    [a, b]: [&str; 2],
) -> String {
    let Some(i) = rep.worst else {
        return "none (no pixel differs)".to_string();
    };
    let w = ia.width.max(1) as usize;
    let v = |p: [f32; 3]| format!("[{:.6}, {:.6}, {:.6}]", p[0], p[1], p[2]);
    format!(
        "({}, {}): {a} {}, {b} {}",
        at.0 as usize + i % w,
        at.1 as usize + i / w,
        v(ia.pixels[i]),
        v(ib.pixels[i])
    )
}

/// The scene to compare: `scene` itself, or the frame of its camera path that `--frame`
/// names (0 by default, said so), checked against its path.
fn frame_of(args: &CompareArgs, spec: &str, scene: whitted::Scene) -> Result<whitted::Scene> {
    Ok(match (&scene.animation, args.frame) {
        (Some(a), Some(k)) if k >= a.frames => anyhow::bail!(
            "{}: --frame {k} is past its animation's {} frames (0..{})",
            whitted::escape(spec, 200),
            a.frames,
            a.frames
        ),
        (None, Some(_)) => anyhow::bail!(
            "{}: --frame applies to a scene with a camera path ([animation]), and this one \
             has none",
            whitted::escape(spec, 200)
        ),
        (_, k) => {
            if scene.animation.is_some() {
                say!(
                    "frame {} of its {} (--frame K for another)",
                    k.unwrap_or(0),
                    scene.frame_count()
                );
            }
            scene.frame(k.unwrap_or(0))
        }
    })
}

/// The header lines of a comparison: the scene, its size and settings, the GPU, the region
/// compared (`region`, when given) and numerics other than the robust ones.
fn say_what(
    spec: &str,
    scene: &whitted::Scene,
    gpu: &whitted::GpuRenderer,
    region: Option<Region>,
) {
    let r = &scene.render;
    say!(
        "compare {} {}x{} {} depth {}: gpu [{}] against the cpu reference (f64)",
        spec,
        r.width,
        r.height,
        r.sampling(),
        r.max_depth,
        gpu.adapter_summary()
    );
    if let Some(at) = region {
        say!(
            "region {},{},{},{} of the {}x{} image",
            at.x,
            at.y,
            at.width,
            at.height,
            r.width,
            r.height
        );
    }
    if !r.numerics.is_robust() {
        say!("numerics: {:?}", r.numerics);
    }
}

/// `whitted compare A B`: two existing images (PNG or EXR, the same size), with the table,
/// sheet and thresholds of a render comparison (no rays or times).
fn compare_images(
    args: &CompareArgs,
    a: &str,
    b: &str,
    diff_out: Option<whitted::fsio::PendingFile>,
) -> Result<ExitCode> {
    use whitted::image::{Format, PngEncoding};
    check_image_args(args, a, b)?;
    let png = match args.linear {
        true => PngEncoding::Linear,
        false => PngEncoding::Srgb,
    };
    let mut images = Vec::new();
    let mut read_as = Vec::new();
    let mut formats = Vec::new();
    for name in [a, b] {
        let path = std::path::Path::new(name);
        let shown = whitted::escape(name, 200);
        let format = Format::from_path(path).map_err(|_| {
            anyhow::anyhow!("{shown}: compare takes scenes, or two images ending in .png or .exr")
        })?;
        images.push(whitted::Image::open_with(path, png)?);
        formats.push(format);
        read_as.push(match format {
            Format::Exr => format!("{shown} (EXR, linear)"),
            Format::Png => format!("{shown} (PNG read as {})", png.name()),
        });
    }
    // A PNG holds values clamped to [0, 1]: an EXR compared with it is clamped alike, so that
    // its values past 1 (a highlight) do not count as error.
    let clamped = formats.contains(&Format::Png) && formats.contains(&Format::Exr);
    if clamped {
        for (image, format) in images.iter_mut().zip(&formats) {
            if *format == Format::Exr {
                for p in &mut image.pixels {
                    *p = p.map(|v| if v.is_nan() { v } else { v.clamp(0.0, 1.0) });
                }
            }
        }
    }
    let (ia, ib) = (&images[0], &images[1]);
    if (ia.width, ia.height) != (ib.width, ib.height) {
        anyhow::bail!(
            "{} is {}x{} and {} is {}x{}: compare takes images of one size",
            whitted::escape(a, 200),
            ia.width,
            ia.height,
            whitted::escape(b, 200),
            ib.width,
            ib.height
        );
    }
    let rep = whitted::metrics::error_report(ia, ib)?;
    say!(
        "compare a = {} with b = {}, {}x{}{}",
        read_as[0],
        read_as[1],
        ia.width,
        ia.height,
        if clamped {
            " (the EXR clamped to [0, 1], as the PNG is)"
        } else {
            ""
        }
    );
    let (la, lb) = (whitted::escape(a, 40), whitted::escape(b, 40));
    let mut rows = table_of_images(&rep, "NaN/Inf pixels (a / b)");
    rows.push(("worst pixel", worst(&rep, (ia, ib), (0, 0), ["a", "b"])));
    report(args, rows, diff_out, (ia, ib, [&la, &lb]), "a | b")?;
    let failed = missed_thresholds(args, &rep, None);
    Ok(if failed {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

/// Refuses what two image files cannot take (--region, a --diff over an input) and notes the
/// flags of a scene's renders given to them.
fn check_image_args(args: &CompareArgs, a: &str, b: &str) -> Result<()> {
    if args.region.is_some() {
        anyhow::bail!("--region applies to a scene's renders, not to two image files");
    }
    if let Some(diff) = &args.diff {
        for input in [a, b] {
            if whitted::fsio::same_file(std::path::Path::new(input), diff) {
                anyhow::bail!(
                    "--diff {}: that is the input {}; the sheet would overwrite it (name \
                     another file)",
                    whitted::escape(&diff.to_string_lossy(), 200),
                    whitted::escape(input, 200)
                );
            }
        }
    }
    let ignored = ignored_by_images(args);
    if !ignored.is_empty() {
        tell!(
            "note: {} {} to a scene's renders; two image files are compared as they are",
            ignored.join(", "),
            if ignored.len() == 1 {
                "applies"
            } else {
                "apply"
            }
        );
    }
    Ok(())
}

/// The flags given to `compare A B` that only a scene's renders use (said once, not refused:
/// a script that compares both ways may pass them to either).
fn ignored_by_images(args: &CompareArgs) -> Vec<&'static str> {
    let mut given = args.overrides.given();
    if args.frame.is_some() {
        given.push("--frame");
    }
    if args.shader.given() {
        given.push("--shader");
    }
    if args.max_ray_diff.is_some() {
        given.push("--max-ray-diff");
    }
    given
}

/// Writes the sheet of `sheet` (the two images and their names) to `diff_out`, then prints
/// `rows`, the peak memory and where the sheet is (its panels named `sides`). The sheet is written before the table is
/// printed, so that a reader of the table that stops early (`| head -1`) does not lose it.
fn report(
    args: &CompareArgs,
    mut rows: Vec<(&'static str, String)>,
    diff_out: Option<whitted::fsio::PendingFile>,
    (a, b, names): (&whitted::Image, &whitted::Image, [&str; 2]),
    sides: &str,
) -> Result<()> {
    if let Some(out) = diff_out {
        whitted::report::comparison_sheet(a, b, names)?.save_to(out)?;
    }
    if let Some(peak) = whitted::memory::peak() {
        rows.push(("peak memory", format!("{:.1} MB", peak as f64 / 1e6)));
    }
    for (k, v) in &rows {
        say!("  {k:<28} {v}");
    }
    if let Some(path) = &args.diff {
        say!(
            "  {:<28} {} ({sides} | error heat map, log scale 1e-4 .. 1)",
            "difference image",
            whitted::escape(&path.to_string_lossy(), 2000)
        );
    }
    Ok(())
}

/// The share by which the GPU's ray count (`stats[1]`) differs from the CPU's (`stats[0]`).
fn ray_difference(stats: &[RenderStats; 2]) -> f64 {
    (stats[1].rays as f64 - stats[0].rays as f64) / (stats[0].rays as f64).max(1.0)
}

/// The table's rows, name and value: the measures of `rep`, then the rays and times of the
/// two renders (`stats`: cpu, gpu).
fn table(rep: &ErrorReport, stats: &[RenderStats; 2]) -> Vec<(&'static str, String)> {
    let [cpu_stats, gpu_stats] = stats;
    let mut rows = table_of_images(rep, "NaN/Inf pixels (cpu / gpu)");
    rows.extend([
        (
            "rays (cpu / gpu)",
            format!(
                "{} / {} ({:+.4}%)",
                cpu_stats.rays,
                gpu_stats.rays,
                100.0 * ray_difference(stats)
            ),
        ),
        ("time cpu", timing(cpu_stats, false)),
        ("time gpu", timing(gpu_stats, true)),
    ]);
    rows
}
