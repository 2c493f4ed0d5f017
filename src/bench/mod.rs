//! `whitted bench`: speed against error. Every configuration is timed (a warm-up render, then
//! the median of several; compile time apart) and its image measured against a converged f64
//! CPU reference of the same family: 1024 samples for the sample counts, depth 64 for the
//! depth limits, the same settings for numerics, precision and shader variants.

use glam::DVec3;

use crate::gpu::{GpuRenderer, ShaderChoice};
use crate::metrics::error_report;
use crate::scene::{RayOffset, SphereFormula};
use crate::{Backend, Image, Render, RenderStats, Result, Scene, cpu};

mod equal;
mod export;
mod meshes;
mod plot;
mod report;
mod table;

pub use equal::{EqualError, Uniform, equal_error};
pub use export::export;
pub use meshes::{ScaleRow, bench_meshes, box_with_mesh, in_the_box, mesh_scene, meshes, scaling};
pub use report::{check_plot_path, csv, plot, scale_csv};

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
    /// Samples per pixel of the mesh runs ([`meshes`], [`scaling`]).
    pub samples: u32,
    /// The GPU traversals each mesh scene of the mesh runs is timed with, one row each.
    pub accels: Vec<crate::Accel>,
    /// The families to measure ([`FAMILIES`]; all of them by default).
    pub families: Vec<&'static str>,
}

/// Every family of [`run`], in the order measured.
pub const FAMILIES: [&str; 7] = [
    "samples",
    "adaptive",
    "depth",
    "min_weight",
    "precision",
    "shader",
    "numerics",
];

/// The adaptive family's settings: each threshold at depths 2 and 3 ([`crate::adaptive`]);
/// 0.1 is POV-Ray's `+A0.1` of tests/peers/povray_adaptive.sh, and 0.25 at depth 3 takes about
/// POV-Ray's rays there.
pub const ADAPTIVE: [(&str, f64); 5] = [
    ("0.25", 0.25),
    ("0.1", 0.1),
    ("1/16", 1.0 / 16.0),
    ("1/64", 1.0 / 64.0),
    ("1/255", 1.0 / 255.0),
];

