//! Generated small scenes full of exact ties: boxes of quads seen along their axis (corner
//! edges through pixel centres at even and odd sizes), cubes and spheres resting on their
//! floors (concave edges and contact points), a wall doubled by a coincident quad of another
//! material, near the origin and moved by 1e3 or 1e5; rendered on the GPU (the automatic
//! shader: baked up to 64 primitives, with the specialised one besides, and past that through
//! a BVH; every sixth case also with the generic one) and compared with the CPU reference within the default parity bounds (tests/common,
//! Bounds), in image and ray count. Measured: 0 pixels over 1/255 in all 24 cases; on the code
//! before the tie rule (8e7a691) 9 of them fail, up to 13% of the pixels over 1/255.
//! Deterministic: a failing case prints its seed. WHITTED_SKIP_GPU=1 skips it (and says so).

use crate::common;

use common::rng::Rng;
use common::{
    Bounds, generated_rays_agree, report, verdict_within, with_gpu, write_failure_images,
};
use glam::DVec3;
use whitted::gpu::ShaderChoice;
use whitted::{Light, Material, MaterialId, Scene, Shape};

/// What a generated case holds, for the failure message and the coverage test.
#[derive(Clone, Copy, Debug, Default)]
struct Case {
    size: u32,
    square_box: bool,
    cubes: u32,
    spheres: u32,
    doubled_wall: bool,
    moved: f64,
    mirror_walls: u32,
    /// The floor made of this many quads a side (past 64 triangles at 6: a BVH).
    floor_split: u32,
    primitives: usize,
}

fn generate(seed: u64) -> (Case, Scene) {
    let mut r = Rng(0x5851_f42d_4c95_7f2d ^ seed.wrapping_mul(0x2545_f491_4f6c_dd1d));
    let mut c = Case {
        size: r.range(16, 41) as u32,
        square_box: r.below(3) > 0,
        cubes: r.range(0, 2) as u32,
        spheres: r.range(0, 3) as u32,
        doubled_wall: r.below(2) == 0,
        moved: [0.0, 1e3, 1e5][r.below(3) as usize],
        floor_split: [1, 1, 3, 6][r.below(4) as usize],
        ..Case::default()
    };
    let mut s = Scene::new();
    let palette: Vec<MaterialId> = (0..4)
        .map(|i| {
            let color = DVec3::new(
                r.between(0.2, 0.9),
                r.between(0.2, 0.9),
                r.between(0.2, 0.9),
            );
            let mut m = Material::diffuse(&format!("d{i}"), color);
            m.specular = r.between(0.0, 0.4);
            m.shininess = r.between(2.0, 60.0);
            s.add_material(m)
        })
        .collect();
    let mirror = s.add_material(Material::mirror("mirror", DVec3::splat(0.8)));
    let glass = s.add_material(Material::refractive("glass", 1.5, true));
    let diffuse = |r: &mut Rng| palette[r.below(palette.len() as u64) as usize];
    // The box [-a, a] x [-b, b] x [-d, d], open at the front (+z), its walls in random order.
    let a = r.between(0.8, 2.0);
    let b = if c.square_box { a } else { r.between(0.8, 2.0) };
    let d = r.between(0.8, 2.0);
    let mut walls = [
        (
            DVec3::new(-a, -b, -d),
            DVec3::X * 2.0 * a,
            DVec3::Z * 2.0 * d,
        ),
        (
            DVec3::new(-a, b, -d),
            DVec3::X * 2.0 * a,
            DVec3::Z * 2.0 * d,
        ),
        (
            DVec3::new(-a, -b, -d),
            DVec3::X * 2.0 * a,
            DVec3::Y * 2.0 * b,
        ),
        (
            DVec3::new(-a, -b, -d),
            DVec3::Z * 2.0 * d,
            DVec3::Y * 2.0 * b,
        ),
        (
            DVec3::new(a, -b, -d),
            DVec3::Z * 2.0 * d,
            DVec3::Y * 2.0 * b,
        ),
    ];
    for i in (1..walls.len()).rev() {
        walls.swap(i, r.below(i as u64 + 1) as usize);
    }
    for (i, &(corner, u, v)) in walls.iter().enumerate() {
        let m = if i == 0 && r.below(3) == 0 {
            c.mirror_walls += 1;
            mirror
        } else {
            diffuse(&mut r)
        };
        // The floor (the wall at y = -b spanned by x and z) split into k x k quads, whose
        // shared edges and vertices are ties of their own.
        let k = if corner.y == -b && u.y == 0.0 && v.y == 0.0 {
            c.floor_split
        } else {
            1
        };
        for (i, j) in (0..k).flat_map(|i| (0..k).map(move |j| (i, j))) {
            let (du, dv) = (u / k as f64, v / k as f64);
            s.add_quad(corner + du * i as f64 + dv * j as f64, du, dv, m);
        }
        if c.doubled_wall && i == 1 {
            // The same wall again, in another material: every pixel of it is a tie.
            s.add_quad(corner, u, v, diffuse(&mut r));
        }
    }
    for _ in 0..c.cubes {
        // A cube standing on the floor: concave edges with it, convex ones of its own.
        let h = r.between(0.2, 0.5);
        let base = DVec3::new(r.between(-a + h, a - h), -b, r.between(-d + h, d - h));
        let m = diffuse(&mut r);
        let (x, y, z) = (DVec3::X * h, DVec3::Y * h, DVec3::Z * h);
        let o = base - DVec3::new(h / 2.0, 0.0, h / 2.0);
        for (corner, u, v) in [
            (o, x, z),
            (o + y, x, z),
            (o, x, y),
            (o + z, x, y),
            (o, z, y),
            (o + x, z, y),
        ] {
            s.add_quad(corner, u, v, m);
        }
    }
    for _ in 0..c.spheres {
        // Resting on the floor: the contact point lies on both.
        let radius = r.between(0.15, 0.5);
        let center = DVec3::new(
            r.between(-a + radius, a - radius),
            -b + radius,
            r.between(-d + radius, d - radius),
        );
        let m = match r.below(3) {
            0 => mirror,
            1 => glass,
            _ => diffuse(&mut r),
        };
        s.add_object(Shape::Sphere { center, radius }, m);
    }
    for i in 0..r.range(1, 3) {
        let mut l = Light::new(DVec3::new(
            r.between(-0.8 * a, 0.8 * a),
            r.between(0.0, 0.9 * b),
            r.between(-0.8 * d, 0.8 * d),
        ));
        l.intensity = if i == 0 { 1.0 } else { r.between(0.2, 0.6) };
        s.add_light(l);
    }
    // On the box's axis, so that with a square box its corner edges are the image diagonals.
    s.camera.position = DVec3::new(0.0, 0.0, d + r.between(1.5, 4.0));
    s.camera.look_at = DVec3::ZERO;
    s.camera.fov = r.between(40.0, 70.0);
    s.render.width = c.size;
    s.render.height = c.size;
    s.render.samples = 1 + 3 * r.below(2) as u32;
    s.render.max_depth = r.range(0, 4) as u32;
    c.primitives = s.objects.len();
    (c, s.translated(DVec3::splat(c.moved)))
}

