//! The size of a render's ray tree, bounded before the render starts, the same way for both
//! backends: a scene whose tree would take more rays than [`max_rays`] allows is refused at
//! once, with a line that says which `max_depth` or `min_weight` would fit, instead of running
//! for hours (two fresnel spheres inside a mirror sphere grow about 1.8x per bounce: 2^64 rays
//! a pixel at max_depth 64).
//!
//! Two numbers, the cheap one first:
//! - [`bound_per_sample`], a bound that always holds: a ray has at most two children (a fresnel
//!   surface), one if no material is fresnel, none if every material is diffuse; and with
//!   `min_weight` w > 0, since the weights of a ray's children add up to at most its own times
//!   the largest tint t, the rays of one bounce d that are traced number at most t^d / w. Each
//!   traced ray adds at most one shadow ray per light. A scene within the limit by this bound
//!   is never probed.
//! - Otherwise [`estimate`] probes: it traces the camera rays of up to 16 x 16 pixel centres on
//!   the CPU reference with max_depth 0, 1, 2, ... and counts the rays each extra bounce adds,
//!   until the full depth or until the probe has traced [`PROBE_RAYS`] rays; from there it
//!   carries the last growth per bounce (at most the bound's branching) on to max_depth.
//!
//! The estimate can miss a costly spot between the probed pixels, so both backends also stop
//! a render whose rays, counted as it runs, pass the limit ([`over_limit`]).

use rayon::prelude::*;

use crate::scene::{MaterialKind, Scene};
use crate::tracer::Tracer;
use crate::{Error, Result};

/// The limit when WHITTED_MAX_RAYS is not set: 1e11 rays, about an hour of the CPU reference
/// on two cores at 30 million rays a second.
pub const DEFAULT_MAX_RAYS: u64 = 100_000_000_000;

/// Rays the probe may trace in all (its last, deepest pass may go up to twice past this).
pub const PROBE_RAYS: u64 = 1 << 20;

/// The most rays a render may take: WHITTED_MAX_RAYS (a count, such as 5e11; 0 for no limit)
/// or [`DEFAULT_MAX_RAYS`]. None means no limit.
pub fn max_rays() -> Result<Option<u64>> {
    let Some(raw) = std::env::var_os("WHITTED_MAX_RAYS") else {
        return Ok(Some(DEFAULT_MAX_RAYS));
    };
    let bad = || {
        Error::Environment(format!(
            "WHITTED_MAX_RAYS={}: expected a count of rays such as 5e11, or 0 for no limit",
            crate::escape(&raw.to_string_lossy(), 40)
        ))
    };
    let v: f64 = raw
        .to_str()
        .ok_or_else(bad)?
        .trim()
        .parse()
        .map_err(|_| bad())?;
    if !v.is_finite() || v < 0.0 {
        return Err(bad());
    }
    Ok((v > 0.0).then_some(v.clamp(1.0, u64::MAX as f64) as u64))
}

/// What the tree's bound depends on: the branching of its rays, the largest tint, the lights.
struct Shape {
    /// Children a ray can have: 0 (all diffuse), 1, or 2 (some material is fresnel).
    branching: f64,
    /// The largest tint element of a material that spawns rays.
    tint: f64,
    /// Shadow rays a hit may cast.
    lights: f64,
}

fn shape(scene: &Scene) -> Shape {
    let used = scene.used_materials();
    let (mut branching, mut tint) = (0.0f64, 0.0f64);
    for (m, _) in scene.materials.iter().zip(&used).filter(|(_, u)| **u) {
        let b = match m.kind {
            MaterialKind::Diffuse => 0.0,
            MaterialKind::Mirror | MaterialKind::Refractive { fresnel: false, .. } => 1.0,
            MaterialKind::Refractive { fresnel: true, .. } => 2.0,
        };
        if b > 0.0 {
            branching = branching.max(b);
            tint = tint.max(m.tint.abs().max_element());
        }
    }
    Shape {
        branching,
        tint,
        lights: scene.lights.len() as f64,
    }
}

