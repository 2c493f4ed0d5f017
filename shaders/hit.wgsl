// What a ray does at its closest hit, in steps of the trace entry point: the surface and the
// ambient term, the lights one at a time (a shadow query each: the rules of `local` in
// src/tracer/mod.rs), and the secondary rays pushed for later steps (spawn_from).

// The origin of a new ray from the hit at p, moved off along n (the offset normal or its
// opposite): by the ray offset, and from a tied hit also by 4 TIE times the distance
// (spawn_from in src/tracer/mod.rs says why).
fn leave(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var o = offset_origin(p, n, st.hit.scale);
    if st.q.tie_prim != PRIM_NONE {
        o += (TIE_LEAVE * length(p - st.ray.origin)) * n;
    }
    return o;
}

// The colour of the local term at p (normal n, facing the ray): the material's, or its
// checker's (Checker in src/scene/material.rs: the cube of the point CHECKER_INSET sides
// behind the surface, shifted by the scene's origin modulo two sides, and moved up by the tie
// rule's CHECKER_SNAP of its distance from the camera, at most CHECKER_SNAP_MAX sides).
fn surface_color(m: Material, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
//#if CHECKER
    if m.checker_size > 0.0 {
        let snap = min(CHECKER_SNAP * length(p - params.eye), CHECKER_SNAP_MAX * m.checker_size);
        let q = p + m.checker_shift - (m.checker_size * CHECKER_INSET) * n + vec3<f32>(snap);
        let c = floor(q / m.checker_size);
        let i = c.x + c.y + c.z;
        // i is a whole number: odd where i - 2 floor(i / 2) is 1.
        if i - 2.0 * floor(0.5 * i) == 1.0 {
            return m.checker;
        }
    }
//#endif
    return m.color;
}

// The direction from the hit to a light, which the test of the normal's side (GRAZING) and the
// diffuse and specular terms use; the shadow query leaves from shadow_o (the rule of `local`
// in src/tracer/mod.rs).
fn toward(position: vec3<f32>) -> vec3<f32> {
    return normalize(position - st.hit.p);
}

// After the closest hit: the surface, the ambient term, and the lights to come.
fn shade_begin() {
    let p = st.ray.origin + st.q.best.t * st.ray.dir;
    let surf = surface(st.q.best, p);
    let front = dot(surf.normal, st.ray.dir) < 0.0;
    st.hit.front = u32(front);
    st.hit.n = select(-surf.normal, surf.normal, front);
//#if SMOOTH
    st.hit.s = shading_at(st.q.best, p, st.hit.n);
//#else
    st.hit.s = st.hit.n;
//#endif
    st.hit.mat = surf.material;
    st.hit.p = p;
    let o = abs(st.ray.origin);
    st.hit.scale = max(max(o.x, o.y), max(o.z, st.q.best.t));
    let m = material_at(st.hit.mat);
    st.hit.color = surface_color(m, p, st.hit.n);
    st.color += st.ray.weight * st.hit.color * m.ambient * params.ambient;
    // The shadow queries leave the tie (st.q.tie_prim) as the closest query set it (spawn's
    // `leave` reads it again).
    let off = offset_normal(p, st.hit.n, st.ray.dir);
//#if SECONDARY
    st.hit.off = off;
//#endif
    st.hit.shadow_o = leave(p, off);
    st.hit.light = 0u;
    st.hit.open = 0u;
    st.phase = PHASE_LIGHTS;
}

// Opens the shadow query of light `light` where it is at a finite distance on the normal's
// side (the rules of src/tracer/mod.rs), or skips it (light += 1): true when opened.
fn open_light() -> bool {
//#if LIGHTS
    let position = light_at(st.hit.light).position;
    let to_light = position - st.hit.shadow_o;
    let dist = length(to_light);
    if !(dist > 0.0 && dist < T_INF) || dot(st.hit.s, toward(position)) <= GRAZING {
        st.hit.light += 1u;
        return false;
    }
    rays += 1u;
    query_begin(st.hit.shadow_o, to_light / dist, dist - TIE * dist);
    // The rule that keeps the surfaces the point lies on from blocking it (leaves).
    st.q.din = st.ray.dir;
    st.q.tol = 2.0 * length(st.hit.shadow_o - st.hit.p);
    st.hit.open = 1u;
    return true;
//#else
    return false;
//#endif
}

