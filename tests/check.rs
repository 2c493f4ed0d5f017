//! `whitted check` and `whitted adapters` through the binary: the built-in suite passes and
//! its reports parse (JSON with serde_json, JUnit with a real XML parser, deqp-runner's CSV);
//! a scene that fails its `[check]` bounds fails the run, and a baseline makes it an expected
//! failure or an unexpected pass; the negative control catches its faults and fails bounds
//! too loose to catch one; bad input is one line and no report; a lost device is that
//! scene's crash and the run goes on; a broken Vulkan driver is not a silent fall-back.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Output;

use crate::common::binary::{dir, fails_with, gpu_skipped, stderr, whitted, within};

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The elements of an XML document, in order: name and attributes.
fn xml_elements(text: &str) -> Vec<(String, BTreeMap<String, String>)> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut out = Vec::new();
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.expect("a well-formed attribute");
                        (
                            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                            a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                                .expect("an attribute value")
                                .into_owned(),
                        )
                    })
                    .collect();
                out.push((name, attrs));
            }
            Ok(Event::Eof) => break,
            Ok(_) => {}
            Err(e) => panic!("the JUnit report is not well-formed XML: {e}\n{text}"),
        }
    }
    out
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}: {text}"))
}

/// A scene file of tests/scenes with `extra` appended (a `[check]` table), written into `d`
/// as NAME.toml.
fn scene_with(d: &Path, rel: &str, name: &str, extra: &str) -> PathBuf {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes/").to_string() + rel;
    let text = std::fs::read_to_string(src).unwrap() + "\n" + extra;
    let p = d.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn the_built_in_suite_passes_and_its_reports_parse() {
    if gpu_skipped("check_suite") {
        return;
    }
    let d = dir("check-suite");
    let (j, x, c) = (d.join("r.json"), d.join("r.xml"), d.join("r.csv"));
    let o = within(
        whitted()
            .args(["check", "--json"])
            .arg(&j)
            .arg("--junit")
            .arg(&x)
            .arg("--csv")
            .arg(&c),
        600,
    );
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    let suite = whitted::parity::suite::SUITE;
    assert!(suite.len() >= 20);
    assert_eq!(
        out.lines().filter(|l| l.starts_with("PASS ")).count(),
        suite.len(),
        "{out}"
    );
    assert!(
        out.contains(&format!(
            "total: {} results: {} pass, 0 fail",
            suite.len(),
            suite.len()
        )),
        "{out}"
    );
    // JSON: the program, the adapter, then a result per scene with its measures.
    let v = json(&j);
    assert_eq!(v["program"], "whitted");
    assert_eq!(v["version"], env!("CARGO_PKG_VERSION"));
    assert!(v["adapter"]["name"].as_str().is_some_and(|n| !n.is_empty()));
    assert_eq!(v["adapter"]["api"], "Vulkan");
    assert!(
        v["date"]
            .as_str()
            .is_some_and(|d| d.starts_with("20") && d.ends_with('Z'))
    );
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), suite.len());
    for (r, e) in results.iter().zip(suite) {
        assert_eq!(r["scene"], e.name);
        assert_eq!(r["status"], "pass", "{r}");
        assert!(r["metrics"]["max_abs"].as_f64().is_some(), "{r}");
        assert!(r["metrics"]["flip_p99"].as_f64().is_some(), "{r}");
        assert!(r["rays"]["cpu"].as_u64().unwrap() > 0);
        assert_eq!(r["scene_hash"].as_str().map(str::len), Some(16));
        assert_eq!(r["bounds_from"], "suite");
    }
    // The wgpu version the report names is the one Cargo.lock built.
    let lock = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.lock")).unwrap();
    let wgpu = format!(
        "name = \"wgpu\"\nversion = \"{}\"",
        v["wgpu_version"].as_str().unwrap()
    );
    assert!(lock.contains(&wgpu), "{wgpu}");
    // JUnit: a testcase per scene, none failed, the adapter among the suite's properties.
    let xml = std::fs::read_to_string(&x).unwrap();
    let elements = xml_elements(&xml);
    let cases: Vec<_> = elements.iter().filter(|(n, _)| n == "testcase").collect();
    assert_eq!(cases.len(), suite.len(), "{xml}");
    assert!(
        cases
            .iter()
            .zip(suite)
            .all(|((_, a), e)| a["name"] == e.name)
    );
    assert!(
        !elements.iter().any(|(n, _)| n == "failure" || n == "error"),
        "{xml}"
    );
    assert!(elements.iter().any(|(n, a)| n == "property"
        && a.get("name").map(String::as_str) == Some("adapter")
        && a.get("value") == v["adapter"]["name"].as_str().map(str::to_string).as_ref()));
    // deqp-runner's CSV.
    let csv = std::fs::read_to_string(&c).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), suite.len());
    for (row, e) in rows.iter().zip(suite) {
        assert_eq!(row[..2], [e.name, "Pass"]);
        assert!(row[2].parse::<f64>().is_ok(), "{row:?}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_scene_failing_its_bounds_fails_the_run_and_a_baseline_expects_it() {
    if gpu_skipped("check_bounds") {
        return;
    }
    let d = dir("check-bounds");
    // The fresnel trees differ by a little on every GPU (their RMSE is not 0): held to an RMSE
    // of 0 they fail. The planes held to 1% of pixels over 0.1 pass.
    let tight = scene_with(
        &d,
        "parity/fresnel.toml",
        "tight",
        "[check]\nmax_rmse = 0\n",
    );
    let loose = scene_with(
        &d,
        "parity/triangles_planes.toml",
        "loose",
        "[check]\nmax_over_0_1 = 0.01\n",
    );
    let run = |baseline: Option<&str>| {
        let (j, x, c) = (d.join("r.json"), d.join("r.xml"), d.join("r.csv"));
        let mut cmd = whitted();
        cmd.arg("check")
            .arg(&tight)
            .arg(&loose)
            .arg("--json")
            .arg(&j)
            .arg("--junit")
            .arg(&x);
        cmd.arg("--csv")
            .arg(&c)
            .arg("--artifacts")
            .arg(d.join("art"));
        if let Some(b) = baseline {
            std::fs::write(d.join("baseline.csv"), b).unwrap();
            cmd.arg("--baseline").arg(d.join("baseline.csv"));
        }
        let o = within(&mut cmd, 300);
        let csv = std::fs::read_to_string(&c).unwrap();
        (o, json(&j), std::fs::read_to_string(&x).unwrap(), csv)
    };
    let (o, v, xml, csv) = run(None);
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(3), "{out}{}", stderr(&o));
    let fail = out
        .lines()
        .find(|l| l.starts_with("FAIL  tight: max_rmse "))
        .unwrap_or_else(|| panic!("{out}"));
    assert!(
        fail.contains("> 0") && fail.contains("worst (") && fail.contains("rays cpu"),
        "{fail}"
    );
    assert!(out.lines().any(|l| l.starts_with("PASS  loose: ")), "{out}");
    assert_eq!(v["results"][0]["status"], "fail");
    assert_eq!(v["results"][0]["decided_by"], "max_rmse");
    assert_eq!(v["results"][0]["bounds"]["max_rmse"], 0.0);
    assert_eq!(v["results"][0]["bounds_from"], "[check]");
    assert!(v["results"][0]["worst"]["x"].as_u64().is_some());
    assert_eq!(v["results"][1]["status"], "pass");
    let failures: Vec<_> = xml_elements(&xml)
        .into_iter()
        .filter(|(n, _)| n == "failure")
        .collect();
    assert_eq!(failures.len(), 1, "{xml}");
    assert!(failures[0].1["message"].contains("max_rmse"), "{xml}");
    assert_eq!(
        csv,
        format!(
            "tight,Fail,{}\nloose,Pass,{}\n",
            field(&csv, 0),
            field(&csv, 1)
        )
    );
    // The failure's images and sheet; none for the pass.
    for suffix in ["cpu", "gpu", "sheet"] {
        assert!(
            d.join(format!("art/tight-{suffix}.png")).is_file(),
            "{suffix}"
        );
        assert!(
            !d.join(format!("art/loose-{suffix}.png")).exists(),
            "{suffix}"
        );
    }
    // A baseline that lists the failure (a results line of the CSV, with a comment): expected,
    // and the run passes; a name it lists that nothing ran is warned of.
    let (o, v, xml, csv) = run(Some(
        "# known\ntight,Fail,0.5  # flips\nno_such_scene,Fail\n",
    ));
    assert_eq!(o.status.code(), Some(0), "{}", stdout(&o));
    let err = stderr(&o);
    assert!(
        err.contains("warning: the baseline lists 1 name this run has no result of")
            && err.contains("no_such_scene"),
        "{err}"
    );
    assert!(stdout(&o).contains("XFAIL tight: "), "{}", stdout(&o));
    assert_eq!(v["results"][0]["status"], "expected-fail");
    assert!(!xml.contains("<failure"), "{xml}");
    assert!(csv.starts_with("tight,ExpectedFail,"), "{csv}");
    // One that lists a pass too: an unexpected pass fails the run, as in deqp-runner.
    let (o, v, xml, csv) = run(Some("tight,Fail\nloose,Fail\n"));
    assert_eq!(o.status.code(), Some(3), "{}", stdout(&o));
    assert!(stdout(&o).contains("UPASS loose: "), "{}", stdout(&o));
    assert_eq!(v["results"][1]["status"], "unexpected-pass");
    assert!(xml.contains("unexpected pass"), "{xml}");
    assert!(csv.contains("\nloose,UnexpectedPass,"), "{csv}");
    std::fs::remove_dir_all(&d).unwrap();
}

