// Entry point that writes the sample positions of rng.wgsl, so a test can compare them bit
// for bit with src/sample.rs.

struct SampleQuery {
    count: u32,
    samples: u32,
    _pad0: u32,
    _pad1: u32,
}

@group(0) @binding(0) var<uniform> query: SampleQuery;
@group(0) @binding(1) var<storage, read> pixels: array<u32>;
@group(0) @binding(2) var<storage, read_write> positions: array<vec2<u32>>;

@compute @workgroup_size(64, 1, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= query.count * query.samples {
        return;
    }
    let off = sample_offset(pixels[i / query.samples], i % query.samples, query.samples, cmj_grid(query.samples));
    positions[i] = bitcast<vec2<u32>>(off);
}
