// The entry point: per pixel, the camera rays of every sample, each ray tree evaluated
// iteratively with an explicit stack of pending rays (WGSL has no recursion), as one loop of
// steps over a small state machine whose whole state can be saved and resumed.
//
// Bounded work per invocation (src/gpu/budget.rs has the proof): every loop iteration first
// charges its weight, 1 + the loops inside its body, to the invocation's budget
// (params.budget). An invocation that cannot pay for its next iteration stops where it is,
// saves its state (the pending rays, the ray being traced, the query under way with its BVH
// stack, the colour of the sample in progress) to its resume record and reports itself
// suspended; the host dispatches the tile again and it goes on from there. On llvmpipe, which
// ends every loop of a SIMD vector after 65535 iterations in all, the budget keeps the
// vector's count far below that, whatever its lanes do. No ray is ever cut short.
//
// STACK_SIZE is composed in by the host: max_depth + 1 with fresnel materials (each level
// leaves at most one sibling waiting). Without them every hit spawns at most one ray, and the
// stack is a single slot: no dynamically indexed array, which llvmpipe keeps in memory and
// reaches with a gather per SIMD lane. STEP_WEIGHT, LIGHT_WEIGHT are composed in too
// (src/gpu/shader/), and tests/shader_structure.rs checks them against the code.

struct Pending {
    origin: vec3<f32>,
    depth: u32,
    dir: vec3<f32>,
    weight: vec3<f32>,
}

// Whether a secondary ray is traced: its weight is still finite (tints up to 1e6 multiplied
// along a deep path can overflow f32, and an infinite weight times a zero colour would be NaN;
// such a ray is dropped), and not below min_weight (the same rule as src/cpu/mod.rs).
fn traced(w: vec3<f32>) -> bool {
    let a = abs(w);
    let heavy = params.min_weight == 0.0 || max(a.x, max(a.y, a.z)) >= params.min_weight;
    return all(abs(w) < vec3<f32>(T_INF)) && heavy;
}

// Rays this invocation had to give up (a full stack, or loops cut short by the driver:
// impossible by construction, reported so that the host fails the render rather than write
// an image with rays missing).
var<private> lost: u32;

//#if FRESNEL
var<private> stack: array<Pending, STACK_SIZE>;
var<private> sp: u32;

