//! The GPU path's side of the primitive kinds (the list both backends share, with what a kind
//! is on both: src/scene/shape.rs), in one table: every per-kind list of the host (the shader
//! key's flags and the variants it enumerates, the bindings and their buffers, the loop
//! budget's count of flat loops, the baked code, the counts the plan and the bake limit read)
//! goes through [`Primitive::ALL`] and the exhaustive matches here, so that a new kind is a
//! compile error wherever it must be handled (docs/architecture.md, "Adding a primitive
//! kind").

use glam::DVec3;

use super::layout::{GpuStruct, Packed};
pub use super::layout::{REF_KIND_BITS, REF_KIND_SHIFT, reference};

pub use crate::scene::Primitive;

/// `Hit::prim` of a shadow query that met a shadow-blocking primitive (PRIM_BLOCKED); no kind's
/// [`Primitive::prim`] may take it, nor 0 (no hit) or [`PRIM_INSTANCE`].
pub const PRIM_BLOCKED: u32 = 4;
/// `Hit::prim` of a triangle an instance places (PRIM_INSTANCE).
pub const PRIM_INSTANCE: u32 = 5;

/// The GPU's side of each kind of the one list ([`Primitive`], src/scene/shape.rs).
impl Primitive {
    /// The composer's flag that keeps the kind's code (`//#if SPHERES` in shaders/).
    pub fn flag(self) -> &'static str {
        match self {
            Primitive::Sphere => "SPHERES",
            Primitive::Plane => "PLANES",
            Primitive::Triangle => "TRIANGLES",
        }
    }

    /// Its storage buffer's name (the WGSL variable and the buffer's label).
    pub fn buffer(self) -> &'static str {
        match self {
            Primitive::Sphere => "spheres",
            Primitive::Plane => "planes",
            Primitive::Triangle => "triangles",
        }
    }

    /// How many the packed scene has.
    pub fn count(self, p: &Packed) -> usize {
        match self {
            Primitive::Sphere => p.spheres.len(),
            Primitive::Plane => p.planes.len(),
            Primitive::Triangle => p.triangles.len(),
        }
    }

    /// The packed records' bytes.
    pub fn bytes(self, p: &Packed) -> &[u8] {
        match self {
            Primitive::Sphere => bytemuck::cast_slice(&p.spheres),
            Primitive::Plane => bytemuck::cast_slice(&p.planes),
            Primitive::Triangle => bytemuck::cast_slice(&p.triangles),
        }
    }

    /// Its record's struct in WGSL (declared from src/gpu/layout/structs.rs).
    pub fn record(self) -> &'static str {
        match self {
            Primitive::Sphere => <super::layout::Sphere as GpuStruct>::NAME,
            Primitive::Plane => <super::layout::Plane as GpuStruct>::NAME,
            Primitive::Triangle => <super::layout::Triangle as GpuStruct>::NAME,
        }
    }

    /// The `@binding` number of its buffer: past the fixed bindings of src/gpu/bindings.rs
    /// (0-2 and 6-13), a new kind takes 14, 15, ...
    pub fn binding(self) -> u32 {
        match self {
            Primitive::Sphere => 3,
            Primitive::Plane => 4,
            Primitive::Triangle => 5,
        }
    }

    /// The box of each of its records that the scene's own tree holds (triangles: those no
    /// instance places), in f64 from the packed values; none for a kind never in a tree.
    pub fn boxes(self, p: &Packed) -> Vec<(DVec3, DVec3)> {
        let v = |a: [f32; 3]| DVec3::from(a.map(f64::from));
        match self {
            Primitive::Sphere => (p.spheres.iter())
                .map(|s| {
                    let (c, r) = (v(s.center), DVec3::splat(s.radius as f64));
                    (c - r, c + r)
                })
                .collect(),
            Primitive::Plane => Vec::new(),
            Primitive::Triangle => (p.triangles.iter().take(p.loose_triangles as usize))
                .map(|t| {
                    let (a, b, c) = (v(t.v0), v(t.v1), v(t.v2));
                    (a.min(b).min(c), a.max(b).max(c))
                })
                .collect(),
        }
    }

    /// The size of one packed record.
    pub fn record_size(self) -> usize {
        match self {
            Primitive::Sphere => std::mem::size_of::<super::layout::Sphere>(),
            Primitive::Plane => std::mem::size_of::<super::layout::Plane>(),
            Primitive::Triangle => std::mem::size_of::<super::layout::Triangle>(),
        }
    }

    /// The material index of each packed record, in order.
    pub fn materials(self, p: &Packed) -> Vec<u32> {
        match self {
            Primitive::Sphere => p.spheres.iter().map(|x| x.material).collect(),
            Primitive::Plane => p.planes.iter().map(|x| x.material).collect(),
            Primitive::Triangle => p.triangles.iter().map(|x| x.material).collect(),
        }
    }
    /// Its name in the shaders: its snippet's file (shaders/kinds/NAME.wgsl) and the prefix
    /// of the snippet's functions (`sphere_hit`, `sphere_normal`, `sphere_passes`).
    pub fn name(self) -> &'static str {
        match self {
            Primitive::Sphere => "sphere",
            Primitive::Plane => "plane",
            Primitive::Triangle => "triangle",
        }
    }

    /// Its snippet: the path of shaders/kinds/NAME.wgsl and its text, composed in where the
    /// variant has the kind. Its fixed interface, for a record `r` of the kind's struct:
    /// `NAME_hit(r, o, d, sh, t_max, edge) -> f32` (the distance in (0, t_max), or -1; `sh`
    /// the ray's shear and `edge` the triangle test's edge tolerance, for kinds that use them),
    /// `NAME_normal(r, p) -> vec3<f32>` (the outward unit normal at p) and
    /// `NAME_passes(r, t) -> bool` (whether a shadow ray that meets it at t leaves it: `leaves`
    /// for flat kinds, false for solids).
    pub fn snippet(self) -> (&'static str, &'static str) {
        match self {
            Primitive::Sphere => (
                "shaders/kinds/sphere.wgsl",
                include_str!("../../shaders/kinds/sphere.wgsl"),
            ),
            Primitive::Plane => (
                "shaders/kinds/plane.wgsl",
                include_str!("../../shaders/kinds/plane.wgsl"),
            ),
            Primitive::Triangle => (
                "shaders/kinds/triangle.wgsl",
                include_str!("../../shaders/kinds/triangle.wgsl"),
            ),
        }
    }

    /// Its `Hit::prim` value in the shaders (PRIM_NAME; 0 is no hit, [`PRIM_BLOCKED`] and
    /// [`PRIM_INSTANCE`] take 4 and 5).
    pub fn prim(self) -> u32 {
        match self {
            Primitive::Sphere => 1,
            Primitive::Plane => 2,
            Primitive::Triangle => 3,
        }
    }

    /// Its code in the kind field of a tree reference (the top [`REF_KIND_BITS`] bits of a BVH
    /// leaf's reference, and the custom data of its ray-query structure), for the finite kinds
    /// that trees hold; None for a kind always tested in a flat loop. Triangles have 0, so
    /// that a tree of triangles alone needs no reference list; the instance's code is
    /// [`super::layout::REF_INSTANCE`]'s.
    pub fn ref_code(self) -> Option<u32> {
        match self {
            Primitive::Sphere => Some(4),
            Primitive::Plane => None,
            Primitive::Triangle => Some(0),
        }
    }

    /// The field of [`super::layout::Params`] that holds its count.
    pub fn count_param(self) -> &'static str {
        match self {
            Primitive::Sphere => "n_spheres",
            Primitive::Plane => "n_planes",
            Primitive::Triangle => "n_triangles",
        }
    }

    /// The count its flat loop tests: the value of [`Self::count_param`] in `p`'s params (zero
    /// for a bounded kind where the packer put every record in the tree).
    pub fn flat_count(self, p: &Packed) -> u32 {
        match self {
            Primitive::Sphere => p.params.n_spheres,
            Primitive::Plane => p.params.n_planes,
            Primitive::Triangle => p.params.n_triangles,
        }
    }

    /// Each packed record as a WGSL value, with its object and material indices (the baked
    /// shader's constants).
    pub fn literals(self, p: &Packed) -> Vec<(String, u32, u32)> {
        fn each<T: GpuStruct>(v: &[T], f: impl Fn(&T) -> (u32, u32)) -> Vec<(String, u32, u32)> {
            v.iter()
                .map(|r| {
                    let (object, material) = f(r);
                    (r.literal(), object, material)
                })
                .collect()
        }
        match self {
            Primitive::Sphere => each(&p.spheres, |r| (r.object, r.material)),
            Primitive::Plane => each(&p.planes, |r| (r.object, r.material)),
            Primitive::Triangle => each(&p.triangles, |r| (r.object, r.material)),
        }
    }
}

