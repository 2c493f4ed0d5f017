//! The mesh runs of `whitted bench`: `--scaling` (a torus of 1e3 to 1e6 triangles) and
//! `--meshes` (meshes with the statistics of real models in the Cornell box), each scene timed
//! on both backends with its BVH build, packing, GPU memory and traversal work per ray.

use std::time::Instant;

use glam::DVec3;

use super::{Options, timed};
use crate::gpu::{GpuRenderer, ShaderChoice};
use crate::scene::Shape;
use crate::{Backend, Result, Scene};

/// One mesh scene of the scaling or meshes run.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleRow {
    /// The mesh and its material.
    pub name: String,
    /// The GPU's traversal ([`crate::Traversal::name`]).
    pub accel: String,
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Time to build the BVH, in milliseconds.
    pub build_ms: f64,
    /// Time to pack the scene for the GPU (the BVH build included), in milliseconds.
    pub pack_ms: f64,
    /// Median GPU render time in milliseconds (compile excluded): warm.
    pub gpu_ms: f64,
    /// The scene's first GPU render in a new renderer, in milliseconds: shader composition,
    /// the driver's compile (cold where its cache is off or empty, as `whitted bench` makes
    /// it) and the render.
    pub gpu_first_ms: f64,
    /// Of the first render, the driver's compile, in milliseconds.
    pub gpu_driver_ms: f64,
    /// Median CPU render time in milliseconds.
    pub cpu_ms: f64,
    /// Rays of one render.
    pub rays: u64,
    /// GPU memory the scene takes (triangles, BVH nodes and references), per triangle.
    pub gpu_bytes_per_triangle: f64,
    /// The GPU's loop budget spent per ray ([`crate::RenderStats::loops`]).
    pub loops_per_ray: f64,
    /// BVH nodes the GPU visited per ray.
    pub nodes_per_ray: f64,
    /// Primitives the GPU tested per ray.
    pub prims_per_ray: f64,
    /// Share of pixels where the GPU image is more than 1/255 off the CPU's.
    pub over_1_255: f64,
}

/// A torus of about `triangles` triangles on a floor, lit, seen at `width` x `height`.
pub fn mesh_scene(triangles: usize, width: u32, height: u32) -> Scene {
    use crate::{Light, Material, MaterialKind};
    let mut s = Scene::new();
    s.render.width = width;
    s.render.height = height;
    s.camera.position = DVec3::new(0.0, 1.8, 3.2);
    s.camera.look_at = DVec3::new(0.0, 0.0, 0.0);
    let mut gold = Material::new("gold", MaterialKind::Diffuse);
    gold.color = DVec3::new(0.9, 0.6, 0.2);
    gold.specular = 0.4;
    let gold = s.add_material(gold);
    let floor = s.add_material(Material::new("floor", MaterialKind::Diffuse));
    for t in crate::scene::mesh::torus_with(triangles) {
        s.add_object(Shape::Triangle { vertices: t }, gold);
    }
    s.add_object(
        Shape::Plane {
            point: DVec3::new(0.0, -0.4, 0.0),
            normal: DVec3::Y,
        },
        floor,
    );
    s.add_light(Light::new(DVec3::new(2.0, 4.0, 3.0)));
    s
}

