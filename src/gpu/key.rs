//! [`ShaderKey`]: what a trace shader variant is specialised to, chosen from the packed scene.

use super::primitive::{self, Primitive};
use crate::gpu::layout::{Packed, kind};
use crate::scene::{RayOffset, SphereFormula};

/// What the trace shader is specialised to: which primitive kinds and material features occur
/// in the scene, and how deep the bounce stack must be.
/// The default is no primitive kind and no feature at all (a stack of size 0: set one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct ShaderKey {
    /// The primitive kinds the scene has (their snippets, loops and bindings): [`Self::has`]
    /// and [`Self::with`].
    pub kinds: Kinds,
    /// Some triangle is smooth: shading normals are interpolated from vertex normals.
    pub smooth: bool,
    /// The scene has instanced meshes: the BVH's leaves may name an instance, whose mesh's
    /// tree the traversal enters with the ray moved into the mesh's space (never baked).
    pub instances: bool,
    /// The scene has lights.
    pub lights: bool,
    /// Some object is a mirror or refractive and max_depth > 0: secondary rays exist.
    pub secondary: bool,
    /// Some object is refractive.
    pub refractive: bool,
    /// Some refractive object has `fresnel = true` (a hit may spawn two rays).
    pub fresnel: bool,
    /// Some material has a procedural checker (`checker = { color, size }`).
    pub checker: bool,
    /// Entries of the pending-ray stack: 1, or max_depth + 1 with fresnel materials.
    pub stack_size: u32,
    /// The textbook sphere formula instead of the stable one (for measurements).
    pub naive_sphere: bool,
    /// A fixed ray offset (the bits of an f32 distance) instead of the scaled one.
    pub fixed_offset: Option<u32>,
    /// The scene's primitives and lights are compiled in ([`crate::gpu::bake`]); the value is
    /// [`crate::gpu::bake::fingerprint`] of what was baked.
    pub baked: Option<u64>,
    /// Spheres and triangles are found through a BVH; the value is its traversal stack size,
    /// [`stack_bucket`] of what the tree needs, so that scenes whose trees differ a little
    /// share a variant (and the driver's disk cache serves the next one).
    pub bvh: Option<u32>,
    /// The packed scene has a tree, which holds every primitive of a bounded kind: the flat
    /// loops' counts in `params` are zero for them, so those kinds have no flat loop (dead
    /// code the driver would compile: a quarter of a mesh scene's compile on Mesa 25). Only
    /// where [`Self::tree`] holds; the generic variant of a scene without a tree keeps them
    /// ([`Self::flat_loop`]).
    pub tree_only: bool,
    /// The variant for a tile's later dispatches: pixels that ran out of loop budget go on
    /// from resume records, and save them again (a tile's first dispatch has none).
    pub resumable: bool,
    /// The variant without records can run a tile's later dispatches too, beginning each
    /// suspended pixel's sample in progress again (src/gpu/plan.rs, `Work::resumed`). Set
    /// where pixels are expected to suspend (an adapter with a loop cap, a chosen budget):
    /// the code costs compile time, and elsewhere a suspended pixel goes to the resumable
    /// variant at once. The resumable variant always has it.
    pub restart: bool,
    /// One call site of the query in the step loop for the closest hit and the shadows (the
    /// light loop only opens the next light's query), so that the driver compiles one copy of
    /// the traversal instead of two. It shortens Mesa 25's driver compile at the same warm
    /// speed and slows Mesa 22 down warm (docs/speed-and-parity.md, "Start-up and the two
    /// Mesa drivers", has the figures), so the host chooses it for BVH variants on Mesa 25's
    /// llvmpipe only ([`crate::gpu::GpuRenderer`]).
    pub one_query: bool,
    /// Closest hits and shadows through the adapter's ray queries (`[render] accel`,
    /// [`crate::Accel`]): spheres and triangles, and each instanced mesh, in acceleration
    /// structures whose candidates the shader tests with the project's own tests; planes in
    /// their flat loop. Never baked, no BVH of the shader's own.
    pub ray_query: bool,
    /// Adaptive supersampling ([`crate::adaptive`]): each invocation traces one camera sample
    /// at a point of the image (of the corner grid, or of a list in a buffer) instead of a
    /// pixel's samples.
    pub points: bool,
}

pub use crate::request::ShaderChoice;

/// The BVH's stack size as composed: `need` rounded up to a power of two, so that scenes whose
/// trees differ a little compile the same shader. A larger stack costs the variant without
/// records no compile time on lavapipe (measured: BVH stacks of 8, 19 and 64 entries compiled
/// alike on Mesa 25); it takes a little more private memory, resume record and loop-budget
/// slack, and the resumable variant copies it whole.
pub fn stack_bucket(need: u32) -> u32 {
    need.next_power_of_two()
}

