//! The GPU path's primitive kinds, in one table: every per-kind list of the host (the shader
//! key's flags and the variants it enumerates, the bindings and their buffers, the loop
//! budget's count of flat loops, the baked code, the counts the plan and the bake limit read)
//! goes through [`Primitive::ALL`] and the exhaustive matches here and in
//! [`super::ShaderKey::has`], so that a new kind is a compile error wherever it must be
//! handled (docs/architecture.md, "Adding a primitive kind").

use super::layout::Packed;

/// A kind of primitive the GPU stores, tests and bakes on its own.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// Spheres (`Sphere` in the shaders; in BVH order when there is one).
    Sphere,
    /// Infinite planes (`Plane`; always in a flat loop).
    Plane,
    /// Flat and smooth triangles (`Triangle`; in BVH order when there is one).
    Triangle,
}

impl Primitive {
    /// Every kind, in the order of the shader's flat loops, the key's bits and the bindings.
    pub const ALL: [Primitive; 3] = [Primitive::Sphere, Primitive::Plane, Primitive::Triangle];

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
}

/// The primitives of every kind in the packed scene (instanced meshes' triangles apart).
pub fn total(p: &Packed) -> usize {
    Primitive::ALL.iter().map(|k| k.count(p)).sum()
}
