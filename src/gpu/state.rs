//! The trace shader's per-invocation state, described once: the structs below become the WGSL
//! declarations (composed in at `//#insert state`, with only the fields the shader variant
//! keeps), the size of a resume record the host allocates ([`record_bytes`]), and the layout
//! [`check_state`] compares with naga's. The shader keeps the whole state in one private
//! variable, `st`, and a resume record is that variable, saved and loaded whole
//! (shaders/resume.wgsl), so a field added here is resumed with nothing else to write.
//!
//! A field marked `if "FLAG"` exists only where the composer's flag is on, `if "!FLAG"` only
//! where it is off ([`super::ShaderKey`]'s flags). Storage buffers hold no `bool`, so
//! yes-or-no fields are `u32`, 0 or 1.

use crate::gpu::ShaderKey;

/// One field of a state struct.
#[derive(Clone, Copy, Debug)]
pub struct StateField {
    /// Its name in WGSL.
    pub name: &'static str,
    /// Its WGSL type: `u32`, `f32`, `vec3<f32>`, a struct declared before it here, or an array of
    /// one of those whose length is a number or STACK_SIZE or BVH_STACK.
    pub ty: &'static str,
    /// The composer's flag it depends on (`!` for its absence), if any.
    pub when: Option<&'static str>,
    /// Its doc comment, written above it in WGSL.
    pub doc: &'static [&'static str],
}

/// One state struct: its name, doc and fields.
#[derive(Clone, Copy, Debug)]
pub struct StateStruct {
    /// Its name in WGSL.
    pub name: &'static str,
    /// Its doc comment.
    pub doc: &'static [&'static str],
    /// Its fields, in order.
    pub fields: &'static [StateField],
}

