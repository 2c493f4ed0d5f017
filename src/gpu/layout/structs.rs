//! The structs shared with the shaders, each written once (`gpu_structs!`): every padding
//! field explicit, and the WGSL declarations composed from the same lists.
#![allow(unsafe_code)] // bytemuck's derives emit `unsafe impl Pod`; they check the layout.

use super::wgsl::gpu_structs;

gpu_structs! {
    /// Per-render settings and the camera frame, one uniform read by the trace shader.
    #[allow(missing_docs)]
    pub struct Params {
        pub right: [f32; 3],
        pub tan_half_fov: f32,
        pub up: [f32; 3],
        /// width / height
        pub aspect: f32,
        pub forward: [f32; 3],
        pub _pad0: u32,
        pub background: [f32; 3],
        /// A secondary ray whose weight is below this is not traced (`[render] min_weight`).
        pub min_weight: f32,
        pub ambient: [f32; 3],
        pub _pad2: u32,
        pub width: u32,
        pub height: u32,
        pub samples: u32,
        pub max_depth: u32,
        /// The tile this dispatch covers: its top-left pixel and size.
        pub tile_x: u32,
        pub tile_y: u32,
        pub tile_w: u32,
        pub tile_h: u32,
        pub n_spheres: u32,
        pub n_planes: u32,
        pub n_triangles: u32,
        pub n_lights: u32,
        /// This dispatch traces samples sample_start .. sample_start + sample_count.
        pub sample_start: u32,
        pub sample_count: u32,
        /// Nodes of the 4-wide BVH (0: none; spheres and triangles are then tested in flat
        /// loops, whose counts are zeroed while a BVH holds them).
        pub n_nodes: u32,
        /// What one invocation may spend on loop iterations in this dispatch (see charge,
        /// src/gpu/budget.rs).
        pub budget: u32,
        /// Where camera rays start: the camera relative to the scene's origin
        /// ([`crate::rules::origin`]; the world's when the scene is packed in world
        /// coordinates, a measurement of what placing it buys). Data of the dispatch, not of the
        /// shader, so that a camera move changes no shader.
        pub eye: [f32; 3],
        /// How the dispatch begins each pixel: RESUME_NONE at the first sample, RESUME_RECORD
        /// the suspended ones from their resume records, RESUME_RESTART the suspended ones at
        /// their sample in progress (the dispatch before had no records).
        pub resume: u32,
        /// An adaptive render's points (the POINTS variant): 0 the corner grid, the tile's
        /// invocation (x, y) tracing the image point (corner_x + x, corner_y + y); 1 the list
        /// in `points`, invocation (x, y) its entry y point_w + x (none past point_count).
        pub point_list: u32,
        pub point_w: u32,
        pub point_count: u32,
        /// Lattice points along a pixel's side (2^adaptive_depth).
        pub point_side: u32,
        pub corner_x: u32,
        pub corner_y: u32,
        pub _pad3: u32,
        pub _pad4: u32,
    }

    /// What one dispatch leaves for one pixel.
    #[allow(missing_docs)]
    pub struct PixelOut {
        /// The sum of the colours of the samples the pixel finished so far (the host takes it
        /// from the dispatch that finishes the pixel, and divides by the sample count).
        pub sum: [f32; 3],
        /// The rays it traced in this dispatch (in a dispatch without records that suspended,
        /// only those of the samples it finished: the next one traces the sample in progress
        /// again).
        pub rays: u32,
        /// The loop budget it spent (see charge).
        pub loops: u32,
        /// Whether it stopped early with its state saved.
        pub suspended: u32,
        /// The rays it had to give up (0 by construction).
        pub lost: u32,
        /// The samples it finished in this dispatch.
        pub done: u32,
        /// BVH nodes visited and primitives tested in this dispatch (work done, so a sample
        /// begun again after a dispatch without records counts twice).
        pub nodes: u32,
        pub prims: u32,
        /// The samples it finished in all of its tile's dispatches so far (where a dispatch
        /// without records begins the next one: its sample in progress starts again).
        pub finished: u32,
        pub _pad1: u32,
    }

    /// A sphere (centre relative to the scene's origin, `rules::origin`).
    #[allow(missing_docs)]
    pub struct Sphere {
        pub center: [f32; 3],
        pub radius: f32,
        pub material: u32,
        /// The object's index in the scene, which decides ties (`TIE` in src/rules.rs).
        pub object: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    /// An infinite plane (point relative to the scene's origin, unit normal).
    #[allow(missing_docs)]
    pub struct Plane {
        pub point: [f32; 3],
        pub material: u32,
        pub normal: [f32; 3],
        /// The object's index in the scene, which decides ties.
        pub object: u32,
    }

    /// A triangle (vertices relative to the scene's origin) and its unit winding normal, computed in f64 and
    /// stored octahedron-encoded in 2 x 16 bits (`normal_oct`, see
    /// [`super::encode_normal`]), which keeps a triangle at 48 bytes. Computing the normal in
    /// the shader from the f32 vertices instead would turn a needle triangle's normal into
    /// noise.
    #[allow(missing_docs)]
    pub struct Triangle {
        pub v0: [f32; 3],
        pub material: u32,
        pub v1: [f32; 3],
        /// The unit normal, computed in f64 on the host, octahedron-encoded
        /// (src/gpu/layout/pack.rs).
        pub normal_oct: u32,
        pub v2: [f32; 3],
        /// The object's index in the scene, which decides ties.
        pub object: u32,
    }

    /// The vertex normals of a triangle, for smooth shading: octahedron-encoded as
    /// [`Triangle::normal_oct`], 12 bytes. Only a scene with smooth triangles has them, one per
    /// triangle in the triangles' order; a flat triangle's three are its `normal_oct`, so that
    /// its shading normal is its geometric one.
    #[allow(missing_docs)]
    pub struct SmoothNormals {
        pub n0: u32,
        pub n1: u32,
        pub n2: u32,
    }

    /// A material; `kind` is 0 diffuse, 1 mirror, 2 refractive ([`super::kind`]).
    #[allow(missing_docs)]
    pub struct Material {
        pub color: [f32; 3],
        pub kind: u32,
        pub tint: [f32; 3],
        pub ior: f32,
        pub ambient: f32,
        pub diffuse: f32,
        pub specular: f32,
        pub shininess: f32,
        pub shadow: u32,
        pub fresnel: u32,
        pub _pad0: u32,
        pub _pad1: u32,
        /// The checker's second colour (`checker = { color, size }`; Checker in
        /// src/scene/material.rs has the rule).
        pub checker: [f32; 3],
        /// The checker's cube size; 0 for a material without one.
        pub checker_size: f32,
        /// Added to a (packed) point before its cube is found: the scene's origin plus the
        /// checker's own shift, modulo twice the size.
        pub checker_shift: [f32; 3],
        pub _pad2: u32,
    }

    /// A node of the 4-wide tree the GPU traverses, collapsed from the binary BVH
    /// ([`super::collapse`]): the boxes of up to four children side by side (structure of
    /// arrays), and what each child is: a node index, or WIDE_LEAF | (count - 1) << 28 | the
    /// first reference of a leaf. An unused slot has an empty box (lo > hi), which no ray
    /// enters.
    #[allow(missing_docs)]
    pub struct WideNode {
        pub lo_x: [f32; 4],
        pub lo_y: [f32; 4],
        pub lo_z: [f32; 4],
        pub hi_x: [f32; 4],
        pub hi_y: [f32; 4],
        pub hi_z: [f32; 4],
        pub child: [u32; 4],
    }

    /// One placement of a mesh defined for instances (src/scene/instance.rs): the affine map
    /// from the scene's space (relative to its origin) into the mesh's (whose triangles are
    /// stored relative to the centre of their box), as three rows `w0`..`w2` (xyz the linear
    /// part, the inverse of the placement's; w the translation), worked out in f64; where the
    /// mesh's triangles begin in `triangles` (`first`), the primitive index of its triangle 0
    /// (`base`: the order that decides ties), the material of all its triangles or
    /// NO_MATERIAL for the mesh's own, and the node its mesh's tree starts at (`root`).
    #[allow(missing_docs)]
    pub struct Instance {
        pub w0: [f32; 4],
        pub w1: [f32; 4],
        pub w2: [f32; 4],
        pub first: u32,
        pub base: u32,
        pub material: u32,
        pub root: u32,
    }

    /// A point light (position relative to the scene's origin) with radiance = color * intensity.
    #[allow(missing_docs)]
    pub struct Light {
        pub position: [f32; 3],
        pub _pad0: u32,
        pub radiance: [f32; 3],
        pub _pad1: u32,
    }
}
