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

// `edge`: the edge tolerance, TIE for closest hits and 0 for shadow rays (intersect_shadow in
// src/cpu/intersect.rs says why).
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

struct Hit {
    t: f32,
    prim: u32,
    index: u32,
    // The primitive's object index in the scene, which decides ties.
    object: u32,
}

// The tie rule (TIE and wins_tie in src/cpu/mod.rs): hits whose distances differ by at most
// TIE of the nearer are a tie, won by the object listed first. tie_limit(best) is the
// farthest a hit may be and still win.
fn tie_limit(t: f32) -> f32 {
    // Never past T_INF (f32 overflow is not defined to give infinity in WGSL).
    return t + min(TIE * t, T_INF - t);
}

// The primitive tied with the closest hit (the point lies on both: the edge where two walls
// meet), as tie_code(prim, index), or NO_TIE; spawned rays leave along both normals.
var<private> q_tie: u32;

const NO_TIE: u32 = 0u;

// index < 2^29: the host refuses a scene with more primitives of a kind (pack, in
// src/gpu/layout/pack.rs).
fn tie_code(prim: u32, index: u32) -> u32 {
    return (prim << 29u) | index;
}

// A hit at t (below tie_limit(q_best.t)) of primitive `index` of kind `prim`: it replaces
// q_best when nearer by more than the tolerance, or tied and listed earlier; a tie is
// remembered in q_tie (as in the closure of Tracer::closest_hit, src/cpu/mod.rs).
fn consider(t: f32, prim: u32, index: u32, object: u32) {
    if t < q_best.t - TIE * q_best.t {
        q_tie = NO_TIE;
        q_best = Hit(t, prim, index, object);
    } else if object < q_best.object {
        q_tie = tie_code(q_best.prim, q_best.index);
        q_best = Hit(t, prim, index, object);
    } else {
        q_tie = tie_code(prim, index);
    }
}

// The shadow query's view of the surface point it leaves (Leaving in src/cpu/mod.rs): the
// direction of the ray being shaded and twice the offset of the shadow ray's origin from the
// point; set by the step loop (main in trace.wgsl) before every shadow query.
var<private> q_din: vec3<f32>;
var<private> q_tol: f32;

// Whether a flat primitive of unit normal n, met at t by the shadow ray, is one the point
// lies on and which the ray leaves towards the side it was seen from: it does not block.
fn leaves(n: vec3<f32>, t: f32) -> bool {
    let nd = dot(n, q_d);
    return t * abs(nd) <= q_tol && nd * dot(n, q_din) < 0.0;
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

// The outward geometric normal (unit) and the material of the primitive a hit names.
struct Surface {
    normal: vec3<f32>,
    material: u32,
}

// The query under way: the closest hit of a ray, or whether a shadow-blocking primitive lies
// before t_max (a shadow query, which ends at the first). query(any_hit) advances it (from
// one call site, the step loop) and returns true once it is answered, false when the loop budget ran out (its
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
    q_best = Hit(t_max, PRIM_NONE, 0u, NO_OBJECT);
    q_cursor = 0u;
    q_node = 0u;
//#if BVH
    bsp = 0u;
//#endif
//#if INSTANCES
    q_inst = NO_INSTANCE;
//#endif
}

//#if BAKED
// closest_hit, occluded, surface, material_at and light_at are generated by the host with
// this scene's primitives written in as constants (src/gpu/bake.rs): no loop, no storage load.
fn closest_query() -> bool {
    closest_hit(q_o, q_d);
    prims += BAKED_TESTS;
    return true;
}

fn shadow_query() -> bool {
    prims += BAKED_SHADOW_TESTS;
    if occluded(q_o, q_d, q_best.t) {
        q_best.prim = PRIM_BLOCKED;
    }
    return true;
}

// The query under way, closest hit or shadow (any_hit), for ONE_QUERY's one call site.
fn query(any_hit: bool) -> bool {
    if any_hit {
        return shadow_query();
    }
    return closest_query();
}
//#else
//#if TREE
// The references of the tree both traversals use (the BVH's leaves, or the primitives
// of the ray queries' structure): REF_SPHERE | a sphere's index, or a triangle's index.
// Tests one reference: returns its distance (or -1).
fn hit_ref(r: u32, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        let s = spheres[r & ~REF_SPHERE];
        return hit_sphere(s.center, s.radius, o, d, t_max);
    }
//#endif
//#if TRIANGLES
    let tri = triangles[r];
    return hit_triangle(tri.v0, tri.v1, tri.v2, o, sh, t_max, edge);
