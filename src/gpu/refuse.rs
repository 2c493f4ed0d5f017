//! The refusals of a scene before the GPU renders it, where its f32 would silently draw another
//! image than the CPU's: camera samples too close together to tell apart, and a mirror or
//! refractive sphere around the camera too large for the rest of the scene.

use crate::{Error, Result, Scene};

/// The narrowest angle between neighbouring camera samples the GPU renders: 2^-22 radians,
/// four units of f32's rounding of a unit direction. Measured on lavapipe, a 64x64 view of a
/// sphere's silhouette: fov 0.001 degrees (2.7e-7 between pixels) 0 pixels over 1/255 against
/// the CPU; 1e-4 (2.7e-8) 64 pixels, rays 1% apart; 1e-7 half the image, rays 33% apart.
pub const MIN_SAMPLE_ANGLE: f64 = 1.0 / 4_194_304.0;

/// Refuses a camera whose neighbouring samples are closer than [`MIN_SAMPLE_ANGLE`]: f32
/// directions cannot tell them apart, and the GPU's image would silently be another.
pub(super) fn narrow_enough(scene: &Scene) -> Result<()> {
    crate::rules::samples_resolved(
        scene,
        MIN_SAMPLE_ANGLE,
        "the GPU's f32",
        "; widen the fov or render with --backend cpu",
    )
}

/// How many times the reach of the rest of the scene a mirror or refractive sphere around the
/// camera may be on the GPU: 2^17. Such a sphere sends rays back past the camera, where they
/// see the rest of the scene magnified, so its hit points' f32 rounding (2^-24 of its radius)
/// lands in the image as a shift of what they see. Measured on lavapipe, a 64x64 view of a
/// floor and a ball (reach 3.7) inside a mirror sphere centred on the camera: radius 1e5 0
/// pixels over 1/255 against the CPU, 3e5 (8e4 times the reach) 0 with the largest error
/// 0.0036, 1e6 77 pixels, 1e7 16% of the image; a fresnel glass sphere 0 up to 1e6, 18% at 1e9.
pub const MAX_ENCLOSING_RATIO: f64 = 131_072.0;

/// Refuses a mirror or refractive sphere around the camera that is more than
/// [`MAX_ENCLOSING_RATIO`] times the reach of the rest of the scene (the farthest light,
/// plane, or corner of another bounded object from the camera): the GPU's image of what it
/// reflects back would silently be another.
pub(super) fn enclosing_resolved(scene: &Scene) -> Result<()> {
    let eye = scene.camera.position;
    let secondary = |m: crate::MaterialId| {
        scene
            .materials
            .get(m.0)
            .is_some_and(|m| m.kind != crate::MaterialKind::Diffuse)
    };
    let encloses = |o: &crate::Object| match o.shape {
        crate::Shape::Sphere { center, radius } => {
            secondary(o.material) && center.distance(eye) < radius
        }
        _ => false,
    };
    let far = |b: crate::scene::aabb::Aabb| (b.min - eye).abs().max((b.max - eye).abs()).length();
    let mesh_bounds: Vec<crate::scene::aabb::Aabb> =
        scene.meshes.iter().map(|m| m.bounds()).collect();
    let reach = scene
        .objects
        .iter()
        .filter(|o| !encloses(o))
        .map(|o| match (o.shape.bounds(), o.shape.plane()) {
            (Some(b), _) => far(b),
            (None, Some((point, normal))) => ((eye - point).dot(normal) / normal.length()).abs(),
            (None, None) => 0.0,
        })
        .chain(
            scene
                .instances
                .iter()
                .filter_map(|i| mesh_bounds.get(i.mesh.0).map(|b| far(i.bounds(b)))),
        )
        .chain(scene.lights.iter().map(|l| l.position.distance(eye)))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    if reach <= 0.0 {
        return Ok(());
    }
    for (i, o) in scene.objects.iter().enumerate() {
        let crate::Shape::Sphere { radius, .. } = o.shape else {
            continue;
        };
        if encloses(o) && radius > MAX_ENCLOSING_RATIO * reach {
            return Err(Error::Limits(format!(
                "object {} is a {} sphere of radius {radius:.3e} around the camera, {:.1e} \
                 times the reach of the rest of the scene ({reach:.3e}, its farthest light, \
                 plane or object from the camera): the rays it sends back land up to \
                 {:.1e} off in the GPU's f32, which the image would show; keep its radius at \
                 most {:.3e} ({MAX_ENCLOSING_RATIO} times the reach) or render with --backend cpu",
                i + 1,
                if matches!(
                    scene.materials.get(o.material.0).map(|m| &m.kind),
                    Some(crate::MaterialKind::Mirror)
                ) {
                    "mirror"
                } else {
                    "refractive"
                },
                radius / reach,
                radius * f32::EPSILON as f64 / 2.0,
                MAX_ENCLOSING_RATIO * reach,
            )));
        }
    }
    Ok(())
}
