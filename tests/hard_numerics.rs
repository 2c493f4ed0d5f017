//! The numerically hard scenes of tests/scenes/hard/ (far from the origin, scaled up and down,
//! a far sphere, grazing rays, contact shadows): each renders on both backends without NaN/Inf,
//! meets the expectation written at the top of its file, and meets the parity thresholds. Two
//! tests show that the naive sphere formula and fixed epsilons, kept for `whitted bench`, fail
//! scenes that the robust methods pass. The geometrically hard ones are tests/hard_geometry.rs.

use crate::common;

use common::hard::{analytic, assert_both_match, cornell_128, cpu_image, gpu_image, hard, without};
use common::{parity_verdict, report, with_gpu};
use glam::DVec3;
use whitted::metrics::difference;
use whitted::{Image, RayOffset, Scene, SphereFormula};

#[test]
fn translated_by_1e5_renders_like_the_untranslated_box() {
    with_gpu("translated_1e5", |gpu| {
        let (expected, _) = cpu_image(&cornell_128());
        let s = hard("translated_1e5");
        assert_both_match(gpu, "translated_1e5", &s, &expected);
        common::assert_suite(gpu, "translated_1e5");
    });
}

#[test]
fn far_from_the_origin_both_backends_render_the_box_as_if_moved_near_it() {
    // Up to the format's limit of 1e15, the box moved far away (its numbers rounded to the
    // f64 grid there: 0.125 at 1e15) must render like the same rounded box moved back near
    // the origin, on both backends. The CPU reference used to trace in world coordinates and
    // part from the GPU from 1e10 on: at 1e12 57% of pixels off, at 9.99e14 78%, with the
    // walls unlit (shadow rays starting inside their own surface).
    let near = cornell_128();
    let cases: Vec<(String, Scene, Image)> = [1e9, 1e12, 9.99e14]
        .into_iter()
        .map(|off| {
            let far = near.translated(DVec3::splat(off));
            // Back by a different amount from the reference's own move to the scene's origin
            // (rules::placed), so that the expected image comes from a scene the reference
            // traces unmoved.
            let back = far.translated(near.camera.position - far.camera.position);
            assert!(whitted::rules::origin(&back).abs().max_element() < whitted::rules::PLACE_FROM);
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
        let (expected, _) = cpu_image(&cornell_128());
        for name in ["scaled_1e3", "scaled_1e-3"] {
            let s = hard(name);
            assert_both_match(gpu, name, &s, &expected);
            common::assert_suite(gpu, name);
        }
    });
}

#[test]
fn fixed_epsilons_fail_where_the_scaled_offset_holds() {
    with_gpu("fixed_epsilons", |gpu| {
        let (expected, _) = cpu_image(&cornell_128());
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
        common::assert_suite(gpu, "far_sphere");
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
        // A built-in scene (src/scenes/grazing_plane.toml), which `whitted bench` measures.
        let s = Scene::builtin("grazing_plane").unwrap();
        let expected = analytic::render(&s);
        analytic::assert_matches("grazing_plane (cpu)", &expected, &cpu_image(&s).0);
        analytic::assert_matches("grazing_plane (gpu)", &expected, &gpu_image(gpu, &s).0);
        common::assert_suite(gpu, "grazing_plane");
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
        common::assert_suite(gpu, "contact_shadows");
    });
}