impl Default for Options {
    /// 160x135: chosen (width - height odd, so that no pixel centre lies exactly on an edge of
    /// the Cornell box) before the tie rule made both backends pick the same wall there; kept
    /// so that figures stay comparable with earlier runs.
    fn default() -> Self {
        Options {
            width: 160,
            height: 135,
            runs: 5,
            reference_samples: 1024,
            samples: 1,
            accels: vec![crate::Accel::Software],
            families: FAMILIES.to_vec(),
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
    /// The warm-up render's whole time, in milliseconds (GPU only): the scene's first render
    /// in a new renderer for the first configuration of each scene, with the driver's cache
    /// off unless the caller set one (`whitted bench`: cold), else a shader's first use.
    pub first_ms: Option<f64>,
    /// Of the warm-up, the driver's compile ([`RenderStats::driver_compile`]), in
    /// milliseconds (GPU only; 0 where the pipeline was compiled by an earlier configuration).
    pub driver_ms: Option<f64>,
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
    /// Of the first render, the driver's compile.
    first_driver_ms: f64,
    median_ms: f64,
    rays: u64,
    loops: u64,
    nodes: u64,
    prims: u64,
    traversal: crate::Traversal,
}

/// Times renders: the warm-up and the median, each without the scene's preparation (BVH build
/// and packing, which the scaling run reports on its own), so that they are tracing times plus,
/// for the warm-up, any shader compilation.
fn timed(runs: usize, backend: Backend, scene: &Scene) -> Result<Timed> {
    let render = || backend.render(scene, &|_, _| {});
    let ms = |s: &RenderStats| s.elapsed.saturating_sub(s.build).as_secs_f64() * 1e3;
    let Render { image, stats } = render()?;
    let first_ms = ms(&stats);
    let first_driver_ms = stats.driver_compile.as_secs_f64() * 1e3;
    let mut times = Vec::new();
    for _ in 0..runs {
        let Render { stats: s, .. } = render()?;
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
        first_driver_ms,
        median_ms,
        rays: stats.rays,
        loops: stats.loops,
        nodes: stats.nodes,
        prims: stats.prims,
        traversal: stats.traversal,
    })
}

/// Measures every configuration of every scene, calling `log` with a line as each finishes.
/// Each scene is rendered by a new renderer of `gpu`'s adapter ([`GpuRenderer::fresh`]), so
/// that its first configuration's first render compiles as a new process's would.
pub fn run(
    gpu: &GpuRenderer,
    scenes: &[(String, Scene)],
    options: &Options,
    log: &mut dyn FnMut(&Row),
) -> Result<Vec<Row>> {
    let mut rows = Vec::new();
    for (name, scene) in scenes {
        let mut base = scene.clone();
        base.render.width = options.width;
        base.render.height = options.height;
        // The families choose the sampling: a file's `adaptive` would otherwise be rendered
        // in every row, whatever its label says (round three: "16 spp" was adaptive).
        base.render.samples = 1;
        base.render.adaptive = 0.0;
        let mut bench = Families {
            gpu: gpu.fresh()?,
            options,
            name,
            base,
            rows: std::mem::take(&mut rows),
            log: &mut *log,
        };
        let on = |f: &str| options.families.contains(&f);
        if on("samples") || on("adaptive") {
            let converged = bench.converged()?;
            if on("samples") {
                bench.samples(&converged)?;
            }
            if on("adaptive") {
                bench.adaptive(&converged)?;
            }
        }
        if on("depth") {
            bench.depths()?;
        }
        if on("min_weight") {
            bench.min_weights()?;
        }
        if on("precision") {
            bench.precision()?;
        }
        if on("shader") {
            bench.shaders()?;
        }
        if on("numerics") && name == "cornell" {
            bench.numerics()?;
        }
        rows = bench.rows;
    }
    Ok(rows)
}

/// The families of one scene, measured in turn: the scene's own renderer, the options, the
/// scene at the bench's size and 1 sample (not adaptive), and the rows so far.
struct Families<'a> {
    gpu: GpuRenderer,
    options: &'a Options,
    name: &'a str,
    base: Scene,
    rows: Vec<Row>,
    log: &'a mut dyn FnMut(&Row),
}

