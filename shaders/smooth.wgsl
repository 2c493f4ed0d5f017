// Smooth shading: the interpolated shading normal of a smooth triangle (its vertex normals
// weighted by the point's barycentric coordinates), and the bending of a secondary ray that it
// would send below the surface it leaves.

//#if SMOOTH
// The shading normal at p of a smooth triangle (shading_normal in src/tracer/mod.rs): the vertex
// normals c0, c1, c2 (octahedron-encoded) interpolated with p's barycentric coordinates (from
// the areas of the sub-triangles, each clamped at 0), turned to the side of n, the facing
// geometric normal (`outward` is the winding's); n itself where the result is zero or on the
// other side of the surface.
fn smooth_normal(p: vec3<f32>, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, c0: u32, c1: u32, c2: u32, n: vec3<f32>, outward: vec3<f32>) -> vec3<f32> {
    let b = barycentric(p, v0, v1, v2);
    let s = b.x * decode_normal(c0) + b.y * decode_normal(c1) + b.z * decode_normal(c2);
    return oriented(s, n, outward);
}

// The barycentric weights of p in the triangle (barycentric in src/rules.rs).
fn barycentric(p: vec3<f32>, v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>) -> vec3<f32> {
    let e = cross(v1 - v0, v2 - v0);
    let b0 = max(dot(e, cross(v2 - v1, p - v1)), 0.0);
    let b1 = max(dot(e, cross(v0 - v2, p - v2)), 0.0);
    let b2 = max(dot(e, cross(v1 - v0, p - v0)), 0.0);
    let sum = b0 + b1 + b2;
    var b = vec3<f32>(1.0 / 3.0);
    if dot(e, e) > 0.0 && sum > 0.0 && sum < T_INF {
        b = vec3<f32>(b0, b1, b2) / sum;
    }
    return b;
}

// The interpolated normal s turned to the side of n, unit; n where that fails.
fn oriented(s_in: vec3<f32>, n: vec3<f32>, outward: vec3<f32>) -> vec3<f32> {
    var s = s_in;
    if dot(outward, n) < 0.0 {
        s = -s;
    }
    let len = length(s);
    if !(len > 0.0 && len < T_INF) || dot(s, n) <= 0.0 {
        return n;
    }
    return s / len;
}

//#if BAKED
//#else
// The shading normal of the primitive a hit names at p, on the side of the facing geometric
// normal n: interpolated for a smooth triangle, n for everything else (a flat triangle's
// three vertex normals are its own normal).
fn shading_at(h: Hit, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
//#if INSTANCES
    if h.prim == PRIM_INSTANCE {
        // In the mesh's space: the point's weights there (affine maps keep them), each
        // vertex normal placed as the CPU places it, then interpolated.
        let inst = instances[instance_of(h.index)];
        let ti = inst.first + h.index - inst.base;
        let tri = triangles[ti];
        let c = smooth_normals[ti];
        if c.n0 == tri.normal_oct && c.n1 == tri.normal_oct && c.n2 == tri.normal_oct {
            return n;
        }
        let b = barycentric(to_mesh(inst, p), tri.v0, tri.v1, tri.v2);
        let s = b.x * normal_from_mesh(inst, decode_normal(c.n0)) + b.y * normal_from_mesh(inst, decode_normal(c.n1)) + b.z * normal_from_mesh(inst, decode_normal(c.n2));
        return oriented(s, n, normal_from_mesh(inst, decode_normal(tri.normal_oct)));
    }
//#endif
    if h.prim != PRIM_TRIANGLE {
        return n;
    }
    let tri = triangles[h.index];
    let c = smooth_normals[h.index];
    if c.n0 == tri.normal_oct && c.n1 == tri.normal_oct && c.n2 == tri.normal_oct {
        return n;
    }
    return smooth_normal(p, tri.v0, tri.v1, tri.v2, c.n0, c.n1, c.n2, n, decode_normal(tri.normal_oct));
}
//#endif
//#endif

// A secondary ray's direction d kept on the side `side` of the surface it leaves (bend in
// src/tracer/mod.rs: at least BEND above it), where the shading normal is not the geometric one.
fn bend(d: vec3<f32>, side: vec3<f32>, shading: vec3<f32>) -> vec3<f32> {
//#if SMOOTH
    if all(shading == side) || all(shading == -side) {
        return d;
    }
    let above = dot(d, side);
    if above >= BEND {
        return d;
    }
    let along = d - above * side;
    let len = length(along);
    if len == 0.0 {
        return side;
    }
    return (sqrt(1.0 - BEND * BEND) / len) * along + BEND * side;
//#else
    return d;
//#endif
}
