//! The trace shader's resource bindings, in one table: from it follow both the WGSL
//! declarations (composed into shaders/bindings.wgsl at `//#insert bindings`) and the entries
//! of the host's bind groups, so the two cannot disagree on a number or on which bindings a
//! variant has.

use std::borrow::Cow;

use super::ShaderKey;
use super::primitive::Primitive;

/// What a binding of the trace shader holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Resource {
    /// The dispatch's [`super::layout::Params`], in a read-only storage buffer rather than a
    /// uniform buffer: Mesa 22.3's lavapipe inlines a uniform buffer's values into the shader
    /// and compiles it again at every dispatch (`update_inline_shader_state`, no cache of the
    /// variants but the disk cache; the cost per dispatch is in docs/speed-and-parity.md,
    /// "Start-up and the two Mesa drivers"). Loads at a constant index are one load for all
    /// lanes on llvmpipe either way.
    Params,
    /// The materials.
    Materials,
    /// The lights.
    Lights,
    /// The primitives of one kind ([`Primitive`]).
    Primitives(Primitive),
    /// One [`super::layout::PixelOut`] per pixel of the tile.
    Output,
    /// The nodes of the 4-wide BVH.
    BvhNodes,
    /// The BVH's leaf references (needed only with spheres in the tree).
    BvhRefs,
    /// One resume record per pixel of the tile.
    Resume,
    /// The triangles' vertex normals (scenes with smooth triangles).
    SmoothNormals,
    /// The instances (scenes with instanced meshes).
    Instances,
    /// The top-level acceleration structure (the hardware traversal).
    Tlas,
    /// The lattice points of an adaptive render's refining pass ([`crate::adaptive`]).
    Points,
}

/// One binding of group 0.
#[derive(Clone, Debug)]
pub struct Binding {
    /// Its `@binding` number.
    pub number: u32,
    /// What it holds.
    pub resource: Resource,
    /// Its WGSL declaration after `@group(0) @binding(N) `.
    pub wgsl: Cow<'static, str>,
    /// A comment written above it in the WGSL.
    pub doc: &'static str,
}

/// Every binding of the trace shader but the primitives' (one per kind, from the kind
/// table: [`trace`]).
const FIXED: [Binding; 11] = [
    Binding {
        number: 0,
        resource: Resource::Params,
        wgsl: Cow::Borrowed("var<storage, read> params: Params;"),
        doc: "",
    },
    Binding {
        number: 1,
        resource: Resource::Materials,
        wgsl: Cow::Borrowed("var<storage, read> materials: array<Material>;"),
        doc: "",
    },
    Binding {
        number: 2,
        resource: Resource::Lights,
        wgsl: Cow::Borrowed("var<storage, read> lights: array<Light>;"),
        doc: "",
    },
    Binding {
        number: 6,
        resource: Resource::Output,
        wgsl: Cow::Borrowed("var<storage, read_write> output: array<PixelOut>;"),
        doc: "One entry per pixel of the tile.",
    },
    Binding {
        number: 7,
        resource: Resource::BvhNodes,
        wgsl: Cow::Borrowed("var<storage, read> bvh_wide: array<WideNode>;"),
        doc: "",
    },
    Binding {
        number: 8,
        resource: Resource::BvhRefs,
        wgsl: Cow::Borrowed("var<storage, read> bvh_refs: array<u32>;"),
        doc: "With spheres or instances in the tree a leaf names its primitives here; triangles alone need no list.",
    },
    Binding {
        number: 9,
        resource: Resource::Resume,
        wgsl: Cow::Borrowed("var<storage, read_write> resume: array<State>;"),
        doc: "One resume record per pixel of the tile (the whole struct State, src/gpu/state.rs).",
    },
    Binding {
        number: 10,
        resource: Resource::SmoothNormals,
        wgsl: Cow::Borrowed("var<storage, read> smooth_normals: array<SmoothNormals>;"),
        doc: "The vertex normals of each triangle, in the triangles' order.",
    },
    Binding {
        number: 11,
        resource: Resource::Instances,
        wgsl: Cow::Borrowed("var<storage, read> instances: array<Instance>;"),
        doc: "The instances, in the order of their first primitive index.",
    },
    Binding {
        number: 12,
        resource: Resource::Tlas,
        wgsl: Cow::Borrowed("var scene_tlas: acceleration_structure;"),
        doc: "The hardware traversal's top level: each instance's mesh, and the scene's own spheres and triangles last.",
    },
    Binding {
        number: 13,
        resource: Resource::Points,
        wgsl: Cow::Borrowed("var<storage, read> points: array<vec2<u32>>;"),
        doc: "An adaptive render's lattice points (u, v), the image point (u, v) / params.point_side.",
    },
];

impl Resource {
    /// Whether the variant `key` declares this binding: a baked shader has its scene as
    /// constants; a specialised one only the kinds the scene contains.
    pub fn wanted(self, key: &ShaderKey) -> bool {
        let stored = key.baked.is_none();
        match self {
            Resource::Params | Resource::Output => true,
            Resource::Materials => stored,
            Resource::Lights => stored && key.lights,
            Resource::Primitives(k) => stored && key.has(k),
            Resource::BvhNodes => stored && key.bvh.is_some() && !key.ray_query,
            Resource::BvhRefs => stored && key.refs(),
            Resource::Resume => key.resumable,
            Resource::SmoothNormals => stored && key.smooth,
            Resource::Instances => key.tree() && key.instances,
            Resource::Tlas => stored && key.ray_query,
            Resource::Points => key.points,
        }
    }
}

/// Every binding of the trace shader, in binding order: the fixed ones, and each primitive
/// kind's buffer at its number ([`Primitive::binding`]); [`bindings`] picks those of a
/// variant.
pub fn trace() -> Vec<Binding> {
    let kinds = Primitive::ALL.map(|k| Binding {
        number: k.binding(),
        resource: Resource::Primitives(k),
        wgsl: Cow::Owned(format!(
            "var<storage, read> {}: array<{}>;",
            k.buffer(),
            k.record()
        )),
        doc: "",
    });
    let mut all: Vec<Binding> = FIXED.into_iter().chain(kinds).collect();
    all.sort_by_key(|b| b.number);
    all
}

/// The bindings the variant `key` declares, in binding order.
pub fn bindings(key: &ShaderKey) -> Vec<Binding> {
    (trace().into_iter())
        .filter(|b| b.resource.wanted(key))
        .collect()
}

/// The WGSL declarations of `key`'s bindings.
pub fn declarations(key: &ShaderKey) -> String {
    let mut s = String::new();
    for b in bindings(key) {
        if !b.doc.is_empty() {
            s.push_str(&format!("// {}\n", b.doc));
        }
        s.push_str(&format!("@group(0) @binding({}) {}\n", b.number, b.wgsl));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_primitive_kind_has_one_binding_of_its_buffer() {
        for k in Primitive::ALL {
            let all = trace();
            let of_k: Vec<_> = (all.iter())
                .filter(|b| b.resource == Resource::Primitives(k))
                .collect();
            assert_eq!(of_k.len(), 1, "{k:?}: {of_k:?}");
            let declares = format!(" {}: array<", k.buffer());
            assert!(of_k[0].wgsl.contains(&declares), "{k:?}: {}", of_k[0].wgsl);
        }
    }

    #[test]
    fn binding_numbers_are_distinct_and_in_order() {
        // The fixed bindings and the three kinds' fill 0..14; a new kind takes the next.
        for (i, b) in trace().iter().enumerate() {
            assert_eq!(b.number, i as u32, "{b:?}");
        }
    }
}
