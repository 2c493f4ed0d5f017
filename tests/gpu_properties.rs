//! Generated scenes past every count a limit of the GPU path is keyed on - objects of each
//! kind beyond the bake and BVH thresholds (0-200), 0-200 lights, 1-200 materials, depth 0-12,
//! fresnel on and off - rendered with every shader variant and compared with the CPU reference
//! in image and ray count. Both silent failures of issue 10 (rays lost under llvmpipe's loop
//! cap; baked shaders past 80 lights or materials) fail this test on the code before the fix.
//! Deterministic: a failing case prints its seed and counts, and runs again the same way.

use crate::common;

use common::rng::Rng;
use common::{generated_rays_agree, report, with_gpu, write_failure_images};
use glam::DVec3;
use whitted::Render;
use whitted::gpu::ShaderChoice;
use whitted::{Light, Material, MaterialId, MaterialKind, Scene, Shape};

/// How many of each a generated scene has.
#[derive(Clone, Copy, Debug)]
struct Counts {
    spheres: u64,
    planes: u64,
    triangles: u64,
    lights: u64,
    materials: u64,
    depth: u32,
    fresnel: bool,
    /// Every material fresnel glass, and 16 samples: the heavy ray trees that llvmpipe's loop
    /// limiter used to cut.
    heavy: bool,
}

/// The counts of case `seed`: each case pushes one or two counts past a limit (the bake
/// limit of 64 primitives, the BVH's 64, llvmpipe's 80 levels of nesting for lights and
/// materials, deep trees), the others kept small so that the CPU reference stays quick.
fn counts(seed: u64, r: &mut Rng) -> Counts {
    let small = |r: &mut Rng| r.range(0, 4);
    let mut c = Counts {
        spheres: small(r),
        planes: r.range(0, 2),
        triangles: small(r),
        lights: r.range(1, 3),
        materials: r.range(1, 4),
        depth: r.range(0, 3) as u32,
        fresnel: r.below(2) == 0,
        heavy: false,
    };
    match seed % 8 {
        0 => c.lights = r.range(81, 200),
        1 => {
            c.materials = r.range(80, 200);
            c.spheres = r.range(2, 12);
        }
        2 => c.spheres = r.range(65, 200),
        3 => c.triangles = r.range(65, 200),
        4 => c.planes = r.range(65, 200),
        5 => {
            c.depth = r.range(8, 12) as u32;
            c.fresnel = true;
            if seed % 16 == 5 {
                c.spheres = r.range(2, 6);
            } else {
                c.spheres = r.range(65, 90);
                c.heavy = true;
            }
        }
        6 => {
            c.depth = 12;
            c.spheres = r.range(4, 10);
            c.lights = r.range(20, 90);
        }
        _ => {
            c.spheres = r.range(20, 40);
            c.triangles = r.range(20, 40);
            c.planes = r.range(1, 3);
            c.lights = r.range(10, 40);
            c.materials = r.range(20, 90);
            c.depth = r.range(3, 8) as u32;
        }
    }
    c
}

fn generate(seed: u64) -> (Counts, Scene) {
    let mut r = Rng(0x9e37_79b9_7f4a_7c15 ^ seed.wrapping_mul(0x1234_5678_9abc_def1));
    let c = counts(seed, &mut r);
    let mut s = Scene::new();
    for i in 0..c.materials {
        let kind = match if c.heavy { 3 } else { r.below(4) } {
            0 | 1 => MaterialKind::Diffuse,
            2 => MaterialKind::Mirror,
            _ => MaterialKind::Refractive {
                ior: r.between(1.1, 2.0),
                fresnel: c.fresnel,
            },
        };
        let mut m = Material::new(&format!("m{i}"), kind);
        m.color = DVec3::new(r.unit(), r.unit(), r.unit());
        m.ambient = r.between(0.0, 0.3);
        m.diffuse = r.between(0.2, 0.9);
        m.specular = r.between(0.0, 0.6);
        m.shininess = r.between(1.0, 100.0);
        m.tint = DVec3::splat(r.between(0.5, 1.0));
        s.add_material(m);
    }
    // Every case shades through a material past the 80th when it has that many.
    let pick = |r: &mut Rng| MaterialId(r.below(c.materials) as usize);
    for _ in 0..c.spheres {
        let m = pick(&mut r);
        s.add_object(
            Shape::Sphere {
                center: r.point(1.5),
                radius: r.between(0.05, 0.5),
            },
            m,
        );
    }
    for i in 0..c.planes {
        let m = pick(&mut r);
        // Mostly behind and below the scene, a few at random.
        let (point, normal) = if i < 2 {
            (DVec3::new(0.0, -2.0 - i as f64, 0.0), DVec3::Y)
        } else {
            (
                r.point(4.0) - DVec3::new(0.0, 0.0, 6.0),
                r.point(1.0) + DVec3::Z,
            )
        };
        s.add_object(Shape::Plane { point, normal }, m);
    }
    for _ in 0..c.triangles {
        let m = pick(&mut r);
        let a = r.point(1.8);
        s.add_object(
            Shape::Triangle {
                vertices: [a, a + r.point(0.6), a + r.point(0.6)],
            },
            m,
        );
    }
    for i in 0..c.lights {
        let mut l = Light::new(r.point(2.5) + DVec3::new(0.0, 1.0, 2.0));
        // With many lights most are dim, so that the image stays in range; light 0 is bright.
        l.intensity = if i == 0 {
            1.0
        } else {
            r.between(0.0, 2.0 / c.lights as f64)
        };
        s.add_light(l);
    }
    s.camera.position = DVec3::new(0.0, 0.5, 5.0);
    s.camera.look_at = DVec3::ZERO;
    s.render.width = 16;
    s.render.height = 12;
    s.render.samples = if c.heavy { 16 } else { 1 + (seed % 3) as u32 };
    s.render.max_depth = c.depth;
    (c, s)
}

