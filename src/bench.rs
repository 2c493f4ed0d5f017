//! `whitted bench`: speed against error. Every configuration is timed (a warm-up render, then
//! the median of several; compile time apart) and its image measured against a converged f64
//! CPU reference of the same family: 1024 samples for the sample counts, depth 64 for the
//! depth limits, the same settings for numerics, precision and shader variants.

use std::time::Instant;

use glam::DVec3;

use crate::gpu::{GpuRenderer, ShaderChoice};
use crate::image::error_report;
use crate::scene::{RayOffset, Shape, SphereFormula};
use crate::{Image, RenderStats, Result, Scene, cpu};

/// What to measure.
#[derive(Clone, Debug)]
pub struct Options {
    /// Image width of every render.
    pub width: u32,
    /// Image height of every render.
    pub height: u32,
    /// Timed renders per configuration, after one warm-up.
    pub runs: usize,
    /// Samples per pixel of the converged reference for the sample-count family.
    pub reference_samples: u32,
}

impl Default for Options {
    /// 160x135: width - height odd, so that no pixel centre lies exactly on an edge of the
    /// Cornell box where two walls tie (see tests/hard_cases.rs).
    fn default() -> Self {
        Options {
            width: 160,
            height: 135,
            runs: 5,
            reference_samples: 1024,
        }
    }
}

/// One measured configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    /// The scene's name.
    pub scene: String,
    /// "gpu" or "cpu".
    pub backend: &'static str,
    /// Which trade it belongs to: samples, depth, min_weight, numerics, precision, shader.
    pub family: &'static str,
    /// The configuration within the family.
    pub config: String,
    /// Median render time in milliseconds (compile excluded).
    pub ms: f64,
    /// The warm-up render's extra time over the median: shader compilation and pipeline
    /// creation, in milliseconds (GPU only).
    pub compile_ms: Option<f64>,
    /// Rays traced by one render.
    pub rays: u64,
    /// Millions of rays per second at the median time.
    pub mrays_per_s: f64,
    /// RMSE against the family's reference.
    pub rmse: f64,
    /// Mean FLIP against the family's reference.
    pub flip: f32,
    /// Share of pixels more than 1/255 off the reference on some channel.
    pub over_1_255: f64,
}

/// A change to a scene's settings that makes one configuration.
type Tweak = fn(&mut Scene);

/// Timing of one configuration: its image, warm-up and median time, rays.
struct Timed {
    image: Image,
    first_ms: f64,
    median_ms: f64,
    rays: u64,
    loops: u64,
    nodes: u64,
    prims: u64,
}

/// Times renders: the warm-up and the median, each without the scene's preparation (BVH build
/// and packing, which the scaling run reports on its own), so that they are tracing times plus,
/// for the warm-up, any shader compilation.
fn timed(runs: usize, mut render: impl FnMut() -> Result<(Image, RenderStats)>) -> Result<Timed> {
    let ms = |s: &RenderStats| s.elapsed.saturating_sub(s.build).as_secs_f64() * 1e3;
    let (image, stats) = render()?;
    let first_ms = ms(&stats);
    let mut times = Vec::new();
    for _ in 0..runs {
        let (_, s) = render()?;
        times.push(ms(&s));
    }
    times.sort_by(f64::total_cmp);
    let median_ms = if times.is_empty() {
        first_ms
    } else {
        times[times.len() / 2]
    };
    Ok(Timed {
        image,
        first_ms,
        median_ms,
        rays: stats.rays,
        loops: stats.loops,
        nodes: stats.nodes,
        prims: stats.prims,
    })
}

/// `scene` moved by `by` along every axis, camera and lights included
/// ([`Scene::translated`]).
pub fn translated(scene: &Scene, by: f64) -> Scene {
    scene.translated(DVec3::splat(by))
}

