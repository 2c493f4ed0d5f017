//! The real `whitted` binary: renders to PNG and EXR, one-line errors with positions, and
//! output files that are written whole or not at all.

use crate::common;

use std::path::PathBuf;
use std::process::{Command, Output};

fn whitted(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("whitted-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A failed run: non-zero exit, exactly one line on stderr, no panic.
fn assert_one_line_error(o: &Output) -> String {
    let err = stderr(o);
    assert!(!o.status.success(), "expected failure, stderr: {err}");
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err:?}");
    err
}

#[test]
fn renders_the_cornell_box_on_the_cpu_to_png_and_exr() {
    let dir = temp_dir("render");
    for name in ["c.png", "c.exr"] {
        let out = dir.join(name);
        let o = whitted(&[
            "render",
            "--backend",
            "cpu",
            "--width",
            "40",
            "--height",
            "30",
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let summary = String::from_utf8_lossy(&o.stdout);
        assert!(
            summary.contains("cpu 40x30 1 spp") && summary.contains("Mrays/s"),
            "{summary}"
        );
        let img = whitted::Image::open(&out).unwrap();
        assert_eq!((img.width, img.height), (40, 30));
        assert!(img.pixels.iter().any(|p| p[0] > 0.3), "not all black");
    }
    // No temporary file is left beside the outputs.
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_scene_error_is_one_line_with_file_line_and_column_and_keeps_the_old_output() {
    let dir = temp_dir("bad");
    let scene = dir.join("bad.toml");
    std::fs::write(
        &scene,
        "[camera]\n[[objects]]\ntype = \"sphere\"\nradius = -1\n",
    )
    .unwrap();
    let out = dir.join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    let o = whitted(&[
        "render",
        scene.to_str().unwrap(),
        "--backend",
        "cpu",
        "-o",
        out.to_str().unwrap(),
    ]);
    let err = assert_one_line_error(&o);
    assert!(err.contains(&format!("{}:2:1:", scene.display())), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_output_paths_are_refused_before_rendering() {
    let dir = temp_dir("out");
    let jpg = dir.join("x.jpg");
    let err = assert_one_line_error(&whitted(&[
        "render",
        "--backend",
        "cpu",
        "-o",
        jpg.to_str().unwrap(),
    ]));
    assert!(err.contains(".png or .exr"), "{err}");
    assert!(!jpg.exists());
    let missing = dir.join("no/such/folder/x.png");
    let err = assert_one_line_error(&whitted(&[
        "render",
        "--backend",
        "cpu",
        "--width",
        "8",
        "--height",
        "8",
        "-o",
        missing.to_str().unwrap(),
    ]));
    assert!(err.contains("does not exist"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unknown_scene_names_and_files_are_reported() {
    let err = assert_one_line_error(&whitted(&["render", "kitchen", "--backend", "cpu"]));
    assert!(err.contains("kitchen") && err.contains("cornell"), "{err}");
    let err = assert_one_line_error(&whitted(&["render", "missing.toml", "--backend", "cpu"]));
    assert!(err.contains("missing.toml"), "{err}");
}

#[test]
fn flags_out_of_range_are_refused() {
    let o = whitted(&["render", "--backend", "cpu", "--width", "0"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("--width"), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"));
}

#[test]
fn usage_errors_are_one_line_with_the_tip_and_the_subcommand_help() {
    for (args, words) in [
        (
            vec!["render", "--widht", "5"],
            vec![
                "'--widht'",
                "tip: a similar argument exists: '--width'",
                "whitted render --help",
            ],
        ),
        (
            vec!["render", "--width", "-5"],
            vec!["invalid value '-5' for '--width", "not in 1..=16384"],
        ),
        (
            vec!["compare", "--backend", "x"],
            vec!["'--backend'", "whitted compare --help"],
        ),
        (
            vec!["render", "--backend", "gpx"],
            vec!["[possible values: gpu, cpu]", "'gpu'"],
        ),
        (vec!["rendr"], vec!["'render'", "(see whitted --help)"]),
    ] {
        let o = whitted(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        let err = assert_one_line_error(&o);
        for w in words {
            assert!(err.contains(w), "{args:?}: {w:?} in {err}");
        }
    }
}

#[test]
fn help_explains_the_commands() {
    let o = whitted(&["render", "--help"]);
    assert!(o.status.success());
    let help = String::from_utf8_lossy(&o.stdout);
    for word in ["--backend", "--samples", "--max-depth", ".exr", "cornell"] {
        assert!(help.contains(word), "{word} missing from:\n{help}");
    }
}

#[test]
fn renders_on_the_gpu_by_default() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("renders_on_the_gpu_by_default: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    let dir = temp_dir("gpu");
    let out = dir.join("g.png");
    let o = whitted(&[
        "render",
        "--width",
        "32",
        "--height",
        "24",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        o.status.success(),
        "no GPU adapter? (set WHITTED_SKIP_GPU=1 to skip) {}",
        stderr(&o)
    );
    let summary = String::from_utf8_lossy(&o.stdout);
    assert!(
        summary.starts_with("gpu [") && summary.contains("32x24"),
        "{summary}"
    );
    assert!(
        stderr(&o).is_empty(),
        "stderr should be quiet: {}",
        stderr(&o)
    );
    let img = whitted::Image::open(&out).unwrap();
    assert_eq!((img.width, img.height), (32, 24));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn without_an_adapter_the_gpu_backend_says_how_to_get_one() {
    let dir = temp_dir("noadapter");
    let out = dir.join("keep.png");
    std::fs::write(&out, b"precious").unwrap();
    for (key, value) in [
        ("WGPU_ADAPTER_NAME", "no-such-adapter-anywhere"),
        ("WGPU_BACKEND", "metal"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_whitted"))
            .args(["render", "-o", out.to_str().unwrap()])
            .env(key, value)
            .output()
            .unwrap();
        let err = assert_one_line_error(&o);
        assert!(err.contains("adapter"), "{key}: {err}");
        if key == "WGPU_BACKEND" {
            assert!(err.contains("mesa-vulkan-drivers"), "{err}");
        }
        assert_eq!(std::fs::read(&out).unwrap(), b"precious");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_prints_the_table_writes_the_sheet_and_fails_thresholds() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("compare_prints_the_table: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    let dir = temp_dir("compare");
    let sheet = dir.join("diff.png");
    let args = [
        "compare",
        "--width",
        "48",
        "--height",
        "40",
        "--diff",
        sheet.to_str().unwrap(),
    ];
    let o = whitted(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for row in [
        "max abs error",
        "RMSE",
        "PSNR",
        "mean FLIP",
        "99th percentile",
        "99.9th percentile",
        "pixels over 1/255",
        "pixels over 0.1",
        "NaN/Inf",
        "time cpu",
        "time gpu",
        "difference image",
    ] {
        assert!(out.contains(row), "{row} missing from:\n{out}");
    }
    let img = whitted::Image::open(&sheet).unwrap();
    assert_eq!(img.width, 3 * 48 + 8, "cpu | gpu | heat map side by side");
    assert!(img.height > 40, "with a legend strip under the images");

    // A threshold that the box meets passes; one it cannot meet exits with 3.
    let mut ok = args.to_vec();
    ok.extend(["--max-over-1-255", "0.5", "--min-psnr", "10"]);
    assert!(whitted(&ok).status.success());
    let mut strict = args.to_vec();
    strict.extend(["--max-abs", "0", "--max-rmse", "0"]);
    let o = whitted(&strict);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(stderr(&o).contains("threshold exceeded"), "{}", stderr(&o));
    // The naive sphere formula on a far sphere blows every threshold.
    let far = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/hard/far_sphere.toml"
    );
    let o = whitted(&[
        "compare",
        far,
        "--sphere-formula",
        "naive",
        "--max-over-1-255",
        "0.01",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_refuses_a_bad_diff_path_before_rendering() {
    let err = assert_one_line_error(&whitted(&["compare", "--diff", "/no/such/dir/d.png"]));
    assert!(err.contains("does not exist"), "{err}");
    let err = assert_one_line_error(&whitted(&["compare", "--diff", "d.bmp"]));
    assert!(err.contains(".png or .exr"), "{err}");
}

#[test]
fn bench_refuses_a_bad_plot_path_before_rendering() {
    let dir = temp_dir("bench-plot");
    let folder = dir.join("p.svg");
    std::fs::create_dir(&folder).unwrap();
    let csv = dir.join("b.csv");
    for (plot, words) in [
        (folder.clone(), &["p.svg", "a folder"][..]),
        (dir.join("no/such/p.svg"), &["p.svg", "does not exist"][..]),
        (dir.join("p.bmp"), &["p.bmp", ".svg, .png or .exr"][..]),
    ] {
        let o = whitted(&[
            "bench",
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ]);
        let err = assert_one_line_error(&o);
        for w in words {
            assert!(err.contains(w), "{w:?} in {err}");
        }
    }
    // Nothing was written, not even the table or a temporary file.
    let left: Vec<_> = std::fs::read_dir(&dir).unwrap().flatten().collect();
    assert_eq!(left.len(), 1, "{left:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_writes_the_table_the_csv_and_the_plot() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("bench_writes_the_table: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    let dir = temp_dir("bench");
    let (csv, png, svg) = (dir.join("b.csv"), dir.join("b.png"), dir.join("b.svg"));
    // A small bench of `scene`, writing the table to csv and the plot to `plot`.
    let bench = |scene: &str, reference_samples: &str, plot: &std::path::Path| {
        let o = whitted(&[
            "bench",
            scene,
            "--width",
            "24",
            "--height",
            "17",
            "--runs",
            "1",
            "--reference-samples",
            reference_samples,
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            plot.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let o = bench("cornell", "16", &png);
    let out = String::from_utf8_lossy(&o.stdout);
    for family in [
        "samples",
        "adaptive",
        "depth",
        "precision",
        "shader",
        "numerics",
    ] {
        assert!(out.contains(family), "{family} missing from:\n{out}");
    }
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].starts_with("scene,backend,family,config,ms,compile_ms"));
    // 8 sample rows, 20 adaptive (5 thresholds at 2 depths, on both backends), 5 depth, 1
    // precision, 3 shader, 12 numerics; no min_weight rows (every weight in the box is 1: the
    // family would cut nothing).
    assert_eq!(lines.len() - 1, 49, "{table}");
    assert!(table.contains("cornell,gpu,numerics,world f32 +1e5,"));
    // The scene's first GPU configuration compiled its pipeline in a renderer of its own.
    let header: Vec<&str> = lines[0].split(',').collect();
    let driver = header.iter().position(|c| *c == "driver_ms").unwrap();
    let first_gpu = lines
        .iter()
        .find(|l| l.starts_with("cornell,gpu,"))
        .unwrap();
    let d: f64 = first_gpu.split(',').nth(driver).unwrap().parse().unwrap();
    assert!(d > 0.0, "{first_gpu}");
    // One scene: its two panels (the sweeps, the checks) side by side.
    let plot = whitted::Image::open(&png).unwrap();
    assert_eq!((plot.width, plot.height), (1440, 520));
    // On fresnel glass the min_weight family cuts rays, the more the higher the weight.
    let fresnel = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/parity/fresnel.toml"
    );
    bench(fresnel, "4", &svg);
    let svg = std::fs::read_to_string(&svg).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(svg.contains("min_weight gpu, vs CPU f64 at min_weight 0"));
    let table = std::fs::read_to_string(&csv).unwrap();
    let rays = |config: &str| -> u64 {
        let line = table
            .lines()
            .find(|l| l.contains(&format!(",cpu,min_weight,min_weight {config},")))
            .unwrap_or_else(|| panic!("no min_weight {config} row in {table}"));
        line.split(',').nth(6).unwrap().parse().unwrap()
    };
    assert!(
        rays("0") > rays("1/1024") && rays("1/1024") >= rays("1/64"),
        "{table}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_meshes_writes_a_row_per_mesh_and_material() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("bench_meshes: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    let dir = temp_dir("bench-meshes");
    let csv = dir.join("m.csv");
    let o = whitted(&[
        "bench",
        "--meshes",
        "--width",
        "9",
        "--height",
        "8",
        "--runs",
        "1",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("loops/ray"), "{out}");
    let table = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    assert!(lines[0].starts_with("mesh,triangles,build_ms"), "{table}");
    // Six meshes, three materials each.
    assert_eq!(lines.len() - 1, 18, "{table}");
    for kind in ["diffuse", "mirror", "glass"] {
        assert!(
            table.contains(&format!("torus knot {kind},100010,")),
            "{table}"
        );
    }
    // Every row traced rays and measured traversal work; and each scene's first render was in
    // a renderer of its own, so it compiled its pipeline (a pipeline from a renderer's cache
    // reports a driver compile of exactly 0: scenes of one material share a shader key).
    let col = |name: &str| lines[0].split(',').position(|c| c == name).unwrap();
    let (first, driver) = (col("gpu_first_ms"), col("gpu_driver_ms"));
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        assert!(f[6].parse::<u64>().unwrap() > 0, "{l}");
        assert!(f[8].parse::<f64>().unwrap() > 1.0, "{l}");
        let (first, driver) = (
            f[first].parse::<f64>().unwrap(),
            f[driver].parse::<f64>().unwrap(),
        );
        assert!(driver > 0.0 && first >= driver, "{l}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_families_choose_what_is_measured() {
    if common::binary::gpu_skipped("bench_families_choose_what_is_measured") {
        return;
    }
    let d = common::binary::dir("bench-families");
    let (csv, png) = (d.join("b.csv"), d.join("b.png"));
    let o = common::binary::whitted()
        .args([
            "bench", "cornell", "--width", "24", "--height", "16", "--runs", "1",
        ])
        .args([
            "--reference-samples",
            "16",
            "--families",
            "samples,adaptive",
        ])
        .args([
            "--csv",
            csv.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("adaptive at equal error"), "{out}");
    assert!(out.contains("cornell gpu adaptive 1/16 d3: "), "{out}");
    let table = std::fs::read_to_string(&csv).unwrap();
    // 8 sample rows and 20 adaptive, nothing else.
    assert_eq!(table.lines().count() - 1, 28, "{table}");
    assert!(!table.contains(",depth,") && table.contains(",cpu,adaptive,adaptive 1/255 d2,"));
    // Only the sweeps' panel: the checks' is empty and left out.
    let plot = whitted::Image::open(&png).unwrap();
    assert_eq!((plot.width, plot.height), (1440, 520));
    let o = common::binary::whitted()
        .args([
            "bench",
            "--families",
            "samples,colour",
            "--csv",
            csv.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no family `colour`: the families are samples, adaptive"));
}