/// The bounds, measured on lavapipe (llvmpipe LLVM 15.0.6, 256 bits, Mesa 22.3.6) on these 16
/// cases and once on seeds 16-63 as well: at most 1 of the 192 pixels over 1/255 and 1 over
/// 0.1. Ray counts differ where f32 and f64 send one deep ray of a tree to different sides of
/// a silhouette: it hits or misses, and a hit brings its shadow rays, one per light (seed 22:
/// 169 rays of 47,745 apart, 0 pixels over 1/255, with 84 lights; seed 63: 55 rays, 33 lights);
/// and in the cloud of 74 fresnel glass spheres (seed 13) f32 misses 0.055% of the rays f64
/// finds. Every variant (baked, flat and BVH) traces the same count, and so did the previous
/// renderer's storage-buffer variant. So the bound is 0.1% or three such flips, whichever is
/// more. The old failures were far outside: rays -50% and 86% of the pixels off on the glass
/// cloud; past 80 lights or materials up to 86% of the pixels off.
const MAX_OVER_1_255: usize = 2;
const MAX_OVER_0_1: usize = 1;

#[test]
fn generated_scenes_past_every_limit_match_the_reference_on_every_variant() {
    with_gpu("gpu_properties", |gpu| {
        let mut failures = Vec::new();
        for seed in 0..16u64 {
            let (c, s) = generate(seed);
            assert!(s.validate().is_ok(), "seed {seed}: {c:?}");
            let Render {
                image: expected,
                stats: cpu,
            } = whitted::cpu::render(&s).unwrap();
            let primitives = c.spheres + c.planes + c.triangles;
            let mut choices = vec![ShaderChoice::Auto, ShaderChoice::Specialised];
            // Baking compiles the scene in: past 100 primitives the compile takes seconds.
            if primitives <= 100 {
                choices.push(ShaderChoice::Baked);
            }
            if seed % 4 == 0 {
                choices.push(ShaderChoice::Generic);
            }
            for choice in choices {
                let name = format!("seed{seed}_{choice:?}");
                let Render {
                    image: actual,
                    stats: g,
                } = match gpu
                    .run(&whitted::Request::new(&s).shader(choice))
                    .map(|r| r.render)
                {
                    Ok(r) => r,
                    Err(e) => {
                        failures.push(format!("{name} {c:?}: {e}"));
                        continue;
                    }
                };
                let d = whitted::metrics::difference(&expected, &actual).unwrap();
                report(&name, &d);
                let ray_diff = (g.rays as f64 - cpu.rays as f64) / cpu.rays.max(1) as f64;
                eprintln!(
                    "{name}: {c:?} rays cpu {} gpu {} ({:+.4}%)",
                    cpu.rays,
                    g.rays,
                    100.0 * ray_diff
                );
                if d.over_1_255 > MAX_OVER_1_255
                    || d.over_0_1 > MAX_OVER_0_1
                    || !generated_rays_agree(cpu.rays, g.rays, c.lights)
                    || d.non_finite_b > d.non_finite_a
                {
                    let paths = write_failure_images(&name, &expected, &actual);
                    failures.push(format!(
                        "{name} {c:?}: {} of {} px over 1/255, {} over 0.1, rays cpu {} gpu {}; \
                         {paths:?}",
                        d.over_1_255, d.pixels, d.over_0_1, cpu.rays, g.rays
                    ));
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    });
}

#[test]
fn the_generated_cases_reach_past_every_limit() {
    // The cases do what the test says they do (no GPU needed): past 64 primitives of each
    // kind, past 80 lights and materials, depth 12, fresnel.
    let all: Vec<Counts> = (0..16).map(|seed| generate(seed).0).collect();
    assert!(all.iter().any(|c| c.spheres > 64));
    assert!(all.iter().any(|c| c.planes > 64));
    assert!(all.iter().any(|c| c.triangles > 64));
    assert!(all.iter().any(|c| c.lights > 80));
    assert!(all.iter().any(|c| c.materials > 80));
    assert!(all.iter().any(|c| c.depth == 12));
    assert!(all.iter().any(|c| c.depth >= 8 && c.fresnel));
    assert!(all.iter().any(|c| c.heavy && c.spheres > 64));
    assert!(all.iter().any(|c| c.lights == 1 || c.materials == 1));
}
