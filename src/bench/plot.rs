//! The error-against-time plot of `whitted bench`, drawn with plotters. Per scene, two log-log
//! panels of RMSE against median render time: one for the settings that trade time for error
//! (samples, depth, min_weight, each against its own converged reference), one for the GPU and
//! numerics checks (precision, shader, numerics, each against the CPU at the same settings), so
//! that no axis mixes errors against different kinds of reference. The points of a family that
//! sweeps a setting are joined in order; labels go where they overlap nothing ([`place`]).
//!
//! The text is DejaVu Sans (src/bench/plot/font/DejaVuSans-Latin1.ttf, a Latin-1 subset; Bitstream Vera
//! license, in src/bench/plot/font/DejaVuSans-LICENSE.txt), embedded so that the PNG looks the same
//! everywhere; the SVG names it, with sans-serif as the fallback.

mod place;

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::bench::{Options, Row};
use crate::image::{Format, Image};
use crate::{Error, Result};
use place::{Obstacles, Px, Rect};

static FONT: &[u8] = include_bytes!("plot/font/DejaVuSans-Latin1.ttf");
/// The name the font is registered under, which the SVG writes as its font-family.
const FAMILY: &str = "DejaVu Sans, sans-serif";

/// One panel's size in pixels; a scene's two panels sit side by side.
const PANEL: (u32, u32) = (720, 520);

/// The settings swept against a converged reference, drawn joined in order; the other
/// families are checked against the CPU at the same settings, but for adaptive sampling,
/// whose points (thresholds at two depths) share the sample counts' reference.
const SWEEPS: [&str; 3] = ["samples", "depth", "min_weight"];

/// Colours for the series of a panel, in order (the Tableau 10 palette).
const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// How the plot is written, from the end of its file name.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Output {
    Svg,
    Bitmap(Format),
}

impl Output {
    fn from_path(path: &Path) -> Result<Output> {
        let svg = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("svg"));
        if svg {
            return Ok(Output::Svg);
        }
        Format::from_path(path)
            .map(Output::Bitmap)
            .map_err(|_| Error::Output {
                path: path.display().to_string(),
                message: "unknown plot format: the file name must end in .svg, .png or .exr".into(),
            })
    }
}

/// Checks the plot's file name (.svg, .png or .exr) and that its folder exists.
pub fn check_path(path: &Path) -> Result<()> {
    Output::from_path(path)?;
    crate::fsio::output_dir(path).map(|_| ())
}

/// One point: time, error and its label.
#[derive(Clone, Debug, PartialEq)]
struct Point {
    x: f64,
    y: f64,
    label: String,
}

/// One family on one backend, its points in the order measured.
#[derive(Clone, Debug, PartialEq)]
struct Series {
    /// The legend's text: family, backend and reference.
    name: String,
    cpu: bool,
    /// Whether the points are a sweep, drawn joined in order.
    joined: bool,
    points: Vec<Point>,
}

/// One panel: a title, what the vertical axis measures against, its series.
#[derive(Clone, Debug, PartialEq)]
struct Panel {
    title: String,
    y_desc: String,
    series: Vec<Series>,
}

/// What the family's images are measured against (see [`crate::bench::run`]).
fn reference(family: &str, options: &Options) -> String {
    match family {
        "samples" | "adaptive" => format!("CPU f64 at {} spp", options.reference_samples),
        "depth" => "CPU f64 at depth 64".into(),
        "min_weight" => "CPU f64 at min_weight 0".into(),
        "shader" => "CPU f64, same 16 spp".into(),
        "numerics" => "CPU f64 (robust), same scene".into(),
        _ => "CPU f64, same settings".into(),
    }
}

/// The two panels of `scene`: the sweeps, then the checks at the same settings.
fn panels(rows: &[Row], scene: &str, options: &Options) -> [Panel; 2] {
    let mut sweeps = Panel {
        title: format!("{scene}: settings against their converged reference"),
        y_desc: "RMSE against the converged image (linear, 0-1)".into(),
        series: Vec::new(),
    };
    let mut checks = Panel {
        title: format!("{scene}: GPU and numerics against the CPU"),
        y_desc: "RMSE against CPU f64 at the same settings (linear, 0-1)".into(),
        series: Vec::new(),
    };
    for r in rows.iter().filter(|r| r.scene == scene) {
        let joined = SWEEPS.contains(&r.family);
        let converged = joined || r.family == "adaptive";
        let panel = if converged { &mut sweeps } else { &mut checks };
        let name = format!(
            "{} {}, vs {}",
            r.family,
            r.backend,
            reference(r.family, options)
        );
        let i = match panel.series.iter().position(|s| s.name == name) {
            Some(i) => i,
            None => {
                panel.series.push(Series {
                    name,
                    cpu: r.backend == "cpu",
                    joined,
                    points: Vec::new(),
                });
                panel.series.len() - 1
            }
        };
        if r.ms.is_finite() && r.rmse.is_finite() {
            panel.series[i].points.push(Point {
                x: r.ms.max(1e-3),
                // Exact agreement would sit at minus infinity; 1e-7 is below anything an f32
                // image can show.
                y: r.rmse.max(1e-7),
                label: r.config.clone(),
            });
        }
    }
    [sweeps, checks]
}

