//! Smooth shading normals: a glass icosphere of 1280 triangles with interpolated vertex
//! normals in place of the Cornell box's glass sphere renders like the sphere, on both
//! backends; with flat normals (the negative control) it does not. And CPU/GPU parity on
//! smooth meshes on every shader variant, with the pitfalls of shading normals (directions
//! the interpolated normal would send through the surface) exercised.

use crate::common;

use common::{Bounds, render_pair, report, verdict_within, with_gpu, write_failure_images};
use glam::DVec3;
use whitted::cpu::{BEND, Tracer, bend, reflect, reflection, refract, refraction};
use whitted::gpu::ShaderChoice;
use whitted::metrics::difference;
use whitted::scene::{MaterialKind, Shape};
use whitted::{Image, Material, Scene};

/// The calibration of issue 15 (POV-Ray 3.7, the same box): smooth normals leave 0.09% of the
/// pixels more than 8/255 off the true sphere's image at 1280 triangles, flat ones 0.77%.
const SMOOTH_AT_MOST: f64 = 0.002;
/// Flat normals are visibly off: at least this share of pixels more than 8/255 away.
const FLAT_AT_LEAST: f64 = 0.004;

/// The share of pixels whose 8-bit PNG values (clamped linear, as written) differ by more
/// than 8 in some channel.
fn share_over_8(a: &Image, b: &Image) -> f64 {
    let q = |v: f32| (v.clamp(0.0, 1.0) * 255.0).round() as i32;
    let over = a
        .pixels
        .iter()
        .zip(&b.pixels)
        .filter(|(p, r)| (0..3).any(|i| (q(p[i]) - q(r[i])).abs() > 8))
        .count();
    over as f64 / a.pixels.len() as f64
}

/// The Cornell box at `size` with its glass sphere (centre, radius) replaced by an icosphere of
/// `20 * 4^subdivisions` triangles through the same material: smooth, with the exact normals
/// of the sphere at its vertices, or flat.
fn cornell_with_icosphere(size: u32, subdivisions: u32, smooth: bool) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = size;
    s.render.height = size;
    replace_sphere(&mut s, true, subdivisions, smooth);
    s
}

/// Replaces the box's glass (`glass`) or mirror sphere by an icosphere of the same material.
fn replace_sphere(s: &mut Scene, glass: bool, subdivisions: u32, smooth: bool) {
    let at = s
        .objects
        .iter()
        .position(|o| {
            let refractive = matches!(s.material_of(o).kind, MaterialKind::Refractive { .. });
            refractive == glass && matches!(o.shape, Shape::Sphere { .. })
        })
        .expect("the box has the sphere");
    let o = s.objects.remove(at);
    let Shape::Sphere { center, radius } = o.shape else {
        unreachable!()
    };
    for t in whitted::mesh::icosphere(subdivisions) {
        let vertices = t.map(|p| center + radius * p);
        let shape = if smooth {
            Shape::smooth_triangle(vertices, t.map(|p| p.normalize()))
        } else {
            Shape::Triangle { vertices }
        };
        s.add_object(shape, o.material);
    }
}

fn sphere_box(size: u32) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = size;
    s.render.height = size;
    s
}

/// The calibration scene's three forms: `tests/scenes/smooth_glass.toml` (the OBJ's exact
/// vertex normals, through the loader), the same icosphere with angle-weighted normals computed
/// from its faces (`mesh::vertex_normals`), and `flat_glass.toml` (`smooth = false`).
fn glass_models(size: u32) -> Vec<(&'static str, Scene, bool)> {
    let sized = |mut s: Scene| {
        (s.render.width, s.render.height) = (size, size);
        s
    };
    let mut computed = Scene::builtin("cornell").unwrap();
    (computed.render.width, computed.render.height) = (size, size);
    let at = computed
        .objects
        .iter()
        .position(|o| {
            matches!(
                computed.material_of(o).kind,
                MaterialKind::Refractive { .. }
            )
        })
        .unwrap();
    let glass = computed.objects.remove(at).material;
    let ball = whitted::mesh::icosphere(3);
    let normals = whitted::mesh::vertex_normals(&ball);
    let place = whitted::MeshTransform::new(0.4, DVec3::new(0.5, -0.6, 0.3));
    computed
        .add_smooth_mesh(&ball, &normals, place, glass)
        .unwrap();
    vec![
        ("smooth", sized(common::scene("smooth_glass.toml")), true),
        ("computed", computed, true),
        ("flat", sized(common::scene("flat_glass.toml")), false),
    ]
}

