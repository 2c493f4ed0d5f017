//! The BVH against the flat loop: the same closest hit for the same rays (random triangle and
//! sphere soups with random rays, and meshes with rays aimed exactly at shared vertices and
//! edges), and a closed mesh around the camera shows no background on either backend.

use crate::common;

use glam::DVec3;
use whitted::Render;
use whitted::cpu::{Ray, Tracer, intersect};
use whitted::{Light, Material, MaterialKind, Scene, Shape};

/// A small deterministic generator (SplitMix64), so that failures reproduce.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn point(&mut self, scale: f64) -> DVec3 {
        DVec3::new(self.next(), self.next(), self.next()) * 2.0 * scale - DVec3::splat(scale)
    }
}

fn flat_closest(scene: &Scene, ray: &Ray) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for (i, o) in scene.objects.iter().enumerate() {
        let t_max = best.map_or(f64::INFINITY, |b| whitted::cpu::tie_limit(b.1));
        if let Some(h) = intersect::intersect(&o.shape, ray, t_max)
            && best.is_none_or(|(j, t)| whitted::cpu::wins_tie(h.t, i as u32, t, j as u32))
        {
            best = Some((i, h.t));
        }
    }
    best
}

fn assert_same_hits(scene: &Scene, rays: &[Ray]) {
    let tracer = Tracer::new(scene).unwrap();
    assert!(tracer.has_bvh());
    for (k, ray) in rays.iter().enumerate() {
        let flat = flat_closest(scene, ray);
        let bvh = tracer.closest_hit(ray).map(|h| (h.object, h.distance));
        match (flat, bvh) {
            (None, None) => {}
            (Some((i, t)), Some((j, u))) => {
                // The tie rule makes the choice independent of the order objects are tested in.
                assert_eq!((i, t), (j, u), "ray {k}: object and distance");
            }
            other => panic!("ray {k}: flat and BVH disagree: {other:?}"),
        }
    }
}

fn soup_scene(rng: &mut Rng, triangles: usize, spheres: usize) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new("m", MaterialKind::Diffuse));
    for _ in 0..triangles {
        let c = rng.point(3.0);
        let size = 0.05 + 0.5 * rng.next();
        s.add_object(
            Shape::Triangle {
                vertices: [
                    c + rng.point(size),
                    c + rng.point(size),
                    c + rng.point(size),
                ],
            },
            m,
        );
    }
    for _ in 0..spheres {
        s.add_object(
            Shape::Sphere {
                center: rng.point(3.0),
                radius: 0.05 + 0.3 * rng.next(),
            },
            m,
        );
    }
    s.add_object(
        Shape::Plane {
            point: DVec3::new(0.0, -3.5, 0.0),
            normal: DVec3::Y,
        },
        m,
    );
    s
}

#[test]
fn bvh_and_flat_loop_agree_on_random_soups() {
    let mut rng = Rng(7);
    for case in 0..12 {
        let scene = soup_scene(&mut rng, 70 + case * 40, case * 5);
        let rays: Vec<Ray> = (0..400)
            .map(|_| {
                let origin = rng.point(5.0);
                let target = rng.point(2.0);
                Ray {
                    origin,
                    direction: (target - origin).normalize(),
                }
            })
            .collect();
        assert_same_hits(&scene, &rays);
    }
}

#[test]
fn bvh_and_flat_loop_agree_on_rays_through_shared_vertices_and_edges() {
    let mut s = Scene::new();
    let m = s.add_material(Material::new("m", MaterialKind::Diffuse));
    let mesh = whitted::mesh::icosphere(3);
    for t in &mesh {
        s.add_object(Shape::Triangle { vertices: *t }, m);
    }
    let mut rays = Vec::new();
    for t in mesh.iter().step_by(7) {
        for target in [t[0], (t[0] + t[1]) * 0.5, (t[1] + t[2]) * 0.5] {
            for origin in [
                DVec3::new(0.1, 0.2, 5.0),
                DVec3::ZERO,
                DVec3::new(-3.0, 1.0, 0.5),
            ] {
                rays.push(Ray {
                    origin,
                    direction: (target - origin).normalize(),
                });
            }
        }
    }
    assert_same_hits(&s, &rays);
    // From the centre every ray hits the closed mesh.
    let tracer = Tracer::new(&s).unwrap();
    for r in rays.iter().filter(|r| r.origin == DVec3::ZERO) {
        assert!(
            tracer.closest_hit(r).is_some(),
            "a ray escaped through {:?}",
            r.direction
        );
    }
}

/// An icosphere of 20,480 triangles around the camera, lit from inside.
fn inside_icosphere() -> Scene {
    let mut s = Scene::new();
    s.render.width = 96;
    s.render.height = 71;
    s.render.background = DVec3::new(1.0, 0.0, 1.0);
    s.camera.position = DVec3::new(0.1, -0.05, 0.2);
    s.camera.look_at = DVec3::new(0.5, 0.3, -1.0);
    s.camera.fov = 100.0;
    let m = s.add_material(Material::new("m", MaterialKind::Diffuse));
    for t in whitted::mesh::icosphere(5) {
        s.add_object(
            Shape::Triangle {
                vertices: t.map(|v| v * 3.0),
            },
            m,
        );
    }
    s.add_light(Light::new(DVec3::new(0.0, 1.0, 0.0)));
    s
}

