//! The accumulation of a render's dispatches: each finished pixel's sum of samples, the work
//! counters, and the checks that no ray was lost and that every sample was traced. Pure: unit
//! tests feed it outputs by hand.

use super::layout::PixelOut;
use super::layout::Resume;
use super::plan::Work;
use crate::{Error, Image, Result};

/// The work counters of a render's dispatches.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Counts {
    /// Rays traced.
    pub rays: u64,
    /// Camera samples finished.
    pub done: u64,
    /// Loop budget spent.
    pub loops: u64,
    /// BVH nodes visited.
    pub nodes: u64,
    /// Primitives tested.
    pub prims: u64,
}

/// What the dispatches of a render have produced so far.
pub struct Accumulator {
    /// The part of the image rendered: dispatches address pixels by their place in the full
    /// image, the sums are kept for this region alone.
    region: crate::Region,
    width: u32,
    height: u32,
    samples: u32,
    /// The self-check that no ray was lost and every sample traced is on.
    checked: bool,
    /// Sums of each pixel's samples over all dispatches, in f64 like the reference.
    sums: Vec<[f64; 3]>,
    /// Each pixel's rays over all dispatches, where asked for ([`Accumulator::pixel_rays`]).
    pixel_rays: Option<Vec<u64>>,
    /// The counters so far.
    pub counts: Counts,
}

impl Accumulator {
    /// An empty accumulation for a `width` x `height` render of `samples` samples a pixel;
    /// `checked` turns the self-checks on (off only for the fault that shows what they catch).
    #[cfg(test)]
    pub fn new(width: u32, height: u32, samples: u32, checked: bool) -> Accumulator {
        Accumulator::for_region(crate::Region::full(width, height), samples, checked)
    }

    /// Like [`Accumulator::new`], for the pixels of `region` only (the image it finishes is
    /// `region.width` x `region.height`).
    pub fn for_region(region: crate::Region, samples: u32, checked: bool) -> Accumulator {
        let (width, height) = (region.width, region.height);
        Accumulator {
            region,
            width,
            height,
            samples,
            checked,
            sums: vec![[0.0; 3]; width as usize * height as usize],
            pixel_rays: None,
            counts: Counts::default(),
        }
    }

    /// This accumulation counting each pixel's rays too ([`Accumulator::finish`] then has
    /// them): an adaptive pass, whose pixels are samples.
    pub fn with_pixel_rays(mut self) -> Accumulator {
        self.pixel_rays = Some(vec![0; self.sums.len()]);
        self
    }

    /// The camera samples of the whole render.
    pub fn total(&self) -> u64 {
        self.width as u64 * self.height as u64 * self.samples as u64
    }

    /// Adds the output of one dispatch of `work` (made with a loop budget of `budget`);
    /// returns None when every pixel of the tile is done, else whether some suspended pixel
    /// finished no sample in this dispatch (the tile then needs resume records:
    /// [`Work::resumed`]).
    pub fn add(&mut self, work: &Work, out: &[PixelOut], budget: u32) -> Result<Option<bool>> {
        let (mut suspended, mut stuck) = (false, false);
        for row in 0..work.h {
            for col in 0..work.w {
                let (x, y) = (work.x0 + col, work.y0 + row);
                let Some(o) = out.get((row * work.w + col) as usize) else {
                    return Err(Error::Gpu(format!(
                        "the GPU returned {} pixels for a tile of {}",
                        out.len(),
                        work.w * work.h
                    )));
                };
                let (rx, ry) = (x.wrapping_sub(self.region.x), y.wrapping_sub(self.region.y));
                let index = (rx < self.width && ry < self.height)
                    .then(|| ry as usize * self.width as usize + rx as usize)
                    .filter(|&i| i < self.sums.len());
                let Some(index) = index else {
                    return Err(Error::Gpu(format!(
                        "a dispatch returned pixel ({x}, {y}), outside the region rendered"
                    )));
                };
                if o.suspended == 0 {
                    // The pixel is finished: its sum is final (a suspended pixel carries its
                    // sum on, to be added to in the same order as without suspending).
                    for (acc, v) in self.sums[index].iter_mut().zip(o.sum) {
                        *acc += v as f64;
                    }
                }
                if let Some(r) = self.pixel_rays.as_mut().and_then(|r| r.get_mut(index)) {
                    *r += o.rays as u64;
                }
                let c = &mut self.counts;
                c.rays += o.rays as u64;
                c.done += o.done as u64;
                c.loops += o.loops as u64;
                c.nodes += o.nodes as u64;
                c.prims += o.prims as u64;
                if o.lost > 0 && self.checked {
                    return Err(Error::Gpu(format!(
                        "the GPU gave up rays of pixel ({x}, {y}) (a full ray or BVH stack, or \
                         its loops cut short by the driver); no image was written"
                    )));
                }
                if o.suspended != 0 {
                    // Each dispatch with records of a suspended pixel must get somewhere, or
                    // the tile would be dispatched for ever.
                    if o.loops == 0 && work.resume != Resume::None {
                        return Err(Error::Gpu(format!(
                            "pixel ({x}, {y}) made no progress within a loop budget of {budget}"
                        )));
                    }
                    suspended = true;
                    stuck |= o.done == 0;
                }
            }
        }
        // More samples finished than the render has: a dispatch began a sample it had
        // finished (a wrong resume), which could otherwise dispatch the tile for ever.
        if self.counts.done > self.total() {
            return Err(Error::Gpu(format!(
                "the GPU reported {} camera samples finished of {}; no image was written",
                self.counts.done,
                self.total()
            )));
        }
        Ok(suspended.then_some(stuck))
    }

