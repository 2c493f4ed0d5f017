//! Probe for issue 11 (docs/speed-and-parity.md, "Where the GPU path's time goes"): camera rays through the 4-wide BVH,
//! closest hit only, traversed per lane against a subgroup packet (one node order for the
//! subgroup: a child is entered if any lane enters it), with a kernel that only reads and
//! writes for the dispatch overhead. Both traversals must find the same distances.
//!
//! `cargo run --release --example packet_probe -- [SIZE] [MESH]`, MESH an index into
//! `whitted::bench::bench_meshes()`.
use std::time::Instant;
use wgpu::util::DeviceExt;
use whitted::Render;

const COMMON: &str = r#"
struct WideNode { lo_x: vec4<f32>, lo_y: vec4<f32>, lo_z: vec4<f32>, hi_x: vec4<f32>, hi_y: vec4<f32>, hi_z: vec4<f32>, child: vec4<u32> }
struct Tri { v0: vec3<f32>, material: u32, v1: vec3<f32>, n: u32, v2: vec3<f32>, pad: u32 }
@group(0) @binding(0) var<storage, read> nodes: array<WideNode>;
@group(0) @binding(1) var<storage, read> tris: array<Tri>;
@group(0) @binding(2) var<storage, read> rays: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> outp: array<vec2<f32>>;
// The eye relative to the scene's origin (the renderer's placement, rules::origin).
const EYE: vec3<f32> = vec3<f32>(EYE_X, EYE_Y, EYE_Z);
const LEAF: u32 = 0x80000000u;
fn slabs(lo: vec4<f32>, hi: vec4<f32>, o: f32, inv: f32, near: ptr<function, vec4<f32>>, far: ptr<function, vec4<f32>>) {
    let a = (lo - vec4<f32>(o)) * inv;
    let b = (hi - vec4<f32>(o)) * inv;
    *near = max(*near, min(a, b));
    *far = min(*far, max(a, b) * 1.0000004);
}
fn wide_hit(w: WideNode, o: vec3<f32>, inv: vec3<f32>, t_max: f32) -> vec4<f32> {
    var near = vec4<f32>(0.0);
    var far = vec4<f32>(t_max);
    let inside = (w.lo_x <= w.hi_x) & (w.lo_y <= w.hi_y) & (w.lo_z <= w.hi_z);
    slabs(w.lo_x, w.hi_x, o.x, inv.x, &near, &far);
    slabs(w.lo_y, w.hi_y, o.y, inv.y, &near, &far);
    slabs(w.lo_z, w.hi_z, o.z, inv.z, &near, &far);
    return select(vec4<f32>(-1.0), near, inside & (near <= far));
}
fn tri_hit(t: Tri, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    let e1 = t.v1 - t.v0; let e2 = t.v2 - t.v0;
    let p = cross(d, e2); let det = dot(e1, p);
    if abs(det) < 1e-12 { return -1.0; }
    let inv = 1.0 / det; let s = o - t.v0;
    let u = dot(s, p) * inv; if u < 0.0 || u > 1.0 { return -1.0; }
    let q = cross(s, e1); let v = dot(d, q) * inv; if v < 0.0 || u + v > 1.0 { return -1.0; }
    let tt = dot(e2, q) * inv;
    if tt > 1e-6 && tt < t_max { return tt; }
    return -1.0;
}
fn order(ka: ptr<function, f32>, va: ptr<function, u32>, kb: ptr<function, f32>, vb: ptr<function, u32>) {
    if *kb < *ka { let k = *ka; let v = *va; *ka = *kb; *va = *vb; *kb = k; *vb = v; }
}
"#;

/// The traversal, per lane; its variants replace KEY (how a child's entry distance is
/// combined across lanes), TRI_HIT, and the //SHEAR and //DEAD lines ([`variant`]).
const TRAVERSAL: &str = r#"
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) g: vec3<u32>, @builtin(num_workgroups) nw: vec3<u32>) {
    let w_px = nw.x * 8u;
    let i = g.y * w_px + g.x;
    let o = EYE;
    let d = rays[i].xyz;
    var best = select(0.0, 1e30, rays[i].w > 0.0);
    let inv = 1.0 / d;
    //SHEAR
    var stack: array<u32, 64>;
    var sp = 0u;
    var node = 0u;
    var visits = 0u;
    let miss = bitcast<f32>(0x7f800000u);
    loop {
        visits += 1u;
        var descend = false;
        //DEAD
        if (node & LEAF) != 0u {
            let count = ((node >> 28u) & 7u) + 1u;
            let first = node & 0x0fffffffu;
            for (var k = first; k < first + count; k++) {
                let t = TRI_HIT;
                if t > 0.0 { best = t; }
            }
        } else {
            let w = nodes[node];
            let t = wide_hit(w, o, inv, best);
            var k0 = KEY(select(miss, t.x, t.x >= 0.0)); var k1 = KEY(select(miss, t.y, t.y >= 0.0));
            var k2 = KEY(select(miss, t.z, t.z >= 0.0)); var k3 = KEY(select(miss, t.w, t.w >= 0.0));
            var v0 = w.child.x; var v1 = w.child.y; var v2 = w.child.z; var v3 = w.child.w;
            order(&k0, &v0, &k1, &v1); order(&k2, &v2, &k3, &v3); order(&k0, &v0, &k2, &v2);
            order(&k1, &v1, &k3, &v3); order(&k1, &v1, &k2, &v2);
            if k0 < miss {
                node = v0; descend = true;
                if k3 < miss { stack[sp] = v3; sp += 1u; }
                if k2 < miss { stack[sp] = v2; sp += 1u; }
                if k1 < miss { stack[sp] = v1; sp += 1u; }
            }
        }
        if !descend {
            if sp == 0u { break; }
            sp -= 1u;
            node = stack[sp];
        }
    }
    outp[i] = vec2<f32>(best, f32(visits));
}
"#;

