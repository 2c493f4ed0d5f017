//! GPU against the CPU reference on lavapipe (or whatever adapter wgpu picks): the built-in
//! Cornell box and small scenes that cover each feature, a negative control that proves the
//! comparison can fail, and the sample positions bit for bit.
//!
//! Without an adapter these tests fail; WHITTED_SKIP_GPU=1 reports them as skipped.

use crate::common;

use common::{
    Bounds, assert_parity_within, assert_rays_agree, parity_verdict, render_both, report, scene,
    verdict_within, with_gpu,
};
use whitted::Render;
use whitted::{Image, Scene, Shape};

fn cornell(size: u32) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = size;
    s.render.height = size;
    s
}

// The bounds of each scene (tests/common, Bounds), from what llvmpipe measured; in brackets
// the measured pixels over 1/255, over 0.1 and the largest error. The box's corner edges run
// through pixel centres at every size (a square image, a symmetric camera); since the tie
// rule they are not among the flips.

/// The Cornell box at 256x256 with max_depth 2 or more [2, 1, 0.335]: one pixel where the
/// glass sphere's silhouette flips, and its neighbour.
fn cornell_256_bounds() -> Bounds {
    common::suite_bounds("cornell_256")
}

/// The fresnel trees of parity/fresnel.toml, 96x96 [7, 0, 0.0269]: deep fresnel weights that
/// f32 and f64 sum differently.
fn fresnel_bounds() -> Bounds {
    common::suite_bounds("fresnel")
}

#[test]
fn cornell_box_256() {
    with_gpu("cornell_box_256", |gpu| {
        common::assert_suite(gpu, "cornell_256");
    });
}

#[test]
fn mirror_chain() {
    with_gpu("mirror_chain", |gpu| {
        // [1, 0, 0.0256]: one pixel at the end of a chain of mirrors.
        common::assert_suite(gpu, "mirror_chain");
    });
}

#[test]
fn refraction_into_and_out_of_spheres_and_boxes() {
    with_gpu("glass_in_out", |gpu| {
        common::assert_suite(gpu, "glass_in_out");
    });
}

#[test]
fn total_internal_reflection() {
    with_gpu("total_internal", |gpu| {
        common::assert_suite(gpu, "total_internal");
    });
}

#[test]
fn fresnel_ray_trees() {
    with_gpu("fresnel", |gpu| {
        common::assert_suite(gpu, "fresnel");
    });
}

#[test]
fn triangles_and_planes() {
    with_gpu("triangles_planes", |gpu| {
        common::assert_suite(gpu, "triangles_planes");
    });
}

#[test]
fn supersampling() {
    with_gpu("supersampled", |gpu| {
        common::assert_suite(gpu, "supersampled");
    });
}

#[test]
fn every_depth_and_an_empty_scene() {
    with_gpu("depths", |gpu| {
        // Depth 0 and 1 see no glass silhouette flip [0, 0, 0.00024].
        // Depths 0, 1 and 64 are scenes of the built-in suite; depth 2 is held to the box's.
        for depth in [0, 1, 64] {
            common::assert_suite(gpu, &format!("cornell_depth_{depth}"));
        }
        let mut s = cornell(256);
        s.render.max_depth = 2;
        assert_parity_within(gpu, "cornell_depth_2", &s, cornell_256_bounds());
        let mut empty = Scene::from_toml_str(
            "[camera]\n[render]\nbackground = [0.2, 0.4, 0.6]\n",
            "empty",
        )
        .unwrap();
        empty.render.width = 16;
        empty.render.height = 16;
        let Render { image, stats } = gpu.render(&empty).unwrap();
        assert!(image.pixels.iter().all(|p| *p == [0.2, 0.4, 0.6]));
        assert_eq!(stats.rays, 256);
    });
}

