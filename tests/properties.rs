//! Property tests of bad input: arbitrary and mutated scene texts never panic the loader, and
//! random valid scenes render on the CPU without NaN. (The fuzz target in tests/fuzz does the
//! first at length; these run in the normal suite.)

use glam::DVec3;
use proptest::prelude::*;
use whitted::Render;
use whitted::{Light, Material, MaterialKind, Scene, Shape};

const EXAMPLES: [&str; 2] = [
    include_str!("scenes/format_example.toml"),
    include_str!("../src/scenes/cornell.toml"),
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(600))]

    #[test]
    fn arbitrary_text_never_panics_the_loader(text in "\\PC{0,300}") {
        let _ = Scene::from_toml_str(&text, "arbitrary.toml");
    }

    #[test]
    fn mutated_scene_files_never_panic_the_loader(
        which in 0usize..2,
        at in 0usize..4000,
        cut in 0usize..40,
        insert in prop::sample::select(vec![
            "", "nan", "-inf", "1e308", "-1", "0", "[", "]", "\"", "=", "\n", "[[objects]]\n",
            "type = \"mesh\"", "radius = ", "4294967296", "-9223372036854775809", "{}", ",",
        ]),
    ) {
        let src = EXAMPLES[which];
        let at = floor(src, at.min(src.len()));
        let end = floor(src, (at + cut).min(src.len()));
        let text = format!("{}{insert}{}", &src[..at], &src[end..]);
        if let Ok(scene) = Scene::from_toml_str(&text, "mutated.toml") {
            prop_assert!(scene.validate().is_ok());
        }
    }
}

fn floor(s: &str, mut i: usize) -> usize {
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn v3() -> impl Strategy<Value = DVec3> {
    (-3.0f64..3.0, -3.0f64..3.0, -3.0f64..3.0).prop_map(|(x, y, z)| DVec3::new(x, y, z))
}

fn material() -> impl Strategy<Value = Material> {
    (
        0u8..4,
        0.05f64..3.0,
        (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
        0.0f64..1.0,
        0.0f64..1.0,
        0.0f64..1.0,
        0.0f64..2000.0,
    )
        .prop_map(|(kind, ior, (r, g, b), ka, kd, ks, n)| {
            let kind = match kind {
                0 => MaterialKind::Diffuse,
                1 => MaterialKind::Mirror,
                2 => MaterialKind::Refractive {
                    ior,
                    fresnel: false,
                },
                _ => MaterialKind::Refractive { ior, fresnel: true },
            };
            let mut m = Material::new("m", kind);
            m.color = DVec3::new(r, g, b);
            (m.ambient, m.diffuse, m.specular, m.shininess) = (ka, kd, ks, n);
            m
        })
}

fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (v3(), 0.01f64..2.0).prop_map(|(center, radius)| Shape::Sphere { center, radius }),
        (v3(), v3())
            .prop_filter("non-zero normal", |(_, n)| n.length() > 1e-6)
            .prop_map(|(point, normal)| Shape::Plane { point, normal }),
        (v3(), v3(), v3()).prop_map(|(a, b, c)| Shape::Triangle {
            vertices: [a, b, c]
        }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_valid_scenes_render_on_the_cpu_without_nan(
        materials in prop::collection::vec(material(), 1..4),
        objects in prop::collection::vec((shape(), 0usize..4), 0..12),
        lights in prop::collection::vec((v3(), 0.0f64..3.0), 0..3),
        eye in v3(),
        target in v3(),
        fov in 1.0f64..170.0,
        samples in 1u32..5,
        max_depth in 0u32..7,
    ) {
        let mut s = Scene::new();
        for (i, mut m) in materials.into_iter().enumerate() {
            m.name = format!("m{i}");
            s.add_material(m);
        }
        let n = s.materials.len();
        for (shape, m) in objects {
            s.add_object(shape, whitted::MaterialId(m % n));
        }
        for (p, intensity) in lights {
            s.add_light(Light { intensity, ..Light::new(p) });
        }
        s.camera.position = eye + DVec3::new(0.0, 0.0, 6.0);
        s.camera.look_at = target;
        s.camera.fov = fov;
        prop_assume!(s.camera.basis().is_ok());
        s.render.width = 6;
        s.render.height = 5;
        s.render.samples = samples;
        s.render.max_depth = max_depth;
        prop_assert!(s.validate().is_ok());
        let Render { image: img, .. } = whitted::cpu::render(&s).unwrap();
        prop_assert!(img.pixels.iter().flatten().all(|v| !v.is_nan()), "NaN in {s:?}");
    }
}
