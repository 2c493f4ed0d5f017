//! The hardware traversal (`[render] accel = "hardware"`, docs/architecture.md "Traversals"): ray queries
//! through acceleration structures of padded boxes, every candidate tested with the project's
//! own tests. On lavapipe (Mesa 25, which has ray queries) it must agree with the CPU reference
//! within each parity scene's bounds, with the same ray counts, and with the software
//! traversal's image (the same f32 tests in another order); the scenes are small, since
//! lavapipe's ray queries are slower than the software traversal. On an adapter without ray
//! queries (Mesa 22.3's lavapipe, Debian bookworm's own) each test checks instead that the
//! hardware traversal is refused in one clear line, said once for the run
//! (common::has_ray_queries); WHITTED_SKIP_HARDWARE=1 skips them, and WHITTED_EXPECT_MESA=25.
//! (CI) fails them where the ray queries are gone.

use crate::common;

use common::{Bounds, assert_parity_within, differing_pixels, scene, verdict_within, with_gpu};
use whitted::glam::DVec3;
use whitted::gpu::{GpuRenderer, ShaderChoice};
use whitted::{Accel, Scene, Traversal};

fn on(mut s: Scene, accel: Accel) -> Scene {
    s.render.accel = accel;
    s
}

/// Runs `body` with a GPU that has ray queries; on one without them, checks the one-line
/// refusal instead (common::has_ray_queries says so once); WHITTED_SKIP_HARDWARE=1 skips.
fn with_hardware(test: &str, body: impl FnOnce(&GpuRenderer)) {
    with_gpu(test, |gpu| {
        if std::env::var("WHITTED_SKIP_HARDWARE").as_deref() == Ok("1") {
            eprintln!("{test}: skipped (WHITTED_SKIP_HARDWARE=1)");
        } else if common::has_ray_queries(gpu) {
            body(gpu);
        } else {
            refused_without_ray_queries(gpu);
        }
    });
}