    /// The image (each pixel's mean) and the counters, once every tile is done; and each
    /// pixel's rays where they were counted ([`Accumulator::with_pixel_rays`]).
    pub fn finish(self) -> Result<(Image, Counts, Option<Vec<u64>>)> {
        let (done, total) = (self.counts.done, self.total());
        if done != total && self.checked {
            return Err(Error::Gpu(format!(
                "the GPU finished {done} of {total} camera samples; no image was written"
            )));
        }
        let n = self.samples as f64;
        let image = Image {
            width: self.width,
            height: self.height,
            pixels: self
                .sums
                .iter()
                .map(|s| s.map(|v| (v / n) as f32))
                .collect(),
        };
        Ok((image, self.counts, self.pixel_rays))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn work(resume: Resume) -> Work {
        Work {
            x0: 0,
            y0: 0,
            w: 2,
            h: 1,
            resume,
            records: resume == Resume::Record,
        }
    }

    fn out(sum: f32, done: u32, suspended: u32, loops: u32) -> PixelOut {
        PixelOut {
            sum: [sum; 3],
            rays: 3,
            loops,
            suspended,
            done,
            ..PixelOut::default()
        }
    }

    #[test]
    fn finished_pixels_are_averaged_and_suspended_ones_wait() {
        let mut a = Accumulator::new(2, 1, 2, true);
        let first = [out(2.0, 2, 0, 5), out(0.5, 1, 1, 5)];
        assert_eq!(a.add(&work(Resume::None), &first, 9).unwrap(), Some(false));
        // The pixel finished in the first dispatch reports nothing more (0 in its sum).
        let second = [out(0.0, 0, 0, 0), out(3.0, 1, 0, 4)];
        assert_eq!(a.add(&work(Resume::Restart), &second, 9).unwrap(), None);
        assert_eq!(a.counts.rays, 12);
        assert_eq!(a.counts.loops, 14);
        let (image, counts, _) = a.finish().unwrap();
        assert_eq!(counts.done, 4);
        assert_eq!(image.pixels, vec![[1.0; 3], [1.5; 3]]);
    }

    #[test]
    fn lost_rays_and_missing_samples_fail_only_when_checked() {
        let lost = [
            PixelOut {
                lost: 1,
                ..out(1.0, 2, 0, 1)
            },
            out(1.0, 2, 0, 1),
        ];
        let mut a = Accumulator::new(2, 1, 2, true);
        let e = a.add(&work(Resume::None), &lost, 9).unwrap_err();
        assert!(
            e.to_string().contains("gave up rays of pixel (0, 0)"),
            "{e}"
        );
        let mut unchecked = Accumulator::new(2, 1, 2, false);
        assert_eq!(unchecked.add(&work(Resume::None), &lost, 9).unwrap(), None);
        assert!(unchecked.finish().is_ok(), "unchecked");
        let mut short = Accumulator::new(2, 1, 2, true);
        short
            .add(
                &work(Resume::None),
                &[out(1.0, 2, 0, 1), out(1.0, 1, 0, 1)],
                9,
            )
            .unwrap();
        let e = short.finish().unwrap_err();
        assert!(
            e.to_string().contains("finished 3 of 4 camera samples"),
            "{e}"
        );
    }

    #[test]
    fn more_samples_than_the_render_has_is_an_error() {
        // A resume that began finished samples again would report them twice, and the
        // tile could be dispatched for ever: the count stops it.
        let mut a = Accumulator::new(2, 1, 2, true);
        let first = [out(1.0, 2, 1, 5), out(1.0, 1, 1, 5)];
        assert_eq!(a.add(&work(Resume::None), &first, 9).unwrap(), Some(false));
        let e = a.add(&work(Resume::Restart), &first, 9).unwrap_err();
        assert!(
            e.to_string()
                .contains("reported 6 camera samples finished of 4"),
            "{e}"
        );
    }

    #[test]
    fn a_resumed_pixel_without_progress_is_an_error() {
        let stuck = [out(0.0, 0, 1, 0), out(0.0, 0, 0, 0)];
        let mut a = Accumulator::new(2, 1, 2, true);
        // In a first dispatch a pixel may suspend before its first step.
        // Suspended without finishing a sample: the tile needs records.
        assert_eq!(a.add(&work(Resume::None), &stuck, 9).unwrap(), Some(true));
        let e = a.add(&work(Resume::Record), &stuck, 9).unwrap_err();
        assert!(
            e.to_string()
                .contains("pixel (0, 0) made no progress within a loop budget of 9"),
            "{e}"
        );
        assert!(
            a.add(&work(Resume::None), &stuck[..1], 9).is_err(),
            "short output"
        );
    }
}
