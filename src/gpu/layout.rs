//! The only place where GPU bytes are defined: `#[repr(C)]` Pod structs with the same names and
//! fields as those of `shaders/types.wgsl`, every padding field explicit, and [`pack`], which
//! turns a [`Scene`] into them.
//!
//! Positions are made camera-relative in f64 before they are rounded to f32: a scene far from
//! the origin keeps the precision of one near it, since what matters to the image is where
//! things are relative to the eye.
#![allow(unsafe_code)] // bytemuck's derives emit `unsafe impl Pod`; they check the layout.

use bytemuck::{Pod, Zeroable};
use glam::DVec3;

use crate::scene::{MaterialKind, Numerics, Scene, Shape};
use crate::{Error, Result};

/// Per-render settings and the camera frame, one uniform read by the trace shader.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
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
    /// This dispatch traces samples `sample_start .. sample_start + sample_count`.
    pub sample_start: u32,
    pub sample_count: u32,
    /// Nodes of the 4-wide BVH (0: none; spheres and triangles are then tested in flat loops, whose
    /// counts are zeroed while a BVH holds them).
    pub n_nodes: u32,
    /// What one invocation may spend on loop iterations in this dispatch (src/gpu/budget.rs).
    pub budget: u32,
    /// Where camera rays start: zero, unless the scene is packed in world coordinates.
    pub eye: [f32; 3],
    /// How the dispatch begins each pixel: 0 at the first sample; 1 the suspended ones from
    /// their resume records; 2 the suspended ones at their sample in progress (the dispatch
    /// before had no records).
    pub resume: u32,
}

/// What one dispatch leaves for one pixel: the sum of the colours of the samples the pixel
/// finished so far (final in the dispatch that finishes it), the rays it traced, the loop
/// budget it spent, whether it suspended (its state saved for the next dispatch), the rays it
/// had to give up (0 by construction) and the samples it finished in this dispatch.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct PixelOut {
    pub sum: [f32; 3],
    pub rays: u32,
    pub loops: u32,
    pub suspended: u32,
    pub lost: u32,
    pub done: u32,
    /// BVH nodes visited and primitives tested in this dispatch.
    pub nodes: u32,
    pub prims: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// A sphere (camera-relative centre).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct Sphere {
    pub center: [f32; 3],
    pub radius: f32,
    pub material: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

/// An infinite plane (camera-relative point, unit normal).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct Plane {
    pub point: [f32; 3],
    pub material: u32,
    pub normal: [f32; 3],
    pub _pad0: u32,
}

/// A triangle (camera-relative vertices) and its unit winding normal, computed in f64 and
/// stored octahedron-encoded in 2 x 16 bits (`normal_oct`, see [`encode_normal`]), which keeps
/// a triangle at 48 bytes. Computing the normal in the shader from the f32 vertices instead
/// would turn a needle triangle's normal into noise.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct Triangle {
    pub v0: [f32; 3],
    pub material: u32,
    pub v1: [f32; 3],
    pub normal_oct: u32,
    pub v2: [f32; 3],
    pub _pad0: u32,
}

