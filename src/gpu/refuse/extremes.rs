//! The refusals round three's differential fuzzer led to (tests/differential.rs): values and
//! shapes at the edges of f32's range, beside the placement's rules of [`super::placeable`].

use super::label;
use crate::{Error, Result, Scene, short};
use glam::DVec3;

/// The largest index of refraction, and the inverse of the smallest, the GPU renders: 2^7.
/// Past it the directions a refraction leaves in crowd within 1/ior of the normal, and f32's
/// rounding decides total internal reflection differently from f64. Measured on the
/// total_internal parity scene (64x64, lavapipe): ior 128 0 pixels over 0.1, 200 2, 400 10,
/// 1000 40 (1%); an ior of 1.3e-8 in an opened water box, 54 of 576 (round three's fuzzer).
pub const MAX_IOR: f64 = 128.0;

/// Refuses a refractive material whose ior is past [`MAX_IOR`] or below its inverse.
pub(super) fn iors_resolved(scene: &Scene, used: &[bool]) -> Result<()> {
    for (m, _) in scene.materials.iter().zip(used).filter(|u| *u.1) {
        if let crate::MaterialKind::Refractive { ior, .. } = m.kind
            && !(1.0 / MAX_IOR..=MAX_IOR).contains(&ior)
        {
            return Err(Error::Limits(format!(
                "material `{}` has an ior of {}, outside the 1/{MAX_IOR} to {MAX_IOR} the GPU's \
                 f32 refracts like f64 (its total internal reflection would silently differ); \
                 keep it within those or render with --backend cpu",
                crate::escape(&m.name, 40),
                short(ior)
            )));
        }
    }
    Ok(())
}

/// How many times f32's resolution of its height the camera must be from a plane on the GPU:
/// 4. Nearer, its rays' side of the plane is f32's rounding. Measured on a checker floor with
/// the camera 10 from the origin and at a height h (24x24, lavapipe): 1e-6 0 pixels over
/// 1/255, 1e-7 (about twice the resolution) 153 over 0.1, 1e-45 (flushed to 0) half the image;
/// with the origin on the floor (its height then exact in f32), 1e-15 0 and 1e-17 half.
pub const MIN_PLANE_HEIGHT: f64 = 4.0;

/// Refuses a camera within [`MIN_PLANE_HEIGHT`] times f32's resolution of its height above
/// a plane: the rounding of the camera's and the plane's placed coordinates along the normal.
pub(super) fn camera_off_planes(
    scene: &Scene,
    items: &[crate::rules::Item],
    origin: DVec3,
) -> Result<()> {
    let eye = scene.camera.position;
    for it in items {
        let Some((point, normal)) = it.plane else {
            continue;
        };
        let ulp = |v: glam::DVec3| (v - origin).abs().dot(normal.abs()) * f32::EPSILON as f64;
        // And at least 2^-40 of the distances the view spans (the camera's and the plane's
        // from the origin, and the camera's to what it looks at): nearer, where one backend
        // takes a hit at t ~ 0 the other does not (a camera 1e-17 above a floor 10 away, half
        // the image apart; 1e-15 none). And never below f32's smallest normal number, under
        // which the GPU flushes the height to 0 (1e-39 above a floor placed at the camera's
        // foot).
        let far = (eye - origin).abs().max_element()
            + (point - origin).dot(normal).abs()
            + eye.distance(scene.camera.look_at);
        let resolution = (ulp(eye) + ulp(point))
            .max(far * 2f64.powi(-40))
            .max(f32::MIN_POSITIVE as f64);
        let height = (eye - point).dot(normal).abs();
        if height < MIN_PLANE_HEIGHT * resolution {
            return Err(Error::Limits(format!(
                "the camera is {} from the plane of {}, where the GPU's f32 resolves its height \
                 only to {}: which side its rays leave from would silently be f32's rounding; \
                 move it at least {} off the plane ({MIN_PLANE_HEIGHT} times that) or render \
                 with --backend cpu",
                short(height),
                label(scene, it),
                short(resolution),
                short(MIN_PLANE_HEIGHT * resolution)
            )));
        }
    }
    Ok(())
}

/// How many times the near scene's size a triangle that reaches it may be on the GPU: 2^13.
/// Its f32 intersection is known to 2^-24 of its extent, so near the rest its surface is off
/// by up to 2^-11 of the near scene, which shadows and contacts show. Measured on the
/// glass_in_out parity scene (its near box 4.4 across) with a quad's edge made long (64x64,
/// lavapipe): 1e4 1 pixel over 1/255, 3e4 4, 1e5 15 and 11 over 0.1 (round three's fuzzer).
pub const MAX_TRIANGLE_RATIO: f64 = 8192.0;

