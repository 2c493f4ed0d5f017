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

use super::{AccelArg, AdapterArgs, Progress};
use whitted::parity::{Bounds, Measures, Verdict, judge};
use whitted::{Backend, GpuRenderer, Region, Scene};

#[derive(Args)]
pub(crate) struct CheckArgs {
    /// Scene files (.toml) or built-in scene names to check, each against its `[check]`
    /// bounds (or the defaults). None: the built-in suite, each scene with the bounds the
    /// project's tests hold it to (`--list` shows them).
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
    /// Write the results in deqp-runner's CSV form: `name,Pass|Fail|ExpectedFail|
    /// UnexpectedPass|Crash,seconds`.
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
    /// Run the suite a second time with a known fault put into the GPU side's scene (its
    /// first light moved by 2% of the scene's size, or, with no light, its first object by 5%
    /// of its own): passes only if every scene's bounds catch their fault.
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
    let mut outputs = Vec::new();
    for p in [&args.json, &args.junit, &args.csv].into_iter().flatten() {
        outputs.push((p.clone(), whitted::fsio::PendingFile::create(p)?));
    }
    if let Some(dir) = &args.artifacts {
        std::fs::create_dir_all(dir).map_err(|e| {
            anyhow::anyhow!(
                "--artifacts {}: {e}",
                whitted::escape(&dir.to_string_lossy(), 200)
            )
        })?;
    }
    let cases = cases(&args.scenes)?;
    let mut gpu = super::open_gpu(&args.adapter)?;
    say!(
        "check {} on gpu [{}] against the cpu reference (f64)",
        if args.scenes.is_empty() {
            format!("the built-in suite ({} scenes)", cases.len())
        } else {
            format!(
                "{} scene{}",
                cases.len(),
                if cases.len() == 1 { "" } else { "s" }
            )
        },
        gpu.adapter_summary()
    );
    let accels: Vec<Option<AccelArg>> = if args.accel.is_empty() {
        vec![None]
    } else {
        args.accel.iter().map(|a| Some(*a)).collect()
    };
    let started = Instant::now();
    let mut results = Vec::new();
    for case in &cases {
        for accel in &accels {
            let name = match accel {
                Some(a) if accels.len() > 1 => format!("{}@{}", case.name, accel_name(*a)),
                _ => case.name.clone(),
            };
            let mut r = run_case(&gpu, case, *accel, &name, None, args.artifacts.as_deref());
            // A lost device is that scene's crash; the next scene gets a new device.
            if r.status == Status::Crash
                && let Ok(g) = gpu.fresh()
            {
                gpu = g;
            }
            if let Some(expected) = baseline.get(&name) {
                r.status = match r.status {
                    Status::Fail if expected == "Fail" => Status::ExpectedFail,
                    Status::Pass => Status::UnexpectedPass,
                    s => s,
                };
            }
            print_line(&r);
            results.push(r);
        }
    }
    let mut control = Vec::new();
    if args.negative_control {
        say!("negative control: each scene again with a fault put into the GPU's scene");
        for case in &cases {
            for accel in &accels {
                let name = match accel {
                    Some(a) if accels.len() > 1 => {
                        format!("{}@{}", case.name, accel_name(*a))
                    }
                    _ => case.name.clone(),
                };
                let r = run_case(&gpu, case, *accel, &name, Some(()), None);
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
                control.push((name, caught, r));
            }
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let count = |s: Status| results.iter().filter(|r| r.status == s).count();
    say!(
        "total: {} results: {} pass, {} fail, {} expected fail, {} unexpected pass, {} error \
         ({:.1} s)",
        results.len(),
        count(Status::Pass),
        count(Status::Fail),
        count(Status::ExpectedFail),
        count(Status::UnexpectedPass),
        count(Status::Error) + count(Status::Crash),
        elapsed
    );
    let caught = control.iter().filter(|c| c.1).count();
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
            junit_report(&info, &results, elapsed)?
        } else {
            csv_report(&results)
        };
        pending.commit(text.as_bytes())?;
    }
    let errors = results
        .iter()
        .any(|r| matches!(r.status, Status::Error | Status::Crash));
    let unexpected = results.iter().any(|r| !r.status.expected());
    Ok(if errors {
        ExitCode::FAILURE
    } else if unexpected || caught < control.len() {
        ExitCode::from(3)
    } else {
        ExitCode::SUCCESS
    })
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
        let stem = Path::new(spec)
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| spec.clone());
        // Two files of one stem (a/x.toml, b/x.toml) would report under one name.
        let mut name = stem.clone();
        let mut k = 2;
        while names.contains(&name) {
            name = format!("{stem}~{k}");
            k += 1;
        }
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