#[test]
fn a_closed_mesh_around_the_camera_never_shows_the_background() {
    let s = inside_icosphere();
    assert_eq!(s.object_count(), 20_480);
    let Render { image: img, .. } = whitted::cpu::render(&s).unwrap();
    let leaks = img.pixels.iter().filter(|p| **p == [1.0, 0.0, 1.0]).count();
    assert_eq!(leaks, 0, "cpu: {leaks} pixels show the background");
    common::with_gpu("closed_mesh_gpu", |gpu| {
        let Render { image: g, .. } = gpu.render(&s).unwrap();
        let leaks = g.pixels.iter().filter(|p| **p == [1.0, 0.0, 1.0]).count();
        assert_eq!(leaks, 0, "gpu: {leaks} pixels show the background");
        common::assert_parity_within(gpu, "closed_icosphere", &s, common::Bounds::EXACT);
    });
}

#[test]
fn gpu_parity_on_a_mesh_scene() {
    common::with_gpu("mesh_parity", |gpu| {
        let mut s = Scene::new();
        s.render.width = 128;
        s.render.height = 97;
        s.render.max_depth = 3;
        s.camera.position = DVec3::new(0.0, 1.5, 3.5);
        s.camera.look_at = DVec3::new(0.0, 0.0, 0.0);
        let mut gold = Material::new("gold", MaterialKind::Diffuse);
        gold.color = DVec3::new(0.9, 0.6, 0.2);
        gold.specular = 0.4;
        let gold = s.add_material(gold);
        let mut chrome = Material::new("chrome", MaterialKind::Mirror);
        (chrome.ambient, chrome.diffuse) = (0.0, 0.1);
        let chrome = s.add_material(chrome);
        let floor = s.add_material(Material::new("floor", MaterialKind::Diffuse));
        for t in whitted::mesh::torus(1.0, 0.35, 60, 30) {
            s.add_object(Shape::Triangle { vertices: t }, gold);
        }
        for t in whitted::mesh::icosphere(2) {
            s.add_object(
                Shape::Triangle {
                    vertices: t.map(|v| v * 0.5 + DVec3::new(0.0, 0.2, 0.0)),
                },
                chrome,
            );
        }
        s.add_object(
            Shape::Sphere {
                center: DVec3::new(1.4, 0.1, 0.8),
                radius: 0.3,
            },
            chrome,
        );
        s.add_object(
            Shape::Plane {
                point: DVec3::new(0.0, -0.4, 0.0),
                normal: DVec3::Y,
            },
            floor,
        );
        s.add_light(Light::new(DVec3::new(2.0, 4.0, 3.0)));
        assert!(Tracer::new(&s).unwrap().has_bvh());
        // 0 pixels over 1/255 placed at the camera; at the scene's own origin (issue 24) 1,
        // largest error 0.025 (a silhouette pixel): held at 2.
        let bounds = common::Bounds::at_most(12_416, 2, 0, 0.05);
        common::assert_parity_within(gpu, "mesh_scene", &s, bounds);
    });
}

#[test]
fn a_mesh_beyond_the_storage_buffer_limit_is_refused_before_allocating() {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("storage_limit: skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    // A device that allows 1 MiB per storage buffer, and 30,000 triangles (1.4 MB of them).
    common::quiet_headless_vulkan();
    let small = whitted::GpuRenderer::with_limits(|mut l| {
        l.max_storage_buffer_binding_size = 1 << 20;
        l
    })
    .expect("no GPU adapter (set WHITTED_SKIP_GPU=1 to skip)");
    let mut s = whitted::bench::mesh_scene(30_000, 32, 24);
    s.render.width = 32;
    match small.render(&s) {
        Err(whitted::Error::Limits(msg)) => {
            assert!(
                msg.contains("triangles") && msg.contains("storage-buffer limit"),
                "{msg}"
            );
        }
        other => panic!("expected a Limits error, got {:?}", other.map(|r| r.stats)),
    }
    // The same scene renders on a device with the adapter's own limits.
    let Render { image: img, .. } = common::gpu().expect("adapter").render(&s).unwrap();
    assert_eq!(img.non_finite_count(), 0);
}

#[test]
fn a_glass_mesh_with_fresnel_trees_through_the_bvh_matches_the_reference() {
    common::with_gpu("glass_mesh", |gpu| {
        let mut s = whitted::bench::mesh_scene(2_000, 96, 73);
        let mut glass = Material::new(
            "glass",
            MaterialKind::Refractive {
                ior: 1.5,
                fresnel: true,
            },
        );
        (glass.ambient, glass.diffuse, glass.specular) = (0.0, 0.0, 0.5);
        let g = s.add_material(glass);
        for o in &mut s.objects {
            if matches!(o.shape, Shape::Triangle { .. }) {
                o.material = g;
            }
        }
        s.render.max_depth = 6;
        s.render.background = DVec3::new(0.2, 0.3, 0.5);
        assert!(Tracer::new(&s).unwrap().has_bvh());
        // Measured [3 over 1/255, 0 over 0.1, largest 0.0226] placed at the camera: fresnel
        // weights summed in f32; at the scene's own origin (issue 24) [2, 2, 0.113]: two deep
        // fresnel paths that f32 and f64 send to different sides of a silhouette.
        let bounds = common::Bounds::at_most(7008, 4, 2, 0.15);
        common::assert_parity_within(gpu, "glass_torus_fresnel", &s, bounds);
    });
}