#[test]
fn generated_scenes_full_of_ties_match_the_reference() {
    with_gpu("tie_properties", |gpu| {
        let mut failures = Vec::new();
        for seed in 0..24u64 {
            let (c, s) = generate(seed);
            assert!(s.validate().is_ok(), "seed {seed}: {c:?}");
            let cpu = whitted::cpu::render(&s).unwrap();
            // Auto bakes scenes of at most 64 primitives (run the specialised shader too)
            // and specialises larger ones, which then go through the BVH; every sixth case
            // runs the generic shader as well.
            let mut choices = vec![ShaderChoice::Auto];
            if c.primitives <= 64 {
                choices.push(ShaderChoice::Specialised);
            }
            if seed % 6 == 0 {
                choices.push(ShaderChoice::Generic);
            }
            for choice in choices {
                let name = format!("ties_seed{seed}_{choice:?}");
                let g = match gpu
                    .run(&whitted::Request::new(&s).shader(choice))
                    .map(|r| r.render)
                {
                    Ok(g) => g,
                    Err(e) => {
                        failures.push(format!("{name} {c:?}: {e}"));
                        continue;
                    }
                };
                let d = whitted::metrics::difference(&cpu.image, &g.image).unwrap();
                report(&name, &d);
                let (cr, gr) = (cpu.stats.rays, g.stats.rays);
                let rays_off = !generated_rays_agree(cr, gr, s.lights.len() as u64);
                if let Err(why) = verdict_within(&d, &Bounds::DEFAULT).and_then(|()| {
                    if rays_off {
                        Err(format!("rays cpu {cr} gpu {gr}"))
                    } else {
                        Ok(())
                    }
                }) {
                    let paths = write_failure_images(&name, &cpu.image, &g.image);
                    failures.push(format!("{name} {c:?}: {why}; {paths:?}"));
                }
            }
        }
        assert!(failures.is_empty(), "{}", failures.join("\n"));
    });
}

#[test]
fn the_generated_cases_hold_every_kind_of_tie() {
    // No GPU needed: the cases cover what the test says they do.
    let all: Vec<Case> = (0..24).map(|seed| generate(seed).0).collect();
    assert!(all.iter().any(|c| c.size % 2 == 0 && c.square_box));
    assert!(all.iter().any(|c| c.size % 2 == 1 && c.square_box));
    assert!(all.iter().any(|c| !c.square_box));
    assert!(all.iter().any(|c| c.cubes > 0));
    assert!(all.iter().any(|c| c.spheres > 0));
    assert!(all.iter().any(|c| c.doubled_wall));
    assert!(all.iter().any(|c| c.mirror_walls > 0));
    assert!(all.iter().any(|c| c.moved == 1e5));
    assert!(all.iter().any(|c| c.primitives > 64));
}
