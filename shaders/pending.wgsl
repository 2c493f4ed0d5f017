// The pending rays of a ray tree: the rays a hit spawned, waiting for later steps of the trace
// entry point (WGSL has no recursion). STACK_SIZE is composed in by the host: max_depth + 1
// with fresnel materials (each level leaves at most one sibling waiting). Without them every
// hit spawns at most one ray, and the stack is a single slot: no dynamically indexed array,
// which llvmpipe keeps in memory and reaches with a gather per SIMD lane.

// Whether a secondary ray is traced: its weight is still finite (tints up to 1e6 multiplied
// along a deep path can overflow f32, and an infinite weight times a zero colour would be NaN;
// such a ray is dropped), and not below min_weight (the same rule as src/tracer/mod.rs).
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
// The stack is st.stack, its top st.sp; without fresnel materials the slot is st.slot, full
// when st.full is 1 (struct State).
fn push(p: Pending) {
    if !traced(p.weight) {
        return;
    }
    if st.sp < STACK_SIZE {
        st.stack[st.sp] = p;
        st.sp += 1u;
    } else {
        lost += 1u;
    }
}

fn pop() -> Pending {
    st.sp -= 1u;
    return st.stack[st.sp];
}

fn pending() -> bool {
    return st.sp > 0u;
}
//#else
fn push(p: Pending) {
    st.slot = p;
    st.full = u32(traced(p.weight));
}

fn pop() -> Pending {
    st.full = 0u;
    return st.slot;
}

fn pending() -> bool {
    return st.full != 0u;
}
//#endif
