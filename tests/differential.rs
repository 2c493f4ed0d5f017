//! The differential fuzzer (issue 38, item 8): small scenes mutated from seeds, rendered on
//! both backends. Each case must either agree within the bounds the project promises (no
//! pixel over 0.1 but one silhouette flip, at most 0.5% of the pixels over 1/255, no NaN the
//! reference lacks; values past 1 judged relative to their size) or be refused by the GPU in one line
//! ([`whitted::Error::Limits`]). A GPU image that differs beyond them, with no refusal, is what
//! the project promises never to give: round three's probe found eight such scenes by
//! mutating scene files, and their scenes are the seeds here (tests/scenes/differential, with
//! the parity scenes and the slit box of item 7).
//!
//! Deterministic: case k of a run is the same mutation on every machine. The suite runs
//! [`CASES`] cases; `WHITTED_FUZZ_CASES=N` runs N, `WHITTED_FUZZ_START=S` starts at case S
//! (CI runs a longer stretch from a start of its own choosing: .ci/run) and
//! `WHITTED_FUZZ_SECONDS=T` stops after T seconds. A failing case prints its number and
//! writes its scene file to target/tmp/differential/, to be kept as a seed.

use crate::common;

use common::rng::Rng;
use std::path::{Path, PathBuf};
use std::time::Instant;
use whitted::gpu::ShaderChoice;
use whitted::{Accel, Backend, Scene};

/// Cases of the default run (about 20 s on lavapipe).
const CASES: u64 = 48;

/// The image the cases are rendered at.
const SIZE: u32 = 24;

/// The seeds: this round's scenes and the parity scenes, by path under tests/scenes.
const SEEDS: &[&str] = &[
    "differential/sun.toml",
    "differential/far_sphere.toml",
    "differential/far_instance.toml",
    "differential/checker_huge.toml",
    "differential/checker_small.toml",
    "differential/subnormal.toml",
    "differential/mirror_tetra.toml",
    "ray_tree/slit_box.toml",
    "parity/fresnel.toml",
    "parity/glass_in_out.toml",
    "parity/mirror_chain.toml",
    "parity/total_internal.toml",
    "parity/triangles_planes.toml",
];

/// Where each number of a scene file's text is: byte ranges of its numeric literals, outside
/// strings and comments and not part of a name (`m1`).
fn numbers(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let (mut out, mut i, mut in_string) = (Vec::new(), 0, false);
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_string = !in_string;
        } else if c == b'#' && !in_string {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if !in_string
            && (c.is_ascii_digit() || c == b'-' || c == b'+')
            && (i == 0 || b" =[,{\n".contains(&b[i - 1]))
        {
            let start = i;
            i += 1;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"._-+".contains(&b[i])) {
                i += 1;
            }
            if text[start..i].parse::<f64>().is_ok() {
                out.push(start..i);
            }
            continue;
        }
        i += 1;
    }
    out
}

/// A number replacing `x`: the kinds of change that found round three's scenes (scaled or
/// moved by powers of ten, the edges of f32's range, a vertex nudged).
fn mutate(x: f64, r: &mut Rng) -> f64 {
    let ten = |r: &mut Rng| 10f64.powi(r.range(0, 23) as i32 - 8);
    match r.below(8) {
        0 => x * ten(r),
        1 => x + ten(r) * if r.below(2) == 0 { 1.0 } else { -1.0 },
        2 => [0.0, 1e-39, 1e-45, 1e15, 9e14, 16385.0, 2e4, 1e5][r.below(8) as usize],
        3 => -x,
        4 => x * (1.0 + r.between(-1e-3, 1e-3)),
        5 => x + r.between(-0.5, 0.5),
        6 => x * 2f64.powi(r.range(0, 40) as i32 - 20),
        _ => (x * 8.0).round() / 8.0 + [0.0, 0.5, 1.0][r.below(3) as usize],
    }
}

/// Case `k`: a seed's text with one to three of its numbers changed, and which seed.
fn case(k: u64) -> (&'static str, String) {
    let mut r = Rng(0x5eed_0f38 ^ (k + 1).wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let seed = SEEDS[(k % SEEDS.len() as u64) as usize];
    let mut text = std::fs::read_to_string(scenes().join(seed)).unwrap();
    for _ in 0..r.range(1, 3) {
        let spots = numbers(&text);
        if spots.is_empty() {
            break;
        }
        let at = spots[r.below(spots.len() as u64) as usize].clone();
        let x: f64 = text[at.clone()].parse().unwrap();
        let y = mutate(x, &mut r);
        text.replace_range(at, &format!("{y:e}"));
    }
    (seed, text)
}

fn scenes() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes")
}