/// Measures every configuration of every scene, calling `log` with a line as each finishes.
pub fn run(
    gpu: &GpuRenderer,
    scenes: &[(String, Scene)],
    options: &Options,
    log: &mut dyn FnMut(&Row),
) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    let mut push = |row: Row, rows: &mut Vec<Row>| {
        log(&row);
        rows.push(row);
    };
    for (name, scene) in scenes {
        let mut base = scene.clone();
        base.render.width = options.width;
        base.render.height = options.height;
        base.render.samples = 1;
        let row = |backend, family, config: String, t: &Timed, reference: &Image| -> Result<Row> {
            let rep = error_report(reference, &t.image)?;
            Ok(Row {
                scene: name.clone(),
                backend,
                family,
                config,
                ms: t.median_ms,
                compile_ms: (backend == "gpu").then(|| (t.first_ms - t.median_ms).max(0.0)),
                rays: t.rays,
                mrays_per_s: t.rays as f64 / (t.median_ms * 1e-3).max(1e-9) / 1e6,
                rmse: rep.difference.rmse,
                flip: rep.flip_mean,
                over_1_255: 1.0 - rep.difference.share_within_1_255(),
            })
        };
        let gpu_render = |s: &Scene, choice: ShaderChoice| {
            let s = s.clone();
            move || gpu.render_with(&s, choice, &|_, _| {})
        };
        let cpu_render = |s: &Scene| {
            let s = s.clone();
            move || cpu::render(&s)
        };

        // Sample counts against a converged reference.
        let mut reference = base.clone();
        reference.render.samples = options.reference_samples;
        let (converged, _) = cpu::render(&reference)?;
        let mut cpu_at_16 = None;
        for n in [1, 4, 16, 64] {
            let mut s = base.clone();
            s.render.samples = n;
            let g = timed(options.runs, gpu_render(&s, ShaderChoice::Auto))?;
            push(
                row("gpu", "samples", format!("{n} spp"), &g, &converged)?,
                &mut rows,
            );
            let c = timed(options.runs, cpu_render(&s))?;
            push(
                row("cpu", "samples", format!("{n} spp"), &c, &converged)?,
                &mut rows,
            );
            if n == 16 {
                cpu_at_16 = Some(c.image);
            }
        }

        // Depth limits against depth 64.
        let mut deep = base.clone();
        deep.render.max_depth = 64;
        let (deepest, _) = cpu::render(&deep)?;
        for d in [1, 2, 3, 5, 8] {
            let mut s = base.clone();
            s.render.max_depth = d;
            let g = timed(options.runs, gpu_render(&s, ShaderChoice::Auto))?;
            push(
                row("gpu", "depth", format!("depth {d}"), &g, &deepest)?,
                &mut rows,
            );
        }

        // Adaptive tree depth against the full tree (min_weight 0), at the scene's own depth
        // and at least 8, where trees are worth cutting; only on scenes where some weight
        // falls below 1 (fresnel glass, or a tint under 1), since elsewhere it cuts nothing.
        let mut full = base.clone();
        full.render.max_depth = full.render.max_depth.max(8);
        let cuttable = full.materials.iter().any(|m| match m.kind {
            crate::MaterialKind::Diffuse => false,
            crate::MaterialKind::Refractive { fresnel: true, .. } => true,
            _ => m.tint.abs().max_element() < 1.0,
        });
        let (uncut, _) = cpu::render(&full)?;
        let weights: &[(&str, f64)] = if cuttable {
            &[
                ("0", 0.0),
                ("1/1024", 1.0 / 1024.0),
                ("1/255", 1.0 / 255.0),
                ("1/64", 1.0 / 64.0),
            ]
        } else {
            &[]
        };
        for &(label, w) in weights {
            let mut s = full.clone();
            s.render.min_weight = w;
            let config = format!("min_weight {label}");
            let g = timed(options.runs, gpu_render(&s, ShaderChoice::Auto))?;
            push(
                row("gpu", "min_weight", config.clone(), &g, &uncut)?,
                &mut rows,
            );
            let c = timed(options.runs, cpu_render(&s))?;
            push(row("cpu", "min_weight", config, &c, &uncut)?, &mut rows);
        }

        // f32 on the GPU against the f64 reference at the same settings.
        let (exact, _) = cpu::render(&base)?;
        let g = timed(options.runs, gpu_render(&base, ShaderChoice::Auto))?;
        push(
            row("gpu", "precision", "f32 gpu".into(), &g, &exact)?,
            &mut rows,
        );

        // How the scene reaches the shader, at 16 samples.
        if let Some(cpu16) = &cpu_at_16 {
            let mut s = base.clone();
            s.render.samples = 16;
            for (label, choice) in [
                ("generic", ShaderChoice::Generic),
                ("specialised", ShaderChoice::Specialised),
                ("baked", ShaderChoice::Baked),
            ] {
                let g = timed(options.runs, gpu_render(&s, choice))?;
                push(row("gpu", "shader", label.into(), &g, cpu16)?, &mut rows);
            }
        }

        // Robust numerics against the naive variants, on the box and the box moved by 1e5.
        if name == "cornell" {
            for (tag, s) in [("", base.clone()), (" +1e5", translated(&base, 1e5))] {
                let (exact, _) = cpu::render(&s)?;
                let variants: [(&str, Tweak); 6] = [
                    ("robust", |_| {}),
                    ("naive sphere", |s| {
                        s.render.numerics.sphere = SphereFormula::Naive
                    }),
                    ("eps 1e-3", |s| {
                        s.render.numerics.offset = RayOffset::Fixed(1e-3)
                    }),
                    ("eps 1e-4", |s| {
                        s.render.numerics.offset = RayOffset::Fixed(1e-4)
                    }),
                    ("eps 1e-5", |s| {
                        s.render.numerics.offset = RayOffset::Fixed(1e-5)
                    }),
                    ("world f32", |s| s.render.numerics.camera_relative = false),
                ];
                for (label, apply) in variants {
                    let mut v = s.clone();
                    apply(&mut v);
                    let g = timed(options.runs, gpu_render(&v, ShaderChoice::Auto))?;
                    push(
                        row("gpu", "numerics", format!("{label}{tag}"), &g, &exact)?,
                        &mut rows,
                    );
                }
            }
        }
    }
    Ok(rows)
}