macro_rules! shader_state {
    ($(
        $(#[doc = $sdoc:literal])*
        struct $name:ident {
            $( $(#[doc = $doc:literal])* $field:ident : $ty:literal $(if $when:literal)?, )*
        }
    )*) => {
        /// The state structs, each after those it contains; the last is the whole state.
        pub const STRUCTS: &[StateStruct] = &[$(StateStruct {
            name: stringify!($name),
            doc: &[$($sdoc),*],
            fields: &[$(StateField {
                name: stringify!($field),
                ty: $ty,
                when: shader_state!(@when $($when)?),
                doc: &[$($doc),*],
            }),*],
        }),*];
    };
    (@when) => { None };
    (@when $w:literal) => { Some($w) };
}

shader_state! {
    /// A ray of the tree: traced now, or pending (spawned by a hit, waiting for a later step).
    struct Pending {
        origin: "vec3<f32>",
        depth: "u32",
        dir: "vec3<f32>",
        weight: "vec3<f32>",
    }

    /// A hit of a query: its distance, kind (PRIM_*), index among its kind, and object index
    /// in the scene, which decides ties.
    struct Hit {
        t: "f32",
        prim: "u32",
        index: "u32",
        object: "u32",
    }

    /// The query under way: the closest hit of a ray, or whether a shadow-blocking primitive
    /// lies before its end (query in intersect.wgsl).
    struct Query {
        o: "vec3<f32>",
        /// Flat primitives tested so far: spheres, then planes, then triangles.
        cursor: "u32",
        d: "vec3<f32>",
        /// The BVH node to visit next (the farther children wait on State.bvh).
        node: "u32",
        /// The closest hit so far; for a shadow query t is its end and prim PRIM_BLOCKED once
        /// blocked.
        best: "Hit",
        /// A shadow query's view of the point it leaves (leaves, in ties.wgsl): the direction
        /// of the ray being shaded, and twice the offset of the shadow ray's origin.
        din: "vec3<f32>",
        tol: "f32",
        /// The primitive tied with the closest hit (its Hit::prim and index), or PRIM_NONE.
        tie_prim: "u32",
        tie_index: "u32",
        /// The instance whose mesh the traversal is in, or NO_INSTANCE.
        inst: "u32" if "INSTANCES",
    }

    /// The closest hit of the ray being traced, as its shading needs it, and the walk over the
    /// lights (hit.wgsl).
    struct Shading {
        p: "vec3<f32>",
        /// The material's index.
        mat: "u32",
        /// The geometric normal, facing the ray.
        n: "vec3<f32>",
        /// The hit's scale, for the ray offset (offset_origin).
        scale: "f32",
        /// The shading normal (facing like n): interpolated on a smooth triangle, else n.
        s: "vec3<f32>",
        /// 1 where the ray met the front face.
        front: "u32",
        /// The colour of the local term (surface_color).
        color: "vec3<f32>",
        /// The next light to shade.
        light: "u32",
        /// Where the shadow rays leave from.
        shadow_o: "vec3<f32>",
        /// 1 once the shadow query of `light` has begun.
        open: "u32",
        /// The normal the rays leaving the hit are offset along (offset_normal, which weighs
        /// in a tie's other surface): worked out once, for the shadow rays and the secondary
        /// rays alike (one inlined copy of `surface` fewer to compile).
        off: "vec3<f32>" if "SECONDARY",
    }

    /// Everything an invocation needs to go on where it stopped (trace.wgsl's step machine).
    struct State {
        /// The ray being traced.
        ray: "Pending",
        /// The colour of the sample in progress, so far.
        color: "vec3<f32>",
        /// The sample in progress.
        sample: "u32",
        /// The sum of the colours of the pixel's samples ended so far.
        sum: "vec3<f32>",
        /// What the next step does (PHASE_*).
        phase: "u32",
        hit: "Shading",
        q: "Query",
        /// The pending rays (pending.wgsl): a stack with fresnel materials, else one slot.
        stack: "array<Pending, STACK_SIZE>" if "FRESNEL",
        sp: "u32" if "FRESNEL",
        slot: "Pending" if "!FRESNEL",
        full: "u32" if "!FRESNEL",
        /// The farther children waiting, and (with instances) the marks of the way out of a
        /// mesh (bvh.wgsl).
        bvh: "array<u32, BVH_STACK>" if "BVH",
        bsp: "u32" if "BVH",
    }
}

/// Whether a field is kept under `flags`.
fn kept(f: &StateField, flags: &[(&str, bool)]) -> bool {
    let Some(when) = f.when else {
        return true;
    };
    let (name, want) = match when.strip_prefix('!') {
        Some(n) => (n, false),
        None => (when, true),
    };
    flags.iter().any(|&(k, on)| k == name && on == want)
}

/// The WGSL declarations of the state structs, with the fields `flags` keep.
pub fn declarations(flags: &[(&str, bool)]) -> String {
    let mut s = String::new();
    for st in STRUCTS {
        for line in st.doc {
            s.push_str(&format!("//{}\n", line.trim_end()));
        }
        s.push_str(&format!("struct {} {{\n", st.name));
        for f in st.fields.iter().filter(|f| kept(f, flags)) {
            for line in f.doc {
                s.push_str(&format!("    //{}\n", line.trim_end()));
            }
            s.push_str(&format!("    {}: {},\n", f.name, f.ty));
        }
        s.push_str("}\n\n");
    }
    s
}

/// A struct's layout by WGSL's rules: its size, alignment, and its members' offsets.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Layout {
    /// Bytes, a multiple of `align`.
    pub size: u64,
    /// Alignment in bytes.
    pub align: u64,
    /// Each kept member's name and byte offset, in order.
    pub members: Vec<(&'static str, u64)>,
}

/// What the composer makes of the state for one key: its flags and array lengths.
struct Variant {
    flags: Vec<(&'static str, bool)>,
    stack: u64,
    bvh: u64,
}

impl Variant {
    fn of(key: &ShaderKey) -> Variant {
        Variant {
            flags: key.flags(),
            stack: key.stack_size as u64,
            bvh: crate::gpu::budget::bvh_stack(key) as u64,
        }
    }

    /// Size and alignment of a WGSL type (WGSL's "Alignment and Size" table).
    fn size_align(&self, ty: &str) -> (u64, u64) {
        match ty {
            "u32" | "f32" => return (4, 4),
            "vec3<f32>" => return (12, 16),
            _ => {}
        }
        if let Some(inner) = ty.strip_prefix("array<").and_then(|t| t.strip_suffix('>')) {
            let (elem, len) = inner.rsplit_once(", ").expect("array<T, N>");
            let n = match len {
                "STACK_SIZE" => self.stack,
                "BVH_STACK" => self.bvh,
                n => n.parse().expect("an array length"),
            };
            let (size, align) = self.size_align(elem);
            return (size.div_ceil(align) * align * n, align);
        }
        let l = self.layout(ty);
        (l.size, l.align)
    }

    fn layout(&self, name: &str) -> Layout {
        let st = STRUCTS
            .iter()
            .find(|s| s.name == name)
            .unwrap_or_else(|| panic!("no state struct {name}"));
        let (mut end, mut align) = (0u64, 1u64);
        let mut members = Vec::new();
        for f in st.fields.iter().filter(|f| kept(f, &self.flags)) {
            let (size, a) = self.size_align(f.ty);
            let offset = end.div_ceil(a) * a;
            members.push((f.name, offset));
            end = offset + size;
            align = align.max(a);
        }
        Layout {
            size: end.div_ceil(align) * align,
            align,
            members,
        }
    }
}

/// The layout of state struct `name` in the shader composed for `key`.
pub fn layout(key: &ShaderKey, name: &str) -> Layout {
    Variant::of(key).layout(name)
}

/// Bytes of one resume record: the whole State (an element of `array<State>`).
pub fn record_bytes(key: &ShaderKey) -> u64 {
    layout(key, "State").size
}

/// Checks that naga's layout of every state struct in `module` (the shader composed for
/// `key`) is the one computed here: the same members at the same offsets, the same size.
pub fn check_state(module: &naga::Module, key: &ShaderKey) -> Result<(), String> {
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| format!("naga could not lay the shader out: {e}"))?;
    let v = Variant::of(key);
    for st in STRUCTS {
        let want = v.layout(st.name);
        let Some((handle, ty)) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(st.name))
        else {
            return Err(format!("the shader declares no struct {}", st.name));
        };
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            return Err(format!("{} is not a struct in the shader", st.name));
        };
        let got: Vec<(String, u64)> = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as u64))
            .collect();
        let wanted: Vec<(String, u64)> = want
            .members
            .iter()
            .map(|&(n, o)| (n.to_string(), o))
            .collect();
        let size = layouter[handle].size as u64;
        if got != wanted || size != want.size {
            return Err(format!(
                "struct {}: computed {wanted:?} in {} bytes, naga {got:?} in {size}",
                st.name, want.size
            ));
        }
    }
    Ok(())
}