/// The negative control: the comparison must fail against a scene whose mirror sphere moved
/// by 5% of its radius (0.02 units), or a passing parity test would prove nothing.
#[test]
fn negative_control_a_sphere_moved_by_five_percent_of_its_radius_fails() {
    with_gpu("negative_control", |gpu| {
        let reference = cornell(256);
        let mut moved = reference.clone();
        let mut n = 0;
        for o in &mut moved.objects {
            if let Shape::Sphere { center, radius } = &mut o.shape
                && center.x < 0.0
            {
                center.x += 0.05 * *radius;
                n += 1;
            }
        }
        assert_eq!(n, 1);
        let Render {
            image: expected, ..
        } = whitted::cpu::render(&reference).unwrap();
        let Render { image: actual, .. } = gpu.render(&moved).unwrap();
        let d = whitted::metrics::difference(&expected, &actual).unwrap();
        report("negative_control", &d);
        assert!(
            parity_verdict(&d).is_err(),
            "the parity check passed an image with a moved sphere"
        );
        // And the unmoved scene passes the same check on the same renderer.
        let (_, _, same, _) = render_both(gpu, &reference);
        assert!(parity_verdict(&same).is_ok());
        // The bounds that hold a scene at 0 see a light 2% brighter (0.01 on a lit wall).
        let mut exact = cornell(64);
        exact.render.max_depth = 1;
        let (_, _, held, _) = render_both(gpu, &exact);
        assert!(verdict_within(&held, &Bounds::EXACT).is_ok(), "{held:?}");
        let mut brighter = exact.clone();
        brighter.lights[0].intensity *= 1.02;
        let Render { image: a, .. } = whitted::cpu::render(&exact).unwrap();
        let Render { image: b, .. } = gpu.render(&brighter).unwrap();
        let d = whitted::metrics::difference(&a, &b).unwrap();
        assert!(verdict_within(&d, &Bounds::EXACT).is_err(), "{d:?}");
    });
}

#[test]
fn sample_positions_match_the_cpu_bit_for_bit() {
    with_gpu("sample_positions", |gpu| {
        let pixels: Vec<u32> = (0..64)
            .map(|i| i * 7919 + 13)
            .chain([0, u32::MAX])
            .collect();
        for samples in [1u32, 2, 3, 4, 7, 16, 64, 100, 4096] {
            let pixels = if samples > 100 {
                &pixels[..4]
            } else {
                &pixels[..]
            };
            let gpu_offsets = gpu.sample_offsets(pixels, samples).unwrap();
            let mut i = 0;
            for &p in pixels {
                for s in 0..samples {
                    let (cx, cy) = whitted::sample::sample_offset(p, s, samples);
                    let (gx, gy) = gpu_offsets[i];
                    assert_eq!(
                        (cx.to_bits(), cy.to_bits()),
                        (gx.to_bits(), gy.to_bits()),
                        "pixel {p} sample {s}/{samples}: cpu ({cx}, {cy}) gpu ({gx}, {gy})"
                    );
                    i += 1;
                }
            }
            assert_eq!(i, gpu_offsets.len());
        }
    });
}

#[test]
fn tiles_and_sample_chunks_cover_the_image_exactly_once() {
    with_gpu("tiles", |gpu| {
        // Many samples make small tiles; the last tile of this image is a partial one.
        use whitted::gpu::ShaderChoice;
        let mut s = cornell(400);
        s.render.height = 23;
        s.render.samples = 300;
        s.render.max_depth = 1;
        let plan = gpu.plan(&s, ShaderChoice::Specialised).unwrap();
        assert!(plan.tile_h < 23 && 23 % plan.tile_h != 0, "{plan:?}");
        let (cpu, g) = common::render_pair(gpu, &s, ShaderChoice::Specialised);
        let (expected, cpu_stats, actual, gpu_stats) = (cpu.image, cpu.stats, g.image, g.stats);
        let d = whitted::metrics::difference(&expected, &actual).unwrap();
        report("tiles_300spp", &d);
        assert!(d.max_abs < 1e-3, "{d:?}");
        // Every camera sample traced once: ray counts agree up to shadow-edge flips.
        let diff = cpu_stats.rays.abs_diff(gpu_stats.rays);
        assert!(
            diff * 10_000 < cpu_stats.rays,
            "{cpu_stats:?} vs {gpu_stats:?}"
        );
    });
}

