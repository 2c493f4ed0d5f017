//! Probe of a driver's loop cap (docs/architecture.md, "The loop budget"): one loop per invocation of n
//! iterations, n from a uniform, each iteration counted in storage; an invocation whose count
//! comes back below n had its loop ended by the driver. Mesa 22.3's llvmpipe ends every loop
//! of a SIMD vector after 65535 iterations in all (LP_MAX_TGSI_LOOP_ITERATIONS).
//!
//! `cargo run --release --example loop_cap_probe -- [N...]` (default 1000 65535 70000 1000000).
use wgpu::util::DeviceExt;

mod common;

const SHADER: &str = r#"
@group(0) @binding(0) var<uniform> n: vec4<u32>;
@group(0) @binding(1) var<storage, read_write> counts: array<u32>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) g: vec3<u32>) {
    var c = 0u;
    loop {
        if c >= n.x { break; }
        c += 1u;
        counts[g.x] = c;
    }
}
"#;

fn main() {
    let ns: Vec<u32> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let ns = if ns.is_empty() {
        vec![1000, 65535, 70000, 1_000_000]
    } else {
        ns
    };
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&Default::default())).expect("an adapter");
    let info = adapter.get_info();
    println!("{} ({} {})", info.name, info.driver, info.driver_info);
    let (device, queue) =
        pollster::block_on(adapter.request_device(&Default::default())).expect("a device");
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    for n in ns {
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: None,
            contents: bytemuck::cast_slice(&[n, 0, 0, 0]),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let bytes = 64 * 4;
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
        common::one_workgroup(&device, &queue, &pipeline, &[&uniform, &out], |enc| {
            enc.copy_buffer_to_buffer(&out, 0, &read, 0, bytes)
        });
        read.slice(..).map_async(wgpu::MapMode::Read, |_| {});
        common::wait(&device);
        let counts: Vec<u32> =
            bytemuck::cast_slice(&read.slice(..).get_mapped_range().expect("mapped")).to_vec();
        let least = counts.iter().min().copied().unwrap_or(0);
        println!(
            "n {n}: least count {least} of 64 invocations: {}",
            if least == n {
                "every loop ran to its end"
            } else {
                "loops ended by the driver"
            }
        );
    }
}
