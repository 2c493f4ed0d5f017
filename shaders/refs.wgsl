// The references of the trees both traversals use (the BVH's leaves, or the primitives of the
// ray queries' structure): REF_SPHERE | a sphere's index, or a triangle's index; their tests,
// objects, materials, and what a hit on one means to a closest-hit or a shadow query.

//#if TREE
// Tests one reference: returns its distance (or -1).
fn hit_ref(r: u32, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        let s = spheres[r & ~REF_SPHERE];
        return hit_sphere(s.center, s.radius, o, d, t_max);
    }
//#endif
//#if TRIANGLES
    let tri = triangles[r];
    return hit_triangle(tri.v0, tri.v1, tri.v2, o, sh, t_max, edge);
//#else
    return -1.0;
//#endif
}

// The object index of a reference, which decides ties.
fn ref_object(r: u32) -> u32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return spheres[r & ~REF_SPHERE].object;
    }
//#endif
//#if TRIANGLES
    return triangles[r].object;
//#else
    return NO_OBJECT;
//#endif
}

// Whether a shadow ray that meets reference r at t leaves it (leaves): triangles only.
fn ref_leaves(r: u32, t: f32) -> bool {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return false;
    }
//#endif
//#if TRIANGLES
    return leaves(decode_normal(triangles[r].normal_oct), t);
//#else
    return false;
//#endif
}

fn ref_material(r: u32) -> u32 {
//#if SPHERES
    if (r & REF_SPHERE) != 0u {
        return spheres[r & ~REF_SPHERE].material;
    }
//#endif
//#if TRIANGLES
    return triangles[r].material;
//#else
    return 0u;
//#endif
}

// A closest-hit query's hit at t of reference r (consider, with its kind and index).
fn consider_ref(t: f32, r: u32) {
    var prim = PRIM_TRIANGLE;
    var index = r;
    if (r & REF_SPHERE) != 0u {
        prim = PRIM_SPHERE;
        index = r & ~REF_SPHERE;
    }
    consider(t, prim, index, ref_object(r));
}

// Whether reference r, met at t by a shadow ray, blocks it (its material casts shadows and
// the ray does not leave it: leaves).
fn ref_blocks(r: u32, t: f32) -> bool {
    return materials[ref_material(r)].shadow != 0u && !ref_leaves(r, t);
}
//#endif
