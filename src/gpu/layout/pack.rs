//! [`pack`]: a [`Scene`] turned into the structs the shaders read.

use glam::DVec3;

use super::{
    BvhNode, Instance, Light, Material, Params, Plane, SmoothNormals, Sphere, Triangle, WideNode,
    collapse, encode_normal,
};
use crate::scene::{MaterialKind, Numerics, Scene, Shape};
use crate::{Error, Result};

mod meshes;
use meshes::attach_meshes;

/// Bits of a tree reference's kind field, above its index: 8 codes, one of them the
/// instance's.
pub const REF_KIND_BITS: u32 = 3;

/// The shift of a tree reference's kind field.
pub const REF_KIND_SHIFT: u32 = 32 - REF_KIND_BITS;

/// A tree reference of kind code `code` (a kind's `Primitive::ref_code`) and index `i`.
pub fn reference(code: u32, i: u32) -> u32 {
    (code << REF_KIND_SHIFT) | i
}

/// The top bit of a BVH reference: set for a sphere, clear for a triangle; the other bits
/// index `spheres` or `triangles`.
pub const REF_SPHERE: u32 = 1 << 31;

/// The bit of a top-level BVH reference that names an instance (its index below it).
pub const REF_INSTANCE: u32 = 1 << 30;

/// An entry of the shader's traversal stack that marks where the traversal of an instance's
/// mesh ends (the instance's index below it): node indices are below 2^29, leaf codes have
/// the top bit set, so the top three bits 011 name nothing else.
pub const MARK_EXIT: u32 = 0x6000_0000;

/// An [`Instance`]'s `material` when its triangles keep their mesh's.
pub const NO_MATERIAL: u32 = u32::MAX;

/// Material kind codes shared with the shader (`KIND_*` in the shaders, composed from these values).
pub mod kind {
    /// Local term only.
    pub const DIFFUSE: u32 = 0;
    /// Reflects.
    pub const MIRROR: u32 = 1;
    /// Refracts (and reflects under total internal reflection or with fresnel).
    pub const REFRACTIVE: u32 = 2;
}

/// A scene in GPU form. `params` has the tile fields zeroed; the renderer sets them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Packed {
    /// Settings, camera frame and object counts.
    pub params: Params,
    /// All materials, indexed by the primitives' `material`.
    pub materials: Vec<Material>,
    /// All lights.
    pub lights: Vec<Light>,
    /// All spheres.
    pub spheres: Vec<Sphere>,
    /// All planes.
    pub planes: Vec<Plane>,
    /// All triangles that can be hit (degenerate ones, which never are, are left out).
    pub triangles: Vec<Triangle>,
    /// The vertex normals of every triangle, in the order of `triangles`, when some triangle
    /// is smooth ([`Shape::SmoothTriangle`]); empty otherwise (a scene pays for them only
    /// when it shades with them).
    pub smooth: Vec<SmoothNormals>,
    /// The numerical methods the shader is composed with.
    pub numerics: Numerics,
    /// The BVH over spheres and triangles, for scenes of more than
    /// [`crate::bvh::MIN_PRIMITIVES`] of them (empty otherwise), with f32 boxes rounded
    /// outwards; the GPU gets it collapsed into `wide`.
    pub nodes: Vec<BvhNode>,
    /// Leaf entries of the BVH: [`REF_SPHERE`] | sphere index, or a triangle index.
    pub refs: Vec<u32>,
    /// Depth of the BVH (its traversal stack needs one entry less).
    pub bvh_depth: u32,
    /// The 4-wide tree the GPU traverses ([`collapse`] of `nodes`), and its depth.
    pub wide: Vec<WideNode>,
    /// Depth of `wide`: with instances, of the top-level tree and the deepest mesh's tree
    /// together, and one more (the entries an instance's entry and exit push).
    pub wide_depth: u32,
    /// The instances (empty without): the top-level tree names them, their meshes' trees
    /// follow it in `wide` and their triangles follow the objects' in `triangles`.
    pub instances: Vec<Instance>,
    /// For each instance, the map from its mesh's stored space into the scene's (relative to
    /// its origin), as the 3x4 row-major matrix of a top-level acceleration structure: the
    /// hardware traversal's placement (its own tests use the inverse in `instances`).
    pub placements: Vec<[f32; 12]>,
    /// The triangles of the scene's own objects: the first `loose_triangles` of `triangles`
    /// (the instanced meshes' follow).
    pub loose_triangles: u32,
}

