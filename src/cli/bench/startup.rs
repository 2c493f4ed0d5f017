//! `whitted bench --start-up`: whole-process start-up, cold (an empty driver cache) and warm
//! (the same cache again), each render a child `whitted render` whose time is taken from
//! outside, with the driver's compile time its summary line reports.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};

use super::BenchArgs;
use whitted::fsio::PendingFile;

/// The start-up bench's own scene: the Cornell box with a glass torus knot of 100,000
/// triangles in place of its spheres (`whitted::mesh::torus_knot(1250, 40)`), written with its
/// OBJ into the bench's folder.
const KNOT_SCENE: &str = include_str!("startup_knot.toml");

/// One scene's start-up: medians over the runs.
struct Row {
    name: String,
    cold_s: f64,
    cold_driver_s: f64,
    warm_s: f64,
    warm_driver_s: f64,
}

/// The driver's compile time in a summary line ("... of which driver 0.123 s ..."), if any.
fn driver_seconds(summary: &str) -> Option<f64> {
    let rest = &summary[summary.find("of which driver ")? + "of which driver ".len()..];
    rest.split_whitespace().next()?.parse().ok()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied().unwrap_or(f64::NAN)
}

/// Renders `scene` in a child process with the driver cache in `cache`: its wall time and
/// the driver compile time it reports.
fn child(scene: &str, args: &BenchArgs, dir: &Path, cache: &Path) -> Result<(f64, f64)> {
    let exe = std::env::current_exe().context("finding the whitted binary")?;
    let out = dir.join("start-up.png");
    let start = Instant::now();
    let run = Command::new(exe)
        .arg("render")
        .arg("-o")
        .arg(&out)
        .args(["--width", &args.width.to_string()])
        .args(["--height", &args.height.to_string()])
        .args(["--samples", &args.samples.to_string()])
        // The scene last, after `--`: a name that begins with `-` is not a flag.
        .arg("--")
        .arg(scene)
        .env("MESA_SHADER_CACHE_DIR", cache)
        .output()
        .context("starting a whitted render")?;
    let wall = start.elapsed().as_secs_f64();
    let stderr = String::from_utf8_lossy(&run.stderr);
    if !run.status.success() {
        bail!("rendering {scene} failed: {}", stderr.trim());
    }
    let stdout = String::from_utf8_lossy(&run.stdout);
    let driver = stdout
        .lines()
        .chain(stderr.lines())
        .find_map(driver_seconds)
        .unwrap_or(f64::NAN);
    Ok((wall, driver))
}

/// The start-up bench: the scenes named (default: cornell and the glass knot), each rendered
/// --runs times in a fresh process with an empty driver cache and again with that cache.
pub(crate) fn start_up(args: &BenchArgs, csv_out: PendingFile) -> Result<()> {
    let dir = tempfile::Builder::new()
        .prefix("whitted-start-up-")
        .tempdir()
        .context("making the bench's folder")?;
    let scenes = scenes(args, dir.path())?;
    say!(
        "start-up: {}x{}, {} spp, whole process (`whitted render`), median of {} runs; cold: an empty MESA_SHADER_CACHE_DIR, warm: the same one again",
        args.width,
        args.height,
        args.samples,
        args.runs
    );
    say!("scene              | cold s | driver s | warm s | driver s");
    let mut rows = Vec::new();
    for (name, spec) in &scenes {
        let row = measure(name, spec, args, dir.path(), rows.len())?;
        say!(
            "{:<18} | {:>6.3} | {:>8.3} | {:>6.3} | {:>8.3}",
            row.name,
            row.cold_s,
            row.cold_driver_s,
            row.warm_s,
            row.warm_driver_s
        );
        rows.push(row);
    }
    csv_out.commit(csv(&rows, args).as_bytes())?;
    say!(
        "wrote {}",
        whitted::escape(&args.csv.to_string_lossy(), 2000)
    );
    Ok(())
}