/// The primitives of every kind in the packed scene (instanced meshes' triangles apart).
pub fn total(p: &Packed) -> usize {
    Primitive::ALL.iter().map(|k| k.count(p)).sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{REF_INSTANCE, REF_SPHERE};

    #[test]
    fn the_gpu_side_of_a_kind_agrees_with_what_the_kind_is() {
        for k in Primitive::ALL {
            // A finite kind is in the trees, with a code of its own; an infinite one is not.
            assert_eq!(k.ref_code().is_some(), k.bounded(), "{k:?}");
            // A flat kind's snippet passes a leaving shadow ray (leaves), a solid's never.
            let (_, text) = k.snippet();
            let passes = text
                .split(&format!("fn {}_passes(", k.name()))
                .nth(1)
                .unwrap_or("");
            let body = passes.split("\n}").next().unwrap_or("");
            assert_eq!(body.contains("leaves("), k.flat(), "{k:?}: {body}");
        }
        // Hit::prim values differ from each other and from no hit, blocked and instance.
        let mut prims: Vec<u32> = Primitive::ALL.iter().map(|k| k.prim()).collect();
        prims.extend([0, PRIM_BLOCKED, PRIM_INSTANCE]);
        let n = prims.len();
        prims.sort();
        prims.dedup();
        assert_eq!(prims.len(), n, "{prims:?}");
        // Codes differ from each other and from the instance's; the sphere's is REF_SPHERE.
        let codes: Vec<u32> = Primitive::ALL.iter().filter_map(|k| k.ref_code()).collect();
        let mut distinct = codes.clone();
        distinct.sort();
        distinct.dedup();
        assert_eq!(distinct.len(), codes.len());
        assert!(!codes.contains(&(REF_INSTANCE >> REF_KIND_SHIFT)));
        assert!(codes.iter().all(|&c| c < 1 << REF_KIND_BITS));
        assert_eq!(
            Primitive::Sphere.ref_code().map(|c| reference(c, 0)),
            Some(REF_SPHERE)
        );
    }
}
