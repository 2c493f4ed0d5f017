//! Ray-primitive intersection in f64 for the reference, each routine in its numerically careful
//! form (the reasons are in the comments), and the offset that keeps a new ray off its surface.

use glam::DVec3;

use crate::scene::{Shape, SphereFormula};

/// A ray `origin + t * direction`, t > 0; `direction` is unit length.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts (already offset from any surface it leaves).
    pub origin: DVec3,
    /// Unit direction.
    pub direction: DVec3,
}

/// Distance along the ray and the outward geometric normal (unit) of the surface it meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter t > 0 (the distance, since the direction is unit).
    pub t: f64,
    /// Outward geometric normal: from the sphere's centre, the plane's own normal, or the
    /// triangle's winding (v1 - v0) x (v2 - v0). Not yet turned to face the ray.
    pub normal: DVec3,
}

/// The nearest intersection with `t` in (0, t_max), if any.
pub fn intersect(shape: &Shape, ray: &Ray, t_max: f64) -> Option<Hit> {
    intersect_with(shape, ray, t_max, SphereFormula::Stable)
}

/// [`intersect`] with a choice of sphere solver.
pub fn intersect_with(shape: &Shape, ray: &Ray, t_max: f64, formula: SphereFormula) -> Option<Hit> {
    match shape {
        Shape::Sphere { center, radius } => match formula {
            SphereFormula::Stable => sphere(*center, *radius, ray, t_max),
            SphereFormula::Naive => sphere_naive(*center, *radius, ray, t_max),
        },
        Shape::Plane { point, normal } => plane(*point, *normal, ray, t_max),
        Shape::Triangle { vertices } => triangle(vertices, ray, t_max),
        Shape::SmoothTriangle(t) => triangle(&t.vertices, ray, t_max),
    }
}

/// [`intersect_with`] for a shadow ray: triangles without the edge tolerance (their exact
/// extent, still watertight). The tolerance exists so that the closest-hit queries of both
/// backends pick the same wall for a ray through an edge; a shadow ray only asks whether
/// anything blocks it, and from a point just beside a convex edge the other face's widened
/// strip would (the CPU's offset, 2^-29 of the GPU's, does not clear a strip of 2^-17).
pub fn intersect_shadow(
    shape: &Shape,
    ray: &Ray,
    t_max: f64,
    formula: SphereFormula,
) -> Option<Hit> {
    match shape {
        Shape::Triangle { vertices } => triangle_within(vertices, ray, t_max, 0.0),
        Shape::SmoothTriangle(t) => triangle_within(&t.vertices, ray, t_max, 0.0),
        Shape::Sphere { .. } | Shape::Plane { .. } => intersect_with(shape, ray, t_max, formula),
    }
}

/// The outward geometric normal (unit) of `shape` at a point `p` on it, as [`Hit::normal`].
pub fn normal_at(shape: &Shape, p: DVec3) -> DVec3 {
    match shape {
        Shape::Sphere { center, radius } => (p - *center) / *radius,
        Shape::Plane { normal, .. } => normal.normalize(),
        Shape::Triangle { vertices: v } => (v[1] - v[0]).cross(v[2] - v[0]).normalize(),
        Shape::SmoothTriangle(t) => {
            let v = &t.vertices;
            (v[1] - v[0]).cross(v[2] - v[0]).normalize()
        }
    }
}

/// Ray-sphere in the form of Haines et al., "Precision Improvements for Ray/Sphere
/// Intersection" (Ray Tracing Gems, ch. 7). The naive discriminant b^2 - 4ac subtracts two
/// nearly equal large numbers when the sphere is small against its distance; here it comes
/// from |f - (f.d)d|^2, the squared distance of the centre from the ray's line, which has no
/// such cancellation. The near root is c/q with q = -(b + sign(b) sqrt(disc)), which avoids
/// subtracting sqrt(disc) from b.
pub fn sphere(center: DVec3, radius: f64, ray: &Ray, t_max: f64) -> Option<Hit> {
    let f = ray.origin - center;
    let d = ray.direction;
    let a = d.dot(d);
    let b = f.dot(d);
    let c = f.dot(f) - radius * radius;
    let perp = f - (b / a) * d;
    let disc = a * (radius * radius - perp.dot(perp));
    if disc < 0.0 {
        return None;
    }
    let q = -(b + b.signum() * disc.sqrt());
    if q == 0.0 {
        // Only when the origin lies on the sphere and the ray is tangent: no proper hit.
        return None;
    }
    let (t0, t1) = (c / q, q / a);
    let (near, far) = if t0 < t1 { (t0, t1) } else { (t1, t0) };
    sphere_hit(center, radius, ray, near, far, t_max)
}