/// A baseline file: `name,Fail` a line (deqp-runner's), blank lines and `#` comments
/// skipped; any other line is an error naming its line number.
fn read_baseline(path: &Path) -> Result<BTreeMap<String, String>> {
    let shown = whitted::escape(&path.to_string_lossy(), 200);
    let text = std::fs::read(path).map_err(|e| anyhow::anyhow!("--baseline {shown}: {e}"))?;
    let text = String::from_utf8(text)
        .map_err(|_| anyhow::anyhow!("--baseline {shown}: not UTF-8 text"))?;
    let mut out = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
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
        let (name, status) = (name.trim(), status.trim());
        if name.is_empty() {
            return Err(bad("no scene name"));
        }
        // Crash and the other statuses of deqp-runner's baselines are read as Fail: this
        // suite tells them apart only in its reports.
        if !["Fail", "Crash", "Flake", "Timeout"].contains(&status) {
            return Err(bad("the status must be Fail (or Crash, Flake, Timeout)"));
        }
        out.insert(name.to_string(), "Fail".to_string());
    }
    Ok(out)
}

/// Renders `case` (with the traversal `accel`) on both backends and judges it; with
/// `fault`, the GPU's scene has the negative control's fault put in.
fn run_case(
    gpu: &GpuRenderer,
    case: &Case,
    accel: Option<AccelArg>,
    name: &str,
    fault: Option<()>,
    artifacts: Option<&Path>,
) -> Outcome {
    let t = Instant::now();
    let mut out = Outcome {
        name: name.to_string(),
        status: Status::Error,
        reason: String::new(),
        verdict: None,
        measures: None,
        bounds: case.bounds,
        bounds_from: case.bounds_from,
        worst: None,
        seconds: 0.0,
        cpu_seconds: 0.0,
        gpu_seconds: 0.0,
        hash: None,
        fault: None,
    };
    let mut scene = match &case.scene {
        Ok(s) => s.clone(),
        Err(e) => {
            out.reason = e.clone();
            return out;
        }
    };
    if let Some(a) = accel {
        scene.render.accel = whitted::Accel::from(a);
    }
    out.hash = Some(format!("{:016x}", whitted::render_id(&scene, "check")));
    let gpu_scene = match fault {
        None => scene.clone(),
        Some(()) => match visible_fault(&scene) {
            Some((s, what)) => {
                out.fault = Some(what);
                s
            }
            None => {
                out.reason = "no fault of the negative control shows in its reference image \
                              (moving its first light or object, darkening its material)"
                    .to_string();
                return out;
            }
        },
    };
    let render = || -> std::result::Result<_, String> {
        let bar = Progress::new();
        let progress = |done, total| bar.set(done, total);
        let region = Region::full(scene.render.width, scene.render.height);
        let tg = Instant::now();
        let (g, _) = Backend::Gpu(gpu, Default::default())
            .render_outcome(&gpu_scene, region, &progress)
            .map_err(|e| e.to_string())?;
        let gpu_s = tg.elapsed().as_secs_f64();
        let tc = Instant::now();
        let (c, _) = Backend::Cpu
            .render_outcome(&scene, region, &progress)
            .map_err(|e| e.to_string())?;
        Ok((c, g, tc.elapsed().as_secs_f64(), gpu_s))
    };
    let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(render));
    out.seconds = t.elapsed().as_secs_f64();
    let (cpu, g, cpu_s, gpu_s) = match rendered {
        Ok(Ok(r)) => r,
        Ok(Err(e)) => {
            if e.contains("device was lost") {
                out.status = Status::Crash;
            }
            out.reason = e;
            return out;
        }
        Err(panic) => {
            out.status = Status::Crash;
            out.reason = format!(
                "panicked: {}",
                panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("(no message)")
            );
            return out;
        }
    };
    (out.cpu_seconds, out.gpu_seconds) = (cpu_s, gpu_s);
    let report = match whitted::metrics::error_report(&cpu.image, &g.image) {
        Ok(r) => r,
        Err(e) => {
            out.reason = e.to_string();
            return out;
        }
    };
    let m = Measures {
        report,
        cpu_rays: cpu.stats.rays,
        gpu_rays: g.stats.rays,
    };
    let v = judge(&case.bounds, &m);
    out.status = if v.pass { Status::Pass } else { Status::Fail };
    out.reason = v.describe(&m);
    out.worst = report.worst.map(|i| {
        let w = cpu.image.width as usize;
        (
            (i % w) as u32,
            (i / w) as u32,
            cpu.image.pixels[i],
            g.image.pixels[i],
        )
    });
    if let (Some(dir), false) = (artifacts, v.pass)
        && let Err(e) = write_artifacts(dir, name, &cpu.image, &g.image)
    {
        tell!("warning: {name}: writing its images into --artifacts: {e}");
    }
    out.verdict = Some(v);
    out.measures = Some(m);
    out
}

