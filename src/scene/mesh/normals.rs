//! Angle-weighted vertex normals of a triangle soup, and the turn of a face's normals to the
//! side its winding calls outside.

use std::collections::HashMap;

use glam::DVec3;

use crate::scene::transform::direction;

/// Turns a triangle's corner normals to the side its winding calls outside where, summed,
/// they point to the other: the file's normals and its winding disagree, and the winding
/// decides outside. A single corner against its face (a crease) is left as it is.
pub(super) fn to_winding_side(n: &mut [DVec3; 3], t: &[DVec3; 3]) {
    let face = (t[1] - t[0]).cross(t[2] - t[0]);
    if (n[0] + n[1] + n[2]).dot(face) < 0.0 {
        *n = n.map(|v| -v);
    }
}

/// Angle-weighted vertex normals of a triangle soup whose vertices are welded where their
/// positions are equal bit for bit: at each corner, the normalised sum over the triangles
/// sharing its position of their unit normal times their angle at it (Thürmer and Wüthrich
/// 1998, which does not depend on how a surface is cut into triangles). A triangle of no area
/// adds nothing; a corner whose sum is zero takes its triangle's normal, and a corner of a
/// triangle of no area with nothing to sum takes +Y (no ray hits such a triangle).
///
/// ```
/// use whitted::mesh::{icosphere, vertex_normals};
///
/// let sphere = icosphere(2);
/// let normals = vertex_normals(&sphere);
/// assert!((normals[0][0] - sphere[0][0].normalize()).length() < 1e-2);
/// ```
pub fn vertex_normals(tris: &[[DVec3; 3]]) -> Vec<[DVec3; 3]> {
    let mut ids: HashMap<[u64; 3], usize> = HashMap::new();
    let corners: Vec<[usize; 3]> = tris
        .iter()
        .map(|t| {
            t.map(|p| {
                let next = ids.len();
                *ids.entry(p.to_array().map(f64::to_bits)).or_insert(next)
            })
        })
        .collect();
    angle_weighted(tris, &corners, ids.len())
}

/// The normals of [`vertex_normals`], with the corners welded by `corners` (ids below `ids`).
pub(super) fn angle_weighted(
    tris: &[[DVec3; 3]],
    corners: &[[usize; 3]],
    ids: usize,
) -> Vec<[DVec3; 3]> {
    let face = |t: &[DVec3; 3]| {
        let u = direction(t[1] - t[0])?;
        let v = direction(t[2] - t[0])?;
        direction(u.cross(v))
    };
    let mut sums = vec![DVec3::ZERO; ids];
    for (t, c) in tris.iter().zip(corners) {
        let Some(n) = face(t) else { continue };
        for k in 0..3 {
            let (Some(u), Some(v)) = (
                direction(t[(k + 1) % 3] - t[k]),
                direction(t[(k + 2) % 3] - t[k]),
            ) else {
                continue;
            };
            // atan2 of |u x v| and u.v: accurate at every angle, unlike acos near 0 and pi.
            let angle = u.cross(v).length().atan2(u.dot(v));
            if let Some(sum) = sums.get_mut(c[k]) {
                *sum += n * angle;
            }
        }
    }
    tris.iter()
        .zip(corners)
        .map(|(t, c)| {
            let fallback = face(t).unwrap_or(DVec3::Y);
            c.map(|id| sums.get(id).and_then(|s| direction(*s)).unwrap_or(fallback))
        })
        .collect()
}
