//! The rules both backends implement, each constant with its reason, once (as pbrt-v4 keeps
//! its shared definitions): where the scene is placed before it is traced ([`origin`]), the
//! tie rule ([`TIE`]), how a shadow ray leaves the surface it starts on ([`Leaving`]), how a
//! secondary ray from a smooth triangle is kept above its surface ([`bend`]), when a smooth
//! triangle shades flat ([`shades_flat`]), and the Phong, reflection and refraction formulas.
//! The CPU reference calls these functions; the GPU's packing and its WGSL constants are
//! composed from them (src/gpu/layout), and the WGSL re-states the formulas in f32.

use glam::DVec3;

use crate::scene::{RayOffset, Scene};

mod placement;
pub use placement::{
    CAMERA_RELATIVE_FROM, Item, NEAR_GAP, OUTLIER, PLACE_FROM, items, median_size, origin, placed,
    placement,
};

/// The angle between neighbouring camera samples of `scene`, in radians: a pixel's height on
/// the image plane at distance 1, over the samples along its side.
pub fn sample_angle(scene: &Scene) -> f64 {
    let r = &scene.render;
    let m = r.samples_per_side();
    let pixel = 2.0 * (scene.camera.fov.to_radians() / 2.0).tan() / r.height.max(1) as f64;
    pixel / m as f64
}

/// Refuses a camera whose neighbouring samples are closer than `min` radians, what the
/// backend's directions (`precision`: "the GPU's f32") resolve: its image would silently be
/// another (rays through different samples rounded to one direction). `advice` ends the
/// message.
pub fn samples_resolved(
    scene: &Scene,
    min: f64,
    precision: &str,
    advice: &str,
) -> crate::Result<()> {
    let apart = sample_angle(scene);
    if apart < min {
        return Err(crate::Error::Limits(format!(
            "camera fov {} degrees is too narrow for {precision} at {} rows and {}: \
             neighbouring samples are {apart:.1e} radians apart, below the {min:.1e} that \
             {precision} ray directions resolve{advice}",
            scene.camera.fov,
            scene.render.height,
            if scene.render.is_adaptive() {
                format!("adaptive depth {}", scene.render.adaptive_depth)
            } else {
                format!("{} samples", scene.render.samples)
            }
        )));
    }
    Ok(())
}

/// The narrowest angle between neighbouring camera samples the CPU reference renders:
/// 2^-51 radians, the GPU's 2^-22 (four units of f32's rounding of a unit direction) shrunk
/// by 2^-29, the ratio of f64 to f32 rounding. Below it (fov 1e-300 degrees) f64 directions
/// round neighbouring samples to one, and the image would be one colour.
pub const MIN_SAMPLE_ANGLE_F64: f64 = 1.0 / 2_251_799_813_685_248.0;

/// A light whose direction from a hit makes a cosine of at most this with the shading normal
/// counts as on the surface's tangent plane or below it, and neither lights the point nor is
/// traced a shadow ray: 2^-17, as [`TIE`]. A light that lies on the surface itself (on the
/// floor) gives a cosine of 0 in exact arithmetic and a few 1e-8 either side of it in the
/// rounding of f32's and f64's hit points; with this band both backends leave it out alike
/// (without it the GPU traced 0.3% more shadow rays on `light_on_surface`), and a light it
/// leaves out would have added at most 2^-17 of its diffuse term.
pub const GRAZING: f64 = TIE;

/// The tie rule's tolerance: two hits of one ray whose distances differ by at most this
/// fraction of the nearer one are a tie, and the object listed first in the scene wins it
/// ([`wins_tie`]). Where two surfaces meet (the edges of a box) a ray through the edge hits
/// both at the same distance, and f32 and f64 round the two distances differently: without a
/// rule the backends pick different walls. 2^-17 is 64 ulps of f32, well above the rounding
/// of f32's ray-primitive distances (a few ulps), and at the Cornell box's scale (t ~ 4) it
/// merges surfaces only when they are within 3e-5 of each other along the ray. Both backends
/// apply it, in every closest-hit query: flat loops, BVHs and the baked shader.
///
/// Its second use: a shadow ray reaches to (1 - TIE) of the light's distance, so that a surface
/// the light lies on (a lamp on the floor) never hides it; without the band a ray grazing the
/// floor to that light was blocked or not by the last bits of its origin, and the backends
/// lit the sphere's rim above it differently (1 pixel 0.13 apart on `light_on_surface`).
pub const TIE: f64 = 1.0 / 131072.0;

/// The farthest distance at which a hit can still win against a best hit at `t` (a tie).
pub fn tie_limit(t: f64) -> f64 {
    t + TIE * t
}