/// What one case came to.
#[derive(Debug, PartialEq)]
enum Verdict {
    /// The mutation made no scene (or one the CPU declines: memory, the ray limit).
    Invalid,
    /// The GPU refused it in one line.
    Refused,
    /// Both images, within the bounds.
    Agrees,
    /// Beyond the bounds only through its checkers: the same scene without them agrees. The
    /// checker's cells flip between f32 and f64 where a glass sphere magnifies the error of
    /// the point it looks up, and near the horizon where a pixel spans many cells
    /// (docs/numerics.md, "Ties"): the filtered checker (issue 43) is the cure. Counted and
    /// said, not failed.
    Checker,
}

/// The scene of `text` (its mesh, tetra.obj, beside it in a scratch folder), kept small:
/// [`SIZE`] pixels square, at most 2 samples and depth 8.
fn load(text: &str, k: u64) -> Option<Scene> {
    let folder = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("differential");
    std::fs::create_dir_all(&folder).unwrap();
    let obj = folder.join("tetra.obj");
    if !obj.exists() {
        std::fs::copy(scenes().join("differential/tetra.obj"), &obj).unwrap();
    }
    let file = folder.join(format!("now-{}-{k}.toml", std::process::id()));
    std::fs::write(&file, text).unwrap();
    let scene = Scene::load(&file);
    let _ = std::fs::remove_file(&file);
    let mut scene = scene.ok()?;
    let r = &mut scene.render;
    (r.width, r.height) = (SIZE, SIZE);
    r.samples = r.samples.min(2);
    r.max_depth = r.max_depth.min(8);
    r.adaptive_depth = r.adaptive_depth.min(2);
    scene.validate().ok()?;
    Some(scene)
}

/// Renders `scene` on both backends (the GPU with `choice` and `accel`) and judges the pair:
/// an error naming what differs beyond the bounds, or the verdict.
fn judge(
    gpu: &whitted::GpuRenderer,
    scene: &Scene,
    choice: ShaderChoice,
    accel: Accel,
) -> Result<Verdict, String> {
    judge_pair(gpu, scene, scene, choice, accel)
}

/// [`judge`] of the CPU's image of `scene` against the GPU's of `on_gpu` (the same scene, but
/// for the negative control, which moves a light on the GPU's side).
fn judge_pair(
    gpu: &whitted::GpuRenderer,
    scene: &Scene,
    on_gpu: &Scene,
    choice: ShaderChoice,
    accel: Accel,
) -> Result<Verdict, String> {
    let with = |s: &Scene| {
        let mut s = s.clone();
        s.render.accel = accel;
        s
    };
    let (scene, on_gpu) = (with(scene), with(on_gpu));
    let Ok(cpu) = Backend::Cpu.render(&scene, &|_, _| {}) else {
        return Ok(Verdict::Invalid);
    };
    let g = match Backend::Gpu(gpu, choice).render(&on_gpu, &|_, _| {}) {
        Ok(g) => g,
        Err(whitted::Error::Limits(m)) if !m.contains('\n') => return Ok(Verdict::Refused),
        Err(e) => return Err(format!("the GPU failed: {e}")),
    };
    let rays = (cpu.stats.rays, g.stats.rays);
    let Err(why) = within_bounds(&cpu.image, &g.image, rays, scene.lights.len()) else {
        return Ok(Verdict::Agrees);
    };
    // Checker cells apart through glass are a few pixels, and near a horizon in view many may
    // be; more elsewhere is no such flip (round three's swapped checker: every pixel).
    let d = whitted::metrics::difference(&cpu.image, &g.image).map_err(|e| e.to_string())?;
    let few = d.over_0_1 as f64 <= 0.03 * d.pixels as f64;
    if (few || horizon_in_view(&scene)) && scene.materials.iter().any(|m| m.checker.is_some()) {
        let plain = |s: &Scene| {
            let mut p = s.clone();
            p.materials.iter_mut().for_each(|m| m.checker = None);
            p
        };
        if judge_pair(gpu, &plain(&scene), &plain(&on_gpu), choice, accel) == Ok(Verdict::Agrees) {
            return Ok(Verdict::Checker);
        }
    }
    Err(why)
}

