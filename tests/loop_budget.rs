//! The loop budget on the GPU (src/gpu/budget.rs): a fresnel glass mesh at depth 10 and 16
//! samples, the scene kind whose rays llvmpipe's loop limiter used to cut, matches the CPU in
//! image and ray count; a budget so small that every pixel suspends and resumes hundreds of
//! times renders the same image bit for bit; and without the budget (the negative control,
//! WHITTED_FAULT=unbounded-loops) the same render loses rays, which `compare` reports and fails.

use crate::common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{assert_rays_agree, report, with_gpu, write_failure_images};
use whitted::Render;
use whitted::gpu::GpuRenderer;
use whitted::metrics::difference;

/// Writes a glass scene with a mesh as users bring one (an OBJ file: an icosphere of 1,280
/// triangles, slightly squashed) into `dir`: fresnel glass, max_depth 10, 16 samples, two
/// lights, a floor plane and two coloured quads behind. Returns the scene file.
fn glass_mesh_scene(dir: &Path, size: u32) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut obj = String::new();
    for (i, t) in whitted::mesh::icosphere(3).iter().enumerate() {
        for v in t {
            obj += &format!("v {} {} {}\n", v.x, 0.8 * v.y, v.z);
        }
        obj += &format!("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    }
    std::fs::write(dir.join("glass_mesh.obj"), obj).unwrap();
    let scene = format!(
        r#"[render]
width = {size}
height = {size}
samples = 16
max_depth = 10
background = [0.05, 0.05, 0.08]

[camera]
position = [0, 0.3, 3.2]
look_at = [0, -0.1, 0]
fov = 40

[materials.glass]
type = "refractive"
color = [1, 1, 1]
ambient = 0
diffuse = 0
specular = 0.5
shininess = 60
ior = 1.5
fresnel = true

[materials.floor]
type = "diffuse"
color = [0.7, 0.7, 0.7]

[materials.red]
type = "diffuse"
color = [0.8, 0.2, 0.2]

[materials.blue]
type = "diffuse"
color = [0.2, 0.3, 0.8]

[[objects]]
type = "mesh"
file = "glass_mesh.obj"
material = "glass"
scale = 0.7
translate = [0, -0.2, 0]

[[objects]]
type = "plane"
point = [0, -1, 0]
normal = [0, 1, 0]
material = "floor"

[[objects]]
type = "quad"
corner = [-2, -1, -1.5]
u = [1.5, 0, 0]
v = [0, 2.5, 0]
material = "red"

[[objects]]
type = "quad"
corner = [0.5, -1, -1.5]
u = [1.5, 0, 0]
v = [0, 2.5, 0]
material = "blue"

[[lights]]
position = [1.5, 2, 2]
intensity = 0.8

[[lights]]
position = [-2, 1.5, 1]
intensity = 0.5
"#
    );
    let path = dir.join("glass_mesh.toml");
    std::fs::write(&path, scene).unwrap();
    path
}

fn tmp(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name)
}

/// The bounds of this scene: f32 and f64 part on different sides of the silhouette of a
/// faceted glass body traced 10 levels deep, a few pixels in a thousand (measured on lavapipe:
/// 18 of 4,096 at 64x64, all on the silhouette ring, none over 0.1).
const MAX_SHARE_OVER_1_255: f64 = 0.01;

#[test]
fn a_fresnel_glass_mesh_matches_the_reference_in_image_and_ray_count() {
    with_gpu("glass_mesh", |gpu| {
        let path = glass_mesh_scene(&tmp("glass_mesh"), 64);
        let scene = whitted::Scene::load(&path).unwrap();
        let plan = gpu.plan(&scene, Default::default()).unwrap();
        let (cpu, g) = common::render_pair(gpu, &scene, Default::default());
        let (expected, cpu, actual, g) = (cpu.image, cpu.stats, g.image, g.stats);
        let d = difference(&expected, &actual).unwrap();
        report("glass_mesh", &d);
        eprintln!("glass_mesh: {plan:?}");
        let share = d.over_1_255 as f64 / d.pixels as f64;
        if share > MAX_SHARE_OVER_1_255 || d.over_0_1 > 0 || d.non_finite_b > 0 {
            let paths = write_failure_images("glass_mesh", &expected, &actual);
            panic!("glass_mesh: GPU differs from the CPU: {d:?}; images: {paths:?}");
        }
        assert_rays_agree("glass_mesh", cpu.rays, g.rays);
    });
}

