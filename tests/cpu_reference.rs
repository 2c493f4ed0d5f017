//! The CPU reference against closed-form answers: Phong terms, shadows, mirrors, refraction
//! through a slab, the critical angle, an invisible ior-1 sphere, the depth limit, and the
//! built-in Cornell box's pixels landing where they should.

use glam::DVec3;
use whitted::Render;
use whitted::cpu::{self, Ray, Tracer};
use whitted::{Image, Light, Material, MaterialKind, Scene, Shape};

/// A 1x1 image whose only ray runs exactly along the camera's forward axis.
fn one_pixel(scene: &mut Scene) -> DVec3 {
    scene.render.width = 1;
    scene.render.height = 1;
    let Render { image: img, .. } = cpu::render(scene).unwrap();
    let p = img.get(0, 0);
    DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64)
}

fn assert_close(a: DVec3, b: DVec3, tol: f64) {
    assert!((a - b).abs().max_element() <= tol, "{a} != {b}");
}

/// A camera on +z looking at the origin, where a diffuse plane z = 0 faces it.
fn plane_scene(ka: f64, kd: f64, color: DVec3) -> Scene {
    let mut s = Scene::new();
    s.camera.position = DVec3::new(0.0, 0.0, 5.0);
    let mut m = Material::new("wall", MaterialKind::Diffuse);
    m.ambient = ka;
    m.diffuse = kd;
    m.color = color;
    let m = s.add_material(m);
    s.add_object(
        Shape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        m,
    );
    s
}

#[test]
fn a_diffuse_plane_lit_head_on_gives_ambient_plus_diffuse() {
    let c = DVec3::new(0.8, 0.5, 0.2);
    let mut s = plane_scene(0.1, 0.7, c);
    s.render.ambient = DVec3::new(0.5, 1.0, 2.0);
    let mut light = Light::new(DVec3::new(0.0, 0.0, 3.0));
    light.color = DVec3::new(1.0, 0.5, 0.25);
    light.intensity = 2.0;
    let il = light.radiance();
    s.add_light(light);
    let expected = c * (0.1 * s.render.ambient + 0.7 * il);
    // f32 output: the tolerance is the f32 rounding of values below 4.
    assert_close(one_pixel(&mut s), expected, 1e-6);
}

#[test]
fn a_point_in_shadow_gets_only_the_ambient_term() {
    let c = DVec3::new(0.8, 0.5, 0.2);
    let mut s = plane_scene(0.1, 0.7, c);
    s.add_light(Light::new(DVec3::new(0.0, 0.0, 3.0)));
    // An opaque sphere between the plane and the light; the camera moves off the light's axis
    // so that it still sees the shadowed point at the origin.
    s.camera.position = DVec3::new(3.0, 0.0, 4.0);
    let blocker = s.add_material(Material::new("blocker", MaterialKind::Diffuse));
    s.add_object(
        Shape::Sphere {
            center: DVec3::new(0.0, 0.0, 1.5),
            radius: 0.5,
        },
        blocker,
    );
    assert_close(one_pixel(&mut s), c * 0.1, 1e-7);

    // The same sphere made refractive (which does not block shadows) lets the light through.
    s.materials[blocker.0].kind = MaterialKind::Refractive {
        ior: 1.5,
        fresnel: false,
    };
    s.materials[blocker.0].shadow = false;
    assert_close(one_pixel(&mut s), c * (0.1 + 0.7), 1e-6);

    // A blocker beyond the light does not shadow it.
    s.materials[blocker.0].shadow = true;
    s.objects[1].shape = Shape::Sphere {
        center: DVec3::new(0.0, 0.0, 10.0),
        radius: 0.5,
    };
    assert_close(one_pixel(&mut s), c * (0.1 + 0.7), 1e-6);
}

#[test]
fn a_mirror_returns_tint_times_what_it_sees() {
    let mut s = Scene::new();
    s.camera.position = DVec3::new(0.0, 0.0, 5.0);
    let mut mirror = Material::new("mirror", MaterialKind::Mirror);
    (mirror.ambient, mirror.diffuse, mirror.specular) = (0.0, 0.0, 0.0);
    mirror.tint = DVec3::new(0.9, 0.6, 0.3);
    let mirror = s.add_material(mirror);
    let mut wall = Material::new("wall", MaterialKind::Diffuse);
    (wall.ambient, wall.diffuse) = (1.0, 0.0);
    wall.color = DVec3::new(0.2, 0.4, 0.8);
    let wall = s.add_material(wall);
    s.add_object(
        Shape::Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        mirror,
    );
    // Behind the camera: the mirror's ray comes straight back to it.
    s.add_object(
        Shape::Plane {
            point: DVec3::new(0.0, 0.0, 10.0),
            normal: DVec3::Z,
        },
        wall,
    );
    let expected = DVec3::new(0.9, 0.6, 0.3) * DVec3::new(0.2, 0.4, 0.8);
    assert_close(one_pixel(&mut s), expected, 1e-7);
}

