// The triangle (struct Triangle, flat or smooth), one kind's snippet (sphere.wgsl says what the
// functions are): the watertight test with the ray's shear, within `edge` of its edges.

fn triangle_hit(r: Triangle, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
    return hit_triangle(r.v0, r.v1, r.v2, o, sh, t_max, edge);
}

fn triangle_normal(r: Triangle, p: vec3<f32>) -> vec3<f32> {
    return decode_normal(r.normal_oct);
}

// Flat: a shadow ray leaving the point it holds passes it (leaves, ties.wgsl).
fn triangle_passes(r: Triangle, t: f32) -> bool {
    return leaves(decode_normal(r.normal_oct), t);
}
