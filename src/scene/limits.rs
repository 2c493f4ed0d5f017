//! Limits of [`super::RenderSettings`] and of every number of a scene, shared by validation
//! and documentation.

/// Largest width or height.
pub const MAX_DIMENSION: u32 = 16384;
/// Largest samples per pixel.
pub const MAX_SAMPLES: u32 = 4096;
/// Largest max_depth.
pub const MAX_DEPTH: u32 = 64;
/// Largest magnitude of a coordinate or length: its square, and dot products of such
/// vectors, stay well inside f32's range (3.4e38) on the GPU.
pub const MAX_COORDINATE: f64 = 1e15;
/// Largest magnitude of a colour, coefficient, intensity, tint, shininess or ior: products
/// of the five or so of them in one shading term stay inside f32's range on the GPU.
pub const MAX_RADIOMETRIC: f64 = 1e6;
