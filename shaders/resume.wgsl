// The resume records: where an invocation that the loop budget stopped goes on in the tile's
// next dispatch (trace.wgsl says how; src/gpu/budget.rs why). A record is the invocation's
// whole state, `st` (struct State, src/gpu/state.rs): the step machine, the ray being
// traced and its hit, the query under way with its BVH stack, and the pending rays.

//#if RESUMABLE
fn save(i: u32) {
    resume[i] = st;
}

fn load(i: u32) {
    st = resume[i];
}
//#endif