/// The rows as CSV, one line per configuration under a header.
pub fn csv(rows: &[Row]) -> String {
    let mut out = String::from(
        "scene,backend,family,config,ms,compile_ms,rays,mrays_per_s,rmse,mean_flip,share_over_1_255\n",
    );
    for r in rows {
        out.push_str(&format!(
            "{},{},{},{},{:.3},{},{},{:.3},{:.6e},{:.6e},{:.6}\n",
            r.scene,
            r.backend,
            r.family,
            r.config,
            r.ms,
            r.compile_ms.map_or(String::new(), |c| format!("{c:.1}")),
            r.rays,
            r.mrays_per_s,
            r.rmse,
            r.flip,
            r.over_1_255
        ));
    }
    out
}

/// The error-against-time plot of a run, encoded for `path`: SVG when its name ends in .svg,
/// else PNG (or EXR). Per scene, RMSE against median milliseconds, log-log, the sweeps (against
/// their converged references) and the checks (against the CPU at the same settings) in two
/// panels, one colour per family and backend.
pub fn plot(rows: &[Row], options: &Options, path: &std::path::Path) -> Result<Vec<u8>> {
    crate::plot::bench(rows, options, path)
}

/// Checks the plot's file name (.svg, .png or .exr) and that its folder exists.
pub fn check_plot_path(path: &std::path::Path) -> Result<()> {
    crate::plot::check_path(path)
}

/// One mesh scene of the scaling or meshes run.
#[derive(Clone, Debug, PartialEq)]
pub struct ScaleRow {
    /// The mesh and its material.
    pub name: String,
    /// Triangles in the mesh.
    pub triangles: usize,
    /// Time to build the BVH, in milliseconds.
    pub build_ms: f64,
    /// Time to pack the scene for the GPU (the BVH build included), in milliseconds.
    pub pack_ms: f64,
    /// Median GPU render time in milliseconds (compile excluded).
    pub gpu_ms: f64,
    /// Median CPU render time in milliseconds.
    pub cpu_ms: f64,
    /// Rays of one render.
    pub rays: u64,
    /// GPU memory the scene takes (triangles, BVH nodes and references), per triangle.
    pub gpu_bytes_per_triangle: f64,
    /// The GPU's loop budget spent per ray ([`RenderStats::loops`]).
    pub loops_per_ray: f64,
    /// BVH nodes the GPU visited per ray.
    pub nodes_per_ray: f64,
    /// Primitives the GPU tested per ray.
    pub prims_per_ray: f64,
    /// Share of pixels where the GPU image is more than 1/255 off the CPU's.
    pub over_1_255: f64,
}

