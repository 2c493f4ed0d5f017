// Shared structs and constants. The structs the host shares (Params, PixelOut, Sphere, Plane,
// Triangle, Material, WideNode, Light) are declared once, in src/gpu/layout/structs.rs, and
// composed in at the marker below; naga's layout of them is checked against the Rust one
// (layout::check_module, tests/layout.rs). The constants WIDE_LEAF, REF_SPHERE, KIND_* and
// RESUME_* are composed there too, from the Rust values.

//#insert structs

// The trace shader's state (struct State, from src/gpu/state.rs): what a resume record
// saves whole.
//#insert state
var<private> st: State;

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

// Hit::prim: PRIM_NONE (no hit), a kind's PRIM_NAME, PRIM_BLOCKED (what a shadow query finds
// when a shadow-blocking primitive lies before its end) or PRIM_INSTANCE (a triangle an
// instance places: the hit's index and object are its primitive index, the instance's base
// plus the triangle's index in its mesh); all but the first composed at `//#insert kinds`
// from src/gpu/primitive.rs.
const PRIM_NONE: u32 = 0u;
//#insert kinds

// The object index of no hit (every object's index is lower: it wins every tie).
const NO_OBJECT: u32 = 0xffffffffu;

// The largest finite f32: "no upper bound" for a ray's t (WGSL has no infinity literal).
const T_INF: f32 = 3.40282347e38;