/// A branch that no lane takes, in the node loop: what a dead block costs on the driver.
const DEAD: &str = r#"if best < -1.0 {
            var acc = vec4<f32>(best);
            for (var j = 0u; j < 64u; j++) {
                acc = sin(acc * 1.1 + vec4<f32>(f32(j))) * cos(acc);
            }
            best = acc.x;
        }"#;

/// The traversal kernel: `packet` makes the subgroup follow one node order (a child entered
/// if any lane enters it, ordered by the nearest lane's entry); `dead` adds [`DEAD`];
/// `watertight` tests triangles with the renderer's own test (shaders/primitives.wgsl).
fn variant(packet: bool, dead: bool, watertight: bool) -> Result<String, &'static str> {
    let mut k = TRAVERSAL
        .replace("KEY", if packet { "subgroupMin" } else { "" })
        .replace("//DEAD", if dead { DEAD } else { "" });
    if watertight {
        let src = include_str!("../shaders/primitives.wgsl");
        let (start, end) = (src.find("struct Shear {"), src.find("// Wachter & Binder"));
        let shear = match (start, end) {
            (Some(a), Some(b)) if a < b => &src[a..b],
            _ => return Err("shaders/primitives.wgsl no longer holds Shear and hit_triangle"),
        };
        k = format!("{shear}{k}")
            .replace("//SHEAR", "let sh = make_shear(d);")
            .replace(
                "TRI_HIT",
                "hit_triangle(tris[k].v0, tris[k].v1, tris[k].v2, o, sh, best, 0.0)",
            );
    } else {
        k = k.replace("TRI_HIT", "tri_hit(tris[k], o, d, best)");
    }
    Ok(k)
}

const NULL: &str = r#"
@compute @workgroup_size(8, 8)
fn main(@builtin(global_invocation_id) g: vec3<u32>, @builtin(num_workgroups) nw: vec3<u32>) {
    let i = g.y * nw.x * 8u + g.x;
    outp[i] = vec2<f32>(rays[i].x + f32(arrayLength(&nodes)) + tris[0].v0.x, 1.0);
}
"#;

/// One kernel dispatch: its wall time (ms) and output.
type KernelRun = Result<(f64, Vec<[f32; 2]>), Box<dyn std::error::Error>>;

