//! Memory, run through the real binary on the CPU backend (docs/command-line.md, "Memory"): a scene too big
//! to parse is refused before it is read, each estimate bounds the peak it is made for, and an
//! allocation that fails anyway is one line.

use crate::common;

use common::binary::{cpu_render, dir, fails_with, stderr, temporaries, whitted, within};
use std::path::Path;
use std::process::{Command, Output};

/// Runs `c` (a render or compare) to its end and returns its output with the peak resident
/// memory it reports (`peak 23.4 MB` on its summary line, `peak memory` in compare's table:
/// VmHWM of its own /proc status). wait4's figure would not do: a child spawned by vfork
/// inherits the high-water mark of this test process, which holds the other tests' data.
fn with_peak(c: &mut Command) -> (Output, u64) {
    let o = within(c, 120);
    let text = String::from_utf8_lossy(&o.stdout).into_owned();
    let peak = ["peak ", "peak memory"]
        .iter()
        .find_map(|k| {
            let i = text.find(k)? + k.len();
            let rest = text[i..].trim_start();
            rest.split_whitespace().next()?.parse::<f64>().ok()
        })
        .map_or(0, |mb| (mb * 1e6) as u64);
    (o, peak)
}

/// A scene of `n` small spheres (about 90 bytes of text each).
fn many_spheres(path: &Path, n: usize) {
    let mut s = String::from(
        "[camera]\nposition = [0, 0, 50]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[lights]]\nposition = [0, 10, 10]\n",
    );
    for i in 0..n {
        s.push_str(&format!(
            "[[objects]]\ntype = \"sphere\"\ncenter = [{:.3}, {:.3}, {:.3}]\nradius = 0.1\nmaterial = \"w\"\n",
            (i % 100) as f64 * 0.3 - 15.0,
            (i / 100 % 100) as f64 * 0.3 - 15.0,
            -((i / 10000) as f64) * 0.3
        ));
    }
    std::fs::write(path, s).unwrap();
}

#[test]
fn a_scene_too_big_to_parse_is_refused_before_it_is_read() {
    // 100k spheres, 9 MB of text: parsing takes about 340 MB. Under a limit of 300M it used
    // to be parsed anyway (the estimate came after, at 200 B an object).
    let d = dir("parse-memory");
    let scene = d.join("many.toml");
    many_spheres(&scene, 100_000);
    let bytes = std::fs::metadata(&scene).unwrap().len();
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "300M"),
    );
    // The refusal comes from the check before the file is opened: its line, not the
    // parser's, and no summary (no render).
    fails_with(&o, &["many.toml", "reading this", "WHITTED_MAX_MEMORY"]);
    assert_eq!(peak, 0);
    // With room, it renders, within the estimate of parsing it.
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "4G"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let estimate = whitted::Scene::parse_memory_estimate(bytes);
    eprintln!("{bytes} bytes of scene: peak {peak}, estimate {estimate}");
    assert!(peak <= estimate, "peak {peak} > estimate {estimate}");
    // A mesh file is refused before it is read in the same way (9 MB: about 72 MB to load).
    let mut obj = String::new();
    for i in 0..400_000 {
        obj.push_str(&format!("v {} {} 0\n", i % 300, i / 300));
    }
    for i in 0..200_000 {
        obj.push_str(&format!("f {} {} {}\n", i + 1, i + 2, i + 301));
    }
    std::fs::write(d.join("big.obj"), obj).unwrap();
    let mesh_scene = d.join("mesh.toml");
    std::fs::write(
        &mesh_scene,
        "[camera]\nposition = [0, 0, 500]\nlook_at = [0, 0, 0]\n[materials.w]\ntype = \"diffuse\"\n\
         [[objects]]\ntype = \"mesh\"\nfile = \"big.obj\"\nmaterial = \"w\"\n",
    )
    .unwrap();
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&mesh_scene)
            .env("WHITTED_MAX_MEMORY", "40M"),
    );
    fails_with(
        &o,
        &[
            "mesh.toml:",
            "loading this",
            "mesh file",
            "WHITTED_MAX_MEMORY",
        ],
    );
    assert_eq!(peak, 0);
}

