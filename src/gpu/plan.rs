//! The dispatch planner: how a render is cut into dispatches (tiles, the loop budget of one
//! invocation per dispatch) and how a tile goes on when some of its pixels suspend. Pure
//! functions of the packed scene, the shader variant and the adapter's facts: unit-tested
//! without a GPU.

use super::budget;
use super::key::ShaderKey;
pub use super::layout::Resume;
use super::layout::{Packed, PixelOut};

/// The work one dispatch may do, in estimated shader loop iterations (pixels x samples x
/// iterations per sample). On lavapipe with 2 cores that is about 0.1 s (measured: the baked
/// Cornell box runs 3e8 of them a second): far from any driver watchdog, often enough to move
/// a progress bar, and long enough that the per-dispatch overhead is small.
pub const WORK_PER_DISPATCH: u64 = 1 << 25;

/// The most bytes of resume records one dispatch binds: tiles of heavy scenes (deep fresnel
/// stacks, deep BVHs) shrink to keep to it.
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// Workgroup size of the trace entry point (composed into trace.wgsl as WG_X, WG_Y).
pub const WORKGROUP: [u32; 2] = [8, 8];

/// How a render is cut into dispatches: tiles of pixels, each dispatched until every pixel has
/// traced all its samples, and the loop budget of one invocation per dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    /// Tile width in pixels.
    pub tile_w: u32,
    /// Tile height in pixels.
    pub tile_h: u32,
    /// What one invocation may spend on loop iterations in one dispatch (src/gpu/budget.rs); one that
    /// needs more saves its state and goes on in the tile's next dispatch.
    pub budget: u32,
    /// The adapter's loop cap, if it has one ([`super::GpuRenderer::loop_cap`]).
    pub loop_cap: Option<u32>,
    /// Invocations that share the loop cap (one SIMD vector), where there is a cap.
    pub lanes: u32,
    /// Bytes of one pixel's resume record.
    pub record_bytes: u64,
}

/// What the planner needs to know of the adapter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Adapter {
    /// Its loop cap ([`super::GpuRenderer::loop_cap`]).
    pub loop_cap: Option<u32>,
    /// Invocations that share the cap ([`budget::llvmpipe_lanes`]).
    pub lanes: u32,
    /// Its largest storage binding, in bytes.
    pub max_binding: u64,
}

/// What the renderer was asked for instead of the defaults.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Overrides {
    /// A loop budget chosen by [`super::GpuRenderer::with_loop_budget`].
    pub budget: Option<u32>,
    /// No loop budget at all (the fault `unbounded-loops`).
    pub unbounded: bool,
    /// The size of the image to tile where it is not the scene's: an adaptive render's pass
    /// over its points ([`crate::adaptive`]), laid out as an image of one sample a pixel.
    pub size: Option<(u32, u32)>,
}

/// A generous guess of the loop iterations one sample costs (every ray tests every object,
/// every light casts a shadow ray that tests every object), used to size tiles so that one
/// dispatch takes about [`WORK_PER_DISPATCH`].
pub fn loops_per_sample(p: &Packed, key: &ShaderKey) -> u64 {
    // Baked shaders test their objects in straight-line code, without a loop; a BVH visits
    // about two nodes per level and a few leaves.
    let objects = if key.baked.is_some() {
        0
    } else if key.bvh.is_some() {
        p.planes.len() as u64 + 4 * p.wide_depth as u64 + 16
    } else {
        super::primitive::total(p) as u64
    };
    let lights = p.lights.len() as u64;
    let per_ray = 1 + objects + lights * (1 + objects);
    let depth = p.params.max_depth as u64;
    let rays = match (key.secondary, key.fresnel) {
        (false, _) => 1,
        (true, false) => depth + 1,
        (true, true) => 2 * (depth + 1),
    };
    8 + rays * per_ray
}

/// The plan for rendering `p` with the variant `key` on `adapter`.
pub fn plan(p: &Packed, key: &ShaderKey, adapter: &Adapter, over: Overrides) -> Plan {
    let lane_budget = match (over, adapter.loop_cap) {
        (
            Overrides {
                unbounded: true, ..
            },
            _,
        ) => u32::MAX,
        // A chosen budget, never above what the adapter's cap allows.
        (
            Overrides {
                budget: Some(b), ..
            },
            Some(cap),
        ) => b.min(budget::lane_budget(key, cap, adapter.lanes)),
        (
            Overrides {
                budget: Some(b), ..
            },
            None,
        ) => b,
        (_, Some(cap)) => budget::lane_budget(key, cap, adapter.lanes),
        (_, None) => budget::UNCAPPED_BUDGET,
    }
    // Enough for any state to get one step further, so that every dispatch of a tile makes
    // progress.
    .max(budget::min_budget(key, p.params.samples));
    let per_pixel = p.params.samples as u64 * loops_per_sample(p, key);
    let (width, height) = over.size.unwrap_or((p.params.width, p.params.height));
    let (mut tile_w, mut tile_h) = tile_size(width, height, per_pixel);
    // The tile's output and resume records must fit the device's largest storage binding,
    // and the records MAX_RECORD_BYTES.
    let record_bytes = super::state::record_bytes(key);
    let out_bytes = std::mem::size_of::<PixelOut>() as u64;
    let max_pixels = (adapter.max_binding / out_bytes)
        .min(adapter.max_binding / record_bytes)
        .min(MAX_RECORD_BYTES / record_bytes)
        .max(1);
    while tile_w as u64 * tile_h as u64 > max_pixels {
        if tile_h > 1 {
            tile_h = tile_h.div_ceil(2);
        } else {
            tile_w = tile_w.div_ceil(2);
        }
    }
    Plan {
        tile_w,
        tile_h,
        budget: lane_budget,
        loop_cap: adapter.loop_cap,
        lanes: adapter.lanes,
        record_bytes,
    }
}

