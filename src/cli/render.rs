//! `whitted render`: scenes to PNG or EXR files, on the GPU or the CPU reference: one scene, or
//! a batch on one device (`{name}` in the output path), a shard of a batch, a region of the
//! image.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, ValueEnum};

mod parse;
mod provenance;

use super::{Overrides, Progress, ShaderArgs, load, parse_region, timing};
use parse::{Shard, parse_frames, parse_shard};
use provenance::provenance;
use whitted::Work;
use whitted::image::{PngEncoding, Save};
use whitted::{Region, Render, RenderStats};

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// Scene files (.toml) or built-in scene names, rendered in this order on one device; with
    /// more than one, OUT must contain `{name}`.
    #[arg(default_value = "cornell", value_name = "SCENE")]
    scenes: Vec<String>,
    /// Output file; the extension (.png or .exr) picks the format. Written whole or not at all.
    /// `{name}` is replaced by the scene file's name without .toml (or the built-in's name).
    #[arg(short, long, default_value = "render.png", value_name = "OUT")]
    output: PathBuf,
    /// Which renderer: the WGSL compute shader, or the f64 CPU reference.
    #[arg(long, value_enum, default_value_t = Backend::Gpu)]
    backend: Backend,
    /// Render only the scenes at positions p (0-based, in the order given) with p mod N = I,
    /// so that N jobs of a scheduler share a list of scenes.
    #[arg(long, value_name = "I/N", value_parser = parse_shard)]
    shard: Option<Shard>,
    /// Render only the pixels X <= x < X+W, Y <= y < Y+H of the full image: a W x H image
    /// equal to that part of the full render. In EXR it records its place (`whitted stitch`).
    #[arg(long, value_name = "X,Y,W,H", value_parser = parse_region)]
    region: Option<Region>,
    /// PNG: store the sRGB transfer curve of the clamped linear value, the default (and the
    /// scene's `[render] png`, if it says otherwise, is overridden). EXR stays linear.
    #[arg(long, conflicts_with = "linear")]
    srgb: bool,
    /// PNG: store the clamped linear value itself, with no transfer curve (the encoding of
    /// earlier versions; `[render] png = "linear"`). EXR stays linear.
    #[arg(long)]
    linear: bool,
    /// Of a scene with a camera path (`[animation]`): render only frames A <= k < B (`A..B`;
    /// `A..=B` includes B, `K` is one frame), so that the jobs of a scheduler split an
    /// animation between them. Default: every frame. OUT holds `{frame}` (zero-padded) where
    /// more than one frame is rendered.
    #[arg(long, value_name = "A..B", value_parser = parse_frames)]
    frames: Option<std::ops::Range<u32>>,
    #[command(flatten)]
    overrides: Overrides,
    #[command(flatten)]
    shader: ShaderArgs,
    #[command(flatten)]
    adapter: super::AdapterArgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Backend {
    /// The WGSL compute shader through wgpu.
    Gpu,
    /// The f64 reference renderer on all CPU cores.
    Cpu,
}

/// The name `{name}` stands for: the scene file's name without its extension, or the
/// built-in's name.
fn scene_name(spec: &str) -> String {
    if whitted::scene::BUILTIN_NAMES.contains(&spec) {
        return spec.to_string();
    }
    Path::new(spec)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| spec.to_string())
}

