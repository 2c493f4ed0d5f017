//! Limits of [`super::RenderSettings`] and of every number of a scene, shared by validation
//! and documentation.

/// Largest width or height (the largest image: [`crate::image::MAX_DIMENSION`]).
pub const MAX_DIMENSION: u32 = crate::image::MAX_DIMENSION;
/// Largest samples per pixel.
pub const MAX_SAMPLES: u32 = 4096;
/// Largest max_depth.
pub const MAX_DEPTH: u32 = 64;
/// The most times an adaptive pixel may be split (`adaptive_depth`).
pub const MAX_ADAPTIVE_DEPTH: u32 = 4;
/// Largest magnitude of a coordinate or length: its square, and dot products of such
/// vectors, stay well inside f32's range (3.4e38) on the GPU.
pub const MAX_COORDINATE: f64 = 1e15;
/// Largest magnitude of a colour, coefficient, intensity, tint, shininess or ior: products
/// of the five or so of them in one shading term stay inside f32's range on the GPU.
pub const MAX_RADIOMETRIC: f64 = 1e6;
/// Most primitives a scene may hold, its objects and the triangles its instances place
/// counted together (each has an index of 29 bits on the GPU, whose top bits mark the kind of
/// a tree entry).
pub const MAX_PRIMITIVES: u64 = (1 << 29) - 1;
/// Most instances a scene may hold.
pub const MAX_INSTANCES: usize = 1 << 24;
