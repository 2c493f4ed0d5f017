// The software traversal of the wide BVH: the ray's slab test of a node's four boxes, the
// nearest child entered first and the others stacked, a leaf's references tested in order,
// instances entered and left on the same stack; resumable at any node (st.q.node, st.bvh).

//#if BVH
// The BVH of src/bvh.rs collapsed into a 4-wide tree (src/gpu/layout/wide.rs collapse), with
// the boxes the CPU reference tests (rounded outwards to f32): children tested against the
// current closest distance, the nearest entered first, the others stacked; leaves' references
// tested in order. BVH_STACK (three entries per level of the wide tree) is composed in by the
// host. (Measured against the binary tree, side by side: x0.94 of the GPU time on bench
// --meshes.)

// The farther children waiting, and (with instances) the marks of the way out of a mesh, are
// st.bvh, its top st.bsp (struct State).

// 1 + 2 gamma(3) in f32: pbrt's bound on the rounding error of the slab test, rounded up.
const BOX_WIDEN: f32 = 1.0000004;

// The slabs of one axis for four boxes at once: narrows near and far, or, for a ray parallel
// to the axis (`flat`), keeps the boxes whose slab holds the origin.
fn slabs(lo: vec4<f32>, hi: vec4<f32>, o: f32, inv: f32, flat: bool, near: ptr<function, vec4<f32>>, far: ptr<function, vec4<f32>>, inside: ptr<function, vec4<bool>>) {
    if flat {
        *inside = *inside & (vec4<f32>(o) >= lo) & (vec4<f32>(o) <= hi);
        return;
    }
    let a = (lo - vec4<f32>(o)) * inv;
    let b = (hi - vec4<f32>(o)) * inv;
    *near = max(*near, min(a, b));
    *far = min(*far, max(a, b) * BOX_WIDEN);
}

// Entry distances of the ray into a wide node's four boxes within (0, t_max), or -1.
fn wide_hit(w: WideNode, o: vec3<f32>, inv: vec3<f32>, flat: vec3<bool>, t_max: f32) -> vec4<f32> {
    var near = vec4<f32>(0.0);
    var far = vec4<f32>(t_max);
    // An unused slot's empty box is never entered.
    var inside = (w.lo_x <= w.hi_x) & (w.lo_y <= w.hi_y) & (w.lo_z <= w.hi_z);
    slabs(w.lo_x, w.hi_x, o.x, inv.x, flat.x, &near, &far, &inside);
    slabs(w.lo_y, w.hi_y, o.y, inv.y, flat.y, &near, &far, &inside);
    slabs(w.lo_z, w.hi_z, o.z, inv.z, flat.z, &near, &far, &inside);
    return select(vec4<f32>(-1.0), near, inside & (near <= far));
}

// One compare-exchange of the sort of a node's children by entry distance.
fn order(ka: ptr<function, f32>, va: ptr<function, u32>, kb: ptr<function, f32>, vb: ptr<function, u32>) {
    if *kb < *ka {
        let k = *ka;
        let v = *va;
        *ka = *kb;
        *va = *vb;
        *kb = k;
        *vb = v;
    }
}


// The query's ray in the space of the tree being traversed (the scene's, or an instance's
// mesh's), with what the box and triangle tests derive from its direction.
struct TreeRay {
    o: vec3<f32>,
    inv: vec3<f32>,
    sh: Shear,
    // The axes the ray runs parallel to, for the slab test.
    flat: vec3<bool>,
}

fn tree_ray(o: vec3<f32>, d: vec3<f32>) -> TreeRay {
    let inv = 1.0 / d;
    return TreeRay(o, inv, make_shear(d), (d == vec3<f32>(0.0)) | (abs(inv) > vec3<f32>(T_INF)));
}

// What a node's visit leaves the traversal to do next.
const VISIT_POP: u32 = 0u;      // the node on top of the stack
const VISIT_DESCEND: u32 = 1u;  // st.q.node, which the visit set
const VISIT_ANSWERED: u32 = 2u; // nothing: a shadow ray is blocked