/// The scaling run: a mesh at each triangle count, its BVH build time, GPU and CPU render time
/// and GPU memory per triangle.
pub fn scaling(
    gpu: &GpuRenderer,
    counts: &[usize],
    options: &Options,
    log: &mut dyn FnMut(&ScaleRow),
) -> Result<Vec<ScaleRow>> {
    let mut rows = Vec::new();
    for &n in counts {
        let mut s = mesh_scene(n, options.width, options.height);
        s.render.samples = options.samples;
        for &accel in &options.accels {
            s.render.accel = accel;
            let row = measure_mesh(gpu, "torus", &s, options)?;
            log(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Times one mesh scene on both backends: BVH build and packing, GPU (first render in a
/// renderer of its own, then warm) and CPU render, memory and traversal work per ray, and the
/// difference of the two images.
fn measure_mesh(gpu: &GpuRenderer, name: &str, s: &Scene, options: &Options) -> Result<ScaleRow> {
    let t = Instant::now();
    let bvh = crate::bvh::Bvh::build(&s.objects);
    let build_ms = t.elapsed().as_secs_f64() * 1e3;
    drop(bvh);
    let hardware = gpu.hardware(s.render.accel)?;
    let t = Instant::now();
    let packed = crate::gpu::layout::pack_tree(s, hardware)?;
    let pack_ms = t.elapsed().as_secs_f64() * 1e3;
    let tris = packed.triangles.len();
    // A tree of triangles alone binds no reference list (the leaf slot is the triangle).
    let refs = if packed.spheres.is_empty() {
        0
    } else {
        std::mem::size_of_val(packed.refs.as_slice())
    };
    // The hardware traversal binds no tree of its own, and builds its structures from a box
    // per primitive (the driver's structures themselves are not counted: wgpu does not say).
    let tree = if hardware {
        let boxes = packed.spheres.len() + packed.triangles.len();
        boxes * std::mem::size_of::<crate::gpu::accel::Aabb>()
    } else {
        std::mem::size_of_val(packed.wide.as_slice()) + refs
    };
    let bytes = std::mem::size_of_val(packed.triangles.as_slice()) + tree;
    // A renderer of its own, so that the first render compiles as a new process's would.
    let fresh = gpu.fresh()?;
    let g = timed(options.runs, Backend::Gpu(&fresh, ShaderChoice::Auto), s)?;
    drop(fresh);
    let c = timed(options.runs.min(3), Backend::Cpu, s)?;
    let d = crate::metrics::difference(&c.image, &g.image)?;
    Ok(ScaleRow {
        name: name.to_string(),
        accel: g.traversal.name().to_string(),
        triangles: tris,
        build_ms,
        pack_ms,
        gpu_ms: g.median_ms,
        gpu_first_ms: g.first_ms,
        gpu_driver_ms: g.first_driver_ms,
        cpu_ms: c.median_ms,
        rays: g.rays,
        gpu_bytes_per_triangle: bytes as f64 / tris.max(1) as f64,
        loops_per_ray: g.loops as f64 / g.rays.max(1) as f64,
        nodes_per_ray: g.nodes as f64 / g.rays.max(1) as f64,
        prims_per_ray: g.prims as f64 / g.rays.max(1) as f64,
        over_1_255: 1.0 - d.share_within_1_255(),
    })
}

/// The meshes of `whitted bench --meshes`: shapes with the statistics of real models - a bumpy
/// scan-like sphere of 2e4 and 8e4 triangles, a torus knot of 1e4 and 1e5, 1e4 slivers, a dense
/// cluster of 1e4.
pub fn bench_meshes() -> Vec<(&'static str, crate::scene::mesh::Triangles)> {
    use crate::scene::mesh::*;
    vec![
        ("bumpy sphere", bumpy_sphere(5)),
        ("bumpy sphere", bumpy_sphere(6)),
        ("torus knot", torus_knot(250, 20)),
        ("torus knot", torus_knot(1250, 40)),
        ("slivers", slivers(10_000)),
        ("cluster", cluster(10_000)),
    ]
}

/// A mesh (scaled so that its bounding box's longest side is 1.1, resting on the floor) in the
/// Cornell box without its spheres, of `kind` "diffuse", "mirror" or "glass".
pub fn box_with_mesh(
    mesh: &crate::scene::mesh::Triangles,
    kind: &str,
    width: u32,
    height: u32,
) -> Result<Scene> {
    use crate::{Material, MaterialKind};
    let mut s = Scene::builtin("cornell")?;
    s.objects
        .retain(|o| !matches!(o.shape, Shape::Sphere { .. }));
    s.render.width = width;
    s.render.height = height;
    let mut m = match kind {
        "mirror" => Material::new("mesh", MaterialKind::Mirror),
        "glass" => Material::new(
            "mesh",
            MaterialKind::Refractive {
                ior: 1.5,
                fresnel: false,
            },
        ),
        _ => Material::new("mesh", MaterialKind::Diffuse),
    };
    if kind != "diffuse" {
        (m.ambient, m.diffuse, m.specular, m.shininess) = (0.0, 0.0, 0.5, 50.0);
    }
    let id = s.add_material(m);
    for vertices in in_the_box(mesh) {
        s.add_object(Shape::Triangle { vertices }, id);
    }
    Ok(s)
}

/// `mesh` scaled so that its bounding box's longest side is 1.1 and moved to rest on the
/// floor of the Cornell box, centred (how [`box_with_mesh`] places it).
pub fn in_the_box(mesh: &crate::scene::mesh::Triangles) -> crate::scene::mesh::Triangles {
    let (lo, hi) = mesh.iter().flatten().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let scale = 1.1 / (hi - lo).max_element().max(1e-9);
    let centre = (lo + hi) * 0.5;
    let at = DVec3::new(0.0, -1.0 + 0.55 + 0.01, 0.0);
    mesh.iter()
        .map(|t| t.map(|p| (p - centre) * scale + at))
        .collect()
}

/// The meshes run: every mesh of [`bench_meshes`] in the box, diffuse, mirror and glass. With
/// `export`, each scene is also written there for renderers to compare with
/// ([`export`](crate::bench::export())).
pub fn meshes(
    gpu: &GpuRenderer,
    options: &Options,
    export: Option<&std::path::Path>,
    log: &mut dyn FnMut(&ScaleRow),
) -> Result<Vec<ScaleRow>> {
    let mut rows = Vec::new();
    for (name, mesh) in bench_meshes() {
        for kind in ["diffuse", "mirror", "glass"] {
            let mut s = box_with_mesh(&mesh, kind, options.width, options.height)?;
            s.render.samples = options.samples;
            let label = format!("{name} {kind}");
            if let Some(dir) = export {
                let slug = format!("{}-{}", label.replace(' ', "_"), s.objects.len());
                super::export(&s, &dir.join(slug))?;
            }
            for &accel in &options.accels {
                s.render.accel = accel;
                let row = measure_mesh(gpu, &label, &s, options)?;
                log(&row);
                rows.push(row);
            }
        }
    }
    Ok(rows)
}
