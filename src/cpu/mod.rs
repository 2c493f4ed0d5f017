//! The CPU reference renderer: the f64 [`Tracer`] run over row bands on all cores. It is the
//! truth the GPU is measured against.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

use rayon::prelude::*;

pub use crate::tracer::{
    Intersection, Ray, Tracer, intersect, reflection, refraction, shading_normal,
};
// The shared rules, where the reference's users have always found them.
/// The former name of [`placed`], when the scene was placed at its camera.
#[deprecated(note = "the scene is placed at its own origin now: use whitted::rules::placed")]
pub use crate::rules::placed as near_camera;
pub use crate::rules::{
    BEND, CAMERA_RELATIVE_FROM, FLAT_NORMAL, GRAZING, Leaving, TIE, barycentric, bend, phong,
    placed, reflect, refract, shades_flat, tie_limit, wins_tie,
};

use crate::scene::Scene;
use crate::{Image, Render, RenderStats, Result};

/// Renders `scene` with the reference renderer.
///
/// ```
/// let mut scene = whitted::Scene::builtin("cornell").unwrap();
/// scene.render.width = 16;
/// scene.render.height = 16;
/// let image = whitted::cpu::render(&scene).unwrap().image;
/// assert_eq!(image.non_finite_count(), 0);
/// ```
pub fn render(scene: &Scene) -> Result<Render> {
    Ok(run(&crate::Request::new(scene))?.render)
}

/// The one entry point: renders what `request` asks ([`crate::Request`]: a region, a frame,
/// progress as rows finish, from any thread, in camera samples), with an adaptive render's
/// decisions and rays per pixel. The rows and columns outside the region are not traced.
pub fn run(request: &crate::Request) -> Result<crate::Rendered> {
    let (scene, region) = request.resolved();
    render_outcome_of(&scene, region, request.progress).map(crate::Rendered::of)
}

/// Like [`render`], calling `progress(done, total)` as rows finish.
#[deprecated(note = "use cpu::run with a Request")]
pub fn render_with_progress(scene: &Scene, progress: &(dyn Fn(u64, u64) + Sync)) -> Result<Render> {
    Ok(run(&crate::Request::new(scene).progress(progress))?.render)
}

/// Like [`render`], for only the pixels of `region` ([`crate::Region`]).
#[deprecated(note = "use cpu::run with a Request")]
pub fn render_region(
    scene: &Scene,
    region: crate::Region,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<Render> {
    Ok(run(&crate::Request::new(scene).region(region).progress(progress))?.render)
}

/// Like [`render`] for `region`, with an adaptive render's decisions.
#[deprecated(note = "use cpu::run with a Request")]
pub fn render_outcome(
    scene: &Scene,
    region: crate::Region,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
    crate::request::pair(run(&crate::Request::new(scene)
        .region(region)
        .progress(progress)))
}

fn render_outcome_of(
    scene: &Scene,
    region: crate::Region,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Render, Option<crate::adaptive::Outcome>)> {
    scene.validate()?;
    region.check(scene.render.width, scene.render.height)?;
    crate::rules::samples_resolved(
        scene,
        crate::rules::MIN_SAMPLE_ANGLE_F64,
        "the CPU's f64",
        "; widen the fov",
    )?;
    let start = Instant::now();
    let scene = placed(scene);
    let scene: &Scene = &scene;
    let mut tracer = Tracer::new(scene)?;
    crate::raytree::check(scene, Some(&mut tracer))?;
    let limit = crate::raytree::max_rays()?.unwrap_or(u64::MAX);
    // A row that alone passes the limit stops there; between rows, the sum is checked.
    tracer.set_ray_cap(limit.saturating_add(1));
    let tracer = tracer;
    let build = start.elapsed();
    if let Some(rule) = crate::adaptive::Rule::of(&scene.render) {
        let (image, outcome) = adaptive(&tracer, rule, region, limit, progress)?;
        let stats = RenderStats {
            adaptive: Some(crate::AdaptiveStats::of(&outcome)),
            ..stats(outcome.rays, start, build)
        };
        return Ok((Render { image, stats }, Some(outcome)));
    }
    let (w, h) = (region.width, region.height);
    let mut image = Image::new(w, h);
    let rays = AtomicU64::new(0);
    let rows_done = AtomicU64::new(0);
    image
        .pixels
        .par_chunks_mut(w as usize)
        .enumerate()
        .try_for_each(|(row_index, row)| {
            if rays.load(Ordering::Relaxed) > limit {
                return Err(());
            }
            let mut count = 0u64;
            // Each pixel at its place in the full image: its sample positions come from that.
            let y = region.y + row_index as u32;
            for (col, px) in row.iter_mut().enumerate() {
                let c = tracer.pixel(region.x + col as u32, y, &mut count);
                *px = [c.x as f32, c.y as f32, c.z as f32];
            }
            let total = rays
                .fetch_add(count, Ordering::Relaxed)
                .saturating_add(count);
            if total > limit {
                return Err(());
            }
            let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
            let per_row = w as u64 * scene.render.samples as u64;
            progress(done * per_row, h as u64 * per_row);
            Ok(())
        })
        .map_err(|()| crate::raytree::over_limit(rays.load(Ordering::Relaxed), limit))?;
    let stats = stats(rays.into_inner(), start, build);
    Ok((Render { image, stats }, None))
}

/// What a CPU render of `rays` rays begun at `start` did, `build` of it preparing.
fn stats(rays: u64, start: Instant, build: std::time::Duration) -> RenderStats {
    RenderStats {
        rays,
        elapsed: start.elapsed(),
        setup: std::time::Duration::ZERO,
        driver_compile: std::time::Duration::ZERO,
        build,
        dispatches: 0,
        loops: 0,
        nodes: 0,
        prims: 0,
        traversal: crate::Traversal::Software,
        adaptive: None,
    }
}

/// An adaptive render of `region` ([`crate::adaptive`]), each batch of points traced on all
/// cores; stopped once its rays pass `limit`.
fn adaptive(
    tracer: &Tracer,
    rule: crate::adaptive::Rule,
    region: crate::Region,
    limit: u64,
    progress: &(dyn Fn(u64, u64) + Sync),
) -> Result<(Image, crate::adaptive::Outcome)> {
    let rays = AtomicU64::new(0);
    let mut trace = |points: crate::adaptive::Points, side: u32| {
        let samples: Vec<crate::adaptive::Sample> = (0..points.len())
            .into_par_iter()
            .map(|i| {
                let (x, y) = points.at(i, side);
                let ray = tracer.camera_ray(0, 0, x as f64, y as f64);
                let mut count = 0u64;
                let c = if rays.load(Ordering::Relaxed) > limit {
                    glam::DVec3::ZERO
                } else {
                    tracer.trace(&ray, 0, &mut count)
                };
                rays.fetch_add(count, Ordering::Relaxed);
                crate::adaptive::Sample {
                    color: [c.x as f32, c.y as f32, c.z as f32],
                    rays: count,
                }
            })
            .collect();
        let total = rays.load(Ordering::Relaxed);
        if total > limit {
            return Err(crate::raytree::over_limit(total, limit));
        }
        Ok(samples)
    };
    crate::adaptive::render(rule, region, &mut trace, &|d, t| progress(d, t))
}