/// The textbook ray-sphere solution, kept to measure what [`sphere`] buys: b^2 - 4ac cancels
/// catastrophically when the sphere is small against its distance from the ray's origin.
pub fn sphere_naive(center: DVec3, radius: f64, ray: &Ray, t_max: f64) -> Option<Hit> {
    let f = ray.origin - center;
    let d = ray.direction;
    let a = d.dot(d);
    let b = 2.0 * f.dot(d);
    let c = f.dot(f) - radius * radius;
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return None;
    }
    let sq = disc.sqrt();
    let (near, far) = ((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a));
    sphere_hit(center, radius, ray, near, far, t_max)
}

/// The nearer of a sphere's two roots that lies in (0, t_max), and the outward normal there.
fn sphere_hit(
    center: DVec3,
    radius: f64,
    ray: &Ray,
    near: f64,
    far: f64,
    t_max: f64,
) -> Option<Hit> {
    let t = if near > 0.0 { near } else { far };
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    let p = ray.origin + t * ray.direction;
    Some(Hit {
        t,
        normal: (p - center) / radius,
    })
}

/// Ray-plane: t = n.(p - o) / n.d; a ray parallel to the plane misses it.
pub fn plane(point: DVec3, normal: DVec3, ray: &Ray, t_max: f64) -> Option<Hit> {
    let denom = normal.dot(ray.direction);
    if denom == 0.0 {
        return None;
    }
    let t = normal.dot(point - ray.origin) / denom;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    Some(Hit {
        t,
        normal: normal.normalize(),
    })
}

/// Watertight ray-triangle intersection (Woop, Benthin, Wald, "Watertight Ray/Triangle
/// Intersection", JCGT 2013). The vertices are moved into a frame where the ray runs along +z
/// from the origin, and the edge functions are evaluated there; a point on a shared edge gets
/// the same edge function value from both triangles (same operands, same order), so a ray can
/// never pass between two triangles that share an edge. Degenerate triangles (det = 0) are
/// never hit. A ray within the tie tolerance of an edge ([`crate::rules::TIE`] of the
/// triangle's size, in barycentric terms) hits it.
pub fn triangle(v: &[DVec3; 3], ray: &Ray, t_max: f64) -> Option<Hit> {
    triangle_within(v, ray, t_max, crate::rules::TIE)
}

/// [`triangle`] with an edge tolerance of `edge` (barycentric): [`crate::rules::TIE`] for
/// closest hits, 0 for shadow rays ([`intersect_shadow`]).
pub fn triangle_within(v: &[DVec3; 3], ray: &Ray, t_max: f64, edge: f64) -> Option<Hit> {
    let d = ray.direction;
    let kz = d.abs().max_position();
    let mut kx = (kz + 1) % 3;
    let mut ky = (kx + 1) % 3;
    // Keep the winding of the sheared frame consistent with the ray's orientation.
    if d[kz] < 0.0 {
        std::mem::swap(&mut kx, &mut ky);
    }
    let sx = d[kx] / d[kz];
    let sy = d[ky] / d[kz];
    let sz = 1.0 / d[kz];

    let a = v[0] - ray.origin;
    let b = v[1] - ray.origin;
    let c = v[2] - ray.origin;
    let ax = a[kx] - sx * a[kz];
    let ay = a[ky] - sy * a[kz];
    let bx = b[kx] - sx * b[kz];
    let by = b[ky] - sy * b[kz];
    let cx = c[kx] - sx * c[kz];
    let cy = c[ky] - sy * c[kz];

    let u = cx * by - cy * bx;
    let vv = ax * cy - ay * cx;
    let w = bx * ay - by * ax;
    let det = u + vv + w;
    if det == 0.0 {
        return None;
    }
    // Inside, or within the tie tolerance of an edge: every barycentric coordinate (u, v, w
    // over det) at least -TIE. A ray through the edge where two walls meet then hits both
    // on either backend, whichever side of the edge f32 or f64 rounds it to, and the tie
    // rule picks the same one (src/rules.rs, TIE). Still watertight: this only adds hits.
    let e = edge * det.abs();
    if (u < -e || vv < -e || w < -e) && (u > e || vv > e || w > e) {
        return None;
    }
    let t_scaled = u * (sz * a[kz]) + vv * (sz * b[kz]) + w * (sz * c[kz]);
    let t = t_scaled / det;
    if !(t > 0.0 && t < t_max) {
        return None;
    }
    let n = (v[1] - v[0]).cross(v[2] - v[0]);
    let len = n.length();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    Some(Hit { t, normal: n / len })
}

