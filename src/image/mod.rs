//! A linear float RGB image, and writing it as PNG (8-bit, clamped; sRGB-encoded by default,
//! or the linear value itself: [`PngEncoding`]) or EXR (linear f32), atomically: to a
//! temporary file beside the target, then renamed over it. The measures of how two images
//! differ are in [`crate::metrics`].

mod encode;
mod tile;

use std::path::Path;

use crate::{Error, Result};
use encode::{encode_png, encode_png_as};
pub use encode::{srgb, srgb_to_linear};
pub use tile::{FULL_IMAGE_ATTRIBUTE, RENDER_ATTRIBUTE, Tile};

/// Largest width or height of an image, rendered or read (a scene's `width` and `height` are
/// bounded by it: [`crate::scene::limits::MAX_DIMENSION`]).
pub const MAX_DIMENSION: u32 = 16384;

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
    /// 8-bit RGB of the clamped linear value, in a [`PngEncoding`] (sRGB by default).
    Png,
    /// 32-bit float RGB, linear and unclamped.
    Exr,
}

/// How a PNG's 8 bits encode the clamped linear value (`[render] png`, `--linear`): the sRGB
/// transfer curve, as viewers and other renderers expect (the default), or the value itself
/// (`round(clamp(v, 0, 1) * 255)`, the encoding of earlier versions). EXR is always linear.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum PngEncoding {
    /// The sRGB transfer curve of IEC 61966-2-1 ([`srgb`]).
    #[default]
    Srgb,
    /// The clamped linear value, no curve.
    Linear,
}

impl PngEncoding {
    /// The scene file's names, in order.
    pub const NAMES: [&'static str; 2] = ["srgb", "linear"];

    /// The encoding a name means.
    pub fn from_name(name: &str) -> Option<PngEncoding> {
        match name {
            "srgb" => Some(PngEncoding::Srgb),
            "linear" => Some(PngEncoding::Linear),
            _ => None,
        }
    }

    /// Its name, as the scene file and the messages spell it.
    pub fn name(self) -> &'static str {
        match self {
            PngEncoding::Srgb => "srgb",
            PngEncoding::Linear => "linear",
        }
    }

    /// The linear value an 8-bit code stands for.
    pub fn decode(self, code: u8) -> f32 {
        let v = code as f32 / 255.0;
        match self {
            PngEncoding::Linear => v,
            PngEncoding::Srgb => srgb_to_linear(v),
        }
    }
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

    /// The 8-bit encoding of a PNG with the sRGB transfer curve (IEC 61966-2-1) of
    /// `clamp(v, 0, 1)`, rounded: 12.92 v below 0.0031308, else 1.055 v^(1/2.4) - 0.055
    /// (NaN becomes 0).
    pub fn to_srgb8(&self) -> Vec<u8> {
        self.pixels
            .iter()
            .flat_map(|p| p.map(|v| (srgb(v) * 255.0).round() as u8))
            .collect()
    }

    /// The 8 bits a PNG of this image gets in `encoding`.
    pub fn to_png8(&self, encoding: PngEncoding) -> Vec<u8> {
        match encoding {
            PngEncoding::Srgb => self.to_srgb8(),
            PngEncoding::Linear => self.to_rgb8(),
        }
    }

    /// Writes the image as PNG (sRGB-encoded) or EXR, chosen by the extension. The file
    /// appears whole or not at all: the bytes go to a temporary file in the same folder, which
    /// is then renamed.
    ///
    /// ```
    /// let img = whitted::Image::new(4, 2);
    /// let path = std::env::temp_dir().join("whitted-doc-save.png");
    /// img.save(&path).unwrap();
    /// assert!(path.exists());
    /// # std::fs::remove_file(&path).unwrap();
    /// ```
    pub fn save(&self, path: impl AsRef<Path>) -> Result<()> {
        self.save_with(path, Save::default())
    }