/// The plot of a bench run, encoded for `path`: SVG when its name ends in .svg, else PNG (or
/// EXR, for a name ending in .exr).
pub fn bench(rows: &[Row], options: &Options, path: &Path) -> Result<Vec<u8>> {
    let output = Output::from_path(path)?;
    let mut scenes: Vec<&str> = Vec::new();
    for r in rows {
        if !scenes.contains(&r.scene.as_str()) {
            scenes.push(&r.scene);
        }
    }
    // A panel no family measured (`--families` leaving it out) is not drawn.
    let all: Vec<Panel> = scenes
        .iter()
        .flat_map(|s| panels(rows, s, options))
        .filter(|p| !p.series.is_empty())
        .collect();
    let failed = |message: String| Error::Output {
        path: path.display().to_string(),
        message: format!("cannot draw the plot: {message}"),
    };
    match output {
        Output::Svg => svg(&all).map(String::into_bytes).map_err(failed),
        Output::Bitmap(format) => {
            bitmap(&all)
                .map_err(failed)?
                .encode(format)
                .map_err(|m| Error::Output {
                    path: path.display().to_string(),
                    message: m,
                })
        }
    }
}

/// The size of the whole plot: two panels a row.
fn size(panels: &[Panel]) -> (u32, u32) {
    let rows = panels.len().div_ceil(2).max(1) as u32;
    (2 * PANEL.0, rows * PANEL.1)
}

/// The panels drawn as SVG.
fn svg(panels: &[Panel]) -> std::result::Result<String, String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, size(panels)).into_drawing_area();
        draw(&root, panels)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// The panels drawn into an image (8-bit values, as a PNG stores them).
fn bitmap(panels: &[Panel]) -> std::result::Result<Image, String> {
    let (w, h) = size(panels);
    let mut rgb = vec![0u8; 3 * w as usize * h as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        draw(&root, panels)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(Image {
        width: w,
        height: h,
        pixels: rgb
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]].map(|v| f32::from(v) / 255.0))
            .collect(),
    })
}

/// The font, registered with plotters once.
fn font(size: u32) -> std::result::Result<TextStyle<'static>, String> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, FONT).is_ok());
    if !ok {
        return Err("the embedded font does not load".into());
    }
    Ok((FAMILY, size).into_font().color(&BLACK))
}

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    panels: &[Panel],
) -> std::result::Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (w, h) = root.dim_in_pixel();
    let rows = (h / PANEL.1).max(1) as usize;
    let areas = root.split_evenly((rows, (w / PANEL.0).max(1) as usize));
    for (area, panel) in areas.iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    Ok(())
}

/// Whole decades around the values, at least one, with a tenth of a decade or more to spare
/// on each side so that no point sits on an axis.
fn decades(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v.log10()), hi.max(v.log10()))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return 1.0..10.0;
    }
    let (lo, hi) = ((lo - 0.1).floor(), (hi + 0.1).ceil());
    // A hair wider, so that rounding in plotters' tick placement keeps the end decades.
    10f64.powf(lo) * (1.0 - 1e-9)..10f64.powf(hi) * (1.0 + 1e-9)
}

/// A tick label: plain decimals from 0.001 to 1000, powers of ten beyond.
fn tick(v: f64) -> String {
    if (1e-3..1e4).contains(&v) {
        let digits = (-(v.log10().floor() as i32)).max(0) as usize;
        format!("{v:.digits$}")
    } else {
        format!("{v:.0e}")
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> std::result::Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let legend_rows = panel.series.len().div_ceil(2) as i32;
    let (top, bottom) = area.split_vertically(PANEL.1 as i32 - 16 - 20 * legend_rows);
    let points = || panel.series.iter().flat_map(|s| &s.points);
    let mut chart = ChartBuilder::on(&top)
        .caption(&panel.title, font(17)?)
        .margin(14)
        .x_label_area_size(44)
        .y_label_area_size(72)
        .build_cartesian_2d(
            decades(points().map(|p| p.x)).log_scale(),
            decades(points().map(|p| p.y)).log_scale(),
        )
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("median render time (ms, compile excluded)")
        .y_desc(&panel.y_desc)
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(&|v| tick(*v))
        .label_style(font(12)?)
        .axis_desc_style(font(13)?)
        .bold_line_style(RGBColor(215, 215, 215))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(err)?;
    let mut obstacles = Obstacles::default();
    for (i, s) in panel.series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let xy = s.points.iter().map(|p| (p.x, p.y));
        if s.joined {
            chart
                .draw_series(LineSeries::new(xy.clone(), colour.stroke_width(2)))
                .map_err(err)?;
            let px: Vec<Px> = xy.clone().map(|c| chart.backend_coord(&c)).collect();
            obstacles
                .segments
                .extend(px.windows(2).map(|w| (w[0], w[1])));
        }
        if s.cpu {
            chart.draw_series(
                xy.clone().map(|c| {
                    EmptyElement::at(c) + Rectangle::new([(-4, -4), (4, 4)], colour.filled())
                }),
            )
        } else {
            chart.draw_series(xy.clone().map(|c| Circle::new(c, 4, colour.filled())))
        }
        .map_err(err)?;
        let px = xy.map(|c| chart.backend_coord(&c));
        obstacles
            .markers
            .extend(px.map(|p| Rect::around(p, place::MARKER)));
    }
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let plot_box = Rect {
        x0: xs.start,
        y0: ys.start,
        x1: xs.end,
        y1: ys.end,
    };
    let labels = clusters(panel, &|c| chart.backend_coord(&c));
    draw_labels(&top, &labels, &obstacles, plot_box)?;
    draw_legend(&bottom, panel)
}