fn f3(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

/// Packs a (valid) scene, every position relative to the scene's own origin
/// ([`crate::rules::origin`]), which the camera moves only where it changes which things are
/// near it: the frames of a camera move differ otherwise only in `params`, so they share one
/// baked shader.
pub fn pack(scene: &Scene) -> Result<Packed> {
    pack_tree(scene, false)
}

/// [`fn@pack`], with the BVH's order and references made whatever the scene's size where
/// `tree` is set: the hardware traversal's structures are built from them.
pub fn pack_tree(scene: &Scene, tree: bool) -> Result<Packed> {
    // Placed unless asked not to (a measurement of what it buys).
    let origin = match scene.render.numerics.camera_relative {
        true => crate::rules::origin(scene),
        false => DVec3::ZERO,
    };
    pack_at(scene, tree, origin)
}

/// [`pack_tree`] relative to `origin`, the scene's [`crate::rules::origin`] (or the world's,
/// packed unplaced) where the caller has it already (the renderer's refusals work it out).
pub fn pack_at(scene: &Scene, tree: bool, origin: DVec3) -> Result<Packed> {
    scene.validate()?;
    let basis = scene
        .camera
        .basis()
        .map_err(|e| Error::Invalid(format!("camera: {e}")))?;
    let r = &scene.render;
    let mut p = Packed {
        params: params(scene, &basis, origin),
        numerics: r.numerics,
        ..Packed::default()
    };
    p.materials = scene
        .materials
        .iter()
        .map(|m| material(m, origin))
        .collect();
    p.lights = scene
        .lights
        .iter()
        .map(|l| Light {
            position: f3(l.position - origin),
            radiance: f3(l.radiance()),
            ..Light::default()
        })
        .collect();
    let use_bvh = tree || crate::bvh::scene_wanted(scene);
    let code = objects(&mut p, scene, origin, use_bvh, any_smooth(scene));
    p.params.n_spheres = p.spheres.len() as u32;
    p.params.n_planes = p.planes.len() as u32;
    p.params.n_triangles = p.triangles.len() as u32;
    p.loose_triangles = p.triangles.len() as u32;
    p.params.n_lights = p.lights.len() as u32;
    // A tree reference holds a primitive's index in its low 29 bits, under the kind's code
    // (REF_KIND_BITS); no device's buffers hold that many anyway.
    let most = p.spheres.len().max(p.planes.len()).max(p.triangles.len());
    if most >= 1 << 29 {
        return Err(Error::Limits(format!(
            "the scene has {most} primitives of one kind; the GPU backend takes fewer than 2^29"
        )));
    }
    if use_bvh {
        attach_bvh(&mut p, scene, origin, &code)?;
    }
    Ok(p)
}

/// The settings and camera frame of `scene`, the eye at `scene.camera.position - origin`.
fn params(scene: &Scene, basis: &crate::scene::CameraBasis, origin: DVec3) -> Params {
    let r = &scene.render;
    Params {
        right: f3(basis.right),
        tan_half_fov: basis.tan_half_fov as f32,
        up: f3(basis.up),
        aspect: (r.width as f64 / r.height as f64) as f32,
        forward: f3(basis.forward),
        background: f3(r.background),
        min_weight: r.min_weight as f32,
        ambient: f3(r.ambient),
        width: r.width,
        height: r.height,
        // An adaptive render traces one sample per invocation, at a lattice point.
        samples: if r.is_adaptive() { 1 } else { r.samples },
        point_side: if r.is_adaptive() {
            r.samples_per_side()
        } else {
            0
        },
        max_depth: r.max_depth,
        eye: f3(scene.camera.position - origin),
        ..Params::default()
    }
}

/// The GPU form of a material, of a scene packed relative to `origin`.
fn material(m: &crate::scene::Material, origin: DVec3) -> Material {
    let (kind, ior, fresnel) = match m.kind {
        MaterialKind::Diffuse => (kind::DIFFUSE, 1.0, false),
        MaterialKind::Mirror => (kind::MIRROR, 1.0, false),
        MaterialKind::Refractive { ior, fresnel } => (kind::REFRACTIVE, ior, fresnel),
    };
    Material {
        color: f3(m.color),
        kind,
        tint: f3(m.tint),
        ior: ior as f32,
        ambient: m.ambient as f32,
        diffuse: m.diffuse as f32,
        specular: m.specular as f32,
        shininess: m.shininess as f32,
        shadow: m.shadow as u32,
        fresnel: fresnel as u32,
        checker: m.checker.map_or([0.0; 3], |c| f3(c.color)),
        checker_size: m.checker.map_or(0.0, |c| c.size as f32),
        checker_shift: m.checker.map_or([0.0; 3], |c| f3(c.shifted(origin).shift)),
        // Every field spelled out: a new one is a compile error here, not a silent zero.
        _pad0: 0,
        _pad1: 0,
        _pad2: 0,
    }
}

/// Packs the objects into `p`'s primitive lists; returns for each object its BVH reference
/// code (spheres and triangles; planes have none).
fn objects(
    p: &mut Packed,
    scene: &Scene,
    origin: DVec3,
    use_bvh: bool,
    smooth: bool,
) -> Vec<Option<u32>> {
    // What each object became: its BVH reference code (spheres and triangles).
    let mut code: Vec<Option<u32>> = Vec::with_capacity(scene.objects.len());
    for (object, o) in scene.objects.iter().enumerate() {
        let material = o.material.0 as u32;
        let object = object as u32;
        code.push(match &o.shape {
            Shape::Sphere { .. } => Some(REF_SPHERE | p.spheres.len() as u32),
            Shape::Triangle { .. } | Shape::SmoothTriangle { .. } => Some(p.triangles.len() as u32),
            Shape::Plane { .. } => None,
        });
        match &o.shape {
            Shape::Sphere { center, radius } => p.spheres.push(Sphere {
                center: f3(*center - origin),
                radius: *radius as f32,
                material,
                object,
                ..Sphere::default()
            }),
            Shape::Plane { point, normal } => p.planes.push(Plane {
                point: f3(*point - origin),
                material,
                normal: f3(normal.normalize()),
                object,
            }),
            Shape::Triangle { .. } | Shape::SmoothTriangle(..) => {
                let Some([a, b, c]) = o.shape.triangle() else {
                    continue;
                };
                let (degenerate, normal_oct) = winding_normal(&[*a, *b, *c]);
                // A flat loop leaves degenerate triangles out; a BVH keeps them so that its
                // references stay those of the CPU's tree (they are never hit either way).
                if degenerate && !use_bvh {
                    continue;
                }
                p.triangles.push(Triangle {
                    v0: f3(*a - origin),
                    material,
                    v1: f3(*b - origin),
                    normal_oct,
                    v2: f3(*c - origin),
                    object,
                });
                if smooth {
                    // Shaded flat (a flat triangle, or a smooth one by the CPU's rule): its
                    // own normal three times, which the shader reads as "flat".
                    let [n0, n1, n2] = match &o.shape {
                        Shape::SmoothTriangle(t)
                            if !crate::rules::shades_flat(&t.vertices, &t.normals) =>
                        {
                            t.normals.map(|n| encode_normal(n.normalize()))
                        }
                        _ => [normal_oct; 3],
                    };
                    p.smooth.push(SmoothNormals { n0, n1, n2 });
                }
            }
        }
    }
    code
}

/// Whether the triangle is degenerate, and its unit winding normal (+Z for a degenerate one),
/// computed in f64 and encoded.
fn winding_normal(t: &[DVec3; 3]) -> (bool, u32) {
    let n = (t[1] - t[0]).cross(t[2] - t[0]);
    let degenerate = n.length_squared() == 0.0 || !n.is_finite();
    let normal = if degenerate { DVec3::Z } else { n.normalize() };
    (degenerate, encode_normal(normal))
}

/// Whether some triangle, an object or one an instance places, is smooth: then every
/// triangle gets vertex normals.
fn any_smooth(scene: &Scene) -> bool {
    scene
        .objects
        .iter()
        .any(|o| matches!(o.shape, Shape::SmoothTriangle { .. }))
        || placed_meshes(scene)
            .iter()
            .any(|&m| scene.meshes[m].normals.is_some())
}

/// The meshes some instance places, in the order of their ids.
fn placed_meshes(scene: &Scene) -> Vec<usize> {
    let mut used = vec![false; scene.meshes.len()];
    for i in &scene.instances {
        used[i.mesh.0] = true;
    }
    (0..used.len()).filter(|&m| used[m]).collect()
}

/// The nodes of a host tree with f32 boxes rounded outwards, relative to `origin`.
fn f32_nodes(bvh: &crate::bvh::Bvh, origin: DVec3) -> Vec<BvhNode> {
    let down = |v: f64| {
        let f = v as f32;
        if f as f64 > v { f.next_down() } else { f }
    };
    let up = |v: f64| {
        let f = v as f32;
        if (f as f64) < v { f.next_up() } else { f }
    };
    bvh.nodes
        .iter()
        .map(|n| {
            let (lo, hi) = (n.bounds.min - origin, n.bounds.max - origin);
            BvhNode {
                min: [down(lo.x), down(lo.y), down(lo.z)],
                first: n.first,
                max: [up(hi.x), up(hi.y), up(hi.z)],
                count: n.count,
            }
        })
        .collect()
}

/// Builds the BVH over `scene`'s spheres, triangles and instances (the CPU reference builds
/// the same tree from the same objects), reorders them into the order its leaves name them and
/// collapses it into the wide tree the GPU traverses; with instances, appends each placed
/// mesh's triangles and tree ([`attach_meshes`]).
fn attach_bvh(p: &mut Packed, scene: &Scene, origin: DVec3, code: &[Option<u32>]) -> Result<()> {
    // The CPU reference builds the same tree from the same objects.
    let bvh = crate::bvh::top_level(scene);
    p.nodes = f32_nodes(&bvh, origin);
    // Spheres and triangles are stored in the order the leaves name them, so that a leaf's
    // primitives lie side by side in memory (at a million triangles the scene is far larger
    // than the caches of a CPU running lavapipe).
    let (mut spheres, mut triangles, mut smooth) = (Vec::new(), Vec::new(), Vec::new());
    p.refs = bvh
        .refs
        .iter()
        .map(|&i| match code.get(i as usize).copied().flatten() {
            _ if i & crate::bvh::INSTANCE != 0 => REF_INSTANCE | (i & !crate::bvh::INSTANCE),
            Some(c) if c & REF_SPHERE != 0 => {
                spheres.push(p.spheres[(c & !REF_SPHERE) as usize]);
                REF_SPHERE | (spheres.len() as u32 - 1)
            }
            Some(c) => {
                triangles.push(p.triangles[c as usize]);
                if let Some(n) = p.smooth.get(c as usize) {
                    smooth.push(*n);
                }
                triangles.len() as u32 - 1
            }
            None => 0,
        })
        .collect();
    (p.spheres, p.triangles, p.smooth) = (spheres, triangles, smooth);
    p.bvh_depth = bvh.depth() as u32;
    // A wide leaf holds its first reference in 28 bits (WIDE_LEAF and the count above).
    if p.refs.len() >= 1 << 28 {
        return Err(Error::Limits(format!(
            "the scene has {} spheres and triangles; the GPU's BVH holds at most {}",
            p.refs.len(),
            (1u32 << 28) - 1
        )));
    }
    (p.wide, p.wide_depth) = collapse(&p.nodes);
    if !scene.instances.is_empty() {
        attach_meshes(p, scene, origin)?;
    }
    p.params.n_nodes = p.wide.len() as u32;
    // The flat loops skip what the tree holds.
    p.params.n_spheres = 0;
    p.params.n_triangles = 0;
    Ok(())
}