/// The first of the negative control's faults ([`whitted::parity::faults`]) that the CPU
/// reference's image shows.
fn visible_fault(scene: &Scene) -> Option<(Scene, String)> {
    let clean = whitted::cpu::render(scene).ok()?.image;
    whitted::parity::faults(scene).into_iter().find(|(s, _)| {
        whitted::cpu::render(s).is_ok_and(|r| whitted::parity::visible(&clean, &r.image))
    })
}

/// NAME-cpu.png, NAME-gpu.png and NAME-sheet.png in `dir`.
fn write_artifacts(
    dir: &Path,
    name: &str,
    cpu: &whitted::Image,
    gpu: &whitted::Image,
) -> Result<()> {
    let safe: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "-_.@~".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    cpu.save(dir.join(format!("{safe}-cpu.png")))?;
    gpu.save(dir.join(format!("{safe}-gpu.png")))?;
    whitted::report::comparison_sheet(cpu, gpu, ["cpu (f64)", "gpu (f32)"])?
        .save(dir.join(format!("{safe}-sheet.png")))?;
    Ok(())
}

/// The result's line: status, name, what decided, the worst pixel, the rays.
fn print_line(r: &Outcome) {
    let mut line = format!("{:<5} {}: {}", r.status.line(), r.name, r.reason);
    if let Some((x, y, c, g)) = r.worst {
        let v = |p: [f32; 3]| format!("[{:.4}, {:.4}, {:.4}]", p[0], p[1], p[2]);
        line.push_str(&format!("; worst ({x}, {y}) cpu {} gpu {}", v(c), v(g)));
    }
    if let Some(m) = &r.measures {
        line.push_str(&format!("; rays cpu {} gpu {}", m.cpu_rays, m.gpu_rays));
    }
    line.push_str(&format!(" ({:.2} s)", r.seconds));
    say!("{line}");
}

/// Seconds since 1970 as an RFC 3339 date (UTC), without a date crate.
fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (days, rem) = (secs / 86400, secs % 86400);
    // Civil from days (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

fn adapter_json(info: &wgpu::AdapterInfo) -> serde_json::Value {
    serde_json::json!({
        "name": info.name,
        "api": whitted::gpu::api_name(info.backend),
        "driver": info.driver,
        "driver_info": info.driver_info,
        "device_type": whitted::gpu::device_type_name(info.device_type),
    })
}

fn finite(v: f64) -> serde_json::Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else if v.is_nan() {
        serde_json::Value::Null
    } else {
        // JSON has no infinity: PSNR of identical images.
        serde_json::json!(if v > 0.0 { "inf" } else { "-inf" })
    }
}

fn result_json(r: &Outcome) -> serde_json::Value {
    let bounds: serde_json::Map<String, serde_json::Value> = r
        .bounds
        .entries()
        .into_iter()
        .map(|(k, v)| (k.to_string(), finite(v)))
        .collect();
    let metrics = r.measures.as_ref().map(|m| {
        let d = &m.report.difference;
        serde_json::json!({
            "max_abs": finite(d.max_abs as f64),
            "rmse": finite(d.rmse),
            "psnr": finite(m.report.psnr),
            "flip_mean": finite(m.report.flip_mean as f64),
            "flip_p99": finite(m.report.flip_p99 as f64),
            "over_1_255": d.over_1_255 as f64 / d.pixels.max(1) as f64,
            "over_0_1": d.over_0_1 as f64 / d.pixels.max(1) as f64,
            "pixels": d.pixels,
            "non_finite_cpu": d.non_finite_a,
            "non_finite_gpu": d.non_finite_b,
            "ray_diff": finite(m.ray_diff()),
        })
    });
    serde_json::json!({
        "scene": r.name,
        "status": r.status.json(),
        "reason": r.reason,
        "decided_by": r.verdict.as_ref().and_then(|v| v.measure),
        "metrics": metrics,
        "bounds": bounds,
        "bounds_from": r.bounds_from,
        "worst": r.worst.map(|(x, y, c, g)| serde_json::json!({
            "x": x, "y": y,
            "cpu": c.map(|v| finite(v as f64)),
            "gpu": g.map(|v| finite(v as f64)),
        })),
        "rays": r.measures.as_ref().map(|m| serde_json::json!({"cpu": m.cpu_rays, "gpu": m.gpu_rays})),
        "seconds": { "total": r.seconds, "cpu": r.cpu_seconds, "gpu": r.gpu_seconds },
        "scene_hash": r.hash,
        "fault": r.fault,
    })
}

