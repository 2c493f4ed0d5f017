// Ray-primitive intersection in f32, the same algorithms as src/tracer/intersect.rs (the reasons
// for each are written there): the sphere, plane and watertight triangle tests, the offset of a
// new ray's origin off a surface, and the decoding of the packed normals.

// Haines et al. (Ray Tracing Gems ch. 7): discriminant from the centre's distance to the ray's
// line, near root c / q. Returns t in (0, t_max), or -1. (NAIVE_SPHERE: the textbook formula,
// kept to measure what this buys.)
fn hit_sphere(center: vec3<f32>, radius: f32, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
//#if NAIVE_SPHERE
    let fn_ = o - center;
    let an = dot(d, d);
    let bn = 2.0 * dot(fn_, d);
    let cn = dot(fn_, fn_) - radius * radius;
    let dn = bn * bn - 4.0 * an * cn;
    if dn < 0.0 {
        return -1.0;
    }
    let sq = sqrt(dn);
    let n0 = (-bn - sq) / (2.0 * an);
    let n1 = (-bn + sq) / (2.0 * an);
    let tn = select(n1, n0, n0 > 0.0);
    if tn > 0.0 && tn < t_max {
        return tn;
    }
    return -1.0;
//#else
    let f = o - center;
    let a = dot(d, d);
    let b = dot(f, d);
    let c = dot(f, f) - radius * radius;
    let perp = f - (b / a) * d;
    let disc = a * (radius * radius - dot(perp, perp));
    if disc < 0.0 {
        return -1.0;
    }
    let q = -(b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
    if q == 0.0 {
        return -1.0;
    }
    let t0 = c / q;
    let t1 = q / a;
    let near = min(t0, t1);
    let far = max(t0, t1);
    let t = select(far, near, near > 0.0);
    if t > 0.0 && t < t_max {
        return t;
    }
    return -1.0;
//#endif
}

fn hit_plane(point: vec3<f32>, normal: vec3<f32>, o: vec3<f32>, d: vec3<f32>, t_max: f32) -> f32 {
    let denom = dot(normal, d);
    if denom == 0.0 {
        return -1.0;
    }
    let t = dot(normal, point - o) / denom;
    if t > 0.0 && t < t_max {
        return t;
    }
    return -1.0;
}

// The per-ray part of the watertight test (Woop, Benthin, Wald 2013): the axis the ray runs
// along most (kz), the two others in an order that keeps the winding, and the shear.
struct Shear {
    kx: u32,
    ky: u32,
    kz: u32,
    s: vec3<f32>,
}

fn make_shear(d: vec3<f32>) -> Shear {
    // Ties go to the lower axis, as glam's max_position does on the CPU.
    let a = abs(d);
    var kz = 0u;
    var largest = a.x;
    if a.y > largest {
        largest = a.y;
        kz = 1u;
    }
    if a.z > largest {
        kz = 2u;
    }
    var kx = (kz + 1u) % 3u;
    var ky = (kx + 1u) % 3u;
    if d[kz] < 0.0 {
        let tmp = kx;
        kx = ky;
        ky = tmp;
    }
    return Shear(kx, ky, kz, vec3<f32>(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]));
}

// `edge`: the edge tolerance, TIE for closest hits and 0 for shadow rays (intersect_shadow in
// src/tracer/intersect.rs says why).
fn hit_triangle(v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, o: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
    let a = v0 - o;
    let b = v1 - o;
    let c = v2 - o;
    let ax = a[sh.kx] - sh.s.x * a[sh.kz];
    let ay = a[sh.ky] - sh.s.y * a[sh.kz];
    let bx = b[sh.kx] - sh.s.x * b[sh.kz];
    let by = b[sh.ky] - sh.s.y * b[sh.kz];
    let cx = c[sh.kx] - sh.s.x * c[sh.kz];
    let cy = c[sh.ky] - sh.s.y * c[sh.kz];
    let u = cx * by - cy * bx;
    let v = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let det = u + v + w;
    if det == 0.0 {
        return -1.0;
    }
    // Inside, or within `edge` of an edge (every barycentric coordinate at least -edge), as
    // on the CPU: with edge = TIE a ray through the edge where two walls meet hits both.
    let e = edge * abs(det);
    if (u < -e || v < -e || w < -e) && (u > e || v > e || w > e) {
        return -1.0;
    }
    let t_scaled = u * (sh.s.z * a[sh.kz]) + v * (sh.s.z * b[sh.kz]) + w * (sh.s.z * c[sh.kz]);
    let t = t_scaled / det;
    if t > 0.0 && t < t_max {
        return t;
    }
    return -1.0;
}

// Wachter & Binder (Ray Tracing Gems ch. 6): move p off its surface along n by 256 ulps of
// each coordinate, or, where |p| < scale / 32 and ulps are too small, by scale / 65536; scale
// is max(|origin|, t) of the ray that found p; then keep the move's part along n alone
// (offset_origin in src/rules.rs says why).
// (FIXED_OFFSET: a fixed distance, kept to measure what this buys.)
fn offset_origin(p: vec3<f32>, n: vec3<f32>, scale: f32) -> vec3<f32> {
//#if FIXED_OFFSET
    return p + FIXED_OFFSET_DISTANCE * n;
//#else
    let of_i = vec3<i32>(OFFSET_INT_SCALE * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    let moved = select(p_i, p + (scale * OFFSET_FLOAT_SCALE) * n, abs(p) < vec3<f32>(scale * OFFSET_ORIGIN));
    // Along n only (offset_origin in src/rules.rs says why).
    return p + dot(moved - p, n) * n;
//#endif
}

// Decodes an octahedron-encoded unit normal (encode_normal in src/gpu/layout/normal.rs).
fn decode_normal(bits: u32) -> vec3<f32> {
    let p = unpack2x16snorm(bits);
    var n = vec3<f32>(p.x, p.y, 1.0 - abs(p.x) - abs(p.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}