#[test]
fn a_tiny_budget_changes_nothing() {
    with_gpu("tiny_budget", |_| {
        // A renderer of its own: the budget belongs to the renderer.
        common::quiet_headless_vulkan();
        let tiny = GpuRenderer::new().unwrap().with_loop_budget(1);
        let gpu = common::gpu().unwrap();
        let mut scenes = vec![(
            "glass_mesh",
            whitted::Scene::load(glass_mesh_scene(&tmp("tiny_budget"), 24)).unwrap(),
        )];
        let mut fresnel = common::scene("parity/fresnel.toml");
        (fresnel.render.width, fresnel.render.height) = (40, 30);
        fresnel.render.samples = 4;
        scenes.push(("fresnel", fresnel));
        let mut box_ = whitted::Scene::builtin("cornell").unwrap();
        (box_.render.width, box_.render.height) = (32, 32);
        box_.render.samples = 9;
        scenes.push(("cornell", box_));
        // Smooth shading: the shading normal is part of the resume record.
        let mut smooth = whitted::Scene::builtin("cornell").unwrap();
        (smooth.render.width, smooth.render.height) = (24, 24);
        let glass = smooth.material_id("glass").unwrap();
        smooth
            .objects
            .retain(|o| !matches!(o.shape, whitted::Shape::Sphere { .. }) || o.material != glass);
        let at = whitted::glam::DVec3::new(0.5, -0.6, 0.3);
        for t in whitted::mesh::icosphere(2) {
            smooth.add_object(
                whitted::Shape::smooth_triangle(t.map(|p| at + 0.4 * p), t),
                glass,
            );
        }
        scenes.push(("smooth_glass", smooth));
        // Instances: a query suspended inside an instance's mesh goes on there (its exit
        // mark on the stored traversal stack says which).
        let mut shelf = common::scene("instances/shelf.toml");
        (shelf.render.width, shelf.render.height) = (24, 24);
        scenes.push(("instances", shelf));
        for (name, s) in &scenes {
            let Render {
                image: a,
                stats: sa,
            } = gpu.render(s).unwrap();
            let Render {
                image: b,
                stats: sb,
            } = tiny.render(s).unwrap();
            let plan = tiny.plan(s, Default::default()).unwrap();
            eprintln!(
                "{name}: {} rays; budget {} -> {}: {} -> {} dispatches",
                sa.rays,
                gpu.plan(s, Default::default()).unwrap().budget,
                plan.budget,
                sa.dispatches,
                sb.dispatches
            );
            assert!(plan.budget < 300, "{plan:?}");
            // The least budget really did make pixels suspend, again and again.
            assert!(sb.dispatches >= 10 * sa.dispatches, "{sa:?} {sb:?}");
            assert_eq!(sa.rays, sb.rays, "{name}: rays");
            assert!(
                a.pixels == b.pixels,
                "{name}: the image changed with the budget; {:?}",
                write_failure_images(&format!("tiny_budget_{name}"), &a, &b)
            );
        }
    });
}

/// A budget that a few samples fit in: a tile's later dispatches begin each suspended pixel's
/// sample in progress again with the variant without records (each of them finishes a sample
/// or more), so the resumable variant is never compiled, and the image is the same bit for
/// bit. The least budget (no sample fits) is the control: it needs the resumable variant.
#[test]
fn a_budget_of_a_few_samples_restarts_without_records() {
    with_gpu("few_samples_budget", |gpu| {
        let mut s = whitted::Scene::builtin("cornell").unwrap();
        (s.render.width, s.render.height, s.render.samples) = (24, 16, 16);
        let Render {
            image: a,
            stats: sa,
        } = gpu.render(&s).unwrap();
        let few = GpuRenderer::new().unwrap().with_loop_budget(60);
        let Render {
            image: b,
            stats: sb,
        } = few.render(&s).unwrap();
        eprintln!(
            "few_samples: {} -> {} dispatches, {} pipeline(s)",
            sa.dispatches,
            sb.dispatches,
            few.pipeline_count()
        );
        assert!(sb.dispatches >= 3 * sa.dispatches, "{sa:?} {sb:?}");
        assert_eq!(
            few.pipeline_count(),
            1,
            "the resumable variant was compiled"
        );
        assert_eq!(sa.rays, sb.rays);
        assert!(
            a.pixels == b.pixels,
            "the image changed with the budget; {:?}",
            write_failure_images("few_samples_budget", &a, &b)
        );
        let least = GpuRenderer::new().unwrap().with_loop_budget(1);
        let Render { image: c, .. } = least.render(&s).unwrap();
        assert_eq!(least.pipeline_count(), 2, "the least budget needs records");
        assert!(a.pixels == c.pixels);
    });
}

/// The old symptom, as the negative control: the same glass mesh with the loop budget lifted
/// loses rays under llvmpipe's loop cap, and `compare` says so and fails. On an adapter
/// without a loop cap nothing is lost, and the check says so.
#[test]
fn without_the_budget_rays_are_lost_and_compare_fails() {
    with_gpu("unbounded_loops", |gpu| {
        if gpu.loop_cap().is_none() {
            eprintln!("unbounded_loops: this adapter has no loop cap; nothing to lose");
            return;
        }
        let dir = tmp("unbounded_loops");
        let path = glass_mesh_scene(&dir, 48);
        let run = |args: &[&str], fault: Option<&str>| {
            let mut c = Command::new(env!("CARGO_BIN_EXE_whitted"));
            c.args(args).arg(&path);
            if let Some(f) = fault {
                c.env("WHITTED_FAULT", f);
            }
            let out = c.output().unwrap();
            let stdout = String::from_utf8_lossy(&out.stdout).to_string();
            let stderr = String::from_utf8_lossy(&out.stderr).to_string();
            (out.status.code(), stdout, stderr)
        };
        // Without the budget and without the self-check: the image of old, rays missing;
        // compare finds them missing and fails.
        let (code, stdout, stderr) = run(&["compare"], Some("unbounded-loops-unchecked"));
        eprintln!("{stdout}{stderr}");
        assert_eq!(code, Some(3), "{stdout}{stderr}");
        assert!(stderr.contains("rays differ"), "{stderr}");
        // Without the budget, with the self-check: the render fails in one line and writes
        // nothing.
        let out = dir.join("unbounded.png");
        let _ = std::fs::remove_file(&out);
        let o = out.to_str().unwrap();
        let (code, _, stderr) = run(&["render", "-o", o], Some("unbounded-loops"));
        assert_ne!(code, Some(0), "{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
        assert!(stderr.contains("gave up rays"), "{stderr}");
        assert!(!out.exists());
        // With the budget: all there.
        let (code, stdout, stderr) = run(&["compare"], None);
        assert_eq!(code, Some(0), "{stdout}{stderr}");
        assert!(stdout.contains("rays (cpu / gpu)"), "{stdout}");
    });
}