/// The tile a dispatch covers when each pixel costs `work` loop iterations: whole rows where
/// they fit [`WORK_PER_DISPATCH`], otherwise part of a row (at least one workgroup).
pub fn tile_size(width: u32, height: u32, work: u64) -> (u32, u32) {
    let pixels = (WORK_PER_DISPATCH / work.max(1))
        .clamp((WORKGROUP[0] * WORKGROUP[1]) as u64, u32::MAX as u64) as u32;
    let tile_w = width.min(pixels);
    let tile_h = height.min((pixels / tile_w).max(1));
    (tile_w, tile_h)
}

/// One dispatch's share of a render: a tile, first dispatched or resumed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Work {
    /// The tile's top-left pixel.
    pub x0: u32,
    /// The tile's top row.
    pub y0: u32,
    /// Its width (the last column of tiles may be narrower).
    pub w: u32,
    /// Its height.
    pub h: u32,
    /// How the dispatch begins each pixel.
    pub resume: Resume,
    /// Whether it runs the resumable variant, which saves resume records: only once a
    /// suspended pixel finished no sample in a dispatch (its sample in progress would not
    /// finish within one dispatch's budget if begun again), so that most renders never
    /// compile that larger variant.
    pub records: bool,
}

impl Work {
    /// The bytes of the tile's output.
    pub fn bytes(&self) -> u64 {
        self.w as u64 * self.h as u64 * std::mem::size_of::<PixelOut>() as u64
    }

    /// The tile's next dispatch, after one in which some pixels suspended. A dispatch of the
    /// variant without records saved none, so its pixels restart the sample in progress; that
    /// variant runs it again as long as every suspended pixel finished a sample (each such
    /// dispatch then makes progress), and `stuck` (a suspended pixel that finished none)
    /// moves the tile to the resumable variant, which restarts once more and then goes on
    /// from its records.
    pub fn resumed(self, stuck: bool) -> Work {
        if self.records {
            return Work {
                resume: Resume::Record,
                ..self
            };
        }
        Work {
            resume: Resume::Restart,
            records: stuck,
            ..self
        }
    }
}

/// The tiles of a `width` x `height` image under `plan`, row by row, each at its first
/// dispatch.
pub fn tiles(width: u32, height: u32, plan: &Plan) -> Vec<Work> {
    tiles_of(crate::Region::full(width, height), plan)
}

