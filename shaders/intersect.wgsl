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

// Decodes an octahedron-encoded unit normal (encode_normal in src/layout.rs).
fn decode_normal(bits: u32) -> vec3<f32> {
    let p = unpack2x16snorm(bits);
    var n = vec3<f32>(p.x, p.y, 1.0 - abs(p.x) - abs(p.y));
    let t = max(-n.z, 0.0);
    n.x += select(t, -t, n.x >= 0.0);
    n.y += select(t, -t, n.y >= 0.0);
    return normalize(n);
}

// The outward geometric normal (unit) and the material of the primitive a hit names.
struct Surface {
    normal: vec3<f32>,
    material: u32,
}

// The query under way: the closest hit of a ray, or whether a shadow-blocking primitive lies
// before t_max (a shadow query, which ends at the first). closest_query and shadow_query
// advance it and return true once it is answered, false when the loop budget ran out (its
// state then stays here, and in the resume record, for the next dispatch).
var<private> q_o: vec3<f32>;
var<private> q_d: vec3<f32>;
// The closest hit so far; for a shadow query t is its end and prim PRIM_BLOCKED once blocked.
var<private> q_best: Hit;
// Flat primitives tested so far: spheres, then planes, then triangles.
var<private> q_cursor: u32;
// The BVH node to visit next; the farther children waiting.
var<private> q_node: u32;
//#if BVH
var<private> bstack: array<u32, BVH_STACK>;
var<private> bsp: u32;
//#endif

fn query_begin(o: vec3<f32>, d: vec3<f32>, t_max: f32) {
    q_o = o;
    q_d = d;
    q_best = Hit(t_max, PRIM_NONE, 0u);
    q_cursor = 0u;
    q_node = 0u;
//#if BVH
    bsp = 0u;
//#endif
}

//#if BAKED
// closest_hit, occluded, surface, material_at and light_at are generated by the host with
// this scene's primitives written in as constants (src/gpu/bake.rs): no loop, no storage load.
fn closest_query() -> bool {
    q_best = closest_hit(q_o, q_d);
    return true;
}

fn shadow_query() -> bool {
    if occluded(q_o, q_d, q_best.t) {
        q_best.prim = PRIM_BLOCKED;
    }
    return true;
}
//#else
//#if BVH
// The BVH of src/bvh.rs, traversed exactly as the CPU reference does: children tested against
// the current closest distance, the nearer entered first, the farther one stacked; leaves'
// references tested in order. BVH_STACK (its depth) is composed in by the host.

// 1 + 2 gamma(3) in f32: pbrt's bound on the rounding error of the slab test, rounded up.
const BOX_WIDEN: f32 = 1.0000004;

// One slab of the box test; false when the ray, parallel to the slab, lies outside it.
fn slab(lo: f32, hi: f32, o: f32, d: f32, inv: f32, near: ptr<function, f32>, far: ptr<function, f32>) -> bool {
    if d == 0.0 || abs(inv) > T_INF {
        return o >= lo && o <= hi;
    }
    let a = (lo - o) * inv;
    let b = (hi - o) * inv;
    *near = max(*near, min(a, b));
    *far = min(*far, max(a, b) * BOX_WIDEN);
    return true;
}

// Entry distance of the ray into the box within (0, t_max), or -1.
fn box_hit(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, d: vec3<f32>, inv: vec3<f32>, t_max: f32) -> f32 {
    var near = 0.0;
    var far = t_max;
    if !slab(lo.x, hi.x, o.x, d.x, inv.x, &near, &far) {
        return -1.0;
    }
    if !slab(lo.y, hi.y, o.y, d.y, inv.y, &near, &far) {
        return -1.0;
    }
    if !slab(lo.z, hi.z, o.z, d.z, inv.z, &near, &far) {
        return -1.0;
    }
    return select(-1.0, near, near <= far);
}

// Tests one reference: returns its distance (or -1).
fn hit_ref(r: u32, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32) -> f32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        let s = spheres[r & ~REF_SPHERE];
        return hit_sphere(s.center, s.radius, o, d, t_max);
    }
//#endif
//#if TRIANGLES
    let tri = triangles[r];
    return hit_triangle(tri.v0, tri.v1, tri.v2, o, sh, t_max);
//#else
    return -1.0;
//#endif
}

fn ref_material(r: u32) -> u32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return spheres[r & ~REF_SPHERE].material;
    }
//#endif
//#if TRIANGLES
    return triangles[r].material;
//#else
    return 0u;
//#endif
}

