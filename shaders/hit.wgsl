// What a ray does at its closest hit, in steps of the trace entry point: the surface and the
// ambient term, the lights one at a time (a shadow query each: the rules of `local` in
// src/tracer/mod.rs), and the secondary rays pushed for later steps (spawn_from).

// The origin of a new ray from the hit at p, moved off along n (the offset normal or its
// opposite): by the ray offset, and from a tied hit also by 4 TIE times the distance
// (spawn_from in src/tracer/mod.rs says why).
fn leave(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var o = offset_origin(p, n, hit_scale);
    if q_tie != NO_TIE {
        o += (TIE_LEAVE * length(p - ray.origin)) * n;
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
    return normalize(position - hit_p);
}

// After the closest hit: the surface, the ambient term, and the lights to come.
fn shade_begin() {
    let p = ray.origin + q_best.t * ray.dir;
    let surf = surface(q_best, p);
    hit_front = dot(surf.normal, ray.dir) < 0.0;
    hit_n = select(-surf.normal, surf.normal, hit_front);
//#if SMOOTH
    hit_s = shading_at(q_best, p, hit_n);
//#else
    hit_s = hit_n;
//#endif
    hit_mat = surf.material;
    hit_p = p;
    let o = abs(ray.origin);
    hit_scale = max(max(o.x, o.y), max(o.z, q_best.t));
    let m = material_at(hit_mat);
    hit_color = surface_color(m, p, hit_n);
    color += ray.weight * hit_color * m.ambient * params.ambient;
    // The shadow queries leave q_tie as the closest query set it (spawn reads it again).
    shadow_o = leave(p, offset_normal(p, hit_n, ray.dir));
    light = 0u;
    light_open = false;
    phase = PHASE_LIGHTS;
}

// Opens the shadow query of light `light` where it is at a finite distance on the normal's
// side (the rules of src/tracer/mod.rs), or skips it (light += 1): true when opened.
fn open_light() -> bool {
//#if LIGHTS
    let position = light_at(light).position;
    let to_light = position - shadow_o;
    let dist = length(to_light);
    if !(dist > 0.0 && dist < T_INF) || dot(hit_s, toward(position)) <= GRAZING {
        light += 1u;
        return false;
    }
    rays += 1u;
    query_begin(shadow_o, to_light / dist, dist - TIE * dist);
    light_open = true;
    return true;
//#else
    return false;
//#endif
}

// After the shadow query of the open light: its diffuse and specular unless it is blocked.
fn close_light(m: Material) {
//#if LIGHTS
    let l_i = light_at(light);
    let l = toward(l_i.position);
    let n_dot_l = dot(hit_s, l);
    light_open = false;
    light += 1u;
    if q_best.prim != PRIM_BLOCKED {
        let r = 2.0 * n_dot_l * hit_s - l;
        color += ray.weight * (hit_color * m.diffuse * n_dot_l * l_i.radiance
            + m.specular * phong(dot(r, -ray.dir), m.shininess) * l_i.radiance);
    }
//#endif
}

//#if ONE_QUERY
// The lights of a hit, one shadow query each: shade_lights opens the query of the next light
// on the normal's side, skipping the others, and the step loop runs it (trace_step: one call
// site of the query for both kinds, so that the driver compiles one copy of the traversal,
// not two: docs/speed-and-parity.md has what it saves). False when the budget ran out; with
// light_open false and true returned, every light is done.
fn shade_lights() -> bool {
//#if LIGHTS
    loop {
        if light_open || light >= params.n_lights {
            break;
        }
        if !charge(LIGHT_WEIGHT) {
            return false;
        }
        open_light();
    }
//#endif
    return true;
}
//#else
// Diffuse and specular from every light on the normal's side that no shadow-blocking object
// hides, one light per iteration (opened, its shadow query run here, closed); false when the
// budget ran out.
fn shade_lights(m: Material) -> bool {
//#if LIGHTS
    loop {
        if light >= params.n_lights {
            break;
        }
        if !charge(LIGHT_WEIGHT) {
            return false;
        }
        if !light_open && !open_light() {
            continue;
        }
        // The rule that keeps the surfaces the point lies on from blocking it (leaves).
        q_din = ray.dir;
        q_tol = 2.0 * length(shadow_o - hit_p);
        if !shadow_query() {
            return false;
        }
        close_light(m);
    }
//#endif
    return true;
}
//#endif

// The secondary rays of the hit, pushed for later steps.
fn spawn(m: Material) {
//#if SECONDARY
    // A secondary ray is spawned only from a hit at depth < max_depth.
    if ray.depth >= params.max_depth || m.kind == KIND_DIFFUSE {
        return;
    }
    let w = ray.weight * m.tint;
    let off = offset_normal(hit_p, hit_n, ray.dir);
    var next = Pending(leave(hit_p, off), ray.depth + 1u, bend(reflect_dir(ray.dir, hit_s), hit_n, hit_s), w);
//#if REFRACTIVE
    if m.kind == KIND_REFRACTIVE {
        var n1 = 1.0;
        var n2 = m.ior;
        if !hit_front {
            n1 = m.ior;
            n2 = 1.0;
        }
        let r = refract_dir(ray.dir, hit_s, n1, n2);
        if r.ok {
            let through = Pending(leave(hit_p, -off), ray.depth + 1u, bend(r.dir, -hit_n, hit_s), w);
//#if FRESNEL
            if m.fresnel != 0u {
                if r.fresnel < 1.0 {
                    var t = through;
                    t.weight = w * (1.0 - r.fresnel);
                    push(t);
                }
                if r.fresnel <= 0.0 {
                    return;
                }
                next.weight = w * r.fresnel;
            } else {
                next = through;
            }
//#else
            next = through;
//#endif
        }
        // Under total internal reflection `next` stays the reflected ray.
    }
//#endif
    push(next);
//#endif
}
