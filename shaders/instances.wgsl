// Instances: a mesh's tree placed in the scene by an affine map (struct Instance in
// src/gpu/layout/structs.rs). The traversals move the ray into the mesh's space; these map
// points, directions and normals between the spaces and find the instance of a primitive.

//#if INSTANCES
// The instance whose mesh the traversal is in (st.q.inst), or NO_INSTANCE in the top-level
// tree.
const NO_INSTANCE: u32 = 0xffffffffu;

// A point of the scene (relative to its origin) in the mesh space of `inst`.
fn to_mesh(inst: Instance, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(inst.w0.xyz, p) + inst.w0.w, dot(inst.w1.xyz, p) + inst.w1.w, dot(inst.w2.xyz, p) + inst.w2.w);
}

// A direction of the scene in the mesh space of `inst`.
fn dir_to_mesh(inst: Instance, d: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(inst.w0.xyz, d), dot(inst.w1.xyz, d), dot(inst.w2.xyz, d));
}

// A normal of the mesh's space in the scene's, unit: the inverse transpose of the placement
// (W^T n), as the CPU places a mesh's normals (which keeps a mirrored mesh's outside out).
fn normal_from_mesh(inst: Instance, n: vec3<f32>) -> vec3<f32> {
    return normalize(n.x * inst.w0.xyz + n.y * inst.w1.xyz + n.z * inst.w2.xyz);
}

// The material of a triangle of the mesh `inst` places: the instance's, or the triangle's own.
fn instance_material(inst: Instance, tri: Triangle) -> u32 {
    return select(inst.material, tri.material, inst.material == NO_MATERIAL);
}

// Whether triangle tri of the mesh `inst` places, met at t by a shadow ray, blocks it.
fn instance_blocks(inst: Instance, tri: Triangle, t: f32) -> bool {
    let n = normal_from_mesh(inst, decode_normal(tri.normal_oct));
    return materials[instance_material(inst, tri)].shadow != 0u && !leaves(n, t);
}

// The instance that places primitive v: the last whose base is at most v (instances are in
// the order of their bases, each mesh has a triangle), by bisection in straight-line code
// (no loop, so nothing for the loop budget to pay): steps of 2^23 down to 1 reach every index
// below 2^24, the most instances a scene may have.
fn instance_of(v: u32) -> u32 {
    let n = arrayLength(&instances);
    var lo = 0u;
    lo = bisect(lo, 8388608u, n, v);
    lo = bisect(lo, 4194304u, n, v);
    lo = bisect(lo, 2097152u, n, v);
    lo = bisect(lo, 1048576u, n, v);
    lo = bisect(lo, 524288u, n, v);
    lo = bisect(lo, 262144u, n, v);
    lo = bisect(lo, 131072u, n, v);
    lo = bisect(lo, 65536u, n, v);
    lo = bisect(lo, 32768u, n, v);
    lo = bisect(lo, 16384u, n, v);
    lo = bisect(lo, 8192u, n, v);
    lo = bisect(lo, 4096u, n, v);
    lo = bisect(lo, 2048u, n, v);
    lo = bisect(lo, 1024u, n, v);
    lo = bisect(lo, 512u, n, v);
    lo = bisect(lo, 256u, n, v);
    lo = bisect(lo, 128u, n, v);
    lo = bisect(lo, 64u, n, v);
    lo = bisect(lo, 32u, n, v);
    lo = bisect(lo, 16u, n, v);
    lo = bisect(lo, 8u, n, v);
    lo = bisect(lo, 4u, n, v);
    lo = bisect(lo, 2u, n, v);
    lo = bisect(lo, 1u, n, v);
    return lo;
}

// One step of instance_of: lo + step where that instance is still at or before v.
fn bisect(lo: u32, step: u32, n: u32, v: u32) -> u32 {
    let mid = lo + step;
    if mid < n && instances[min(mid, n - 1u)].base <= v {
        return mid;
    }
    return lo;
}
//#endif
