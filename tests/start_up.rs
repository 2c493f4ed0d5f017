//! Start-up: the driver a run is on (CI runs these tests on Mesa 25 and again on Mesa 22.3),
//! the driver's compile time measured as such by the warm-up dispatch, the frames of a camera
//! move sharing one pipeline (what is baked does not depend on the camera), and a new mesh of
//! a known shape sharing the pipeline of the one before.

use crate::common;

use whitted::glam::DVec3;
use whitted::gpu::{GpuRenderer, ShaderChoice};
use whitted::{Render, Scene};

/// A fresh renderer (its own pipeline cache), or None when WHITTED_SKIP_GPU=1 asks to skip.
fn fresh(test: &str) -> Option<GpuRenderer> {
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("{test}: skipped (WHITTED_SKIP_GPU=1)");
        return None;
    }
    common::quiet_headless_vulkan();
    Some(GpuRenderer::new().unwrap_or_else(|e| {
        panic!("no GPU adapter for the GPU tests: {e}\n(set WHITTED_SKIP_GPU=1 to skip them explicitly)")
    }))
}

fn small_box() -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = 48;
    s.render.height = 40;
    s
}

/// The box seen from frame `i` of a small camera move.
fn frame(i: u32) -> Scene {
    let mut s = small_box();
    let a = i as f64 * 0.03;
    s.camera.position = DVec3::new(3.9 * a.sin(), 0.05 * i as f64, 3.9 * a.cos());
    s
}

/// Without WHITTED_EXPECT_MESA it only names the driver (and fails without an adapter); CI sets
/// it for each of its two passes.
#[test]
fn the_driver_is_the_one_asked_for() {
    common::with_gpu("driver", |gpu| {
        let summary = gpu.adapter_summary();
        eprintln!("driver: {summary}");
        // CI names the Mesa version each pass must run on (.ci/run): a pass that silently
        // fell back to another driver would test the wrong one.
        if let Ok(want) = std::env::var("WHITTED_EXPECT_MESA") {
            assert!(
                summary.contains(&format!("Mesa {want}")),
                "WHITTED_EXPECT_MESA={want}, but the adapter is {summary}"
            );
        }
    });
}

#[test]
fn the_frames_of_a_camera_move_share_one_pipeline() {
    let Some(gpu) = fresh("camera_move") else {
        return;
    };
    for choice in [ShaderChoice::Auto, ShaderChoice::Baked] {
        let renders: Vec<Render> = (0..4)
            .map(|i| {
                gpu.run(&whitted::Request::new(&frame(i)).shader(choice))
                    .map(|r| r.render)
                    .unwrap()
            })
            .collect();
        // The first frame of the first choice compiles (Auto bakes the box: the two are one
        // pipeline), and the driver's part of it is measured.
        if choice == ShaderChoice::Auto {
            assert!(renders[0].stats.setup > std::time::Duration::ZERO);
            assert!(renders[0].stats.driver_compile > std::time::Duration::ZERO);
            assert!(renders[0].stats.driver_compile <= renders[0].stats.setup);
        }
        for (i, r) in renders
            .iter()
            .enumerate()
            .skip(usize::from(choice == ShaderChoice::Auto))
        {
            assert_eq!(
                r.stats.setup,
                std::time::Duration::ZERO,
                "{choice:?} frame {i} compiled"
            );
            assert_eq!(r.stats.driver_compile, std::time::Duration::ZERO);
        }
        // The camera did move: every frame's image is another.
        for i in 1..renders.len() {
            assert!(common::differing_pixels(&renders[i - 1].image, &renders[i].image) > 100);
        }
    }
    // Negative control: moving an object changes what is baked, and compiles.
    let mut moved = frame(1);
    if let whitted::Shape::Sphere { center, .. } = &mut moved.objects.last_mut().unwrap().shape {
        center.x += 0.01;
    } else {
        panic!("the box's last object is the glass sphere");
    }
    let r = gpu
        .run(&whitted::Request::new(&moved).shader(ShaderChoice::Baked))
        .map(|r| r.render)
        .unwrap();
    assert!(
        r.stats.setup > std::time::Duration::ZERO,
        "a moved sphere compiled nothing"
    );
    assert!(r.stats.driver_compile > std::time::Duration::ZERO);
}