#[test]
fn the_memory_estimates_bound_the_peaks() {
    use whitted::Work;
    let d = dir("image-memory");
    let mut scene = whitted::Scene::builtin("cornell").unwrap();
    scene.render.width = 1024;
    scene.render.height = 1024;
    let mut cases: Vec<(Vec<&str>, Work)> = vec![
        (
            vec!["render", "--backend", "cpu", "-o", "o.png"],
            Work::Cpu { exr: false },
        ),
        (
            vec!["render", "--backend", "cpu", "-o", "o.exr"],
            Work::Cpu { exr: true },
        ),
    ];
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("the_memory_estimates_bound_the_peaks: GPU half skipped (WHITTED_SKIP_GPU=1)");
    } else {
        cases.push((vec!["render", "--backend", "gpu", "-o", "o.exr"], Work::Gpu));
        cases.push((vec!["compare", "--diff", "d.png"], Work::Compare));
    }
    for (args, work) in cases {
        let (o, peak) = with_peak(
            whitted()
                .args(&args)
                .args(["--width", "1024", "--height", "1024"])
                .current_dir(&d),
        );
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        let estimate = work.memory_estimate(&scene);
        eprintln!("{args:?}: peak {peak}, estimate {estimate}");
        // The GPU's fixed part was measured on lavapipe; another driver's is its own.
        let stdout = String::from_utf8_lossy(&o.stdout);
        let cpu = matches!(work, Work::Cpu { .. });
        if !cpu && !stdout.contains("llvmpipe") {
            eprintln!("{args:?}: not lavapipe, the estimate not checked: {stdout}");
            continue;
        }
        assert!(
            peak <= estimate,
            "{args:?}: peak {peak} > estimate {estimate}"
        );
    }
}

#[test]
fn a_failed_allocation_is_one_line() {
    // Under ulimit -v, beyond what the estimates see, an allocation fails: one line and
    // status 1 (it used to abort with Rust's message, status 134), no temporary file left.
    let d = dir("oom");
    let scene = d.join("many.toml");
    many_spheres(&scene, 100_000);
    let o = within(
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -v 250000 && exec \"$0\" render --backend cpu --width 8 --height 8 -o \"$1\" \"$2\"")
            .arg(env!("CARGO_BIN_EXE_whitted"))
            .arg(d.join("out.png"))
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "10G"),
        60,
    );
    fails_with(
        &o,
        &["out of memory", "bytes failed", "no output was written"],
    );
    assert_eq!(temporaries(&d), Vec::<String>::new());
}

/// A 100k-triangle torus written as an OBJ, placed 1000 times (a 10 x 10 x 10 grid, each
/// turned its own way, every other one a mirror): 1e8 triangles placed.
fn thousand_tori(d: &Path) -> std::path::PathBuf {
    let mut obj = String::new();
    let torus = whitted::mesh::torus_with(100_000);
    for t in &torus {
        for v in t {
            obj.push_str(&format!("v {} {} {}\n", v.x, v.y, v.z));
        }
    }
    for k in 0..torus.len() {
        obj.push_str(&format!("f {} {} {}\n", 3 * k + 1, 3 * k + 2, 3 * k + 3));
    }
    std::fs::write(d.join("torus.obj"), obj).unwrap();
    let mut s = String::from(
        "[render]\nwidth = 64\nheight = 64\n[camera]\nposition = [0, 0, 14]\nlook_at = [0, 0, 0]\n\
         [materials.gold]\ncolor = [0.9, 0.6, 0.2]\nspecular = 0.4\n\
         [materials.mirror]\ntype = \"mirror\"\n\
         [meshes.torus]\nfile = \"torus.obj\"\nmaterial = \"gold\"\n\
         [[lights]]\nposition = [5, 10, 20]\n",
    );
    for k in 0..1000 {
        let (x, y, z) = (k % 10, k / 10 % 10, k / 100);
        s.push_str(&format!(
            "[[objects]]\ntype = \"instance\"\nmesh = \"torus\"\nscale = 0.3\nrotate = [{}, {}, 0]\n\
             translate = [{}, {}, {}]\n{}",
            (k * 37) % 360,
            (k * 53) % 360,
            x as f64 - 4.5,
            y as f64 - 4.5,
            -(z as f64),
            if k % 2 == 1 { "material = \"mirror\"\n" } else { "" }
        ));
    }
    let scene = d.join("tori.toml");
    std::fs::write(&scene, s).unwrap();
    scene
}

