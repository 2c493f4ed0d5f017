// The hardware traversal (ray queries): the adapter's acceleration structures
// (src/gpu/accel.rs) find the candidates, the project's own tests decide. Every sphere and
// triangle enters its structure as a box (procedural geometry), padded outwards, so that the
// hardware only culls: each candidate is tested here with the same stable sphere test and
// watertight triangle test, the same edge tolerance and tie rule and the same shadow rule as
// the software traversal, and a hit is committed at its tie limit, so that the structure still
// reports every primitive that could tie with it. Instances: the structure of their mesh,
// placed by the top level; the candidate is tested with the ray moved by the instance's own
// record, as the software traversal moves it. A query is answered in one call: it cannot be
// suspended (the structure's traversal state is the driver's), so its candidates are charged as
// they come and the step loop suspends after it; only adapters without a loop cap take this
// path.

//#if RAY_QUERY
// Whether the closest hit so far is this primitive: a candidate reported again (the API lets
// a box be reported more than once) is not considered twice, which would tie it with itself.
fn is_best(prim: u32, index: u32) -> bool {
    return st.q.best.prim == prim && st.q.best.index == index;
}

fn rq_query(any_hit: bool) -> bool {
    // How far a hit may lie: the shadow query's end, or within a tie of the closest so far.
    var limit = st.q.best.t;
    var edge = 0.0;
    if !any_hit {
        limit = tie_limit(st.q.best.t);
        edge = TIE;
    }
    let sh = make_shear(st.q.d);
    var rq: ray_query;
    rayQueryInitialize(&rq, scene_tlas, RayDesc(RAY_FLAG_NONE, 0xffu, 0.0, limit, st.q.o, st.q.d));
    // The distance the structure was last told of (it skips boxes beyond it).
    var committed = limit;
    loop {
        _ = charge(1u);
        let more = rayQueryProceed(&rq);
        if !more {
            break;
        }
        let c = rayQueryGetCandidateIntersection(&rq);
        prims += 1u;
        // What the top-level entry holds: RQ_MESH (an instance's mesh), RQ_NOTHING, or the
        // scene's own primitives of one tree kind, by its code (src/gpu/accel.rs).
        let kind = c.instance_custom_data;
//#if INSTANCES
        if kind == RQ_MESH {
            let inst = instances[c.instance_index];
            let tri = triangles[inst.first + c.primitive_index];
            let rd = dir_to_mesh(inst, st.q.d);
            let t = hit_triangle(tri.v0, tri.v1, tri.v2, to_mesh(inst, st.q.o), make_shear(rd), limit, edge);
            let v = inst.base + tri.object;
            if t > 0.0 {
                if any_hit {
                    if instance_blocks(inst, tri, t) {
                        st.q.best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(PRIM_INSTANCE, v) {
                    consider(t, PRIM_INSTANCE, v, v);
                    limit = tie_limit(st.q.best.t);
                }
            }
        }
//#endif
        // The scene's own primitives of one kind: its code and the candidate's index are the
        // tree reference.
        if kind != RQ_MESH && kind != RQ_NOTHING {
            let r = (kind << REF_KIND_SHIFT) | c.primitive_index;
            let t = hit_ref(r, st.q.o, st.q.d, sh, limit, edge);
            if t > 0.0 {
                if any_hit {
                    if ref_blocks(r, t) {
                        st.q.best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(ref_prim(r), c.primitive_index) {
                    consider_ref(t, r);
                    limit = tie_limit(st.q.best.t);
                }
            }
        }
        if limit < committed {
            // (The store first: naga 30 emits the distance's load only at the next statement
            // that flushes its emitter, which rayQueryGenerateIntersection is not.)
            let at = limit;
            committed = at;
            rayQueryGenerateIntersection(&rq, at);
        }
    }
    return true;
}
//#endif
