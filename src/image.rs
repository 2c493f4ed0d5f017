//! A linear float RGB image, and writing it as PNG (clamped, no gamma) or EXR (linear f32),
//! atomically: to a temporary file beside the target, then renamed over it.

use std::path::Path;

use crate::{Error, Result};

/// Linear RGB pixels, row-major from the top-left, three f32 per pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` RGB triples, row by row from the top.
    pub pixels: Vec<[f32; 3]>,
}

/// The file formats [`Image::save`] writes, chosen by extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// 8-bit RGB, `round(clamp(linear, 0, 1) * 255)`, no gamma curve.
    Png,
    /// 32-bit float RGB, linear and unclamped.
    Exr,
}

impl Format {
    /// The format for a path's extension (`.png` or `.exr`, any case).
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("exr") => Ok(Format::Exr),
            _ => Err(Error::Output {
                path: path.display().to_string(),
                message: "unknown output format: the file name must end in .png or .exr".into(),
            }),
        }
    }
}

impl Image {
    /// A black image.
    pub fn new(width: u32, height: u32) -> Image {
        Image {
            width,
            height,
            pixels: vec![[0.0; 3]; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y` (row 0 is the top).
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// The 8-bit sRGB-less encoding the PNG gets: `round(clamp(v, 0, 1) * 255)` per channel
    /// (NaN becomes 0).
    pub fn to_rgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.map(|v| (v.clamp(0.0, 1.0) * 255.0).round() as u8))
            .collect()
    }

    /// Writes the image as PNG or EXR, chosen by the extension. The file appears whole or not
    /// at all: the bytes go to a temporary file in the same folder, which is then renamed.
    ///
    /// ```
    /// let img = whitted::Image::new(4, 2);
    /// let path = std::env::temp_dir().join("whitted-doc-save.png");
    /// img.save(&path).unwrap();
    /// assert!(path.exists());
    /// # std::fs::remove_file(&path).unwrap();
    /// ```
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        Format::from_path(path)?;
        self.save_to(crate::fsio::PendingFile::create(path)?)
    }

    /// Like [`Image::save`], into an output prepared before the work began.
    pub fn save_to(&self, out: crate::fsio::PendingFile) -> Result<()> {
        let path = out.path();
        let format = Format::from_path(path)?;
        let bytes = self.encode(format).map_err(|message| Error::Output {
            path: path.display().to_string(),
            message,
        })?;
        out.commit(&bytes)
    }

    /// The bytes of the image in `format`.
    pub fn encode(&self, format: Format) -> Result<Vec<u8>, String> {
        let mut out = std::io::Cursor::new(Vec::new());
        match format {
            Format::Png => {
                let img = image::RgbImage::from_raw(self.width, self.height, self.to_rgb8())
                    .ok_or("image size does not match its pixel count")?;
                img.write_to(&mut out, image::ImageFormat::Png)
                    .map_err(|e| e.to_string())?;
            }
            Format::Exr => {
                let data: Vec<f32> = self.pixels.iter().flatten().copied().collect();
                let img = image::Rgb32FImage::from_raw(self.width, self.height, data)
                    .ok_or("image size does not match its pixel count")?;
                img.write_to(&mut out, image::ImageFormat::OpenExr)
                    .map_err(|e| e.to_string())?;
            }
        }
        Ok(out.into_inner())
    }

    /// Reads a PNG (8-bit, divided by 255) or EXR (linear f32) back into linear floats.
    pub fn open(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let format = Format::from_path(path)?;
        let err = |e: image::ImageError| Error::Output {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let bytes = crate::fsio::read_regular(path, crate::fsio::MAX_IMAGE_BYTES, "image")?;
        let img = image::load_from_memory_with_format(
            &bytes,
            match format {
                Format::Png => image::ImageFormat::Png,
                Format::Exr => image::ImageFormat::OpenExr,
            },
        )
        .map_err(err)?;
        let (width, height) = (img.width(), img.height());
        let pixels = match format {
            Format::Png => img
                .to_rgb8()
                .pixels()
                .map(|p| p.0.map(|c| c as f32 / 255.0))
                .collect(),
            Format::Exr => img.to_rgb32f().pixels().map(|p| p.0).collect(),
        };
        Ok(Image {
            width,
            height,
            pixels,
        })
    }

    /// Counts pixels with a NaN or infinite channel.
    pub fn non_finite_count(&self) -> usize {
        self.pixels
            .iter()
            .filter(|p| p.iter().any(|v| !v.is_finite()))
            .count()
    }
}

/// Checks, before any work is done, that an image can be saved at `path`: a known extension
/// and an existing folder. Returns the format.
pub fn check_output_path(path: &Path) -> Result<Format> {
    let format = Format::from_path(path)?;
    crate::fsio::output_dir(path)?;
    Ok(format)
}

pub use crate::fsio::write_atomically;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_clamps_and_rounds_without_gamma() {
        let img = Image {
            width: 4,
            height: 1,
            pixels: vec![
                [-1.0, 0.0, 0.5],
                [1.0, 2.0, 0.2],
                [f32::NAN, 0.499 / 255.0, 0.501 / 255.0],
                [1.0 / 255.0, 254.5 / 255.0, 1.0],
            ],
        };
        assert_eq!(
            img.to_rgb8(),
            vec![0, 0, 128, 255, 255, 51, 0, 0, 1, 1, 255, 255]
        );
    }

    #[test]
    fn exr_round_trips_unclamped_values() {
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![[-0.25, 1.5, 3.0e-7], [100.0, 0.5, 0.0]],
        };
        let path = std::env::temp_dir().join(format!("whitted-exr-{}.exr", std::process::id()));
        img.save(&path).unwrap();
        let back = Image::open(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(back, img);
    }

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

    #[test]
    fn the_heat_scale_is_logarithmic_from_1e4_to_1() {
        assert_eq!(heat_position(1e-5), 0.0);
        assert_eq!(heat_position(1e-4), 0.0);
        assert!((heat_position(1e-2) - 0.5).abs() < 1e-6);
        assert_eq!(heat_position(2.0), 1.0);
        assert_eq!(heat(0.0), [0.0; 3]);
        assert_eq!(heat(1.0), [1.0, 0.0, 0.0]);
    }

    #[test]
    fn unknown_extension_is_refused_before_writing() {
        let e = Image::new(1, 1).save("out.jpg").unwrap_err();
        assert!(e.to_string().contains(".png or .exr"), "{e}");
        assert!(!Path::new("out.jpg").exists());
    }
}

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
fn pixel_error(p: &[f32; 3], q: &[f32; 3]) -> f32 {
    (0..3).map(|i| (p[i] - q[i]).abs()).fold(0.0f32, f32::max)
}

/// Compares two images of the same size.
///
/// ```
/// let a = whitted::Image::new(2, 2);
/// let mut b = a.clone();
/// b.pixels[3] = [0.0, 0.5, 0.0];
/// let d = whitted::image::difference(&a, &b).unwrap();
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
}

/// Compares `test` with `reference` by every measure [`ErrorReport`] holds.
pub fn error_report(reference: &Image, test: &Image) -> Result<ErrorReport> {
    let difference = difference(reference, test)?;
    let mut errors: Vec<f32> = reference
        .pixels
        .iter()
        .zip(&test.pixels)
        .map(|(p, q)| {
            let e = pixel_error(p, q);
            if e.is_nan() { f32::INFINITY } else { e }
        })
        .collect();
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
    Ok(ErrorReport {
        difference,
        psnr,
        flip_mean: flip_mean(reference, test),
        p99: percentile(0.99),
        p999: percentile(0.999),
    })
}

/// Mean FLIP error (Andersson et al. 2020, through the nv-flip crate, as wgpu's own image
/// tests use it) between the 8-bit encodings the PNG writer would produce. Sizes must match.
pub fn flip_mean(reference: &Image, test: &Image) -> f32 {
    let as_flip =
        |img: &Image| nv_flip::FlipImageRgb8::with_data(img.width, img.height, &img.to_rgb8());
    let map = nv_flip::flip(
        as_flip(reference),
        as_flip(test),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    nv_flip::FlipPool::from_image(&map).mean()
}

/// The lower end of the heat map's logarithmic scale: errors at or below it are black.
pub const HEAT_MIN: f32 = 1e-4;

/// Where an error falls on the heat map's scale: log10 from [`HEAT_MIN`] (0) to 1 (1).
pub fn heat_position(e: f32) -> f32 {
    ((e.max(HEAT_MIN).log10() - HEAT_MIN.log10()) / -HEAT_MIN.log10()).clamp(0.0, 1.0)
}

/// The sheet `whitted compare --diff` writes: reference | test | heat map of the per-pixel
/// error on a log scale, with a legend strip under the heat map (ticks at 1e-4 ... 1).
/// NaN or infinite pixels show magenta.
pub fn comparison_sheet(reference: &Image, test: &Image) -> Result<Image> {
    difference(reference, test)?;
    let (w, h) = (reference.width, reference.height);
    let zoom = if w >= 256 { 2 } else { 1 };
    let gap = 4;
    let legend_h = 10 + crate::font::HEIGHT * zoom + 2;
    let mut sheet = Image {
        width: 3 * w + 2 * gap,
        height: h + gap + legend_h,
        pixels: vec![[0.15; 3]; ((3 * w + 2 * gap) * (h + gap + legend_h)) as usize],
    };
    let heat_map = difference_image(reference, test)?.pixels;
    for (panel, pixels) in [&reference.pixels, &test.pixels, &heat_map]
        .into_iter()
        .enumerate()
    {
        let x0 = panel as u32 * (w + gap);
        for y in 0..h {
            for x in 0..w {
                sheet.put(x0 + x, y, pixels[(y * w + x) as usize]);
            }
        }
    }
    // The legend: the colour ramp under the heat map, and a label under each decade.
    let x0 = 2 * (w + gap);
    let y0 = h + gap;
    for x in 0..w {
        let c = heat(x as f32 / (w - 1).max(1) as f32);
        for y in 0..6 {
            sheet.put(x0 + x, y0 + y, c);
        }
    }
    // Every decade gets a tick; labels skip decades where the strip is too narrow for them
    // (the end labels are pushed inwards, so neighbours need one and a half labels of room).
    let room = crate::font::text_width("1e-4", zoom) * 3 / 2 + 4;
    let step = [1, 2, 4]
        .into_iter()
        .find(|s| w / 4 * s >= room)
        .unwrap_or(4);
    for (i, label) in ["1e-4", "1e-3", "1e-2", "0.1", "1"].iter().enumerate() {
        let at = x0 + (i as u32 * (w - 1)) / 4;
        if !(i as u32).is_multiple_of(step) {
            for y in 6..8 {
                sheet.put(at, y0 + y, [1.0; 3]);
            }
            continue;
        }
        for y in 6..9 {
            sheet.put(at, y0 + y, [1.0; 3]);
        }
        let text_w = crate::font::text_width(label, zoom);
        let tx = at
            .saturating_sub(text_w / 2)
            .clamp(x0, (x0 + w).saturating_sub(text_w).max(x0));
        crate::font::draw_text(&mut sheet, tx, y0 + 10, label, zoom, [1.0; 3]);
    }
    Ok(sheet)
}

impl Image {
    fn put(&mut self, x: u32, y: u32, c: [f32; 3]) {
        if x < self.width && y < self.height {
            self.pixels[(y * self.width + x) as usize] = c;
        }
    }
}

/// A picture of where two images differ: the per-pixel error (largest channel difference)
/// on the log scale of [`heat_position`], black at or below [`HEAT_MIN`], then blue, green,
/// yellow and red at 1; magenta where either pixel is NaN or infinite.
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
