//! The geometrically hard scenes of tests/scenes/hard/ (the camera inside glass, an ior-1
//! sphere, total internal reflection, facing mirrors, a closed triangle box, degenerate
//! triangles, lights inside and on surfaces, Phong's extremes): each renders on both backends
//! without NaN/Inf, meets the expectation written at the top of its file, and meets the parity
//! thresholds. The numerically hard ones are tests/hard_numerics.rs.

use crate::common;

use common::hard::{
    analytic, assert_both_match, assert_both_match_within, cpu_image, gpu_image, hard, without,
};
use common::{parity_verdict, with_gpu};
use whitted::Shape;
use whitted::metrics::difference;

#[test]
fn the_camera_inside_a_glass_sphere_sees_the_room_unbent() {
    with_gpu("camera_inside_glass", |gpu| {
        let s = hard("camera_inside_glass");
        let (expected, _) = cpu_image(&without(&s, &[0]));
        assert_both_match(gpu, "camera_inside_glass", &s, &expected);
        common::assert_suite(gpu, "camera_inside_glass");
        // Negative control: from off the centre the rays leave obliquely and bend, and the
        // same comparison fails.
        let mut off = s.clone();
        off.camera.position.x += 0.3;
        off.camera.look_at.x += 0.3;
        let d = difference(&expected, &gpu_image(gpu, &off).0).unwrap();
        assert!(parity_verdict(&d).is_err(), "{d:?}");
    });
}

#[test]
fn a_sphere_of_ior_one_disappears() {
    with_gpu("ior_one", |gpu| {
        let s = hard("ior_one");
        let (expected, _) = cpu_image(&without(&s, &[0]));
        assert_both_match(gpu, "ior_one", &s, &expected);
        common::assert_suite(gpu, "ior_one");
        // Negative control: at ior 1.1 the sphere shows, and the same comparison fails.
        let mut visible = s.clone();
        visible.materials[s.objects[0].material.0].kind = whitted::MaterialKind::Refractive {
            ior: 1.1,
            fresnel: false,
        };
        let d = difference(&expected, &gpu_image(gpu, &visible).0).unwrap();
        assert!(parity_verdict(&d).is_err(), "{d:?}");
    });
}

#[test]
fn total_internal_reflection_in_a_dense_slab_and_sphere() {
    with_gpu("tir_dense", |gpu| {
        // A built-in scene (src/scenes/tir_dense.toml), which `whitted bench` measures.
        let s = whitted::Scene::builtin("tir_dense").unwrap();
        let (_, cpu_rays) = cpu_image(&s);
        let (_, gpu_rays) = gpu_image(gpu, &s);
        eprintln!("tir_dense: cpu {cpu_rays} rays, gpu {gpu_rays} rays");
        assert!(
            cpu_rays.abs_diff(gpu_rays) * 1000 <= cpu_rays,
            "{cpu_rays} vs {gpu_rays}"
        );
        let mut clear = s.clone();
        for m in &mut clear.materials {
            if let whitted::MaterialKind::Refractive { ior, .. } = &mut m.kind {
                *ior = 1.0;
            }
        }
        let (_, clear_rays) = cpu_image(&clear);
        eprintln!("tir_dense: {clear_rays} rays at ior 1.0");
        assert!(
            cpu_rays > clear_rays,
            "total internal reflection adds rays: {cpu_rays} at ior 2.42, {clear_rays} at ior 1.0"
        );
        common::assert_suite(gpu, "tir_dense");
    });
}

#[test]
fn facing_mirrors_reflect_exactly_max_depth_times_on_both_backends() {
    with_gpu("facing_mirrors", |gpu| {
        let s = hard("facing_mirrors");
        let pixels = (s.render.width * s.render.height) as u64;
        let expected = 0.05 * (1.0 - 0.9f64.powi(33)) / 0.1;
        for (backend, (img, rays)) in [("cpu", cpu_image(&s)), ("gpu", gpu_image(gpu, &s))] {
            assert_eq!(rays, 33 * pixels, "{backend}: 33 rays per pixel");
            for p in &img.pixels {
                for c in p {
                    assert!(
                        (*c as f64 - expected).abs() < 1e-5,
                        "{backend}: {p:?} vs {expected}"
                    );
                }
            }
        }
        common::assert_suite(gpu, "facing_mirrors");
    });
}

#[test]
fn no_ray_escapes_a_closed_triangle_box() {
    with_gpu("closed_box_inside", |gpu| {
        let s = hard("closed_box_inside");
        assert_eq!(s.object_count(), 12);
        for (backend, (img, _)) in [("cpu", cpu_image(&s)), ("gpu", gpu_image(gpu, &s))] {
            let leaks = img.pixels.iter().filter(|p| **p == [1.0, 0.0, 1.0]).count();
            assert_eq!(leaks, 0, "{backend}: {leaks} pixels show the background");
        }
        common::assert_suite(gpu, "closed_box_inside");
        // Negative control: with one triangle taken out, the leak count sees the hole.
        let (holed, _) = gpu_image(gpu, &without(&s, &[0]));
        assert!(
            holed.pixels.contains(&[1.0, 0.0, 1.0]),
            "the leak check cannot fail"
        );
    });
}