fn field(csv: &str, row: usize) -> String {
    csv.lines()
        .nth(row)
        .and_then(|l| l.rsplit(',').next())
        .unwrap_or("")
        .to_string()
}

#[test]
fn the_negative_control_catches_each_fault_and_fails_bounds_that_cannot() {
    if gpu_skipped("check_negative_control") {
        return;
    }
    let d = dir("check-control");
    let held = scene_with(&d, "parity/glass_in_out.toml", "held", "");
    // Bounds no fault can miss: a largest error of 1 and nothing else.
    let loose = scene_with(
        &d,
        "parity/total_internal.toml",
        "loose",
        "[check]\nmax_abs = 1\n",
    );
    let j = d.join("r.json");
    let o = within(
        whitted()
            .arg("check")
            .arg(&held)
            .args(["--negative-control", "--json"])
            .arg(&j),
        300,
    );
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert!(out.contains("CAUGHT  held: light 1 moved by"), "{out}");
    assert!(
        out.contains("negative control: caught 1 of 1 faults"),
        "{out}"
    );
    let v = json(&j);
    assert_eq!(v["negative_control"]["caught"], 1);
    assert_eq!(v["negative_control"]["results"][0]["status"], "fail");
    let o = within(
        whitted()
            .arg("check")
            .arg(&held)
            .arg(&loose)
            .arg("--negative-control")
            .arg("--junit")
            .arg(d.join("r.xml"))
            .arg("--csv")
            .arg(d.join("r.csv")),
        300,
    );
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(3), "{out}{}", stderr(&o));
    assert!(out.contains("MISSED  loose: light 1 moved by"), "{out}");
    assert!(
        out.contains("negative control: caught 1 of 2 faults"),
        "{out}"
    );
    // The miss is a failure in the reports CI reads too, not only in the exit status.
    let csv = std::fs::read_to_string(d.join("r.csv")).unwrap();
    assert!(
        csv.contains("\nheld@negative-control,Pass,")
            && csv.contains("\nloose@negative-control,Fail,"),
        "{csv}"
    );
    let xml = std::fs::read_to_string(d.join("r.xml")).unwrap();
    let elements = xml_elements(&xml);
    assert!(
        elements
            .iter()
            .any(|(n, a)| n == "testcase" && a["name"] == "loose@negative-control"),
        "{xml}"
    );
    let failures: Vec<_> = elements.iter().filter(|(n, _)| n == "failure").collect();
    assert_eq!(failures.len(), 1, "{xml}");
    assert!(
        failures[0].1["message"].contains("missed the fault"),
        "{xml}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn bad_input_to_check_is_one_line_and_writes_no_report() {
    let d = dir("check-bad");
    let j = d.join("r.json");
    let no_report = |o: &Output, words: &[&str]| {
        fails_with(o, words);
        assert!(!j.exists(), "a report was written: {}", stderr(o));
    };
    let check = |args: &[&str]| {
        let mut c = whitted();
        c.arg("check").args(args).arg("--json").arg(&j);
        within(&mut c, 120)
    };
    no_report(
        &check(&["--baseline", d.join("none.csv").to_str().unwrap()]),
        &["--baseline", "none.csv"],
    );
    std::fs::write(d.join("b.csv"), "cornell_256,Fail\nfresnel Fail\n").unwrap();
    no_report(
        &check(&["--baseline", d.join("b.csv").to_str().unwrap()]),
        &["b.csv:2:", "name,Fail"],
    );
    std::fs::write(d.join("c.csv"), "cornell_256,Maybe\n").unwrap();
    no_report(
        &check(&["--baseline", d.join("c.csv").to_str().unwrap()]),
        &["c.csv:1:", "Fail"],
    );
    for (key, words) in [
        ("max_apples = 1", &["max_apples", "max_ray_diff"][..]),
        ("max_abs = -0.5", &["max_abs", "at least 0"][..]),
        ("max_rmse = nan", &["max_rmse", "finite"][..]),
        ("max_over_0_1 = 3", &["max_over_0_1", "share"][..]),
    ] {
        let s = scene_with(
            &d,
            "parity/fresnel.toml",
            "bad",
            &format!("[check]\n{key}\n"),
        );
        let o = check(&[s.to_str().unwrap()]);
        no_report(&o, words);
        assert!(stderr(&o).contains("bad.toml:"), "{}", stderr(&o));
    }
    let same = d.join("same.xml");
    let o = within(
        whitted()
            .arg("check")
            .arg("--json")
            .arg(&same)
            .arg("--junit")
            .arg(&same),
        60,
    );
    fails_with(&o, &["same.xml", "named for two reports"]);
    let o = within(
        whitted().args(["check", "--json", "/nonexistent-dir/r.json"]),
        60,
    );
    fails_with(&o, &["/nonexistent-dir"]);
    if !gpu_skipped("check_bad_adapter") {
        no_report(
            &check(&["--adapter", "no-such-adapter-anywhere"]),
            &["--adapter", "found: 0: "],
        );
        no_report(
            &check(&["--api", "metal"]),
            &["--api metal", "no GPU adapter"],
        );
    }
    let o = within(whitted().args(["adapters", "--api", "metal"]), 60);
    fails_with(&o, &["--api metal", "no adapter"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_lost_device_is_that_scenes_crash_and_the_run_goes_on() {
    if gpu_skipped("check_device_lost") {
        return;
    }
    let d = dir("check-lost");
    // Several dispatches each, so that the device goes after the first.
    let big = "[render]\nwidth = 400\nheight = 300\nsamples = 64\n";
    let a = d.join("a.toml");
    let b = d.join("b.toml");
    let box_text = "[camera]\nposition = [0, 0, 3]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n[materials.m]\ntype = \"diffuse\"\n[[lights]]\nposition = [2, 2, 2]\n";
    std::fs::write(&a, format!("{big}{box_text}")).unwrap();
    std::fs::write(&b, format!("{big}{box_text}")).unwrap();
    let (x, c) = (d.join("r.xml"), d.join("r.csv"));
    let o = within(
        whitted()
            .arg("check")
            .arg(&a)
            .arg(&b)
            .arg("--junit")
            .arg(&x)
            .arg("--csv")
            .arg(&c)
            .env("WHITTED_FAULT", "device-lost"),
        300,
    );
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(1), "{out}{}", stderr(&o));
    assert_eq!(
        out.lines()
            .filter(|l| l.starts_with("CRASH ") && l.contains("device was lost"))
            .count(),
        2,
        "{out}"
    );
    let csv = std::fs::read_to_string(&c).unwrap();
    assert!(
        csv.starts_with("a,Crash,") && csv.contains("\nb,Crash,"),
        "{csv}"
    );
    let xml = std::fs::read_to_string(&x).unwrap();
    assert_eq!(
        xml_elements(&xml)
            .iter()
            .filter(|(n, _)| n == "error")
            .count(),
        2,
        "{xml}"
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn adapters_lists_every_adapter_with_its_api_and_ray_queries() {
    if gpu_skipped("adapters") {
        return;
    }
    let o = within(
        whitted()
            .args(["adapters", "--json"])
            .env_remove("WGPU_BACKEND"),
        60,
    );
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let list = v.as_array().unwrap();
    let vulkan: Vec<_> = list.iter().filter(|a| a["api"] == "Vulkan").collect();
    assert!(!vulkan.is_empty(), "{v}");
    for (i, a) in list.iter().enumerate() {
        assert_eq!(a["index"], i);
        assert!(
            a["ray_queries"].is_boolean() && a["subgroup_min_size"].is_u64(),
            "{a}"
        );
        assert!(
            ["cpu", "integrated", "discrete", "virtual", "other"]
                .contains(&a["device_type"].as_str().unwrap())
        );
    }
    let o = within(whitted().args(["adapters", "--api", "vulkan"]), 60);
    let out = stdout(&o);
    assert!(
        out.lines().count() == vulkan.len() && out.starts_with("0: ") && out.contains(", Vulkan, "),
        "{out}"
    );
    // --adapter by index opens that one: its name is on the render's line.
    let name = vulkan[0]["name"].as_str().unwrap();
    let d = dir("adapters");
    let o = within(
        whitted()
            .args([
                "render",
                "--width",
                "8",
                "--height",
                "8",
                "--api",
                "vulkan",
                "--adapter",
                "0",
                "-o",
            ])
            .arg(d.join("a.png")),
        60,
    );
    assert!(
        o.status.success() && stdout(&o).contains(name),
        "{}{}",
        stdout(&o),
        stderr(&o)
    );
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_broken_vulkan_driver_is_never_a_silent_fall_back() {
    if gpu_skipped("vulkan_fall_back") {
        return;
    }
    let d = dir("fallback");
    let o = within(
        whitted()
            .args(["render", "--width", "8", "--height", "8", "-o"])
            .arg(d.join("a.png"))
            .env("VK_ICD_FILENAMES", d.join("no-such-icd.json"))
            .env_remove("VK_DRIVER_FILES")
            .env_remove("WGPU_BACKEND"),
        120,
    );
    let err = stderr(&o);
    // With a GL driver wgpu falls back to it, and says so; without one there is no adapter at
    // all, which is an error. Never a render on another API without a word.
    if o.status.success() {
        assert!(err.contains("warning: no Vulkan adapter: the Vulkan loader found no driver where VK_ICD_FILENAMES"), "{err}");
        assert!(
            err.contains("no-such-icd.json") && err.contains("--api gl"),
            "{err}"
        );
        assert!(stdout(&o).contains(", GL, "), "{}", stdout(&o));
    } else {
        fails_with(&o, &["no GPU adapter"]);
    }
    // Naming the API: an error, not a fall-back.
    let o = within(
        whitted()
            .args([
                "render", "--width", "8", "--height", "8", "--api", "vulkan", "-o",
            ])
            .arg(d.join("b.png"))
            .env("VK_ICD_FILENAMES", d.join("no-such-icd.json"))
            .env_remove("VK_DRIVER_FILES"),
        120,
    );
    fails_with(&o, &["no GPU adapter found with --api vulkan"]);
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn suite_names_run_with_their_bounds_and_a_baseline_takes_errors() {
    if gpu_skipped("check_names") {
        return;
    }
    let d = dir("check-names");
    let j = d.join("r.json");
    let o = within(
        whitted()
            .args(["check", "cornell_depth_0", "tir_dense", "--json"])
            .arg(&j),
        300,
    );
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    let v = json(&j);
    for (i, name) in ["cornell_depth_0", "tir_dense"].iter().enumerate() {
        assert_eq!(v["results"][i]["scene"], *name);
        assert_eq!(v["results"][i]["bounds_from"], "suite", "{v}");
    }
    // A scene the GPU refuses (a small sphere 1e9 away) is an error result, exit 1; listed in
    // a baseline (as deqp-runner lists crashes) it is expected.
    let far = d.join("far.toml");
    std::fs::write(&far, "[render]\nwidth = 16\nheight = 16\n[camera]\nposition = [0, 0, 3]\n[materials.m]\ntype = \"diffuse\"\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\nradius = 1\nmaterial = \"m\"\n[[objects]]\ntype = \"sphere\"\ncenter = [1e9, 0, 0]\nradius = 0.5\nmaterial = \"m\"\n[[lights]]\nposition = [2, 2, 2]\n").unwrap();
    let o = within(whitted().arg("check").arg(&far), 120);
    assert_eq!(o.status.code(), Some(1), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("ERROR far: "), "{}", stdout(&o));
    std::fs::write(d.join("b.csv"), "far,Crash\n").unwrap();
    let o = within(
        whitted()
            .arg("check")
            .arg(&far)
            .arg("--baseline")
            .arg(d.join("b.csv")),
        120,
    );
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    assert!(stdout(&o).contains("XFAIL far: "), "{}", stdout(&o));
    // The negative control skips it (a fault there proves nothing), and this run's CSV,
    // given back as the baseline, expects the same.
    let c = d.join("r.csv");
    let o = within(
        whitted()
            .arg("check")
            .arg(&far)
            .arg("cornell_depth_1")
            .args(["--negative-control", "--csv"])
            .arg(&c)
            .arg("--baseline")
            .arg(d.join("b.csv")),
        300,
    );
    let out = stdout(&o);
    assert_eq!(o.status.code(), Some(0), "{out}{}", stderr(&o));
    assert!(
        out.contains("SKIPPED far: its result without the fault is XFAIL"),
        "{out}"
    );
    assert!(
        out.contains("negative control: caught 1 of 1 faults"),
        "{out}"
    );
    let o = within(
        whitted()
            .arg("check")
            .arg(&far)
            .arg("cornell_depth_1")
            .arg("--baseline")
            .arg(&c),
        300,
    );
    assert_eq!(o.status.code(), Some(0), "{}{}", stdout(&o), stderr(&o));
    std::fs::remove_dir_all(&d).unwrap();
}