#[test]
fn a_smooth_glass_icosphere_renders_like_the_glass_sphere_on_both_backends() {
    with_gpu("smooth_icosphere", |gpu| {
        let size = 256;
        let truth = whitted::cpu::render(&sphere_box(size)).unwrap().image;
        for (name, s, smooth) in glass_models(size) {
            let kind = |o: &whitted::Object| matches!(o.shape, Shape::SmoothTriangle { .. });
            assert_eq!(
                s.objects.iter().filter(|o| kind(o)).count(),
                if smooth { 1280 } else { 0 },
                "{name}"
            );
            let (cpu, g) = render_pair(gpu, &s, ShaderChoice::Auto);
            let d = difference(&cpu.image, &g.image).unwrap();
            report(&format!("icosphere_{name}_parity"), &d);
            for (backend, img) in [("cpu", &cpu.image), ("gpu", &g.image)] {
                let share = share_over_8(&truth, img);
                eprintln!(
                    "{name} icosphere 1280 on {backend}: {:.3}% of pixels over 8/255",
                    100.0 * share
                );
                let ok = if smooth {
                    share <= SMOOTH_AT_MOST
                } else {
                    share >= FLAT_AT_LEAST
                };
                if !ok {
                    let paths =
                        write_failure_images(&format!("icosphere_{name}_{backend}"), &truth, img);
                    panic!(
                        "{name} icosphere on {backend}: {:.3}% of pixels over 8/255 of the sphere; images {paths:?}",
                        100.0 * share
                    );
                }
            }
        }
    });
}

/// A box whose two spheres are coarse smooth icospheres (20 and 80 triangles, vertex normals
/// up to 37 and 20 degrees off their faces), the glass one with fresnel: many rays meet a
/// smooth triangle where its shading normal and its face disagree most, and the directions
/// the shading normal gives cross the surface ([`bend`]).
fn coarse_smooth_box(size: u32) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    (s.render.width, s.render.height) = (size, size);
    let mut glass = Material::glass("fresnel glass", 1.5);
    glass.kind = MaterialKind::Refractive {
        ior: 1.5,
        fresnel: true,
    };
    let id = s.add_material(glass);
    replace_sphere(&mut s, true, 0, true);
    replace_sphere(&mut s, false, 1, true);
    for o in &mut s.objects {
        if matches!(
            s.materials[o.material.0].kind,
            MaterialKind::Refractive { .. }
        ) {
            o.material = id;
        }
    }
    s
}

#[test]
fn bend_keeps_directions_on_their_side_and_leaves_flat_surfaces_alone() {
    let side = DVec3::Y;
    let tilted = DVec3::new(0.3, 1.0, 0.0).normalize();
    // Below the surface, grazing it, and far above it.
    for d in [
        DVec3::new(1.0, -0.2, 0.0).normalize(),
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(1.0, 0.001, 0.0).normalize(),
        DVec3::new(0.2, 1.0, 0.3).normalize(),
    ] {
        let b = bend(d, side, tilted);
        assert!((b.length() - 1.0).abs() < 1e-12, "{d} -> {b}");
        assert!(b.dot(side) >= BEND - 1e-12, "{d} -> {b}");
        if d.dot(side) >= BEND {
            assert_eq!(b, d, "a direction already above is left alone");
        }
        // The component along the surface keeps its direction.
        let along = |v: DVec3| v - v.dot(side) * side;
        assert!(along(b).dot(along(d)) >= 0.0);
        // A flat surface's shading normal is its geometric one: nothing changes.
        assert_eq!(bend(d, side, side), d);
        assert_eq!(bend(d, -side, side), d);
    }
    // Continuous where it starts to act.
    let at = DVec3::new((1.0 - BEND * BEND).sqrt(), BEND, 0.0);
    let below = DVec3::new((1.0 - (BEND - 1e-9).powi(2)).sqrt(), BEND - 1e-9, 0.0);
    assert!((bend(below, side, tilted) - at).length() < 1e-8);
}

/// The pitfall the rule exists for, on the CPU reference's own hits: on a coarse smooth glass
/// ball, rays at its silhouette reflect by the shading normal into the surface they leave,
/// and rays inside it refract by the shading normal back into it: unbent, a reflection would
/// start inside the ball and a refraction would stay in it. Camera rays and the refracted
/// rays they spawn (bent) are checked: every direction, bent, is on its side; and the test
/// set has both kinds of crossing rays (the negative control: without bending they cross).
#[test]
fn directions_from_smooth_triangles_never_cross_the_surface_they_leave() {
    let s = coarse_smooth_box(200);
    let tracer = Tracer::new(&s).unwrap();
    let (mut crossed_reflect, mut crossed_refract, mut checked) = (0, 0, 0);
    for y in 0..200 {
        for x in 0..200 {
            let mut ray = tracer.camera_ray(x, y, 0.5, 0.5);
            // The camera ray, then the refracted ray it spawns, then that one's.
            for _ in 0..3 {
                let Some(hit) = tracer.closest_hit(&ray) else {
                    break;
                };
                if !matches!(s.objects[hit.object].shape, Shape::SmoothTriangle { .. }) {
                    break;
                }
                checked += 1;
                assert!(
                    hit.shading.dot(hit.normal) > 0.0,
                    "shading normal on the facing side"
                );
                let r = reflect(ray.direction, hit.shading);
                crossed_reflect += (r.dot(hit.normal) < 0.0) as u32;
                // The tracer's own direction (the unbent one above is the negative control).
                let bent = reflection(&hit, ray.direction);
                assert!(bent.dot(hit.normal) >= BEND - 1e-12, "{r} -> {bent}");
                let (n1, n2) = if hit.front_face {
                    (1.0, 1.5)
                } else {
                    (1.5, 1.0)
                };
                let Some((t, _)) = refract(ray.direction, hit.shading, n1, n2) else {
                    break;
                };
                crossed_refract += (t.dot(hit.normal) > 0.0) as u32;
                let (bent, _) = refraction(&hit, ray.direction, n1, n2).unwrap();
                assert!(bent.dot(-hit.normal) >= BEND - 1e-12, "{t} -> {bent}");
                let off = tracer.offset_normal(&hit, ray.direction);
                ray = whitted::cpu::Ray {
                    origin: tracer.spawn_from(&hit, -off),
                    direction: bent,
                };
            }
        }
    }
    eprintln!(
        "{checked} hits on smooth triangles (200x200 camera rays and their refractions): \
         {crossed_reflect} reflections and {crossed_refract} refractions would cross"
    );
    assert!(checked > 5000, "{checked}");
    assert!(
        crossed_reflect > 0 && crossed_refract > 0,
        "the test proves nothing"
    );
}