/// The largest scene (spheres + planes + triangles) that [`ShaderChoice::Auto`] bakes.
pub const BAKE_LIMIT: usize = 64;

/// The largest scene (spheres + planes + triangles + lights) that [`ShaderChoice::Baked`]
/// bakes when asked to: the driver's compile grows faster than the scene (measured on
/// lavapipe with a cold cache, Mesa 25: 64 triangles 3.7 s and 227 MB at the peak, 128 8.6 s
/// and 361 MB, 256 30 s and 670 MB, 512 101 s and 1.5 GB; Mesa 22: 2.1, 4.9, 11.8 and 44 s),
/// so past this it is refused rather than left compiling for minutes.
pub const MAX_BAKED: usize = 256;

/// Whether `p` may be baked ([`MAX_BAKED`]); the refusal in words.
pub fn bakeable(p: &Packed) -> Result<(), String> {
    let n = primitive::total(p) + p.lights.len();
    if n > MAX_BAKED {
        return Err(format!(
            "--shader baked writes the scene into the shader's code, and this one has {n} \
             primitives and lights, past the {MAX_BAKED} that compile in bounded time and memory \
             (512 took 101 s and 1.5 GB of driver compile on lavapipe); use --shader auto or \
             specialised"
        ));
    }
    Ok(())
}

impl ShaderKey {
    /// The key for a packed scene: only materials that some object uses count.
    pub fn for_scene(p: &Packed) -> ShaderKey {
        let used = Primitive::ALL
            .iter()
            .flat_map(|k| k.materials(p))
            // An instance's material replaces its mesh's (NO_MATERIAL, none, is no index).
            .chain(p.instances.iter().map(|i| i.material))
            .filter_map(|m| p.materials.get(m as usize));
        let (mut mirror, mut refractive, mut fresnel, mut checker) = (false, false, false, false);
        for m in used {
            checker |= m.checker_size > 0.0;
            mirror |= m.kind == kind::MIRROR;
            refractive |= m.kind == kind::REFRACTIVE;
            fresnel |= m.kind == kind::REFRACTIVE && m.fresnel != 0;
        }
        let depth = p.params.max_depth;
        let secondary = (mirror || refractive) && depth > 0;
        let has = |k: Primitive| k.count(p) > 0;
        ShaderKey {
            kinds: Primitive::ALL
                .into_iter()
                .fold(Kinds::default(), |s, k| s.with(k, has(k))),
            smooth: !p.smooth.is_empty(),
            instances: !p.instances.is_empty(),
            lights: !p.lights.is_empty(),
            secondary,
            refractive: secondary && refractive,
            fresnel: secondary && fresnel,
            checker,
            // Exactly what max_depth needs: a state record holds the stack whole, and copying
            // a larger one costs the resumable variant's compile (with a bucket of 64 for
            // max_depth 40, a cold render took 79 s on Mesa 22.3, against 32 s with 41).
            stack_size: if secondary && fresnel { depth + 1 } else { 1 },
            naive_sphere: p.numerics.sphere == SphereFormula::Naive,
            fixed_offset: match p.numerics.offset {
                RayOffset::Scaled => None,
                RayOffset::Fixed(e) => Some((e as f32).to_bits()),
            },
            baked: None,
            // The wide tree's traversal stacks up to three children per level.
            bvh: (!p.wide.is_empty()).then_some(stack_bucket(3 * p.wide_depth.max(1) + 1)),
            // (Only where the params say so: a kind whose flat count is not zero keeps its loop.)
            tree_only: !p.wide.is_empty()
                && Primitive::ALL
                    .iter()
                    .all(|&k| !k.bounded() || k.flat_count(p) == 0),
            resumable: false,
            restart: false,
            one_query: false,
            ray_query: false,
            // An adaptive scene's params name its lattice (layout::pack).
            points: p.params.point_side != 0,
        }
    }

    /// This key on the hardware traversal: no baked scene and no BVH of its own, which the
    /// acceleration structures replace.
    pub fn with_ray_query(self) -> ShaderKey {
        ShaderKey {
            ray_query: true,
            baked: None,
            bvh: None,
            one_query: false,
            ..self
        }
    }

    /// Whether the variant has primitives of kind `k` (their code, loop and binding).
    pub fn has(&self, k: Primitive) -> bool {
        self.kinds.has(k)
    }

    /// Whether kind `k` has a flat loop: every kind the variant has, but the bounded ones
    /// where the tree holds them all ([`Self::tree_only`]).
    pub fn flat_loop(&self, k: Primitive) -> bool {
        self.has(k) && !(k.bounded() && self.tree_only && self.tree())
    }

