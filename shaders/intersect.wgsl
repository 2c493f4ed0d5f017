// Ray-primitive intersection in f32, the same algorithms as src/cpu/intersect.rs (the reasons
// for each are written there), closest-hit and shadow (any-hit) queries over the scene.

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

fn hit_triangle(v0: vec3<f32>, v1: vec3<f32>, v2: vec3<f32>, o: vec3<f32>, sh: Shear, t_max: f32) -> f32 {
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
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return -1.0;
    }
    let det = u + v + w;
    if det == 0.0 {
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
// is max(|origin|, t) of the ray that found p (src/cpu/intersect.rs says why).
// (FIXED_OFFSET: a fixed distance, kept to measure what this buys.)
fn offset_origin(p: vec3<f32>, n: vec3<f32>, scale: f32) -> vec3<f32> {
//#if FIXED_OFFSET
    return p + FIXED_OFFSET_DISTANCE * n;
//#else
    let of_i = vec3<i32>(256.0 * n);
    let p_i = bitcast<vec3<f32>>(bitcast<vec3<i32>>(p) + select(of_i, -of_i, p < vec3<f32>(0.0)));
    return select(p_i, p + (scale / 65536.0) * n, abs(p) < vec3<f32>(scale / 32.0));
//#endif
}

struct Hit {
    t: f32,
    prim: u32,
    index: u32,
}

fn closest_hit(o: vec3<f32>, d: vec3<f32>) -> Hit {
    var best = Hit(T_INF, PRIM_NONE, 0u);
//#if SPHERES
    for (var i = 0u; i < params.n_spheres; i++) {
        loops += 1u;
        let s = spheres[i];
        let t = hit_sphere(s.center, s.radius, o, d, best.t);
        if t > 0.0 {
            best = Hit(t, PRIM_SPHERE, i);
        }
    }
//#endif
//#if PLANES
    for (var i = 0u; i < params.n_planes; i++) {
        loops += 1u;
        let p = planes[i];
        let t = hit_plane(p.point, p.normal, o, d, best.t);
        if t > 0.0 {
            best = Hit(t, PRIM_PLANE, i);
        }
    }
//#endif
//#if TRIANGLES
    let sh = make_shear(d);
    for (var i = 0u; i < params.n_triangles; i++) {
        loops += 1u;
        let tri = triangles[i];
        let t = hit_triangle(tri.v0, tri.v1, tri.v2, o, sh, best.t);
        if t > 0.0 {
            best = Hit(t, PRIM_TRIANGLE, i);
        }
    }
//#endif
    return best;
}

// Whether an object that blocks shadows lies on the ray before t_max; stops at the first.
fn occluded(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {
//#if SPHERES
    for (var i = 0u; i < params.n_spheres; i++) {
        loops += 1u;
        let s = spheres[i];
        if materials[s.material].shadow != 0u && hit_sphere(s.center, s.radius, o, d, t_max) > 0.0 {
            return true;
        }
    }
//#endif
//#if PLANES
    for (var i = 0u; i < params.n_planes; i++) {
        loops += 1u;
        let p = planes[i];
        if materials[p.material].shadow != 0u && hit_plane(p.point, p.normal, o, d, t_max) > 0.0 {
            return true;
        }
    }
//#endif
//#if TRIANGLES
    let sh = make_shear(d);
    for (var i = 0u; i < params.n_triangles; i++) {
        loops += 1u;
        let tri = triangles[i];
        if materials[tri.material].shadow != 0u && hit_triangle(tri.v0, tri.v1, tri.v2, o, sh, t_max) > 0.0 {
            return true;
        }
    }
//#endif
    return false;
}

// The outward geometric normal (unit) and the material of the primitive a hit names.
struct Surface {
    normal: vec3<f32>,
    material: u32,
}

fn surface(h: Hit, p: vec3<f32>) -> Surface {
//#if SPHERES
    if h.prim == PRIM_SPHERE {
        let s = spheres[h.index];
        return Surface((p - s.center) / s.radius, s.material);
    }
//#endif
//#if PLANES
    if h.prim == PRIM_PLANE {
        let pl = planes[h.index];
        return Surface(pl.normal, pl.material);
    }
//#endif
//#if TRIANGLES
    if h.prim == PRIM_TRIANGLE {
        let tri = triangles[h.index];
        return Surface(tri.normal, tri.material);
    }
//#endif
    return Surface(vec3<f32>(0.0, 0.0, 1.0), 0u);
}