#[test]
fn smooth_meshes_agree_between_the_backends_on_every_shader_variant() {
    with_gpu("smooth_parity", |gpu| {
        let scenes = [
            ("coarse_smooth", coarse_smooth_box(128)),
            ("icosphere_1280", cornell_with_icosphere(128, 3, true)),
        ];
        for (name, s) in &scenes {
            for choice in [
                ShaderChoice::Auto,
                ShaderChoice::Generic,
                ShaderChoice::Specialised,
                ShaderChoice::Baked,
            ] {
                // Baked is for small scenes: 1,290 primitives compile for minutes.
                if choice == ShaderChoice::Baked && s.objects.len() > 200 {
                    continue;
                }
                let (cpu, g) = render_pair(gpu, s, choice);
                let d = difference(&cpu.image, &g.image).unwrap();
                let label = format!("{name}_{choice:?}");
                report(&label, &d);
                common::assert_rays_agree(&label, cpu.stats.rays, g.stats.rays);
                if let Err(why) = verdict_within(&d, &Bounds::DEFAULT) {
                    let paths = write_failure_images(&label, &cpu.image, &g.image);
                    panic!("{label}: {why}; images {paths:?}");
                }
            }
        }
    });
}

/// An OBJ exported with one `vn` per face (every corner's normal its face's, up to the six
/// digits a file keeps) is smooth by default, and is shaded flat on both backends by one rule
/// decided in f64 (`cpu::shades_flat`): the CPU uses the geometric normal and the GPU gets the
/// face's own normal packed three times. The negative control: vertex normals 1 degree off
/// their faces are smooth.
#[test]
fn per_face_normals_shade_flat_on_both_backends() {
    use whitted::cpu::shades_flat;
    let ball = whitted::mesh::icosphere(1);
    let face = |t: &[DVec3; 3]| (t[1] - t[0]).cross(t[2] - t[0]).normalize();
    // Rounded to 6 decimals, as OBJ writers print.
    let six = |n: DVec3| (n * 1e6).round() / 1e6;
    let per_face: Vec<[DVec3; 3]> = ball.iter().map(|t| [six(face(t)); 3]).collect();
    assert!(ball.iter().zip(&per_face).all(|(t, n)| shades_flat(t, n)));
    let tilt = |n: DVec3| (n + 0.0175 * n.any_orthonormal_vector()).normalize();
    let off: Vec<[DVec3; 3]> = ball.iter().map(|t| [tilt(face(t)); 3]).collect();
    assert!(ball.iter().zip(&off).all(|(t, n)| !shades_flat(t, n)));
    with_gpu("per_face_normals", |gpu| {
        let mut flat = Scene::builtin("cornell").unwrap();
        (flat.render.width, flat.render.height) = (64, 64);
        let glass = flat.material_id("glass").unwrap();
        flat.objects
            .retain(|o| !(matches!(o.shape, Shape::Sphere { .. }) && o.material == glass));
        let mut smooth = flat.clone();
        let place = whitted::MeshTransform::new(0.4, DVec3::new(0.5, -0.6, 0.3));
        flat.add_mesh(&ball, place, glass).unwrap();
        smooth
            .add_smooth_mesh(&ball, &per_face, place, glass)
            .unwrap();
        let mut tilted = smooth.clone();
        tilted.objects.truncate(flat.objects.len() - ball.len());
        tilted.add_smooth_mesh(&ball, &off, place, glass).unwrap();
        let (cpu_flat, g_flat) = render_pair(gpu, &flat, ShaderChoice::Auto);
        let (cpu, g) = render_pair(gpu, &smooth, ShaderChoice::Auto);
        assert!(
            cpu.image.pixels == cpu_flat.image.pixels,
            "CPU: per-face normals are flat"
        );
        assert!(
            g.image.pixels == g_flat.image.pixels,
            "GPU: per-face normals are flat"
        );
        let (cpu_tilted, g_tilted) = render_pair(gpu, &tilted, ShaderChoice::Auto);
        assert!(
            cpu_tilted.image.pixels != cpu_flat.image.pixels,
            "the control"
        );
        assert!(g_tilted.image.pixels != g_flat.image.pixels, "the control");
    });
}