    /// This key with kind `k` on or off.
    pub fn with(self, k: Primitive, on: bool) -> ShaderKey {
        ShaderKey {
            kinds: self.kinds.with(k, on),
            ..self
        }
    }

    /// Whether a tree's leaves name their primitives in a reference list (bvh_refs): where a
    /// tree kind other than triangles (whose code is 0) or an instance is in the BVH;
    /// triangles alone are stored in the order the leaves name them.
    pub fn refs(&self) -> bool {
        let coded = Primitive::ALL
            .iter()
            .any(|&k| self.has(k) && k.ref_code().is_some_and(|c| c != 0));
        self.bvh.is_some() && !self.ray_query && (coded || self.instances)
    }

    /// Whether spheres and triangles are found through a tree: the BVH or the structures.
    pub fn tree(&self) -> bool {
        self.baked.is_none() && (self.bvh.is_some() || self.ray_query)
    }

    /// `base` with every primitive kind and material feature on and a stack of `stack_size`.
    pub fn full(stack_size: u32, base: ShaderKey) -> ShaderKey {
        ShaderKey {
            kinds: Kinds::ALL,
            lights: true,
            secondary: true,
            refractive: true,
            fresnel: true,
            checker: true,
            stack_size,
            ..base
        }
    }

    /// The key of `choice` for a packed scene.
    pub fn choose(p: &Packed, choice: ShaderChoice) -> ShaderKey {
        let specialised = ShaderKey::for_scene(p);
        let primitives = primitive::total(p);
        match choice {
            ShaderChoice::Generic => ShaderKey {
                // A tree deeper than 64 levels needs its own stack size.
                bvh: Some(specialised.bvh.unwrap_or(1).max(64)),
                ..ShaderKey::full(crate::scene::limits::MAX_DEPTH + 1, specialised)
            },
            ShaderChoice::Specialised => specialised,
            // Instances are found through their trees: a baked shader has none.
            ShaderChoice::Auto | ShaderChoice::Baked if specialised.instances => specialised,
            ShaderChoice::Auto if primitives > BAKE_LIMIT => specialised,
            ShaderChoice::Auto | ShaderChoice::Baked => ShaderKey {
                baked: Some(crate::gpu::bake::fingerprint(p)),
                bvh: None,
                ..specialised
            },
        }
    }

    pub(super) fn flags(&self) -> Vec<(&'static str, bool)> {
        let bvh = self.bvh.is_some() && self.baked.is_none() && !self.ray_query;
        let kinds = Primitive::ALL.map(|k| (k.flag(), self.has(k)));
        let mut flags = vec![
            ("INSTANCES", self.tree() && self.instances),
            ("TREE", self.tree()),
            ("RAY_QUERY", self.ray_query && self.baked.is_none()),
            // Leaves name their entries in bvh_refs (triangles alone are stored in leaf order).
            ("REFS", bvh && self.refs()),
            ("ONE_QUERY", self.one_query),
            ("RESUMABLE", self.resumable),
            ("RESTART", self.restart || self.resumable),
            ("BVH", bvh),
            ("BAKED", self.baked.is_some()),
            ("NAIVE_SPHERE", self.naive_sphere),
            ("FIXED_OFFSET", self.fixed_offset.is_some()),
            ("SMOOTH", self.smooth),
            ("LIGHTS", self.lights),
            ("SECONDARY", self.secondary),
            ("REFRACTIVE", self.refractive),
            ("FRESNEL", self.fresnel),
            ("CHECKER", self.checker),
            ("POINTS", self.points),
        ];
        flags.extend(kinds);
        flags
    }
}

/// A set of primitive kinds, one bit per kind of [`Primitive::ALL`] (in its order).
#[derive(Clone, Copy, Default, PartialEq, Eq, Hash)]
pub struct Kinds(u8);

impl Kinds {
    /// Every kind.
    pub const ALL: Kinds = Kinds((1 << Primitive::ALL.len()) - 1);

    fn bit(k: Primitive) -> u8 {
        let i = Primitive::ALL.iter().position(|&x| x == k).unwrap_or(0);
        1 << i
    }

    /// Whether `k` is in the set.
    pub fn has(self, k: Primitive) -> bool {
        self.0 & Kinds::bit(k) != 0
    }

    /// The set with `k` in or out.
    pub fn with(self, k: Primitive, on: bool) -> Kinds {
        if on {
            Kinds(self.0 | Kinds::bit(k))
        } else {
            Kinds(self.0 & !Kinds::bit(k))
        }
    }
}

impl std::fmt::Debug for Kinds {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let names: Vec<&str> = (Primitive::ALL.iter())
            .filter(|&&k| self.has(k))
            .map(|k| k.name())
            .collect();
        write!(f, "{{{}}}", names.join(", "))
    }
}
