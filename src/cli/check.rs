//! `whitted check`: the parity suite as a tool for driver and CI engineers. Each scene (the
//! built-in suite, or the files given) is rendered on the GPU and on the CPU reference and
//! judged against its bounds (the suite's table, a file's `[check]` table, or the defaults);
//! one line per result, a total, and the reports CI reads (JSON, JUnit XML, deqp-runner's
//! CSV), with a baseline of expected failures and a negative control.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use anyhow::Result;
use clap::Args;

mod report;
mod run;

use super::{AccelArg, AdapterArgs};
use report::{csv_report, json_report, junit_report};
use run::{print_line, run_case};
use whitted::parity::{Bounds, Measures, Verdict};
use whitted::{GpuRenderer, Scene};

#[derive(Args)]
pub(crate) struct CheckArgs {
    /// Scene files (.toml), names of the built-in suite (`--list`: each with its bounds) or
    /// built-in scene names to check, a file against its `[check]` bounds (or the defaults).
    /// None: the whole built-in suite, each scene with the bounds the project's tests hold it
    /// to.
    #[arg(value_name = "SCENE")]
    scenes: Vec<String>,
    /// Print the built-in suite (names, bounds, what each tests) and exit.
    #[arg(long)]
    list: bool,
    /// The GPU traversals to check each scene with, e.g. `software,hardware` (a result per
    /// scene and traversal). Default: each scene's own (`[render] accel`, auto).
    #[arg(long, value_delimiter = ',', value_enum)]
    accel: Vec<AccelArg>,
    /// Write the results as JSON: the program, adapter, wgpu's version and the date, then a
    /// record per result (status, measures, bounds, worst pixel, rays, times, scene hash).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the results as JUnit XML (a testcase per result, a failure element with the
    /// reason, the adapter as properties).
    #[arg(long, value_name = "FILE")]
    junit: Option<PathBuf>,
    /// Write the results in deqp-runner's CSV form:
    /// `name,Pass|Fail|ExpectedFail|UnexpectedPass|Crash,seconds`.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// For each result that is not a pass, write both images and the difference sheet
    /// (`compare --diff`'s) into DIR as NAME-cpu.png, NAME-gpu.png and NAME-sheet.png.
    #[arg(long, value_name = "DIR")]
    artifacts: Option<PathBuf>,
    /// Expected failures, a line `name,Fail` each (deqp-runner's form; `#` starts a comment).
    /// A listed scene that fails is an expected fail and does not fail the run; one that
    /// passes is an unexpected pass, and fails it.
    #[arg(long, value_name = "FILE")]
    baseline: Option<PathBuf>,
    /// Run every scene a second time with a known fault put into the GPU side's scene: the
    /// first of its first light moved by 2% of the scene's size, its first object moved by 5%
    /// of its own, or that object's material 5% darker, that the CPU reference's image shows.
    /// Passes only if every scene's bounds catch their fault (it prints how many did).
    #[arg(long)]
    negative_control: bool,
    #[command(flatten)]
    adapter: AdapterArgs,
}

/// A result's status, in the reports' words.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Status {
    Pass,
    Fail,
    ExpectedFail,
    UnexpectedPass,
    /// The scene could not be rendered (an error of the library: refused, device lost).
    Error,
    /// A panic while it rendered.
    Crash,
}

impl Status {
    fn json(self) -> &'static str {
        match self {
            Status::Pass => "pass",
            Status::Fail => "fail",
            Status::ExpectedFail => "expected-fail",
            Status::UnexpectedPass => "unexpected-pass",
            Status::Error => "error",
            Status::Crash => "crash",
        }
    }
    /// deqp-runner's word (an error result is a Crash there: it has no other).
    fn csv(self) -> &'static str {
        match self {
            Status::Pass => "Pass",
            Status::Fail => "Fail",
            Status::ExpectedFail => "ExpectedFail",
            Status::UnexpectedPass => "UnexpectedPass",
            Status::Error | Status::Crash => "Crash",
        }
    }
    fn line(self) -> &'static str {
        match self {
            Status::Pass => "PASS",
            Status::Fail => "FAIL",
            Status::ExpectedFail => "XFAIL",
            Status::UnexpectedPass => "UPASS",
            Status::Error => "ERROR",
            Status::Crash => "CRASH",
        }
    }
    /// Whether the run can still succeed with this result.
    fn expected(self) -> bool {
        matches!(self, Status::Pass | Status::ExpectedFail)
    }
}

