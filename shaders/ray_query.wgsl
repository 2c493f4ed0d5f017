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
    return q_best.prim == prim && q_best.index == index;
}

fn rq_query(any_hit: bool) -> bool {
    // How far a hit may lie: the shadow query's end, or within a tie of the closest so far.
    var limit = q_best.t;
    var edge = 0.0;
    if !any_hit {
        limit = tie_limit(q_best.t);
        edge = TIE;
    }
    let sh = make_shear(q_d);
    var rq: ray_query;
    rayQueryInitialize(&rq, scene_tlas, RayDesc(RAY_FLAG_NONE, 0xffu, 0.0, limit, q_o, q_d));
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
        // What the top-level entry holds: RQ_MESH, RQ_SPHERES, RQ_TRIANGLES or RQ_NOTHING
        // (composed in from src/gpu/accel.rs, KIND_*).
        let kind = c.instance_custom_data;
//#if INSTANCES
        if kind == RQ_MESH {
            let inst = instances[c.instance_index];
            let tri = triangles[inst.first + c.primitive_index];
            let rd = dir_to_mesh(inst, q_d);
            let t = hit_triangle(tri.v0, tri.v1, tri.v2, to_mesh(inst, q_o), make_shear(rd), limit, edge);
            let v = inst.base + tri.object;
            if t > 0.0 {
                if any_hit {
                    if instance_blocks(inst, tri, t) {
                        q_best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(PRIM_INSTANCE, v) {
                    consider(t, PRIM_INSTANCE, v, v);
                    limit = tie_limit(q_best.t);
                }
            }
        }
//#endif
        // The scene's own spheres or triangles.
        if kind == RQ_SPHERES || kind == RQ_TRIANGLES {
            let r = select(c.primitive_index, REF_SPHERE | c.primitive_index, kind == RQ_SPHERES);
            let t = hit_ref(r, q_o, q_d, sh, limit, edge);
            if t > 0.0 {
                if any_hit {
                    if ref_blocks(r, t) {
                        q_best.prim = PRIM_BLOCKED;
                        break;
                    }
                } else if !is_best(select(PRIM_TRIANGLE, PRIM_SPHERE, kind == RQ_SPHERES), c.primitive_index) {
                    consider_ref(t, r);
                    limit = tie_limit(q_best.t);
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