/// Each scene's output path; refused, before anything is rendered, when several scenes have
/// no `{name}` to tell their files apart or two would write the same file.
fn outputs(scenes: &[String], output: &Path) -> Result<Vec<PathBuf>> {
    let template = output.to_string_lossy();
    // `whitted render cornell out.png`: the output given as a scene.
    if let Some(image) = scenes.iter().find(|s| {
        let lower = s.to_ascii_lowercase();
        lower.ends_with(".png") || lower.ends_with(".exr")
    }) {
        bail!(
            "`{}` is an image file name, not a scene: give the output with -o (whitted render \
             SCENE -o {})",
            whitted::escape(image, 200),
            whitted::escape(image, 200)
        );
    }
    if scenes.len() > 1 && !template.contains("{name}") {
        bail!(
            "{} scenes need `{{name}}` in the output path, e.g. -o out/{{name}}.png (got `{}`): \
             otherwise each would overwrite the one before",
            scenes.len(),
            whitted::escape(&template, 200)
        );
    }
    if !template.contains("{name}") {
        return Ok(vec![output.to_path_buf(); scenes.len()]);
    }
    let mut seen: HashMap<PathBuf, usize> = HashMap::new();
    let mut paths = Vec::new();
    for (p, spec) in scenes.iter().enumerate() {
        let name = scene_name(spec);
        // `{name}` is one file name: never a step up or a way into another folder (a scene
        // named `...toml` has the name `..`).
        if name.is_empty() || name == "." || name == ".." || name.contains(['/', '\\']) {
            bail!(
                "scene {} (`{}`): its name `{}` cannot stand for {{name}} in the output path \
                 (it is empty, `.` or `..`, or holds a separator); rename the file",
                p + 1,
                whitted::escape(spec, 200),
                whitted::escape(&name, 200)
            );
        }
        let path = PathBuf::from(template.replace("{name}", &name));
        if let Some(&q) = seen.get(&path) {
            bail!(
                "scenes {} (`{}`) and {} (`{}`) would both be written to {}: give them different \
                 file names",
                q + 1,
                whitted::escape(&scenes[q], 200),
                p + 1,
                whitted::escape(spec, 200),
                whitted::escape(&path.to_string_lossy(), 200)
            );
        }
        seen.insert(path.clone(), p);
        paths.push(path);
    }
    Ok(paths)
}

pub(crate) fn render(args: RenderArgs) -> Result<()> {
    let paths = outputs(&args.scenes, &args.output)?;
    let chosen: Vec<usize> = (0..args.scenes.len())
        .filter(|p| args.shard.is_none_or(|s| p % s.count == s.index))
        .collect();
    if let (true, Some(s)) = (chosen.is_empty(), args.shard) {
        tell!(
            "shard {}/{}: no scenes to render ({} given): nothing to do",
            s.index,
            s.count,
            args.scenes.len()
        );
        return Ok(());
    }
    check_outputs(&args, &paths, &chosen)?;
    let gpu = match args.backend {
        Backend::Gpu => Some(super::open_gpu(&args.adapter)?),
        Backend::Cpu => None,
    };
    let backend = match &gpu {
        Some(gpu) => whitted::Backend::Gpu(gpu, args.shader.choice()),
        None => whitted::Backend::Cpu,
    };
    let batch = args.scenes.len() > 1;
    if !batch {
        // One scene: its error is the command's, as it always was.
        render_one(
            &args,
            &args.scenes[0],
            &paths[0],
            &backend,
            &Progress::new(),
            None,
        )?;
        return Ok(());
    }
    render_batch(&args, &paths, &chosen, &backend)
}

/// Refuses a bad output path of the scenes `chosen` before time is spent on any render, and
/// warns of an EXR among them that `--srgb` or `--linear` does not apply to.
fn check_outputs(args: &RenderArgs, paths: &[PathBuf], chosen: &[usize]) -> Result<()> {
    // Refuse a bad output path before spending time on any render. A path of frames is
    // checked frame by frame once its scene's frames are known ([`render_one`]); here, its
    // format, and its folder where that does not depend on the frame.
    for &p in chosen {
        let path = &paths[p];
        let per_frame = path.to_string_lossy().contains("{frame}");
        let folder_per_frame =
            per_frame && (path.parent()).is_some_and(|f| f.to_string_lossy().contains("{frame}"));
        match folder_per_frame {
            true => whitted::image::Format::from_path(path).map(|_| ())?,
            false => whitted::image::check_output_path(path).map(|_| ())?,
        }
    }
    if (args.srgb || args.linear)
        && let Some(&p) = chosen.iter().find(|&&p| is_exr(&paths[p]))
    {
        tell!(
            "warning: {} applies to PNG files only: {} stays linear",
            if args.srgb { "--srgb" } else { "--linear" },
            paths[p].display()
        );
    }
    Ok(())
}