/// The rows of the scaling or meshes run as CSV, one line per scene under a header.
pub fn scale_csv(rows: &[ScaleRow]) -> String {
    let mut csv = String::from(
        "mesh,triangles,build_ms,pack_ms,gpu_ms,cpu_ms,rays,gpu_bytes_per_triangle,loops_per_ray,share_over_1_255,nodes_per_ray,prims_per_ray\n",
    );
    for r in rows {
        csv.push_str(&format!(
            "{},{},{:.2},{:.2},{:.2},{:.2},{},{:.2},{:.2},{:.6},{:.2},{:.2}\n",
            r.name,
            r.triangles,
            r.build_ms,
            r.pack_ms,
            r.gpu_ms,
            r.cpu_ms,
            r.rays,
            r.gpu_bytes_per_triangle,
            r.loops_per_ray,
            r.over_1_255,
            r.nodes_per_ray,
            r.prims_per_ray
        ));
    }
    csv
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
    for t in crate::mesh::torus_with(triangles) {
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
        let s = mesh_scene(n, options.width, options.height);
        let row = measure_mesh(gpu, "torus", &s, options)?;
        log(&row);
        rows.push(row);
    }
    Ok(rows)
}

/// Times one mesh scene on both backends: BVH build and packing, GPU and CPU render, memory
/// and traversal work per ray, and the difference of the two images.
fn measure_mesh(gpu: &GpuRenderer, name: &str, s: &Scene, options: &Options) -> Result<ScaleRow> {
    let t = Instant::now();
    let bvh = crate::bvh::Bvh::build(&s.objects);
    let build_ms = t.elapsed().as_secs_f64() * 1e3;
    drop(bvh);
    let t = Instant::now();
    let packed = crate::gpu::layout::pack(s)?;
    let pack_ms = t.elapsed().as_secs_f64() * 1e3;
    let tris = packed.triangles.len();
    // A tree of triangles alone binds no reference list (the leaf slot is the triangle).
    let refs = if packed.spheres.is_empty() {
        0
    } else {
        std::mem::size_of_val(packed.refs.as_slice())
    };
    let bytes = std::mem::size_of_val(packed.triangles.as_slice())
        + std::mem::size_of_val(packed.wide.as_slice())
        + refs;
    let g = timed(options.runs, || {
        gpu.render_with(s, ShaderChoice::Auto, &|_, _| {})
    })?;
    let c = timed(options.runs.min(3), || cpu::render(s))?;
    let d = crate::image::difference(&c.image, &g.image)?;
    Ok(ScaleRow {
        name: name.to_string(),
        triangles: tris,
        build_ms,
        pack_ms,
        gpu_ms: g.median_ms,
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
pub fn bench_meshes() -> Vec<(&'static str, crate::mesh::Triangles)> {
    use crate::mesh::*;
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
    mesh: &crate::mesh::Triangles,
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
    let (lo, hi) = mesh.iter().flatten().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let scale = 1.1 / (hi - lo).max_element().max(1e-9);
    let centre = (lo + hi) * 0.5;
    let at = DVec3::new(0.0, -1.0 + 0.55 + 0.01, 0.0);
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
    for t in mesh {
        s.add_object(
            Shape::Triangle {
                vertices: t.map(|p| (p - centre) * scale + at),
            },
            id,
        );
    }
    Ok(s)
}

/// The meshes run: every mesh of [`bench_meshes`] in the box, diffuse, mirror and glass. With
/// `export`, each scene is also written there for renderers to compare with ([`export`]).
pub fn meshes(
    gpu: &GpuRenderer,
    options: &Options,
    export: Option<&std::path::Path>,
    log: &mut dyn FnMut(&ScaleRow),
) -> Result<Vec<ScaleRow>> {
    let mut rows = Vec::new();
    for (name, mesh) in bench_meshes() {
        for kind in ["diffuse", "mirror", "glass"] {
            let s = box_with_mesh(&mesh, kind, options.width, options.height)?;
            let label = format!("{name} {kind}");
            if let Some(dir) = export {
                let slug = format!("{}-{}", label.replace(' ', "_"), s.objects.len());
                self::export(&s, &dir.join(slug))?;
            }
            let row = measure_mesh(gpu, &label, &s, options)?;
            log(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// Writes a scene of triangles into `dir` for another renderer: one OBJ file per material
/// (`m<i>.obj`, world coordinates) and `scene.json` with the camera, the render settings, the
/// lights and each material's parameters, for tests/peers/mitsuba_whitted.py.
pub fn export(s: &Scene, dir: &std::path::Path) -> Result<()> {
    use std::fmt::Write;
    let io = |e: std::io::Error| crate::Error::Io {
        path: dir.display().to_string(),
        source: e,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut objs = vec![String::new(); s.materials.len()];
    let mut counts = vec![0usize; s.materials.len()];
    for o in &s.objects {
        let Shape::Triangle { vertices } = &o.shape else {
            return Err(crate::Error::Invalid(
                "only scenes of triangles can be exported".into(),
            ));
        };
        let (obj, n) = (&mut objs[o.material.0], &mut counts[o.material.0]);
        for v in vertices {
            let _ = writeln!(obj, "v {} {} {}", v.x, v.y, v.z);
        }
        let _ = writeln!(obj, "f {} {} {}", 3 * *n + 1, 3 * *n + 2, 3 * *n + 3);
        *n += 1;
    }
    let v = |d: DVec3| format!("[{}, {}, {}]", d.x, d.y, d.z);
    let mut materials = Vec::new();
    for (i, m) in s.materials.iter().enumerate() {
        if counts[i] == 0 {
            continue;
        }
        crate::image::write_atomically(&dir.join(format!("m{i}.obj")), objs[i].as_bytes())?;
        let (kind, ior, fresnel) = match m.kind {
            crate::MaterialKind::Diffuse => ("diffuse", 1.0, false),
            crate::MaterialKind::Mirror => ("mirror", 1.0, false),
            crate::MaterialKind::Refractive { ior, fresnel } => ("refractive", ior, fresnel),
        };
        materials.push(format!(
            "{{\"file\": \"m{i}.obj\", \"kind\": \"{kind}\", \"color\": {}, \"ambient\": {}, \"diffuse\": {}, \"specular\": {}, \"shininess\": {}, \"tint\": {}, \"ior\": {ior}, \"fresnel\": {fresnel}, \"shadow\": {}}}",
            v(m.color),
            m.ambient,
            m.diffuse,
            m.specular,
            m.shininess,
            v(m.tint),
            m.shadow
        ));
    }
    let lights: Vec<String> = s
        .lights
        .iter()
        .map(|l| {
            format!(
                "{{\"position\": {}, \"radiance\": {}}}",
                v(l.position),
                v(l.radiance())
            )
        })
        .collect();
    let (c, r) = (&s.camera, &s.render);
    let json = format!(
        "{{\"width\": {}, \"height\": {}, \"samples\": {}, \"max_depth\": {}, \"min_weight\": {}, \"ambient\": {}, \"background\": {},\n \"camera\": {{\"position\": {}, \"look_at\": {}, \"up\": {}, \"fov\": {}}},\n \"lights\": [{}],\n \"materials\": [\n  {}\n ]}}\n",
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        r.min_weight,
        v(r.ambient),
        v(r.background),
        v(c.position),
        v(c.look_at),
        v(c.up),
        c.fov,
        lights.join(", "),
        materials.join(",\n  ")
    );
    crate::image::write_atomically(&dir.join("scene.json"), json.as_bytes())
}
