//! The numerically hard scenes of tests/scenes/hard/: each renders on both backends without
//! NaN/Inf, meets the expectation written at the top of its file, and meets the parity
//! thresholds (or a looser named one, with its reason). Two tests show that the naive sphere
//! formula and fixed epsilons, kept for `whitted bench`, fail scenes that the robust methods
//! pass.

mod common;

use common::{assert_parity, parity_verdict, report, with_gpu};
use glam::DVec3;
use whitted::Render;
use whitted::image::difference;
use whitted::{GpuRenderer, Image, RayOffset, Scene, Shape, SphereFormula, cpu};

fn hard(name: &str) -> Scene {
    common::scene(&format!("hard/{name}.toml"))
}

/// The built-in box at the size of the derived hard scenes (128x113: width - height odd, so that no
/// pixel centre lies exactly on a corner edge where two walls tie).
fn cornell_128x113() -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = 128;
    s.render.height = 113;
    s
}

fn cpu_image(s: &Scene) -> (Image, u64) {
    let Render { image: img, stats } = cpu::render(s).unwrap();
    assert_eq!(img.non_finite_count(), 0, "CPU NaN/Inf");
    (img, stats.rays)
}

fn gpu_image(gpu: &GpuRenderer, s: &Scene) -> (Image, u64) {
    let Render { image: img, stats } = gpu.render(s).unwrap();
    assert_eq!(img.non_finite_count(), 0, "GPU NaN/Inf");
    (img, stats.rays)
}

/// Both backends' images of `s` against `expected` under the parity thresholds.
fn assert_both_match(gpu: &GpuRenderer, name: &str, s: &Scene, expected: &Image) {
    for (backend, img) in [("cpu", cpu_image(s).0), ("gpu", gpu_image(gpu, s).0)] {
        let d = difference(expected, &img).unwrap();
        report(&format!("{name} ({backend})"), &d);
        if let Err(why) = parity_verdict(&d) {
            let paths = common::write_failure_images(&format!("{name}-{backend}"), expected, &img);
            panic!("{name} on the {backend}: {why}; images: {paths:?}");
        }
    }
}

/// A closed-form renderer for scenes of diffuse spheres and planes lit by point lights (no
/// secondary rays, no highlights), written independently of both backends, in f64 without any
/// ray offset. It returns, per pixel, the colour and whether the pixel is near an edge (a
/// silhouette, a shadow boundary, a terminator), where rounding may legitimately flip it.
mod analytic {
    use super::*;

    pub struct Pixel {
        pub color: DVec3,
        pub ambiguous: bool,
        /// Index of the object hit, if any.
        pub object: Option<usize>,
        pub point: DVec3,
    }

    /// Distance along the unit ray to the sphere, and how close the ray passes to its outline
    /// (relative to the radius).
    fn sphere(o: DVec3, d: DVec3, c: DVec3, r: f64) -> (Option<f64>, f64) {
        let f = o - c;
        let b = f.dot(d);
        let perp = (f - b * d).length();
        let margin = (perp - r).abs() / r;
        if perp > r {
            return (None, margin);
        }
        let h = (r * r - perp * perp).sqrt();
        let (t0, t1) = (-b - h, -b + h);
        let t = if t0 > 1e-9 { t0 } else { t1 };
        ((t > 1e-9).then_some(t), margin)
    }

    fn first_hit(s: &Scene, o: DVec3, d: DVec3, t_max: f64) -> (Option<(usize, f64)>, f64) {
        let mut best: Option<(usize, f64)> = None;
        let mut margin = f64::INFINITY;
        for (i, obj) in s.objects.iter().enumerate() {
            let t = match obj.shape {
                Shape::Sphere { center, radius } => {
                    let (t, m) = sphere(o, d, center, radius);
                    if t.is_some_and(|t| t < t_max) || m < 1e-3 {
                        margin = margin.min(m);
                    }
                    t
                }
                Shape::Plane { point, normal } => {
                    let den = normal.dot(d);
                    let t = normal.dot(point - o) / den;
                    (den != 0.0 && t > 1e-9).then_some(t)
                }
                Shape::Triangle { .. } => panic!("the analytic renderer has no triangles"),
            };
            if let Some(t) = t
                && t < t_max
                && best.is_none_or(|(_, b)| t < b)
            {
                best = Some((i, t));
            }
        }
        (best, margin)
    }

