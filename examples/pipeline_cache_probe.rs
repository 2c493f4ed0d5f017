//! Probe of wgpu's pipeline cache on this adapter (issue 41: does it help a new process beyond
//! the driver's own disk cache?). Compiles a shader heavy enough to time (a long unrolled
//! function) and dispatches it once, with a `PipelineCache` seeded from FILE when it exists,
//! then writes the cache's data back to FILE. Run it twice with the driver's cache off
//! (MESA_SHADER_CACHE_DISABLE=true): if the second run's compile is not shorter, the cache
//! holds no compiled code for this driver.
//!
//! `cargo run --release --example pipeline_cache_probe -- FILE`
use std::time::Instant;

mod common;

fn shader() -> String {
    let mut s = String::from(
        "@group(0) @binding(0) var<storage, read_write> out: array<f32>;\n\
         @compute @workgroup_size(64)\nfn main(@builtin(global_invocation_id) g: vec3<u32>) {\n    var x = f32(g.x);\n",
    );
    for i in 0..600 {
        s.push_str(&format!(
            "    x = select(x * 1.0001 + {i}.0, sqrt(abs(x)) + {i}.5, x > {i}.25);\n"
        ));
    }
    s.push_str("    out[g.x] = x;\n}\n");
    s
}

fn main() {
    let file = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "/tmp/pipeline_cache.bin".into());
    let instance =
        wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let adapter =
        pollster::block_on(instance.request_adapter(&Default::default())).expect("an adapter");
    let info = adapter.get_info();
    let has = adapter.features().contains(wgpu::Features::PIPELINE_CACHE);
    println!(
        "{} ({} {}): PIPELINE_CACHE {has}",
        info.name, info.driver, info.driver_info
    );
    let desc = wgpu::DeviceDescriptor {
        required_features: if has {
            wgpu::Features::PIPELINE_CACHE
        } else {
            wgpu::Features::empty()
        },
        ..Default::default()
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc)).expect("a device");
    let seed = std::fs::read(&file).ok();
    let cache = has.then(|| {
        // SAFETY: the data, if any, came from get_data of this probe on this adapter.
        #[allow(unsafe_code)]
        unsafe {
            device.create_pipeline_cache(&wgpu::PipelineCacheDescriptor {
                label: None,
                data: seed.as_deref(),
                fallback: true,
            })
        }
    });
    println!("seeded with {} bytes", seed.as_ref().map_or(0, |s| s.len()));
    let t0 = Instant::now();
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(shader().into()),
    });
    // naga's part (parse, validation, SPIR-V) apart from the driver's.
    let naga = t0.elapsed();
    let t = Instant::now();
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: cache.as_ref(),
    });
    let created = t.elapsed();
    let out = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 256,
        usage: wgpu::BufferUsages::STORAGE,
        mapped_at_creation: false,
    });
    common::one_workgroup(&device, &queue, &pipeline, &[&out], |_| {});
    common::wait(&device);
    println!(
        "naga {:.3} s; driver: pipeline created in {:.3} s, first dispatch done at {:.3} s",
        naga.as_secs_f64(),
        created.as_secs_f64(),
        t.elapsed().as_secs_f64()
    );
    if let Some(data) = cache.as_ref().and_then(|c| c.get_data()) {
        println!("cache data: {} bytes -> {file}", data.len());
        let _ = std::fs::write(&file, data);
    }
}