// Advances the query through the tree from q_node; true when it is answered.
fn bvh_query(any_hit: bool) -> bool {
    if params.n_nodes == 0u {
        return true;
    }
    let inv = 1.0 / q_d;
    let sh = make_shear(q_d);
    loop {
        let n = bvh_nodes[q_node];
        // The node's iteration, the leaf loop's pass, and the leaf's references.
        if !charge(2u + n.count) {
            return false;
        }
        var descend = false;
        if n.count > 0u {
            for (var i = n.first; i < n.first + n.count; i++) {
//#if SPHERES
                let r = bvh_refs[i];
//#else
                // Triangles alone are stored in the order the leaves name them (src/layout.rs):
                // the reference is the index, and no load is needed.
                let r = i;
//#endif
                let t = hit_ref(r, q_o, q_d, sh, q_best.t);
                if t > 0.0 {
                    if any_hit {
                        if materials[ref_material(r)].shadow != 0u {
                            q_best.prim = PRIM_BLOCKED;
                            return true;
                        }
                    } else {
                        var prim = PRIM_TRIANGLE;
                        var index = r;
                        if (r & REF_SPHERE) != 0u {
                            prim = PRIM_SPHERE;
                            index = r & ~REF_SPHERE;
                        }
                        q_best = Hit(t, prim, index);
                    }
                }
            }
        } else {
            let a = bvh_nodes[n.first];
            let b = bvh_nodes[n.first + 1u];
            let ta = box_hit(a.min, a.max, q_o, q_d, inv, q_best.t);
            let tb = box_hit(b.min, b.max, q_o, q_d, inv, q_best.t);
            let first = n.first;
            if ta >= 0.0 && tb >= 0.0 {
                var near = first;
                var far = first + 1u;
                if tb < ta {
                    near = first + 1u;
                    far = first;
                }
                if bsp < BVH_STACK {
                    bstack[bsp] = far;
                    bsp += 1u;
                } else {
                    // The stack holds the tree's depth: unreachable, and reported if not.
                    lost += 1u;
                }
                q_node = near;
                descend = true;
            } else if ta >= 0.0 {
                q_node = first;
                descend = true;
            } else if tb >= 0.0 {
                q_node = first + 1u;
                descend = true;
            }
        }
        if !descend {
            if bsp == 0u {
                return true;
            }
            bsp -= 1u;
            q_node = bstack[bsp];
        }
    }
    // Not reached (the loop only returns); naga wants a value at the end.
    return true;
}
//#endif

// Advances the query through the flat loops (spheres, planes, triangles), then the BVH.
fn query(any_hit: bool) -> bool {
//#if SPHERES
    for (; q_cursor < params.n_spheres; q_cursor++) {
        if !charge(1u) {
            return false;
        }
        let s = spheres[q_cursor];
        if any_hit {
            if materials[s.material].shadow != 0u && hit_sphere(s.center, s.radius, q_o, q_d, q_best.t) > 0.0 {
                q_best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            let t = hit_sphere(s.center, s.radius, q_o, q_d, q_best.t);
            if t > 0.0 {
                q_best = Hit(t, PRIM_SPHERE, q_cursor);
            }
        }
    }
//#endif
//#if PLANES
    let planes_end = params.n_spheres + params.n_planes;
    for (; q_cursor < planes_end; q_cursor++) {
        if !charge(1u) {
            return false;
        }
        let i = q_cursor - params.n_spheres;
        let p = planes[i];
        if any_hit {
            if materials[p.material].shadow != 0u && hit_plane(p.point, p.normal, q_o, q_d, q_best.t) > 0.0 {
                q_best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            let t = hit_plane(p.point, p.normal, q_o, q_d, q_best.t);
            if t > 0.0 {
                q_best = Hit(t, PRIM_PLANE, i);
            }
        }
    }
//#endif
//#if TRIANGLES
    let sh = make_shear(q_d);
    let before = params.n_spheres + params.n_planes;
    let triangles_end = before + params.n_triangles;
    for (; q_cursor < triangles_end; q_cursor++) {
        if !charge(1u) {
            return false;
        }
        let i = q_cursor - before;
        let tri = triangles[i];
        if any_hit {
            if materials[tri.material].shadow != 0u && hit_triangle(tri.v0, tri.v1, tri.v2, q_o, sh, q_best.t) > 0.0 {
                q_best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            let t = hit_triangle(tri.v0, tri.v1, tri.v2, q_o, sh, q_best.t);
            if t > 0.0 {
                q_best = Hit(t, PRIM_TRIANGLE, i);
            }
        }
    }
//#endif
//#if BVH
    return bvh_query(any_hit);
//#else
    return true;
//#endif
}

fn closest_query() -> bool {
    return query(false);
}

fn shadow_query() -> bool {
    return query(true);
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
        return Surface(decode_normal(tri.normal_oct), tri.material);
    }
//#endif
    return Surface(vec3<f32>(0.0, 0.0, 1.0), 0u);
}
//#endif