fn push(p: Pending) {
    if !traced(p.weight) {
        return;
    }
    if sp < STACK_SIZE {
        stack[sp] = p;
        sp += 1u;
    } else {
        lost += 1u;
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
    full = traced(p.weight);
}

fn pop() -> Pending {
    full = false;
    return slot;
}

fn pending() -> bool {
    return full;
}
//#endif

// The phases of a ray's evaluation, in the order one step runs them.
const PHASE_NEXT: u32 = 0u;    // pop the next pending ray
const PHASE_CAMERA: u32 = 1u;  // begin the next sample with its camera ray, or finish
const PHASE_CLOSEST: u32 = 2u; // the current ray's closest-hit query
const PHASE_LIGHTS: u32 = 3u;  // the hit's local light, a shadow query per light; then spawn
const PHASE_DONE: u32 = 4u;

var<private> phase: u32;
// The sample in progress, its colour so far; the sum of the colours of the pixel's samples
// ended so far (carried from dispatch to dispatch, reported when the last sample ends).
var<private> sample: u32;
var<private> color: vec3<f32>;
var<private> sum: vec3<f32>;
var<private> done: u32;
var<private> rays: u32;
// Of `rays`, those of the samples this dispatch ended.
var<private> rays_done: u32;

// params.resume, how this dispatch begins each pixel of the tile, is one of RESUME_NONE,
// RESUME_RECORD and RESUME_RESTART (src/gpu/plan.rs, Resume).
// The ray being traced and, once its closest hit is known, what shading it needs.
var<private> ray: Pending;
var<private> hit_p: vec3<f32>;
// The colour of the hit's local term (surface_color).
var<private> hit_color: vec3<f32>;
var<private> hit_n: vec3<f32>;
// The shading normal (facing like hit_n): interpolated on a smooth triangle, else hit_n.
var<private> hit_s: vec3<f32>;
var<private> hit_front: bool;
var<private> hit_mat: u32;
var<private> hit_scale: f32;
var<private> shadow_o: vec3<f32>;
// The next light to shade, and whether its shadow query has begun.
var<private> light: u32;
var<private> light_open: bool;

// After a ray: the next pending one, or, when the tree is done, the end of the sample (in the
// same step, so that no step is spent on the transition alone).
fn ray_done() {
    if pending() {
        phase = PHASE_NEXT;
        return;
    }
    sum += color;
    done += 1u;
    rays_done = rays;
    sample += 1u;
    phase = select(PHASE_CAMERA, PHASE_DONE, sample >= params.sample_start + params.sample_count);
}

fn begin_ray(r: Pending) {
    ray = r;
    rays += 1u;
    query_begin(r.origin, r.dir, T_INF);
    q_tie = NO_TIE;
    phase = PHASE_CLOSEST;
}

// The origin of a new ray from the hit at p, moved off along n (the offset normal or its
// opposite): by the ray offset, and from a tied hit also by 4 TIE times the distance
// (spawn_from in src/cpu/mod.rs says why).
fn leave(p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    var o = offset_origin(p, n, hit_scale);
    if q_tie != NO_TIE {
        o += (TIE_LEAVE * length(p - ray.origin)) * n;
    }
    return o;
}

// The colour of the local term at p (normal n, facing the ray): the material's, or its
// checker's (Checker in src/scene/material.rs: the cube of the point CHECKER_INSET sides
// behind the surface, shifted by the scene's origin modulo two sides).
fn surface_color(m: Material, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
//#if CHECKER
    if m.checker_size > 0.0 {
        let q = p + m.checker_shift - (m.checker_size * CHECKER_INSET) * n;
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
// in src/cpu/mod.rs).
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

//#if ONE_QUERY
// The lights of a hit, one shadow query each (the rules of src/cpu/mod.rs): shade_lights opens
// the query of the next light on the normal's side, skipping the others, and the step loop
// runs it (main: one call site of the query for both kinds, so that the driver compiles one
// copy of the traversal, not two; measured on Mesa 25: 3.3 -> 2.0 s for the BVH kernel
// without its second copy). False when the budget ran out; with light_open false and true
// returned, every light is done.
fn shade_lights() -> bool {
//#if LIGHTS
    loop {
        if light_open || light >= params.n_lights {
            break;
        }
        if !charge(LIGHT_WEIGHT) {
            return false;
        }
        let position = light_at(light).position;
        let to_light = position - shadow_o;
        let dist = length(to_light);
        if !(dist > 0.0 && dist < T_INF) || dot(hit_s, toward(position)) <= GRAZING {
            light += 1u;
            continue;
        }
        rays += 1u;
        query_begin(shadow_o, to_light / dist, dist - TIE * dist);
        light_open = true;
    }
//#endif
    return true;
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
//#else
// Diffuse and specular from every light on the normal's side that no shadow-blocking object
// hides (the rules of src/cpu/mod.rs), one light per iteration; false when the budget ran out.
fn shade_lights(m: Material) -> bool {
//#if LIGHTS
    let v = -ray.dir;
    loop {
        if light >= params.n_lights {
            break;
        }
        if !charge(LIGHT_WEIGHT) {
            return false;
        }
        let l_i = light_at(light);
        let to_light = l_i.position - shadow_o;
        let dist = length(to_light);
        let l = toward(l_i.position);
        let n_dot_l = dot(hit_s, l);
        if !light_open {
            if !(dist > 0.0 && dist < T_INF) || n_dot_l <= GRAZING {
                light += 1u;
                continue;
            }
            rays += 1u;
            query_begin(shadow_o, to_light / dist, dist - TIE * dist);
            light_open = true;
        }
        // The rule that keeps the surfaces the point lies on from blocking it (leaves).
        q_din = ray.dir;
        q_tol = 2.0 * length(shadow_o - hit_p);
        if !shadow_query() {
            return false;
        }
        light_open = false;
        light += 1u;
        if q_best.prim == PRIM_BLOCKED {
            continue;
        }
        let r = 2.0 * n_dot_l * hit_s - l;
        color += ray.weight * (hit_color * m.diffuse * n_dot_l * l_i.radiance
            + m.specular * phong(dot(r, v), m.shininess) * l_i.radiance);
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

//#if RESUMABLE
// The resume records of the tile's pixels: where a suspended invocation goes on.
struct Resume {
    ray: Pending,
    color: vec3<f32>,
    sample: u32,
    hit_p: vec3<f32>,
    phase: u32,
    hit_n: vec3<f32>,
    hit_mat: u32,
//#if SMOOTH
    hit_s: vec3<f32>,
    hit_s_pad: u32,
//#endif
    shadow_o: vec3<f32>,
    light: u32,
    q_o: vec3<f32>,
    q_cursor: u32,
    q_d: vec3<f32>,
    q_node: u32,
    q_t: f32,
    q_prim: u32,
    q_index: u32,
    hit_scale: f32,
    // bit 0: hit_front, bit 1: light_open
    flags: u32,
    sp: u32,
    bsp: u32,
    q_object: u32,
    sum: vec3<f32>,
    q_tie: u32,
    stack: array<Pending, STACK_SIZE>,
    bvh: array<u32, BVH_STACK>,
}

fn save(i: u32) {
    resume[i].ray = ray;
    resume[i].sum = sum;
    resume[i].color = color;
    resume[i].sample = sample;
    resume[i].hit_p = hit_p;
    resume[i].phase = phase;
    resume[i].hit_n = hit_n;
    resume[i].hit_mat = hit_mat;
//#if SMOOTH
    resume[i].hit_s = hit_s;
//#endif
    resume[i].shadow_o = shadow_o;
    resume[i].light = light;
    resume[i].q_o = q_o;
    resume[i].q_cursor = q_cursor;
    resume[i].q_d = q_d;
    resume[i].q_node = q_node;
    resume[i].q_t = q_best.t;
    resume[i].q_prim = q_best.prim;
    resume[i].q_index = q_best.index;
    resume[i].q_object = q_best.object;
    resume[i].q_tie = q_tie;
    resume[i].hit_scale = hit_scale;
    resume[i].flags = select(0u, 1u, hit_front) | select(0u, 2u, light_open);
//#if FRESNEL
    resume[i].sp = sp;
    for (var k = 0u; k < sp; k++) {
        resume[i].stack[k] = stack[k];
    }
//#else
    resume[i].sp = select(0u, 1u, full);
    resume[i].stack[0] = slot;
//#endif
//#if BVH
    resume[i].bsp = bsp;
    for (var k = 0u; k < bsp; k++) {
        resume[i].bvh[k] = bstack[k];
    }
//#endif
}

fn load(i: u32) {
    ray = resume[i].ray;
    sum = resume[i].sum;
    color = resume[i].color;
    sample = resume[i].sample;
    hit_p = resume[i].hit_p;
    phase = resume[i].phase;
    hit_n = resume[i].hit_n;
    hit_mat = resume[i].hit_mat;
    // Not in the record: computed again from what is (a material index past the count, of
    // a record whose phase has no hit, gives the fallback material's colour, unused).
    hit_color = surface_color(material_at(hit_mat), hit_p, hit_n);
//#if SMOOTH
    hit_s = resume[i].hit_s;
//#else
    hit_s = hit_n;
//#endif
    shadow_o = resume[i].shadow_o;
    light = resume[i].light;
    q_o = resume[i].q_o;
    q_cursor = resume[i].q_cursor;
    q_d = resume[i].q_d;
    q_node = resume[i].q_node;
    q_best = Hit(resume[i].q_t, resume[i].q_prim, resume[i].q_index, resume[i].q_object);
    q_tie = resume[i].q_tie;
    hit_scale = resume[i].hit_scale;
    let flags = resume[i].flags;
    hit_front = (flags & 1u) != 0u;
    light_open = (flags & 2u) != 0u;
//#if FRESNEL
    sp = min(resume[i].sp, STACK_SIZE);
    for (var k = 0u; k < sp; k++) {
        stack[k] = resume[i].stack[k];
    }
//#else
    full = resume[i].sp != 0u;
    slot = resume[i].stack[0];
//#endif
//#if BVH
    bsp = min(resume[i].bsp, BVH_STACK);
//#if INSTANCES
    // A query suspended within an instance's mesh: its exit mark is on the stack.
    q_inst = NO_INSTANCE;
//#endif
    for (var k = 0u; k < bsp; k++) {
        bstack[k] = resume[i].bvh[k];
//#if INSTANCES
        if (bstack[k] & 0xe0000000u) == MARK_EXIT {
            q_inst = bstack[k] & 0x1fffffffu;
        }
//#endif
    }
//#endif
}
//#endif

@compute @workgroup_size(WG_X, WG_Y, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= params.tile_w || gid.y >= params.tile_h {
        return;
    }
    let x = params.tile_x + gid.x;
    let y = params.tile_y + gid.y;
    let pixel = y * params.width + x;
    let idx = gid.y * params.tile_w + gid.x;
    let w = f32(params.width);
    let h = f32(params.height);
    let end = params.sample_start + params.sample_count;
    sample = params.sample_start;
    phase = PHASE_CAMERA;
    // The samples this pixel finished in the tile's earlier dispatches.
    var finished = 0u;
    // A tile's later dispatches: the variant without records runs them while every suspended
    // pixel finishes a sample per dispatch (src/gpu/dispatch.rs), the resumable one after.
    // RESTART: composed in where pixels are expected to suspend (it costs compile time).
//#if RESTART
    if params.resume != RESUME_NONE {
        // A pixel that finished in an earlier dispatch of this tile adds nothing more.
        let before = output[idx];
        if before.suspended == 0u {
            output[idx] = PixelOut(vec3<f32>(0.0), 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
            return;
        }
        // The dispatch before had no records: its sample in progress begins again, after
        // the samples finished (their sum carried on, so that a pixel's samples are added up
        // in the same order however often it is suspended).
        finished = before.finished;
        sample += finished;
        sum = before.sum;
//#if RESUMABLE
        if params.resume == RESUME_RECORD {
            // Where the record says, the sample in progress and the sum included.
            load(idx);
        }
//#endif
    }
//#endif
    let grid = cmj_grid(params.samples);
    // What computing one sample position costs the budget (its two cycle walks).
    let sample_cost = 1u + permute_bound(grid.x) + permute_bound(grid.y);
    loop {
        if suspended || phase == PHASE_DONE {
            break;
        }
        if !charge(STEP_WEIGHT) {
            break;
        }
        if phase == PHASE_NEXT {
            begin_ray(pop());
        }
        if phase == PHASE_CAMERA {
            if sample >= end {
                phase = PHASE_DONE;
            } else if charge(sample_cost) {
                let off = sample_offset(pixel, sample, params.samples, grid);
                let px = (2.0 * (f32(x) + off.x) / w - 1.0) * params.tan_half_fov * params.aspect;
                let py = (1.0 - 2.0 * (f32(y) + off.y) / h) * params.tan_half_fov;
                let d = normalize(px * params.right + py * params.up + params.forward);
                color = vec3<f32>(0.0);
                // The camera relative to the scene's origin, where the host moved the scene in
                // f64 (rules::origin): data of the dispatch, so a camera move compiles nothing.
                begin_ray(Pending(params.eye, 0u, d, vec3<f32>(1.0)));
            }
        }
//#if ONE_QUERY
        if phase == PHASE_LIGHTS && !light_open {
            // After the last light: the secondary rays.
            if shade_lights() && !light_open {
                spawn(material_at(hit_mat));
                ray_done();
            }
        }
        // The step's one query: the current ray's closest hit, or the open light's shadow.
        let shadow = phase == PHASE_LIGHTS && light_open;
        if (phase == PHASE_CLOSEST || shadow) && !suspended {
            if shadow {
                // The rule that keeps the surfaces the point lies on from blocking it (leaves).
                q_din = ray.dir;
                q_tol = 2.0 * length(shadow_o - hit_p);
            }
            if query(shadow) {
                if shadow {
                    close_light(material_at(hit_mat));
                } else if q_best.prim == PRIM_NONE {
                    color += ray.weight * params.background;
                    ray_done();
                } else {
                    shade_begin();
                }
            }
        }
//#else
        if phase == PHASE_CLOSEST {
            if closest_query() {
                if q_best.prim == PRIM_NONE {
                    color += ray.weight * params.background;
                    ray_done();
                } else {
                    shade_begin();
                }
            }
        }
        if phase == PHASE_LIGHTS {
            let m = material_at(hit_mat);
            if shade_lights(m) {
                spawn(m);
                ray_done();
            }
        }
//#endif
    }
    // Neither finished nor suspended: a driver cut the loop short (llvmpipe's loop limiter,
    // which the budget exists to stay clear of). Reported, so that no image is written.
    if !suspended && phase != PHASE_DONE {
        lost += 1u;
    }
    if suspended {
//#if RESUMABLE
        save(idx);
//#else
        // Without records the sample in progress is traced again, from its start, by the next
        // dispatch: only its predecessors' rays count here.
        rays = rays_done;
//#endif
    }
    output[idx] = PixelOut(sum, rays, charged, select(0u, 1u, suspended), lost, done, nodes, prims, finished + done, 0u);
}