/// Whether a hit at `t` of object `object` replaces the best hit so far (at `best_t`, of
/// `best_object`), given `t < tie_limit(best_t)`: it is nearer by more than the tolerance, or
/// tied and listed earlier in the scene.
pub fn wins_tie(t: f64, object: u32, best_t: f64, best_object: u32) -> bool {
    t < best_t - TIE * best_t || object < best_object
}

/// How a shadow ray leaves the surface point it starts from: the rule of
/// [`crate::cpu::Tracer::occluded_leaving`]. A point where two flat surfaces meet lies on both, and its
/// shadow ray, offset along the normal of the one it was shaded on, starts on (or, at an acute
/// edge, just behind) the other one: without the rule that wall blocks it at t ~ 0 and the
/// point gets only its ambient term (acne along every concave edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Leaving {
    /// The direction of the ray whose hit is being shaded.
    pub incoming: DVec3,
    /// A plane within this distance of the shadow ray's origin passes through the point:
    /// twice the offset from the surface point to the origin. So it is each backend's own:
    /// about 2^-14 of the coordinates on the GPU (f32) and 2^-43 on the CPU (f64); a flat
    /// surface between the two (a wall 1e-5 thick seen from behind at unit scale) shadows the
    /// point on the CPU and not on the GPU, as the offset alone already does.
    pub tolerance: f64,
}

impl Leaving {
    /// For a shadow ray from `origin`, the surface point `point` moved off its surface, which
    /// a ray of direction `incoming` hit.
    pub fn new(point: DVec3, origin: DVec3, incoming: DVec3) -> Leaving {
        Leaving {
            incoming,
            tolerance: 2.0 * (origin - point).length(),
        }
    }

    /// Whether a flat surface of unit normal `n`, met at `t` by a ray of direction `d`, is one
    /// the point lies on and the ray leaves towards the side it was seen from (so it does not
    /// block the ray): its plane is within the tolerance of the origin (t |n.d| is the
    /// origin's distance to it), and `d` and the incoming ray cross it in opposite senses.
    pub fn leaves(&self, n: DVec3, t: f64, d: DVec3) -> bool {
        let nd = n.dot(d);
        t * nd.abs() <= self.tolerance && nd * n.dot(self.incoming) < 0.0
    }
}

/// How far above the surface it leaves ([`bend`]) a secondary ray from a smooth triangle is
/// kept, as the cosine of its angle with the geometric normal: 2^-7 (0.45 degrees).
pub const BEND: f64 = 1.0 / 128.0;

/// A smooth triangle whose three vertex normals (normalised) all lie within this distance of
/// its face normal (2^-10, 0.06 degrees) is shaded flat, with its geometric normal: what an OBJ
/// exported with one `vn` per face gives. The rule is decided here in f64 and the GPU gets its
/// answer (such a triangle's packed vertex normals are its own normal), so that both backends
/// treat it alike; it is wider than the GPU's encoding of a normal (about 1e-4), so that no
/// triangle the rule calls smooth has vertex normals that encode as its face normal.
pub const FLAT_NORMAL: f64 = 1.0 / 1024.0;

/// Whether a smooth triangle is shaded flat ([`FLAT_NORMAL`]); a degenerate one (no face
/// normal) is.
pub fn shades_flat(vertices: &[DVec3; 3], normals: &[DVec3; 3]) -> bool {
    let face = (vertices[1] - vertices[0]).cross(vertices[2] - vertices[0]);
    let len = face.length();
    if !(len > 0.0 && len.is_finite()) {
        return true;
    }
    let face = face / len;
    normals
        .iter()
        .all(|n| (n.normalize() - face).length() <= FLAT_NORMAL)
}

/// The barycentric coordinates (weights of v0, v1, v2) of the point of the triangle's plane
/// nearest `p`, each clamped at 0 and the three scaled to sum to 1 (a hit within the tie
/// tolerance of an edge lies just outside; its weights are those of the edge). From the areas
/// of the sub-triangles against the whole, along the triangle's normal: the same formula on
/// both backends (smooth_normal in smooth.wgsl). A degenerate triangle gives the centroid.
pub fn barycentric(v: &[DVec3; 3], p: DVec3) -> DVec3 {
    let n = (v[1] - v[0]).cross(v[2] - v[0]);
    let nn = n.dot(n);
    let b0 = n.dot((v[2] - v[1]).cross(p - v[1]));
    let b1 = n.dot((v[0] - v[2]).cross(p - v[2]));
    let b2 = n.dot((v[1] - v[0]).cross(p - v[0]));
    let b = DVec3::new(b0, b1, b2).max(DVec3::ZERO);
    let sum = b.x + b.y + b.z;
    if !(nn > 0.0 && sum > 0.0 && sum.is_finite()) {
        return DVec3::splat(1.0 / 3.0);
    }
    b / sum
}