/// A unit vector as two 16-bit signed-normalised numbers on the octahedron (Cigolle et al.,
/// "A Survey of Efficient Representations for Independent Unit Vectors", JCGT 2014): at most
/// about 6e-5 radians off, far below 1/255 in any shading term. The shader decodes it with
/// `unpack2x16snorm` (shaders/intersect.wgsl, `decode_normal`).
pub fn encode_normal(n: DVec3) -> u32 {
    let l1 = n.x.abs() + n.y.abs() + n.z.abs();
    if !(l1 > 0.0 && l1.is_finite()) {
        return encode_normal(DVec3::Z);
    }
    let (mut x, mut y) = (n.x / l1, n.y / l1);
    if n.z < 0.0 {
        let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
        (x, y) = ((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y));
    }
    let q = |v: f64| ((v.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    q(x) | (q(y) << 16)
}

/// The inverse of [`encode_normal`], as the shader computes it (for tests).
pub fn decode_normal(bits: u32) -> DVec3 {
    let s = |v: u16| (v as i16 as f64 / 32767.0).clamp(-1.0, 1.0);
    let (x, y) = (s(bits as u16), s((bits >> 16) as u16));
    let mut n = DVec3::new(x, y, 1.0 - x.abs() - y.abs());
    let t = (-n.z).max(0.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

/// A material; `kind` is 0 diffuse, 1 mirror, 2 refractive.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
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
}

/// A point light (camera-relative position) with radiance = color * intensity.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct Light {
    pub position: [f32; 3],
    pub _pad0: u32,
    pub radiance: [f32; 3],
    pub _pad1: u32,
}

/// A node of the flattened binary BVH (see [`crate::bvh`]; the host's, collapsed into
/// [`WideNode`]s for the GPU): bounds rounded outwards to f32,
/// camera-relative; `count == 0` for an interior node whose children are `first` and
/// `first + 1`, else a leaf of `count` entries of `refs` from `first`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[allow(missing_docs)]
pub struct BvhNode {
    pub min: [f32; 3],
    pub first: u32,
    pub max: [f32; 3],
    pub count: u32,
}

/// A node of the 4-wide tree the GPU traverses, collapsed from the binary BVH: the boxes of up
/// to four children side by side (structure of arrays), and what each child is: a node index,
/// or [`WIDE_LEAF`] | (count - 1) << 28 | the first reference of a leaf. An unused slot has an
/// empty box (lo > hi), which no ray enters.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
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

/// The top bit of a [`WideNode`] child: a leaf.
pub const WIDE_LEAF: u32 = 1 << 31;

/// Collapses the binary tree (root 0, children of an inner node at `first` and `first + 1`)
/// into 4-wide nodes: each takes its binary node's children and opens the largest inner one
/// among them until it has four. Returns the nodes and the depth of the wide tree.
pub fn collapse(nodes: &[BvhNode]) -> (Vec<WideNode>, u32) {
    fn area(n: &BvhNode) -> f32 {
        let d = [
            n.max[0] - n.min[0],
            n.max[1] - n.min[1],
            n.max[2] - n.min[2],
        ];
        d[0] * d[1] + d[1] * d[2] + d[2] * d[0]
    }
    fn build(nodes: &[BvhNode], at: usize, out: &mut Vec<WideNode>) -> (u32, u32) {
        let index = out.len();
        out.push(WideNode {
            lo_x: [f32::INFINITY; 4],
            lo_y: [f32::INFINITY; 4],
            lo_z: [f32::INFINITY; 4],
            hi_x: [f32::NEG_INFINITY; 4],
            hi_y: [f32::NEG_INFINITY; 4],
            hi_z: [f32::NEG_INFINITY; 4],
            child: [0; 4],
        });
        let n = &nodes[at];
        let mut slots: Vec<usize> = if n.count > 0 {
            vec![at]
        } else {
            vec![n.first as usize, n.first as usize + 1]
        };
        while slots.len() < 4 {
            let Some((k, _)) = slots
                .iter()
                .enumerate()
                .filter(|(_, s)| nodes[**s].count == 0)
                .max_by(|a, b| area(&nodes[*a.1]).total_cmp(&area(&nodes[*b.1])))
            else {
                break;
            };
            let s = slots.remove(k);
            let f = nodes[s].first as usize;
            slots.insert(k, f + 1);
            slots.insert(k, f);
        }
        let mut depth = 1;
        for (k, &s) in slots.iter().enumerate() {
            let c = &nodes[s];
            let w = &mut out[index];
            (w.lo_x[k], w.lo_y[k], w.lo_z[k]) = (c.min[0], c.min[1], c.min[2]);
            (w.hi_x[k], w.hi_y[k], w.hi_z[k]) = (c.max[0], c.max[1], c.max[2]);
            let child = if c.count > 0 {
                WIDE_LEAF | (c.count - 1) << 28 | c.first
            } else {
                let (i, d) = build(nodes, s, out);
                depth = depth.max(1 + d);
                i
            };
            out[index].child[k] = child;
        }
        (index as u32, depth)
    }
    if nodes.is_empty() {
        return (Vec::new(), 0);
    }
    let mut out = Vec::new();
    let (_, depth) = build(nodes, 0, &mut out);
    (out, depth)
}

/// The top bit of a BVH reference: set for a sphere, clear for a triangle; the other bits
/// index `spheres` or `triangles`.
pub const REF_SPHERE: u32 = 1 << 31;

/// Material kind codes shared with the shader (`KIND_*` in types.wgsl).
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
    /// Depth of `wide`.
    pub wide_depth: u32,
}

fn f3(v: DVec3) -> [f32; 3] {
    v.as_vec3().to_array()
}

/// Packs a (valid) scene, every position relative to the camera.
pub fn pack(scene: &Scene) -> Result<Packed> {
    scene.validate()?;
    let basis = scene
        .camera
        .basis()
        .map_err(|e| Error::Invalid(format!("camera: {e}")))?;
    let r = &scene.render;
    // Camera-relative unless asked not to (a measurement of what it buys).
    let eye = if r.numerics.camera_relative {
        scene.camera.position
    } else {
        DVec3::ZERO
    };
    let mut p = Packed {
        params: Params {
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
            samples: r.samples,
            max_depth: r.max_depth,
            eye: f3(scene.camera.position - eye),
            ..Params::default()
        },
        numerics: r.numerics,
        ..Packed::default()
    };
    p.materials = scene
        .materials
        .iter()
        .map(|m| {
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
                ..Material::default()
            }
        })
        .collect();
    p.lights = scene
        .lights
        .iter()
        .map(|l| Light {
            position: f3(l.position - eye),
            radiance: f3(l.radiance()),
            ..Light::default()
        })
        .collect();
    let use_bvh = crate::bvh::wanted(&scene.objects);
    // What each object became: its BVH reference code (spheres and triangles).
    let mut code: Vec<Option<u32>> = Vec::with_capacity(scene.objects.len());
    for o in &scene.objects {
        let material = o.material.0 as u32;
        code.push(match &o.shape {
            Shape::Sphere { .. } => Some(REF_SPHERE | p.spheres.len() as u32),
            Shape::Triangle { .. } => Some(p.triangles.len() as u32),
            Shape::Plane { .. } => None,
        });
        match &o.shape {
            Shape::Sphere { center, radius } => p.spheres.push(Sphere {
                center: f3(*center - eye),
                radius: *radius as f32,
                material,
                ..Sphere::default()
            }),
            Shape::Plane { point, normal } => p.planes.push(Plane {
                point: f3(*point - eye),
                material,
                normal: f3(normal.normalize()),
                ..Plane::default()
            }),
            Shape::Triangle {
                vertices: [a, b, c],
            } => {
                let n = (*b - *a).cross(*c - *a);
                let degenerate = n.length_squared() == 0.0 || !n.is_finite();
                // A flat loop leaves degenerate triangles out; a BVH keeps them so that its
                // references stay those of the CPU's tree (they are never hit either way).
                if degenerate && !use_bvh {
                    continue;
                }
                p.triangles.push(Triangle {
                    v0: f3(*a - eye),
                    material,
                    v1: f3(*b - eye),
                    normal_oct: if degenerate {
                        encode_normal(DVec3::Z)
                    } else {
                        encode_normal(n.normalize())
                    },
                    v2: f3(*c - eye),
                    ..Triangle::default()
                });
            }
        }
    }
    p.params.n_spheres = p.spheres.len() as u32;
    p.params.n_planes = p.planes.len() as u32;
    p.params.n_triangles = p.triangles.len() as u32;
    p.params.n_lights = p.lights.len() as u32;
    if use_bvh {
        // The CPU reference builds the same tree from the same objects.
        let bvh = crate::bvh::Bvh::build(&scene.objects);
        let down = |v: f64| {
            let f = v as f32;
            if f as f64 > v { f.next_down() } else { f }
        };
        let up = |v: f64| {
            let f = v as f32;
            if (f as f64) < v { f.next_up() } else { f }
        };
        p.nodes = bvh
            .nodes
            .iter()
            .map(|n| {
                let (lo, hi) = (n.bounds.min - eye, n.bounds.max - eye);
                BvhNode {
                    min: [down(lo.x), down(lo.y), down(lo.z)],
                    first: n.first,
                    max: [up(hi.x), up(hi.y), up(hi.z)],
                    count: n.count,
                }
            })
            .collect();
        // Spheres and triangles are stored in the order the leaves name them, so that a leaf's
        // primitives lie side by side in memory (at a million triangles the scene is far larger
        // than the caches of a CPU running lavapipe).
        let (mut spheres, mut triangles) = (Vec::new(), Vec::new());
        p.refs = bvh
            .refs
            .iter()
            .map(|&i| match code[i as usize] {
                Some(c) if c & REF_SPHERE != 0 => {
                    spheres.push(p.spheres[(c & !REF_SPHERE) as usize]);
                    REF_SPHERE | (spheres.len() as u32 - 1)
                }
                Some(c) => {
                    triangles.push(p.triangles[c as usize]);
                    triangles.len() as u32 - 1
                }
                None => 0,
            })
            .collect();
        (p.spheres, p.triangles) = (spheres, triangles);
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
        p.params.n_nodes = p.wide.len() as u32;
        // The flat loops skip what the tree holds.
        p.params.n_spheres = 0;
        p.params.n_triangles = 0;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedral_normals_round_trip_within_1e4() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            // A spiral over the sphere, both hemispheres and the poles.
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 2000.0;
            let phi = i as f64 * 2.399963;
            let r = (1.0 - z * z).sqrt();
            let n = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            worst = worst.max(decode_normal(encode_normal(n)).angle_between(n));
        }
        for n in [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            -DVec3::Y,
            -DVec3::Z,
        ] {
            worst = worst.max(decode_normal(encode_normal(n)).angle_between(n));
        }
        assert!(worst < 1e-4, "{worst}");
    }
}
