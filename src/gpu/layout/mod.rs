//! The GPU's bytes: the structs shared with the shaders, each described once (`structs.rs`,
//! from which their WGSL declarations follow, checked against naga's layout by
//! [`check_module`]), and [`fn@pack`], which turns a [`crate::Scene`] into them.
//!
//! Positions are moved in f64 to the scene's own origin ([`crate::rules::origin`]) before they
//! are rounded to f32: a scene far from the world's origin keeps the precision of one near it,
//! and the camera, which does not choose the origin, travels in the uniform `Params` only.

mod normal;
mod pack;
mod structs;
pub mod wgsl;
mod wide;

pub use normal::{decode_normal, encode_normal};
pub use pack::{
    MARK_EXIT, NO_MATERIAL, Packed, REF_INSTANCE, REF_KIND_BITS, REF_KIND_SHIFT, REF_SPHERE, kind,
    pack, pack_at, pack_tree, reference,
};
pub use structs::*;
pub use wgsl::GpuStruct;
pub use wide::{BvhNode, WIDE_LEAF, collapse};

/// How a dispatch begins each pixel of its tile (`Params::resume`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Resume {
    /// Every pixel at its first sample.
    None = 0,
    /// The suspended pixels from their resume records.
    Record = 1,
    /// The suspended pixels at their sample in progress (the dispatch before had no records).
    Restart = 2,
}

/// The kind of a top-level entry of the ray queries' structure, in its custom data (RQ_MESH
/// and RQ_NOTHING in the shader): an instance's mesh (the entry's index is the instance's; the
/// instance's reference code), or nothing (no reference code). An entry of the scene's own
/// primitives of one kind holds the kind's reference code (`Primitive::ref_code`)
/// (the candidate's primitive index is theirs).
pub const KIND_MESH: u32 = REF_INSTANCE >> REF_KIND_SHIFT;
/// See [`KIND_MESH`].
pub const KIND_NOTHING: u32 = 1 << REF_KIND_BITS;

/// The structs and constants the shaders share with the host, as WGSL (composed into
/// shaders/types.wgsl at `//#insert structs`).
pub fn wgsl() -> String {
    let constants = [
        ("WIDE_LEAF", WIDE_LEAF),
        ("REF_SPHERE", REF_SPHERE),
        ("REF_INSTANCE", REF_INSTANCE),
        ("MARK_EXIT", MARK_EXIT),
        ("NO_MATERIAL", NO_MATERIAL),
        ("KIND_DIFFUSE", kind::DIFFUSE),
        ("KIND_MIRROR", kind::MIRROR),
        ("KIND_REFRACTIVE", kind::REFRACTIVE),
        ("RESUME_NONE", Resume::None as u32),
        ("RESUME_RECORD", Resume::Record as u32),
        ("RESUME_RESTART", Resume::Restart as u32),
        ("RQ_MESH", KIND_MESH),
        ("RQ_NOTHING", KIND_NOTHING),
    ];
    let mut s = declarations();
    for (name, value) in constants {
        s.push_str(&format!("const {name}: u32 = {value:#x}u;\n"));
    }
    // The rules' constants (src/rules.rs), each a power of two, so exact in f32 and in this
    // decimal form: the tie rule's tolerance, how much further a tied hit's rays leave, the
    // ray offset's, how far above its surface a secondary ray from a smooth triangle is
    // kept, and below which cosine a light counts as on the surface.
    for (name, value) in [
        ("TIE", crate::rules::TIE),
        ("TIE_LEAVE", crate::rules::TIE_LEAVE),
        ("OFFSET_INT_SCALE", crate::rules::OFFSET_INT_SCALE),
        ("OFFSET_ORIGIN", crate::rules::OFFSET_ORIGIN),
        ("OFFSET_FLOAT_SCALE", crate::rules::OFFSET_FLOAT_SCALE),
        ("BEND", crate::rules::BEND),
        ("GRAZING", crate::rules::GRAZING),
        ("CHECKER_INSET", crate::scene::CHECKER_INSET),
        ("CHECKER_SNAP", crate::scene::CHECKER_SNAP),
        ("CHECKER_SNAP_MAX", crate::scene::CHECKER_SNAP_MAX),
    ] {
        s.push_str(&format!("const {name}: f32 = {:?};\n", value as f32));
    }
    s
}

/// Checks that every shared struct has, in naga's layout of `module` (a composed shader), the
/// Rust struct's size and its members' names and offsets in order; the error names the first
/// struct and member that differ.
pub fn check_module(module: &naga::Module) -> Result<(), String> {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| format!("naga could not lay the shader out: {e}"))?;
    for (name, size, members) in structs::layouts() {
        let Some((handle, ty)) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
        else {
            return Err(format!("the shader declares no struct {name}"));
        };
        let naga::TypeInner::Struct { members: wgsl, .. } = &ty.inner else {
            return Err(format!("{name} is not a struct in the shader"));
        };
        let wgsl: Vec<(String, usize)> = wgsl
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        let rust: Vec<(String, usize)> = members
            .iter()
            .map(|m| (m.name.to_string(), m.offset))
            .collect();
        if let Some((r, w)) = rust.iter().zip(&wgsl).find(|(r, w)| r != w) {
            return Err(format!(
                "struct {name}: Rust has `{}` at byte {}, the shader `{}` at byte {}",
                r.0, r.1, w.0, w.1
            ));
        }
        let wgsl_size = layouter[handle].size as usize;
        if rust.len() != wgsl.len() || size != wgsl_size {
            return Err(format!(
                "struct {name}: Rust has {} members in {size} bytes, the shader {} in {wgsl_size}",
                rust.len(),
                wgsl.len()
            ));
        }
    }
    Ok(())
}