/// Camera samples of a render: pixels times samples per pixel, or the most an adaptive
/// render can take ([`crate::scene::RenderSettings::camera_samples_bound`]).
fn camera_samples(scene: &Scene) -> f64 {
    scene.render.camera_samples_bound()
}

/// The most rays one camera sample can take, camera, secondary and shadow rays together, with
/// the scene's materials and lights at this `max_depth` and `min_weight`.
pub fn bound_per_sample(scene: &Scene, max_depth: u32, min_weight: f64) -> f64 {
    let s = shape(scene);
    let mut rays = 1.0f64; // traced at bounce d
    let mut total = 1.0f64;
    for d in 1..=max_depth {
        let mut next = rays * s.branching;
        if min_weight > 0.0 {
            next = next.min(s.tint.powi(d as i32) / min_weight);
        }
        // A bound below one ray means none at this bounce, and so none deeper.
        if next < 1.0 {
            break;
        }
        rays = next;
        total += rays;
    }
    total * (1.0 + s.lights)
}

/// A measured estimate of a render's rays ([`estimate`]).
#[derive(Clone, Debug)]
pub struct Estimate {
    /// Estimated rays of one camera sample at max_depth d, for d = 0..=max_depth.
    pub per_sample: Vec<f64>,
    /// The growth per bounce carried on past the probed depths (1.0 when they reached
    /// max_depth).
    pub growth: f64,
    /// The deepest max_depth the probe traced.
    pub probed_depth: u32,
}

impl Estimate {
    /// Estimated rays of the whole render at its max_depth.
    pub fn total(&self, scene: &Scene) -> f64 {
        self.per_sample.last().copied().unwrap_or(1.0) * camera_samples(scene)
    }
}

/// Probes `tracer`'s scene (see the module's text) for the rays of one camera sample at every
/// max_depth up to the scene's.
pub fn estimate(tracer: &mut Tracer) -> Estimate {
    let scene = tracer.scene();
    let (w, h) = (scene.render.width, scene.render.height);
    let max_depth = scene.render.max_depth;
    let branching = shape(scene).branching;
    let grid = |n: u32| (0..n.min(16)).map(move |i| ((2 * i + 1) * n) / (2 * n.min(16)));
    let pixels: Vec<(u32, u32)> = grid(h).flat_map(|y| grid(w).map(move |x| (x, y))).collect();
    let paths = pixels.len().max(1) as f64;
    let mut totals: Vec<f64> = Vec::new(); // rays of all probe paths at max_depth d
    let mut spent = 0u64;
    for d in 0..=max_depth {
        tracer.set_max_depth(d);
        let t: &Tracer = tracer;
        let rays: u64 = pixels
            .par_iter()
            .map(|&(x, y)| {
                let mut n = 0u64;
                t.trace(&t.camera_ray(x, y, 0.5, 0.5), 0, &mut n);
                n
            })
            .sum();
        totals.push(rays as f64);
        spent += rays;
        if spent > PROBE_RAYS {
            break;
        }
    }
    tracer.set_max_depth(max_depth);
    let probed = totals.len() - 1;
    // The rays each bounce added, and the growth of the last two (the larger of the last two
    // ratios, so that a tree still speeding up is not underestimated), at most the branching.
    let added = |d: usize| {
        if d == 0 {
            totals[0]
        } else {
            totals[d] - totals[d - 1]
        }
    };
    let ratio = |d: usize| {
        if d == 0 || added(d - 1) <= 0.0 {
            0.0
        } else {
            added(d) / added(d - 1)
        }
    };
    let growth = if probed == max_depth as usize {
        1.0
    } else if probed < 2 {
        // Too few depths to measure a growth (the first passes already spent the probe: many
        // lights): the most a bounce can multiply by.
        branching.max(1.0)
    } else {
        let r = ratio(probed).max(ratio(probed - 1));
        r.min(branching.max(1.0))
    };
    let mut per_sample: Vec<f64> = totals.iter().map(|t| t / paths).collect();
    let mut step = added(probed) / paths;
    for _ in probed..max_depth as usize {
        step *= growth;
        let last = per_sample.last().copied().unwrap_or(0.0);
        per_sample.push(last + step);
    }
    // Never more than the bound that always holds (the growth carried on does not see
    // min_weight cutting the tree deeper down).
    let min_weight = scene.render.min_weight;
    for (d, p) in per_sample.iter_mut().enumerate() {
        *p = p.min(bound_per_sample(scene, d as u32, min_weight));
    }
    Estimate {
        per_sample,
        growth,
        probed_depth: probed as u32,
    }
}