/// GPU and CPU trace times (ms) and rays of one render each.
type Run = (f64, f64, u64, u64);

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let size: u32 = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(512);
    let which: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    if size == 0 || !size.is_multiple_of(8) {
        return Err("SIZE: a positive multiple of 8".into());
    }
    let meshes = whitted::bench::bench_meshes();
    let (name, mesh) = meshes
        .get(which)
        .ok_or("MESH: an index into bench_meshes()")?;
    let scene = whitted::bench::box_with_mesh(mesh, "diffuse", size, size)?;
    let mut tri_only = scene.clone();
    tri_only
        .objects
        .retain(|o| matches!(o.shape, whitted::scene::Shape::Triangle { .. }));
    let packed = whitted::gpu::layout::pack(&tri_only)?;
    let basis = scene
        .camera
        .basis()
        .map_err(|e| whitted::Error::Invalid(e.to_string()))?;
    let mut rays = Vec::new();
    for y in 0..size {
        for x in 0..size {
            let d = basis.direction(x as f64 + 0.5, y as f64 + 0.5, size, size);
            rays.push([d.x as f32, d.y as f32, d.z as f32, 1.0]);
        }
    }
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter = pollster::block_on(instance.request_adapter(&Default::default()))?;
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: wgpu::Features::SUBGROUP,
        required_limits: adapter.limits(),
        ..Default::default()
    }))?;
    let nodes = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&packed.wide),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let tris = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&packed.triangles),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let rb = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: bytemuck::cast_slice(&rays),
        usage: wgpu::BufferUsages::STORAGE,
    });
    let bytes = (rays.len() * 8) as u64;
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes,
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let read = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    println!(
        "{name}: {} tris, {} wide nodes, {size}x{size}",
        packed.triangles.len(),
        packed.wide.len()
    );
    // One dispatch of a kernel over every ray, its output read back: wall time (ms) and output.
    let run_kernel = |pipe: &wgpu::ComputePipeline, bg: &wgpu::BindGroup| -> KernelRun {
        let t0 = Instant::now();
        let mut enc = device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            pass.set_pipeline(pipe);
            pass.set_bind_group(0, bg, &[]);
            pass.dispatch_workgroups(size / 8, size / 8, 1);
        }
        enc.copy_buffer_to_buffer(&out, 0, &read, 0, bytes);
        let idx = queue.submit([enc.finish()]);
        read.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        device.poll(wgpu::PollType::Wait {
            submission_index: Some(idx),
            timeout: None,
        })?;
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        let data =
            bytemuck::cast_slice::<u8, [f32; 2]>(&read.slice(..).get_mapped_range()?[..]).to_vec();
        read.unmap();
        Ok((ms, data))
    };
    let mut lane = None;
    let mut results = Vec::new();
    for (label, body) in [
        ("lane", variant(false, false, false)?),
        ("packet", variant(true, false, false)?),
        ("null", NULL.to_string()),
        ("dead", variant(false, true, false)?),
        ("wt", variant(false, false, true)?),
    ] {
        let [ex, ey, ez] = packed.params.eye;
        let src = format!("{COMMON}{body}")
            .replace("EYE_X", &format!("{ex:?}"))
            .replace("EYE_Y", &format!("{ey:?}"))
            .replace("EYE_Z", &format!("{ez:?}"));
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: None,
            source: wgpu::ShaderSource::Wgsl(src.into()),
        });
        let pipe = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let bg = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipe.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: nodes.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: tris.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: rb.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let mut times = Vec::new();
        let mut data: Vec<[f32; 2]> = Vec::new();
        for _ in 0..7 {
            let (ms, d) = run_kernel(&pipe, &bg)?;
            times.push(ms);
            data = d;
        }
        times.sort_by(|a, b| a.total_cmp(b));
        let visits: f64 = data.iter().map(|v| v[1] as f64).sum::<f64>() / data.len() as f64;
        let hits = data.iter().filter(|v| v[0] < 1e29).count();
        println!(
            "{label:7} median {:7.2} ms  min {:7.2} ms  visits/ray {visits:6.1}  hits {hits}",
            times[3], times[0]
        );
        results.push(data);
        if label == "lane" {
            lane = Some((pipe, bg));
        }
    }
    // The renderers on the same camera rays: one sample at the pixel centre, no lights, no
    // secondary rays (the image is the ambient term of the first hit).
    let mut plain = tri_only.clone();
    plain.lights.clear();
    plain.render.max_depth = 0;
    plain.render.samples = 1;
    let gpu = whitted::GpuRenderer::new()?;
    let mut runs = Vec::new();
    // Interleaved, so that the three stand side by side on a noisy machine: the bare per-lane
    // traversal (what a wavefront's closest-hit kernel would run for these rays, with nothing
    // else in it), the renderer's whole GPU render and the CPU reference's.
    let (lane_pipe, lane_bg) = lane.ok_or("no lane kernel")?;
    let mut bare = Vec::new();
    for _ in 0..5 {
        bare.push(run_kernel(&lane_pipe, &lane_bg)?.0);
        let Render { stats: g, .. } = gpu.render(&plain)?;
        let Render { stats: c, .. } = whitted::cpu::render(&plain)?;
        runs.push((
            g.trace_time().as_secs_f64() * 1e3,
            c.trace_time().as_secs_f64() * 1e3,
            g.rays,
            c.rays,
        ));
    }
    bare.sort_by(|a, b| a.total_cmp(b));
    let median = |f: &dyn Fn(&Run) -> f64| {
        let mut v: Vec<f64> = runs.iter().map(f).collect();
        v.sort_by(|a, b| a.total_cmp(b));
        v[v.len() / 2]
    };
    let Render { stats: g, .. } = gpu.render(&plain)?;
    println!(
        "renderer gpu: {} dispatches, {:.1} loops, {:.1} nodes, {:.1} prims per ray, setup {:.2} ms, build {:.2} ms, elapsed {:.2} ms",
        g.dispatches,
        g.loops as f64 / g.rays as f64,
        g.nodes as f64 / g.rays as f64,
        g.prims as f64 / g.rays as f64,
        g.setup.as_secs_f64() * 1e3,
        g.build.as_secs_f64() * 1e3,
        g.elapsed.as_secs_f64() * 1e3
    );
    let (g_ms, c_ms, b_ms) = (median(&|r| r.0), median(&|r| r.1), bare[bare.len() / 2]);
    println!(
        "renderer gpu {g_ms:7.2} ms  cpu {c_ms:7.2} ms  rays {} / {}",
        runs[0].2, runs[0].3
    );
    println!(
        "interleaved: bare {b_ms:7.2} ms  renderer gpu {g_ms:7.2} ms  cpu {c_ms:7.2} ms  speed over cpu: bare {:.2}x  renderer {:.2}x",
        c_ms / b_ms,
        c_ms / g_ms
    );
    let diff = results[0]
        .iter()
        .zip(&results[1])
        .filter(|(a, b)| a[0] != b[0])
        .count();
    println!("t differs on {diff} rays");
    Ok(())
}
