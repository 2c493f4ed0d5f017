//! `whitted check`'s reports: JSON, JUnit XML (quick-junit) and deqp-runner's CSV.

use anyhow::Result;

use super::{Outcome, Status};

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

pub(super) fn json_report(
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
pub(super) const WGPU_VERSION: &str = "30.0.2";

/// The name of a negative control's result in JUnit and CSV: `NAME@negative-control`.
fn control_name(name: &str) -> String {
    format!("{name}@negative-control")
}

pub(super) fn junit_report(
    info: &wgpu::AdapterInfo,
    results: &[Outcome],
    control: &[(String, bool, Outcome)],
    seconds: f64,
) -> Result<String> {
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
    // The negative control's results as testcases of their own: a fault its bounds missed
    // is a failure there too, not only in the exit status.
    for (name, caught, r) in control {
        let status = match caught {
            true => TestCaseStatus::success(),
            false => {
                let mut s = TestCaseStatus::non_success(NonSuccessKind::Failure);
                s.set_message(format!(
                    "the bounds missed the fault ({}): {}",
                    r.fault.as_deref().unwrap_or("none could be put in"),
                    r.reason
                ));
                s.set_type("missed");
                s
            }
        };
        let mut case = TestCase::new(control_name(name), status);
        case.set_classname("whitted.check.negative_control");
        case.set_time(std::time::Duration::from_secs_f64(r.seconds.max(0.0)));
        suite.add_test_case(case);
    }
    let mut report = Report::new("whitted check");
    report.set_time(std::time::Duration::from_secs_f64(seconds.max(0.0)));
    report.add_test_suite(suite);
    report
        .to_string()
        .map_err(|e| anyhow::anyhow!("writing the JUnit report: {e}"))
}

/// deqp-runner's rows; a negative control's as `NAME@negative-control,Pass` (its fault
/// caught) or `Fail`.
pub(super) fn csv_report(results: &[Outcome], control: &[(String, bool, Outcome)]) -> String {
    // A name with a comma would break the row: the suite's names have none, a file's stem
    // might.
    let clean = |n: &str| n.replace([',', '\n', '\r'], "_");
    let mut s = String::new();
    for r in results {
        s.push_str(&format!(
            "{},{},{:.3}\n",
            clean(&r.name),
            r.status.csv(),
            r.seconds
        ));
    }
    for (name, caught, r) in control {
        let status = if *caught { "Pass" } else { "Fail" };
        s.push_str(&format!(
            "{},{status},{:.3}\n",
            clean(&control_name(name)),
            r.seconds
        ));
    }
    s
}
