// The infinite plane (struct Plane), one kind's snippet (sphere.wgsl says what the functions
// are): always in a flat loop, never in a tree.

fn plane_hit(r: Plane, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
    return hit_plane(r.point, r.normal, o, d, t_max);
}

fn plane_normal(r: Plane, p: vec3<f32>) -> vec3<f32> {
    return r.normal;
}

// Flat: a shadow ray leaving the point it holds passes it (leaves, ties.wgsl).
fn plane_passes(r: Plane, t: f32) -> bool {
    return leaves(r.normal, t);
}