/// llvmpipe silently ends shader loops after 65535 iterations per SIMD vector; before the
/// renderer split samples across dispatches, this image came out 30-60% too dark.
#[test]
fn llvmpipe_loop_cap_does_not_darken_many_sample_renders() {
    with_gpu("loop_cap", |gpu| {
        let mut s = cornell(16);
        s.render.samples = 2048;
        s.render.max_depth = 1;
        let (cpu, g) = common::render_pair(gpu, &s, Default::default());
        let (expected, cpu_stats, actual, gpu_stats) = (cpu.image, cpu.stats, g.image, g.stats);
        let d = whitted::metrics::difference(&expected, &actual).unwrap();
        report("loop_cap_2048spp", &d);
        assert!(d.max_abs < 1e-3, "{d:?}");
        assert_rays_agree("loop_cap_2048spp", cpu_stats.rays, gpu_stats.rays);

        // A fresnel ray tree deep enough that pixels suspend and resume.
        let mut deep = scene("parity/fresnel.toml");
        deep.render.width = 24;
        deep.render.height = 24;
        deep.render.samples = 64;
        deep.render.max_depth = 12;
        assert_parity_within(gpu, "fresnel_depth_12", &deep, Bounds::EXACT);
        assert_resumed(gpu, "fresnel_depth_12", &deep);
    });
}

/// Asserts that on an adapter with a loop cap, rendering `s` took more dispatches than it has
/// tiles: some pixels ran out of budget, suspended and were resumed.
fn assert_resumed(gpu: &whitted::GpuRenderer, name: &str, s: &Scene) {
    if gpu.loop_cap().is_none() {
        return;
    }
    let plan = gpu.plan(s, Default::default()).unwrap();
    let tiles =
        s.render.width.div_ceil(plan.tile_w) as u64 * s.render.height.div_ceil(plan.tile_h) as u64;
    let Render { stats, .. } = gpu.render(s).unwrap();
    eprintln!("{name}: {tiles} tiles, {} dispatches", stats.dispatches);
    assert!(
        stats.dispatches > tiles,
        "{name}: {} dispatches for {tiles} tiles",
        stats.dispatches
    );
}

/// A sample far heavier than the loop cap (5000 planes, which stay out of the BVH, and 8
/// lights: about 45,000 loop iterations per camera ray) renders, suspended and resumed as
/// often as it takes; it used to be refused.
#[test]
fn a_sample_heavier_than_the_loop_cap_renders() {
    with_gpu("heavy_sample", |gpu| {
        let mut s = Scene::new();
        s.render.width = 8;
        s.render.height = 8;
        let m = s.add_material(whitted::Material::new("m", whitted::MaterialKind::Diffuse));
        for i in 0..5000 {
            s.add_object(
                Shape::Plane {
                    point: glam::DVec3::new(0.0, 0.0, -2.0 - i as f64 * 1e-3),
                    normal: glam::DVec3::Z,
                },
                m,
            );
        }
        for i in 0..8 {
            s.add_light(whitted::Light::new(glam::DVec3::new(i as f64, 2.0, 2.0)));
        }
        assert_parity_within(gpu, "heavy_sample", &s, Bounds::EXACT);
        assert_resumed(gpu, "heavy_sample", &s);
    });
}

