//! The "baked" shader variant: this scene's primitives, materials and lights written into the WGSL source
//! as constants, replacing the storage-buffer loops of intersect.wgsl. On lavapipe every storage
//! load is expensive and every loop iteration counts against llvmpipe's loop cap; unrolled code
//! with literal constants has neither. It costs a compile per scene, so it is for small scenes.
//!
//! Every f32 is written as `bitcast<f32>(0x...u)`: the exact bits of the packed value, so the
//! baked shader computes the same numbers as the storage-buffer one.

use std::fmt::Write;
use std::hash::{Hash, Hasher};

use super::primitive::{self, Primitive};
use crate::gpu::layout::wgsl::WgslValue;
use crate::gpu::layout::{GpuStruct, Material, Packed};

fn v3(v: [f32; 3]) -> String {
    v.literal()
}

/// A hash of everything the baked code depends on, for the pipeline cache key.
pub fn fingerprint(p: &Packed) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for k in Primitive::ALL {
        k.bytes(p).hash(&mut h);
    }
    bytemuck::cast_slice::<_, u8>(&p.smooth).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.lights).hash(&mut h);
    bytemuck::cast_slice::<_, u8>(&p.materials).hash(&mut h);
    h.finish()
}

/// The WGSL of `closest_hit`, `occluded`, `surface`, `material_at` and `light_at` for this
/// scene.
pub fn code(p: &Packed) -> String {
    let mut s = String::new();
    // What one query tests, for the work counters of bench.
    let blocking: usize = Primitive::ALL
        .iter()
        .map(|&k| k.materials(p).into_iter().filter(|&m| blocks(p, m)).count())
        .sum();
    // The `let _ =` results of write! to a String cannot fail.
    let _ = writeln!(
        s,
        "const BAKED_TESTS: u32 = {}u;\nconst BAKED_SHADOW_TESTS: u32 = {blocking}u;",
        primitive::total(p)
    );
    closest_hit(&mut s, p);
    occluded(&mut s, p);
    surface(&mut s, p);
    shading(&mut s, p);
    tables(&mut s, p);
    s
}

/// Whether objects of `material` block shadow rays.
fn blocks(p: &Packed, material: u32) -> bool {
    p.materials
        .get(material as usize)
        .is_some_and(|m| m.shadow != 0)
}

/// `closest_hit`: every primitive tested in straight-line code, through its kind's snippet
/// (`NAME_hit` of shaders/kinds/) with its record written in.
fn closest_hit(w: &mut String, p: &Packed) {
    // It leaves its answer in st.q.best and st.q.tie_prim (consider, in ties.wgsl).
    let _ = writeln!(w, "fn closest_hit(o: vec3<f32>, d: vec3<f32>) {{");
    let _ = writeln!(w, "    var t = 0.0;");
    if primitive::total(p) > 0 {
        let _ = writeln!(w, "    let sh = make_shear(d);");
    }
    for k in Primitive::ALL {
        for (i, (record, object, _)) in k.literals(p).iter().enumerate() {
            let _ = writeln!(
                w,
                "    t = {n}_hit({record}, o, d, sh, tie_limit(st.q.best.t), TIE);\n    if t > 0.0 {{ consider(t, PRIM_{N}, {i}u, {object}u); }}",
                n = k.name(),
                N = k.name().to_uppercase()
            );
        }
    }
    let _ = writeln!(w, "}}\n");
}

/// `occluded`: the shadow-blocking primitives tested in straight-line code.
fn occluded(w: &mut String, p: &Packed) {
    // No early return: drivers lower each `return` inside an `if` into one more level of
    // nesting for the rest of the function, and llvmpipe ignores nesting past 80 levels.
    let _ = writeln!(
        w,
        "fn occluded(o: vec3<f32>, d: vec3<f32>, t_max: f32) -> bool {{\n    var blocked = false;"
    );
    let blocking: Vec<(Primitive, String)> = Primitive::ALL
        .into_iter()
        .flat_map(|k| {
            (k.literals(p).into_iter())
                .filter(|&(_, _, m)| blocks(p, m))
                .map(move |(record, _, _)| (k, record))
        })
        .collect();
    if !blocking.is_empty() {
        let _ = writeln!(w, "    let sh = make_shear(d);");
    }
    for (k, record) in blocking {
        let _ = writeln!(
            w,
            "    if !blocked {{ let r = {record}; let t = {n}_hit(r, o, d, sh, t_max, 0.0); blocked = t > 0.0 && !{n}_passes(r, t); }}",
            n = k.name()
        );
    }
    let _ = writeln!(w, "    return blocked;\n}}\n");
}

