// Resource bindings of the trace entry point; only the kinds the scene contains are declared.

@group(0) @binding(0) var<uniform> params: Params;
//#if BAKED
// The materials, lights and primitives are constants of the generated code instead.
//#else
@group(0) @binding(1) var<storage, read> materials: array<Material>;

fn material_at(i: u32) -> Material {
    return materials[i];
}

//#if LIGHTS
@group(0) @binding(2) var<storage, read> lights: array<Light>;

fn light_at(i: u32) -> Light {
    return lights[i];
}
//#endif
//#if SPHERES
@group(0) @binding(3) var<storage, read> spheres: array<Sphere>;
//#endif
//#if PLANES
@group(0) @binding(4) var<storage, read> planes: array<Plane>;
//#endif
//#if TRIANGLES
@group(0) @binding(5) var<storage, read> triangles: array<Triangle>;
//#endif
//#if BVH
@group(0) @binding(7) var<storage, read> bvh_wide: array<WideNode>;
//#if SPHERES
// With spheres in the tree a leaf names its primitives here; triangles alone need no list.
@group(0) @binding(8) var<storage, read> bvh_refs: array<u32>;
//#endif
//#endif
//#endif
// One entry per pixel of the tile.
@group(0) @binding(6) var<storage, read_write> output: array<PixelOut>;
//#if RESUMABLE
// One resume record per pixel of the tile (struct Resume in trace.wgsl).
@group(0) @binding(9) var<storage, read_write> resume: array<Resume>;
//#endif