fn json_report(
    info: &wgpu::AdapterInfo,
    results: &[Outcome],
    control: &[(String, bool, Outcome)],
    seconds: f64,
) -> String {
    let mut v = serde_json::json!({
        "program": "whitted",
        "version": env!("CARGO_PKG_VERSION"),
        "wgpu_version": WGPU_VERSION,
        "date": now_rfc3339(),
        "adapter": adapter_json(info),
        "seconds": seconds,
        "results": results.iter().map(result_json).collect::<Vec<_>>(),
    });
    if !control.is_empty() {
        v["negative_control"] = serde_json::json!({
            "caught": control.iter().filter(|c| c.1).count(),
            "of": control.len(),
            "results": control.iter().map(|(_, caught, r)| {
                let mut j = result_json(r);
                j["caught"] = serde_json::json!(caught);
                j
            }).collect::<Vec<_>>(),
        });
    }
    let mut text = serde_json::to_string_pretty(&v).unwrap_or_default();
    text.push('\n');
    text
}

/// The wgpu this binary was built with (Cargo.lock's; checked by a test against it).
pub(crate) const WGPU_VERSION: &str = "30.0.2";

fn junit_report(info: &wgpu::AdapterInfo, results: &[Outcome], seconds: f64) -> Result<String> {
    use quick_junit::{NonSuccessKind, Property, Report, TestCase, TestCaseStatus, TestSuite};
    let mut suite = TestSuite::new("whitted check");
    suite.add_property(Property::new("adapter", info.name.as_str()));
    suite.add_property(Property::new("api", whitted::gpu::api_name(info.backend)));
    suite.add_property(Property::new("driver", info.driver.as_str()));
    suite.add_property(Property::new("driver_info", info.driver_info.as_str()));
    suite.add_property(Property::new(
        "device_type",
        whitted::gpu::device_type_name(info.device_type),
    ));
    suite.add_property(Property::new("whitted", env!("CARGO_PKG_VERSION")));
    suite.add_property(Property::new("wgpu", WGPU_VERSION));
    for r in results {
        let status = match r.status {
            Status::Pass | Status::ExpectedFail => TestCaseStatus::success(),
            Status::Fail | Status::UnexpectedPass => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(match r.status {
                    Status::UnexpectedPass => format!(
                        "unexpected pass (listed in the baseline as Fail): {}",
                        r.reason
                    ),
                    _ => r.reason.clone(),
                });
                s.set_type(r.status.json());
                s
            }
            Status::Error | Status::Crash => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Error);
                s.set_message(r.reason.clone());
                s.set_type(r.status.json());
                s
            }
        };
        let mut case = TestCase::new(r.name.as_str(), status);
        case.set_classname("whitted.check");
        case.set_time(std::time::Duration::from_secs_f64(r.seconds.max(0.0)));
        if r.status == Status::ExpectedFail {
            case.add_property(Property::new("expected_fail", r.reason.as_str()));
        }
        suite.add_test_case(case);
    }
    let mut report = Report::new("whitted check");
    report.set_time(std::time::Duration::from_secs_f64(seconds.max(0.0)));
    report.add_test_suite(suite);
    report
        .to_string()
        .map_err(|e| anyhow::anyhow!("writing the JUnit report: {e}"))
}

fn csv_report(results: &[Outcome]) -> String {
    let mut s = String::new();
    for r in results {
        // A name with a comma would break the row: the suite's names have none, a file's
        // stem might.
        let name = r.name.replace([',', '\n', '\r'], "_");
        s.push_str(&format!("{name},{},{:.3}\n", r.status.csv(), r.seconds));
    }
    s
}
