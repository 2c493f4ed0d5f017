// The pending rays of a ray tree: the rays a hit spawned, waiting for later steps of the trace
// entry point (WGSL has no recursion). STACK_SIZE is composed in by the host: max_depth + 1
// with fresnel materials (each level leaves at most one sibling waiting). Without them every
// hit spawns at most one ray, and the stack is a single slot: no dynamically indexed array,
// which llvmpipe keeps in memory and reaches with a gather per SIMD lane.

struct Pending {
    origin: vec3<f32>,
    depth: u32,
    dir: vec3<f32>,
    weight: vec3<f32>,
}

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