#[test]
fn every_shader_variant_matches_the_reference() {
    with_gpu("shader_variants", |gpu| {
        use whitted::gpu::ShaderChoice;
        for (name, s, bounds) in [
            ("cornell", cornell(128), Bounds::EXACT),
            ("fresnel", scene("parity/fresnel.toml"), fresnel_bounds()),
            (
                "glass_in_out",
                scene("parity/glass_in_out.toml"),
                Bounds::EXACT,
            ),
        ] {
            let Render {
                image: expected,
                stats: cpu_stats,
            } = whitted::cpu::render(&s).unwrap();
            let mut images = Vec::new();
            for choice in [
                ShaderChoice::Generic,
                ShaderChoice::Specialised,
                ShaderChoice::Baked,
            ] {
                let Render {
                    image: actual,
                    stats,
                } = gpu
                    .run(&whitted::Request::new(&s).shader(choice))
                    .map(|r| r.render)
                    .unwrap();
                images.push((choice, actual.clone(), stats.rays));
                let d = whitted::metrics::difference(&expected, &actual).unwrap();
                report(&format!("{name} {choice:?}"), &d);
                assert!(
                    verdict_within(&d, &bounds).is_ok(),
                    "{name} {choice:?}: {d:?}"
                );
                let diff = cpu_stats.rays.abs_diff(stats.rays);
                assert!(
                    diff * 1000 <= cpu_stats.rays,
                    "{name} {choice:?}: rays {cpu_stats:?} vs {stats:?}"
                );
            }
            // The variants against each other, directly: the same rays with the same
            // arithmetic give the same bits (measured on llvmpipe: 0 pixels differ).
            let (_, first, first_rays) = &images[0];
            for (choice, image, rays) in &images[1..] {
                assert_eq!(differing(first, image), 0, "{name}: Generic vs {choice:?}");
                assert_eq!(first_rays, rays, "{name}: Generic vs {choice:?}");
            }
            // Negative control: the comparison sees a light 0.1% brighter.
            let mut brighter = s.clone();
            brighter.lights[0].intensity *= 1.001;
            let Render { image: other, .. } = gpu
                .run(&whitted::Request::new(&brighter).shader(ShaderChoice::Baked))
                .map(|r| r.render)
                .unwrap();
            assert!(differing(first, &other) > 0, "{name}: a brighter light");
        }
    });
}

/// Pixels of `a` and `b` that are not bit-identical.
fn differing(a: &Image, b: &Image) -> usize {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(x, y)| x != y)
        .count()
}

/// `[render] min_weight` (adaptive tree depth) cuts the same rays on both backends, and above
/// every weight a path can have, the image is the max_depth-0 image.
#[test]
fn min_weight_cuts_the_same_rays_on_both_backends() {
    with_gpu("min_weight", |gpu| {
        let mut s = scene("parity/fresnel.toml");
        let Render { stats: all, .. } = whitted::cpu::render(&s).unwrap();
        s.render.min_weight = 1.0 / 255.0;
        assert_parity_within(gpu, "min_weight_1_255", &s, fresnel_bounds());
        let Render { stats: cpu, .. } = whitted::cpu::render(&s).unwrap();
        // It cut rays (a third of them here), and not all secondary rays.
        assert!(cpu.rays * 10 < all.rays * 9, "{} of {}", cpu.rays, all.rays);
        let mut flat = s.clone();
        flat.render.max_depth = 0;
        assert!(cpu.rays > whitted::cpu::render(&flat).unwrap().stats.rays);

        // Mirrors with a tint of 0.5 (the single-slot stack of shaders without fresnel): at
        // 0.1 the fourth reflection (weight 0.0625) is cut, the third (0.125) traced.
        let mut m = scene("parity/mirror_chain.toml");
        for mat in &mut m.materials {
            mat.tint = glam::DVec3::splat(0.5);
        }
        let Render { stats: uncut, .. } = whitted::cpu::render(&m).unwrap();
        m.render.min_weight = 0.1;
        assert_parity_within(gpu, "min_weight_mirrors", &m, Bounds::EXACT);
        let Render { stats: cpu_m, .. } = whitted::cpu::render(&m).unwrap();
        assert!(cpu_m.rays < uncut.rays, "{} of {}", cpu_m.rays, uncut.rays);
        // Above every weight (tints are at most 1): no secondary ray, as at depth 0.
        s.render.min_weight = 1.5;
        let mut flat = s.clone();
        flat.render.min_weight = 0.0;
        flat.render.max_depth = 0;
        for (name, a, b) in [
            (
                "cpu",
                whitted::cpu::render(&s).unwrap(),
                whitted::cpu::render(&flat).unwrap(),
            ),
            ("gpu", gpu.render(&s).unwrap(), gpu.render(&flat).unwrap()),
        ] {
            assert_eq!(a.stats.rays, b.stats.rays, "{name}");
            assert!(
                a.image.pixels == b.image.pixels,
                "{name}: not the depth-0 image"
            );
        }
    });
}
