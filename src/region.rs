//! A rectangle of an image's pixels, what a region render, its EXR and `whitted stitch` share.

use crate::{Error, Result};

/// A rectangle of an image's pixels: columns `x .. x + width`, rows `y .. y + height` of the
/// full `scene.render.width` x `scene.render.height` image. A render of a region is that part
/// of the full render, bit for bit: every pixel keeps the sample positions of its place in
/// the full image (its sample positions are keyed by `y * full width + x`), so regions rendered
/// anywhere put together give the whole image.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// The left column.
    pub x: u32,
    /// The top row.
    pub y: u32,
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
}

impl Region {
    /// The whole of a `width` x `height` image.
    pub fn full(width: u32, height: u32) -> Region {
        Region {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// Whether this is the whole of a `width` x `height` image.
    pub fn is_full(&self, width: u32, height: u32) -> bool {
        *self == Region::full(width, height)
    }

    /// Refuses an empty region or one that reaches outside a `width` x `height` image,
    /// with the numbers ([`Region::problem`]).
    pub fn check(&self, width: u32, height: u32) -> Result<()> {
        match self.problem(width, height) {
            Some(p) => Err(Error::Invalid(format!("region {p}"))),
            None => Ok(()),
        }
    }

    /// What is wrong with this region of a `width` x `height` image, if anything, in words
    /// that begin with the region: `40,0,32,32 is outside the 64x64 image: ...`.
    pub fn problem(&self, width: u32, height: u32) -> Option<String> {
        let r = self;
        let at = format!("{},{},{},{}", r.x, r.y, r.width, r.height);
        if r.width == 0 || r.height == 0 {
            return Some(format!(
                "{at} is empty: its width and height must be at least 1"
            ));
        }
        let right = r.x as u64 + r.width as u64;
        let bottom = r.y as u64 + r.height as u64;
        if right > width as u64 || bottom > height as u64 {
            return Some(format!(
                "{at} is outside the {width}x{height} image: it reaches column {} and row {}, \
                 the image's last are {} and {}",
                right - 1,
                bottom - 1,
                width.saturating_sub(1),
                height.saturating_sub(1)
            ));
        }
        None
    }
}