//#else
    return -1.0;
//#endif
}

// The object index of a reference, which decides ties.
fn ref_object(r: u32) -> u32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return spheres[r & ~REF_SPHERE].object;
    }
//#endif
//#if TRIANGLES
    return triangles[r].object;
//#else
    return NO_OBJECT;
//#endif
}

// Whether a shadow ray that meets reference r at t leaves it (leaves): triangles only.
fn ref_leaves(r: u32, t: f32) -> bool {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return false;
    }
//#endif
//#if TRIANGLES
    return leaves(decode_normal(triangles[r].normal_oct), t);
//#else
    return false;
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


// A closest-hit query's hit at t of reference r (consider, with its kind and index).
fn consider_ref(t: f32, r: u32) {
    var prim = PRIM_TRIANGLE;
    var index = r;
    if (r & REF_SPHERE) != 0u {
        prim = PRIM_SPHERE;
        index = r & ~REF_SPHERE;
    }
    consider(t, prim, index, ref_object(r));
}

// Whether reference r, met at t by a shadow ray, blocks it (its material casts shadows and
// the ray does not leave it: leaves).
fn ref_blocks(r: u32, t: f32) -> bool {
    return materials[ref_material(r)].shadow != 0u && !ref_leaves(r, t);
}
//#endif
//#if INSTANCES
// The instance whose mesh the traversal is in, or NO_INSTANCE in the top-level tree.
const NO_INSTANCE: u32 = 0xffffffffu;
var<private> q_inst: u32;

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

//#if BVH
// The BVH of src/bvh.rs collapsed into a 4-wide tree (src/gpu/layout/wide.rs collapse), with the boxes
// the CPU reference tests (rounded outwards to f32): children tested against the current
// closest distance, the nearest entered first, the others stacked; leaves' references tested
// in order. BVH_STACK (three entries per level of the wide tree) is composed in by the host.
// (Measured against the binary tree, side by side: x0.94 of the GPU time on bench --meshes.)

// 1 + 2 gamma(3) in f32: pbrt's bound on the rounding error of the slab test, rounded up.
const BOX_WIDEN: f32 = 1.0000004;

// The slabs of one axis for four boxes at once: narrows near and far, or, for a ray parallel
// to the axis (`flat`), keeps the boxes whose slab holds the origin.
fn slabs(lo: vec4<f32>, hi: vec4<f32>, o: f32, inv: f32, flat: bool, near: ptr<function, vec4<f32>>, far: ptr<function, vec4<f32>>, inside: ptr<function, vec4<bool>>) {
    if flat {
        *inside = *inside & (vec4<f32>(o) >= lo) & (vec4<f32>(o) <= hi);
        return;
    }
    let a = (lo - vec4<f32>(o)) * inv;
    let b = (hi - vec4<f32>(o)) * inv;
    *near = max(*near, min(a, b));
    *far = min(*far, max(a, b) * BOX_WIDEN);
}

// Entry distances of the ray into a wide node's four boxes within (0, t_max), or -1.
fn wide_hit(w: WideNode, o: vec3<f32>, inv: vec3<f32>, flat: vec3<bool>, t_max: f32) -> vec4<f32> {
    var near = vec4<f32>(0.0);
    var far = vec4<f32>(t_max);
    // An unused slot's empty box is never entered.
    var inside = (w.lo_x <= w.hi_x) & (w.lo_y <= w.hi_y) & (w.lo_z <= w.hi_z);
    slabs(w.lo_x, w.hi_x, o.x, inv.x, flat.x, &near, &far, &inside);
    slabs(w.lo_y, w.hi_y, o.y, inv.y, flat.y, &near, &far, &inside);
    slabs(w.lo_z, w.hi_z, o.z, inv.z, flat.z, &near, &far, &inside);
    return select(vec4<f32>(-1.0), near, inside & (near <= far));
}

// One compare-exchange of the sort of a node's children by entry distance.
fn order(ka: ptr<function, f32>, va: ptr<function, u32>, kb: ptr<function, f32>, vb: ptr<function, u32>) {
    if *kb < *ka {
        let k = *ka;
        let v = *va;
        *ka = *kb;
        *va = *vb;
        *kb = k;
        *vb = v;
    }
}

