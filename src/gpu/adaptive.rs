//! An adaptive render on the GPU ([`crate::adaptive`]): the shared driver decides, and each of
//! its batches is a pass of dispatches of the POINTS variant, with the loop budget, resumes
//! and self-checks of any render: the corner grid as an image of one sample a pixel, then per
//! level the compacted list of the new points of the squares being split, laid out in rows
//! of [`LIST_ROW`].

use std::time::Duration;

use super::GpuRenderer;
use super::accumulate::Counts;
use super::dispatch::{Pass, Run, SceneBuffers};
use super::key::ShaderKey;
use super::layout::{Packed, Params};
use crate::adaptive::{Outcome, Points, Rule, Sample};
use crate::{Error, Region, Result};

/// The points of a list pass in a row of its image.
pub const LIST_ROW: u32 = 1024;

impl GpuRenderer {
    /// Renders `region` of `p` by `rule` with `pipeline` (made for `key`, a POINTS variant)
    /// and the scene's `buffers`: the run (its image the render's, its counts and times
    /// those of every pass) and the outcome.
    pub(super) fn adaptive(
        &self,
        (pipeline, p, key): (&wgpu::ComputePipeline, &Packed, &ShaderKey),
        rule: Rule,
        region: Region,
        buffers: &mut SceneBuffers,
        progress: &(dyn Fn(u64, u64) + Sync),
    ) -> Result<(Run, Outcome)> {
        let mut total = Run {
            image: crate::Image::new(0, 0),
            counts: Counts::default(),
            pixel_rays: None,
            setup: Duration::ZERO,
            driver: Duration::ZERO,
            dispatches: 0,
        };
        let mut samples_before = 0u64;
        let mut trace = |points: Points, side: u32| -> Result<Vec<Sample>> {
            let (size, params) = self.pass_points(points, side, &p.params, buffers)?;
            let pass = Pass {
                region: Region::full(size.0, size.1),
                size: Some(size),
                params,
                rays_before: total.counts.rays,
            };
            let before = samples_before;
            let inner = |d: u64, t: u64| progress(before + d, before + t);
            let run = self.dispatch_tiles((pipeline, p, key), &pass, buffers, &inner)?;
            let c = &mut total.counts;
            (c.rays, c.done) = (c.rays + run.counts.rays, c.done + run.counts.done);
            (c.loops, c.nodes) = (c.loops + run.counts.loops, c.nodes + run.counts.nodes);
            c.prims += run.counts.prims;
            total.setup += run.setup;
            total.driver += run.driver;
            total.dispatches += run.dispatches;
            samples_before += points.len() as u64;
            let rays = run
                .pixel_rays
                .ok_or_else(|| Error::Gpu("an adaptive pass counted no rays per sample".into()))?;
            Ok(run
                .image
                .pixels
                .iter()
                .zip(rays)
                .take(points.len())
                .map(|(c, rays)| Sample { color: *c, rays })
                .collect())
        };
        let (image, outcome) =
            crate::adaptive::render(rule, region, &mut trace, &|d, t| progress(d, t))?;
        total.image = image;
        Ok((total, outcome))
    }

    /// The image size and parameters of a pass over `points`, whose list (if one) is put in
    /// `buffers`.
    fn pass_points(
        &self,
        points: Points,
        side: u32,
        base: &Params,
        buffers: &mut SceneBuffers,
    ) -> Result<((u32, u32), Params)> {
        Ok(match points {
            Points::Grid { x, y, w, h } => {
                // A buffer is bound all the same: one point, unread.
                buffers.points = Some(self.storage_bytes("points", &[0; 8])?);
                let params = Params {
                    point_list: 0,
                    point_side: side,
                    corner_x: x,
                    corner_y: y,
                    ..*base
                };
                ((w, h), params)
            }
            Points::List(keys) => {
                let n = u32::try_from(keys.len()).map_err(|_| {
                    Error::Limits(format!(
                        "an adaptive pass of {} points, more than a dispatch can address",
                        keys.len()
                    ))
                })?;
                let w = n.clamp(1, LIST_ROW);
                // A key is (v << 32 | u): little-endian, the vec2<u32> (u, v) the shader reads.
                buffers.points = Some(self.storage_bytes("points", bytemuck::cast_slice(keys))?);
                let params = Params {
                    point_list: 1,
                    point_w: w,
                    point_count: n,
                    point_side: side,
                    ..*base
                };
                ((w, n.div_ceil(w).max(1)), params)
            }
        })
    }
}
