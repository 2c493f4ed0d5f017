// The entry point: per pixel, the camera rays of every sample, each ray tree evaluated
// iteratively with an explicit stack of pending rays (WGSL has no recursion).
// STACK_SIZE is composed in by the host: max_depth + 1 with fresnel materials (each level
// leaves at most one sibling waiting). Without them every hit spawns at most one ray, and the
// stack is a single slot: no dynamically indexed array, which llvmpipe keeps in memory and
// reaches with a gather per SIMD lane.

struct Pending {
    origin: vec3<f32>,
    depth: u32,
    dir: vec3<f32>,
    weight: vec3<f32>,
}

// Whether a weight is still finite: tints up to 1e6 multiplied along a deep path can overflow
// f32, and an infinite weight times a zero colour would be NaN; such a ray is dropped.
fn finite_weight(w: vec3<f32>) -> bool {
    return all(abs(w) < vec3<f32>(T_INF));
}

//#if FRESNEL
var<private> stack: array<Pending, STACK_SIZE>;
var<private> sp: u32;

fn push(p: Pending) {
    if sp < STACK_SIZE && finite_weight(p.weight) {
        stack[sp] = p;
        sp += 1u;
    }
}

fn pop() -> Pending {
    sp -= 1u;
    return stack[sp];
}

fn pending() -> bool {
    return sp > 0u;
}
//#else
var<private> slot: Pending;
var<private> full: bool;

fn push(p: Pending) {
    slot = p;
    full = finite_weight(p.weight);
}

fn pop() -> Pending {
    full = false;
    return slot;
}

fn pending() -> bool {
    return full;
}
//#endif

fn trace(o0: vec3<f32>, d0: vec3<f32>, rays: ptr<function, u32>) -> vec3<f32> {
    var color = vec3<f32>(0.0);
    push(Pending(o0, 0u, d0, vec3<f32>(1.0)));
    loop {
        if !pending() {
            break;
        }
        loops += 1u;
        let ray = pop();
        *rays += 1u;
        let h = closest_hit(ray.origin, ray.dir);
        if h.prim == PRIM_NONE {
            color += ray.weight * params.background;
            continue;
        }
        let p = ray.origin + h.t * ray.dir;
        let surf = surface(h, p);
        let front = dot(surf.normal, ray.dir) < 0.0;
        let n = select(-surf.normal, surf.normal, front);
        let m = material_at(surf.material);
        let o = abs(ray.origin);
        let scale = max(max(o.x, o.y), max(o.z, h.t));
        color += ray.weight * local_light(m, p, n, ray.dir, scale, rays);
//#if SECONDARY
        // A secondary ray is spawned only from a hit at depth < max_depth.
        if ray.depth >= params.max_depth || m.kind == KIND_DIFFUSE {
            continue;
        }
        let w = ray.weight * m.tint;
        var next = Pending(offset_origin(p, n, scale), ray.depth + 1u, reflect_dir(ray.dir, n), w);
//#if REFRACTIVE
        if m.kind == KIND_REFRACTIVE {
            var n1 = 1.0;
            var n2 = m.ior;
            if !front {
                n1 = m.ior;
                n2 = 1.0;
            }
            let r = refract_dir(ray.dir, n, n1, n2);
            if r.ok {
                let through = Pending(offset_origin(p, -n, scale), ray.depth + 1u, r.dir, w);
//#if FRESNEL
                if m.fresnel != 0u {
                    if r.fresnel < 1.0 {
                        var t = through;
                        t.weight = w * (1.0 - r.fresnel);
                        push(t);
                    }
                    if r.fresnel <= 0.0 {
                        continue;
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
    return color;
}

@compute @workgroup_size(WG_X, WG_Y, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= params.tile_w || gid.y >= params.tile_h {
        return;
    }
    let x = params.tile_x + gid.x;
    let y = params.tile_y + gid.y;
    let pixel = y * params.width + x;
    let w = f32(params.width);
    let h = f32(params.height);
    var rays = 0u;
    var sum = vec3<f32>(0.0);
    loops = 0u;
    let end = params.sample_start + params.sample_count;
    for (var s = params.sample_start; s < end; s++) {
        loops += 1u;
        let off = sample_offset(pixel, s, params.samples);
        let px = (2.0 * (f32(x) + off.x) / w - 1.0) * params.tan_half_fov * params.aspect;
        let py = (1.0 - 2.0 * (f32(y) + off.y) / h) * params.tan_half_fov;
        let d = normalize(px * params.right + py * params.up + params.forward);
        // The camera sits at the origin (params.eye = 0): the host moved the scene, in f64,
        // to put it there.
        sum += trace(params.eye, d, &rays);
    }
    output[gid.y * params.tile_w + gid.x] = PixelOut(sum, rays, loops, 0u, 0u, 0u);
}
