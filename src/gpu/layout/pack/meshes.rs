//! The instanced meshes of a packed scene: each placed mesh's triangles and tree after the
//! scene's own, and the instances that place them.

use glam::DVec3;

use super::super::{Instance, SmoothNormals, Triangle, WIDE_LEAF, collapse, encode_normal};
use super::{NO_MATERIAL, Packed, any_smooth, f3, f32_nodes, placed_meshes, winding_normal};
use crate::scene::{MeshDef, Scene};
use crate::{Error, Result};

/// Appends the triangles of every mesh an instance places (each relative to the centre of its
/// box, in the order of the mesh) and its tree (the CPU reference's, [`crate::bvh::mesh_tree`])
/// after the top-level one, and packs the instances: each the map from the scene's space
/// into its mesh's, in f64 then rounded.
pub(super) fn attach_meshes(p: &mut Packed, scene: &Scene, origin: DVec3) -> Result<()> {
    // (Not `!p.smooth.is_empty()`: a scene whose only triangles are instanced has none yet.)
    let smooth = any_smooth(scene);
    let mut at: Vec<Option<MeshAt>> = vec![None; scene.meshes.len()];
    let mut deepest = 0;
    for m in placed_meshes(scene) {
        let def = &scene.meshes[m];
        let (first, centre) = mesh_triangles(p, def, smooth);
        let (root, depth) = mesh_tree(p, def, first, centre);
        deepest = deepest.max(depth);
        at[m] = Some((first, centre, root));
    }
    if p.refs.len() >= 1 << 28 || p.wide.len() >= 1 << 29 || p.triangles.len() >= 1 << 29 {
        return Err(Error::Limits(format!(
            "the scene's meshes and instances make {} tree entries, {} nodes and {} triangles; \
             the GPU's BVH holds at most {} entries and {} nodes",
            p.refs.len(),
            p.wide.len(),
            p.triangles.len(),
            (1u32 << 28) - 1,
            (1u32 << 29) - 1
        )));
    }
    // The traversal stack holds the top-level tree's path, the rest of the leaf an instance
    // was met in and its exit mark, and the mesh tree's path.
    p.wide_depth += deepest + 1;
    pack_instances(p, scene, origin, &at)
}

/// Where a packed mesh is: where its triangles begin, the centre they are stored relative to,
/// and the node its tree starts at.
type MeshAt = (u32, DVec3, u32);

/// Appends the triangles of `def` (with their vertex normals where `smooth`), relative to the
/// centre of its box, in its order; returns where they begin and that centre.
fn mesh_triangles(p: &mut Packed, def: &MeshDef, smooth: bool) -> (u32, DVec3) {
    let b = def.bounds();
    let centre = if b.min.x <= b.max.x {
        0.5 * b.min + 0.5 * b.max
    } else {
        DVec3::ZERO
    };
    let first = p.triangles.len() as u32;
    for (j, t) in def.triangles.iter().enumerate() {
        let (_, normal_oct) = winding_normal(t);
        p.triangles.push(Triangle {
            v0: f3(t[0] - centre),
            material: def.materials[j].0 as u32,
            v1: f3(t[1] - centre),
            normal_oct,
            v2: f3(t[2] - centre),
            object: j as u32,
        });
        if smooth {
            let [n0, n1, n2] = match &def.normals {
                Some(n) if !crate::rules::shades_flat(t, &n[j]) => {
                    n[j].map(|n| encode_normal(n.normalize()))
                }
                _ => [normal_oct; 3],
            };
            p.smooth.push(SmoothNormals { n0, n1, n2 });
        }
    }
    (first, centre)
}

/// Appends the tree of `def` (whose triangles begin at `first`, relative to `centre`): its
/// references and its wide nodes, their children moved past what `p` holds; returns the node
/// it starts at and its depth.
fn mesh_tree(p: &mut Packed, def: &MeshDef, first: u32, centre: DVec3) -> (u32, u32) {
    let tree = crate::bvh::mesh_tree(def);
    let nodes = f32_nodes(&tree, centre);
    let refs_base = p.refs.len() as u32;
    p.refs.extend(tree.refs.iter().map(|&j| first + j));
    let (wide, depth) = collapse(&nodes);
    let root = p.wide.len() as u32;
    for mut w in wide {
        for c in &mut w.child {
            *c = if *c & WIDE_LEAF != 0 {
                *c + refs_base
            } else {
                *c + root
            };
        }
        p.wide.push(w);
    }
    (root, depth)
}

/// Packs the instances, each placing its mesh where `at` says it is: the placement (the map
/// from the mesh's stored space into the scene's, relative to `origin`) and its inverse.
fn pack_instances(
    p: &mut Packed,
    scene: &Scene,
    origin: DVec3,
    at: &[Option<MeshAt>],
) -> Result<()> {
    for (k, (i, placed)) in scene
        .instances
        .iter()
        .zip(crate::scene::Placed::all(scene))
        .enumerate()
    {
        let Some((first, centre, root)) = at[i.mesh.0] else {
            return Err(Error::Invalid(format!(
                "instance {k}: its mesh was not packed"
            )));
        };
        let w = placed.inverse;
        // x = M (mesh + centre) + translate - origin, M the placement's linear part.
        let m = placed.placement.matrix();
        let at = m * centre + placed.translate - origin;
        let mut placement = [0f32; 12];
        for r in 0..3 {
            let v = m.row(r);
            placement[4 * r..4 * r + 4].copy_from_slice(&[
                v.x as f32,
                v.y as f32,
                v.z as f32,
                at[r] as f32,
            ]);
        }
        p.placements.push(placement);
        // mesh = W (x + origin - translate) - centre, for x relative to the origin.
        let shift = w * (origin - placed.translate) - centre;
        let row = |r: usize| {
            let v = w.row(r);
            [v.x as f32, v.y as f32, v.z as f32, shift[r] as f32]
        };
        debug_assert_eq!(k, p.instances.len());
        p.instances.push(Instance {
            w0: row(0),
            w1: row(1),
            w2: row(2),
            first,
            base: placed.base as u32,
            material: i.material.map_or(NO_MATERIAL, |m| m.0 as u32),
            root,
        });
    }
    Ok(())
}
