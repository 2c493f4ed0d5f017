//! A log-log scatter plot rendered straight into an [`Image`]: what `whitted bench` draws to
//! show error against time, one labelled point per configuration, coloured by family.

use crate::Image;
use crate::font::{HEIGHT, draw_text, text_width};

/// One point of the plot.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Horizontal value (> 0; smaller ones are drawn at the left edge).
    pub x: f64,
    /// Vertical value (> 0; smaller ones are drawn at the bottom edge).
    pub y: f64,
    /// Text written next to the point.
    pub label: String,
    /// Index into the series names, which picks the colour.
    pub series: usize,
}

const PALETTE: [[f32; 3]; 8] = [
    [0.12, 0.47, 0.71],
    [0.84, 0.15, 0.16],
    [0.17, 0.63, 0.17],
    [1.0, 0.5, 0.05],
    [0.58, 0.4, 0.74],
    [0.55, 0.34, 0.29],
    [0.89, 0.47, 0.76],
    [0.09, 0.75, 0.81],
];

fn decade_label(e: i32) -> String {
    match e {
        -2..=3 => format!("{}", 10f64.powi(e)),
        _ => format!("1e{e}"),
    }
}

/// Draws `points` on log10 axes that span whole decades around them.
pub fn loglog(
    points: &[Point],
    series: &[String],
    title: &str,
    x_label: &str,
    y_label: &str,
) -> Image {
    let (w, h) = (1000u32, 680u32);
    let (left, right, top, bottom) = (80u32, 230u32, 40u32, 60u32);
    let mut img = Image {
        width: w,
        height: h,
        pixels: vec![[1.0; 3]; (w * h) as usize],
    };
    let logs = |v: f64| v.max(1e-300).log10();
    let finite: Vec<&Point> = points
        .iter()
        .filter(|p| p.x.is_finite() && p.y.is_finite())
        .collect();
    let range = |f: &dyn Fn(&Point) -> f64| {
        let lo = finite
            .iter()
            .map(|p| logs(f(p)))
            .fold(f64::INFINITY, f64::min);
        let hi = finite
            .iter()
            .map(|p| logs(f(p)))
            .fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() && hi.is_finite() {
            (
                lo.floor() as i32,
                (hi.ceil() as i32).max(lo.floor() as i32 + 1),
            )
        } else {
            (0, 1)
        }
    };
    let (x0, x1) = range(&|p| p.x);
    let (y0, y1) = range(&|p| p.y);
    let (pw, ph) = (w - left - right, h - top - bottom);
    let px = |v: f64| {
        let t = ((logs(v) - x0 as f64) / (x1 - x0) as f64).clamp(0.0, 1.0);
        left + (t * pw as f64).round() as u32
    };
    let py = |v: f64| {
        let t = ((logs(v) - y0 as f64) / (y1 - y0) as f64).clamp(0.0, 1.0);
        top + ph - (t * ph as f64).round() as u32
    };
    let put = |img: &mut Image, x: u32, y: u32, c: [f32; 3]| {
        if x < img.width && y < img.height {
            img.pixels[(y * img.width + x) as usize] = c;
        }
    };
    let grey = [0.85; 3];
    let black = [0.0; 3];
    for e in x0..=x1 {
        let x = left + ((e - x0) as f64 / (x1 - x0) as f64 * pw as f64).round() as u32;
        for y in top..=top + ph {
            put(&mut img, x, y, grey);
        }
        let label = decade_label(e);
        draw_text(
            &mut img,
            x.saturating_sub(text_width(&label, 1) / 2),
            top + ph + 6,
            &label,
            1,
            black,
        );
    }
    for e in y0..=y1 {
        let y = top + ph - ((e - y0) as f64 / (y1 - y0) as f64 * ph as f64).round() as u32;
        for x in left..=left + pw {
            put(&mut img, x, y, grey);
        }
        let label = decade_label(e);
        draw_text(
            &mut img,
            left.saturating_sub(text_width(&label, 1) + 6),
            y.saturating_sub(3),
            &label,
            1,
            black,
        );
    }
    for x in left..=left + pw {
        put(&mut img, x, top + ph, black);
    }
    for y in top..=top + ph {
        put(&mut img, left, y, black);
    }
    draw_text(&mut img, left, 6, title, 2, black);
    draw_text(
        &mut img,
        left + pw / 2 - text_width(x_label, 1) / 2,
        h - 22,
        x_label,
        1,
        black,
    );
    draw_text(&mut img, 8, top - 14, y_label, 1, black);
    // Points, then their labels beside them (alternately above and below, to keep
    // neighbours apart).
    for (i, p) in finite.iter().enumerate() {
        let c = PALETTE[p.series % PALETTE.len()];
        let (cx, cy) = (px(p.x), py(p.y));
        for dy in 0..7u32 {
            for dx in 0..7u32 {
                put(
                    &mut img,
                    (cx + dx).saturating_sub(3),
                    (cy + dy).saturating_sub(3),
                    c,
                );
            }
        }
        let ly = if i % 2 == 0 {
            cy.saturating_sub(HEIGHT + 4)
        } else {
            cy + 5
        };
        draw_text(&mut img, cx + 6, ly, &p.label, 1, c);
    }
    // Legend.
    let lx = left + pw + 20;
    for (i, name) in series.iter().enumerate() {
        let y = top + 10 + i as u32 * 18;
        let c = PALETTE[i % PALETTE.len()];
        for dy in 0..9u32 {
            for dx in 0..9u32 {
                put(&mut img, lx + dx, y + dy, c);
            }
        }
        draw_text(&mut img, lx + 16, y + 1, name, 1, black);
    }
    img
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_land_on_their_decades() {
        let pts = vec![
            Point {
                x: 1.0,
                y: 1e-3,
                label: "a".into(),
                series: 0,
            },
            Point {
                x: 100.0,
                y: 1e-1,
                label: "b".into(),
                series: 1,
            },
        ];
        let img = loglog(&pts, &["one".into(), "two".into()], "t", "ms", "rmse");
        assert_eq!((img.width, img.height), (1000, 680));
        // The first point is at the bottom-left corner of the plot area, in series 0's colour.
        let at = |x: u32, y: u32| img.pixels[(y * img.width + x) as usize];
        assert_eq!(at(80, 40 + 580), PALETTE[0]);
        assert_eq!(at(80 + 690, 40), PALETTE[1]);
    }
}
