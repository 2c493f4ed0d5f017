//! Tests of the bench plot: the files it writes, its lines, its labels, its axes.

use super::*;

/// A row of a bench run on the box.
fn row(backend: &'static str, family: &'static str, config: &str, ms: f64, rmse: f64) -> Row {
    Row {
        scene: "cornell".into(),
        backend,
        family,
        config: config.into(),
        ms,
        compile_ms: None,
        first_ms: None,
        driver_ms: None,
        rays: 1,
        mrays_per_s: 1.0,
        rmse,
        flip: 0.0,
        over_1_255: 0.0,
    }
}

/// Rows like a run's on the box: sweeps, and checks whose points lie on top of each other.
fn rows() -> Vec<Row> {
    let mut rows = Vec::new();
    for (i, n) in [1, 4, 16, 64].into_iter().enumerate() {
        let k = 4f64.powi(i as i32);
        rows.push(row(
            "gpu",
            "samples",
            &format!("{n} spp"),
            2.4 * k,
            2.6e-2 / k.sqrt(),
        ));
        rows.push(row(
            "cpu",
            "samples",
            &format!("{n} spp"),
            3.6 * k,
            2.6e-2 / k.sqrt(),
        ));
    }
    for (d, rmse) in [
        (1, 1e-1),
        (2, 1.4e-2),
        (3, 1.2e-5),
        (5, 1.2e-5),
        (8, 1.2e-5),
    ] {
        rows.push(row("gpu", "depth", &format!("depth {d}"), 2.4, rmse));
    }
    rows.push(row("gpu", "precision", "f32 gpu", 2.4, 1.2e-5));
    for (v, ms) in [("generic", 70.0), ("specialised", 67.0), ("baked", 21.7)] {
        rows.push(row("gpu", "shader", v, ms, 2e-4));
    }
    for tag in ["", " +1e5"] {
        for (v, rmse) in [
            ("robust", 1.2e-5),
            ("naive sphere", 1.2e-5),
            ("eps 1e-3", 5.4e-3),
        ] {
            rows.push(row("gpu", "numerics", &format!("{v}{tag}"), 2.5, rmse));
        }
    }
    rows.push(row("gpu", "numerics", "world f32 +1e5", 2.54, 2.8e-1));
    rows
}

fn options() -> Options {
    Options::default()
}

/// The `<tag ...>` elements of an SVG, and whether its elements are balanced: a check that it
/// parses as XML, short of a parser.
fn svg_elements(svg: &str) -> (Vec<&str>, bool) {
    let mut open: Vec<&str> = Vec::new();
    let mut all = Vec::new();
    let mut balanced = svg.trim_start().starts_with("<svg");
    for tag in svg.split('<').skip(1) {
        let Some(end) = tag.find('>') else {
            return (all, false);
        };
        let tag = &tag[..end];
        if let Some(name) = tag.strip_prefix('/') {
            balanced &= open.pop() == Some(name.trim());
        } else if !tag.starts_with('?') && !tag.starts_with('!') {
            all.push(tag);
            if !tag.ends_with('/') {
                open.push(tag.split_whitespace().next().unwrap_or(""));
            }
        }
    }
    (all, balanced && open.is_empty())
}

/// The vertices of the SVG's polylines drawn in `colour`, one list per polyline.
fn polylines(svg: &str, colour: RGBColor) -> Vec<Vec<(f64, f64)>> {
    let stroke = format!(
        "stroke=\"#{:02X}{:02X}{:02X}\"",
        colour.0, colour.1, colour.2
    );
    let (elements, _) = svg_elements(svg);
    elements
        .iter()
        .filter(|e| e.starts_with("polyline") && e.contains(&stroke))
        .filter_map(|e| e.split("points=\"").nth(1)?.split('"').next())
        .map(|pts| {
            pts.split_whitespace()
                .filter_map(|p| p.split_once(','))
                .filter_map(|(x, y)| Some((x.parse().ok()?, y.parse().ok()?)))
                .collect()
        })
        .collect()
}

#[test]
fn a_png_and_an_svg_are_written_and_read_back() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("plot.png");
    crate::fsio::write_atomically(&png, &bench(&rows(), &options(), &png).unwrap()).unwrap();
    let img = Image::open(&png).unwrap();
    // One scene: its two panels side by side.
    assert_eq!((img.width, img.height), (2 * PANEL.0, PANEL.1));
    let dark = img.pixels.iter().filter(|p| p.iter().all(|&c| c < 0.3));
    assert!(dark.count() > 2000, "text and axes are drawn");
    let svg_path = dir.path().join("plot.SVG");
    let svg = bench(&rows(), &options(), &svg_path).unwrap();
    let svg = String::from_utf8(svg).unwrap();
    let (elements, balanced) = svg_elements(&svg);
    assert!(balanced, "{svg}");
    assert!(elements.iter().filter(|e| e.starts_with("text")).count() > 20);
    for text in [
        "cornell: settings against their converged reference",
        "samples gpu, vs CPU f64 at 1024 spp",
        "depth gpu, vs CPU f64 at depth 64",
        "RMSE against CPU f64 at the same settings",
        "median render time (ms, compile excluded)",
    ] {
        assert!(svg.contains(text), "{text:?} missing");
    }
    // Negative control for the element check: a cut-off SVG is not balanced.
    assert!(!svg_elements(&svg[..svg.len() / 2]).1);
}

