//! Composing the WGSL source for a scene: the shared pieces of `shaders/` joined in order, the
//! code for primitive kinds and materials the scene lacks left out (`//#if NAME` ... `//#else`
//! ... `//#endif` lines), and the bounce stack sized by a constant. A scene pays only for what
//! it contains, and pipelines are cached by the [`ShaderKey`].

use crate::layout::{Packed, kind};
use crate::scene::{RayOffset, SphereFormula};

const TYPES: &str = include_str!("../../shaders/types.wgsl");
const BINDINGS: &str = include_str!("../../shaders/bindings.wgsl");
const RNG: &str = include_str!("../../shaders/rng.wgsl");
const INTERSECT: &str = include_str!("../../shaders/intersect.wgsl");
const SHADE: &str = include_str!("../../shaders/shade.wgsl");
const TRACE: &str = include_str!("../../shaders/trace.wgsl");
const SAMPLES: &str = include_str!("../../shaders/samples.wgsl");

/// What the trace shader is specialised to: which primitive kinds and material features occur
/// in the scene, and how deep the bounce stack must be.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ShaderKey {
    /// The scene has spheres.
    pub spheres: bool,
    /// The scene has planes.
    pub planes: bool,
    /// The scene has (hittable) triangles.
    pub triangles: bool,
    /// The scene has lights.
    pub lights: bool,
    /// Some object is a mirror or refractive and max_depth > 0: secondary rays exist.
    pub secondary: bool,
    /// Some object is refractive.
    pub refractive: bool,
    /// Some refractive object has `fresnel = true` (a hit may spawn two rays).
    pub fresnel: bool,
    /// Entries of the pending-ray stack: 1, or max_depth + 1 with fresnel materials.
    pub stack_size: u32,
    /// The textbook sphere formula instead of the stable one (for measurements).
    pub naive_sphere: bool,
    /// A fixed ray offset (the bits of an f32 distance) instead of the scaled one.
    pub fixed_offset: Option<u32>,
    /// The scene's primitives and lights are compiled in ([`super::bake`]); the value is
    /// [`super::bake::fingerprint`] of what was baked.
    pub baked: Option<u64>,
    /// Spheres and triangles are found through a BVH; the value is its traversal stack size.
    pub bvh: Option<u32>,
    /// The variant for a tile's later dispatches: pixels that ran out of loop budget go on
    /// from resume records, and save them again (a tile's first dispatch has none).
    pub resumable: bool,
}

/// Which shader variant renders a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShaderChoice {
    /// Baked for scenes of at most [`BAKE_LIMIT`] primitives, specialised otherwise.
    #[default]
    Auto,
    /// One shader for every scene: every primitive kind and material feature, the deepest
    /// stack, the scene in storage buffers.
    Generic,
    /// Only the primitive kinds and material features the scene uses, the stack it needs,
    /// the scene in storage buffers.
    Specialised,
    /// Specialised, and the primitives and lights written into the source as constants.
    Baked,
}

/// The largest scene (spheres + planes + triangles) that [`ShaderChoice::Auto`] bakes.
pub const BAKE_LIMIT: usize = 64;

impl ShaderKey {
    /// The key for a packed scene: only materials that some object uses count.
    pub fn for_scene(p: &Packed) -> ShaderKey {
        let used = p
            .spheres
            .iter()
            .map(|s| s.material)
            .chain(p.planes.iter().map(|s| s.material))
            .chain(p.triangles.iter().map(|s| s.material))
            .filter_map(|m| p.materials.get(m as usize));
        let (mut mirror, mut refractive, mut fresnel) = (false, false, false);
        for m in used {
            mirror |= m.kind == kind::MIRROR;
            refractive |= m.kind == kind::REFRACTIVE;
            fresnel |= m.kind == kind::REFRACTIVE && m.fresnel != 0;
        }
        let depth = p.params.max_depth;
        let secondary = (mirror || refractive) && depth > 0;
        ShaderKey {
            spheres: !p.spheres.is_empty(),
            planes: !p.planes.is_empty(),
            triangles: !p.triangles.is_empty(),
            lights: !p.lights.is_empty(),
            secondary,
            refractive: secondary && refractive,
            fresnel: secondary && fresnel,
            stack_size: if secondary && fresnel { depth + 1 } else { 1 },
            naive_sphere: p.numerics.sphere == SphereFormula::Naive,
            fixed_offset: match p.numerics.offset {
                RayOffset::Scaled => None,
                RayOffset::Fixed(e) => Some((e as f32).to_bits()),
            },
            baked: None,
            // The wide tree's traversal stacks up to three children per level.
            bvh: (!p.wide.is_empty()).then_some(3 * p.wide_depth.max(1) + 1),
            resumable: false,
        }
    }

    /// The key of `choice` for a packed scene.
    pub fn choose(p: &Packed, choice: ShaderChoice) -> ShaderKey {
        let specialised = ShaderKey::for_scene(p);
        let primitives = p.spheres.len() + p.planes.len() + p.triangles.len();
        match choice {
            ShaderChoice::Generic => ShaderKey {
                spheres: true,
                planes: true,
                triangles: true,
                lights: true,
                secondary: true,
                refractive: true,
                fresnel: true,
                stack_size: crate::scene::limits::MAX_DEPTH + 1,
                // A tree deeper than 64 levels needs its own stack size.
                bvh: Some(specialised.bvh.unwrap_or(1).max(64)),
                ..specialised
            },
            ShaderChoice::Specialised => specialised,
            ShaderChoice::Auto if primitives > BAKE_LIMIT => specialised,
            ShaderChoice::Auto | ShaderChoice::Baked => ShaderKey {
                baked: Some(super::bake::fingerprint(p)),
                bvh: None,
                ..specialised
            },
        }
    }

