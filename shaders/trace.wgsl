// The entry point: per pixel, the camera rays of every sample, each ray tree evaluated
// iteratively with an explicit stack of pending rays (pending.wgsl), as one loop of steps over
// a small state machine whose whole state can be saved and resumed (resume.wgsl).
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
// STEP_WEIGHT, LIGHT_WEIGHT are composed in by the host (src/gpu/shader/), and
// tests/shader_structure.rs checks them against the code.

// The phases of a ray's evaluation, in the order one step runs them.
const PHASE_NEXT: u32 = 0u;    // pop the next pending ray
const PHASE_CAMERA: u32 = 1u;  // begin the next sample with its camera ray, or finish
const PHASE_CLOSEST: u32 = 2u; // the current ray's closest-hit query
const PHASE_LIGHTS: u32 = 3u;  // the hit's local light, a shadow query per light; then spawn
const PHASE_DONE: u32 = 4u;

// The state of the pixel's evaluation is `st` (struct State, declared with its fields in
// src/gpu/state.rs); what follows counts this dispatch's work, for its output.
var<private> done: u32;
var<private> rays: u32;
// Of `rays`, those of the samples this dispatch ended.
var<private> rays_done: u32;

// params.resume, how this dispatch begins each pixel of the tile, is one of RESUME_NONE,
// RESUME_RECORD and RESUME_RESTART (src/gpu/plan.rs, Resume).

// After a ray: the next pending one, or, when the tree is done, the end of the sample (in the
// same step, so that no step is spent on the transition alone).
fn ray_done() {
    if pending() {
        st.phase = PHASE_NEXT;
        return;
    }
    st.sum += st.color;
    done += 1u;
    rays_done = rays;
    st.sample += 1u;
    st.phase = select(PHASE_CAMERA, PHASE_DONE, st.sample >= params.sample_start + params.sample_count);
}

fn begin_ray(r: Pending) {
    st.ray = r;
    rays += 1u;
    query_begin(r.origin, r.dir, T_INF);
    st.q.tie_prim = PRIM_NONE;
    st.phase = PHASE_CLOSEST;
}

// The samples this pixel finished in the tile's earlier dispatches.
var<private> finished: u32;

@compute @workgroup_size(WG_X, WG_Y, 1)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    if gid.x >= params.tile_w || gid.y >= params.tile_h {
        return;
    }
    let x = params.tile_x + gid.x;
    let y = params.tile_y + gid.y;
    let pixel = y * params.width + x;
    let idx = gid.y * params.tile_w + gid.x;
    let end = params.sample_start + params.sample_count;
    st.sample = params.sample_start;
    st.phase = PHASE_CAMERA;
    // RESTART: composed in where pixels are expected to suspend (it costs compile time).
//#if RESTART
    if !restart(idx) {
        return;
    }
//#endif
//#if POINTS
    // Past the end of a list of points: nothing to trace (its one sample done, no rays).
    if !point_at(x, y) {
        output[idx] = PixelOut(vec3<f32>(0.0), 0u, 0u, 0u, 0u, 1u, 0u, 0u, 1u, 0u);
        return;
    }
//#endif
    let grid = cmj_grid(params.samples);
    // What computing one sample position costs the budget (its two cycle walks).
    let sample_cost = 1u + permute_bound(grid.x) + permute_bound(grid.y);
    loop {
        if suspended || st.phase == PHASE_DONE {
            break;
        }
        if !charge(STEP_WEIGHT) {
            break;
        }
        if st.phase == PHASE_NEXT {
            begin_ray(pop());
        }
        if st.phase == PHASE_CAMERA {
            if st.sample >= end {
                st.phase = PHASE_DONE;
            } else if charge(sample_cost) {
                st.color = vec3<f32>(0.0);
                begin_ray(camera_ray(x, y, pixel, grid));
            }
        }
        trace_step();
    }
    finish(idx);
}

