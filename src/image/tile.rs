//! Regions of a larger image as EXR files (`whitted render --region`, `whitted stitch`):
//! where a tile goes and which render it is of, written into its header and read back.

use std::path::Path;

use super::Image;
use crate::{Error, Result};

/// The EXR header attribute (a box2i) of a region's file that holds the full image's window.
pub const FULL_IMAGE_ATTRIBUTE: &str = "whittedFullImage";

/// The EXR header attribute (text, 16 hexadecimal digits) of a region's file that identifies
/// its render ([`crate::render_id`]).
pub const RENDER_ATTRIBUTE: &str = "whittedRender";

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
    /// The render it is of ([`crate::render_id`]), where the file records one.
    pub render: Option<u64>,
    /// Its provenance ([`super::PROVENANCE_KEYS`] the file holds as text), which `whitted
    /// stitch` carries into the stitched image.
    pub provenance: Vec<(String, String)>,
}

impl Tile {
    /// Reads an EXR written for a region (`whitted render --region ... -o TILE.exr`); one
    /// without the full image's size (not a region's file) is refused, saying so.
    pub fn open(path: impl AsRef<Path>) -> Result<Tile> {
        let path = path.as_ref();
        let bytes = read_exr(path)?;
        check_layer_sizes(&bytes, path)?;
        let decoded = decode(bytes, path)?;
        let Placement {
            x,
            y,
            width,
            height,
            full,
        } = placement(&decoded, path)?;
        let render = render_of(&decoded, path)?;
        let provenance = super::PROVENANCE_KEYS
            .iter()
            .filter_map(|k| match decoded.attribute(k) {
                Some(exr::prelude::AttributeValue::Text(t)) => Some((k.to_string(), t.to_string())),
                _ => None,
            })
            .collect();
        Ok(Tile {
            render,
            provenance,
            image: Image {
                width,
                height,
                pixels: decoded.pixels,
            },
            x,
            y,
            full,
        })
    }
}

/// An [`Error::Output`] about the tile file at `path`.
fn fault(path: &Path, message: String) -> Error {
    Error::Output {
        path: path.display().to_string(),
        message,
    }
}

/// The bytes of the file at `path`, refused unless they begin as an EXR does: a PNG (or
/// anything else) is named as such, not as a broken EXR.
fn read_exr(path: &Path) -> Result<Vec<u8>> {
    let bytes = crate::fsio::read_regular(path, crate::fsio::MAX_IMAGE_BYTES, "image")?;
    // EXR's magic number.
    if !bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        let looks = if bytes.starts_with(b"\x89PNG") {
            "it is a PNG"
        } else {
            "it is not an EXR file"
        };
        return Err(fault(
            path,
            format!(
                "{looks}: tiles are the EXR files of `whitted render --region X,Y,W,H -o \
                 TILE.exr` (EXR keeps each tile's place and its linear values exactly)"
            ),
        ));
    }
    Ok(bytes)
}

/// Refuses an EXR whose layers would not fit, from its header alone: a compressed file of a
/// few MB may decode to gigabytes, so the layers' sizes are checked against the format's
/// largest image and the memory there is before anything is decoded (12 bytes a pixel
/// decoded, as much again while exr decompresses, measured 2.65 GB for 8192x8192 before: so
/// 32 a pixel).
fn check_layer_sizes(bytes: &[u8], path: &Path) -> Result<()> {
    let meta = exr::meta::MetaData::read_from_buffered(std::io::Cursor::new(bytes), false)
        .map_err(|e| fault(path, format!("not a readable EXR file: {e}")))?;
    let most = super::MAX_DIMENSION as usize;
    let mut pixels = 0u64;
    for h in &meta.headers {
        let (w, hh) = (h.layer_size.0, h.layer_size.1);
        if w > most || hh > most {
            return Err(fault(
                path,
                format!("a {w}x{hh} layer, larger than the {most}x{most} images whitted renders"),
            ));
        }
        pixels = pixels.saturating_add(w as u64 * hh as u64);
    }
    crate::memory::check(
        &format!("decoding {} ({pixels} pixels)", path.display()),
        pixels.saturating_mul(32),
    )
}

/// What a tile's EXR holds once decoded: the first valid layer's RGB and the attributes.
struct Decoded {
    /// The image's own attributes.
    image: exr::prelude::ImageAttributes,
    /// The layer's attributes (its position among them).
    layer: exr::prelude::LayerAttributes,
    /// The layer's width and height.
    size: (usize, usize),
    /// The layer's pixels, row by row.
    pixels: Vec<[f32; 3]>,
}