/// The box with a glass mesh in it.
fn box_with(mesh: &[[DVec3; 3]]) -> Scene {
    let mut s = small_box();
    let glass = s
        .material_id("glass")
        .expect("the box has a glass material");
    let at = whitted::MeshTransform::new(0.3, DVec3::new(0.4, -0.6, 0.3));
    s.add_mesh(mesh, at, glass).unwrap();
    s
}

/// A new scene of a shape the renderer has compiled (the same kinds and features, another mesh
/// whose tree is of another depth) compiles nothing: the BVH's stack is sized by bucket
/// (key::stack_bucket), so the two compose one shader, and a new process finds it in the
/// driver's disk cache.
#[test]
fn a_new_mesh_of_a_known_shape_compiles_nothing() {
    let Some(gpu) = fresh("known_shape") else {
        return;
    };
    let ball = box_with(&whitted::mesh::icosphere(3));
    let ring = box_with(&whitted::mesh::torus(1.0, 0.35, 64, 32));
    let depth = |s: &Scene| whitted::gpu::layout::pack(s).unwrap().wide_depth;
    assert_ne!(depth(&ball), depth(&ring), "the two trees must differ");
    let first = gpu.run(&whitted::Request::new(&ball)).unwrap().render;
    assert!(first.stats.setup > std::time::Duration::ZERO);
    let pipelines = gpu.pipeline_count();
    let second = gpu.run(&whitted::Request::new(&ring)).unwrap().render;
    assert_eq!(
        second.stats.setup,
        std::time::Duration::ZERO,
        "the torus compiled"
    );
    assert_eq!(gpu.pipeline_count(), pipelines);
    assert!(common::differing_pixels(&first.image, &second.image) > 10);
    // Negative control: another shape (a smooth mesh) compiles.
    let mut smooth = small_box();
    let glass = smooth.material_id("glass").unwrap();
    let mesh = whitted::mesh::icosphere(3);
    let at = whitted::MeshTransform::new(0.3, DVec3::new(0.4, -0.6, 0.3));
    smooth
        .add_smooth_mesh(&mesh, &whitted::mesh::vertex_normals(&mesh), at, glass)
        .unwrap();
    let third = gpu.run(&whitted::Request::new(&smooth)).unwrap().render;
    assert!(
        third.stats.setup > std::time::Duration::ZERO,
        "a smooth mesh compiled nothing"
    );
    assert!(gpu.pipeline_count() > pipelines);
}

#[test]
fn a_moved_camera_renders_like_the_reference() {
    // The camera travels in the uniform data, not in what is baked: frames away from the
    // first still agree with the CPU, on the baked and the storage-buffer variants.
    common::with_gpu("moved_camera", |gpu| {
        for i in [3, 7] {
            let s = frame(i);
            for choice in [ShaderChoice::Baked, ShaderChoice::Specialised] {
                let (c, g) = common::render_pair(gpu, &s, choice);
                let d = whitted::metrics::difference(&c.image, &g.image).unwrap();
                common::report(&format!("frame {i} {choice:?}"), &d);
                common::verdict_within(&d, &common::Bounds::at_most(48 * 40, 2, 1, 0.5)).unwrap();
                common::assert_rays_agree(&format!("frame {i}"), c.stats.rays, g.stats.rays);
            }
        }
        // Control: a frame against its neighbour fails the same bounds.
        let (a, _) = common::render_pair(gpu, &frame(3), ShaderChoice::Baked);
        let (b, _) = common::render_pair(gpu, &frame(7), ShaderChoice::Baked);
        let d = whitted::metrics::difference(&a.image, &b.image).unwrap();
        assert!(common::verdict_within(&d, &common::Bounds::at_most(48 * 40, 2, 1, 0.5)).is_err());
    });
}