/// Whether a plane's horizon is in the camera's view (its corner rays on both sides of the
/// plane's direction): there a checker's far cells are smaller than a pixel, and many pixels
/// may flip between f32 and f64 (a camera looking level over a floor).
fn horizon_in_view(scene: &Scene) -> bool {
    let Ok(basis) = scene.camera.basis() else {
        return false;
    };
    let (w, h) = (scene.render.width, scene.render.height);
    let corners = [
        (0.0, 0.0),
        (w as f64, 0.0),
        (0.0, h as f64),
        (w as f64, h as f64),
    ];
    scene.objects.iter().any(|o| {
        let Some((_, n)) = o.shape.plane().filter(|_| o.shape.bounds().is_none()) else {
            return false;
        };
        let sides = corners.map(|(x, y)| basis.direction(x, y, w, h).dot(n) > 0.0);
        sides.iter().any(|s| *s) && sides.iter().any(|s| !*s)
    })
}

/// Whether the GPU's image `g` (with the rays of both) is within the bounds of the CPU's `c`.
fn within_bounds(
    c: &whitted::Image,
    g: &whitted::Image,
    (cpu_rays, gpu_rays): (u64, u64),
    lights: usize,
) -> Result<(), String> {
    // Values past 1 (a colour or light of 1e5) are judged relative to their size: f32 keeps
    // 2^-24 of a value, so 0.1 of 1e5 is no error; within [0, 1], as they are.
    let scaled = |i: &whitted::Image, by: &whitted::Image| whitted::Image {
        pixels: (i.pixels.iter().zip(&by.pixels))
            .map(|(p, q)| std::array::from_fn(|k| p[k] / p[k].abs().max(q[k].abs()).max(1.0)))
            .collect(),
        ..i.clone()
    };
    let (c, g) = (&scaled(c, g), &scaled(g, c));
    let d = whitted::metrics::difference(c, g).map_err(|e| e.to_string())?;
    let share = d.over_1_255 as f64 / d.pixels as f64;
    // One pixel over 0.1 where the ray counts agree is a ray that f32 and f64 send to either
    // side of a silhouette (docs/numerics.md; tests/gpu_properties.rs allows it alike).
    let flip = d.over_0_1 == 1 && common::generated_rays_agree(cpu_rays, gpu_rays, lights as u64);
    if (d.over_0_1 > 0 && !flip) || share > 0.005 || d.non_finite_b > d.non_finite_a {
        return Err(format!(
            "{} of {} pixels over 1/255, {} over 0.1 (max {}), NaN/Inf cpu {} gpu {}, rays \
             cpu {cpu_rays} gpu {gpu_rays}",
            d.over_1_255, d.pixels, d.over_0_1, d.max_abs, d.non_finite_a, d.non_finite_b
        ));
    }
    // Otherwise the rays are said, not judged: where f32 and f64 decide total internal
    // reflection at a grazing angle differently (an ior of 384) the counts part with the
    // images the same, and rays lost to a driver's loop limit fail the GPU's render itself.
    Ok(())
}

fn env_u64(name: &str, default: u64) -> u64 {
    match std::env::var(name) {
        Ok(v) => v
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v}: expected a whole number")),
        Err(_) => default,
    }
}