    pub fn render(s: &Scene) -> Vec<Pixel> {
        let basis = s.camera.basis().unwrap();
        let (w, h) = (s.render.width, s.render.height);
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let d = basis.direction(x as f64 + 0.5, y as f64 + 0.5, w, h);
                let o = s.camera.position;
                let (hit, margin) = first_hit(s, o, d, f64::INFINITY);
                let mut ambiguous = margin < 1e-3;
                let Some((i, t)) = hit else {
                    out.push(Pixel {
                        color: s.render.background,
                        ambiguous,
                        object: None,
                        point: DVec3::ZERO,
                    });
                    continue;
                };
                let p = o + t * d;
                let obj = &s.objects[i];
                let m = s.material_of(obj);
                let mut n = match obj.shape {
                    Shape::Sphere { center, radius } => (p - center) / radius,
                    Shape::Plane { normal, .. } => normal.normalize(),
                    Shape::Triangle { .. } => unreachable!(),
                };
                if n.dot(d) > 0.0 {
                    n = -n;
                }
                let mut c = m.color * m.ambient * s.render.ambient;
                for light in &s.lights {
                    let to = light.position - p;
                    let dist = to.length();
                    let l = to / dist;
                    let ndl = n.dot(l);
                    if ndl.abs() < 1e-3 {
                        ambiguous = true;
                    }
                    if ndl <= 0.0 {
                        continue;
                    }
                    let (blocker, margin) = first_hit(s, p + 1e-9 * n, l, dist);
                    if margin < 1e-3 {
                        ambiguous = true;
                    }
                    if blocker.is_none() {
                        c += m.color * m.diffuse * ndl * light.radiance();
                    }
                }
                out.push(Pixel {
                    color: c,
                    ambiguous,
                    object: Some(i),
                    point: p,
                });
            }
        }
        out
    }

    /// Asserts that at least 99.9% of the unambiguous pixels are within 1/255 of the closed form.
    /// Whether at most 0.1% of the unambiguous pixels are more than 1/255 off the closed form;
    /// (off, checked).
    pub fn matches(expected: &[Pixel], img: &Image) -> (bool, usize, usize) {
        let mut checked = 0;
        let mut off = 0;
        for (e, p) in expected.iter().zip(&img.pixels) {
            if e.ambiguous {
                continue;
            }
            checked += 1;
            let worst = (0..3)
                .map(|i| (e.color[i] as f32 - p[i]).abs())
                .fold(0.0, f32::max);
            off += (worst > 1.0 / 255.0) as usize;
        }
        (off * 1000 <= checked, off, checked)
    }

    /// Asserts that at least 99.9% of the unambiguous pixels are within 1/255 of the closed form.
    pub fn assert_matches(name: &str, expected: &[Pixel], img: &Image) {
        let (_, off, checked) = matches(expected, img);
        eprintln!("{name}: {off} of {checked} unambiguous pixels off the closed form");
        assert!(
            checked > expected.len() / 2,
            "{name}: too few pixels checked"
        );
        assert!(
            off * 1000 <= checked,
            "{name}: {off} of {checked} pixels differ from the closed form"
        );
    }
}

#[test]
fn translated_by_1e5_renders_like_the_untranslated_box() {
    with_gpu("translated_1e5", |gpu| {
        let (expected, _) = cpu_image(&cornell_128x113());
        let s = hard("translated_1e5");
        assert_both_match(gpu, "translated_1e5", &s, &expected);
        assert_parity(gpu, "translated_1e5 parity", &s);
    });
}

#[test]
fn far_from_the_origin_both_backends_render_the_box_as_if_moved_near_it() {
    // Up to the format's limit of 1e15, the box moved far away (its numbers rounded to the
    // f64 grid there: 0.125 at 1e15) must render like the same rounded box moved back near
    // the origin, on both backends. The CPU reference used to trace in world coordinates and
    // part from the GPU from 1e10 on: at 1e12 57% of pixels off, at 9.99e14 78%, with the
    // walls unlit (shadow rays starting inside their own surface).
    let near = cornell_128x113();
    let cases: Vec<(String, Scene, Image)> = [1e9, 1e12, 9.99e14]
        .into_iter()
        .map(|off| {
            let far = near.translated(DVec3::splat(off));
            // Back by a different amount from the reference's own move to the camera, so
            // that the expected image comes from a scene the reference traces unmoved.
            let back = far.translated(near.camera.position - far.camera.position);
            assert!(back.camera.position.abs().max_element() < cpu::CAMERA_RELATIVE_FROM);
            (format!("box at {off:e}"), far, cpu_image(&back).0)
        })
        .collect();
    // The CPU half needs no GPU.
    for (name, far, expected) in &cases {
        let d = difference(expected, &cpu_image(far).0).unwrap();
        report(&format!("{name} (cpu)"), &d);
        if let Err(why) = parity_verdict(&d) {
            panic!("{name} on the cpu: {why}");
        }
    }
    with_gpu("far", |gpu| {
        for (name, far, expected) in &cases {
            assert_both_match(gpu, name, far, expected);
        }
    });
}