/// Renders the scenes `chosen` of a batch one after another, each one's error a line of its
/// own, then the total line; an error if any failed, naming them.
fn render_batch(
    args: &RenderArgs,
    paths: &[PathBuf],
    chosen: &[usize],
    backend: &whitted::Backend<'_>,
) -> Result<()> {
    let start = Instant::now();
    let bar = Progress::batch(chosen.len());
    let (mut rays, mut failed) = (0u64, Vec::new());
    for (k, &p) in chosen.iter().enumerate() {
        let spec = &args.scenes[p];
        // Should memory run out in this scene: its name, and the outputs kept before it.
        whitted::oom::set_task(
            &whitted::escape(spec, 150),
            k + 1,
            chosen.len(),
            k - failed.len(),
        );
        match render_one(
            args,
            spec,
            &paths[p],
            backend,
            &bar,
            Some((k, chosen.len())),
        ) {
            Ok(stats) => rays += stats.rays,
            Err(e) => {
                // One line naming the scene (most messages name its file already).
                let msg = super::super::one_line(&e);
                let name = whitted::escape(spec, 200);
                bar.suspend(|| match msg.starts_with(&name) {
                    true => tell!("error: {msg}"),
                    false => tell!("error: {name}: {msg}"),
                });
                failed.push(name);
            }
        }
    }
    drop(bar);
    say!(
        "total: {} scenes in {:.3} s, {} rays, {} failed",
        chosen.len(),
        start.elapsed().as_secs_f64(),
        rays,
        failed.len()
    );
    if !failed.is_empty() {
        bail!(
            "{} of {} scenes failed: {}",
            failed.len(),
            chosen.len(),
            failed.join(", ")
        );
    }
    Ok(())
}

fn is_exr(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"))
}

/// Renders one scene to `path` and prints its summary line; `batch` is its place in the
/// batch and the batch's size, for the progress bar.
fn render_one(
    args: &RenderArgs,
    spec: &str,
    path: &Path,
    backend: &whitted::Backend<'_>,
    bar: &Progress,
    batch: Option<(usize, usize)>,
) -> Result<RenderStats> {
    // The output's temporary file is created before the render, so that a path that cannot
    // be written is refused before the time is spent (a frame's, once its name is known).
    let template = path.to_string_lossy().into_owned();
    let per_frame = template.contains("{frame}");
    let output = match per_frame {
        true => None,
        false => Some(whitted::fsio::PendingFile::create(path)?),
    };
    let work = match backend {
        whitted::Backend::Cpu => Work::Cpu { exr: is_exr(path) },
        _ => Work::Gpu,
    };
    let scene = load(spec, &args.overrides, work)?;
    let shown = whitted::escape(spec, 200);
    let Some(frames) = frames_to_render(&shown, &scene, args.frames.clone(), per_frame)? else {
        return render_scene(args, spec, &scene, output, path, backend, bar, batch);
    };
    let total_frames = scene.frame_count();
    if frames.len() > 1 && !per_frame {
        bail!(
            "{shown}: {} frames need `{{frame}}` in the output path, e.g. -o out/frame{{frame}}.png \
             (got `{}`), or --frames K for one",
            frames.len(),
            whitted::escape(&template, 200)
        );
    }
    let digits = (total_frames.max(1) - 1).to_string().len();
    let frame_path = |k: u32| PathBuf::from(template.replace("{frame}", &format!("{k:0digits$}")));
    // Every frame's folder before any frame is rendered (round three: frame 2's missing folder
    // was found after frames 0 and 1 had taken their time).
    for k in frames.clone() {
        whitted::image::check_output_path(&frame_path(k))?;
    }
    let start = Instant::now();
    let (count, mut stats) = (frames.len(), RenderStats::default());
    let mut output = output;
    for k in frames {
        let path = frame_path(k);
        let frame = scene.frame(k);
        let s = render_scene(
            args,
            spec,
            &frame,
            output.take(),
            &path,
            backend,
            bar,
            batch,
        )?;
        stats.rays += s.rays;
    }
    if count > 1 {
        bar.suspend(|| {
            say!(
                "total: {count} frames in {:.3} s, {} rays",
                start.elapsed().as_secs_f64(),
                stats.rays
            )
        });
    }
    Ok(stats)
}

