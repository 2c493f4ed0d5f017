//! Adaptive supersampling (src/adaptive.rs) on both backends: on every parity scene the GPU's
//! image within the parity bounds and its split decisions the CPU's but for a measured few,
//! with negative controls; regions, loop budgets and shader variants bit for bit.
//!
//! Without an adapter these tests fail; WHITTED_SKIP_GPU=1 reports them as skipped.

use crate::common;

use common::{Bounds, assert_rays_agree, report, scene, verdict_within, with_gpu};
use whitted::adaptive::Outcome;
use whitted::gpu::ShaderChoice;
use whitted::{Backend, GpuRenderer, Region, Render, Scene};

fn adaptive(mut s: Scene, threshold: f64, depth: u32) -> Scene {
    s.render.adaptive = threshold;
    s.render.adaptive_depth = depth;
    s
}

fn cornell(size: u32) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    (s.render.width, s.render.height) = (size, size);
    s
}

fn outcome(backend: Backend, s: &Scene, region: Region) -> (Render, Outcome) {
    let (r, o) = backend
        .run(&whitted::Request::new(s).region(region))
        .map(|r| (r.render, r.outcome))
        .unwrap();
    (r, o.expect("an adaptive render has an outcome"))
}

fn both(gpu: &GpuRenderer, s: &Scene) -> ((Render, Outcome), (Render, Outcome)) {
    let full = Region::full(s.render.width, s.render.height);
    let cpu = outcome(Backend::Cpu, s, full);
    let g = outcome(Backend::Gpu(gpu, ShaderChoice::Auto), s, full);
    (cpu, g)
}

/// A parity scene at `threshold` and `depth`, with the bounds of its image and of the pixels
/// the backends may split differently. Measured on llvmpipe (Mesa 22.3 and 25.0), in brackets:
/// pixels over 1/255, over 0.1, the largest error; pixels split differently.
struct Case {
    name: &'static str,
    scene: Scene,
    bounds: Bounds,
    split_differently: usize,
}

fn cases() -> Vec<Case> {
    let p = |f: &str| scene(&format!("parity/{f}.toml"));
    let px = 96 * 96;
    let case = |name, scene, bounds, split_differently| Case {
        name,
        scene,
        bounds,
        split_differently,
    };
    vec![
        // [12, 0, 0.0080; 16]: the glass sphere's silhouette, and corners whose f32 and f64
        // values round to neighbouring 8-bit codes.
        case(
            "cornell_256",
            adaptive(cornell(256), 1.0 / 255.0, 3),
            Bounds::at_most(256 * 256, 16, 0, 0.02),
            24,
        ),
        // [1, 0, 0.0075; 5]
        case(
            "fresnel",
            adaptive(p("fresnel"), 1.0 / 255.0, 3),
            Bounds::at_most(px, 2, 0, 0.02),
            10,
        ),
        // [6, 0, 0.0070; 7]
        case(
            "glass_in_out",
            adaptive(p("glass_in_out"), 1.0 / 64.0, 3),
            Bounds::at_most(px, 8, 0, 0.02),
            12,
        ),
        // [0, 0, 0.0017; 19]: the corners along a chain of mirrors.
        case(
            "mirror_chain",
            adaptive(p("mirror_chain"), 1.0 / 64.0, 3),
            Bounds::at_most(px, 0, 0, 0.005),
            28,
        ),
        // [2, 0, 0.0092; 4]
        case(
            "total_internal",
            adaptive(p("total_internal"), 1.0 / 255.0, 2),
            Bounds::at_most(px, 3, 0, 0.02),
            8,
        ),
        // No ties at the threshold: [0, 0, 0.00001; 0] and [2, 0, 0.0060; 0].
        case(
            "triangles_planes",
            adaptive(p("triangles_planes"), 1.0 / 255.0, 3),
            Bounds::EXACT,
            0,
        ),
        case(
            "supersampled",
            adaptive(p("supersampled"), 1.0 / 255.0, 3),
            Bounds::at_most(64 * 64, 3, 0, 0.01),
            0,
        ),
    ]
}

#[test]
fn adaptive_renders_agree_on_every_parity_scene() {
    with_gpu("adaptive_parity", |gpu| {
        let mut failures = Vec::new();
        for c in cases() {
            let ((cpu, co), (g, go)) = both(gpu, &c.scene);
            let d = whitted::metrics::difference(&cpu.image, &g.image).unwrap();
            report(c.name, &d);
            assert_rays_agree(c.name, cpu.stats.rays, g.stats.rays);
            let apart = co.split_differently(&go);
            eprintln!(
                "{}: split differently {apart} of {} (split: cpu {}, gpu {}), camera samples \
                 cpu {} gpu {}",
                c.name,
                co.masks.len(),
                co.split_pixels(),
                go.split_pixels(),
                co.samples,
                go.samples
            );
            assert!(co.split_pixels() > 0, "{}: nothing was split", c.name);
            if let Err(why) = verdict_within(&d, &c.bounds) {
                failures.push(format!("{}: {why}", c.name));
            }
            if apart > c.split_differently {
                failures.push(format!(
                    "{}: {apart} pixels split differently (at most {})",
                    c.name, c.split_differently
                ));
            }
        }
        assert!(failures.is_empty(), "{failures:#?}");
    });
}

