//! A linear float RGB image, and writing it as PNG (8-bit, clamped; sRGB-encoded by default,
//! or the linear value itself: [`PngEncoding`]) or EXR (linear f32), atomically: to a
//! temporary file beside the target, then renamed over it. The measures of how two images
//! differ are in [`crate::metrics`].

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
        let bytes = match (format, how) {
            (Format::Png, Save { png, .. }) => encode_png_as(self, self.to_png8(png), png),
            (
                Format::Exr,
                Save {
                    region: Some((at, w, h)),
                    render,
                    ..
                },
            ) => self.encode_exr_region(at, w, h, render),
            _ => self.encode(format),
        }
        .map_err(|message| Error::Output {
            path: path.display().to_string(),
            message,
        })?;
        out.commit(&bytes)
    }

    /// An EXR of this image as `at` of a `full_w` x `full_h` image: its data and display
    /// windows both at (at.x, at.y), so that every reader sees this image's own size, and the
    /// full image's window in the attribute [`FULL_IMAGE_ATTRIBUTE`].
    fn encode_exr_region(
        &self,
        at: crate::Region,
        full_w: u32,
        full_h: u32,
        render: Option<u64>,
    ) -> Result<Vec<u8>, String> {
        use exr::prelude::{
            AttributeValue, Encoding, IntegerBounds, Layer, LayerAttributes, SpecificChannels,
            Text, Vec2,
        };
        let (w, h) = (self.width as usize, self.height as usize);
        if self.pixels.len() != w * h || (at.width, at.height) != (self.width, self.height) {
            return Err("image size does not match its region".into());
        }
        let position = |v: u32| i32::try_from(v).map_err(|_| "region offset too large");
        let attributes = LayerAttributes {
            layer_position: Vec2(position(at.x)?, position(at.y)?),
            ..LayerAttributes::default()
        };
        let channels = SpecificChannels::rgb(|Vec2(x, y): Vec2<usize>| {
            let [r, g, b] = self.pixels[y * w + x];
            (r, g, b)
        });
        let layer = Layer::new((w, h), attributes, Encoding::FAST_LOSSLESS, channels);
        let mut img = exr::image::Image::from_layer(layer);
        img.attributes.other.insert(
            Text::from(FULL_IMAGE_ATTRIBUTE),
            AttributeValue::IntegerBounds(IntegerBounds::new(
                (0, 0),
                (full_w as usize, full_h as usize),
            )),
        );
        if let Some(id) = render {
            img.attributes.other.insert(
                Text::from(RENDER_ATTRIBUTE),
                AttributeValue::Text(Text::from(format!("{id:016x}").as_str())),
            );
        }
        let mut out = std::io::Cursor::new(Vec::new());
        exr::prelude::WritableImage::write(&img)
            .to_buffered(&mut out)
            .map_err(|e| e.to_string())?;
        Ok(out.into_inner())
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

/// The inverse of [`srgb`]: the linear value of an sRGB-encoded `v` in [0, 1].
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// The sRGB transfer curve (IEC 61966-2-1) of `clamp(v, 0, 1)`; NaN gives 0.
pub fn srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v < 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// A PNG of `rgb8` (`img`'s size) that says its encoding: an sRGB one carries the sRGB chunk
/// (with its gAMA and cHRM fallbacks), so that a viewer that reads colour information shows
/// it as sRGB; a linear one carries none, its bytes as earlier versions wrote them.
fn encode_png_as(img: &Image, rgb8: Vec<u8>, encoding: PngEncoding) -> Result<Vec<u8>, String> {
    if encoding == PngEncoding::Linear {
        return encode_png(img, rgb8);
    }
    if rgb8.len() as u64 != 3 * img.width as u64 * img.height as u64 {
        return Err("image size does not match its pixel count".into());
    }
    let mut out = Vec::new();
    let mut e = png::Encoder::new(&mut out, img.width, img.height);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    e.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    let mut w = e.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&rgb8).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

fn encode_png(img: &Image, rgb8: Vec<u8>) -> Result<Vec<u8>, String> {
    let mut out = std::io::Cursor::new(Vec::new());
    let png = image::RgbImage::from_raw(img.width, img.height, rgb8)
        .ok_or("image size does not match its pixel count")?;
    png.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}

/// How [`Image::save_with`] writes an image besides its format.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Save {
    /// PNG only: how the 8 bits encode the value (sRGB by default).
    pub png: PngEncoding,
    /// EXR only: the image is this region of a full image of the given width and height,
    /// recorded in the file ([`Tile`]) so that `whitted stitch` can put it back in place.
    pub region: Option<(crate::Region, u32, u32)>,
    /// EXR regions only: what identifies the render ([`render_id`]), recorded in the file
    /// ([`RENDER_ATTRIBUTE`]) so that `whitted stitch` refuses tiles of different renders.
    pub render: Option<u64>,
}

/// The EXR header attribute (a box2i) of a region's file that holds the full image's window.
pub const FULL_IMAGE_ATTRIBUTE: &str = "whittedFullImage";

/// The EXR header attribute (text, 16 hexadecimal digits) of a region's file that identifies
/// its render ([`render_id`]).
pub const RENDER_ATTRIBUTE: &str = "whittedRender";

/// What identifies a render, as `whitted stitch` compares tiles: a 64-bit FNV-1a hash of the
/// scene as loaded (every object, material, light and setting that changes pixels, the image's
/// full size among them; not the region) and of `backend`, the renderer's own words (for the
/// GPU its adapter, driver, shader choice and traversal: tiles of two drivers differ in
/// their last bits).
pub fn render_id(scene: &crate::Scene, backend: &str) -> u64 {
    /// FNV-1a fed with text as it is formatted (a mesh's scene is never held as text).
    struct Fnv(u64);
    impl std::fmt::Write for Fnv {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for b in s.bytes() {
                self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
            Ok(())
        }
    }
    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    // Writing into the hash cannot fail.
    let _ = std::fmt::Write::write_fmt(&mut h, format_args!("{scene:?}\n{backend}"));
    h.0
}