    fn flags(&self) -> [(&'static str, bool); 12] {
        [
            ("RESUMABLE", self.resumable),
            ("BVH", self.bvh.is_some() && self.baked.is_none()),
            ("BAKED", self.baked.is_some()),
            ("NAIVE_SPHERE", self.naive_sphere),
            ("FIXED_OFFSET", self.fixed_offset.is_some()),
            ("SPHERES", self.spheres),
            ("PLANES", self.planes),
            ("TRIANGLES", self.triangles),
            ("LIGHTS", self.lights),
            ("SECONDARY", self.secondary),
            ("REFRACTIVE", self.refractive),
            ("FRESNEL", self.fresnel),
        ]
    }

    /// Every key the host can produce, up to the stack size (which only changes a constant):
    /// for validating all variants in tests.
    pub fn all(stack_sizes: &[u32]) -> Vec<ShaderKey> {
        let mut keys = Vec::new();
        for bits in 0u32..128 {
            let b = |i: u32| bits & (1 << i) != 0;
            let (secondary, refractive, fresnel) = (b(4), b(5), b(6));
            // refractive needs secondary, fresnel needs refractive: skip impossible keys.
            if (refractive && !secondary) || (fresnel && !refractive) {
                continue;
            }
            for &stack_size in stack_sizes {
                if !fresnel && stack_size != 1 {
                    continue;
                }
                keys.push(ShaderKey {
                    spheres: b(0),
                    planes: b(1),
                    triangles: b(2),
                    lights: b(3),
                    secondary,
                    refractive,
                    fresnel,
                    stack_size,
                    naive_sphere: false,
                    fixed_offset: None,
                    baked: None,
                    bvh: None,
                    resumable: false,
                });
            }
        }
        // The naive variants on the fullest key.
        let mut full = *keys.last().expect("at least one key");
        full.naive_sphere = true;
        keys.push(full);
        full.fixed_offset = Some(1e-4f32.to_bits());
        keys.push(full);
        full.bvh = Some(24);
        keys.push(full);
        full.spheres = false;
        keys.push(full);
        // Every key again as the resumable variant.
        let resumable: Vec<ShaderKey> = keys
            .iter()
            .map(|k| ShaderKey {
                resumable: true,
                ..*k
            })
            .collect();
        keys.extend(resumable);
        keys
    }
}

/// The trace shader's source for `key`; a baked key needs the packed scene it was made for.
pub fn trace_source(key: &ShaderKey, scene: Option<&Packed>) -> String {
    let mut src = format!(
        "// Composed by whitted for {key:?}\nconst STACK_SIZE: u32 = {}u;\n",
        key.stack_size
    );
    src.push_str(&format!(
        "const WG_X: u32 = {}u;\nconst WG_Y: u32 = {}u;\n",
        super::WORKGROUP[0],
        super::WORKGROUP[1]
    ));
    let (step, light) = super::budget::weights(key);
    src.push_str(&format!(
        "const BVH_STACK: u32 = {}u;\nconst STEP_WEIGHT: u32 = {step}u;\nconst LIGHT_WEIGHT: u32 = {light}u;\n",
        super::budget::bvh_stack(key)
    ));
    if let Some(bits) = key.fixed_offset {
        src.push_str(&format!(
            "const FIXED_OFFSET_DISTANCE: f32 = {:e};\n",
            f32::from_bits(bits)
        ));
    }
    for part in [TYPES, BINDINGS, RNG, INTERSECT, SHADE, TRACE] {
        src.push_str(&preprocess(part, &key.flags()));
        src.push('\n');
        if part == INTERSECT
            && key.baked.is_some()
            && let Some(p) = scene
        {
            src.push_str(&super::bake::code(p));
        }
    }
    src
}

/// The source of the sample-position entry point (rng.wgsl and its own bindings).
pub fn samples_source() -> String {
    format!("{RNG}\n{SAMPLES}")
}

/// Keeps or drops the lines between `//#if NAME`, `//#else` and `//#endif` (nestable).
/// The directives are trusted input (our own shader files); an unknown name counts as false.
fn preprocess(src: &str, flags: &[(&str, bool)]) -> String {
    let mut out = String::with_capacity(src.len());
    // Each open block: (whether its condition holds, whether the enclosing text is kept).
    let mut stack: Vec<(bool, bool)> = Vec::new();
    let mut keep = true;
    for line in src.lines() {
        let t = line.trim();
        if let Some(name) = t.strip_prefix("//#if ") {
            let cond = flags.iter().any(|(n, v)| *n == name.trim() && *v);
            stack.push((cond, keep));
            keep = keep && cond;
        } else if t == "//#else" {
            if let Some(&(cond, outer)) = stack.last() {
                keep = outer && !cond;
            }
        } else if t == "//#endif" {
            if let Some((_, outer)) = stack.pop() {
                keep = outer;
            }
        } else if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn preprocess_keeps_the_taken_branches() {
        let src = "a\n//#if X\nb\n//#if Y\nc\n//#else\nd\n//#endif\n//#else\ne\n//#endif\nf\n";
        assert_eq!(
            preprocess(src, &[("X", true), ("Y", false)]),
            "a\nb\nd\nf\n"
        );
        assert_eq!(preprocess(src, &[("X", true), ("Y", true)]), "a\nb\nc\nf\n");
        assert_eq!(preprocess(src, &[("X", false), ("Y", true)]), "a\ne\nf\n");
    }
}
