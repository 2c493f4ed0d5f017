//! `whitted bench`: speed against error over families of settings, or the mesh runs, printed
//! as a table while they are measured and written as CSV (and, for the families, a plot).

mod startup;

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Args;

use super::{check_memory, check_parse_memory};
use whitted::Work;
use whitted::fsio::PendingFile;
use whitted::scene::limits;
use whitted::{GpuRenderer, Scene, bench};

#[derive(Args)]
pub(crate) struct BenchArgs {
    /// Scene files or built-in names; default: cornell, tir_dense, grazing_plane.
    pub(crate) scenes: Vec<String>,
    /// Width of every render.
    #[arg(long, default_value_t = 160, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub(crate) width: u32,
    /// Height of every render (160x135 was chosen when a ray through an edge of the Cornell box
    /// could pick a different wall on each backend; kept so that figures stay comparable).
    #[arg(long, default_value_t = 135, value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub(crate) height: u32,
    /// Timed renders per configuration, after one warm-up.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=100))]
    pub(crate) runs: u64,
    /// Samples per pixel of the converged reference for the sample-count family.
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SAMPLES as i64))]
    reference_samples: u32,
    /// The families to measure, e.g. `samples,adaptive` (default: all of samples, adaptive,
    /// depth, min_weight, precision, shader, numerics; numerics on cornell only).
    #[arg(long, value_delimiter = ',', value_parser = parse_family)]
    families: Vec<&'static str>,
    #[command(flatten)]
    pub(crate) adapter: super::AdapterArgs,
    /// Where to write the table as CSV.
    #[arg(long, default_value = "bench.csv")]
    pub(crate) csv: PathBuf,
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
    /// ray, GPU render time cold (each scene's first render in a renderer of its own, the
    /// driver's cache off) and warm, CPU render time and their image difference, at
    /// --samples per pixel, written to --csv.
    #[arg(long)]
    meshes: bool,
    /// Instead of the families: whole-process start-up, each scene rendered in a fresh
    /// `whitted render` with an empty driver cache (MESA_SHADER_CACHE_DIR, cold) and again
    /// with that cache (warm), at --width x --height and --samples; default scenes: cornell
    /// and a glass torus knot of 100,000 triangles in the box. Written to --csv.
    #[arg(long, conflicts_with_all = ["meshes", "scaling"])]
    pub(crate) start_up: bool,
    /// Samples per pixel of the --start-up, --meshes and --scaling renders (the families set
    /// their own).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=limits::MAX_SAMPLES as i64))]
    pub(crate) samples: u32,
    /// With --start-up: write the glass knot's scene and OBJ into this folder (and render
    /// them from there). With --meshes: also write each scene into a folder of this one (an OBJ file per
    /// material and scene.json), for another renderer to render the same scenes
    /// (tests/peers/mitsuba_whitted.py).
    #[arg(long, value_name = "DIR")]
    pub(crate) export: Option<PathBuf>,
    /// With --meshes or --scaling: the GPU traversals to time each mesh scene with, one row
    /// each, e.g. `--accel software,hardware` (hardware needs an adapter with ray queries).
    #[arg(long, value_enum, value_delimiter = ',', default_value = "software")]
    pub(crate) accel: Vec<super::AccelArg>,
}

/// A family's name, as [`bench::FAMILIES`] spells it.
fn parse_family(s: &str) -> std::result::Result<&'static str, String> {
    bench::FAMILIES
        .iter()
        .find(|f| **f == s)
        .copied()
        .ok_or_else(|| {
            format!(
                "no family `{s}`: the families are {}",
                bench::FAMILIES.join(", ")
            )
        })
}

/// `whitted bench`: the families, or with --scaling or --meshes the mesh runs.
pub(crate) fn bench(args: BenchArgs) -> Result<()> {
    if args.csv.extension().and_then(|e| e.to_str()) != Some("csv") {
        anyhow::bail!(
            "{}: the table file's name must end in .csv",
            args.csv.display()
        );
    }
    // Both outputs are prepared before the bench runs and written only at its end.
    let csv_out = PendingFile::create(&args.csv)?;
    let plot_out = if args.scaling || args.meshes || args.start_up {
        None
    } else {
        bench::check_plot_path(&args.plot)?;
        Some(PendingFile::create(&args.plot)?)
    };
    if args.export.is_some() && !(args.meshes || args.start_up) {
        anyhow::bail!("--export is for --meshes and --start-up");
    }
    if args.samples != 1 && !(args.meshes || args.scaling || args.start_up) {
        anyhow::bail!(
            "--samples is for --meshes, --scaling and --start-up (the families choose their own)"
        );
    }
    if !args.families.is_empty() && (args.meshes || args.scaling || args.start_up) {
        anyhow::bail!("--families is for the families (without --meshes, --scaling or --start-up)");
    }
    if args.start_up {
        return startup::start_up(&args, csv_out);
    }
    let scenes = scenes(&args)?;
    let t = Instant::now();
    let gpu = super::open_gpu(&args.adapter)?;
    let device_ms = t.elapsed().as_secs_f64() * 1e3;
    match plot_out {
        // Only the families draw a plot.
        None => mesh_runs(&args, &gpu, csv_out),
        Some(plot_out) => families(&args, &gpu, &scenes, device_ms, csv_out, plot_out),
    }
}

