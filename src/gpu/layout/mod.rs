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
pub use pack::{MARK_EXIT, NO_MATERIAL, Packed, REF_INSTANCE, REF_SPHERE, kind, pack, pack_tree};
pub use structs::*;
pub use wgsl::{GpuStruct, check_module};
pub use wide::{BvhNode, WIDE_LEAF, collapse};

use super::plan::Resume;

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
        ("RQ_MESH", crate::gpu::accel::KIND_MESH),
        ("RQ_SPHERES", crate::gpu::accel::KIND_SPHERES),
        ("RQ_TRIANGLES", crate::gpu::accel::KIND_TRIANGLES),
        ("RQ_NOTHING", crate::gpu::accel::KIND_NOTHING),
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
    ] {
        s.push_str(&format!("const {name}: f32 = {:?};\n", value as f32));
    }
    s
}