#[test]
fn a_thousand_instances_of_a_100k_triangle_mesh_take_under_a_gigabyte() {
    // Issue 25's target: 1e8 triangles placed, on both backends, in under 1 GB (the mesh is
    // held once, each instance a record). Measured: CPU render 68.5 MB, compare 266.6 MB
    // (software traversal), 302.9 MB (hardware).
    // The images: 18 of 4096 pixels over 1/255 and 6 over 0.1 (0.44%, 0.15%), past the
    // default bounds (0.02%) - sub-pixel triangles seen in 500 mirrors, which f32 and f64 meet
    // differently whether instanced or not: the same grid of a 880-triangle torus at 128x128,
    // which can also be placed as 880,000 separate triangles, gives 29 and 14 pixels
    // instanced against 25 and 14 as objects (docs/speed-and-parity.md, "Instances"). So the bounds here are
    // 1% and 0.5%; the ray counts within the usual 0.1%.
    let d = dir("instances-memory");
    let scene = thousand_tori(&d);
    let (o, peak) = with_peak(cpu_render(&d.join("cpu.png"), 64).arg(&scene));
    assert!(o.status.success(), "{}", stderr(&o));
    eprintln!("cpu: peak {peak}: {}", String::from_utf8_lossy(&o.stdout));
    assert!(peak < 1_000_000_000, "CPU peak {peak}");
    if std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1") {
        eprintln!("a_thousand_instances: GPU half skipped (WHITTED_SKIP_GPU=1)");
        return;
    }
    // Both GPU traversals; the hardware one builds one bottom-level structure of the mesh's
    // 100k boxes and a top level of 1001 instances; where the adapter has no ray queries its
    // one-line refusal is checked instead, and WHITTED_SKIP_HARDWARE=1 skips it, as
    // tests/hardware.rs does. Measured: peak 302.9 MB on the hardware traversal, the same
    // 18 / 6 pixels and 9615 rays as the software one.
    for accel in ["software", "hardware"] {
        if accel == "hardware" && std::env::var("WHITTED_SKIP_HARDWARE").as_deref() == Ok("1") {
            eprintln!("a_thousand_instances: hardware traversal skipped (WHITTED_SKIP_HARDWARE=1)");
            continue;
        }
        let (o, peak) = with_peak(whitted().args([
            "compare",
            scene.to_str().unwrap(),
            "--accel",
            accel,
            "--max-over-1-255",
            "0.01",
            "--max-over-0-1",
            "0.005",
        ]));
        eprintln!(
            "compare --accel {accel}: peak {peak}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        if accel == "hardware" && common::gpu().is_some_and(|g| !common::has_ray_queries(g)) {
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(1), "{err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{err}");
            assert!(err.contains("needs ray queries"), "{err}");
            continue;
        }
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(peak < 1_000_000_000, "compare --accel {accel} peak {peak}");
    }
}

/// A mesh scene in `d` whose OBJ (a triangle) takes its material from `mtl`, named by
/// `mtllib` on `lines` lines.
fn mtl_scene(d: &Path, mtl: &str, lines: usize) -> std::path::PathBuf {
    std::fs::write(d.join("many.mtl"), mtl).unwrap();
    let mut obj = "mtllib many.mtl\n".repeat(lines);
    obj.push_str("v -1 -1 0\nv 1 -1 0\nv 0 1 0\nusemtl m0\nf 1 2 3\n");
    common::binary::mtl_mesh_scene(d, obj.as_bytes())
}