// Advances the query through the wide tree from q_node (a node, or a leaf's code); true when
// it is answered. Children are entered nearest first, the others stacked.
fn bvh_query(any_hit: bool) -> bool {
    if params.n_nodes == 0u {
        return true;
    }
    // The ray in the space of the tree being traversed: the scene's, or an instance's mesh's.
//#if INSTANCES
    var ro = q_o;
    var rd = q_d;
    // Within an instance's mesh (a query resumed there: load in trace.wgsl finds its exit mark
    // on the stack).
    if q_inst != NO_INSTANCE {
        ro = to_mesh(instances[q_inst], q_o);
        rd = dir_to_mesh(instances[q_inst], q_d);
    }
    var inv = 1.0 / rd;
    var sh = make_shear(rd);
    var flat = (rd == vec3<f32>(0.0)) | (abs(inv) > vec3<f32>(T_INF));
//#else
    let ro = q_o;
    let inv = 1.0 / q_d;
    let sh = make_shear(q_d);
    let flat = (q_d == vec3<f32>(0.0)) | (abs(inv) > vec3<f32>(T_INF));
//#endif
    // What sorts a missed child last.
    let miss = bitcast<f32>(0x7f800000u);
    // How far a hit may lie: the shadow query's end, or within a tie of the closest so far.
    var limit = q_best.t;
    var edge = 0.0;
    if !any_hit {
        limit = tie_limit(q_best.t);
        edge = TIE;
    }
    loop {
        let e = q_node;
        let leaf = (e & WIDE_LEAF) != 0u;
        let count = select(0u, ((e >> 28u) & 7u) + 1u, leaf);
        // The node's iteration, the leaf loop's pass, and a leaf's references.
        if !charge(2u + count) {
            return false;
        }
        nodes += select(1u, 0u, leaf);
        prims += count;
        var descend = false;
        if leaf {
            let first = e & 0x0fffffffu;
            for (var i = first; i < first + count; i++) {
//#if REFS
                let r = bvh_refs[i];
//#else
                // Triangles alone are stored in the order the leaves name them (src/gpu/layout/pack.rs):
                // the reference is the index, and no load is needed.
                let r = i;
//#endif
//#if INSTANCES
                if q_inst != NO_INSTANCE {
                    // A triangle of the mesh of the instance the traversal is in, tested in
                    // the mesh's space (the same t: the ray's direction is mapped, not
                    // normalised).
                    let inst = instances[q_inst];
                    let tri = triangles[r];
                    let t = hit_triangle(tri.v0, tri.v1, tri.v2, ro, sh, limit, edge);
                    if t > 0.0 {
                        if any_hit {
                            if instance_blocks(inst, tri, t) {
                                q_best.prim = PRIM_BLOCKED;
                                return true;
                            }
                        } else {
                            let v = inst.base + tri.object;
                            consider(t, PRIM_INSTANCE, v, v);
                            limit = tie_limit(q_best.t);
                        }
                    }
                    continue;
                }
                if (r & REF_INSTANCE) != 0u {
                    // An instance: the rest of this leaf is stacked, then the mark of the
                    // way back out, and the traversal goes on at the root of the mesh's tree
                    // with the ray in the mesh's space.
                    let end = first + count;
                    if i + 1u < end {
                        push_node(WIDE_LEAF | ((end - i - 2u) << 28u) | (i + 1u));
                    }
                    q_inst = r & ~REF_INSTANCE;
                    push_node(MARK_EXIT | q_inst);
                    let inst = instances[q_inst];
                    ro = to_mesh(inst, q_o);
                    rd = dir_to_mesh(inst, q_d);
                    inv = 1.0 / rd;
                    sh = make_shear(rd);
                    flat = (rd == vec3<f32>(0.0)) | (abs(inv) > vec3<f32>(T_INF));
                    q_node = inst.root;
                    descend = true;
                    break;
                }
//#endif
                let t = hit_ref(r, ro, q_d, sh, limit, edge);
                if t > 0.0 {
                    if any_hit {
                        if ref_blocks(r, t) {
                            q_best.prim = PRIM_BLOCKED;
                            return true;
                        }
                    } else {
                        consider_ref(t, r);
                        limit = tie_limit(q_best.t);
                    }
                }
            }
        } else {
            let w = bvh_wide[e];
            let t = wide_hit(w, ro, inv, flat, limit);
            var k0 = select(miss, t.x, t.x >= 0.0);
            var k1 = select(miss, t.y, t.y >= 0.0);
            var k2 = select(miss, t.z, t.z >= 0.0);
            var k3 = select(miss, t.w, t.w >= 0.0);
            var v0 = w.child.x;
            var v1 = w.child.y;
            var v2 = w.child.z;
            var v3 = w.child.w;
            order(&k0, &v0, &k1, &v1);
            order(&k2, &v2, &k3, &v3);
            order(&k0, &v0, &k2, &v2);
            order(&k1, &v1, &k3, &v3);
            order(&k1, &v1, &k2, &v2);
            if k0 < miss {
                q_node = v0;
                descend = true;
                // The farther hits, farthest first, so that the nearer comes off first.
                if k3 < miss {
                    push_node(v3);
                }
                if k2 < miss {
                    push_node(v2);
                }
                if k1 < miss {
                    push_node(v1);
                }
            }
        }
        if !descend {
            if bsp == 0u {
                return true;
            }
            bsp -= 1u;
            q_node = bstack[bsp];
//#if INSTANCES
            if (q_node & 0xe0000000u) == MARK_EXIT {
                // Out of the instance's mesh: back to the scene's space, and on with what
                // was stacked before it was entered (or done).
                q_inst = NO_INSTANCE;
                ro = q_o;
                rd = q_d;
                inv = 1.0 / rd;
                sh = make_shear(rd);
                flat = (rd == vec3<f32>(0.0)) | (abs(inv) > vec3<f32>(T_INF));
                if bsp == 0u {
                    return true;
                }
                bsp -= 1u;
                q_node = bstack[bsp];
            }
//#endif
        }
    }
    // Not reached (the loop only returns); naga wants a value at the end.
    return true;
}

