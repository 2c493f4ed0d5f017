//! The level-by-level driver of the rule ([`super`]): the corner grid, then for each level the
//! sorted list of the new points of every square being split, traced as one batch.

use super::{Mask, Outcome, Points, Rule, Sample, Trace, key, mask_bit};
use rayon::prelude::*;

use crate::{Error, Image, Region, Result};

/// A square being split: its top-left lattice point, at `level` (side `S / 2^level`).
#[derive(Clone, Copy)]
struct Square {
    u: u32,
    v: u32,
}

/// The samples traced so far: the corner grid, and each level's sorted list.
struct Known {
    region: Region,
    side: u32,
    grid: Vec<Sample>,
    levels: Vec<(Vec<u64>, Vec<Sample>)>,
}

impl Known {
    /// The sample at lattice point `(u, v)`, traced before.
    fn at(&self, u: u32, v: u32) -> Result<&Sample> {
        // S is a power of two: shifts and masks, not divisions (a third of the decisions'
        // time when they were divisions).
        let depth = self.side.trailing_zeros();
        if (u | v) & (self.side - 1) == 0 {
            let (i, j) = ((u >> depth) - self.region.x, (v >> depth) - self.region.y);
            let index = j as usize * (self.region.width as usize + 1) + i as usize;
            return self.grid.get(index).ok_or_else(|| missing(u, v));
        }
        // A point first traced at level l has coordinates that are multiples of S / 2^l, not
        // both of S / 2^(l - 1): its level is D less the trailing zeros of u | v.
        let level = depth.saturating_sub((u | v).trailing_zeros()) as usize;
        let k = key(u, v);
        level
            .checked_sub(1)
            .and_then(|l| self.levels.get(l))
            .and_then(|(keys, samples)| keys.binary_search(&k).ok().and_then(|i| samples.get(i)))
            .ok_or_else(|| missing(u, v))
    }

    /// The four corners of the square at `(u, v)` of side `size`: top-left, top-right,
    /// bottom-left, bottom-right.
    fn corners(&self, u: u32, v: u32, size: u32) -> Result<[[f32; 3]; 4]> {
        Ok([
            self.at(u, v)?.color,
            self.at(u + size, v)?.color,
            self.at(u, v + size)?.color,
            self.at(u + size, v + size)?.color,
        ])
    }
}

fn missing(u: u32, v: u32) -> Error {
    Error::Invalid(format!(
        "adaptive sampling: lattice point ({u}, {v}) was not traced (a bug)"
    ))
}

/// The per-pixel results being gathered.
struct Pixels {
    region: Region,
    side: u32,
    sums: Vec<[f64; 3]>,
    masks: Vec<Mask>,
    rays: Vec<u64>,
}

impl Pixels {
    /// The region's index of the pixel that owns lattice point `(u, v)`.
    fn owner(&self, u: u32, v: u32) -> usize {
        let r = self.region;
        let depth = self.side.trailing_zeros();
        let i = (u >> depth).min(r.x + r.width - 1) - r.x;
        let j = (v >> depth).min(r.y + r.height - 1) - r.y;
        j as usize * r.width as usize + i as usize
    }

    fn own(&mut self, u: u32, v: u32, rays: u64) {
        let o = self.owner(u, v);
        if let Some(r) = self.rays.get_mut(o) {
            *r += rays;
        }
    }
}

/// Renders `region` of a `width` x `height` image by `rule`, tracing with `trace`;
/// `progress(done, total)` after each batch, in samples (the total grows as squares split).
/// The region's image and what was decided.
pub fn render(
    rule: Rule,
    region: Region,
    trace: &mut Trace,
    progress: &dyn Fn(u64, u64),
) -> Result<(Image, Outcome)> {
    let side = rule.side();
    let (w, h) = (region.width, region.height);
    let pixels = w as usize * h as usize;
    let mut px = Pixels {
        region,
        side,
        sums: vec![[0.0; 3]; pixels],
        masks: vec![0; pixels],
        rays: vec![0; pixels],
    };
    let grid = Points::Grid {
        x: region.x,
        y: region.y,
        w: w + 1,
        h: h + 1,
    };
    let mut done = grid.len() as u64;
    progress(0, done);
    let corners = trace(grid, side)?;
    if corners.len() != grid.len() {
        return Err(short(corners.len(), grid.len()));
    }
    for (i, s) in corners.iter().enumerate() {
        let (x, y) = (i as u32 % (w + 1), i as u32 / (w + 1));
        px.own((region.x + x) * side, (region.y + y) * side, s.rays);
    }
    let mut known = Known {
        region,
        side,
        grid: corners,
        levels: Vec::new(),
    };
    // Level 0: every pixel's own square.
    let squares = (0..pixels).into_par_iter().map(|p| Square {
        u: (region.x + p as u32 % w) * side,
        v: (region.y + p as u32 / w) * side,
    });
    let mut open = judge_all(&rule, &known, &mut px, squares, 0)?;
    for level in 1..=rule.depth {
        if open.is_empty() {
            break;
        }
        progress(done, done + 5 * open.len() as u64);
        let keys = new_points(&open, side >> (level - 1));
        let samples = trace(Points::List(&keys), side)?;
        if samples.len() != keys.len() {
            return Err(short(samples.len(), keys.len()));
        }
        for (k, s) in keys.iter().zip(&samples) {
            let (u, v) = super::unkey(*k);
            px.own(u, v, s.rays);
        }
        done += keys.len() as u64;
        known.levels.push((keys, samples));
        let size = side >> level;
        let children = open.par_iter().flat_map_iter(|sq| {
            [(0, 0), (size, 0), (0, size), (size, size)].map(|(du, dv)| Square {
                u: sq.u + du,
                v: sq.v + dv,
            })
        });
        open = judge_all(&rule, &known, &mut px, children, level)?;
    }
    progress(done, done);
    Ok(px.finish(done))
}