/// A label for one point, or for points of one series that lie within a few pixels of each
/// other (their labels joined), at the first one's pixel position.
struct Label {
    at: Px,
    text: String,
    colour: RGBColor,
}

/// The panel's labels: points of one series closer than this many pixels share one.
const CLUSTER: i32 = 5;

fn clusters(panel: &Panel, px: &dyn Fn((f64, f64)) -> Px) -> Vec<Label> {
    let mut out: Vec<Label> = Vec::new();
    for (i, s) in panel.series.iter().enumerate() {
        let first = out.len();
        for p in &s.points {
            let at = px((p.x, p.y));
            let near = out[first..]
                .iter_mut()
                .find(|l| (l.at.0 - at.0).abs().max((l.at.1 - at.1).abs()) <= CLUSTER);
            match near {
                Some(l) => {
                    l.text.push_str(", ");
                    l.text.push_str(&p.label);
                }
                None => out.push(Label {
                    at,
                    text: p.label.clone(),
                    colour: PALETTE[i % PALETTE.len()],
                }),
            }
        }
    }
    out
}

/// Draws the labels where [`place::place`] puts them (positions in the backend's pixels, as
/// `area` is part of it), with a leader line to each that sits away from its point.
fn draw_labels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: &[Label],
    obstacles: &Obstacles,
    plot_box: Rect,
) -> std::result::Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let style = font(12)?;
    let mut sizes = Vec::new();
    for l in labels {
        let (w, h) = area.estimate_text_size(&l.text, &style).map_err(err)?;
        // A pixel of room around the glyphs, which reach a little past the layout box.
        sizes.push((w as i32 + 2, h as i32 + 4));
    }
    let anchors: Vec<Px> = labels.iter().map(|l| l.at).collect();
    let boxes = place::place(&anchors, &sizes, obstacles, plot_box);
    let (bx, by) = area.get_base_pixel();
    let local = |p: Px| (p.0 - bx, p.1 - by);
    for (l, b) in labels.iter().zip(boxes) {
        // A label with no free place is left out rather than drawn over another.
        let Some(b) = b else { continue };
        if place::needs_leader(&b, l.at) {
            let line = PathElement::new(
                vec![local(l.at), local(b.nearest(l.at))],
                RGBColor(150, 150, 150),
            );
            area.draw(&line).map_err(err)?;
        }
        let text = Text::new(
            l.text.clone(),
            local((b.x0 + 1, b.y0 + 2)),
            style.color(&l.colour),
        );
        area.draw(&text).map_err(err)?;
    }
    Ok(())
}

/// The legend under the chart, two entries a row: each series' marker, line and name (which
/// says what its error is measured against).
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> std::result::Result<(), String> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let style = font(12)?;
    let (w, _) = area.dim_in_pixel();
    let column = (w as i32 - 80) / 2;
    for (i, s) in panel.series.iter().enumerate() {
        let colour = PALETTE[i % PALETTE.len()];
        let (x, y) = (80 + column * (i as i32 % 2), 6 + 20 * (i as i32 / 2));
        if s.joined {
            let line = PathElement::new(vec![(x, y + 7), (x + 24, y + 7)], colour.stroke_width(2));
            area.draw(&line).map_err(err)?;
        }
        if s.cpu {
            let square = Rectangle::new([(x + 8, y + 3), (x + 16, y + 11)], colour.filled());
            area.draw(&square).map_err(err)?;
        } else {
            area.draw(&Circle::new((x + 12, y + 7), 4, colour.filled()))
                .map_err(err)?;
        }
        area.draw(&Text::new(s.name.clone(), (x + 32, y), style.clone()))
            .map_err(err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