/// One scene to check.
struct Case {
    name: String,
    scene: std::result::Result<Scene, String>,
    bounds: Bounds,
    /// Where its bounds come from: `suite`, `[check]`, `default`.
    bounds_from: &'static str,
}

/// One result.
struct Outcome {
    name: String,
    status: Status,
    /// Why, in words (the deciding measure, or the error).
    reason: String,
    verdict: Option<Verdict>,
    measures: Option<Measures>,
    bounds: Bounds,
    bounds_from: &'static str,
    /// The worst pixel: x, y, the CPU's and the GPU's values.
    worst: Option<(u32, u32, [f32; 3], [f32; 3])>,
    seconds: f64,
    cpu_seconds: f64,
    gpu_seconds: f64,
    hash: Option<String>,
    /// The fault of a negative-control run.
    fault: Option<String>,
}

/// `whitted check`.
pub(crate) fn check(args: CheckArgs) -> Result<ExitCode> {
    if args.list {
        list_suite();
        return Ok(ExitCode::SUCCESS);
    }
    // Everything a report needs is checked before anything runs: a bad baseline or an
    // unwritable path is one line and no report at all.
    let baseline = match &args.baseline {
        Some(p) => read_baseline(p)?,
        None => BTreeMap::new(),
    };
    let outputs = outputs(&args)?;
    let cases = cases(&args.scenes)?;
    let mut gpu = super::open_gpu(&args.adapter)?;
    let what = match (args.scenes.is_empty(), cases.len()) {
        (true, n) => format!("the built-in suite ({n} scenes)"),
        (false, 1) => "1 scene".to_string(),
        (false, n) => format!("{n} scenes"),
    };
    say!(
        "check {what} on gpu [{}] against the cpu reference (f64)",
        gpu.adapter_summary()
    );
    let started = Instant::now();
    let runs = runs(&cases, &args.accel);
    warn_of_stale(&baseline, &runs);
    let mut results = Vec::new();
    for (case, accel, name) in &runs {
        let mut r = run_case(&gpu, case, *accel, name, None, args.artifacts.as_deref());
        renew_if_lost(&mut gpu, &r);
        if baseline.contains_key(name) {
            r.status = match r.status {
                Status::Pass => Status::UnexpectedPass,
                _ => Status::ExpectedFail,
            };
        }
        print_line(&r);
        results.push(r);
    }
    let control = match args.negative_control {
        true => negative_control(&mut gpu, &runs, &results),
        false => Vec::new(),
    };
    let elapsed = started.elapsed().as_secs_f64();
    let caught = control.iter().filter(|c| c.1).count();
    print_total(&results, elapsed);
    if args.negative_control {
        say!(
            "negative control: caught {caught} of {} faults{}",
            control.len(),
            if caught == control.len() {
                ""
            } else {
                " (a scene whose bounds miss its fault tests nothing)"
            }
        );
    }
    let info = gpu.adapter_info().clone();
    for (path, pending) in outputs {
        let text = if Some(&path) == args.json.as_ref() {
            json_report(&info, &results, &control, elapsed)
        } else if Some(&path) == args.junit.as_ref() {
            junit_report(&info, &results, &control, elapsed)?
        } else {
            csv_report(&results, &control)
        };
        pending.commit(text.as_bytes())?;
    }
    let errors = (results.iter()).any(|r| matches!(r.status, Status::Error | Status::Crash));
    let unexpected = results.iter().any(|r| !r.status.expected());
    Ok(if errors {
        ExitCode::FAILURE
    } else if unexpected || caught < control.len() {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
}

/// The reports' files, created (as temporary files) before anything runs, and the
/// artifacts' folder.
fn outputs(args: &CheckArgs) -> Result<Vec<(PathBuf, whitted::fsio::PendingFile)>> {
    let mut outputs: Vec<(PathBuf, whitted::fsio::PendingFile)> = Vec::new();
    for p in [&args.json, &args.junit, &args.csv].into_iter().flatten() {
        if outputs.iter().any(|(q, _)| q == p) {
            anyhow::bail!(
                "{}: named for two reports (--json, --junit, --csv); give each its own file",
                whitted::escape(&p.to_string_lossy(), 200)
            );
        }
        outputs.push((p.clone(), whitted::fsio::PendingFile::create(p)?));
    }
    if let Some(dir) = &args.artifacts {
        if dir.exists() && !dir.is_dir() {
            anyhow::bail!(
                "--artifacts {}: that is a file; name a folder (it is made if missing)",
                whitted::escape(&dir.to_string_lossy(), 200)
            );
        }
        std::fs::create_dir_all(dir).map_err(|e| {
            anyhow::anyhow!(
                "--artifacts {}: {e}",
                whitted::escape(&dir.to_string_lossy(), 200)
            )
        })?;
    }
    Ok(outputs)
}

/// Each case with each traversal asked for, and the result's name (`NAME@software` where
/// there are several).
fn runs<'a>(cases: &'a [Case], accel: &[AccelArg]) -> Vec<(&'a Case, Option<AccelArg>, String)> {
    let accels: Vec<Option<AccelArg>> = match accel.is_empty() {
        true => vec![None],
        false => accel.iter().map(|a| Some(*a)).collect(),
    };
    let mut out = Vec::new();
    for case in cases {
        for a in &accels {
            let name = match a {
                Some(a) if accels.len() > 1 => format!("{}@{}", case.name, accel_name(*a)),
                _ => case.name.clone(),
            };
            out.push((case, *a, name));
        }
    }
    out
}

/// One line naming the baseline's entries that no run of this check has (a typo, a scene no
/// longer run), which would otherwise go unnoticed.
fn warn_of_stale(baseline: &BTreeMap<String, String>, runs: &[(&Case, Option<AccelArg>, String)]) {
    let stale: Vec<&str> = (baseline.keys())
        .filter(|k| !runs.iter().any(|(_, _, n)| n == *k))
        .map(String::as_str)
        .collect();
    if !stale.is_empty() {
        tell!(
            "warning: the baseline lists {} name{} this run has no result of (a typo, or a \
             scene no longer run): {}",
            stale.len(),
            if stale.len() == 1 { "" } else { "s" },
            stale
                .iter()
                .take(10)
                .map(|s| whitted::escape(s, 80))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
}

/// A lost device is that scene's crash; the next scene gets a new device.
fn renew_if_lost(gpu: &mut GpuRenderer, r: &Outcome) {
    if r.status == Status::Crash
        && let Ok(g) = gpu.fresh()
    {
        *gpu = g;
    }
}

/// Every run again with its fault in the GPU's scene: each with whether its bounds caught it.
/// Only the runs whose result without the fault passed are tried: a fault in a scene that
/// fails, errs or crashes already proves nothing (they are said to be skipped).
fn negative_control(
    gpu: &mut GpuRenderer,
    runs: &[(&Case, Option<AccelArg>, String)],
    results: &[Outcome],
) -> Vec<(String, bool, Outcome)> {
    say!("negative control: each scene again with a fault put into the GPU's scene");
    let mut control = Vec::new();
    for ((case, accel, name), clean) in runs.iter().zip(results) {
        if !matches!(clean.status, Status::Pass | Status::UnexpectedPass) {
            say!(
                "  SKIPPED {name}: its result without the fault is {} (a fault there proves nothing)",
                clean.status.line()
            );
            continue;
        }
        let r = run_case(gpu, case, *accel, name, Some(()), None);
        renew_if_lost(gpu, &r);
        let caught = matches!(r.status, Status::Fail);
        say!(
            "  {:<7} {name}: {}{}",
            if caught { "CAUGHT" } else { "MISSED" },
            r.fault.as_deref().unwrap_or("no fault could be put in"),
            if caught {
                format!(" ({})", r.reason)
            } else {
                format!(": {}", r.reason)
            }
        );
        control.push((name.clone(), caught, r));
    }
    control
}

fn print_total(results: &[Outcome], seconds: f64) {
    let count = |s: Status| results.iter().filter(|r| r.status == s).count();
    say!(
        "total: {} results: {} pass, {} fail, {} expected fail, {} unexpected pass, {} error \
         ({seconds:.1} s)",
        results.len(),
        count(Status::Pass),
        count(Status::Fail),
        count(Status::ExpectedFail),
        count(Status::UnexpectedPass),
        count(Status::Error) + count(Status::Crash),
    );
}

fn accel_name(a: AccelArg) -> &'static str {
    match a {
        AccelArg::Auto => "auto",
        AccelArg::Software => "software",
        AccelArg::Hardware => "hardware",
    }
}

/// The built-in suite, as `--list` prints it.
fn list_suite() {
    for e in whitted::parity::suite::SUITE {
        let bounds: Vec<String> = e
            .bounds
            .entries()
            .iter()
            .map(|(k, v)| format!("{k}={}", whitted::parity::figure(*v)))
            .collect();
        say!("{:<22} {}: {}", e.name, bounds.join(" "), e.about);
    }
}

/// The scenes to check: the built-in suite, or each SCENE with its own bounds.
fn cases(specs: &[String]) -> Result<Vec<Case>> {
    if specs.is_empty() {
        return Ok(whitted::parity::suite::SUITE
            .iter()
            .map(|e| Case {
                name: e.name.to_string(),
                scene: e.scene().map_err(|e| e.to_string()),
                bounds: e.bounds,
                bounds_from: "suite",
            })
            .collect());
    }
    let mut names: Vec<String> = Vec::new();
    let mut out = Vec::new();
    for spec in specs {
        // A name of the built-in suite (`cornell_256`) is that scene with its bounds, unless a
        // file of that name is there.
        if let Ok(e) = whitted::parity::suite::entry_named(spec)
            && !Path::new(spec).exists()
        {
            let name = unique(&names, e.name);
            names.push(name.clone());
            out.push(Case {
                name,
                scene: e.scene().map_err(|e| e.to_string()),
                bounds: e.bounds,
                bounds_from: "suite",
            });
            continue;
        }
        let stem = Path::new(spec)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| spec.clone());
        let name = unique(&names, &stem);
        names.push(name.clone());
        // A scene that does not load (a bad [check] key among its faults) is bad input: one
        // line, before anything is rendered or any report written.
        let scene = Scene::open(spec)?;
        let (bounds, bounds_from) = match scene.check {
            Some(b) => (b, "[check]"),
            None => (Bounds::DEFAULT, "default"),
        };
        out.push(Case {
            name,
            scene: Ok(scene),
            bounds,
            bounds_from,
        });
    }
    Ok(out)
}

/// `stem`, or `stem~2`, `stem~3`, ... where one of `names` is it already: two files of one
/// stem (a/x.toml, b/x.toml), or a suite scene named twice, would report under one name.
fn unique(names: &[String], stem: &str) -> String {
    let mut name = stem.to_string();
    let mut k = 2;
    while names.contains(&name) {
        name = format!("{stem}~{k}");
        k += 1;
    }
    name
}

/// A baseline file: `name,Fail` a line (deqp-runner's), blank lines and `#` comments
/// skipped; any other line is an error naming its line number.
fn read_baseline(path: &Path) -> Result<BTreeMap<String, String>> {
    let shown = whitted::escape(&path.to_string_lossy(), 200);
    let text = std::fs::read(path).map_err(|e| anyhow::anyhow!("--baseline {shown}: {e}"))?;
    let text = String::from_utf8(text)
        .map_err(|_| anyhow::anyhow!("--baseline {shown}: not UTF-8 text"))?;
    let mut out = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        // A `#` starts a comment, on a line of its own or after an entry.
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let bad = |why: &str| {
            anyhow::anyhow!(
                "--baseline {shown}:{}: {why}, got `{}` (each line is `name,Fail`, as \
                 deqp-runner's baselines)",
                i + 1,
                whitted::escape(line, 80)
            )
        };
        let Some((name, status)) = line.split_once(',') else {
            return Err(bad("no comma"));
        };
        // A results line of deqp-runner's or this program's CSV (`name,Fail,0.52`) is taken
        // as it is: its further columns are left.
        let status = status.split(',').next().unwrap_or("");
        let (name, status) = (name.trim(), status.trim());
        if name.is_empty() {
            return Err(bad("no scene name"));
        }
        // Crash and the other statuses of deqp-runner's baselines mean the same here: the
        // result may be anything but a pass.
        // A results CSV given as a baseline: its passes expect nothing.
        if ["Pass", "UnexpectedPass", "Skip"].contains(&status) {
            continue;
        }
        if !["Fail", "Crash", "Flake", "Timeout", "ExpectedFail"].contains(&status) {
            return Err(bad(&format!(
                "the status must be Fail, Crash, Flake or Timeout, not `{}`",
                whitted::escape(status, 40)
            )));
        }
        out.insert(name.to_string(), "Fail".to_string());
    }
    Ok(out)
}
