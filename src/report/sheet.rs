//! The sheet `whitted compare --diff` writes: the reference, the test image and the heat map of
//! their per-pixel error side by side, each under its name, with the heat map's legend strip.

use super::heat::{difference_image, heat};
use crate::font;
use crate::metrics::difference;
use crate::{Image, Result};

/// Grey of the sheet's background, between the panels and around the text.
const BACKGROUND: [f32; 3] = [0.15; 3];
/// Colour of the names, the legend's ticks and its labels.
const INK: [f32; 3] = [1.0; 3];

/// The sheet: `names[0]`'s image (the reference) | `names[1]`'s (the test) | heat map of the
/// per-pixel error on a log scale, each panel under its name, with a legend strip under the
/// heat map (ticks at 1e-4 ... 1). NaN or infinite pixels show magenta. A name too wide for
/// its panel loses its part in parentheses ("cpu (f64)" becomes "cpu"), or is left out.
///
/// ```
/// let a = whitted::Image::new(64, 32);
/// let sheet = whitted::report::comparison_sheet(&a, &a, ["cpu (f64)", "gpu (f32)"]).unwrap();
/// assert_eq!(sheet.width, 3 * 64 + 2 * 4);
/// ```
pub fn comparison_sheet(reference: &Image, test: &Image, names: [&str; 2]) -> Result<Image> {
    difference(reference, test)?;
    let (w, h) = (reference.width, reference.height);
    let zoom = if w >= 256 { 2 } else { 1 };
    let gap = 4;
    let title_h = gap + font::HEIGHT * zoom + gap;
    let legend_h = 10 + font::HEIGHT * zoom + 2;
    let (width, height) = (3 * w + 2 * gap, title_h + h + gap + legend_h);
    let mut sheet = Image {
        width,
        height,
        pixels: vec![BACKGROUND; (width * height) as usize],
    };
    let heat_map = difference_image(reference, test)?.pixels;
    let panels = [
        (names[0], &reference.pixels),
        (names[1], &test.pixels),
        ("error (log scale)", &heat_map),
    ];
    for (panel, (name, pixels)) in panels.into_iter().enumerate() {
        let x0 = panel as u32 * (w + gap);
        for y in 0..h {
            for x in 0..w {
                put(
                    &mut sheet,
                    x0 + x,
                    title_h + y,
                    pixels[(y * w + x) as usize],
                );
            }
        }
        if let Some(text) = fitting(name, w, zoom) {
            let tx = x0 + (w - font::text_width(text, zoom)) / 2;
            font::draw_text(&mut sheet, tx, gap, text, zoom, INK);
        }
    }
    legend(&mut sheet, 2 * (w + gap), title_h + h + gap, w, zoom);
    Ok(sheet)
}

/// `name`, or its part before " (", whichever first fits in `width` pixels at `zoom`.
fn fitting(name: &str, width: u32, zoom: u32) -> Option<&str> {
    let short = name.split(" (").next().unwrap_or(name);
    [name, short]
        .into_iter()
        .find(|t| font::text_width(t, zoom) <= width)
}

/// The legend, `w` pixels wide with its top-left corner at (x0, y0): the colour ramp, and a
/// label under each decade.
fn legend(sheet: &mut Image, x0: u32, y0: u32, w: u32, zoom: u32) {
    for x in 0..w {
        let c = heat(x as f32 / (w - 1).max(1) as f32);
        for y in 0..6 {
            put(sheet, x0 + x, y0 + y, c);
        }
    }
    // Every decade gets a tick; labels skip decades where the strip is too narrow for them
    // (the end labels are pushed inwards, so neighbours need one and a half labels of room).
    let room = font::text_width("1e-4", zoom) * 3 / 2 + 4;
    let step = [1, 2, 4]
        .into_iter()
        .find(|s| w / 4 * s >= room)
        .unwrap_or(4);
    for (i, label) in ["1e-4", "1e-3", "1e-2", "0.1", "1"].iter().enumerate() {
        let at = x0 + (i as u32 * (w - 1)) / 4;
        if !(i as u32).is_multiple_of(step) {
            for y in 6..8 {
                put(sheet, at, y0 + y, INK);
            }
            continue;
        }
        for y in 6..9 {
            put(sheet, at, y0 + y, INK);
        }
        let text_w = font::text_width(label, zoom);
        let tx = at
            .saturating_sub(text_w / 2)
            .clamp(x0, (x0 + w).saturating_sub(text_w).max(x0));
        font::draw_text(sheet, tx, y0 + 10, label, zoom, INK);
    }
}

/// Sets a pixel of `img`, clipping what falls outside.
fn put(img: &mut Image, x: u32, y: u32, c: [f32; 3]) {
    if x < img.width && y < img.height {
        img.pixels[(y * img.width + x) as usize] = c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pixels of ink in the band over panel `panel` of a sheet of `w`-wide panels.
    fn ink_over(sheet: &Image, panel: u32, w: u32) -> usize {
        let x0 = panel * (w + 4);
        let band = 4 + font::HEIGHT + 4;
        (0..band)
            .flat_map(|y| (x0..x0 + w).map(move |x| (x, y)))
            .filter(|&(x, y)| sheet.get(x, y) == INK)
            .count()
    }

    #[test]
    fn every_panel_is_named_and_copied_under_its_name() {
        let mut a = Image::new(64, 20);
        a.pixels[0] = [0.5, 0.25, 0.0];
        let b = Image::new(64, 20);
        let sheet = comparison_sheet(&a, &b, ["cpu (f64)", "gpu (f32)"]).unwrap();
        assert_eq!(sheet.width, 3 * 64 + 8);
        for panel in 0..3 {
            assert!(ink_over(&sheet, panel, 64) > 0, "panel {panel} has no name");
        }
        // Negative control: with empty names the bands over the two images stay background.
        let unnamed = comparison_sheet(&a, &b, ["", ""]).unwrap();
        assert_eq!(
            (ink_over(&unnamed, 0, 64), ink_over(&unnamed, 1, 64)),
            (0, 0)
        );
        let top = 4 + font::HEIGHT + 4;
        assert_eq!(
            sheet.get(0, top),
            a.pixels[0],
            "the reference sits under its name"
        );
        assert_eq!(
            sheet.get(68, top),
            b.pixels[0],
            "the test image under its name"
        );
        assert_ne!(
            sheet.get(136, top),
            [0.0; 3],
            "the error shows in the heat map"
        );
    }

    #[test]
    fn a_name_too_wide_for_its_panel_is_shortened_or_left_out() {
        assert_eq!(fitting("cpu (f64)", 64, 1), Some("cpu (f64)"));
        assert_eq!(fitting("cpu (f64)", 48, 1), Some("cpu"));
        assert_eq!(fitting("cpu (f64)", 16, 1), None);
        assert_eq!(fitting("error (log scale)", 64, 1), Some("error"));
        // Panels narrower than any name: the bands over them stay background.
        let a = Image::new(12, 12);
        let sheet = comparison_sheet(&a, &a, ["cpu (f64)", "gpu (f32)"]).unwrap();
        for panel in 0..3 {
            assert_eq!(ink_over(&sheet, panel, 12), 0, "panel {panel}");
        }
    }
}