fn push_node(e: u32) {
    if bsp < BVH_STACK {
        bstack[bsp] = e;
        bsp += 1u;
    } else {
        // The stack holds three entries per level of the tree: unreachable, reported if not.
        lost += 1u;
    }
}
//#endif

//#if RAY_QUERY
// The hardware traversal: the adapter's acceleration structures (src/gpu/accel.rs) find the
// candidates, the project's own tests decide. Every sphere and triangle enters its structure
// as a box (procedural geometry), padded outwards, so that the hardware only culls: each
// candidate is tested here with the same stable sphere test and watertight triangle test, the
// same edge tolerance and tie rule and the same shadow rule as the software traversal, and a
// hit is committed at its tie limit, so that the structure still reports every primitive
// that could tie with it. Instances: the structure of their mesh, placed by the top level;
// the candidate is tested with the ray moved by the instance's own record, as the software
// traversal moves it. A query is answered in one call: it cannot be suspended (the structure's
// traversal state is the driver's), so its candidates are charged as they come and the step
// loop suspends after it; only adapters without a loop cap take this path.
// Whether the closest hit so far is this primitive: a candidate reported again (the API lets
// a box be reported more than once) is not considered twice, which would tie it with itself.
fn is_best(prim: u32, index: u32) -> bool {
    return q_best.prim == prim && q_best.index == index;
}