/// A region's EXR as read back: its pixels, where they go and the full image's size.
#[derive(Clone, Debug, PartialEq)]
pub struct Tile {
    /// The pixels (the region's size).
    pub image: Image,
    /// The region's top-left pixel in the full image.
    pub x: u32,
    /// See `x`.
    pub y: u32,
    /// The full image's width and height.
    pub full: (u32, u32),
    /// The render it is of ([`render_id`]), where the file records one.
    pub render: Option<u64>,
}

impl Tile {
    /// Reads an EXR written for a region (`whitted render --region ... -o TILE.exr`); one
    /// without the full image's size (not a region's file) is refused, saying so.
    pub fn open(path: impl AsRef<Path>) -> Result<Tile> {
        use exr::prelude::{AttributeValue, ReadChannels, ReadLayers, RgbChannels, Vec2, read};
        let path = path.as_ref();
        let err = |message: String| Error::Output {
            path: path.display().to_string(),
            message,
        };
        let bytes = crate::fsio::read_regular(path, crate::fsio::MAX_IMAGE_BYTES, "image")?;
        // EXR's magic number: a PNG (or anything else) is named as such, not as a broken EXR.
        if !bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
            let looks = if bytes.starts_with(b"\x89PNG") {
                "it is a PNG"
            } else {
                "it is not an EXR file"
            };
            return Err(err(format!(
                "{looks}: tiles are the EXR files of `whitted render --region X,Y,W,H -o \
                 TILE.exr` (EXR keeps each tile's place and its linear values exactly)"
            )));
        }
        // The header first: a compressed file of a few MB may decode to gigabytes, so the
        // layers' sizes are checked against the format's largest image and the memory there
        // is before anything is decoded (12 bytes a pixel decoded, as much again while exr
        // decompresses, measured 2.65 GB for 8192x8192 before: so 32 a pixel).
        let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(&bytes), false)
            .map_err(|e| err(format!("not a readable EXR file: {e}")))?;
        let most = crate::scene::limits::MAX_DIMENSION as usize;
        let mut pixels = 0u64;
        for h in &meta.headers {
            let (w, hh) = (h.layer_size.0, h.layer_size.1);
            if w > most || hh > most {
                return Err(err(format!(
                    "a {w}x{hh} layer, larger than the {most}x{most} images whitted renders"
                )));
            }
            pixels = pixels.saturating_add(w as u64 * hh as u64);
        }
        crate::memory::check(
            &format!("decoding {} ({pixels} pixels)", path.display()),
            pixels.saturating_mul(32),
        )?;
        let mut img = read()
            .no_deep_data()
            .largest_resolution_level()
            .rgb_channels(
                |size: Vec2<usize>, _: &RgbChannels| (size.0, vec![[0f32; 3]; size.area()]),
                |(w, px): &mut (usize, Vec<[f32; 3]>), Vec2(x, y), (r, g, b): (f32, f32, f32)| {
                    px[y * *w + x] = [r, g, b];
                },
            )
            .first_valid_layer()
            .all_attributes()
            .from_buffered(std::io::Cursor::new(bytes))
            .map_err(|e| err(format!("not a readable EXR file: {e}")))?;
        // exr reads an attribute it does not know into the layer's attributes, though it
        // was written among the image's.
        let key = FULL_IMAGE_ATTRIBUTE.as_bytes();
        let found =
            (img.attributes.other.get(key)).or_else(|| img.layer_data.attributes.other.get(key));
        let Some(AttributeValue::IntegerBounds(full)) = found else {
            return Err(err(format!(
                "not a region's file: it has no {FULL_IMAGE_ATTRIBUTE} attribute (write tiles \
                 with `whitted render --region X,Y,W,H -o TILE.exr`)"
            )));
        };
        let layer = &img.layer_data;
        let pos = layer.attributes.layer_position;
        let (w, h) = (layer.size.0, layer.size.1);
        let fits = |p: i32, n: usize| u32::try_from(p).ok().zip(u32::try_from(n).ok());
        let (Some((x, fw)), Some((y, fh)), Ok(w32), Ok(h32)) = (
            fits(pos.0, full.size.0),
            fits(pos.1, full.size.1),
            u32::try_from(w),
            u32::try_from(h),
        ) else {
            return Err(err("its windows are out of range".into()));
        };
        if full.position != Vec2(0, 0)
            || x as u64 + w as u64 > fw as u64
            || y as u64 + h as u64 > fh as u64
        {
            return Err(err(format!(
                "its region {x},{y},{w},{h} is not inside the full image {fw}x{fh}"
            )));
        }
        let rkey = RENDER_ATTRIBUTE.as_bytes();
        let render = match (img.attributes.other.get(rkey))
            .or_else(|| img.layer_data.attributes.other.get(rkey))
        {
            None => None,
            Some(AttributeValue::Text(t)) => {
                Some(u64::from_str_radix(&t.to_string(), 16).map_err(|_| {
                    err(format!(
                        "its {RENDER_ATTRIBUTE} attribute is not a render's"
                    ))
                })?)
            }
            Some(_) => return Err(err(format!("its {RENDER_ATTRIBUTE} attribute is not text"))),
        };
        Ok(Tile {
            render,
            image: Image {
                width: w32,
                height: h32,
                pixels: std::mem::take(&mut img.layer_data.channel_data.pixels.1),
            },
            x,
            y,
            full: (fw, fh),
        })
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
