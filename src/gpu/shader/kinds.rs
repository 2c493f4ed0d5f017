//! The WGSL that follows from the primitive table ([`Primitive::ALL`]): each kind's `Hit::prim`
//! constant, its flat loop, its case of `surface`, and the dispatch of a tree reference to its
//! kind (BVH leaves and ray-query candidates). A kind itself is one snippet,
//! shaders/kinds/NAME.wgsl, with the fixed interface [`Primitive::snippet`] documents; this
//! file writes the code around it, for the kinds a variant has.

use std::fmt::Write;

use super::ShaderKey;
use crate::gpu::primitive::{PRIM_BLOCKED, PRIM_INSTANCE, Primitive, REF_KIND_SHIFT};

/// `const PRIM_NAME: u32 = N;` for every kind, and the two other `Hit::prim` values
/// (composed at `//#insert kinds`).
pub fn constants() -> String {
    let mut s = String::new();
    let _ = writeln!(s, "const PRIM_BLOCKED: u32 = {PRIM_BLOCKED}u;");
    let _ = writeln!(s, "const PRIM_INSTANCE: u32 = {PRIM_INSTANCE}u;");
    for k in Primitive::ALL {
        let _ = writeln!(
            s,
            "const PRIM_{}: u32 = {}u;",
            k.name().to_uppercase(),
            k.prim()
        );
    }
    let _ = writeln!(s, "const REF_KIND_SHIFT: u32 = {REF_KIND_SHIFT}u;");
    let _ = writeln!(
        s,
        "const REF_INDEX: u32 = {:#x}u;",
        (1u32 << REF_KIND_SHIFT) - 1
    );
    s
}

/// The kinds of `key`.
fn kinds(key: &ShaderKey) -> impl Iterator<Item = Primitive> + '_ {
    Primitive::ALL.into_iter().filter(|&k| key.has(k))
}

/// `query_flat`, which runs the query through the flat loop of each kind in table order (the
/// query's cursor counts over all of them), and the loops (composed at `//#insert flat`).
pub fn flat_loops(key: &ShaderKey) -> String {
    let mut s = String::from(
        "// Advances the query through the flat loop of each kind, in order; QUERY_ON once all are\n\
         // done.\nfn query_flat(any_hit: bool) -> u32 {\n    var part = QUERY_ON;\n",
    );
    for k in Primitive::ALL.into_iter().filter(|&k| key.flat_loop(k)) {
        let _ = writeln!(
            s,
            "    part = query_{b}(any_hit);\n    if part != QUERY_ON {{\n        return part;\n    }}",
            b = k.buffer()
        );
    }
    s.push_str("    return part;\n}\n");
    // Where each kind's part of the cursor begins: the counts of the kinds before it (zero
    // where the variant lacks a kind).
    let mut before: Vec<String> = Vec::new();
    for k in Primitive::ALL {
        if key.flat_loop(k) {
            flat_loop(&mut s, k, &before);
        }
        before.push(format!("params.{}", k.count_param()));
    }
    s
}

/// The flat loop of kind `k`, whose part of the query's cursor comes after `before`.
fn flat_loop(s: &mut String, k: Primitive, before: &[String]) {
    let n = k.name();
    let start = if before.is_empty() {
        "0u".to_string()
    } else {
        before.join(" + ")
    };
    let _ = write!(
        s,
        "
fn query_{b}(any_hit: bool) -> u32 {{
    let sh = make_shear(st.q.d);
    let before = {start};
    let end = before + params.{count};
    for (; st.q.cursor < end; st.q.cursor++) {{
        if !charge(1u) {{
            return QUERY_SUSPENDED;
        }}
        prims += 1u;
        let i = st.q.cursor - before;
        let r = {b}[i];
        if any_hit {{
            if materials[r.material].shadow != 0u {{
                let t = {n}_hit(r, st.q.o, st.q.d, sh, st.q.best.t, 0.0);
                if t > 0.0 && !{n}_passes(r, t) {{
                    st.q.best.prim = PRIM_BLOCKED;
                    return QUERY_ANSWERED;
                }}
            }}
        }} else {{
            let t = {n}_hit(r, st.q.o, st.q.d, sh, tie_limit(st.q.best.t), TIE);
            if t > 0.0 {{
                consider(t, PRIM_{N}, i, r.object);
            }}
        }}
    }}
    return QUERY_ON;
}}
",
        count = k.count_param(),
        b = k.buffer(),
        N = n.to_uppercase()
    );
}