fn rq_query(any_hit: bool) -> bool {
    // How far a hit may lie: the shadow query's end, or within a tie of the closest so far.
    var limit = q_best.t;
    var edge = 0.0;
    if !any_hit {
        limit = tie_limit(q_best.t);
        edge = TIE;
    }
    let sh = make_shear(q_d);
    var rq: ray_query;
    rayQueryInitialize(&rq, scene_tlas, RayDesc(RAY_FLAG_NONE, 0xffu, 0.0, limit, q_o, q_d));
    // The distance the structure was last told of (it skips boxes beyond it).
    var committed = limit;
    loop {
        _ = charge(1u);
        let more = rayQueryProceed(&rq);
        if !more {
            break;
        }
        let c = rayQueryGetCandidateIntersection(&rq);
        prims += 1u;
        // What the top-level entry holds: RQ_MESH, RQ_SPHERES, RQ_TRIANGLES or RQ_NOTHING
        // (composed in from src/gpu/accel.rs, KIND_*).
        let kind = c.instance_custom_data;
//#if INSTANCES
        if kind == RQ_MESH {
            let inst = instances[c.instance_index];
            let tri = triangles[inst.first + c.primitive_index];
            let rd = dir_to_mesh(inst, q_d);
            let t = hit_triangle(tri.v0, tri.v1, tri.v2, to_mesh(inst, q_o), make_shear(rd), limit, edge);
            let v = inst.base + tri.object;
            if t > 0.0 {
                if any_hit {
                    if instance_blocks(inst, tri, t) {
                        q_best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(PRIM_INSTANCE, v) {
                    consider(t, PRIM_INSTANCE, v, v);
                    limit = tie_limit(q_best.t);
                }
            }
        }
//#endif
        // The scene's own spheres or triangles.
        if kind == RQ_SPHERES || kind == RQ_TRIANGLES {
            let r = select(c.primitive_index, REF_SPHERE | c.primitive_index, kind == RQ_SPHERES);
            let t = hit_ref(r, q_o, q_d, sh, limit, edge);
            if t > 0.0 {
                if any_hit {
                    if ref_blocks(r, t) {
                        q_best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(select(PRIM_TRIANGLE, PRIM_SPHERE, kind == RQ_SPHERES), c.primitive_index) {
                    consider_ref(t, r);
                    limit = tie_limit(q_best.t);
                }
            }
        }
        if limit < committed {
            // (The store first: naga 30 emits the distance's load only at the next statement
            // that flushes its emitter, which rayQueryGenerateIntersection is not.)
            let at = limit;
            committed = at;
            rayQueryGenerateIntersection(&rq, at);
        }
    }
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
        prims += 1u;
        let s = spheres[q_cursor];
        if any_hit {
            if materials[s.material].shadow != 0u && hit_sphere(s.center, s.radius, q_o, q_d, q_best.t) > 0.0 {
                q_best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            let t = hit_sphere(s.center, s.radius, q_o, q_d, tie_limit(q_best.t));
            if t > 0.0 {
                consider(t, PRIM_SPHERE, q_cursor, s.object);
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
        prims += 1u;
        let i = q_cursor - params.n_spheres;
        let p = planes[i];
        if any_hit {
            if materials[p.material].shadow != 0u {
                let t = hit_plane(p.point, p.normal, q_o, q_d, q_best.t);
                if t > 0.0 && !leaves(p.normal, t) {
                    q_best.prim = PRIM_BLOCKED;
                    return true;
                }
            }
        } else {
            let t = hit_plane(p.point, p.normal, q_o, q_d, tie_limit(q_best.t));
            if t > 0.0 {
                consider(t, PRIM_PLANE, i, p.object);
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
        prims += 1u;
        let i = q_cursor - before;
        let tri = triangles[i];
        if any_hit {
            if materials[tri.material].shadow != 0u {
                let t = hit_triangle(tri.v0, tri.v1, tri.v2, q_o, sh, q_best.t, 0.0);
                if t > 0.0 && !leaves(decode_normal(tri.normal_oct), t) {
                    q_best.prim = PRIM_BLOCKED;
                    return true;
                }
            }
        } else {
            let t = hit_triangle(tri.v0, tri.v1, tri.v2, q_o, sh, tie_limit(q_best.t), TIE);
            if t > 0.0 {
                consider(t, PRIM_TRIANGLE, i, tri.object);
            }
        }
    }
//#endif
//#if BVH
    return bvh_query(any_hit);
//#else
//#if RAY_QUERY
    return rq_query(any_hit);
//#else
    return true;
//#endif
//#endif
}

// Without ONE_QUERY the two kinds are called apart (a copy of the traversal each).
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
//#if INSTANCES
    if h.prim == PRIM_INSTANCE {
        let inst = instances[instance_of(h.index)];
        let tri = triangles[inst.first + h.index - inst.base];
        return Surface(normal_from_mesh(inst, decode_normal(tri.normal_oct)), instance_material(inst, tri));
    }
//#endif
    return Surface(vec3<f32>(0.0, 0.0, 1.0), 0u);
}
//#endif
//#if BAKED
// The scene's primitives and lights, written in by the host (src/gpu/bake.rs).
//#insert baked
//#endif

//#if SMOOTH
// The shading normal at p of a smooth triangle (shading_normal in src/cpu/mod.rs): the vertex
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
// src/cpu/mod.rs: at least BEND above it), where the shading normal is not the geometric one.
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

// The direction new rays from the hit at p are offset along (offset_normal in
// src/cpu/mod.rs): the facing normal n, or where the hit tied with another primitive (the
// point lies on both) the mean of both facing normals, so that the origin leaves both.
fn offset_normal(p: vec3<f32>, n: vec3<f32>, d: vec3<f32>) -> vec3<f32> {
    if q_tie == NO_TIE {
        return n;
    }
    let other = surface(Hit(0.0, q_tie >> 29u, q_tie & 0x1fffffffu, 0u), p).normal;
    let sum = n + select(other, -other, dot(other, d) > 0.0);
    let len = length(sum);
    return select(n, sum / len, len > 1e-3);
}
