// Shared structs; each mirrors a #[repr(C)] struct of src/layout.rs with the same names and
// explicit padding (tests/layout.rs compares naga's layout with the Rust one).

struct Params {
    right: vec3<f32>,
    tan_half_fov: f32,
    up: vec3<f32>,
    aspect: f32,
    forward: vec3<f32>,
    _pad0: u32,
    background: vec3<f32>,
    _pad1: u32,
    ambient: vec3<f32>,
    _pad2: u32,
    width: u32,
    height: u32,
    samples: u32,
    max_depth: u32,
    tile_x: u32,
    tile_y: u32,
    tile_w: u32,
    tile_h: u32,
    n_spheres: u32,
    n_planes: u32,
    n_triangles: u32,
    n_lights: u32,
    // This dispatch traces samples sample_start .. sample_start + sample_count of each pixel.
    sample_start: u32,
    sample_count: u32,
    // Nodes of the BVH; 0 when spheres and triangles are tested in flat loops.
    n_nodes: u32,
    _pad4: u32,
    // Where camera rays start: the origin, unless the scene is packed in world coordinates
    // (a measurement of what camera-relative packing buys).
    eye: vec3<f32>,
    _pad5: u32,
}

// What one dispatch leaves for a pixel: the sum of its samples' colours (the host adds the
// dispatches up and divides by the sample count), the rays traced, and the loop iterations
// the invocation ran (see LOOP_BUDGET in src/gpu/mod.rs: llvmpipe stops loops after 65535).
struct PixelOut {
    sum: vec3<f32>,
    rays: u32,
    loops: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Loop iterations of this invocation, counted in every loop.
var<private> loops: u32;

struct Sphere {
    center: vec3<f32>,
    radius: f32,
    material: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

struct Plane {
    point: vec3<f32>,
    material: u32,
    normal: vec3<f32>,
    _pad0: u32,
}

struct Triangle {
    v0: vec3<f32>,
    material: u32,
    v1: vec3<f32>,
    // The unit normal, computed in f64 on the host, octahedron-encoded (src/layout.rs).
    normal_oct: u32,
    v2: vec3<f32>,
    _pad0: u32,
}

struct Material {
    color: vec3<f32>,
    kind: u32,
    tint: vec3<f32>,
    ior: f32,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    shadow: u32,
    fresnel: u32,
    _pad0: u32,
    _pad1: u32,
}

struct BvhNode {
    min: vec3<f32>,
    first: u32,
    max: vec3<f32>,
    count: u32,
}

// The top bit of a BVH reference marks a sphere.
const REF_SPHERE: u32 = 0x80000000u;

struct Light {
    position: vec3<f32>,
    _pad0: u32,
    radiance: vec3<f32>,
    _pad1: u32,
}

const KIND_DIFFUSE: u32 = 0u;
const KIND_MIRROR: u32 = 1u;
const KIND_REFRACTIVE: u32 = 2u;

const PRIM_NONE: u32 = 0u;
const PRIM_SPHERE: u32 = 1u;
const PRIM_PLANE: u32 = 2u;
const PRIM_TRIANGLE: u32 = 3u;

// The largest finite f32: "no upper bound" for a ray's t (WGSL has no infinity literal).
const T_INF: f32 = 3.40282347e38;
