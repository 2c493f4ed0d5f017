//! How far apart two images are: per-channel difference statistics (maximum, RMSE, counts
//! over 1/255 and 0.1, NaN/Inf), PSNR, percentiles of the per-pixel error, and NVIDIA's FLIP.

use crate::{Error, Image, Result};

/// How two images of the same size differ, per channel of every pixel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Difference {
    /// Pixels compared.
    pub pixels: usize,
    /// Largest absolute channel difference (over pixels where both are finite).
    pub max_abs: f32,
    /// Root mean square of the channel differences.
    pub rmse: f64,
    /// Pixels with some channel differing by more than 1/255 (one step of an 8-bit PNG).
    pub over_1_255: usize,
    /// Pixels with some channel differing by more than 0.1.
    pub over_0_1: usize,
    /// Pixels of the first image with a NaN or infinite channel.
    pub non_finite_a: usize,
    /// Pixels of the second image with a NaN or infinite channel.
    pub non_finite_b: usize,
}

impl Difference {
    /// The share of pixels within 1/255 on every channel.
    pub fn share_within_1_255(&self) -> f64 {
        1.0 - self.over_1_255 as f64 / self.pixels.max(1) as f64
    }
}

/// The largest channel difference of two pixels.
pub(crate) fn pixel_error(p: &[f32; 3], q: &[f32; 3]) -> f32 {
    (0..3).map(|i| (p[i] - q[i]).abs()).fold(0.0f32, f32::max)
}

/// Compares two images of the same size.
///
/// ```
/// let a = whitted::Image::new(2, 2);
/// let mut b = a.clone();
/// b.pixels[3] = [0.0, 0.5, 0.0];
/// let d = whitted::metrics::difference(&a, &b).unwrap();
/// assert_eq!((d.over_1_255, d.max_abs), (1, 0.5));
/// ```
pub fn difference(a: &Image, b: &Image) -> Result<Difference> {
    if (a.width, a.height) != (b.width, b.height) {
        return Err(Error::Invalid(format!(
            "cannot compare a {}x{} image with a {}x{} one",
            a.width, a.height, b.width, b.height
        )));
    }
    let mut d = Difference {
        pixels: a.pixels.len(),
        ..Difference::default()
    };
    let mut sum_sq = 0.0f64;
    for (p, q) in a.pixels.iter().zip(&b.pixels) {
        let fa = p.iter().all(|v| v.is_finite());
        let fb = q.iter().all(|v| v.is_finite());
        d.non_finite_a += !fa as usize;
        d.non_finite_b += !fb as usize;
        if !(fa && fb) {
            d.over_1_255 += 1;
            d.over_0_1 += 1;
            continue;
        }
        let mut worst = 0.0f32;
        for i in 0..3 {
            let e = (p[i] - q[i]).abs();
            worst = worst.max(e);
            sum_sq += (e as f64) * (e as f64);
        }
        d.max_abs = d.max_abs.max(worst);
        d.over_1_255 += (worst > 1.0 / 255.0) as usize;
        d.over_0_1 += (worst > 0.1) as usize;
    }
    d.rmse = (sum_sq / (3 * d.pixels.max(1)) as f64).sqrt();
    Ok(d)
}

/// Everything `whitted compare` reports about a test image against a reference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorReport {
    /// Counts, maximum and RMSE.
    pub difference: Difference,
    /// Peak signal-to-noise ratio in dB for a peak of 1 (infinite for identical images).
    pub psnr: f64,
    /// Mean of NVIDIA's FLIP perceptual error over the 8-bit (PNG) encodings, in [0, 1].
    pub flip_mean: f32,
    /// 99th percentile of the per-pixel error (the largest channel difference).
    pub p99: f32,
    /// 99.9th percentile of the per-pixel error.
    pub p999: f32,
    /// 99th percentile of the FLIP error map.
    pub flip_p99: f32,
    /// The pixel (index into the images' pixels, row by row) with the largest per-pixel error
    /// (a NaN or Inf counting as the largest), the first of equals; None where no pixel
    /// differs.
    pub worst: Option<usize>,
}

/// Compares `test` with `reference` by every measure [`ErrorReport`] holds.
pub fn error_report(reference: &Image, test: &Image) -> Result<ErrorReport> {
    let difference = difference(reference, test)?;
    let mut worst: Option<(usize, f32)> = None;
    let mut errors: Vec<f32> = reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .map(|(p, q)| {
            let e = pixel_error(p, q);
            if e.is_nan() { f32::INFINITY } else { e }
        })
        .collect();
    for (i, &e) in errors.iter().enumerate() {
        if e > 0.0 && worst.is_none_or(|(_, w)| e > w) {
            worst = Some((i, e));
        }
    }
    errors.sort_by(f32::total_cmp);
    let percentile = |q: f64| {
        if errors.is_empty() {
            return 0.0;
        }
        let i = ((errors.len() as f64 * q).ceil() as usize).clamp(1, errors.len()) - 1;
        errors[i]
    };
    let psnr = if difference.rmse == 0.0 {
        f64::INFINITY
    } else {
        20.0 * (1.0 / difference.rmse).log10()
    };
    let (flip_mean, flip_p99) = flip_mean_and_p99(reference, test);
    Ok(ErrorReport {
        difference,
        psnr,
        flip_mean,
        p99: percentile(0.99),
        p999: percentile(0.999),
        flip_p99,
        worst: worst.map(|(i, _)| i),
    })
}

/// Mean FLIP error (Andersson et al. 2020, through the nv-flip crate, as wgpu's own image
/// tests use it) between the 8-bit encodings the PNG writer would produce. Sizes must match.
pub fn flip_mean(reference: &Image, test: &Image) -> f32 {
    flip_mean_and_p99(reference, test).0
}

/// The mean and the 99th percentile of the FLIP error map ([`flip_mean`]).
pub fn flip_mean_and_p99(reference: &Image, test: &Image) -> (f32, f32) {
    let as_flip =
        |img: &Image| nv_flip::FlipImageRgb8::with_data(img.width, img.height, &img.to_rgb8());
    let map = nv_flip::flip(
        as_flip(reference),
        as_flip(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&map);
    (pool.mean(), pool.get_percentile(0.99, false))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn error_report_measures_a_known_difference() {
        let a = Image::new(10, 10);
        let mut b = a.clone();
        b.pixels[0] = [0.5, 0.0, 0.0];
        b.pixels[1] = [0.0, 0.002, 0.0];
        let r = error_report(&a, &b).unwrap();
        assert_eq!(r.difference.over_1_255, 1);
        assert_eq!(r.difference.over_0_1, 1);
        assert_eq!(r.difference.max_abs, 0.5);
        // 100 pixels: the 99th percentile is the second largest error, the 99.9th the largest.
        assert_eq!((r.p99, r.p999), (0.002, 0.5));
        assert_eq!(r.worst, Some(0));
        assert_eq!(error_report(&a, &a).unwrap().worst, None);
        let mse = (0.25f64 + 0.002f64 * 0.002) / 300.0;
        assert!(
            (r.psnr - 10.0 * (1.0 / mse).log10()).abs() < 1e-3,
            "{}",
            r.psnr
        );
        assert!(r.flip_mean > 0.0);
        assert_eq!(error_report(&a, &a).unwrap().flip_mean, 0.0);
        assert!(error_report(&a, &a).unwrap().psnr.is_infinite());
    }
}
