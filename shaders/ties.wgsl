// Points that lie on two surfaces at once, and on the surface a ray leaves: the tie rule of
// closest hits (a hit within TIE of the nearest, won by the object listed first), the offset
// normal of a tied hit, and the rule that keeps a surface from shadowing a point on it.

// The tie rule (TIE and wins_tie in src/rules.rs): hits whose distances differ by at most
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
// remembered in q_tie (as in the closure of Tracer::closest_hit, src/tracer/mod.rs).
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

// The shadow query's view of the surface point it leaves (Leaving in src/tracer/mod.rs): the
// direction of the ray being shaded and twice the offset of the shadow ray's origin from the
// point; set before every shadow query (trace_step in trace.wgsl, or shade_lights in hit.wgsl).
var<private> q_din: vec3<f32>;
var<private> q_tol: f32;

// Whether a flat primitive of unit normal n, met at t by the shadow ray, is one the point
// lies on and which the ray leaves towards the side it was seen from: it does not block.
fn leaves(n: vec3<f32>, t: f32) -> bool {
    let nd = dot(n, q_d);
    return t * abs(nd) <= q_tol && nd * dot(n, q_din) < 0.0;
}

// The direction new rays from the hit at p are offset along (offset_normal in
// src/tracer/mod.rs): the facing normal n, or where the hit tied with another primitive (the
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