/// The tiles that cover `region` (of an image whose every pixel the shader addresses by its
/// place in the full image) under `plan`, row by row, each at its first dispatch.
pub fn tiles_of(region: crate::Region, plan: &Plan) -> Vec<Work> {
    let (right, bottom) = (
        region.x.saturating_add(region.width),
        region.y.saturating_add(region.height),
    );
    (region.y..bottom)
        .step_by(plan.tile_h.max(1) as usize)
        .flat_map(|y0| {
            (region.x..right)
                .step_by(plan.tile_w.max(1) as usize)
                .map(move |x0| Work {
                    x0,
                    y0,
                    w: plan.tile_w.min(right - x0),
                    h: plan.tile_h.min(bottom - y0),
                    resume: Resume::None,
                    records: false,
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::ShaderChoice;

    fn packed(width: u32, height: u32, samples: u32) -> Packed {
        let mut scene = crate::Scene::builtin("cornell").expect("cornell");
        (
            scene.render.width,
            scene.render.height,
            scene.render.samples,
        ) = (width, height, samples);
        super::super::layout::pack(&scene).expect("pack")
    }

    const LAVAPIPE: Adapter = Adapter {
        loop_cap: Some(65535),
        lanes: 8,
        max_binding: 1 << 31,
    };

    #[test]
    fn tiles_cover_every_pixel_once() {
        for (w, h, tw, th) in [
            (64, 64, 64, 64),
            (100, 37, 64, 8),
            (1, 1, 8, 8),
            (513, 7, 512, 1),
        ] {
            let plan = Plan {
                tile_w: tw,
                tile_h: th,
                ..plan(
                    &packed(w, h, 1),
                    &ShaderKey::for_scene(&packed(w, h, 1)),
                    &LAVAPIPE,
                    Overrides::default(),
                )
            };
            let mut seen = vec![0u32; (w * h) as usize];
            for t in tiles(w, h, &plan) {
                assert!(t.w >= 1 && t.w <= tw && t.h >= 1 && t.h <= th, "{t:?}");
                for y in t.y0..t.y0 + t.h {
                    for x in t.x0..t.x0 + t.w {
                        seen[(y * w + x) as usize] += 1;
                    }
                }
            }
            assert!(seen.iter().all(|&n| n == 1), "{w}x{h} in {tw}x{th}");
        }
    }

    #[test]
    fn tiles_of_a_region_cover_it_once_and_nothing_else() {
        let (w, h) = (100, 37);
        let p = packed(w, h, 1);
        let plan = Plan {
            tile_w: 16,
            tile_h: 8,
            ..plan(
                &p,
                &ShaderKey::for_scene(&p),
                &LAVAPIPE,
                Overrides::default(),
            )
        };
        let region = crate::Region {
            x: 7,
            y: 3,
            width: 41,
            height: 30,
        };
        let mut seen = vec![0u32; (w * h) as usize];
        for t in tiles_of(region, &plan) {
            for y in t.y0..t.y0 + t.h {
                for x in t.x0..t.x0 + t.w {
                    seen[(y * w + x) as usize] += 1;
                }
            }
        }
        for y in 0..h {
            for x in 0..w {
                let inside = (7..48).contains(&x) && (3..33).contains(&y);
                assert_eq!(seen[(y * w + x) as usize], inside as u32, "({x}, {y})");
            }
        }
    }

    #[test]
    fn tiles_shrink_to_a_small_binding_and_to_the_work_per_dispatch() {
        let p = packed(512, 512, 64);
        let key = ShaderKey::choose(&p, ShaderChoice::Specialised);
        let wide = plan(&p, &key, &LAVAPIPE, Overrides::default());
        let work = wide.tile_w as u64 * wide.tile_h as u64 * 64 * loops_per_sample(&p, &key);
        assert!(work <= 2 * WORK_PER_DISPATCH, "{wide:?}");
        let small = Adapter {
            max_binding: 48 * 100,
            ..LAVAPIPE
        };
        let narrow = plan(&p, &key, &small, Overrides::default());
        assert!(
            narrow.tile_w as u64 * narrow.tile_h as u64 * 48 <= 48 * 100,
            "{narrow:?}"
        );
        assert!(narrow.tile_w * narrow.tile_h < wide.tile_w * wide.tile_h);
    }

    #[test]
    fn the_budget_keeps_under_the_cap_and_above_the_least_that_progresses() {
        let p = packed(64, 64, 4);
        let key = ShaderKey::choose(&p, ShaderChoice::Specialised);
        let capped = plan(&p, &key, &LAVAPIPE, Overrides::default());
        assert_eq!(
            capped.budget,
            budget::lane_budget(&key, 65535, 8).max(budget::min_budget(&key, 4))
        );
        let uncapped = Adapter {
            loop_cap: None,
            ..LAVAPIPE
        };
        assert_eq!(
            plan(&p, &key, &uncapped, Overrides::default()).budget,
            budget::UNCAPPED_BUDGET
        );
        // A chosen budget: never above the cap's, never below the least that progresses.
        let tiny = Overrides {
            budget: Some(1),
            ..Overrides::default()
        };
        assert_eq!(
            plan(&p, &key, &LAVAPIPE, tiny).budget,
            budget::min_budget(&key, 4)
        );
        let huge = Overrides {
            budget: Some(u32::MAX),
            ..Overrides::default()
        };
        assert_eq!(plan(&p, &key, &LAVAPIPE, huge).budget, capped.budget);
        let unbounded = Overrides {
            unbounded: true,
            ..Overrides::default()
        };
        assert_eq!(plan(&p, &key, &LAVAPIPE, unbounded).budget, u32::MAX);
    }

    #[test]
    fn a_suspended_tile_restarts_while_it_progresses_then_goes_on_from_records() {
        let first = Work {
            x0: 8,
            y0: 16,
            w: 8,
            h: 4,
            resume: Resume::None,
            records: false,
        };
        // Every suspended pixel finished a sample: the variant without records restarts.
        let second = first.resumed(false);
        assert_eq!((second.resume, second.records), (Resume::Restart, false));
        assert_eq!(second.resumed(false), second);
        // One finished none: the resumable variant restarts, then reads its records.
        let third = second.resumed(true);
        assert_eq!((third.resume, third.records), (Resume::Restart, true));
        assert_eq!(
            (third.resumed(false).resume, third.resumed(true).resume),
            (Resume::Record, Resume::Record)
        );
        assert!(third.resumed(false).resumed(false).records);
        assert!(first.resumed(true).records);
        assert_eq!((second.x0, second.y0, second.w, second.h), (8, 16, 8, 4));
        assert_eq!(first.bytes(), 32 * 48);
    }
}