impl Decoded {
    /// The attribute named `key`: exr reads an attribute it does not know into the layer's
    /// attributes, though it was written among the image's.
    fn attribute(&self, key: &str) -> Option<&exr::prelude::AttributeValue> {
        let key = key.as_bytes();
        (self.image.other.get(key)).or_else(|| self.layer.other.get(key))
    }
}

/// The RGB of the EXR's first valid layer, with its attributes.
fn decode(bytes: Vec<u8>, path: &Path) -> Result<Decoded> {
    use exr::prelude::{ReadChannels, ReadLayers, RgbChannels, Vec2, read};
    let img = read()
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
        .map_err(|e| fault(path, format!("not a readable EXR file: {e}")))?;
    let layer = img.layer_data;
    Ok(Decoded {
        image: img.attributes,
        layer: layer.attributes,
        size: (layer.size.0, layer.size.1),
        pixels: layer.channel_data.pixels.1,
    })
}

/// Where a tile goes: its top-left pixel, its size and the full image's.
struct Placement {
    x: u32,
    y: u32,
    width: u32,
    height: u32,
    full: (u32, u32),
}

/// Where the decoded tile goes in the full image its [`FULL_IMAGE_ATTRIBUTE`] names,
/// refused when it has none or lies outside it.
fn placement(tile: &Decoded, path: &Path) -> Result<Placement> {
    use exr::prelude::{AttributeValue, Vec2};
    let Some(AttributeValue::IntegerBounds(full)) = tile.attribute(FULL_IMAGE_ATTRIBUTE) else {
        return Err(fault(
            path,
            format!(
                "not a region's file: it has no {FULL_IMAGE_ATTRIBUTE} attribute (write tiles \
                 with `whitted render --region X,Y,W,H -o TILE.exr`)"
            ),
        ));
    };
    let pos = tile.layer.layer_position;
    let (w, h) = tile.size;
    let fits = |p: i32, n: usize| u32::try_from(p).ok().zip(u32::try_from(n).ok());
    let (Some((x, fw)), Some((y, fh)), Ok(width), Ok(height)) = (
        fits(pos.0, full.size.0),
        fits(pos.1, full.size.1),
        u32::try_from(w),
        u32::try_from(h),
    ) else {
        return Err(fault(path, "its windows are out of range".into()));
    };
    if full.position != Vec2(0, 0)
        || x as u64 + w as u64 > fw as u64
        || y as u64 + h as u64 > fh as u64
    {
        return Err(fault(
            path,
            format!("its region {x},{y},{w},{h} is not inside the full image {fw}x{fh}"),
        ));
    }
    Ok(Placement {
        x,
        y,
        width,
        height,
        full: (fw, fh),
    })
}

/// The render the tile records ([`RENDER_ATTRIBUTE`]), if it records one.
fn render_of(tile: &Decoded, path: &Path) -> Result<Option<u64>> {
    use exr::prelude::AttributeValue;
    match tile.attribute(RENDER_ATTRIBUTE) {
        None => Ok(None),
        Some(AttributeValue::Text(t)) => Ok(Some(
            u64::from_str_radix(&t.to_string(), 16).map_err(|_| {
                fault(
                    path,
                    format!("its {RENDER_ATTRIBUTE} attribute is not a render's"),
                )
            })?,
        )),
        Some(_) => Err(fault(
            path,
            format!("its {RENDER_ATTRIBUTE} attribute is not text"),
        )),
    }
}

impl Image {
    /// An EXR of this image as `at` of a `full_w` x `full_h` image: its data and display
    /// windows both at (at.x, at.y), so that every reader sees this image's own size, and the
    /// full image's window in the attribute [`FULL_IMAGE_ATTRIBUTE`].
    /// With `full` None the file is a whole image of its own (no region attributes), written
    /// this way for its `text` attributes (the provenance: [`super::Save::provenance`]).
    pub(super) fn encode_exr_region(
        &self,
        at: crate::Region,
        full: Option<(u32, u32)>,
        render: Option<u64>,
        text: &[(String, String)],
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
        if let Some((full_w, full_h)) = full {
            img.attributes.other.insert(
                Text::from(FULL_IMAGE_ATTRIBUTE),
                AttributeValue::IntegerBounds(IntegerBounds::new(
                    (0, 0),
                    (full_w as usize, full_h as usize),
                )),
            );
        }
        for (k, v) in text {
            let bytes = |s: &str| -> String {
                s.chars()
                    .map(|c| if (c as u32) < 256 { c } else { '?' })
                    .collect()
            };
            let (Some(key), Some(value)) =
                (Text::new_or_none(bytes(k)), Text::new_or_none(bytes(v)))
            else {
                continue;
            };
            img.attributes
                .other
                .insert(key, AttributeValue::Text(value));
        }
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
}