/// `surface`: the normal and material of a hit primitive.
fn surface(w: &mut String, p: &Packed) {
    // Which primitive, material or light an index names is chosen by a balanced tree of
    // `if`s, log2(n) deep: a `switch` becomes a chain of nested `if`s in the driver (llvmpipe
    // ignored everything past 80 levels: lights past the 80th, materials past the 79th).
    let _ = writeln!(w, "fn surface(h: Hit, p: vec3<f32>) -> Surface {{");
    for k in Primitive::ALL {
        let returns: Vec<String> = (k.literals(p).into_iter())
            .map(|(record, _, material)| {
                format!(
                    "return Surface({}_normal({record}, p), {material}u);",
                    k.name()
                )
            })
            .collect();
        if returns.is_empty() {
            continue;
        }
        let _ = writeln!(w, "    if h.prim == PRIM_{} {{", k.name().to_uppercase());
        if_tree(w, "h.index", &returns, 2);
        let _ = writeln!(w, "    }}");
    }
    let _ = writeln!(w, "    return Surface(vec3<f32>(0.0, 0.0, 1.0), 0u);\n}}\n");
}

/// `shading_at` (scenes with smooth triangles only): the shading normal of a hit, each smooth
/// triangle's vertex normals written in (as `shading_at` of smooth.wgsl reads them).
fn shading(w: &mut String, p: &Packed) {
    if p.smooth.is_empty() {
        return;
    }
    let _ = writeln!(
        w,
        "fn shading_at(h: Hit, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {{\n    if h.prim != PRIM_TRIANGLE {{\n        return n;\n    }}"
    );
    let triangles: Vec<String> = p
        .triangles
        .iter()
        .zip(&p.smooth)
        .map(|(tr, c)| {
            let o = tr.normal_oct;
            if c.n0 == o && c.n1 == o && c.n2 == o {
                "return n;".to_string()
            } else {
                format!(
                    "return smooth_normal(p, {}, {}, {}, {}u, {}u, {}u, n, decode_normal({o}u));",
                    v3(tr.v0),
                    v3(tr.v1),
                    v3(tr.v2),
                    c.n0,
                    c.n1,
                    c.n2
                )
            }
        })
        .collect();
    if_tree(w, "h.index", &triangles, 1);
    let _ = writeln!(w, "    return n;\n}}\n");
}

/// `material_at` and `light_at`: the materials and lights chosen by index.
fn tables(w: &mut String, p: &Packed) {
    let materials: Vec<String> = p
        .materials
        .iter()
        .map(|m| format!("return {};", m.literal()))
        .collect();
    let _ = writeln!(w, "fn material_at(i: u32) -> Material {{");
    if_tree(w, "i", &materials, 1);
    // Never reached for a valid index (every material index is below the count).
    let none = Material {
        ior: 1.0,
        ..Material::default()
    };
    let _ = writeln!(w, "    return {};\n}}\n", none.literal());
    if !p.lights.is_empty() {
        let lights: Vec<String> = p
            .lights
            .iter()
            .map(|l| format!("return {};", l.literal()))
            .collect();
        let _ = writeln!(w, "fn light_at(i: u32) -> Light {{");
        if_tree(w, "i", &lights, 1);
        let none = crate::gpu::layout::Light::default();
        let _ = writeln!(w, "    return {};\n}}", none.literal());
    }
}

/// Writes the statement `leaves[i]` for the value of `index`, chosen by a balanced tree of
/// `if`s over 0..leaves.len(); an index past the end runs none of them.
fn if_tree(w: &mut String, index: &str, leaves: &[String], indent: usize) {
    fn node(w: &mut String, index: &str, leaves: &[String], lo: usize, hi: usize, depth: usize) {
        let pad = "    ".repeat(depth);
        if hi - lo == 1 {
            let _ = writeln!(w, "{pad}{}", leaves[lo]);
            return;
        }
        let mid = lo + (hi - lo) / 2;
        let _ = writeln!(w, "{pad}if {index} < {mid}u {{");
        node(w, index, leaves, lo, mid, depth + 1);
        let _ = writeln!(w, "{pad}}} else {{");
        node(w, index, leaves, mid, hi, depth + 1);
        let _ = writeln!(w, "{pad}}}");
    }
    if leaves.is_empty() {
        return;
    }
    let pad = "    ".repeat(indent);
    // The last leaf answers only its own index, so that an index past the end runs none.
    let _ = writeln!(w, "{pad}if {index} < {}u {{", leaves.len());
    node(w, index, leaves, 0, leaves.len(), indent + 1);
    let _ = writeln!(w, "{pad}}}");
}
