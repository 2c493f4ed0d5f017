// The references of the trees both traversals use (the BVH's leaves, or the primitives of the
// ray queries' structure): a kind code in the top REF_KIND_SHIFT bits (each tree kind's, in
// src/gpu/primitive.rs; REF_INSTANCE's for an instance) above an index among that kind's
// records. The functions of a reference are generated from the kind table
// (src/gpu/shader/kinds.rs): hit_ref (its test: the distance, or -1), ref_object (which
// decides ties), ref_material, ref_prim (its Hit::prim) and ref_passes (whether a shadow ray
// that meets it leaves it).

//#if TREE
//#insert refs

// A closest-hit query's hit at t of reference r (consider, with its kind and index).
fn consider_ref(t: f32, r: u32) {
    consider(t, ref_prim(r), r & REF_INDEX, ref_object(r));
}

// Whether reference r, met at t by a shadow ray, blocks it (its material casts shadows and
// the ray does not pass it).
fn ref_blocks(r: u32, t: f32) -> bool {
    return materials[ref_material(r)].shadow != 0u && !ref_passes(r, t);
}
//#endif
