//! The heat map of the per-pixel error between two images: a logarithmic scale from
//! [`HEAT_MIN`] to 1, black -> blue -> green -> yellow -> red, magenta for NaN or Inf.

use crate::metrics::{difference, pixel_error};
use crate::{Image, Result};

/// The lower end of the heat map's logarithmic scale: errors at or below it are black.
pub const HEAT_MIN: f32 = 1e-4;

/// Where an error falls on the heat map's scale: log10 from [`HEAT_MIN`] (0) to 1 (1).
pub fn heat_position(e: f32) -> f32 {
    ((e.max(HEAT_MIN).log10() - HEAT_MIN.log10()) / -HEAT_MIN.log10()).clamp(0.0, 1.0)
}

/// A picture of where two images differ: the per-pixel error (largest channel difference)
/// on the log scale of the heat map, black at or below 1e-4, then blue, green, yellow and
/// red at 1; magenta where either pixel is NaN or infinite.
pub fn difference_image(a: &Image, b: &Image) -> Result<Image> {
    difference(a, b)?;
    let pixels = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| {
            if !p.iter().chain(q).all(|v| v.is_finite()) {
                return [1.0, 0.0, 1.0];
            }
            let e = pixel_error(p, q);
            if e <= HEAT_MIN {
                [0.0; 3]
            } else {
                heat(heat_position(e))
            }
        })
        .collect();
    Ok(Image {
        width: a.width,
        height: a.height,
        pixels,
    })
}

/// Black -> blue -> green -> yellow -> red over t in [0, 1].
pub fn heat(t: f32) -> [f32; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [1.0, 0.0, 0.0],
    ];
    if t <= 0.0 {
        return STOPS[0];
    }
    let x = t.min(1.0) * 4.0;
    let i = (x.floor() as usize).min(3);
    let f = x - i as f32;
    let (lo, hi) = (STOPS[i], STOPS[i + 1]);
    [0, 1, 2].map(|c| lo[c] + (hi[c] - lo[c]) * f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heat_scale_is_logarithmic_from_1e4_to_1() {
        assert_eq!(heat_position(1e-5), 0.0);
        assert_eq!(heat_position(1e-4), 0.0);
        assert!((heat_position(1e-2) - 0.5).abs() < 1e-6);
        assert_eq!(heat_position(2.0), 1.0);
        assert_eq!(heat(0.0), [0.0; 3]);
        assert_eq!(heat(1.0), [1.0, 0.0, 0.0]);
    }
}