// Advances the query through the wide tree from st.q.node (a node, or a leaf's code); true when
// it is answered, false when the loop budget ran out. Each iteration visits one node, whose
// charge pays for its leaf's references too (the leaf loop of visit_leaf, prepaid).
fn bvh_query(any_hit: bool) -> bool {
    if params.n_nodes == 0u {
        return true;
    }
    // The ray in the space of the tree being traversed: the scene's, or an instance's mesh's.
    var o = st.q.o;
    var d = st.q.d;
//#if INSTANCES
    // Within an instance's mesh (a query resumed there: the record restored st.q.inst).
    if st.q.inst != NO_INSTANCE {
        o = to_mesh(instances[st.q.inst], st.q.o);
        d = dir_to_mesh(instances[st.q.inst], st.q.d);
    }
//#endif
    var ray = tree_ray(o, d);
    // How far a hit may lie: the shadow query's end, or within a tie of the closest so far.
    var limit = st.q.best.t;
    var edge = 0.0;
    if !any_hit {
        limit = tie_limit(st.q.best.t);
        edge = TIE;
    }
    loop {
        let e = st.q.node;
        let leaf = (e & WIDE_LEAF) != 0u;
        let count = select(0u, ((e >> 28u) & 7u) + 1u, leaf);
        // The node's iteration, the leaf loop's pass, and a leaf's references.
        if !charge(2u + count) {
            return false;
        }
        nodes += select(1u, 0u, leaf);
        prims += count;
        var next = VISIT_POP;
        if leaf {
            next = visit_leaf(e & 0x0fffffffu, count, any_hit, &ray, &limit, edge);
        } else {
            next = visit_node(e, ray, limit);
        }
        if next == VISIT_ANSWERED {
            return true;
        }
        if next == VISIT_POP && !pop_node(&ray) {
            // The stack is empty: no node left that could hold a nearer hit (or a blocker).
            return true;
        }
    }
    // Not reached (the loop only returns); naga wants a value at the end.
    return true;
}

// An inner node: the children whose boxes the ray enters before `limit`, sorted by entry
// distance; the nearest is next (VISIT_DESCEND), the farther are stacked, farthest first, so
// that the nearer comes off first. VISIT_POP where it enters none.
fn visit_node(e: u32, ray: TreeRay, limit: f32) -> u32 {
    // What sorts a missed child last.
    let miss = bitcast<f32>(0x7f800000u);
    let w = bvh_wide[e];
    let t = wide_hit(w, ray.o, ray.inv, ray.flat, limit);
    var k0 = select(miss, t.x, t.x >= 0.0);
    var k1 = select(miss, t.y, t.y >= 0.0);
    var k2 = select(miss, t.z, t.z >= 0.0);
    var k3 = select(miss, t.w, t.w >= 0.0);
    var v0 = w.child.x;
    var v1 = w.child.y;
    var v2 = w.child.z;
    var v3 = w.child.w;
    order(&k0, &v0, &k1, &v1);
    order(&k2, &v2, &k3, &v3);
    order(&k0, &v0, &k2, &v2);
    order(&k1, &v1, &k3, &v3);
    order(&k1, &v1, &k2, &v2);
    if k0 < miss {
        st.q.node = v0;
        if k3 < miss {
            push_node(v3);
        }
        if k2 < miss {
            push_node(v2);
        }
        if k1 < miss {
            push_node(v1);
        }
        return VISIT_DESCEND;
    }
    return VISIT_POP;
}