/// Refuses a render of `scene` whose ray tree would take more than [`max_rays`] rays. `tracer`
/// is the CPU reference's tracer of `scene` if the caller has one (the probe needs one; it is
/// built only when the bound does not settle it).
pub fn check(scene: &Scene, tracer: Option<&mut Tracer>) -> Result<()> {
    let Some(limit) = max_rays()? else {
        return Ok(());
    };
    let limit = limit as f64;
    let samples = camera_samples(scene);
    let r = &scene.render;
    if bound_per_sample(scene, r.max_depth, r.min_weight) * samples <= limit {
        return Ok(());
    }
    match tracer {
        Some(t) => judge(scene, t, limit),
        None => {
            // The scene as the reference traces it (moved to its own origin when that is far):
            // in world coordinates a far tree is not the one either backend traces.
            let moved = crate::rules::placed(scene);
            let mut t = Tracer::new(&moved)?;
            judge(scene, &mut t, limit)
        }
    }
}

/// The probe's verdict on `scene` against `limit` rays.
fn judge(scene: &Scene, tracer: &mut Tracer, limit: f64) -> Result<()> {
    let samples = camera_samples(scene);
    let r = &scene.render;
    let est = estimate(tracer);
    let total = est.total(scene);
    if total <= limit {
        return Ok(());
    }
    let fits = est.per_sample.iter().rposition(|&p| p * samples <= limit);
    let mut ways = Vec::new();
    if let Some(d) = fits {
        ways.push(format!("lower max_depth to {d}"));
    }
    // The largest min_weight anyone needs is 0.1; name the smallest power of ten whose bound
    // fits, which holds whatever the probe missed.
    if let Some(w) = (1..=9)
        .rev()
        .map(|e| 10f64.powi(-e))
        .find(|&w| w > r.min_weight && bound_per_sample(scene, r.max_depth, w) * samples <= limit)
    {
        ways.push(format!(
            "set min_weight = {w:e} (at most {:.1e} rays)",
            bound_per_sample(scene, r.max_depth, w) * samples
        ));
    }
    ways.push("raise WHITTED_MAX_RAYS (0: no limit)".into());
    let growth = if est.growth > 1.0 {
        format!(
            ", growing about {:.2}x per bounce past depth {}",
            est.growth, est.probed_depth
        )
    } else {
        String::new()
    };
    Err(Error::Limits(format!(
        "this {}x{} render ({} per pixel, max_depth {}) would trace about {:.1e} rays{growth}, \
         more than the limit of {:.1e} (WHITTED_MAX_RAYS); {}",
        r.width,
        r.height,
        if r.is_adaptive() {
            format!("adaptive, at most {} samples", r.samples_per_side().pow(2))
        } else if r.samples == 1 {
            "1 sample".to_string()
        } else {
            format!("{} samples", r.samples)
        },
        r.max_depth,
        total,
        limit,
        ways.join(", or ")
    )))
}

/// The error of a render stopped as it ran because its rays passed `limit` (the estimate of
/// [`check`] missed).
pub fn over_limit(rays: u64, limit: u64) -> Error {
    Error::Limits(format!(
        "the render was stopped after {rays} rays, past the limit of {limit:.1e} \
         (WHITTED_MAX_RAYS) that the estimate before it had not foreseen; lower max_depth, set \
         min_weight, or raise WHITTED_MAX_RAYS (0: no limit); no image was written",
        limit = limit as f64
    ))
}