#[test]
fn scaled_by_1000_and_by_a_thousandth_render_like_the_unit_box() {
    with_gpu("scaled", |gpu| {
        let (expected, _) = cpu_image(&cornell_128x113());
        for name in ["scaled_1e3", "scaled_1e-3"] {
            let s = hard(name);
            assert_both_match(gpu, name, &s, &expected);
            assert_parity(gpu, &format!("{name} parity"), &s);
        }
    });
}

#[test]
fn fixed_epsilons_fail_where_the_scaled_offset_holds() {
    with_gpu("fixed_epsilons", |gpu| {
        let (expected, _) = cpu_image(&cornell_128x113());
        // (scene, fixed offset): too small for f32's error at 1000 units (acne), and too large
        // for a 2 mm box (shadows start beyond the spheres).
        for (name, eps) in [
            ("scaled_1e3", 1e-5),
            ("scaled_1e3", 1e-4),
            ("scaled_1e-3", 1e-3),
        ] {
            let mut s = hard(name);
            s.render.numerics.offset = RayOffset::Fixed(eps);
            let (img, _) = gpu_image(gpu, &s);
            let d = difference(&expected, &img).unwrap();
            report(&format!("{name} with a fixed offset of {eps} (gpu)"), &d);
            assert!(
                parity_verdict(&d).is_err(),
                "{name} with a fixed epsilon {eps} passed; it should show the artefact"
            );
        }
    });
}

/// Pixels whose centre ray passes within the far sphere's angular radius (closed form, f64).
fn far_sphere_expected_coverage(s: &Scene) -> usize {
    let basis = s.camera.basis().unwrap();
    let (w, h) = (s.render.width, s.render.height);
    let cos_alpha = (1.0 - 1e-8f64).sqrt(); // cos(asin(1e-4)): radius 1 at distance 1e4
    let mut n = 0;
    for y in 0..h {
        for x in 0..w {
            let d = basis.direction(x as f64 + 0.5, y as f64 + 0.5, w, h);
            n += (d.dot(basis.forward) > cos_alpha) as usize;
        }
    }
    n
}

/// Pixels showing the white sphere rather than the blue background.
fn covered(img: &Image) -> usize {
    img.pixels.iter().filter(|p| p[0] > 0.5).count()
}

#[test]
fn a_unit_sphere_1e4_away_is_a_disc_of_the_right_size() {
    with_gpu("far_sphere", |gpu| {
        let s = hard("far_sphere");
        let expected = far_sphere_expected_coverage(&s);
        assert!(
            (expected as f64 - std::f64::consts::PI * 400.0).abs() < 40.0,
            "{expected}"
        );
        let (c, _) = cpu_image(&s);
        let (g, _) = gpu_image(gpu, &s);
        eprintln!(
            "far_sphere: {expected} pixels expected, cpu {}, gpu {}",
            covered(&c),
            covered(&g)
        );
        // Only pixels on the outline may flip: a few of its ~126.
        assert!(covered(&c).abs_diff(expected) <= 4);
        assert!(covered(&g).abs_diff(expected) <= 8);
        assert_parity(gpu, "far_sphere parity", &s);
    });
}

#[test]
fn the_naive_sphere_formula_loses_the_far_sphere() {
    with_gpu("far_sphere_naive", |gpu| {
        let mut s = hard("far_sphere");
        let expected = far_sphere_expected_coverage(&s);
        s.render.numerics.sphere = SphereFormula::Naive;
        let (g, _) = gpu_image(gpu, &s);
        let got = covered(&g);
        eprintln!("far_sphere with the naive formula on the gpu: {got} of {expected} pixels");
        assert!(
            got.abs_diff(expected) > expected / 5,
            "the naive formula got the disc right ({got} of {expected}): the test proves nothing"
        );
    });
}