/// On an adapter without ray queries: `accel = "hardware"` fails before anything is rendered,
/// in the library and in the binary (one line, naming the adapter and what to use instead);
/// `auto` renders on the software traversal.
fn refused_without_ray_queries(gpu: &GpuRenderer) {
    let s = on(cornell(16), Accel::Hardware);
    let e = gpu.render(&s).unwrap_err().to_string();
    assert!(
        e.contains("needs ray queries") && e.contains("accel = \"software\"") && !e.contains('\n'),
        "{e}"
    );
    let auto = gpu.render(&on(cornell(16), Accel::Auto)).unwrap();
    assert_eq!(auto.stats.traversal, Traversal::Software);
    let out = std::env::temp_dir().join(format!("whitted-hw-{}.png", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_whitted"))
        .args([
            "render", "cornell", "--width", "16", "--height", "16", "--accel", "hardware", "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && !out.exists(), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("needs ray queries"), "{err}");
}

fn cornell(size: u32) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = size;
    s.render.height = size;
    s
}

fn small(mut s: Scene, size: u32) -> Scene {
    s.render.width = size;
    s.render.height = size;
    s
}

/// The parity scenes with triangles, the tie scenes and the instanced shelf, each with the
/// bounds its software-traversal test holds (tests/parity.rs, tests/ties.rs, tests/instances.rs).
fn scenes() -> Vec<(&'static str, Scene, Bounds)> {
    vec![
        ("cornell_128", cornell(128), Bounds::EXACT),
        (
            "cornell_256",
            cornell(256),
            Bounds::at_most(256 * 256, 3, 1, 0.4),
        ),
        (
            "mirror_chain",
            scene("parity/mirror_chain.toml"),
            Bounds::at_most(96 * 96, 2, 0, 0.05),
        ),
        (
            "glass_in_out",
            scene("parity/glass_in_out.toml"),
            Bounds::EXACT,
        ),
        (
            "total_internal",
            scene("parity/total_internal.toml"),
            Bounds::EXACT,
        ),
        (
            "fresnel",
            scene("parity/fresnel.toml"),
            Bounds::at_most(96 * 96, 8, 0, 0.05),
        ),
        (
            "triangles_planes",
            scene("parity/triangles_planes.toml"),
            Bounds::EXACT,
        ),
        (
            "supersampled",
            scene("parity/supersampled.toml"),
            Bounds::EXACT,
        ),
        (
            "box_corners",
            small(scene("hard/box_corners.toml"), 96),
            Bounds::DEFAULT,
        ),
        // The tie test's corners through pixel centres (tests/ties.rs) far from the world's
        // origin: the boxes' margin follows the scene's extent from its own origin.
        (
            "box_corners_65+1e5",
            small(scene("hard/box_corners.toml"), 65).translated(DVec3::splat(1e5)),
            Bounds::EXACT,
        ),
        (
            "cornell_128+1e5",
            cornell(128).translated(DVec3::splat(1e5)),
            Bounds::DEFAULT,
        ),
        (
            "wedge_60",
            small(scene("hard/wedge_60.toml"), 96),
            Bounds::DEFAULT,
        ),
        (
            "closed_box_inside",
            small(scene("hard/closed_box_inside.toml"), 96),
            Bounds::DEFAULT,
        ),
        (
            "flat_glass",
            small(scene("flat_glass.toml"), 96),
            Bounds::DEFAULT,
        ),
        (
            "shelf",
            small(scene("instances/shelf.toml"), 128),
            Bounds::DEFAULT,
        ),
    ]
}

#[test]
fn the_hardware_traversal_agrees_with_the_reference_and_the_software_traversal() {
    with_hardware("hardware_parity", |gpu| {
        for (name, s, bounds) in scenes() {
            let hw = on(s.clone(), Accel::Hardware);
            let d = assert_parity_within(gpu, &format!("{name} (hardware)"), &hw, bounds);
            let h = gpu.render(&hw).unwrap();
            assert_eq!(h.stats.traversal, Traversal::Hardware, "{name}");
            // No node of the project's own tree is visited: the structures found the candidates.
            assert_eq!(h.stats.nodes, 0, "{name}");
            let sw = gpu.render(&on(s, Accel::Software)).unwrap();
            assert_eq!(sw.stats.traversal, Traversal::Software, "{name}");
            let apart = differing_pixels(&h.image, &sw.image);
            eprintln!(
                "{name}: hardware against software traversal: {apart} px apart, rays {} / {}; \
                 against the CPU: {} over 1/255",
                h.stats.rays, sw.stats.rays, d.over_1_255
            );
            // The same tests in f32 on both traversals: only the order candidates come in can
            // part them (a tie chain), and here it does not.
            assert_eq!(apart, 0, "{name}: hardware and software traversals differ");
            assert_eq!(h.stats.rays, sw.stats.rays, "{name}");
        }
    });
}

/// A mesh of whitted::mesh in the Cornell box (bench::box_with_mesh), 64x64; `smooth` shades
/// it with normals from the box's centre (the meshes are sphere-like), `fresnel` makes the
/// glass's fresnel split.
fn mesh_in_box(mesh: &whitted::mesh::Triangles, kind: &str, smooth: bool, fresnel: bool) -> Scene {
    let mut s = whitted::bench::box_with_mesh(mesh, kind, 64, 64).unwrap();
    let id = s.material_id("mesh").unwrap();
    if fresnel {
        s.materials[id.0].kind = whitted::MaterialKind::Refractive {
            ior: 1.5,
            fresnel: true,
        };
    }
    if smooth {
        let placed = whitted::bench::in_the_box(mesh);
        let centre = whitted::glam::DVec3::new(0.0, -1.0 + 0.56, 0.0);
        s.objects.retain(|o| o.material != id);
        for t in placed {
            let normals = t.map(|p| (p - centre).normalize());
            s.add_object(whitted::Shape::smooth_triangle(t, normals), id);
        }
    }
    s
}

#[test]
fn real_meshes_on_the_hardware_traversal() {
    // Meshes with the statistics of real models (bench --meshes), 10k-100k triangles: glass
    // with and without fresnel, mirror and matte, smooth and flat. The hardware traversal
    // renders them bit for bit like the software one, with the same rays; against the CPU
    // both are off where f32 and f64 part on sub-pixel triangles seen through glass (measured
    // at most 4 pixels of 4096 over 1/255 in bench --meshes at 64x64).
    with_hardware("hardware_meshes", |gpu| {
        use whitted::mesh::{bumpy_sphere, cluster, torus_knot};
        let scenes = [
            (
                "bumpy sphere 20k smooth fresnel glass",
                mesh_in_box(&bumpy_sphere(5), "glass", true, true),
            ),
            (
                "torus knot 100k flat glass",
                mesh_in_box(&torus_knot(1250, 40), "glass", false, false),
            ),
            (
                "bumpy sphere 80k smooth mirror",
                mesh_in_box(&bumpy_sphere(6), "mirror", true, false),
            ),
            (
                "cluster 10k flat matte",
                mesh_in_box(&cluster(10_000), "diffuse", false, false),
            ),
        ];
        for (name, s) in scenes {
            let cpu = whitted::cpu::render(&s).unwrap();
            let h = gpu.render(&on(s.clone(), Accel::Hardware)).unwrap();
            let sw = gpu.render(&on(s, Accel::Software)).unwrap();
            let d = whitted::metrics::difference(&cpu.image, &h.image).unwrap();
            let apart = differing_pixels(&h.image, &sw.image);
            let file = format!("hardware {name}.png").replace(' ', "_");
            h.image.save(common::artifacts_dir().join(file)).unwrap();
            eprintln!(
                "{name}: hardware against software {apart} px apart, rays {} / {} / cpu {}; \
                 against the CPU {} over 1/255, {} over 0.1",
                h.stats.rays, sw.stats.rays, cpu.stats.rays, d.over_1_255, d.over_0_1
            );
            assert_eq!(h.stats.traversal, Traversal::Hardware);
            assert_eq!(apart, 0, "{name}");
            assert_eq!(h.stats.rays, sw.stats.rays, "{name}");
            // Secondary rays fresnel spawns on either side of a silhouette: measured 0.096%
            // apart on the smooth fresnel sphere, on both traversals alike.
            let rel = (h.stats.rays as f64 - cpu.stats.rays as f64).abs() / cpu.stats.rays as f64;
            assert!(rel <= 0.002, "{name}: rays {rel}");
            verdict_within(&d, &Bounds::at_most(64 * 64, 8, 2, 1.0))
                .unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    });
}

#[test]
fn degenerate_triangles_on_the_hardware_traversal() {
    // Needles and zero-area triangles (tests/hard_geometry.rs): the software traversal tests
    // this scene of 8 primitives in its flat loop, in the objects' order, the hardware one in
    // its tree's order, so the tie chains along the needles can end apart. Measured at 64x64:
    // 3 pixels over 1/255 against the CPU in software, 2 in hardware, the same rays; the
    // hardware traversal is held to no more than the software one's.
    with_hardware("hardware_degenerate", |gpu| {
        let s = scene("hard/degenerate_triangles.toml");
        let cpu = whitted::cpu::render(&s).unwrap();
        let apart = |accel| {
            let g = gpu.render(&on(s.clone(), accel)).unwrap();
            let d = whitted::metrics::difference(&cpu.image, &g.image).unwrap();
            (d.over_1_255, g.stats.rays)
        };
        let (sw, sw_rays) = apart(Accel::Software);
        let (hw, hw_rays) = apart(Accel::Hardware);
        eprintln!("degenerate_triangles: over 1/255 software {sw}, hardware {hw}");
        assert!(hw <= sw && sw <= 3, "software {sw}, hardware {hw}");
        assert_eq!((sw_rays, hw_rays), (cpu.stats.rays, cpu.stats.rays));
    });
}

/// A negative control: `gpu`'s render of `wrong` against the CPU reference of `right` fails
/// the default parity bounds.
fn assert_seen(what: &str, right: &Scene, gpu: &GpuRenderer, wrong: &Scene) {
    let cpu = whitted::cpu::render(right).unwrap();
    let g = gpu.render(wrong).unwrap();
    let d = whitted::metrics::difference(&cpu.image, &g.image).unwrap();
    eprintln!("{what}: {} px over 1/255", d.over_1_255);
    assert!(
        verdict_within(&d, &Bounds::DEFAULT).is_err(),
        "{what} passed: {d:?}"
    );
}

#[test]
fn a_wrong_placement_on_the_hardware_traversal_is_seen() {
    // The negative control: the shelf with one instance moved by 1e-3 against the reference of
    // the unmoved shelf fails the same bounds the test above holds.
    with_hardware("hardware_negative_control", |gpu| {
        let s = small(scene("instances/shelf.toml"), 128);
        let mut moved = on(s.clone(), Accel::Hardware);
        moved.instances[2].transform.translate.x += 1e-3;
        assert_seen("a moved instance", &s, gpu, &moved);
    });
}

#[test]
fn structures_placed_apart_from_the_instance_records_are_seen() {
    // The negative control of the structures themselves: the fault shifted-placements moves
    // each instance's entry in the top level a tenth of the scene's extent off where the
    // instance record (which the shader's own tests use) puts it; the hardware then culls
    // triangles the tests would hit, and the shelf fails its bounds.
    with_hardware("hardware_shifted_placements", |_| {
        let s = on(small(scene("instances/shelf.toml"), 64), Accel::Hardware);
        let faulty = GpuRenderer::new()
            .unwrap()
            .with_fault(Some(whitted::gpu::Fault::ShiftedPlacements));
        assert_seen("shifted placements", &s, &faulty, &s);
    });
}

#[test]
fn every_shader_variant_and_primitive_kind_on_the_hardware_traversal() {
    // The generic variant (every kind compiled in, empty kinds bound to one zeroed element)
    // and scenes of one kind: spheres alone, planes alone (a top level that names nothing),
    // triangles alone; each bit for bit like the software traversal.
    with_hardware("hardware_variants", |gpu| {
        let spheres = small(scene("parity/glass_in_out.toml"), 48);
        let mut only_spheres = spheres.clone();
        only_spheres
            .objects
            .retain(|o| matches!(o.shape, whitted::Shape::Sphere { .. }));
        let mut only_planes = spheres.clone();
        only_planes
            .objects
            .retain(|o| matches!(o.shape, whitted::Shape::Plane { .. }));
        let mut only_triangles = small(scene("parity/triangles_planes.toml"), 48);
        only_triangles
            .objects
            .retain(|o| !matches!(o.shape, whitted::Shape::Plane { .. }));
        assert!(!only_spheres.objects.is_empty() && !only_planes.objects.is_empty());
        assert!(!only_triangles.objects.is_empty());
        for (name, s) in [
            ("spheres", &only_spheres),
            ("planes", &only_planes),
            ("triangles", &only_triangles),
        ] {
            for choice in [ShaderChoice::Auto, ShaderChoice::Generic] {
                let render = |accel| {
                    whitted::Backend::Gpu(gpu, choice)
                        .render(&on(s.clone(), accel), &|_, _| {})
                        .unwrap()
                };
                let (h, sw) = (render(Accel::Hardware), render(Accel::Software));
                assert_eq!(h.stats.traversal, Traversal::Hardware);
                assert_eq!(
                    differing_pixels(&h.image, &sw.image),
                    0,
                    "{name} {choice:?}"
                );
                assert_eq!(h.stats.rays, sw.stats.rays, "{name} {choice:?}");
            }
        }
        // A baked shader has no hardware traversal: an error with hardware, software with auto.
        let baked = whitted::Backend::Gpu(gpu, ShaderChoice::Baked);
        let e = baked
            .render(&on(only_spheres.clone(), Accel::Hardware), &|_, _| {})
            .unwrap_err()
            .to_string();
        assert!(e.contains("cannot run a baked shader"), "{e}");
        let auto = baked
            .render(&on(only_spheres, Accel::Auto), &|_, _| {})
            .unwrap();
        assert_eq!(auto.stats.traversal, Traversal::Software);
    });
}

#[test]
fn a_tiny_loop_budget_changes_nothing_on_the_hardware_traversal() {
    // A query is answered in one call; the step loop suspends around it.
    with_hardware("hardware_loop_budget", |gpu| {
        let s = on(small(scene("instances/shelf.toml"), 48), Accel::Hardware);
        let whole = gpu.render(&s).unwrap();
        // (Raised to the least that lets every state make progress.)
        let tiny = GpuRenderer::new().unwrap().with_loop_budget(1);
        let cut = tiny.render(&s).unwrap();
        eprintln!(
            "tiny budget: {} -> {} dispatches, budget {} -> {}",
            whole.stats.dispatches,
            cut.stats.dispatches,
            gpu.plan(&s, Default::default()).unwrap().budget,
            tiny.plan(&s, Default::default()).unwrap().budget
        );
        // Measured: 2 -> 5 dispatches, a budget of 16777216 -> 64.
        assert!(tiny.plan(&s, Default::default()).unwrap().budget < 300);
        assert!(
            cut.stats.dispatches >= 2 * whole.stats.dispatches,
            "{:?}",
            cut.stats
        );
        assert_eq!(differing_pixels(&whole.image, &cut.image), 0);
        assert_eq!(whole.stats.rays, cut.stats.rays);
    });
}

#[test]
fn auto_takes_the_software_traversal_on_a_cpu_adapter() {
    with_gpu("accel_auto", |gpu| {
        let r = gpu.render(&on(cornell(32), Accel::Auto)).unwrap();
        if gpu.adapter_info().device_type == wgpu::DeviceType::Cpu {
            assert_eq!(r.stats.traversal, Traversal::Software);
        }
        assert!(!gpu.hardware(Accel::Software).unwrap());
    });
}

#[test]
fn adapter_limits_refuse_a_scene_in_one_line_before_anything_is_built() {
    with_hardware("hardware_limits", |_| {
        let s = on(small(scene("instances/shelf.toml"), 16), Accel::Hardware);
        let few = GpuRenderer::with_limits(|mut l| {
            l.max_tlas_instance_count = 4;
            l
        })
        .unwrap();
        let e = few.render(&s).unwrap_err().to_string();
        assert!(
            e.contains("8 instances") && e.contains("at most 4") && !e.contains('\n'),
            "{e}"
        );
        let small_blas = GpuRenderer::with_limits(|mut l| {
            l.max_blas_primitive_count = 100;
            l
        })
        .unwrap();
        let e = small_blas.render(&s).unwrap_err().to_string();
        assert!(e.contains("1280 boxes") && e.contains("at most 100"), "{e}");
    });
}