//#if RESTART
// A tile's later dispatches: the variant without records runs them while every suspended
// pixel finishes a sample per dispatch (src/gpu/dispatch.rs), the resumable one after. Whether
// the pixel goes on in this one: not where it finished in an earlier dispatch of the tile (it
// adds nothing more; its output is written here).
fn restart(idx: u32) -> bool {
    if params.resume == RESUME_NONE {
        return true;
    }
    let before = output[idx];
    if before.suspended == 0u {
        output[idx] = PixelOut(vec3<f32>(0.0), 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u);
        return false;
    }
    // The dispatch before had no records: its sample in progress begins again, after the
    // samples finished (their sum carried on, so that a pixel's samples are added up in the
    // same order however often it is suspended).
    finished = before.finished;
    st.sample += finished;
    st.sum = before.sum;
//#if RESUMABLE
    if params.resume == RESUME_RECORD {
        // Where the record says, the sample in progress and the sum included.
        load(idx);
    }
//#endif
    return true;
}
//#endif

//#if POINTS
// An adaptive render's camera sample (src/adaptive.rs): the image point this invocation
// traces, exact in f32 (lattice coordinates below 2^24, the side a power of two).
var<private> point: vec2<f32>;

// Sets `point` for the tile's invocation (x, y): of the corner grid, or of the list of
// points; false past the list's end.
fn point_at(x: u32, y: u32) -> bool {
    if params.point_list == 0u {
        point = vec2<f32>(f32(params.corner_x + x), f32(params.corner_y + y));
        return true;
    }
    let i = y * params.point_w + x;
    if i >= params.point_count {
        return false;
    }
    let p = points[i];
    let side = f32(params.point_side);
    point = vec2<f32>(f32(p.x) / side, f32(p.y) / side);
    return true;
}
//#endif

// The camera ray of the sample in progress through pixel (x, y), number `pixel` of the image,
// at the sample's position in the pixel. From the camera relative to the scene's origin, where
// the host moved the scene in f64 (rules::origin): data of the dispatch, so a camera move
// compiles nothing.
fn camera_ray(x: u32, y: u32, pixel: u32, grid: vec2<u32>) -> Pending {
    let w = f32(params.width);
    let h = f32(params.height);
//#if POINTS
    let px = (2.0 * point.x / w - 1.0) * params.tan_half_fov * params.aspect;
    let py = (1.0 - 2.0 * point.y / h) * params.tan_half_fov;
//#else
    let off = sample_offset(pixel, st.sample, params.samples, grid);
    let px = (2.0 * (f32(x) + off.x) / w - 1.0) * params.tan_half_fov * params.aspect;
    let py = (1.0 - 2.0 * (f32(y) + off.y) / h) * params.tan_half_fov;
//#endif
    let d = normalize(px * params.right + py * params.up + params.forward);
    return Pending(params.eye, 0u, d, vec3<f32>(1.0));
}

// After the closest-hit query: the background where the ray missed everything, else the
// shading of its hit begins.
fn closest_done() {
    if st.q.best.prim == PRIM_NONE {
        st.color += st.ray.weight * params.background;
        ray_done();
    } else {
        shade_begin();
    }
}

// The rest of a step: the current ray's closest-hit query, then the lights of its hit (a
// shadow query each) and the secondary rays. With ONE_QUERY the step runs its one query, the
// closest hit or the open light's shadow, from one call site (shade_lights in hit.wgsl says
// why); without it the closest-hit query runs here and each shadow query in shade_lights.
fn trace_step() {
//#if ONE_QUERY
    let lights = st.phase == PHASE_LIGHTS && st.hit.open == 0u;
//#else
    if st.phase == PHASE_CLOSEST && query(false) {
        closest_done();
    }
    let lights = st.phase == PHASE_LIGHTS;
//#endif
    // Every light done: the secondary rays (each loads the material where it needs it, not
    // every step).
    if lights && shade_lights() && st.hit.open == 0u {
        spawn();
        ray_done();
    }
//#if ONE_QUERY
    let shadow = st.phase == PHASE_LIGHTS && st.hit.open != 0u;
    if (st.phase == PHASE_CLOSEST || shadow) && !suspended && query(shadow) {
        if shadow {
            close_light(material_at(st.hit.mat));
        } else {
            closest_done();
        }
    }
//#endif
}

// The end of the pixel's dispatch: its output, and where it was suspended its state saved.
fn finish(idx: u32) {
    // Neither finished nor suspended: a driver cut the loop short (llvmpipe's loop limiter,
    // which the budget exists to stay clear of). Reported, so that no image is written.
    if !suspended && st.phase != PHASE_DONE {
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
    output[idx] = PixelOut(st.sum, rays, charged, select(0u, 1u, suspended), lost, done, nodes, prims, finished + done, 0u);
}
