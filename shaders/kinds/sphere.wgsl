// The sphere (struct Sphere), one kind's snippet: its hit test, its outward normal and whether
// a shadow ray passes it (src/gpu/primitive.rs lists the interface; the flat loop, the tree's
// references, the ray-query candidates and the baked code are generated from it).

fn sphere_hit(r: Sphere, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32 {
    return hit_sphere(r.center, r.radius, o, d, t_max);
}

fn sphere_normal(r: Sphere, p: vec3<f32>) -> vec3<f32> {
    return (p - r.center) / r.radius;
}

// A solid: a shadow ray that meets it is blocked.
fn sphere_passes(r: Sphere, t: f32) -> bool {
    return false;
}
