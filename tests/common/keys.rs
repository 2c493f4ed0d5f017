//! Every shader key the host can produce, for the tests that validate every variant (naga,
//! the loop budget's charges, composition): test support, kept out of the library.

use whitted::gpu::ShaderKey;
use whitted::gpu::primitive::Primitive;

/// Every key the host can produce, up to the stack size (which only changes a constant):
/// for validating all variants in tests.
pub fn all_keys(stack_sizes: &[u32]) -> Vec<ShaderKey> {
    let mut keys = Vec::new();
    // The low bits choose the primitive kinds (bit i: Primitive::ALL[i]), the next four
    // lights, secondary rays, refraction and fresnel.
    let n = Primitive::ALL.len() as u32;
    for bits in 0u32..(1 << (n + 4)) {
        let b = |i: u32| bits & (1 << i) != 0;
        let (lights, secondary, refractive, fresnel) = (b(n), b(n + 1), b(n + 2), b(n + 3));
        // refractive needs secondary, fresnel needs refractive: skip impossible keys.
        if (refractive && !secondary) || (fresnel && !refractive) {
            continue;
        }
        for &stack_size in stack_sizes {
            if !fresnel && stack_size != 1 {
                continue;
            }
            let none = ShaderKey {
                lights,
                secondary,
                refractive,
                fresnel,
                stack_size,
                ..ShaderKey::default()
            };
            let key = (Primitive::ALL.iter().enumerate())
                .fold(none, |key, (i, &k)| key.with(k, b(i as u32)));
            keys.push(key);
        }
    }
    let last = *keys.last().expect("at least one key");
    let features = feature_walk(last);
    let full = ShaderKey {
        // (the walk ends with the points, which the tree walk adds once.)
        points: false,
        ..*features.last().expect("at least one key")
    };
    keys.extend(features);
    keys.extend(tree_walk(full));
    // Every key again as the resumable variant.
    let resumable: Vec<ShaderKey> = keys
        .iter()
        .map(|k| ShaderKey {
            resumable: true,
            ..*k
        })
        .collect();
    keys.extend(resumable);
    keys
}

/// From the fullest key of the grid: the checker, the naive numerics, the BVH, smooth
/// shading, restarts and one query call site, each switched on in turn (each key pushed
/// is the one before with one more change).
fn feature_walk(last: ShaderKey) -> Vec<ShaderKey> {
    let mut keys = Vec::new();
    // The naive variants on the fullest key, which has the checker.
    let mut full = last;
    full.checker = true;
    keys.push(full);
    full.naive_sphere = true;
    keys.push(full);
    full.fixed_offset = Some(1e-4f32.to_bits());
    keys.push(full);
    full.bvh = Some(24);
    keys.push(full);
    // The tree holds every sphere and triangle: only the planes' flat loop (and without it,
    // as the generic variant of a scene without a tree, in the keys that follow).
    keys.push(ShaderKey {
        tree_only: true,
        ..full
    });
    full = full.with(Primitive::Sphere, false);
    keys.push(full);
    // Smooth shading, with and without the BVH, with spheres, and with no secondary rays.
    full.smooth = true;
    keys.push(full);
    full.bvh = None;
    keys.push(full);
    full = full.with(Primitive::Sphere, true);
    keys.push(full);
    (
        full.secondary,
        full.refractive,
        full.fresnel,
        full.stack_size,
    ) = (false, false, false, 1);
    keys.push(full);
    full.lights = false;
    keys.push(full);
    // The variant without records that restarts suspended pixels.
    full.restart = true;
    keys.push(full);
    full.bvh = Some(24);
    keys.push(full);
    // One query call site, with and without the BVH, lights and secondary rays.
    full.one_query = true;
    full.lights = true;
    keys.push(full);
    keys.push(ShaderKey {
        tree_only: true,
        ..full
    });
    full.bvh = None;
    keys.push(full);
    (
        full.secondary,
        full.refractive,
        full.fresnel,
        full.stack_size,
    ) = (true, true, true, 65);
    keys.push(full);
    // Adaptive supersampling's points.
    full.points = true;
    keys.push(full);
    keys
}

/// From the last key of [`feature_walk`]: instanced meshes and the hardware
/// traversal, with and without each primitive kind, smooth shading, lights and secondary
/// rays.
fn tree_walk(full: ShaderKey) -> Vec<ShaderKey> {
    let mut keys = Vec::new();
    // Instances: with and without spheres, smooth, lights and secondary rays.
    let mut inst = full;
    inst.instances = true;
    inst.bvh = Some(24);
    // A scene with instances always has a tree, which holds every sphere and triangle.
    inst.tree_only = true;
    inst.one_query = false;
    keys.push(inst);
    inst = inst.with(Primitive::Sphere, false);
    inst.smooth = true;
    keys.push(inst);
    inst.lights = false;
    (
        inst.secondary,
        inst.refractive,
        inst.fresnel,
        inst.stack_size,
    ) = (false, false, false, 1);
    keys.push(inst);
    inst.one_query = true;
    inst.lights = true;
    inst = inst.with(Primitive::Sphere, true);
    keys.push(inst);
    // The hardware traversal: with and without instances, spheres, planes, smooth,
    // lights and secondary rays.
    let mut rq = inst.with_ray_query();
    keys.push(rq);
    rq.instances = false;
    keys.push(rq);
    rq = rq
        .with(Primitive::Sphere, false)
        .with(Primitive::Plane, false);
    keys.push(rq);
    rq.instances = true;
    rq.smooth = false;
    rq.lights = false;
    keys.push(rq);
    rq = rq.with(Primitive::Sphere, true);
    rq.lights = true;
    (rq.secondary, rq.refractive, rq.fresnel, rq.stack_size) = (true, true, true, 65);
    keys.push(rq);
    // Spheres alone, and planes alone (the top level then names nothing).
    rq.instances = false;
    rq = rq.with(Primitive::Triangle, false);
    keys.push(rq);
    rq = rq
        .with(Primitive::Sphere, false)
        .with(Primitive::Plane, true);
    keys.push(rq);
    rq.points = true;
    keys.push(rq);
    keys
}
