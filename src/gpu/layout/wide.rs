//! The BVH as the GPU traverses it: the host's binary tree (rounded to f32) collapsed into
//! 4-wide nodes.
#![allow(unsafe_code)] // bytemuck's derives emit `unsafe impl Pod`; they check the layout.

use bytemuck::{Pod, Zeroable};

use super::WideNode;

/// A node of the flattened binary BVH (see [`crate::bvh`]; the host's, collapsed into
/// [`WideNode`]s for the GPU): bounds rounded outwards to f32,
/// relative to the scene's origin; `count == 0` for an interior node whose children are `first` and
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
