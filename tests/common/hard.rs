//! Helpers of the hard-case tests (tests/hard_numerics.rs, tests/hard_geometry.rs): the scenes
//! of tests/scenes/hard/, the box they are derived from, each backend's image with no NaN/Inf,
//! both backends against an expected image, and a closed-form renderer for diffuse scenes.

use super::{Bounds, report, verdict_within};
use glam::DVec3;
use whitted::Render;
use whitted::metrics::difference;
use whitted::{GpuRenderer, Image, Scene, Shape, cpu};

pub fn hard(name: &str) -> Scene {
    super::scene(&format!("hard/{name}.toml"))
}

/// The built-in box at the size of the derived hard scenes (128x128: the corner edges run
/// through pixel centres, and the tie rule makes both backends pick the same wall there).
pub fn cornell_128() -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = 128;
    s.render.height = 128;
    s
}

pub fn cpu_image(s: &Scene) -> (Image, u64) {
    let Render { image: img, stats } = cpu::render(s).unwrap();
    assert_eq!(img.non_finite_count(), 0, "CPU NaN/Inf");
    (img, stats.rays)
}

pub fn gpu_image(gpu: &GpuRenderer, s: &Scene) -> (Image, u64) {
    let Render { image: img, stats } = gpu.render(s).unwrap();
    assert_eq!(img.non_finite_count(), 0, "GPU NaN/Inf");
    (img, stats.rays)
}

/// Both backends' images of `s` against `expected` under the default parity bounds.
pub fn assert_both_match(gpu: &GpuRenderer, name: &str, s: &Scene, expected: &Image) {
    assert_both_match_within(gpu, name, s, expected, Bounds::DEFAULT);
}

/// Both backends' images of `s` against `expected` within `bounds`.
pub fn assert_both_match_within(
    gpu: &GpuRenderer,
    name: &str,
    s: &Scene,
    expected: &Image,
    bounds: Bounds,
) {
    for (backend, img) in [("cpu", cpu_image(s).0), ("gpu", gpu_image(gpu, s).0)] {
        let d = difference(expected, &img).unwrap();
        report(&format!("{name} ({backend})"), &d);
        if let Err(why) = verdict_within(&d, &bounds) {
            let paths = super::write_failure_images(&format!("{name}-{backend}"), expected, &img);
            panic!("{name} on the {backend}: {why}; images: {paths:?}");
        }
    }
}
/// A closed-form renderer for scenes of diffuse spheres and planes lit by point lights (no
/// secondary rays, no highlights), written independently of both backends, in f64 without any
/// ray offset. It returns, per pixel, the colour and whether the pixel is near an edge (a
/// silhouette, a shadow boundary, a terminator), where rounding may legitimately flip it.
pub mod analytic {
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
                // (Its scenes are made of spheres and planes only.)
                _ => panic!("the analytic renderer has spheres and planes only"),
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
                    _ => unreachable!("spheres and planes only"),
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
/// `s` without the objects at `indices`.
pub fn without(s: &Scene, indices: &[usize]) -> Scene {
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