// After the shadow query of the open light: its diffuse and specular unless it is blocked.
fn close_light(m: Material) {
//#if LIGHTS
    let l_i = light_at(st.hit.light);
    let l = toward(l_i.position);
    let n_dot_l = dot(st.hit.s, l);
    st.hit.open = 0u;
    st.hit.light += 1u;
    if st.q.best.prim != PRIM_BLOCKED {
        let r = 2.0 * n_dot_l * st.hit.s - l;
        st.color += st.ray.weight * (st.hit.color * m.diffuse * n_dot_l * l_i.radiance
            + m.specular * phong(dot(r, -st.ray.dir), m.shininess) * l_i.radiance);
    }
//#endif
}

// Diffuse and specular from every light on the normal's side that no shadow-blocking object
// hides, one light per iteration: opened (open_light), its shadow query run, closed. With
// ONE_QUERY the loop stops at the light it opened and the step loop runs the query
// (trace_step: one call site of the query for both kinds, so that the driver compiles one copy
// of the traversal, not two; docs/speed-and-parity.md has what it saves). False when the
// budget ran out; true with st.hit.open 0 when every light is done.
fn shade_lights() -> bool {
//#if LIGHTS
    loop {
        if st.hit.light >= params.n_lights {
            break;
        }
        if !charge(LIGHT_WEIGHT) {
            return false;
        }
        if st.hit.open == 0u && !open_light() {
            continue;
        }
//#if ONE_QUERY
        break;
//#else
        if !query(true) {
            return false;
        }
        close_light(material_at(st.hit.mat));
//#endif
    }
//#endif
    return true;
}

// The secondary rays of the hit, pushed for later steps.
fn spawn() {
//#if SECONDARY
    let m = material_at(st.hit.mat);
    // A secondary ray is spawned only from a hit at depth < max_depth.
    if st.ray.depth >= params.max_depth || m.kind == KIND_DIFFUSE {
        return;
    }
    let w = st.ray.weight * m.tint;
    // The ray pushed last: reflected, or refracted through the surface. Chosen first and made
    // by one call of `leaving`, so that the driver compiles one copy of the offset and bend
    // (two with FRESNEL, whose refracted ray is pushed first, by a call of its own).
    var dir = reflect_dir(st.ray.dir, st.hit.s);
    var through = false;
    var weight = w;
//#if REFRACTIVE
    if m.kind == KIND_REFRACTIVE {
        var n1 = 1.0;
        var n2 = m.ior;
        if st.hit.front == 0u {
            n1 = m.ior;
            n2 = 1.0;
        }
        let r = refract_dir(st.ray.dir, st.hit.s, n1, n2);
        // Under total internal reflection the reflected ray alone.
        if r.ok {
//#if FRESNEL
            if m.fresnel != 0u {
                // Both, weighted: the refracted ray first.
                if r.fresnel < 1.0 {
                    push(leaving(r.dir, true, w * (1.0 - r.fresnel)));
                }
                if r.fresnel <= 0.0 {
                    return;
                }
                weight = w * r.fresnel;
            } else {
                dir = r.dir;
                through = true;
            }
//#else
            dir = r.dir;
            through = true;
//#endif
        }
    }
//#endif
    push(leaving(dir, through, weight));
//#endif
}

//#if SECONDARY
// A secondary ray of the hit along d, of weight w: on the side the ray came from, or `through`
// the surface (offset along the other side of the normal, bent to it).
fn leaving(d: vec3<f32>, through: bool, w: vec3<f32>) -> Pending {
    let off = select(st.hit.off, -st.hit.off, through);
    let side = select(st.hit.n, -st.hit.n, through);
    return Pending(leave(st.hit.p, off), st.ray.depth + 1u, bend(d, side, st.hit.s), w);
}
//#endif