#[test]
fn grazing_rays_and_a_grazing_light_give_no_acne_and_attached_shadows() {
    with_gpu("grazing_plane", |gpu| {
        let s = hard("grazing_plane");
        let expected = analytic::render(&s);
        analytic::assert_matches("grazing_plane (cpu)", &expected, &cpu_image(&s).0);
        analytic::assert_matches("grazing_plane (gpu)", &expected, &gpu_image(gpu, &s).0);
        assert_parity(gpu, "grazing_plane parity", &s);
        // Negative control: acne is lit floor wrongly found in shadow; at this grazing angle
        // the light adds only about 2/255, so check that an image with every point shadowed
        // (the light removed) fails the same comparison.
        let mut dark = s.clone();
        dark.lights.clear();
        let (ok, off, checked) = analytic::matches(&expected, &gpu_image(gpu, &dark).0);
        eprintln!("grazing_plane negative control: {off} of {checked} off");
        assert!(
            !ok,
            "the closed-form check passed an image without the light"
        );
    });
}

#[test]
fn contact_shadows_are_present() {
    with_gpu("contact_shadows", |gpu| {
        let s = hard("contact_shadows");
        let expected = analytic::render(&s);
        let floor_ambient = {
            let m = s.material_of(&s.objects[0]);
            m.color * m.ambient * s.render.ambient
        };
        // The floor within 0.35 radii of each contact point that the camera sees is shadowed.
        let contacts = [
            (DVec3::new(-0.6, 0.0, 0.0), 0.4),
            (DVec3::new(0.3, 0.0, 0.0), 0.3),
        ];
        let near_contact: Vec<usize> = expected
            .iter()
            .enumerate()
            .filter(|(_, p)| {
                p.object == Some(0)
                    && !p.ambiguous
                    && contacts
                        .iter()
                        .any(|(c, r)| (p.point - *c).length() < 0.35 * r)
            })
            .map(|(i, _)| i)
            .collect();
        assert!(
            near_contact.len() >= 8,
            "{} contact pixels",
            near_contact.len()
        );
        // The first contact pixel that is lit, if any.
        let lit = |img: &Image| {
            near_contact.iter().copied().find(|&i| {
                let p = img.pixels[i];
                (0..3).any(|c| (p[c] - floor_ambient[c] as f32).abs() > 1.0 / 255.0)
            })
        };
        for (backend, img) in [("cpu", cpu_image(&s).0), ("gpu", gpu_image(gpu, &s).0)] {
            if let Some(i) = lit(&img) {
                panic!("{backend}: contact pixel {i} is lit: {:?}", img.pixels[i]);
            }
            analytic::assert_matches(&format!("contact_shadows ({backend})"), &expected, &img);
        }
        // Negative control: without the spheres the same floor pixels are lit, and the check
        // says so.
        let bare = without(&s, &[1, 2, 3]);
        assert!(
            lit(&gpu_image(gpu, &bare).0).is_some(),
            "the contact check cannot fail"
        );
        assert_parity(gpu, "contact_shadows parity", &s);
    });
}

/// `s` without the objects at `indices`.
fn without(s: &Scene, indices: &[usize]) -> Scene {
    let mut t = s.clone();
    t.objects = s
        .objects
        .iter()
        .enumerate()
        .filter(|(i, _)| !indices.contains(i))
        .map(|(_, o)| o.clone())
        .collect();
    t
}

#[test]
fn the_camera_inside_a_glass_sphere_sees_the_room_unbent() {
    with_gpu("camera_inside_glass", |gpu| {
        let s = hard("camera_inside_glass");
        let (expected, _) = cpu_image(&without(&s, &[0]));
        assert_both_match(gpu, "camera_inside_glass", &s, &expected);
        assert_parity(gpu, "camera_inside_glass parity", &s);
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
        assert_parity(gpu, "ior_one parity", &s);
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
        let s = hard("tir_dense");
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
        assert_parity(gpu, "tir_dense parity", &s);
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
        assert_parity(gpu, "facing_mirrors parity", &s);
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
        assert_parity(gpu, "closed_box_inside parity", &s);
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
        assert_both_match(gpu, "degenerate_triangles", &s, &expected);
        assert_parity(gpu, "degenerate_triangles parity", &s);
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
        assert_parity(gpu, "light_inside_sphere parity", &s);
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
        assert_parity(gpu, "light_on_surface parity", &s);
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
        assert_parity(gpu, "phong_extremes parity", &s);
    });
}