/// The scenes measured, each as its name in the table and what `whitted render` is given:
/// those named, or by default cornell and the glass knot, written into `--export`'s folder
/// or `dir`.
fn scenes(args: &BenchArgs, dir: &Path) -> Result<Vec<(String, String)>> {
    if args.export.is_some() && !args.scenes.is_empty() {
        bail!("--export writes the start-up bench's own scene: name no scenes with it");
    }
    if !args.scenes.is_empty() {
        return Ok(args.scenes.iter().map(|s| (s.clone(), s.clone())).collect());
    }
    let knot_dir = args.export.as_deref().unwrap_or(dir);
    std::fs::create_dir_all(knot_dir).with_context(|| format!("making {}", knot_dir.display()))?;
    write_knot(knot_dir)?;
    Ok(vec![
        ("cornell".into(), "cornell".into()),
        (
            "glass knot 100k".into(),
            knot_dir.join("knot.toml").to_string_lossy().into_owned(),
        ),
    ])
}

/// The scene `spec`'s row: the medians of --runs pairs of runs, each pair with a driver cache
/// of its own (the `index`-th scene's), empty for the first run (cold), filled for the second.
fn measure(name: &str, spec: &str, args: &BenchArgs, dir: &Path, index: usize) -> Result<Row> {
    let (mut cold, mut cold_d, mut warm, mut warm_d) = (vec![], vec![], vec![], vec![]);
    for run in 0..args.runs {
        let cache: PathBuf = dir.join(format!("cache-{index}-{run}"));
        std::fs::create_dir_all(&cache).context("making a driver cache folder")?;
        let (c, cd) = child(spec, args, dir, &cache)?;
        let (w, wd) = child(spec, args, dir, &cache)?;
        cold.push(c);
        cold_d.push(cd);
        warm.push(w);
        warm_d.push(wd);
    }
    Ok(Row {
        name: name.to_string(),
        cold_s: median(cold),
        cold_driver_s: median(cold_d),
        warm_s: median(warm),
        warm_driver_s: median(warm_d),
    })
}

/// The CSV of the start-up bench's rows.
fn csv(rows: &[Row], args: &BenchArgs) -> String {
    let mut csv =
        String::from("scene,width,height,samples,cold_s,cold_driver_s,warm_s,warm_driver_s\n");
    for r in rows {
        csv.push_str(&format!(
            "{},{},{},{},{:.4},{:.4},{:.4},{:.4}\n",
            r.name.replace(',', " "),
            args.width,
            args.height,
            args.samples,
            r.cold_s,
            r.cold_driver_s,
            r.warm_s,
            r.warm_driver_s
        ));
    }
    csv
}

/// Writes the glass knot's OBJ and scene file into `dir`.
fn write_knot(dir: &Path) -> Result<()> {
    use std::fmt::Write;
    // Placed as `bench --meshes` places its meshes.
    let knot = whitted::bench::in_the_box(&whitted::mesh::torus_knot(1250, 40));
    let mut obj = String::with_capacity(knot.len() * 100);
    for (i, t) in knot.iter().enumerate() {
        for v in t {
            let _ = writeln!(obj, "v {} {} {}", v.x, v.y, v.z);
        }
        let k = 3 * i + 1;
        let _ = writeln!(obj, "f {} {} {}", k, k + 1, k + 2);
    }
    std::fs::write(dir.join("knot.obj"), obj).context("writing the knot's OBJ")?;
    std::fs::write(dir.join("knot.toml"), KNOT_SCENE).context("writing the knot's scene")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_driver_time_is_read_from_the_summary_line() {
        let line =
            "gpu 8x8 1 spp: 0.5 s (shader compile 0.400 s, of which driver 0.250 s), 64 rays";
        assert_eq!(super::driver_seconds(line), Some(0.25));
        assert_eq!(super::driver_seconds("cpu 8x8 1 spp: 0.5 s, 64 rays"), None);
    }
}