/// The frames of `scene` to render (`--frames`, or all of its camera path), checked against
/// its path (`shown` names the scene); `None` for a scene without a camera path, which none
/// was asked of (`per_frame`: the output path holds `{frame}`).
fn frames_to_render(
    shown: &str,
    scene: &whitted::Scene,
    frames: Option<std::ops::Range<u32>>,
    per_frame: bool,
) -> Result<Option<std::ops::Range<u32>>> {
    Ok(Some(match (&scene.animation, frames) {
        (None, None) if per_frame => bail!(
            "{shown}: the output path holds {{frame}}, but the scene has no camera path \
             ([animation] and [[camera.keys]])"
        ),
        (None, None) => return Ok(None),
        (None, Some(_)) => bail!(
            "{shown}: --frames applies to a scene with a camera path ([animation]), and this \
             one has none"
        ),
        (Some(a), range) => {
            let range = range.unwrap_or(0..a.frames);
            if range.end > a.frames {
                bail!(
                    "{shown}: --frames {}..{} reaches past its animation's {} frames (0..{})",
                    range.start,
                    range.end,
                    a.frames,
                    a.frames
                );
            }
            range
        }
    }))
}

/// Renders the scene (or a frame of its path) to `path` through `output`, prepared before
/// (None: prepared here), and prints its summary line.
#[allow(clippy::too_many_arguments)]
fn render_scene(
    args: &RenderArgs,
    spec: &str,
    scene: &whitted::Scene,
    output: Option<whitted::fsio::PendingFile>,
    path: &Path,
    backend: &whitted::Backend<'_>,
    bar: &Progress,
    batch: Option<(usize, usize)>,
) -> Result<RenderStats> {
    let output = match output {
        Some(o) => o,
        None => whitted::fsio::PendingFile::create(path)?,
    };
    let r = &scene.render;
    let full = Region::full(r.width, r.height);
    let region = args.region.unwrap_or(full);
    if let Some(problem) = region.problem(r.width, r.height) {
        bail!("{}: --region {problem}", whitted::escape(spec, 200));
    }
    let progress = |done, total| match batch {
        Some((k, n)) => bar.set_in_batch(k, n, done, total),
        None => bar.set(done, total),
    };
    let request = whitted::Request::new(scene)
        .region(region)
        .progress(&progress);
    let rendered = backend.run(&request).map(|r| r.render);
    let gpu = !matches!(backend, whitted::Backend::Cpu);
    let Render { image, stats } = match gpu {
        false => rendered.context("CPU render failed")?,
        true => rendered?,
    };
    let save = Save {
        provenance: provenance(spec, scene, backend, &stats, args.shader.choice()),
        png: match (args.srgb, args.linear) {
            (true, _) => PngEncoding::Srgb,
            (_, true) => PngEncoding::Linear,
            _ => scene.render.png,
        },
        region: args.region.map(|at| (at, r.width, r.height)),
        // Only a region's EXR records its render's id (what stitch matches tiles by): hashing
        // the whole scene again costs a large mesh's render tens of ms.
        render: args.region.map(|_| {
            whitted::render_id(
                scene,
                &format!(
                    "{} {:?} {}",
                    backend.describe(),
                    args.shader.choice(),
                    stats.traversal.name()
                ),
            )
        }),
    };
    image.save_pending(output, save)?;
    let size = match args.region {
        Some(at) => format!(
            "{}x{} at {},{} of {}x{}",
            at.width, at.height, at.x, at.y, r.width, r.height
        ),
        None => format!("{}x{}", r.width, r.height),
    };
    let line = format!(
        "{} {size} {} depth {}: {}{} -> {}",
        backend.describe(),
        r.sampling(),
        r.max_depth,
        timing(&stats, gpu),
        whitted::memory::peak_note(),
        // Escaped as in the error lines: a name may hold terminal escapes.
        whitted::escape(&path.to_string_lossy(), 2000)
    );
    bar.suspend(|| say!("{line}"));
    Ok(stats)
}