/// A secondary ray's direction `d` kept on the side of the surface it leaves towards: `side`,
/// the geometric normal of that side (the facing normal for a reflection, its opposite for a
/// refraction). Where the shading normal differs from the geometric one (a smooth triangle),
/// the direction it gives may cross the surface it leaves (near a silhouette, where the two
/// normals disagree most): followed, such a ray would leak through the surface (a refraction
/// back out, a reflection into the body) or start inside it and come back black. So a
/// direction less than [`BEND`] above the surface (d.side < BEND) is turned, about the axis
/// in the surface across its path, until it is BEND above it (cosine BEND with `side`,
/// its heading along the surface kept): continuous where the rule starts to act, and a
/// direction straight into the surface (no heading) leaves along `side`. On flat surfaces (`shading` = the geometric normal) the directions are on
/// their side by construction and left alone, so the rule changes nothing there.
pub fn bend(d: DVec3, side: DVec3, shading: DVec3) -> DVec3 {
    if shading == side || shading == -side {
        return d;
    }
    let above = d.dot(side);
    if above >= BEND {
        return d;
    }
    let along = d - above * side;
    let len = along.length();
    if len == 0.0 {
        return side;
    }
    (1.0 - BEND * BEND).sqrt() / len * along + BEND * side
}

/// max(0, x)^n with 0^0 = 1, defined the same way on both backends (the GPU's pow is
/// exp2(n log2 x), which is NaN or wrong at x = 0).
pub fn phong(x: f64, n: f64) -> f64 {
    if n == 0.0 {
        1.0
    } else if x <= 0.0 {
        0.0
    } else {
        x.powf(n)
    }
}

/// Mirror direction D - 2 (N.D) N.
pub fn reflect(d: DVec3, n: DVec3) -> DVec3 {
    d - 2.0 * n.dot(d) * n
}

/// Snell's law with `n` facing the incoming medium (index n1) and n2 beyond: the refracted
/// direction and the exact unpolarised Fresnel reflectance, or None under total internal
/// reflection. 1 - cos^2 is clamped at 0 and TIR is detected before the square root.
pub fn refract(d: DVec3, n: DVec3, n1: f64, n2: f64) -> Option<(DVec3, f64)> {
    let eta = n1 / n2;
    let cos_i = (-n.dot(d)).clamp(0.0, 1.0);
    let sin2_i = (1.0 - cos_i * cos_i).max(0.0);
    let sin2_t = eta * eta * sin2_i;
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let t = eta * d + (eta * cos_i - cos_t) * n;
    let len = t.length();
    if len == 0.0 || !len.is_finite() {
        return None;
    }
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    let f = 0.5 * (rs * rs + rp * rp);
    Some((
        t / len,
        if f.is_finite() {
            f.clamp(0.0, 1.0)
        } else {
            1.0
        },
    ))
}

/// The ulps a new ray's origin is moved along each coordinate ([`offset_origin`]: Wachter &
/// Binder's int scale, the same on both backends).
pub const OFFSET_INT_SCALE: f64 = 256.0;

/// Where ulps are too small ([`offset_origin`]): a coordinate below this fraction of the
/// computation's scale is moved by [`OFFSET_FLOAT_SCALE`] of it instead.
pub const OFFSET_ORIGIN: f64 = 1.0 / 32.0;

/// The absolute offset near zero, as a fraction of the computation's scale, in f32 (the CPU
/// shrinks it by 2^-29, the ratio of f64 to f32 ulps: [`offset_origin`]).
pub const OFFSET_FLOAT_SCALE: f64 = 1.0 / 65536.0;

/// How much further a new ray from a tied hit (a point on two surfaces, [`TIE`]) leaves, as a
/// fraction of the hit's distance: four times the tie tolerance, so that it clears the other
/// surface's tie band too (`spawn_from` in src/tracer/mod.rs, `leave` in hit.wgsl).
pub const TIE_LEAVE: f64 = 4.0 * TIE;

/// Moves a new ray's origin off its surface by the chosen method: [`offset_origin`], or a
/// fixed distance along `n`. `scale` is the magnitude of the computation that produced `p`
/// (see [`offset_origin`]).
pub fn spawn_origin(p: DVec3, n: DVec3, scale: f64, method: RayOffset) -> DVec3 {
    match method {
        RayOffset::Scaled => offset_origin(p, n, scale),
        RayOffset::Fixed(eps) => p + eps * n,
    }
}

