// Shared structs; each mirrors a #[repr(C)] struct of src/gpu/layout.rs with the same names and
// explicit padding (tests/layout.rs compares naga's layout with the Rust one).

struct Params {
    right: vec3<f32>,
    tan_half_fov: f32,
    up: vec3<f32>,
    aspect: f32,
    forward: vec3<f32>,
    _pad0: u32,
    background: vec3<f32>,
    // A secondary ray whose weight is below this is not traced ([render] min_weight).
    min_weight: f32,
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
    // Nodes of the 4-wide BVH; 0 when spheres and triangles are tested in flat loops.
    n_nodes: u32,
    // What one invocation may spend on loop iterations (see charge).
    budget: u32,
    // Where camera rays start: the origin, unless the scene is packed in world coordinates
    // (a measurement of what camera-relative packing buys).
    eye: vec3<f32>,
    // How the dispatch begins each pixel: RESUME_NONE, RESUME_RECORD or RESUME_RESTART.
    resume: u32,
}

// What one dispatch leaves for a pixel: the sum of the colours of the samples the pixel
// finished so far (the host takes it from the dispatch that finishes the pixel, and divides by
// the sample count), the rays it traced in this dispatch (in a first dispatch that suspended,
// only those of the samples it finished: the next one traces the sample in progress again),
// the samples it finished in this dispatch, the
// budget it spent (see charge), whether it stopped early with its state saved, and the rays it
// had to give up (0 by construction).
struct PixelOut {
    sum: vec3<f32>,
    rays: u32,
    loops: u32,
    suspended: u32,
    lost: u32,
    done: u32,
    // BVH nodes visited and primitives tested in this dispatch (work done, so a sample begun
    // again after a first dispatch without records counts twice).
    nodes: u32,
    prims: u32,
    _pad0: u32,
    _pad1: u32,
}

var<private> nodes: u32;
var<private> prims: u32;

// The loop budget (src/gpu/budget.rs): what this invocation has spent of params.budget, and
// whether it stopped because the next loop iteration would have cost more than was left.
var<private> charged: u32;
var<private> suspended: bool;

// Pays `w` from the budget, or marks the invocation suspended and returns false. Every loop
// iteration first pays 1 + the number of loops inside its body (through calls).
fn charge(w: u32) -> bool {
    if suspended || w > params.budget - charged {
        suspended = true;
        return false;
    }
    charged += w;
    return true;
}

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
    // The unit normal, computed in f64 on the host, octahedron-encoded (src/gpu/layout.rs).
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

// A node of the 4-wide tree (src/gpu/layout.rs collapse): four children's boxes as structure of
// arrays, and each child: a node index, or WIDE_LEAF | (count - 1) << 28 | first reference.
// An unused slot's box is empty (lo > hi).
struct WideNode {
    lo_x: vec4<f32>,
    lo_y: vec4<f32>,
    lo_z: vec4<f32>,
    hi_x: vec4<f32>,
    hi_y: vec4<f32>,
    hi_z: vec4<f32>,
    child: vec4<u32>,
}

const WIDE_LEAF: u32 = 0x80000000u;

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
// What a shadow query finds when a shadow-blocking primitive lies before its end.
const PRIM_BLOCKED: u32 = 4u;

// The largest finite f32: "no upper bound" for a ray's t (WGSL has no infinity literal).
const T_INF: f32 = 3.40282347e38;