#[test]
fn negative_controls_a_brighter_light_and_another_threshold_are_seen() {
    with_gpu("adaptive_negative_control", |gpu| {
        let s = adaptive(cornell(96), 1.0 / 64.0, 2);
        let mut bright = s.clone();
        bright.lights[0].intensity *= 1.05;
        let full = Region::full(96, 96);
        let (cpu, co) = outcome(Backend::Cpu, &s, full);
        let (g, go) = outcome(Backend::Gpu(gpu, ShaderChoice::Auto), &bright, full);
        let d = whitted::metrics::difference(&cpu.image, &g.image).unwrap();
        report("adaptive_brighter", &d);
        assert!(
            verdict_within(&d, &Bounds::DEFAULT).is_err(),
            "a 5% brighter light passed the parity check"
        );
        // The same image at another threshold: decisions that differ are counted.
        let (_, coarse) = outcome(
            Backend::Gpu(gpu, ShaderChoice::Auto),
            &adaptive(s.clone(), 1.0 / 16.0, 2),
            full,
        );
        assert!(
            co.split_differently(&coarse) > 100,
            "{}",
            co.split_differently(&coarse)
        );
        assert!(
            co.split_differently(&go) > 0,
            "a brighter light splits the same pixels"
        );
    });
}

/// The image's bits, pixel by pixel.
fn bits(r: &Render) -> Vec<[u32; 3]> {
    r.image.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

#[test]
fn adaptive_regions_budgets_and_variants_are_bit_for_bit() {
    with_gpu("adaptive_bit_for_bit", |gpu| {
        let s = adaptive(scene("parity/fresnel.toml"), 1.0 / 64.0, 3);
        let (w, h) = (s.render.width, s.render.height);
        let full = Region::full(w, h);
        let gpu_of = |g: &GpuRenderer, choice, region| outcome(Backend::Gpu(g, choice), &s, region);
        let (whole, whole_o) = gpu_of(gpu, ShaderChoice::Auto, full);
        // Four regions, of odd sizes, put together.
        let (cx, cy) = (37, 53);
        let parts = [
            Region {
                x: 0,
                y: 0,
                width: cx,
                height: cy,
            },
            Region {
                x: cx,
                y: 0,
                width: w - cx,
                height: cy,
            },
            Region {
                x: 0,
                y: cy,
                width: cx,
                height: h - cy,
            },
            Region {
                x: cx,
                y: cy,
                width: w - cx,
                height: h - cy,
            },
        ];
        for (i, region) in parts.into_iter().enumerate() {
            for (name, backend) in [("gpu", true), ("cpu", false)] {
                let (r, o) = if backend {
                    gpu_of(gpu, ShaderChoice::Auto, region)
                } else {
                    outcome(Backend::Cpu, &s, region)
                };
                let reference = if backend {
                    (whole.clone(), whole_o.clone())
                } else {
                    outcome(Backend::Cpu, &s, full)
                };
                for y in 0..region.height {
                    for x in 0..region.width {
                        let (fx, fy) = (region.x + x, region.y + y);
                        let a = r.image.get(x, y).map(f32::to_bits);
                        let b = reference.0.image.get(fx, fy).map(f32::to_bits);
                        assert_eq!(a, b, "{name} region {i}: pixel ({fx}, {fy})");
                        let m = o.masks[(y * region.width + x) as usize];
                        assert_eq!(m, reference.1.masks[(fy * w + fx) as usize]);
                    }
                }
            }
        }
        // A loop budget that suspends every sample many times, and the other variants.
        let tiny = gpu.fresh().unwrap().with_loop_budget(1);
        let (resumed, _) = gpu_of(&tiny, ShaderChoice::Auto, full);
        assert!(
            resumed.stats.dispatches > whole.stats.dispatches,
            "nothing was resumed"
        );
        assert_eq!(bits(&resumed), bits(&whole), "resumed");
        assert_eq!(resumed.stats.rays, whole.stats.rays);
        for choice in [
            ShaderChoice::Generic,
            ShaderChoice::Specialised,
            ShaderChoice::Baked,
        ] {
            let (r, _) = gpu_of(gpu, choice, full);
            assert_eq!(bits(&r), bits(&whole), "{choice:?}");
            assert_eq!(r.stats.rays, whole.stats.rays, "{choice:?}");
        }
    });
}

#[test]
fn adaptive_off_renders_as_before_whatever_its_depth() {
    with_gpu("adaptive_off", |gpu| {
        let s = cornell(64);
        let mut deep = s.clone();
        deep.render.adaptive_depth = 4;
        for backend in [Backend::Cpu, Backend::Gpu(gpu, ShaderChoice::Auto)] {
            let (a, none) = backend
                .run(&whitted::Request::new(&s).region(Region::full(64, 64)))
                .map(|r| (r.render, r.outcome))
                .unwrap();
            let b = backend.render(&deep, &|_, _| {}).unwrap();
            assert!(none.is_none() && a.stats.adaptive.is_none());
            assert_eq!(bits(&a), bits(&b));
            assert_eq!(a.stats.rays, b.stats.rays);
        }
    });
}

#[test]
fn a_render_id_names_the_adaptive_settings_only_when_they_are_on() {
    let mut s = whitted::Scene::builtin("cornell").unwrap();
    let off = whitted::render_id(&s, "cpu");
    assert!(!format!("{:?}", s.render).contains("adaptive"));
    // A depth without adaptive sampling changes no pixel, nor the id (tiles of versions
    // before adaptive sampling existed stitch with these).
    s.render.adaptive_depth = 3;
    assert_eq!(whitted::render_id(&s, "cpu"), off);
    s.render.adaptive = 1.0 / 64.0;
    let on = whitted::render_id(&s, "cpu");
    assert_ne!(on, off);
    s.render.adaptive_depth = 2;
    assert_ne!(whitted::render_id(&s, "cpu"), on);
}