/// The cases of `surface(h, p)` for the kinds of `key` (composed at `//#insert surfaces`).
pub fn surfaces(key: &ShaderKey) -> String {
    let mut s = String::new();
    for k in kinds(key) {
        let n = k.name();
        let _ = writeln!(
            s,
            "    if h.prim == PRIM_{N} {{\n        let r = {b}[h.index];\n        return Surface({n}_normal(r, p), r.material);\n    }}",
            N = n.to_uppercase(),
            b = k.buffer()
        );
    }
    s
}

/// A function of a tree reference `r` that dispatches on its kind field: for each tree kind
/// of `key` the statement `body(kind)` (which reads the record `rec`, the kind's record of
/// index `r & REF_INDEX`), the last one unconditional; `none` where the variant has no tree
/// kind.
fn dispatch(
    s: &mut String,
    key: &ShaderKey,
    signature: &str,
    body: impl Fn(Primitive) -> String,
    none: &str,
) {
    let tree: Vec<Primitive> = kinds(key).filter(|k| k.ref_code().is_some()).collect();
    let _ = writeln!(s, "fn {signature} {{");
    for (j, &k) in tree.iter().enumerate() {
        let load = format!("let rec = {}[r & REF_INDEX];", k.buffer());
        if j + 1 == tree.len() {
            let _ = writeln!(s, "    {load}\n    {}", body(k));
        } else {
            let code = k.ref_code().unwrap_or(0);
            let _ = writeln!(
                s,
                "    if (r >> REF_KIND_SHIFT) == {code}u {{\n        {load}\n        {}\n    }}",
                body(k)
            );
        }
    }
    if tree.is_empty() {
        let _ = writeln!(s, "    {none}");
    }
    s.push_str("}\n\n");
}

/// The functions of a tree reference (composed at `//#insert refs`): its test, object,
/// material, `Hit::prim` and whether a shadow ray passes it.
pub fn refs(key: &ShaderKey) -> String {
    let mut s = String::new();
    dispatch(
        &mut s,
        key,
        "hit_ref(r: u32, o: vec3<f32>, d: vec3<f32>, sh: Shear, t_max: f32, edge: f32) -> f32",
        |k| format!("return {}_hit(rec, o, d, sh, t_max, edge);", k.name()),
        "return -1.0;",
    );
    dispatch(
        &mut s,
        key,
        "ref_object(r: u32) -> u32",
        |_| "return rec.object;".into(),
        "return NO_OBJECT;",
    );
    dispatch(
        &mut s,
        key,
        "ref_material(r: u32) -> u32",
        |_| "return rec.material;".into(),
        "return 0u;",
    );
    dispatch(
        &mut s,
        key,
        "ref_passes(r: u32, t: f32) -> bool",
        |k| format!("return {}_passes(rec, t);", k.name()),
        "return false;",
    );
    // The kind alone: no record to load.
    let tree: Vec<Primitive> = kinds(key).filter(|k| k.ref_code().is_some()).collect();
    let _ = writeln!(s, "fn ref_prim(r: u32) -> u32 {{");
    for &k in &tree {
        let _ = writeln!(
            s,
            "    if (r >> REF_KIND_SHIFT) == {}u {{\n        return PRIM_{};\n    }}",
            k.ref_code().unwrap_or(0),
            k.name().to_uppercase()
        );
    }
    s.push_str("    return PRIM_NONE;\n}\n");
    s
}
