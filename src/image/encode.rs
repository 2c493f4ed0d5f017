//! The pixel encodings of a PNG: the sRGB transfer curve and its inverse, and the PNG files
//! written with or without the sRGB chunk.

use super::{Image, PngEncoding};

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
/// it as sRGB; a linear one carries none, its bytes as earlier versions wrote them. `text`
/// goes in tEXt chunks (the provenance: [`super::Save::provenance`]).
pub(super) fn encode_png_as(
    img: &Image,
    rgb8: Vec<u8>,
    encoding: PngEncoding,
    text: &[(String, String)],
) -> Result<Vec<u8>, String> {
    if encoding == PngEncoding::Linear && text.is_empty() {
        return encode_png(img, rgb8);
    }
    if rgb8.len() as u64 != 3 * img.width as u64 * img.height as u64 {
        return Err("image size does not match its pixel count".into());
    }
    let mut out = Vec::new();
    let mut e = png::Encoder::new(&mut out, img.width, img.height);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    if encoding == PngEncoding::Srgb {
        e.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
    }
    // tEXt holds Latin-1; a keyword is 1 to 79 of its printable characters.
    let latin1 = |s: &str, most: usize| -> String {
        s.chars()
            .map(|c| {
                if (' '..='~').contains(&c) || ('\u{a1}'..='\u{ff}').contains(&c) {
                    c
                } else {
                    '?'
                }
            })
            .take(most)
            .collect()
    };
    for (k, v) in text {
        e.add_text_chunk(latin1(k, 79), latin1(v, 65536))
            .map_err(|e| e.to_string())?;
    }
    let mut w = e.write_header().map_err(|e| e.to_string())?;
    w.write_image_data(&rgb8).map_err(|e| e.to_string())?;
    w.finish().map_err(|e| e.to_string())?;
    Ok(out)
}

/// A PNG of `rgb8` (`img`'s size) with no colour information.
pub(super) fn encode_png(img: &Image, rgb8: Vec<u8>) -> Result<Vec<u8>, String> {
    let mut out = std::io::Cursor::new(Vec::new());
    let png = image::RgbImage::from_raw(img.width, img.height, rgb8)
        .ok_or("image size does not match its pixel count")?;
    png.write_to(&mut out, image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(out.into_inner())
}