fn glass(ior: f64) -> Material {
    let mut m = Material::new(
        "glass",
        MaterialKind::Refractive {
            ior,
            fresnel: false,
        },
    );
    (m.ambient, m.diffuse, m.specular) = (0.0, 0.0, 0.0);
    m
}

#[test]
fn a_ray_through_a_glass_slab_leaves_parallel_to_how_it_entered() {
    let mut s = Scene::new();
    let g = s.add_material(glass(1.5));
    // The slab -1 <= z <= 0, its two faces' normals pointing out of it.
    for (z, normal) in [(0.0, DVec3::Z), (-1.0, -DVec3::Z)] {
        s.add_object(
            Shape::Plane {
                point: DVec3::new(0.0, 0.0, z),
                normal,
            },
            g,
        );
    }
    let tracer = Tracer::new(&s).unwrap();
    for angle in [0.0f64, 10.0, 30.0, 60.0, 85.0] {
        let a = angle.to_radians();
        let d0 = DVec3::new(a.sin(), 0.0, -a.cos());
        let ray = Ray {
            origin: DVec3::new(0.0, 0.0, 2.0),
            direction: d0,
        };
        let entry = tracer.closest_hit(&ray).unwrap();
        assert!(entry.front_face);
        let (d1, _) = cpu::refract(d0, entry.normal, 1.0, 1.5).unwrap();
        // Snell: sin t = sin i / 1.5.
        assert!((d1.x - a.sin() / 1.5).abs() < 1e-12, "{angle}");
        let inside = Ray {
            origin: cpu::intersect::offset_origin(entry.point, -entry.normal, entry.scale),
            direction: d1,
        };
        let exit = tracer.closest_hit(&inside).unwrap();
        assert!(!exit.front_face);
        assert!((exit.point.z + 1.0).abs() < 1e-12);
        let (d2, _) = cpu::refract(d1, exit.normal, 1.5, 1.0).unwrap();
        assert!((d2 - d0).length() < 1e-12, "{angle}: {d2} vs {d0}");
    }
}

#[test]
fn total_internal_reflection_starts_exactly_at_the_critical_angle() {
    let critical = (1.0f64 / 1.5).asin().to_degrees();
    assert!((critical - 41.81).abs() < 0.005, "{critical}");
    let n = DVec3::Y; // facing the incoming ray inside the glass
    let dir = |deg: f64| {
        let a = deg.to_radians();
        DVec3::new(a.sin(), -a.cos(), 0.0)
    };
    assert!(cpu::refract(dir(critical - 1e-6), n, 1.5, 1.0).is_some());
    assert!(cpu::refract(dir(critical + 1e-6), n, 1.5, 1.0).is_none());
    assert!(cpu::refract(dir(41.80), n, 1.5, 1.0).is_some());
    assert!(cpu::refract(dir(41.82), n, 1.5, 1.0).is_none());
    // Entering the denser medium never reflects totally.
    assert!(cpu::refract(dir(89.9), n, 1.0, 1.5).is_some());
    // Fresnel reflectance rises to 1 at the critical angle and is (n-1)^2/(n+1)^2 head on.
    let (_, f0) = cpu::refract(dir(0.0), n, 1.0, 1.5).unwrap();
    assert!((f0 - 0.04).abs() < 1e-12, "{f0}");
    let (_, f_near) = cpu::refract(dir(critical - 1e-6), n, 1.5, 1.0).unwrap();
    assert!(f_near > 0.99, "{f_near}");
}

/// A lit diffuse floor and back wall, seen through where a sphere may stand.
fn backdrop() -> Scene {
    let mut s = Scene::new();
    s.render.width = 48;
    s.render.height = 48;
    let white = s.add_material(Material::new("white", MaterialKind::Diffuse));
    let mut red = Material::new("red", MaterialKind::Diffuse);
    red.color = DVec3::new(0.8, 0.1, 0.1);
    let red = s.add_material(red);
    s.add_object(
        Shape::Plane {
            point: DVec3::new(0.0, -1.0, 0.0),
            normal: DVec3::Y,
        },
        white,
    );
    s.add_object(
        Shape::Plane {
            point: DVec3::new(0.0, 0.0, -2.0),
            normal: DVec3::Z,
        },
        red,
    );
    s.add_light(Light::new(DVec3::new(1.0, 2.0, 2.0)));
    s
}

fn max_diff(a: &Image, b: &Image) -> f32 {
    a.pixels
        .iter()
        .zip(&b.pixels)
        .flat_map(|(p, q)| (0..3).map(move |i| (p[i] - q[i]).abs()))
        .fold(0.0, f32::max)
}

