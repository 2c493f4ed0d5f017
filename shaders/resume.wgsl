// The resume records: where an invocation that the loop budget stopped goes on in the tile's
// next dispatch (trace.wgsl says how; src/gpu/budget.rs why). Each record holds the step
// machine's state, the query under way with its BVH stack, and the pending rays.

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