// A leaf's `count` references from `first`, tested in order (paid for by the node's charge in
// bvh_query). A hit narrows `limit` (closest hit) or ends the query (a blocked shadow ray); an
// instance's reference enters its mesh (VISIT_DESCEND), the rest of the leaf stacked.
fn visit_leaf(first: u32, count: u32, any_hit: bool, ray: ptr<function, TreeRay>, limit: ptr<function, f32>, edge: f32) -> u32 {
    for (var i = first; i < first + count; i++) {
//#if REFS
        let r = bvh_refs[i];
//#else
        // Triangles alone are stored in the order the leaves name them (src/gpu/layout/pack.rs):
        // the reference is the index, and no load is needed.
        let r = i;
//#endif
//#if INSTANCES
        if st.q.inst != NO_INSTANCE {
            if visit_mesh_triangle(r, *ray, any_hit, limit, edge) {
                return VISIT_ANSWERED;
            }
            continue;
        }
        if (r >> REF_KIND_SHIFT) == (REF_INSTANCE >> REF_KIND_SHIFT) {
            enter_instance(r & REF_INDEX, i, first + count, ray);
            return VISIT_DESCEND;
        }
//#endif
        if visit_ref(r, *ray, any_hit, limit, edge) {
            return VISIT_ANSWERED;
        }
    }
    return VISIT_POP;
}

// Reference r of a leaf of the scene's tree, tested with the query's ray: true when it blocks
// a shadow ray; a closest hit's narrows `limit`.
fn visit_ref(r: u32, ray: TreeRay, any_hit: bool, limit: ptr<function, f32>, edge: f32) -> bool {
    let t = hit_ref(r, ray.o, st.q.d, ray.sh, *limit, edge);
    if t > 0.0 {
        if any_hit {
            if ref_blocks(r, t) {
                st.q.best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            consider_ref(t, r);
            *limit = tie_limit(st.q.best.t);
        }
    }
    return false;
}

//#if INSTANCES
// Triangle r of the mesh of the instance the traversal is in, tested in the mesh's space (the
// same t: the ray's direction is mapped, not normalised): as visit_ref.
fn visit_mesh_triangle(r: u32, ray: TreeRay, any_hit: bool, limit: ptr<function, f32>, edge: f32) -> bool {
    let inst = instances[st.q.inst];
    let tri = triangles[r];
    let t = hit_triangle(tri.v0, tri.v1, tri.v2, ray.o, ray.sh, *limit, edge);
    if t > 0.0 {
        if any_hit {
            if instance_blocks(inst, tri, t) {
                st.q.best.prim = PRIM_BLOCKED;
                return true;
            }
        } else {
            let v = inst.base + tri.object;
            consider(t, PRIM_INSTANCE, v, v);
            *limit = tie_limit(st.q.best.t);
        }
    }
    return false;
}

// Into the mesh of instance `index`, met at reference i of a leaf that ends before `end`: the
// rest of the leaf is stacked, then the mark of the way back out, and the traversal goes on at
// the root of the mesh's tree with the ray in the mesh's space.
fn enter_instance(index: u32, i: u32, end: u32, ray: ptr<function, TreeRay>) {
    if i + 1u < end {
        push_node(WIDE_LEAF | ((end - i - 2u) << 28u) | (i + 1u));
    }
    st.q.inst = index;
    push_node(MARK_EXIT | st.q.inst);
    let inst = instances[st.q.inst];
    *ray = tree_ray(to_mesh(inst, st.q.o), dir_to_mesh(inst, st.q.d));
    st.q.node = inst.root;
}
//#endif

// The next node, off the stack into st.q.node; false when the stack is empty (the query is
// answered). Out of an instance's mesh at its exit mark: back to the scene's space, and on
// with what was stacked before the mesh was entered.
fn pop_node(ray: ptr<function, TreeRay>) -> bool {
    if st.bsp == 0u {
        return false;
    }
    st.bsp -= 1u;
    st.q.node = st.bvh[st.bsp];
//#if INSTANCES
    if (st.q.node & 0xe0000000u) == MARK_EXIT {
        st.q.inst = NO_INSTANCE;
        *ray = tree_ray(st.q.o, st.q.d);
        if st.bsp == 0u {
            return false;
        }
        st.bsp -= 1u;
        st.q.node = st.bvh[st.bsp];
    }
//#endif
    return true;
}

fn push_node(e: u32) {
    if st.bsp < BVH_STACK {
        st.bvh[st.bsp] = e;
        st.bsp += 1u;
    } else {
        // The stack holds three entries per level of the tree: unreachable, reported if not.
        lost += 1u;
    }
}
//#endif
