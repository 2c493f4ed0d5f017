//! Meshes generated in code for tests and benchmarks (an icosphere, tori, a knot, slivers), so
//! that no large file has to be shipped.

use glam::DVec3;

use super::Triangles;

/// A unit icosphere with `20 * 4^subdivisions` triangles, wound outwards.
pub fn icosphere(subdivisions: u32) -> Triangles {
    let t = (1.0 + 5f64.sqrt()) / 2.0;
    let v: Vec<DVec3> = [
        [-1.0, t, 0.0],
        [1.0, t, 0.0],
        [-1.0, -t, 0.0],
        [1.0, -t, 0.0],
        [0.0, -1.0, t],
        [0.0, 1.0, t],
        [0.0, -1.0, -t],
        [0.0, 1.0, -t],
        [t, 0.0, -1.0],
        [t, 0.0, 1.0],
        [-t, 0.0, -1.0],
        [-t, 0.0, 1.0],
    ]
    .iter()
    .map(|a| DVec3::from_array(*a).normalize())
    .collect();
    const F: [[usize; 3]; 20] = [
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    let mut tris: Triangles = F.iter().map(|f| [v[f[0]], v[f[1]], v[f[2]]]).collect();
    for _ in 0..subdivisions {
        tris = tris
            .iter()
            .flat_map(|[a, b, c]| {
                // Midpoints computed from the same two corners on both sides of an edge, so
                // neighbouring triangles share them exactly (no cracks).
                let mid = |p: DVec3, q: DVec3| {
                    let (p, q) = if p.to_array() < q.to_array() {
                        (p, q)
                    } else {
                        (q, p)
                    };
                    ((p + q) * 0.5).normalize()
                };
                let (ab, bc, ca) = (mid(*a, *b), mid(*b, *c), mid(*c, *a));
                [[*a, ab, ca], [*b, bc, ab], [*c, ca, bc], [ab, bc, ca]]
            })
            .collect();
    }
    tris
}

/// A torus around the y axis with radii `major` and `minor`, `2 * nu * nv` triangles, wound
/// outwards; vertices of neighbouring quads are computed once, so edges are shared exactly.
pub fn torus(major: f64, minor: f64, nu: u32, nv: u32) -> Triangles {
    let (nu, nv) = (nu.max(3), nv.max(3));
    let point = |i: u32, j: u32| {
        let u = (i % nu) as f64 / nu as f64 * std::f64::consts::TAU;
        let v = (j % nv) as f64 / nv as f64 * std::f64::consts::TAU;
        let r = major + minor * v.cos();
        DVec3::new(r * u.cos(), minor * v.sin(), r * u.sin())
    };
    let grid: Vec<Vec<DVec3>> = (0..nu)
        .map(|i| (0..nv).map(|j| point(i, j)).collect())
        .collect();
    closed_grid(&grid)
}

/// The triangles of a grid of points closed in both directions (a torus-like surface), two per
/// cell; every vertex is one grid point, so neighbouring cells share their edges exactly.
fn closed_grid(grid: &[Vec<DVec3>]) -> Triangles {
    let (nu, nv) = (grid.len(), grid.first().map_or(0, Vec::len));
    let at = |i: usize, j: usize| grid[i % nu][j % nv];
    let mut tris = Triangles::with_capacity(2 * nu * nv);
    for i in 0..nu {
        for j in 0..nv {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
            tris.push([a, c, b]);
            tris.push([a, d, c]);
        }
    }
    tris
}

/// A torus (major radius 1, minor 0.35) of about `n` triangles (within 10%), for benchmarks at
/// a chosen triangle count.
pub fn torus_with(n: usize) -> Triangles {
    let side = ((n as f64 / 2.0).sqrt().round() as u32).max(3);
    torus(1.0, 0.35, side * 2, side.div_ceil(2).max(3))
}

/// An icosphere of `20 * 4^subdivisions` triangles with its vertices moved along their radius
/// by a smooth bumpy field (up to 17%): a closed, lumpy body like a scan, wound outwards.
pub fn bumpy_sphere(subdivisions: u32) -> Triangles {
    let bump = |p: DVec3| {
        let r = 1.0
            + 0.12 * (5.0 * p.x).sin() * (4.0 * p.y + 1.0).sin() * (6.0 * p.z).sin()
            + 0.05 * (13.0 * p.x + 7.0 * p.y).sin();
        p * r
    };
    icosphere(subdivisions)
        .into_iter()
        .map(|t| t.map(bump))
        .collect()
}

/// A (2, 3) torus knot: a tube of radius 0.12 around the curve, `nu` segments along it and `nv`
/// around, `2 * nu * nv` triangles, closed (vertices computed once per grid point).
pub fn torus_knot(nu: u32, nv: u32) -> Triangles {
    let (nu, nv) = (nu.max(8), nv.max(3));
    let curve = |t: f64| {
        let (p, q) = (2.0, 3.0);
        let r = 0.6 + 0.25 * (q * t).cos();
        DVec3::new(r * (p * t).cos(), 0.25 * (q * t).sin(), r * (p * t).sin())
    };
    let tau = std::f64::consts::TAU;
    let grid: Vec<Vec<DVec3>> = (0..nu)
        .map(|i| {
            let t = i as f64 / nu as f64 * tau;
            let c = curve(t);
            // A frame around the tangent: its cross product with +Y, and the third axis.
            let tangent = (curve(t + 1e-4) - curve(t - 1e-4)).normalize();
            let n = tangent.cross(DVec3::Y).normalize();
            let b = tangent.cross(n);
            (0..nv)
                .map(|j| {
                    let a = j as f64 / nv as f64 * tau;
                    c + 0.12 * (a.cos() * n + a.sin() * b)
                })
                .collect()
        })
        .collect();
    let mut tris = closed_grid(&grid);
    // Wind outwards: the tube's orientation depends on the frame, so flip every triangle if the
    // signed volume of the closed surface comes out negative.
    if signed_volume(&tris) < 0.0 {
        for t in &mut tris {
            t.swap(1, 2);
        }
    }
    tris
}

/// The volume a closed mesh encloses, positive when it is wound outwards.
pub fn signed_volume(tris: &Triangles) -> f64 {
    tris.iter().map(|[a, b, c]| a.dot(b.cross(*c))).sum::<f64>() / 6.0
}

/// A cylinder (radius 0.5, height 1.2, open ends) of `n` triangles in one ring of `n / 2`
/// segments: every triangle 1.2 long and about 2 pi 0.5 / (n / 2) wide, the slivers of a badly
/// meshed lathe model, whose boxes are long and mostly empty.
pub fn slivers(n: usize) -> Triangles {
    let segments = (n / 2).max(3);
    let at = |i: usize, y: f64| {
        let a = (i % segments) as f64 / segments as f64 * std::f64::consts::TAU;
        DVec3::new(0.5 * a.cos(), y, 0.5 * a.sin())
    };
    (0..segments)
        .flat_map(|i| {
            let (a, b, c, d) = (at(i, -0.6), at(i + 1, -0.6), at(i + 1, 0.6), at(i, 0.6));
            [[a, c, b], [a, d, c]]
        })
        .collect()
}

/// `n` small triangles packed in a cube of half-width 0.25: a dense cluster beside empty space.
pub fn cluster(n: usize) -> Triangles {
    (0..n)
        .map(|i| {
            let h = |k: u32| crate::sample::pcg_hash(i as u32 * 4 + k) as f64 / u32::MAX as f64;
            let c = DVec3::new(h(0) - 0.5, h(1) - 0.5, h(2) - 0.5) * 0.5;
            let s = 0.02 + 0.02 * h(3);
            [
                c,
                c + DVec3::new(s, 0.0, 0.0),
                c + DVec3::new(0.0, s, s * 0.5),
            ]
        })
        .collect()
}