#[test]
fn mutated_scenes_agree_on_both_backends_or_are_refused() {
    common::with_gpu("differential", |gpu| {
        let start = env_u64("WHITTED_FUZZ_START", 0);
        let cases = env_u64("WHITTED_FUZZ_CASES", CASES);
        let seconds = env_u64("WHITTED_FUZZ_SECONDS", u64::MAX);
        let hardware = gpu.has_ray_queries();
        let clock = Instant::now();
        let (mut tally, mut failures) = ([0usize; 4], Vec::new());
        for k in start..start.saturating_add(cases) {
            if clock.elapsed().as_secs() >= seconds {
                break;
            }
            let (seed, text) = case(k);
            let Some(scene) = load(&text, k) else {
                tally[0] += 1;
                continue;
            };
            // One shader for most cases (one compile); every fourth the scene's own
            // variant, every third the hardware traversal where the adapter has it.
            let choice = match k % 4 {
                0 => ShaderChoice::Auto,
                _ => ShaderChoice::Generic,
            };
            let accel = match hardware && k % 3 == 0 {
                true => Accel::Hardware,
                false => Accel::Software,
            };
            match judge(gpu, &scene, choice, accel) {
                Ok(v) => tally[v as usize] += 1,
                Err(why) => {
                    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("differential");
                    let _ = std::fs::create_dir_all(&dir);
                    let kept = dir.join(format!("case{k}.toml"));
                    let _ = std::fs::write(&kept, &text);
                    failures.push(format!(
                        "case {k} (from {seed}, {choice:?}, {accel:?}): {why}; {}",
                        kept.display()
                    ));
                }
            }
        }
        eprintln!(
            "differential: cases {start}.. in {:.1} s: {} invalid, {} refused, {} agree, {} \
             only through the checker, {} differ",
            clock.elapsed().as_secs_f64(),
            tally[0],
            tally[1],
            tally[2],
            tally[3],
            failures.len()
        );
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        // Most cases must render: a mutation that only ever broke the files would test nothing.
        assert!(tally[2] >= tally[0] || cases < 8, "{tally:?}");
    });
}

#[test]
fn the_judge_fails_a_gpu_image_of_another_scene() {
    // End to end: each seed with its first light moved by 5% of its distance from the camera,
    // on the GPU's side only, is judged to differ (not agreeing, nor passed as the checker's).
    common::with_gpu("differential_control", |gpu| {
        let mut caught = 0;
        for seed in [
            "differential/checker_huge.toml",
            "parity/fresnel.toml",
            "parity/mirror_chain.toml",
        ] {
            let scene = common::scene(seed);
            let mut moved = scene.clone();
            let reach = (scene.lights[0].position - scene.camera.position).length();
            moved.lights[0].position += glam::DVec3::new(0.05, 0.05, 0.0) * reach;
            let v = judge_pair(gpu, &scene, &moved, ShaderChoice::Generic, Accel::Software);
            eprintln!("{seed}: {v:?}");
            caught += v.is_err() as usize;
        }
        assert_eq!(caught, 3);
    });
}

#[test]
fn the_bounds_fail_a_wrong_image_and_the_mutations_reach_the_seeds_numbers() {
    // Negative controls: the judge fails an image with two pixels off by 0.2, or 1e5 off by
    // 2e4, and passes the image itself.
    let scene = common::scene("parity/fresnel.toml");
    let mut small = scene.clone();
    (small.render.width, small.render.height) = (SIZE, SIZE);
    let cpu = whitted::cpu::render(&small).unwrap();
    let rays = cpu.stats.rays;
    assert!(within_bounds(&cpu.image, &cpu.image, (rays, rays), 1).is_ok());
    let mut wrong = cpu.image.clone();
    wrong.pixels[100][1] += 0.2;
    // One such pixel with the rays the same is a silhouette's flip; two are not.
    assert!(within_bounds(&cpu.image, &wrong, (rays, rays), 1).is_ok());
    wrong.pixels[101][1] += 0.2;
    assert!(within_bounds(&cpu.image, &wrong, (rays, rays), 1).is_err());
    let bright = |v: f32| whitted::Image {
        pixels: vec![[v; 3]; 4],
        ..whitted::Image::new(2, 2)
    };
    assert!(within_bounds(&bright(1e5), &bright(1e5 + 1.0), (4, 4), 1).is_ok());
    assert!(within_bounds(&bright(1e5), &bright(1.2e5), (4, 4), 1).is_err());
    // The scanner finds a seed's numbers and not its names; the cases change the text.
    let text = "[materials.m1]\ncolor = [0.5, -1e-3, 2]\nname = \"a1\" # 7\nsize = 4\n";
    let found: Vec<&str> = numbers(text).into_iter().map(|r| &text[r]).collect();
    assert_eq!(found, ["0.5", "-1e-3", "2", "4"]);
    for k in 0..SEEDS.len() as u64 {
        let (seed, text) = case(k);
        let original = std::fs::read_to_string(scenes().join(seed)).unwrap();
        assert_ne!(text, original, "case {k} of {seed}");
    }
}