// The offsets are shared rules (src/rules.rs); here, where the reference's callers find them.
pub use crate::rules::{offset_origin, spawn_origin};

#[cfg(test)]
mod tests {
    use super::*;

    fn ray(o: [f64; 3], d: [f64; 3]) -> Ray {
        Ray {
            origin: DVec3::from_array(o),
            direction: DVec3::from_array(d).normalize(),
        }
    }

    #[test]
    fn sphere_hit_from_outside_and_inside() {
        let r = ray([0.0, 0.0, 5.0], [0.0, 0.0, -1.0]);
        let h = sphere(DVec3::ZERO, 1.0, &r, f64::INFINITY).unwrap();
        assert_eq!(h.t, 4.0);
        assert_eq!(h.normal, DVec3::Z);
        let r = ray([0.0, 0.0, 0.0], [0.0, 1.0, 0.0]);
        let h = sphere(DVec3::ZERO, 2.0, &r, f64::INFINITY).unwrap();
        assert_eq!(h.t, 2.0);
        assert!(sphere(DVec3::ZERO, 2.0, &r, 1.5).is_none());
    }

    #[test]
    fn triangle_edges_shared_by_two_triangles_are_watertight() {
        let quad = [
            [
                DVec3::new(-1.0, -1.0, 0.0),
                DVec3::new(1.0, -1.0, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
            ],
            [
                DVec3::new(-1.0, -1.0, 0.0),
                DVec3::new(1.0, 1.0, 0.0),
                DVec3::new(-1.0, 1.0, 0.0),
            ],
        ];
        // Rays aimed exactly at points of the shared diagonal and at its end vertices.
        for i in 0..=40 {
            let s = -1.0 + i as f64 * 0.05;
            let r = ray([0.3, -0.2, 3.0], [s - 0.3, s + 0.2, -3.0]);
            let hits = quad
                .iter()
                .filter(|t| triangle(t, &r, f64::INFINITY).is_some())
                .count();
            assert!(hits >= 1, "ray through diagonal point {s} fell through");
        }
    }

    #[test]
    fn degenerate_triangles_are_never_hit() {
        let a = DVec3::new(-1.0, 0.0, 0.0);
        let b = DVec3::new(1.0, 0.0, 0.0);
        let r = ray([0.0, 0.0, 3.0], [0.0, 0.0, -1.0]);
        assert!(triangle(&[a, b, b], &r, f64::INFINITY).is_none());
        assert!(triangle(&[a, b, DVec3::ZERO], &r, f64::INFINITY).is_none());
    }

    #[test]
    fn offset_grows_with_magnitude_and_moves_along_n() {
        let n = DVec3::Y;
        // Past the near-origin threshold (scale / 32) the offset is 256 ulps of the
        // coordinate: in proportion to its magnitude, within the factor 2 of ulp steps.
        let per_unit = 256.0 * f64::EPSILON;
        let mut last = 0.0;
        for y in [0.1, 1.0, 1e3, 1e5, 1e9, -1e5] {
            let p = DVec3::new(0.0, y, 0.0);
            let moved = offset_origin(p, n, 1.0).y - y;
            assert!(moved > 0.0, "{y}: moves along n");
            let relative = moved / (per_unit * y.abs());
            assert!((0.5..=1.0).contains(&relative), "{y}: {relative}");
            if y > 0.0 {
                assert!(moved > last * 2.0, "{y}: {moved} after {last}");
                last = moved;
            }
        }
        // Near the origin the absolute offset takes over, in proportion to `scale`.
        let near = |scale: f64| offset_origin(DVec3::new(0.0, 1e-6, 0.0), n, scale).y - 1e-6;
        let expected = 1.0 / 65536.0 / (1u64 << 29) as f64;
        assert!((near(1.0) / expected - 1.0).abs() < 1e-6, "{}", near(1.0));
        assert!((near(1e-3) / (expected * 1e-3) - 1.0).abs() < 1e-3);
        // Along -n the point moves the other way by the same amount.
        let p = DVec3::new(0.0, 1e5, 0.0);
        let up = offset_origin(p, n, 1.0).y - p.y;
        let down = p.y - offset_origin(p, -n, 1.0).y;
        assert_eq!(up, down);
    }

    /// The textbook Moller-Trumbore test ("Fast, Minimum Storage Ray/Triangle Intersection",
    /// 1997), which computes each triangle's barycentrics from its own edge vectors: the
    /// negative control of the watertight test.
    fn moller_trumbore(v: &[DVec3; 3], r: &Ray) -> bool {
        let (e1, e2) = (v[1] - v[0], v[2] - v[0]);
        let p = r.direction.cross(e2);
        let det = e1.dot(p);
        if det == 0.0 {
            return false;
        }
        let s = r.origin - v[0];
        let u = s.dot(p) / det;
        let q = s.cross(e1);
        let w = r.direction.dot(q) / det;
        u >= 0.0 && w >= 0.0 && u + w <= 1.0 && e2.dot(q) / det > 0.0
    }

    /// Rays aimed at the shared vertex of a fan of triangles around an off-grid centre and at
    /// points of its spokes, the edges two triangles share (rounded in f64, so on or a rounding
    /// error beside them; the fan covers its hexagon, so every such ray must hit one): how many
    /// hit none of them under `hits`.
    fn leaks(hits: impl Fn(&[DVec3; 3], &Ray) -> bool) -> usize {
        let c = DVec3::new(0.1234567, -0.3141593, 0.2718282);
        let rim: Vec<DVec3> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 6.0 + 0.1;
                c + DVec3::new(a.cos(), a.sin(), 0.3 * (2.0 * a).sin())
            })
            .collect();
        let fan: Vec<[DVec3; 3]> = (0..6).map(|k| [c, rim[k], rim[(k + 1) % 6]]).collect();
        let mut targets = vec![c];
        for r in &rim {
            for i in 1..200 {
                let s = i as f64 / 200.0;
                // Points of the spoke from c to the rim vertex, shared by two triangles.
                targets.push(c + s * (*r - c));
            }
        }
        let mut missed = 0;
        for (j, target) in targets.iter().enumerate() {
            let a = j as f64 * 0.618034;
            let origin = c + DVec3::new(3.0 * a.cos(), 3.0 * a.sin(), 4.0 + (j % 7) as f64);
            let r = Ray {
                origin,
                direction: (*target - origin).normalize(),
            };
            if !fan.iter().any(|t| hits(t, &r)) {
                missed += 1;
            }
        }
        missed
    }

    #[test]
    fn rays_through_shared_edges_and_vertices_never_fall_through() {
        assert_eq!(
            leaks(|t, r| triangle(t, r, f64::INFINITY).is_some()),
            0,
            "the watertight test leaks"
        );
        // Negative control: the textbook test lets some of the same rays through.
        let textbook = leaks(moller_trumbore);
        assert!(
            textbook > 0,
            "Moller-Trumbore leaked no ray: the test proves nothing"
        );
    }
}