/// The scenes named on the command line (or the default three) at the bench's size, each
/// under its short name, checked for memory before anything is rendered.
fn scenes(args: &BenchArgs) -> Result<Vec<(String, Scene)>> {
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
        // A camera path is measured at its first frame.
        let mut scene = Scene::open(n)?.frame(0);
        // Every render of the bench is at its own size.
        scene.render.width = args.width;
        scene.render.height = args.height;
        check_memory(&scene, Work::Compare)?;
        let short = std::path::Path::new(n)
            .file_stem()
            .map_or(n.clone(), |s| s.to_string_lossy().into_owned());
        scenes.push((short, scene));
    }
    Ok(scenes)
}

/// The scaling or the meshes run: a table line per mesh scene as it is measured, then the CSV.
fn mesh_runs(args: &BenchArgs, gpu: &GpuRenderer, csv_out: PendingFile) -> Result<()> {
    let options = bench::Options {
        width: args.width,
        height: args.height,
        runs: args.runs as usize,
        reference_samples: 1,
        samples: args.samples,
        accels: args.accel.iter().map(|&a| a.into()).collect(),
        ..bench::Options::default()
    };
    say!(
        "{} on gpu [{}]: {}x{}, {} spp, warm: median of {} runs after the first; cold: the first, in a renderer of its own; {}",
        if args.meshes { "meshes" } else { "scaling" },
        gpu.adapter_summary(),
        args.width,
        args.height,
        args.samples,
        args.runs,
        super::driver_cache()
    );
    say!("{}", bench::ScaleRow::table_header());
    let mut print = |r: &bench::ScaleRow| say!("{}", r.table_line());
    let rows = if args.meshes {
        bench::meshes(gpu, &options, args.export.as_deref(), &mut print)?
    } else {
        bench::scaling(
            gpu,
            &[1_000, 10_000, 100_000, 1_000_000],
            &options,
            &mut print,
        )?
    };
    csv_out.commit(bench::scale_csv(&rows).as_bytes())?;
    say!(
        "wrote {}",
        whitted::escape(&args.csv.to_string_lossy(), 2000)
    );
    Ok(())
}

/// The families: a table line per configuration as it is measured, then the CSV and the plot.
fn families(
    args: &BenchArgs,
    gpu: &GpuRenderer,
    scenes: &[(String, Scene)],
    device_ms: f64,
    csv_out: PendingFile,
    plot_out: PendingFile,
) -> Result<()> {
    let options = bench::Options {
        width: args.width,
        height: args.height,
        runs: args.runs as usize,
        reference_samples: args.reference_samples,
        samples: 1,
        families: if args.families.is_empty() {
            bench::FAMILIES.to_vec()
        } else {
            args.families.clone()
        },
        ..bench::Options::default()
    };
    say!(
        "bench on gpu [{}]: device created in {device_ms:.0} ms; {}x{}, median of {} runs after a warm-up (first ms; each scene in a renderer of its own); {}",
        gpu.adapter_summary(),
        options.width,
        options.height,
        options.runs,
        super::driver_cache()
    );
    say!(
        "(compile ms = first ms - ms: the first render's extra time, the pipeline's creation \
         in it; driver ms: the part of the first render the driver spent compiling, which a \
         later row of the same shader takes from the driver's cache)"
    );
    say!("{}", bench::Row::table_header());
    let rows = bench::run(gpu, scenes, &options, &mut |r| say!("{}", r.table_line()))?;
    let equal = bench::equal_error(&rows);
    if !equal.is_empty() {
        say!("adaptive at equal error (RMSE against the same converged reference):");
        for e in &equal {
            say!("  {}", e.words());
        }
    }
    // The plot is encoded first: if that fails, neither file is replaced.
    let plot_bytes = bench::plot(&rows, &options, &args.plot)?;
    csv_out.commit(bench::csv(&rows).as_bytes())?;
    plot_out.commit(&plot_bytes)?;
    say!(
        "wrote {} and {}",
        whitted::escape(&args.csv.to_string_lossy(), 2000),
        whitted::escape(&args.plot.to_string_lossy(), 2000)
    );
    Ok(())
}