impl Families<'_> {
    /// Times `s` on the GPU with the shader variant `choice`.
    fn gpu(&self, s: &Scene, choice: ShaderChoice) -> Result<Timed> {
        timed(self.options.runs, Backend::Gpu(&self.gpu, choice), s)
    }

    /// Times `s` on the CPU reference.
    fn cpu(&self, s: &Scene) -> Result<Timed> {
        timed(self.options.runs, Backend::Cpu, s)
    }

    /// Measures `t` against `reference`, logs the row and keeps it.
    fn push(
        &mut self,
        backend: &'static str,
        family: &'static str,
        config: String,
        t: &Timed,
        reference: &Image,
    ) -> Result<()> {
        let rep = error_report(reference, &t.image)?;
        let row = Row {
            scene: self.name.to_string(),
            backend,
            family,
            config,
            ms: t.median_ms,
            compile_ms: (backend == "gpu").then(|| (t.first_ms - t.median_ms).max(0.0)),
            first_ms: (backend == "gpu").then_some(t.first_ms),
            driver_ms: (backend == "gpu").then_some(t.first_driver_ms),
            rays: t.rays,
            mrays_per_s: t.rays as f64 / (t.median_ms * 1e-3).max(1e-9) / 1e6,
            rmse: rep.difference.rmse,
            flip: rep.flip_mean,
            over_1_255: 1.0 - rep.difference.share_within_1_255(),
        };
        (self.log)(&row);
        self.rows.push(row);
        Ok(())
    }

    /// The converged reference of the sample counts and adaptive sampling: the CPU at
    /// `reference_samples`.
    fn converged(&self) -> Result<Image> {
        let mut reference = self.base.clone();
        reference.render.samples = self.options.reference_samples;
        Ok(cpu::render(&reference)?.image)
    }

    /// Sample counts against a converged reference, on both backends.
    fn samples(&mut self, converged: &Image) -> Result<()> {
        for n in [1, 4, 16, 64] {
            let mut s = self.base.clone();
            s.render.samples = n;
            let g = self.gpu(&s, ShaderChoice::Auto)?;
            self.push("gpu", "samples", format!("{n} spp"), &g, converged)?;
            let c = self.cpu(&s)?;
            self.push("cpu", "samples", format!("{n} spp"), &c, converged)?;
        }
        Ok(())
    }

    /// Adaptive supersampling ([`ADAPTIVE`] at depths 2 and 3) against the sample counts'
    /// converged reference, on both backends.
    fn adaptive(&mut self, converged: &Image) -> Result<()> {
        for depth in [2, 3] {
            for (label, t) in ADAPTIVE {
                let mut s = self.base.clone();
                (s.render.adaptive, s.render.adaptive_depth) = (t, depth);
                let config = format!("adaptive {label} d{depth}");
                let g = self.gpu(&s, ShaderChoice::Auto)?;
                self.push("gpu", "adaptive", config.clone(), &g, converged)?;
                let c = self.cpu(&s)?;
                self.push("cpu", "adaptive", config, &c, converged)?;
            }
        }
        Ok(())
    }

    /// Depth limits against depth 64.
    fn depths(&mut self) -> Result<()> {
        let mut deep = self.base.clone();
        deep.render.max_depth = 64;
        let Render { image: deepest, .. } = cpu::render(&deep)?;
        for d in [1, 2, 3, 5, 8] {
            let mut s = self.base.clone();
            s.render.max_depth = d;
            let g = self.gpu(&s, ShaderChoice::Auto)?;
            self.push("gpu", "depth", format!("depth {d}"), &g, &deepest)?;
        }
        Ok(())
    }

    /// Adaptive tree depth against the full tree (min_weight 0), at the scene's own depth and
    /// at least 8, where trees are worth cutting; only on scenes where some weight falls below
    /// 1 (fresnel glass, or a tint under 1), since elsewhere it cuts nothing.
    fn min_weights(&mut self) -> Result<()> {
        let mut full = self.base.clone();
        full.render.max_depth = full.render.max_depth.max(8);
        let cuttable = full.materials.iter().any(|m| match m.kind {
            crate::MaterialKind::Diffuse => false,
            crate::MaterialKind::Refractive { fresnel: true, .. } => true,
            _ => m.tint.abs().max_element() < 1.0,
        });
        let Render { image: uncut, .. } = cpu::render(&full)?;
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
            let g = self.gpu(&s, ShaderChoice::Auto)?;
            self.push("gpu", "min_weight", config.clone(), &g, &uncut)?;
            let c = self.cpu(&s)?;
            self.push("cpu", "min_weight", config, &c, &uncut)?;
        }
        Ok(())
    }

    /// f32 on the GPU against the f64 reference at the same settings.
    fn precision(&mut self) -> Result<()> {
        let Render { image: exact, .. } = cpu::render(&self.base)?;
        let g = self.gpu(&self.base, ShaderChoice::Auto)?;
        self.push("gpu", "precision", "f32 gpu".into(), &g, &exact)
    }

    /// How the scene reaches the shader, at 16 samples, against the CPU at 16 samples.
    fn shaders(&mut self) -> Result<()> {
        let mut s = self.base.clone();
        s.render.samples = 16;
        let cpu16 = &cpu::render(&s)?.image;
        for (label, choice) in [
            ("generic", ShaderChoice::Generic),
            ("specialised", ShaderChoice::Specialised),
            ("baked", ShaderChoice::Baked),
        ] {
            let g = self.gpu(&s, choice)?;
            self.push("gpu", "shader", label.into(), &g, cpu16)?;
        }
        Ok(())
    }

    /// Robust numerics against the naive variants, on the scene and the scene moved by 1e5.
    fn numerics(&mut self) -> Result<()> {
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
        let moved = self.base.translated(DVec3::splat(1e5));
        for (tag, s) in [("", self.base.clone()), (" +1e5", moved)] {
            let Render { image: exact, .. } = cpu::render(&s)?;
            for (label, apply) in variants {
                let mut v = s.clone();
                apply(&mut v);
                let g = self.gpu(&v, ShaderChoice::Auto)?;
                self.push("gpu", "numerics", format!("{label}{tag}"), &g, &exact)?;
            }
        }
        Ok(())
    }
}