impl Pixels {
    /// The image and the rest of what the pixels gathered, `samples` traced in all.
    fn finish(self, samples: u64) -> (Image, Outcome) {
        let image = Image {
            width: self.region.width,
            height: self.region.height,
            pixels: self.sums.iter().map(|s| s.map(|v| v as f32)).collect(),
        };
        let rays = self.rays.iter().sum();
        let outcome = Outcome {
            masks: self.masks,
            pixel_rays: self.rays,
            samples,
            rays,
        };
        (image, outcome)
    }
}

/// What the rule decides of a square: a leaf (its pixel and its mean times its area), or a
/// split (its pixel and the bit of its mask).
enum Verdict {
    Leaf(usize, [f64; 3]),
    Split(usize, Mask, Square),
}

/// Decides `squares` (at `level`, in their order) on all cores, then applies the verdicts in
/// that order, so that each pixel's leaves are added up in the same order however the work
/// is shared: the leaves' means go to their pixels' sums, the splits to their masks and to
/// the squares returned, those of the next level.
fn judge_all(
    rule: &Rule,
    known: &Known,
    px: &mut Pixels,
    squares: impl ParallelIterator<Item = Square>,
    level: u32,
) -> Result<Vec<Square>> {
    let judged: &Pixels = px;
    let verdicts: Vec<Verdict> = squares
        .map(|sq| judge(rule, known, judged, sq, level))
        .collect::<Result<_>>()?;
    let mut open = Vec::new();
    for v in verdicts {
        match v {
            Verdict::Leaf(pixel, mean) => {
                if let Some(s) = px.sums.get_mut(pixel) {
                    for (acc, m) in s.iter_mut().zip(mean) {
                        *acc += m;
                    }
                }
            }
            Verdict::Split(pixel, bit, sq) => {
                if let Some(m) = px.masks.get_mut(pixel) {
                    *m |= bit;
                }
                open.push(sq);
            }
        }
    }
    Ok(open)
}

/// The square `sq` at `level`: split where its corners differ and it may still be, else a
/// leaf.
fn judge(rule: &Rule, known: &Known, px: &Pixels, sq: Square, level: u32) -> Result<Verdict> {
    let size = rule.side() >> level;
    let c = known.corners(sq.u, sq.v, size)?;
    // The pixel whose square this is (its top-left corner lies inside it).
    let pixel = px.owner(sq.u, sq.v);
    if level < rule.depth && rule.differ(&c) {
        let (a, b) = ((sq.u % rule.side()) / size, (sq.v % rule.side()) / size);
        return Ok(Verdict::Split(pixel, mask_bit(level, a, b), sq));
    }
    let weight = 0.25 / (1u64 << (2 * level)) as f64;
    let mean = [0, 1, 2]
        .map(|ch| (c[0][ch] as f64 + c[1][ch] as f64 + c[2][ch] as f64 + c[3][ch] as f64) * weight);
    Ok(Verdict::Leaf(pixel, mean))
}

/// The new points of splitting every square of `open` (side `size`): centres and the
/// midpoints of the sides, each once, sorted.
fn new_points(open: &[Square], size: u32) -> Vec<u64> {
    let h = size / 2;
    let mut keys = Vec::with_capacity(open.len() * 5);
    for sq in open {
        let (u, v) = (sq.u, sq.v);
        keys.extend([
            key(u + h, v),
            key(u, v + h),
            key(u + h, v + h),
            key(u + size, v + h),
            key(u + h, v + size),
        ]);
    }
    keys.sort_unstable();
    keys.dedup();
    keys
}

fn short(got: usize, asked: usize) -> Error {
    Error::Gpu(format!(
        "adaptive sampling: a batch of {asked} points came back with {got} samples"
    ))
}
