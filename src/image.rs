//! A linear float RGB image, and writing it as PNG (clamped, no gamma) or EXR (linear f32),
//! atomically: to a temporary file beside the target, then renamed over it. The measures of
//! how two images differ are in [`crate::metrics`].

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

// How two images differ (`crate::metrics`), kept under this path for the code that names it
// here; and the pictures made from two images (the crate-private report module draws them):
// the heat map of their per-pixel error and the sheet `whitted compare --diff` writes.
pub use crate::metrics::{Difference, difference};
pub use crate::report::{comparison_sheet, difference_image};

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