#[test]
fn degenerate_triangles_are_never_hit_and_needles_never_give_nan() {
    with_gpu("degenerate_triangles", |gpu| {
        let s = hard("degenerate_triangles");
        let (expected, _) = cpu_image(&without(&s, &[1, 2, 3]));
        // Measured [3 over 1/255, 3 over 0.1] on the GPU: needles 1e-7 wide that f32 hits and
        // f64 does not (the CPU measured 0 against the expected image; both are held to the
        // needles' bounds).
        let needles = common::suite_bounds("degenerate_triangles");
        assert_both_match_within(gpu, "degenerate_triangles", &s, &expected, needles);
        common::assert_suite(gpu, "degenerate_triangles");
    });
}

#[test]
fn a_light_inside_an_opaque_sphere_lights_nothing() {
    with_gpu("light_inside_sphere", |gpu| {
        let s = hard("light_inside_sphere");
        let ambient_of = |i: usize| {
            let m = s.material_of(&s.objects[i]);
            (m.color * m.ambient * s.render.ambient)
                .as_vec3()
                .to_array()
        };
        let allowed = [ambient_of(0), ambient_of(1), [0.0; 3]];
        for (backend, (img, _)) in [("cpu", cpu_image(&s)), ("gpu", gpu_image(gpu, &s))] {
            for p in &img.pixels {
                assert!(
                    allowed
                        .iter()
                        .any(|a| (0..3).all(|c| (a[c] - p[c]).abs() < 1e-6)),
                    "{backend}: a pixel got light: {p:?}"
                );
            }
        }
        common::assert_suite(gpu, "light_inside_sphere");
    });
}

#[test]
fn a_light_on_a_surface_leaves_that_surface_unlit() {
    with_gpu("light_on_surface", |gpu| {
        let s = hard("light_on_surface");
        let classes = analytic::render(&s);
        let floor = {
            let m = s.material_of(&s.objects[0]);
            (m.color * m.ambient * s.render.ambient)
                .as_vec3()
                .to_array()
        };
        let ball_ambient = {
            let m = s.material_of(&s.objects[1]);
            (m.color * m.ambient * s.render.ambient)
                .as_vec3()
                .to_array()
        };
        for (backend, (img, _)) in [("cpu", cpu_image(&s)), ("gpu", gpu_image(gpu, &s))] {
            let mut lit_ball = 0;
            for (e, p) in classes.iter().zip(&img.pixels) {
                if e.ambiguous {
                    continue;
                }
                match e.object {
                    Some(0) => assert!(
                        (0..3).all(|c| (floor[c] - p[c]).abs() < 1e-6),
                        "{backend}: lit floor pixel {p:?}"
                    ),
                    Some(1) => lit_ball += (p[0] > ball_ambient[0] + 0.05) as usize,
                    _ => {}
                }
            }
            assert!(
                lit_ball > 5,
                "{backend}: the sphere's underside is lit ({lit_ball} px)"
            );
        }
        // 0 pixels over 1/255 placed at the camera; at the scene's own origin (issue 24) 1,
        // largest error 0.037, on the sphere's lit rim (a shadow ray grazing the floor the
        // light lies on); 0 since a shadow ray stops short of its light by the tie band
        // (src/rules.rs, TIE), which the floor it lies on no longer blocks.
        common::assert_suite(gpu, "light_on_surface");
    });
}

#[test]
fn phong_extremes_give_no_nan_and_no_highlight_where_r_dot_v_is_negative() {
    with_gpu("phong_extremes", |gpu| {
        let s = hard("phong_extremes");
        let classes = analytic::render(&s);
        let basis_eye = s.camera.position;
        let light = s.lights[0].position;
        for (backend, (img, _)) in [("cpu", cpu_image(&s)), ("gpu", gpu_image(gpu, &s))] {
            let mut highlight = [0usize; 3];
            for (e, p) in classes.iter().zip(&img.pixels) {
                let Some(i) = e.object else { continue };
                let Shape::Sphere { center, radius } = s.objects[i].shape else {
                    continue;
                };
                let n = (e.point - center) / radius;
                let l = (light - e.point).normalize();
                let v = (basis_eye - e.point).normalize();
                let r = 2.0 * n.dot(l) * n - l;
                if i < 2 && (r.dot(v) < -1e-3 || n.dot(l) < -1e-3) {
                    assert_eq!(
                        *p, [0.0; 3],
                        "{backend}: highlight where R.V <= 0 on sphere {i}"
                    );
                }
                highlight[i] += (p[0] > 0.05) as usize;
            }
            eprintln!("phong_extremes ({backend}): highlight pixels {highlight:?}");
            assert!(highlight[1] * 5 < highlight[0], "{backend}: {highlight:?}");
        }
        common::assert_suite(gpu, "phong_extremes");
    });
}
