//! Triangle meshes: Wavefront OBJ files (through tobj, polygons triangulated; `obj.rs`, with
//! the second reading of their text in `scan.rs`), their MTL materials (`mtl.rs`), vertex
//! normals (`normals.rs`) and procedural meshes generated in code for tests and benchmarks
//! (`procedural.rs`: an icosphere, a torus), so that no large file has to be shipped.

mod mtl;
mod normals;
mod obj;
mod procedural;
mod scan;

pub use normals::vertex_normals;
use obj::{MtlLog, reason};
pub use obj::{ObjMesh, ObjOptions, load_obj, load_obj_mesh};
pub use procedural::{
    bumpy_sphere, cluster, icosphere, signed_volume, slivers, torus, torus_knot, torus_with,
};

use glam::DVec3;

/// A triangle soup: three corners per triangle.
pub type Triangles = Vec<[DVec3; 3]>;

#[cfg(test)]
mod tests {
    use super::*;

    /// Every edge of a closed mesh is shared by exactly two triangles, in opposite directions.
    fn assert_closed(tris: &Triangles) {
        use std::collections::HashMap;
        let key = |p: DVec3| p.to_array().map(f64::to_bits);
        let mut edges: HashMap<([u64; 3], [u64; 3]), i32> = HashMap::new();
        for t in tris {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *edges.entry((a, b)).or_default() += 1;
            }
        }
        for ((a, b), n) in &edges {
            assert_eq!(*n, 1, "edge used twice in one direction");
            assert_eq!(edges.get(&(*b, *a)), Some(&1), "edge without its twin");
        }
    }

    #[test]
    fn procedural_meshes_are_closed_and_sized() {
        let s = icosphere(3);
        assert_eq!(s.len(), 20 * 64);
        assert_closed(&s);
        for t in &s {
            // Outward winding: the normal points away from the centre.
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            assert!(n.dot(t[0] + t[1] + t[2]) > 0.0);
        }
        let t = torus(1.0, 0.3, 24, 12);
        assert_eq!(t.len(), 2 * 24 * 12);
        assert_closed(&t);
        let b = bumpy_sphere(2);
        assert_eq!(b.len(), 320);
        assert_closed(&b);
        let k = torus_knot(60, 8);
        assert_eq!(k.len(), 2 * 60 * 8);
        assert_closed(&k);
        // (The knot is flipped until its volume is positive; the bumpy sphere is not.)
        assert!(signed_volume(&b) > 0.0);
        assert!((signed_volume(&icosphere(4)) - 4.0 / 3.0 * std::f64::consts::PI).abs() < 0.05);
        assert_eq!(slivers(100).len(), 100);
        assert_eq!(cluster(100).len(), 100);
        assert!((torus_with(10_000).len() as f64 / 10_000.0 - 1.0).abs() < 0.1);
    }

    #[test]
    fn icosphere_vertex_normals_point_along_the_radius() {
        let s = icosphere(3);
        let normals = vertex_normals(&s);
        assert_eq!(normals.len(), s.len());
        let mut worst_face: f64 = 0.0;
        for (t, n) in s.iter().zip(&normals) {
            let face = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
            for k in 0..3 {
                assert!((n[k].length() - 1.0).abs() < 1e-12);
                assert!((n[k] - t[k].normalize()).length() < 1e-2, "{:?}", n[k]);
                worst_face = worst_face.max((face - t[k].normalize()).length());
            }
        }
        // The negative control: the flat normals are off by more, so the bound above can fail.
        assert!(worst_face > 5e-2, "{worst_face}");
    }

    #[test]
    fn vertex_normals_weight_by_angle_and_skip_degenerate_faces() {
        // A corner shared by a right-angled face in z = 0 and two 45-degree faces in x = 0
        // (the same 90 degrees in all): the sum is the bisector, whatever the split.
        let o = DVec3::ZERO;
        let tris = [
            [o, DVec3::X, DVec3::Y],
            [o, DVec3::new(0.0, 1.0, -1.0), DVec3::Y],
            [o, -DVec3::Z, DVec3::new(0.0, 1.0, -1.0)],
            [o, o, DVec3::X], // no area: adds nothing, takes its neighbours' sum at `o`
        ];
        let n = vertex_normals(&tris);
        let want = DVec3::new(1.0, 0.0, 1.0).normalize();
        assert!((n[0][0] - want).length() < 1e-12, "{:?}", n[0][0]);
        assert!((n[3][0] - want).length() < 1e-12);
        // A corner of the degenerate face alone (its third) has nothing but +Y.
        let lone = vertex_normals(&[[o, o, DVec3::X]]);
        assert_eq!(lone[0], [DVec3::Y; 3]);
    }
}