/// Moves a point off the surface it lies on, along `n` (the side the new ray leaves on), by an
/// amount that scales with the point's magnitude: Wachter & Binder, "A Fast and Robust Method
/// for Avoiding Self-Intersection" (Ray Tracing Gems, ch. 6). A fixed epsilon is either too
/// small far from the origin (acne: the new ray hits its own surface) or too large near it
/// (detached shadows, light leaking through thin objects). Adding an integer to the float's
/// bit pattern moves it by a number of ulps, i.e. proportionally to its magnitude; near zero,
/// where ulps become tiny, a small absolute offset takes over.
///
/// The constants are the chapter's f32 ones (origin 1/32, float scale 1/65536, int scale 256)
/// with the float scale shrunk by 2^-29, the ratio of f64 to f32 ulps: the reference's own
/// rounding error is that much smaller, so its offset is too.
///
/// One change: the chapter's near-origin threshold and absolute offset assume a scene of unit
/// size. Near zero the error of `p` is set not by `p` but by the numbers it was computed from,
/// the ray's origin and its length, so both are multiplied by `scale` = max(|origin|, t) of
/// the ray that found `p`: a 2 mm scene then gets offsets 1000 times smaller than a 2 m one.
///
/// And one more: of the chapter's move only its part along `n` is kept. Each coordinate moves
/// by ulps of its own magnitude, so off the axes the move also slides the point sideways, by
/// up to 256 ulps of its largest coordinate; a ray that travels far and comes back (a floor
/// seen in a mirror dome 1e4 away, around the camera) then lands that far beside where it
/// should: 0.2 in f32 at 1e4, which put 14% of that image's pixels over 1/255 between the
/// backends. Along `n` the move is the chapter's, so it clears the surface as before.
pub fn offset_origin(p: DVec3, n: DVec3, scale: f64) -> DVec3 {
    let origin = scale * OFFSET_ORIGIN;
    let float_scale = scale * OFFSET_FLOAT_SCALE / (1u64 << 29) as f64;
    let mut out = p;
    for i in 0..3 {
        let offset = (OFFSET_INT_SCALE * n[i]) as i64;
        let bits = p[i].to_bits() as i64;
        let moved = f64::from_bits(if p[i] < 0.0 {
            bits.wrapping_sub(offset)
        } else {
            bits.wrapping_add(offset)
        } as u64);
        out[i] = if p[i].abs() < origin {
            p[i] + float_scale * n[i]
        } else {
            moved
        };
    }
    p + (out - p).dot(n) * n
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Material, MaterialKind, Shape};

    #[test]
    fn the_origin_is_the_scenes_own_and_moves_with_it_exactly() {
        let cornell = Scene::builtin("cornell").expect("cornell");
        assert_eq!(origin(&cornell), DVec3::ZERO);
        let mut moved = cornell.clone();
        moved.camera.position = DVec3::new(40.0, -3.0, 9.0);
        assert_eq!(origin(&moved), DVec3::ZERO, "the camera does not move it");
        for by in [1e5, -3.75e9, 1e12] {
            assert_eq!(
                origin(&cornell.translated(DVec3::splat(by))),
                DVec3::splat(by)
            );
        }
    }

    #[test]
    fn a_ground_sphere_does_not_pull_the_origin_away_from_the_detail() {
        // Spheres of radius 0.2-1 on a ground sphere of radius 1000 (the usual way to make a
        // floor of spheres): the origin stays among the small ones, not 1000 below them.
        let mut s = Scene::new();
        let m = s.add_material(Material::new("m", MaterialKind::Diffuse));
        s.add_object(
            Shape::Sphere {
                center: DVec3::new(0.0, -1000.0, 0.0),
                radius: 1000.0,
            },
            m,
        );
        for i in 0..5 {
            let x = i as f64 - 2.0;
            let r = 0.2 + 0.2 * i as f64;
            s.add_object(
                Shape::Sphere {
                    center: DVec3::new(x, r, 0.5 * x),
                    radius: r,
                },
                m,
            );
        }
        let o = origin(&s);
        assert!(
            (o - DVec3::new(0.0, 0.5, 0.0)).abs().max_element() < 2.0,
            "{o}"
        );
        // Control: the ground alone is its own origin.
        let mut only_ground = Scene::new();
        let g = only_ground.add_material(Material::new("m", MaterialKind::Diffuse));
        only_ground.add_object(
            Shape::Sphere {
                center: DVec3::new(0.0, -1000.0, 0.0),
                radius: 1000.0,
            },
            g,
        );
        assert_eq!(origin(&only_ground), DVec3::new(0.0, -1000.0, 0.0));
    }
}