#[test]
fn a_sphere_of_ior_one_without_highlight_is_invisible() {
    let without = backdrop();
    let mut with = backdrop();
    let g = with.add_material(glass(1.0));
    with.add_object(
        Shape::Sphere {
            center: DVec3::new(0.0, -0.2, -0.5),
            radius: 0.7,
        },
        g,
    );
    let Render { image: a, .. } = cpu::render(&without).unwrap();
    let Render { image: b, stats } = cpu::render(&with).unwrap();
    let Render { stats: base, .. } = cpu::render(&without).unwrap();
    assert!(
        stats.rays > base.rays,
        "the sphere was hit and traced through"
    );
    assert!(max_diff(&a, &b) < 1e-6, "{}", max_diff(&a, &b));

    // Negative control: at ior 1.5 the same sphere is plainly visible.
    with.materials[g.0].kind = MaterialKind::Refractive {
        ior: 1.5,
        fresnel: false,
    };
    let Render { image: c, .. } = cpu::render(&with).unwrap();
    assert!(max_diff(&a, &c) > 0.1);
}

#[test]
fn depth_zero_turns_a_mirror_into_its_local_term() {
    let mut as_mirror = backdrop();
    let mut m = Material::new("shiny", MaterialKind::Mirror);
    (m.ambient, m.diffuse, m.specular, m.shininess) = (0.2, 0.3, 0.5, 20.0);
    let id = as_mirror.add_material(m);
    as_mirror.add_object(
        Shape::Sphere {
            center: DVec3::new(0.0, -0.3, -0.5),
            radius: 0.6,
        },
        id,
    );
    as_mirror.render.max_depth = 0;
    let mut as_diffuse = as_mirror.clone();
    as_diffuse.materials[id.0].kind = MaterialKind::Diffuse;
    let Render { image: a, .. } = cpu::render(&as_mirror).unwrap();
    let Render { image: b, .. } = cpu::render(&as_diffuse).unwrap();
    assert_eq!(a, b);
    // With depth the mirror adds its reflection.
    as_mirror.render.max_depth = 1;
    let Render { image: c, .. } = cpu::render(&as_mirror).unwrap();
    assert!(max_diff(&a, &c) > 0.05);
}

#[test]
fn a_ray_that_hits_nothing_returns_the_background() {
    let mut s = Scene::new();
    s.render.background = DVec3::new(0.1, 0.2, 0.3);
    assert_close(one_pixel(&mut s), DVec3::new(0.1, 0.2, 0.3), 1e-7);
}

#[test]
fn highlights_follow_phong_and_are_not_tinted() {
    // Light and camera on the normal: R = V, so the highlight is ks * Il whatever n is.
    for n in [0.0, 1.0, 50.0, 1000.0] {
        let mut s = plane_scene(0.0, 0.0, DVec3::new(1.0, 0.0, 0.0));
        s.materials[0].specular = 0.5;
        s.materials[0].shininess = n;
        s.add_light(Light::new(DVec3::new(0.0, 0.0, 3.0)));
        assert_close(one_pixel(&mut s), DVec3::splat(0.5), 1e-6);
    }
}

#[test]
fn samples_average_stratified_positions_deterministically() {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = 24;
    s.render.height = 24;
    s.render.samples = 9;
    let Render {
        image: a,
        stats: sa,
    } = cpu::render(&s).unwrap();
    let Render { image: b, .. } = cpu::render(&s).unwrap();
    assert_eq!(a, b, "the same scene renders to the same bits");
    s.render.samples = 1;
    let Render {
        image: c,
        stats: sc,
    } = cpu::render(&s).unwrap();
    assert!(sa.rays > 8 * sc.rays);
    assert!(max_diff(&a, &c) > 0.05, "supersampling changes edge pixels");
}

#[test]
fn the_cornell_box_pixels_land_where_they_should() {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = 64;
    s.render.height = 64;
    let Render { image: img, stats } = cpu::render(&s).unwrap();
    assert_eq!(img.non_finite_count(), 0);
    assert!(stats.rays > 64 * 64);
    let is_red = |p: [f32; 3]| p[0] > 2.0 * p[1] && p[0] > 2.0 * p[2] && p[0] > 0.05;
    let is_green = |p: [f32; 3]| p[1] > 2.0 * p[0] && p[1] > 2.0 * p[2] && p[1] > 0.05;
    let is_grey = |p: [f32; 3]| (p[0] - p[1]).abs() < 1e-6 && (p[1] - p[2]).abs() < 1e-6;
    // Left wall at mid height, right wall, back wall centre.
    assert!(is_red(img.get(4, 28)), "{:?}", img.get(4, 28));
    assert!(is_green(img.get(59, 28)), "{:?}", img.get(59, 28));
    let back = img.get(32, 24);
    assert!(is_grey(back) && back[0] > 0.1, "{back:?}");
    // The open front shows the black background in the corners beyond the box.
    assert_eq!(img.get(0, 0), [0.0, 0.0, 0.0]);
    // The mirror sphere (centre projected to x = 22.7, y = 44.4, radius 8.3 pixels) reflects
    // the box: among its pixels some are red (the left wall), some green (the right wall).
    let mut red = 0;
    let mut green = 0;
    for y in 37..52 {
        for x in 16..30 {
            let p = img.get(x, y);
            red += is_red(p) as u32;
            green += is_green(p) as u32;
        }
    }
    assert!(
        red > 3 && green > 3,
        "mirror shows red {red}, green {green}"
    );
}
