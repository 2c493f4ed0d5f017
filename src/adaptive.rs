//! Adaptive supersampling (`[render] adaptive = T`, `adaptive_depth = D`), Whitted's own
//! antialiasing: each pixel takes the samples at its corners, and a square whose corners
//! differ by more than T is split into four, down to D levels. Both backends run this same
//! code over their own samples (a batch of points traced at a time: [`Trace`]), so that their
//! decisions can differ only where their sample values do.
//!
//! The rule, as docs/scene-format.md ("Adaptive supersampling") states it:
//!
//! - Samples lie on the lattice of the finest squares, `S = 2^D` to a pixel's side: lattice
//!   point `(u, v)` is the image point `(u / S, v / S)` (pixel (i, j) covers
//!   `[i, i + 1] x [j, j + 1]`), traced as the camera rule traces `(i + sx, j + sy)`. Every
//!   lattice point is traced at most once and shared by every square and pixel it is a corner
//!   of, so a W x H image first costs (W + 1) x (H + 1) samples.
//! - A square's corners are compared by their 8-bit codes `round(255 clamp(c, 0, 1))` of each
//!   linear channel: it is split where, in some channel, (largest code - smallest) / 255 > T,
//!   and it is less than D levels below its pixel. Splitting traces its centre and the
//!   midpoints of its sides.
//! - A square that is not split is a leaf, with the mean of its four corners; the pixel is the
//!   sum of its leaves' means weighted by their areas (4^-level), in f64.

use crate::Result;

/// A pixel's split decisions: bit `offset(l) + b 2^l + a` set where the square at `(a, b)` of
/// level `l` (of `2^l x 2^l`) was split; offsets 0, 1, 5, 21 (85 bits at depth 4).
pub type Mask = u128;

/// The points one batch traces: the corner grid of a region (row-major, `w x h` points from
/// pixel corner `(x, y)`), or a sorted list of lattice points ([`key`]).
#[derive(Clone, Copy, Debug)]
pub enum Points<'a> {
    /// Pixel corners `(x + i, y + j)` for `i < w`, `j < h`, row by row.
    Grid {
        /// The first corner's column.
        x: u32,
        /// Its row.
        y: u32,
        /// Corners in a row.
        w: u32,
        /// Rows of corners.
        h: u32,
    },
    /// Lattice points by [`key`], ascending.
    List(&'a [u64]),
}

impl Points<'_> {
    /// How many points.
    pub fn len(&self) -> usize {
        match self {
            Points::Grid { w, h, .. } => *w as usize * *h as usize,
            Points::List(k) => k.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `i` as an image point in pixels, exact in f32 (lattice coordinates are below
    /// 2^24 and the side a power of two).
    pub fn at(&self, i: usize, side: u32) -> (f32, f32) {
        match self {
            Points::Grid { x, y, w, .. } => {
                let i = i as u32;
                ((x + i % w) as f32, (y + i / w) as f32)
            }
            Points::List(k) => {
                let (u, v) = unkey(k[i]);
                (u as f32 / side as f32, v as f32 / side as f32)
            }
        }
    }
}

/// The key of lattice point `(u, v)`: row-major order.
pub fn key(u: u32, v: u32) -> u64 {
    (v as u64) << 32 | u as u64
}

/// The lattice point of a key.
pub fn unkey(k: u64) -> (u32, u32) {
    (k as u32, (k >> 32) as u32)
}

/// One traced sample: its colour (linear, rounded to f32 as either backend's image) and the
/// rays it took.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// The colour.
    pub color: [f32; 3],
    /// Rays traced for it: camera, secondary and shadow.
    pub rays: u64,
}

/// A backend's tracer of batches: the samples of `points` (lattice side `side`), in order.
pub type Trace<'a> = dyn FnMut(Points, u32) -> Result<Vec<Sample>> + 'a;

/// The rule's settings: the threshold and depth of `[render]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rule {
    /// T: corners whose codes differ by more than this (over 255) split.
    pub threshold: f64,
    /// D: the most levels of splitting, 1..=4.
    pub depth: u32,
}

/// A channel's 8-bit code: `round(255 clamp(c, 0, 1))` (NaN, which no render gives, 0).
pub fn code(c: f32) -> u8 {
    // An f32 in [0, 1] times 255 is exact in f64 (24 + 8 bits), and so is the half added, so
    // the truncation is exactly `round` (half away from zero, on these values) without the
    // call to libm's round that x86-64's baseline makes of it (a third of a render's decisions).
    (c.clamp(0.0, 1.0) as f64 * 255.0 + 0.5) as u8
}

impl Rule {
    /// The rule of `settings`, where adaptive is on.
    pub fn of(settings: &crate::scene::RenderSettings) -> Option<Rule> {
        settings.is_adaptive().then_some(Rule {
            threshold: settings.adaptive,
            depth: settings.adaptive_depth,
        })
    }

    /// Lattice points along a pixel's side: 2^depth.
    pub fn side(&self) -> u32 {
        1 << self.depth
    }

    /// Whether a square with these corners is split (before the depth is considered).
    pub fn differ(&self, corners: &[[f32; 3]; 4]) -> bool {
        (0..3).any(|ch| {
            let codes = corners.map(|c| code(c[ch]));
            let (lo, hi) = (codes.iter().min(), codes.iter().max());
            let range = hi.zip(lo).map_or(0, |(h, l)| h - l);
            range as f64 / 255.0 > self.threshold
        })
    }
}

/// The bit of a pixel's [`Mask`] for its square `(a, b)` at `level`.
pub fn mask_bit(level: u32, a: u32, b: u32) -> Mask {
    let offset: u32 = (0..level).map(|l| 1u32 << (2 * l)).sum();
    1 << (offset + (b << level) + a)
}

/// What an adaptive render of a region decided beside its image: per pixel its decisions
/// and rays.
#[derive(Clone, Debug, PartialEq)]
pub struct Outcome {
    /// Each pixel's split decisions, row-major.
    pub masks: Vec<Mask>,
    /// The rays of the samples each pixel owns (the lattice points in `[i, i + 1) x
    /// [j, j + 1)` of its corner, the region's last column and row taking those on its
    /// right and bottom edges): they add up to all of the render's rays.
    pub pixel_rays: Vec<u64>,
    /// Camera samples traced (lattice points).
    pub samples: u64,
    /// All rays.
    pub rays: u64,
}

impl Outcome {
    /// The most rays any pixel owns.
    pub fn max_pixel_rays(&self) -> u64 {
        self.pixel_rays.iter().copied().max().unwrap_or(0)
    }

    /// Pixels whose decisions differ from `other`'s (of the same size).
    pub fn split_differently(&self, other: &Outcome) -> usize {
        self.masks
            .iter()
            .zip(&other.masks)
            .filter(|(a, b)| a != b)
            .count()
    }

    /// Pixels that were split at all.
    pub fn split_pixels(&self) -> usize {
        self.masks.iter().filter(|m| **m != 0).count()
    }
}

mod run;
pub use run::render;

#[cfg(test)]
mod tests;