#[test]
fn each_sweep_is_one_line_through_its_points_in_order() {
    let [sweeps, checks] = panels(&rows(), "cornell", &options());
    let svg = svg(std::slice::from_ref(&sweeps)).unwrap();
    // Series 0 is samples on the GPU: one line through its 4 points, time rising and error
    // falling (pixel y grows downwards); the legend's sample line has 2 points.
    let lines = polylines(&svg, PALETTE[0]);
    let line: Vec<&Vec<(f64, f64)>> = lines.iter().filter(|l| l.len() > 2).collect();
    assert_eq!(line.len(), 1, "{lines:?}");
    assert_eq!(line[0].len(), 4);
    assert!(
        line[0]
            .windows(2)
            .all(|w| w[1].0 > w[0].0 && w[1].1 > w[0].1)
    );
    // The same panel with its points unjoined has no such line (negative control), and
    // neither has the checks panel, whose families are not sweeps.
    let mut loose = sweeps.clone();
    loose.series.iter_mut().for_each(|s| s.joined = false);
    let svg = super::svg(&[loose]).unwrap();
    assert!(polylines(&svg, PALETTE[0]).iter().all(|l| l.len() <= 2));
    assert!(checks.series.iter().all(|s| !s.joined));
    assert!(sweeps.series.iter().all(|s| s.joined));
}

#[test]
fn errors_against_different_references_go_to_different_panels() {
    let [sweeps, checks] = panels(&rows(), "cornell", &options());
    let families = |p: &Panel| -> Vec<String> {
        p.series
            .iter()
            .map(|s| s.name.split(',').next().unwrap_or("").to_string())
            .collect()
    };
    assert_eq!(
        families(&sweeps),
        ["samples gpu", "samples cpu", "depth gpu"]
    );
    assert_eq!(
        families(&checks),
        ["precision gpu", "shader gpu", "numerics gpu"]
    );
    assert!(sweeps.y_desc.contains("converged"));
    assert!(checks.y_desc.contains("same settings"));
    let opts = Options {
        reference_samples: 256,
        samples: 1,
        ..Options::default()
    };
    let [sweeps, _] = panels(&rows(), "cornell", &opts);
    assert_eq!(sweeps.series[0].name, "samples gpu, vs CPU f64 at 256 spp");
}

#[test]
fn points_on_top_of_each_other_share_one_label() {
    let [_, checks] = panels(&rows(), "cornell", &options());
    // 1 pixel per unit, so that the points' own values are their pixels.
    let labels = clusters(&checks, &|(x, y)| (x as i32, (y * 1e4) as i32));
    let texts: Vec<&str> = labels.iter().map(|l| l.text.as_str()).collect();
    assert!(
        texts.contains(&"robust, naive sphere, robust +1e5, naive sphere +1e5"),
        "{texts:?}"
    );
    // Points apart keep their own labels (negative control): eps 1e-3 sits far above.
    assert!(texts.contains(&"eps 1e-3, eps 1e-3 +1e5"), "{texts:?}");
    assert!(texts.contains(&"world f32 +1e5"), "{texts:?}");
    assert!(texts.contains(&"baked") && texts.contains(&"generic, specialised"));
}

#[test]
fn plot_names_are_checked_before_a_run() {
    for (name, output) in [
        ("p.svg", Output::Svg),
        ("p.SVG", Output::Svg),
        ("p.png", Output::Bitmap(Format::Png)),
        ("p.exr", Output::Bitmap(Format::Exr)),
    ] {
        assert_eq!(Output::from_path(Path::new(name)).unwrap(), output);
    }
    let err = check_path(Path::new("p.bmp")).unwrap_err().to_string();
    assert!(
        err.starts_with("p.bmp: ") && err.contains(".svg, .png or .exr"),
        "{err}"
    );
    let err = check_path(Path::new("/no/such/dir/p.svg")).unwrap_err();
    assert!(err.to_string().contains("does not exist"), "{err}");
    assert!(check_path(Path::new("p.svg")).is_ok());
}

#[test]
fn axes_span_whole_decades_with_readable_ticks() {
    let near = |r: std::ops::Range<f64>, lo: f64, hi: f64| {
        (r.start / lo - 1.0).abs() < 1e-6 && (r.end / hi - 1.0).abs() < 1e-6
    };
    assert!(near(decades([2.3, 700.0].into_iter()), 1.0, 1000.0));
    assert!(near(decades([5.0].into_iter()), 1.0, 10.0));
    // A point close to a decade gets room beyond it.
    assert!(near(decades([1.1, 9.5].into_iter()), 0.1, 100.0));
    assert!(near(decades([1.5e-5, 0.28].into_iter()), 1e-5, 1.0));
    assert_eq!(decades(std::iter::empty()), 1.0..10.0);
    let ticks: Vec<String> = [1e-5, 0.001, 0.02, 1.0, 100.0, 1e4].map(tick).to_vec();
    assert_eq!(ticks, ["1e-5", "0.001", "0.02", "1", "100", "1e4"]);
}
