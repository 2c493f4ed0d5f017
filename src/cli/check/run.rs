//! One result of `whitted check`: a scene rendered on both backends and judged, the
//! negative control's fault, the images of a failure, the result's line.

use std::path::Path;
use std::time::Instant;

use anyhow::Result;

use super::{AccelArg, Case, Outcome, Status};
use crate::cli::Progress;
use whitted::parity::{Measures, judge};
use whitted::{Backend, GpuRenderer, Region, Scene};

const NO_FAULT: &str = "no fault of the negative control shows in its reference image \
                        (moving its first light or object, darkening its material)";

/// Renders `case` (with the traversal `accel`) on both backends and judges it; with
/// `fault`, the GPU's scene has the negative control's fault put in.
pub(super) fn run_case(
    gpu: &GpuRenderer,
    case: &Case,
    accel: Option<AccelArg>,
    name: &str,
    fault: Option<()>,
    artifacts: Option<&Path>,
) -> Outcome {
    let t = Instant::now();
    let mut out = Outcome::error(name, case);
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
    // The same hash as the images' whittedSceneHash.
    out.hash = Some(format!("{:016x}", whitted::render_id(&scene, "")));
    let gpu_scene = match fault {
        None => scene.clone(),
        Some(()) => match visible_fault(&scene) {
            Some((s, what)) => {
                out.fault = Some(what);
                s
            }
            None => {
                out.reason = NO_FAULT.to_string();
                return out;
            }
        },
    };
    let rendered = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        render_both(gpu, &scene, &gpu_scene)
    }));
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
            out.reason = format!("panicked: {}", panic_message(&*panic));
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
    judged(&mut out, case, report, (&cpu, &g), artifacts);
    out
}

/// Fills in `out` with the verdict on `report` of the renders (CPU, GPU) and their worst
/// pixel, writing the images of a failure into `artifacts`.
fn judged(
    out: &mut Outcome,
    case: &Case,
    report: whitted::metrics::ErrorReport,
    (cpu, g): (&whitted::Render, &whitted::Render),
    artifacts: Option<&Path>,
) {
    let name = out.name.clone();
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
        && let Err(e) = write_artifacts(dir, &name, &cpu.image, &g.image)
    {
        tell!("warning: {name}: writing its images into --artifacts: {e}");
    }
    out.verdict = Some(v);
    out.measures = Some(m);
}

impl Outcome {
    /// An error result of `case` with no reason yet, to be filled in.
    fn error(name: &str, case: &Case) -> Outcome {
        Outcome {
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
        }
    }
}

type Renders = (whitted::Render, whitted::Render, f64, f64);

/// `scene` on the CPU and `gpu_scene` on the GPU (the same, but for a negative control's
/// fault), with the seconds of each.
fn render_both(
    gpu: &GpuRenderer,
    scene: &Scene,
    gpu_scene: &Scene,
) -> std::result::Result<Renders, String> {
    let bar = Progress::new();
    let progress = |done, total| bar.set(done, total);
    let region = Region::full(scene.render.width, scene.render.height);
    let tg = Instant::now();
    let request = |s| whitted::Request::new(s).region(region).progress(&progress);
    let g = Backend::Gpu(gpu, Default::default())
        .run(&request(gpu_scene))
        .map_err(|e| e.to_string())?
        .render;
    let gpu_s = tg.elapsed().as_secs_f64();
    let tc = Instant::now();
    let c = (Backend::Cpu.run(&request(scene)))
        .map_err(|e| e.to_string())?
        .render;
    Ok((c, g, tc.elapsed().as_secs_f64(), gpu_s))
}

fn panic_message(panic: &(dyn std::any::Any + Send)) -> &str {
    panic
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| panic.downcast_ref::<&str>().copied())
        .unwrap_or("(no message)")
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
pub(super) fn print_line(r: &Outcome) {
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