#[test]
fn an_mtl_is_counted_before_it_is_parsed_and_read_once() {
    // Issue 26 (2): an MTL of 4.5 M `newmtl` lines (62 MB, under its 64 MiB cap) reached 3.1 GB
    // under a 1 GB limit before failing, and an OBJ naming one MTL on 100 lines read it 100
    // times (+43 MB a line). Now each material is counted (MTL_BYTES_PER_MATERIAL) before
    // the file is parsed, and a file named again is not read again.
    let d = dir("mtl-memory");
    let n = 300_000;
    let mut mtl = String::new();
    for i in 0..n {
        mtl.push_str(&format!("newmtl m{i}\nKd 0.5 0.5 0.5\n"));
    }
    // Under a limit it does not fit: refused before it is parsed, well below the limit.
    let scene = mtl_scene(&d, &mtl, 1);
    let (o, peak) = with_peak(
        cpu_render(&d.join("out.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "150M"),
    );
    fails_with(&o, &["MTL file", "300000 materials", "WHITTED_MAX_MEMORY"]);
    assert_eq!(peak, 0, "no render, no summary");
    // Without one: the peak stays under the estimate, and naming the file 50 times costs
    // nothing more (within 10%).
    let estimate = n as u64 * whitted::memory::MTL_BYTES_PER_MATERIAL;
    let mut peaks = Vec::new();
    for lines in [1, 50] {
        let scene = mtl_scene(&d, &mtl, lines);
        let (o, peak) = with_peak(cpu_render(&d.join("out.png"), 8).arg(&scene));
        assert!(o.status.success(), "{}", stderr(&o));
        eprintln!("{n} materials named on {lines} lines: peak {peak}, estimate {estimate}");
        assert!(peak <= estimate, "peak {peak} > estimate {estimate}");
        peaks.push(peak);
    }
    assert!(peaks[1] * 10 <= peaks[0] * 11, "{peaks:?}");
}

#[test]
fn memory_running_out_in_a_batch_names_the_scene_and_keeps_what_was_written() {
    // Issue 26 (7): an allocation failure inside a batch ended it with "no output was written",
    // though the scenes before it had been. Now the line names the scene and what is kept.
    let d = dir("oom-batch");
    let small = d.join("small.toml");
    std::fs::write(
        &small,
        "[camera]\n[materials.m]\n[[objects]]\ntype = \"sphere\"\ncenter = [0, 0, 0]\n\
         radius = 0.5\nmaterial = \"m\"\n[[lights]]\nposition = [0, 2, 3]\n",
    )
    .unwrap();
    let heavy = d.join("many.toml");
    many_spheres(&heavy, 100_000);
    let after = d.join("after.toml");
    std::fs::copy(&small, &after).unwrap();
    let o = within(
        Command::new("sh")
            .arg("-c")
            .arg(
                "ulimit -v 250000 && exec \"$0\" render --backend cpu --width 8 --height 8 \
                 -o \"$1\" \"$2\" \"$3\" \"$4\"",
            )
            .arg(env!("CARGO_BIN_EXE_whitted"))
            .arg(d.join("{name}.png"))
            .arg(&small)
            .arg(&heavy)
            .arg(&after)
            .env("WHITTED_MAX_MEMORY", "10G"),
        60,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let last = err.lines().last().unwrap_or("");
    for words in [
        "out of memory while rendering scene 2 of 3",
        "many.toml",
        "the 1 written before it are kept",
        "the scenes after it were not rendered",
    ] {
        assert!(last.contains(words), "{words:?} in {err:?}");
    }
    assert!(!err.contains("no output was written"), "{err}");
    assert!(
        d.join("small.png").exists(),
        "the first scene's output is kept"
    );
    assert!(!d.join("many.png").exists() && !d.join("after.png").exists());
    assert_eq!(temporaries(&d), Vec::<String>::new());
}

#[test]
fn a_tile_is_measured_by_its_header_before_it_is_decoded() {
    // Issue 26 (2): `stitch` decoded and cloned a tile before any check: a ZIP-compressed
    // 8192x8192 EXR of 800 KB peaked at 2.65 GB under a 2 GB limit. The header's sizes are
    // checked against the memory there is first (32 bytes a pixel), and nothing is cloned.
    use exr::prelude::{
        AttributeValue, Encoding, IntegerBounds, Layer, LayerAttributes, SpecificChannels, Text,
        Vec2, WritableImage,
    };
    let d = dir("stitch-memory");
    let n = 8192usize;
    let layer = Layer::new(
        (n, n),
        LayerAttributes::default(),
        Encoding::SMALL_LOSSLESS,
        SpecificChannels::rgb(|_: Vec2<usize>| (0.25f32, 0.5f32, 0.75f32)),
    );
    let mut img = exr::image::Image::from_layer(layer);
    img.attributes.other.insert(
        Text::from(whitted::image::FULL_IMAGE_ATTRIBUTE),
        AttributeValue::IntegerBounds(IntegerBounds::new((0, 0), (n, n))),
    );
    let tile = d.join("tile.exr");
    img.write().to_file(&tile).unwrap();
    let bytes = std::fs::metadata(&tile).unwrap().len();
    eprintln!("tile: {bytes} bytes for {n}x{n}");
    assert!(bytes < 20_000_000, "{bytes}");
    let start = std::time::Instant::now();
    let o = within(
        whitted()
            .args(["stitch"])
            .arg(d.join("out.exr"))
            .arg(&tile)
            .env("WHITTED_MAX_MEMORY", "1G"),
        60,
    );
    fails_with(&o, &["tile.exr", "67108864 pixels", "WHITTED_MAX_MEMORY"]);
    assert!(start.elapsed().as_secs() < 10, "{:?}", start.elapsed());
    assert!(!d.join("out.exr").exists());
}

#[test]
fn long_faces_and_long_arrays_are_counted_before_they_are_read() {
    // Issue 26 (2): an OBJ face line of 2.5 M references (10 MB) peaked at 1.22 GB under a
    // 300 MB limit (the estimate assumed 8 bytes a byte of OBJ); a TOML `background` array
    // of 10 M numbers (20 MB) at 1.51 GB under 1 GB (75 bytes a byte against the 44
    // estimated). Now the faces' triangles and the arrays' elements are counted first.
    let d = dir("long-lines");
    let mut obj = String::new();
    for i in 0..1000 {
        let a = i as f64 * std::f64::consts::TAU / 1000.0;
        obj.push_str(&format!("v {:.6} {:.6} 0\n", a.cos(), a.sin()));
    }
    obj.push('f');
    for i in 0..1_000_000 {
        obj.push_str(&format!(" {}", 1 + i % 1000));
    }
    obj.push('\n');
    std::fs::write(d.join("fan.obj"), obj).unwrap();
    for smooth in [false, true] {
        let scene = d.join(format!("fan-{smooth}.toml"));
        std::fs::write(
            &scene,
            format!(
                "[camera]\nposition = [0, 0, 3]\n[materials.m]\n[[objects]]\ntype = \"mesh\"\n\
                 file = \"fan.obj\"\nmaterial = \"m\"\nsmooth = {smooth}\n[[lights]]\nposition = [0, 0, 3]\n"
            ),
        )
        .unwrap();
        let (o, peak) = with_peak(
            cpu_render(&d.join("o.png"), 8)
                .arg(&scene)
                .env("WHITTED_MAX_MEMORY", "200M"),
        );
        fails_with(&o, &["fan.obj", "999998 triangles", "WHITTED_MAX_MEMORY"]);
        assert_eq!(peak, 0);
        let per = if smooth {
            whitted::memory::SMOOTH_MESH_BYTES_PER_TRIANGLE
        } else {
            whitted::memory::MESH_BYTES_PER_TRIANGLE
        };
        let estimate = 999_998 * per;
        let (o, peak) = with_peak(cpu_render(&d.join("o.png"), 8).arg(&scene));
        assert!(o.status.success(), "{}", stderr(&o));
        eprintln!("a face of 1e6 references, smooth {smooth}: peak {peak}, estimate {estimate}");
        assert!(peak <= estimate, "peak {peak} > estimate {estimate}");
    }
    // An array of 2 million numbers (4 MB of text).
    let scene = d.join("array.toml");
    let mut text = String::from("[render]\nbackground = [");
    text.push_str(&vec!["0"; 2_000_000].join(","));
    text.push_str("]\n[camera]\n");
    std::fs::write(&scene, text).unwrap();
    let estimate = whitted::Scene::parse_memory_estimate_of(&scene).unwrap();
    let (o, peak) = with_peak(
        cpu_render(&d.join("o.png"), 8)
            .arg(&scene)
            .env("WHITTED_MAX_MEMORY", "200M"),
    );
    fails_with(
        &o,
        &[
            "array.toml",
            "reading this 4 MB scene file",
            "WHITTED_MAX_MEMORY",
        ],
    );
    assert_eq!(peak, 0);
    // Without a limit the parser itself refuses the array (background takes 3 numbers): in
    // an address space of the estimate plus what the binary maps before it reads anything
    // (measured: an 8x8 render of the box runs in 120 MB of it), it gets that far without
    // running out.
    let kb = estimate / 1024 + 120_000;
    let o = within(
        Command::new("sh")
            .arg("-c")
            .arg("ulimit -v \"$3\" && exec \"$0\" render --backend cpu --width 8 --height 8 -o \"$1\" \"$2\"")
            .arg(env!("CARGO_BIN_EXE_whitted"))
            .arg(d.join("o.png"))
            .arg(&scene)
            .arg(kb.to_string())
            .env("WHITTED_MAX_MEMORY", "10G"),
        60,
    );
    eprintln!(
        "an array of 2e6 numbers: estimate {estimate}, run in {kb} KB: {}",
        stderr(&o)
    );
    fails_with(&o, &["array.toml", "invalid length"]);
}
