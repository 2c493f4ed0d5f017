//! The "baked" shader variant: this scene's primitives, materials and lights written into the WGSL source
//! as constants, replacing the storage-buffer loops of intersect.wgsl. On lavapipe every storage
//! load is expensive and every loop iteration counts against llvmpipe's loop cap; unrolled code
//! with literal constants has neither. It costs a compile per scene, so it is for small scenes.
//!
//! Every f32 is written as `bitcast<f32>(0x...u)`: the exact bits of the packed value, so the
//! baked shader computes the same numbers as the storage-buffer one.

use std::fmt::Write;
use std::hash::{Hash, Hasher};

use crate::layout::Packed;

fn f(v: f32) -> String {
    format!("bitcast<f32>({:#010x}u)", v.to_bits())
}

fn v3(v: [f32; 3]) -> String {
    format!("vec3<f32>({}, {}, {})", f(v[0]), f(v[1]), f(v[2]))
}

/// A hash of everything the baked code depends on, for the pipeline cache key.
pub fn fingerprint(p: &Packed) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    bytemuck::cast_slice::<_, u8>(&p.spheres).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.planes).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.triangles).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.lights).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.materials).hash(&mut h);
    h.finish()
}

/// The WGSL of `closest_hit`, `occluded`, `surface` and `light_at` for this scene.
pub fn code(p: &Packed) -> String {
    let blocks = |material: u32| {
        p.materials
            .get(material as usize)
            .is_some_and(|m| m.shadow != 0)
    };
    let mut s = String::new();
    let w = &mut s;
    // The `let _ =` results of write! to a String cannot fail.
    let _ = writeln!(w, "fn closest_hit(o: vec3<f32>, d: vec3<f32>) -> Hit {{");
    let _ = writeln!(w, "    var best = Hit(T_INF, PRIM_NONE, 0u);");
    let _ = writeln!(w, "    var t = 0.0;");
    for (i, sp) in p.spheres.iter().enumerate() {
        let _ = writeln!(
            w,
            "    t = hit_sphere({}, {}, o, d, best.t);\n    if t > 0.0 {{ best = Hit(t, PRIM_SPHERE, {i}u); }}",
            v3(sp.center),
            f(sp.radius)
        );
    }
    for (i, pl) in p.planes.iter().enumerate() {
        let _ = writeln!(
            w,
            "    t = hit_plane({}, {}, o, d, best.t);\n    if t > 0.0 {{ best = Hit(t, PRIM_PLANE, {i}u); }}",
            v3(pl.point),
            v3(pl.normal)
        );
    }
    if !p.triangles.is_empty() {
        let _ = writeln!(w, "    let sh = make_shear(d);");
    }
    for (i, tr) in p.triangles.iter().enumerate() {
        let _ = writeln!(
            w,
            "    t = hit_triangle({}, {}, {}, o, sh, best.t);\n    if t > 0.0 {{ best = Hit(t, PRIM_TRIANGLE, {i}u); }}",
            v3(tr.v0),
            v3(tr.v1),
            v3(tr.v2)
        );
    }
    let _ = writeln!(w, "    return best;\n}}\n");

    let _ = writeln!(
        w,
        "fn occluded(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {{"
    );
    for sp in p.spheres.iter().filter(|x| blocks(x.material)) {
        let _ = writeln!(
            w,
            "    if hit_sphere({}, {}, o, d, t_max) > 0.0 {{ return true; }}",
            v3(sp.center),
            f(sp.radius)
        );
    }
    for pl in p.planes.iter().filter(|x| blocks(x.material)) {
        let _ = writeln!(
            w,
            "    if hit_plane({}, {}, o, d, t_max) > 0.0 {{ return true; }}",
            v3(pl.point),
            v3(pl.normal)
        );
    }
    let blocking: Vec<_> = p.triangles.iter().filter(|x| blocks(x.material)).collect();
    if !blocking.is_empty() {
        let _ = writeln!(w, "    let sh = make_shear(d);");
    }
    for tr in blocking {
        let _ = writeln!(
            w,
            "    if hit_triangle({}, {}, {}, o, sh, t_max) > 0.0 {{ return true; }}",
            v3(tr.v0),
            v3(tr.v1),
            v3(tr.v2)
        );
    }
    let _ = writeln!(w, "    return false;\n}}\n");

    let _ = writeln!(w, "fn surface(h: Hit, p: vec3<f32>) -> Surface {{");
    let _ = writeln!(w, "    switch h.prim {{");
    // One `case` of the outer switch per primitive kind present, one inner case per primitive.
    let kind_case = |w: &mut String, prim: &str, returns: Vec<String>| {
        if returns.is_empty() {
            return;
        }
        let _ = writeln!(w, "        case {prim}: {{\n            switch h.index {{");
        for (i, r) in returns.iter().enumerate() {
            let _ = writeln!(w, "                case {i}u: {{ return {r}; }}");
        }
        let _ = writeln!(
            w,
            "                default: {{}}\n            }}\n        }}"
        );
    };
    let spheres = p.spheres.iter().map(|sp| {
        format!(
            "Surface((p - {}) / {}, {}u)",
            v3(sp.center),
            f(sp.radius),
            sp.material
        )
    });
    kind_case(w, "PRIM_SPHERE", spheres.collect());
    let planes = p
        .planes
        .iter()
        .map(|pl| format!("Surface({}, {}u)", v3(pl.normal), pl.material));
    kind_case(w, "PRIM_PLANE", planes.collect());
    let triangles = p.triangles.iter().map(|tr| {
        format!(
            "Surface(decode_normal({}u), {}u)",
            tr.normal_oct, tr.material
        )
    });
    kind_case(w, "PRIM_TRIANGLE", triangles.collect());
    let _ = writeln!(w, "        default: {{}}\n    }}");
    let _ = writeln!(w, "    return Surface(vec3<f32>(0.0, 0.0, 1.0), 0u);\n}}\n");

    let _ = writeln!(w, "fn material_at(i: u32) -> Material {{\n    switch i {{");
    for (i, m) in p.materials.iter().enumerate() {
        let _ = writeln!(
            w,
            "        case {i}u: {{ return Material({}, {}u, {}, {}, {}, {}, {}, {}, {}u, {}u, 0u, 0u); }}",
            v3(m.color),
            m.kind,
            v3(m.tint),
            f(m.ior),
            f(m.ambient),
            f(m.diffuse),
            f(m.specular),
            f(m.shininess),
            m.shadow,
            m.fresnel
        );
    }
    let _ = writeln!(
        w,
        "        default: {{ return Material(vec3<f32>(0.0), 0u, vec3<f32>(0.0), 1.0, 0.0, 0.0, 0.0, 0.0, 0u, 0u, 0u, 0u); }}\n    }}\n}}\n"
    );
    if !p.lights.is_empty() {
        let _ = writeln!(w, "fn light_at(i: u32) -> Light {{\n    switch i {{");
        for (i, l) in p.lights.iter().enumerate() {
            let _ = writeln!(
                w,
                "        case {i}u: {{ return Light({}, 0u, {}, 0u); }}",
                v3(l.position),
                v3(l.radiance)
            );
        }
        let _ = writeln!(
            w,
            "        default: {{ return Light(vec3<f32>(0.0), 0u, vec3<f32>(0.0), 0u); }}\n    }}\n}}"
        );
    }
    s
}
