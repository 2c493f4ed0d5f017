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
// meet) is st.q.tie_prim and st.q.tie_index, or no primitive (tie_prim PRIM_NONE); spawned
// rays leave along both normals.
fn tie_with(prim: u32, index: u32) {
    st.q.tie_prim = prim;
    st.q.tie_index = index;
}

// A hit at t (below tie_limit(st.q.best.t)) of primitive `index` of kind `prim`: it replaces
// st.q.best when nearer by more than the tolerance, or tied and listed earlier; a tie is
// remembered in st.q.tie_prim and tie_index (as in the closure of Tracer::closest_hit,
// src/tracer/mod.rs).
fn consider(t: f32, prim: u32, index: u32, object: u32) {
    if t < st.q.best.t - TIE * st.q.best.t {
        st.q.tie_prim = PRIM_NONE;
        st.q.best = Hit(t, prim, index, object);
    } else if object < st.q.best.object {
        tie_with(st.q.best.prim, st.q.best.index);
        st.q.best = Hit(t, prim, index, object);
    } else {
        tie_with(prim, index);
    }
}

// The shadow query's view of the surface point it leaves (Leaving in src/tracer/mod.rs) is
// st.q.din and st.q.tol: the direction of the ray being shaded and twice the offset of the
// shadow ray's origin from the point, set as each shadow query opens (open_light, hit.wgsl).

// Whether a flat primitive of unit normal n, met at t by the shadow ray, is one the point
// lies on and which the ray leaves towards the side it was seen from: it does not block.
fn leaves(n: vec3<f32>, t: f32) -> bool {
    let nd = dot(n, st.q.d);
    return t * abs(nd) <= st.q.tol && nd * dot(n, st.q.din) < 0.0;
}

// The direction new rays from the hit at p are offset along (offset_normal in
// src/tracer/mod.rs): the facing normal n, or where the hit tied with another primitive (the
// point lies on both) the mean of both facing normals, so that the origin leaves both.
fn offset_normal(p: vec3<f32>, n: vec3<f32>, d: vec3<f32>) -> vec3<f32> {
    if st.q.tie_prim == PRIM_NONE {
        return n;
    }
    let other = surface(Hit(0.0, st.q.tie_prim, st.q.tie_index, 0u), p).normal;
    let sum = n + select(other, -other, dot(other, d) > 0.0);
    let len = length(sum);
    return select(n, sum / len, len > 1e-3);
}