    /// Like [`Image::save`], with the choices of [`Save`]: the PNG encoding, and for an EXR
    /// the region of a larger image it is.
    ///
    /// ```
    /// use whitted::image::{PngEncoding, Save};
    /// let img = whitted::Image::new(4, 2);
    /// let path = std::env::temp_dir().join("whitted-doc-save-linear.png");
    /// let linear = Save { png: PngEncoding::Linear, ..Save::default() };
    /// img.save_with(&path, linear).unwrap();
    /// # std::fs::remove_file(&path).unwrap();
    /// ```
    pub fn save_with(&self, path: impl AsRef<Path>, how: Save) -> Result<()> {
        let path = path.as_ref();
        Format::from_path(path)?;
        self.save_pending(crate::fsio::PendingFile::create(path)?, how)
    }

    /// Like [`Image::save`], into an output prepared before the work began.
    pub fn save_to(&self, out: crate::fsio::PendingFile) -> Result<()> {
        self.save_pending(out, Save::default())
    }

    /// Like [`Image::save_with`], into an output prepared before the work began (the
    /// command line creates its outputs before it renders, so that a bad path fails first).
    pub fn save_pending(&self, out: crate::fsio::PendingFile, how: Save) -> Result<()> {
        let path = out.path();
        let format = Format::from_path(path)?;
        let bytes = match (format, &how) {
            (Format::Png, Save { png, .. }) => {
                encode_png_as(self, self.to_png8(*png), *png, &how.provenance)
            }
            (
                Format::Exr,
                Save {
                    region: Some((at, w, h)),
                    render,
                    ..
                },
            ) => self.encode_exr_region(*at, Some((*w, *h)), *render, &how.provenance),
            (Format::Exr, _) if !how.provenance.is_empty() => {
                let all = crate::Region::full(self.width, self.height);
                self.encode_exr_region(all, None, None, &how.provenance)
            }
            _ => self.encode(format),
        }
        .map_err(|message| Error::Output {
            path: path.display().to_string(),
            message,
        })?;
        out.commit(&bytes)
    }

    /// The bytes of the image in `format`, a PNG with the values themselves as its codes
    /// (`round(clamp(v, 0, 1) * 255)`): for images whose values are display colours already,
    /// such as the bench's plot. [`Image::save`] encodes a render's PNG in sRGB.
    pub fn encode(&self, format: Format) -> Result<Vec<u8>, String> {
        let mut out = std::io::Cursor::new(Vec::new());
        match format {
            Format::Png => return encode_png(self, self.to_rgb8()),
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

    /// Reads a PNG (8-bit sRGB, the default encoding) or EXR (linear f32) back into linear
    /// floats.
    pub fn open(path: impl AsRef<Path>) -> Result<Image> {
        Image::open_with(path, PngEncoding::Srgb)
    }

    /// Like [`Image::open`], with a PNG read in `png`'s encoding.
    pub fn open_with(path: impl AsRef<Path>, png: PngEncoding) -> Result<Image> {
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
                .map(|p| p.0.map(|c| png.decode(c)))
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

/// How [`Image::save_with`] writes an image besides its format.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Save {
    /// PNG only: how the 8 bits encode the value (sRGB by default).
    pub png: PngEncoding,
    /// EXR only: the image is this region of a full image of the given width and height,
    /// recorded in the file ([`Tile`]) so that `whitted stitch` can put it back in place.
    pub region: Option<(crate::Region, u32, u32)>,
    /// EXR regions only: what identifies the render ([`crate::render_id`]), recorded in the file
    /// ([`RENDER_ATTRIBUTE`]) so that `whitted stitch` refuses tiles of different renders.
    pub render: Option<u64>,
    /// Where the image came from, recorded in the file as text, key and value in order: the
    /// program and its version, the backend, the adapter and driver, the scene, its hash and
    /// the settings ([`PROVENANCE_KEYS`]). A PNG holds them as tEXt chunks (a character
    /// outside Latin-1 written as `?`), an EXR as text attributes of its header.
    pub provenance: Vec<(String, String)>,
}

/// The keys of [`Save::provenance`] that `whitted render` writes (`Software` as PNG's own
/// keyword), and `whitted stitch` carries from the first tile to the stitched image.
pub const PROVENANCE_KEYS: [&str; 6] = [
    "Software",
    "whittedBackend",
    "whittedAdapter",
    "whittedScene",
    "whittedSceneHash",
    "whittedSettings",
];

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