/// Refuses a triangle more than [`MAX_TRIANGLE_RATIO`] times the near scene's size (the box
/// the placement is the centre of, `near`; without one, the camera's distance from the
/// origin) that reaches where the scene is placed (its box within its size of the origin,
/// its plane within the near scene's size): a triangle object, or an instance's largest
/// triangle as scaled (a tetrahedron instance
/// stretched by 1e11 around the camera over a floor: 258 of 576 pixels over 1/255).
pub(super) fn triangles_resolved(
    scene: &Scene,
    items: &[crate::rules::Item],
    origin: DVec3,
    near: f64,
) -> Result<()> {
    let camera = scene.camera.position.distance(origin);
    let rest = if near > 0.0 { near } else { camera };
    if rest <= 0.0 {
        return Ok(());
    }
    // Each mesh's largest triangle extent along each axis, in its own space.
    let extents: Vec<DVec3> = (scene.meshes.iter())
        .map(|m| {
            (m.triangles.iter()).fold(DVec3::ZERO, |e, t| {
                e.max(t[0].max(t[1]).max(t[2]) - t[0].min(t[1]).min(t[2]))
            })
        })
        .collect();
    for it in items {
        let triangle = match it.kind {
            "object" => match scene.objects.get(it.number - 1).map(|o| &o.shape) {
                Some(crate::Shape::Triangle { .. } | crate::Shape::SmoothTriangle(_)) => it.size,
                _ => continue,
            },
            _ => match scene.instances.get(it.number - 1) {
                Some(i) => extents
                    .get(i.mesh.0)
                    .map_or(0.0, |e| (i.transform.scale.abs() * *e).length()),
                None => continue,
            },
        };
        if triangle > MAX_TRIANGLE_RATIO * rest
            && it.distance(origin) < triangle
            && nearest_plane(scene, it, origin) < rest
        {
            return Err(Error::Limits(format!(
                "{} has a triangle {} across, {} times the size of the scene near the camera \
                 ({}): there f32 finds its surface only to {} (2^-24 of its size), and the \
                 GPU's shadows and contacts would silently be others; keep its triangles at \
                 most {} across ({MAX_TRIANGLE_RATIO} times that size) or render with \
                 --backend cpu",
                label(scene, it),
                short(triangle),
                short(triangle / rest),
                short(rest),
                short(triangle * f32::EPSILON as f64 / 2.0),
                short(MAX_TRIANGLE_RATIO * rest),
            )));
        }
    }
    Ok(())
}

/// How near `origin` the planes of the triangles of `it` (a triangle object or an instance)
/// pass: what decides whether their f32 error lands in the near scene, where a mirror room
/// scaled by 1e5 around it has its faces 1e4 away (and agrees).
fn nearest_plane(scene: &Scene, it: &crate::rules::Item, origin: DVec3) -> f64 {
    let plane = |[a, b, c]: [DVec3; 3]| {
        let n = (b - a).cross(c - a);
        let len = n.length();
        match len > 0.0 && len.is_finite() {
            true => ((origin - a).dot(n) / len).abs(),
            false => f64::INFINITY,
        }
    };
    match it.kind {
        "object" => match scene.objects.get(it.number - 1).map(|o| &o.shape) {
            Some(crate::Shape::Triangle { vertices }) => plane(*vertices),
            Some(crate::Shape::SmoothTriangle(t)) => plane(t.vertices),
            _ => f64::INFINITY,
        },
        _ => {
            let Some(inst) = scene.instances.get(it.number - 1) else {
                return f64::INFINITY;
            };
            let Some(mesh) = scene.meshes.get(inst.mesh.0) else {
                return f64::INFINITY;
            };
            let at = inst.placement();
            (mesh.triangles.iter())
                .map(|t| plane(t.map(|v| at.point(v))))
                .fold(f64::INFINITY, f64::min)
        }
    }
}

/// The largest value a ray's colour may reach on the GPU: 2^96, leaving f32 (whose largest is
/// about 2^128) room for the sums and products of shading.
const MAX_VALUE_LOG2: f64 = 96.0;

/// Refuses tints above 1 that over `max_depth` bounces carry the brightest local term past
/// [`MAX_VALUE_LOG2`]: f32 overflows where f64 does not (round three's fuzzer: a mirror chain
/// with a tint of -1e5 at depth 8, 181 of 576 pixels off).
pub(super) fn in_range(scene: &Scene, used: &[bool]) -> Result<()> {
    let used_ones = || {
        (scene.materials.iter().zip(used))
            .filter(|u| *u.1)
            .map(|u| u.0)
    };
    let tinted = used_ones().filter(|m| m.kind != crate::MaterialKind::Diffuse);
    let Some(worst) = tinted.max_by(|a, b| {
        let t = |m: &crate::Material| m.tint.abs().max_element();
        t(a).total_cmp(&t(b))
    }) else {
        return Ok(());
    };
    let tint = worst.tint.abs().max_element();
    if tint <= 1.0 {
        return Ok(());
    }
    let lights: f64 = (scene.lights.iter())
        .map(|l| (l.color * l.intensity).abs().max_element())
        .sum();
    let local = used_ones()
        .map(|m| {
            let c = m
                .checker
                .map_or(m.color, |k| m.color.abs().max(k.color.abs()));
            (m.ambient.abs() + m.diffuse.abs()) * c.abs().max_element() + m.specular.abs()
        })
        .fold(scene.render.background.abs().max_element(), f64::max);
    let depth = scene.render.max_depth as f64;
    let log2 = (1.0 + lights).log2() + local.max(1.0).log2() + depth * tint.log2();
    if log2 > MAX_VALUE_LOG2 {
        return Err(Error::Limits(format!(
            "material `{}` has a tint of {}, which over max_depth {} bounces carries a colour \
             to about 2^{:.0}, past the 2^{MAX_VALUE_LOG2} the GPU's f32 holds in its shading \
             (f64 holds it, and the image would silently be another); lower the tint or \
             max_depth, or render with --backend cpu",
            crate::escape(&worst.name, 40),
            short(tint),
            scene.render.max_depth,
            log2
        )));
    }
    Ok(())
}
