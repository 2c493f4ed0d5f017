//! A linear float RGB image, and writing it as PNG (clamped, no gamma) or EXR (linear f32),
//! atomically: to a temporary file beside the target, then renamed over it.

use std::io::Write;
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
        let format = Format::from_path(path)?;
        let bytes = self.encode(format).map_err(|message| Error::Output {
            path: path.display().to_string(),
            message,
        })?;
        write_atomically(path, &bytes)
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
        let img = image::open(path).map_err(err)?;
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
    output_dir(path)?;
    Ok(format)
}

fn output_dir(path: &Path) -> Result<std::path::PathBuf> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    if !dir.is_dir() {
        return Err(Error::Output {
            path: path.display().to_string(),
            message: format!("the folder {} does not exist", dir.display()),
        });
    }
    Ok(dir)
}

/// Writes `bytes` to a temporary file next to `path` and renames it over `path`, so that a
/// reader never sees a partial file and a failure leaves any existing file as it was.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let shown = path.display().to_string();
    let dir = output_dir(path)?;
    let name = path.file_name().ok_or_else(|| Error::Output {
        path: shown.clone(),
        message: "the output path names no file".into(),
    })?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let io = |source| Error::Io {
        path: shown.clone(),
        source,
    };
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(io(e));
    }
    Ok(())
}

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

/// A picture of where two images differ: black where they agree, then blue, green, yellow
/// and red as the largest channel difference rises to `scale` and beyond; magenta where
/// either pixel is NaN or infinite.
pub fn difference_image(a: &Image, b: &Image, scale: f32) -> Result<Image> {
    difference(a, b)?;
    let pixels = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .map(|(p, q)| {
            if !p.iter().chain(q).all(|v| v.is_finite()) {
                return [1.0, 0.0, 1.0];
            }
            let e = (0..3).map(|i| (p[i] - q[i]).abs()).fold(0.0, f32::max);
            heat((e / scale).clamp(0.0, 1.0))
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
