//! The refusals of a scene before the GPU renders it, where its f32 would silently draw another
//! image than the CPU's: camera samples too close together to tell apart, and a mirror or
//! refractive object around the camera too large for the rest of the scene, and things too
//! far or too small for f32 beside the rest ([`placeable`]).

use crate::{Error, Result, Scene, short};
use glam::DVec3;

mod extremes;
pub use extremes::{MAX_IOR, MAX_TRIANGLE_RATIO, MIN_PLANE_HEIGHT};
use extremes::{camera_off_planes, in_range, iors_resolved, triangles_resolved};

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

/// Refuses a mirror or refractive object around the camera that is more than
/// [`MAX_ENCLOSING_RATIO`] times the reach of the rest of the scene (the farthest light,
/// plane, or corner of another bounded object from the camera): the GPU's image of what it
/// reflects back would silently be another. Around the camera: a sphere the camera is inside,
/// and a triangle or instance whose box is nearer to the camera than its own size (the faces
/// of a mirror mesh scaled by 1e14 around it: round three, 48-100% of the pixels off).
fn enclosing_resolved(scene: &Scene, items: &[crate::rules::Item]) -> Result<()> {
    let eye = scene.camera.position;
    let encloses = |it: &crate::rules::Item| {
        it.secondary
            && match sphere_of(scene, it) {
                Some((center, radius)) => center.distance(eye) < radius,
                None => it.bounds.is_some() && it.distance(eye) < it.size,
            }
    };
    let reach = (items.iter().filter(|it| !encloses(it)))
        .map(|it| it.farthest(eye))
        .chain(scene.lights.iter().map(|l| l.position.distance(eye)))
        .filter(|d| d.is_finite())
        .fold(0.0, f64::max);
    if reach <= 0.0 {
        return Ok(());
    }
    for it in items.iter().filter(|it| encloses(it)) {
        let (what, size) = match sphere_of(scene, it) {
            Some((_, radius)) => ("sphere of radius", radius),
            None if it.kind == "instance" => ("instance of size", it.size),
            None => ("triangle of size", it.size),
        };
        if size > MAX_ENCLOSING_RATIO * reach {
            return Err(Error::Limits(format!(
                "{} {} is a {} {what} {size:.3e} around the camera, {:.1e} \
                 times the reach of the rest of the scene ({reach:.3e}, its farthest light, \
                 plane or object from the camera): the rays it sends back land up to \
                 {:.1e} off in the GPU's f32, which the image would show; keep its {} at \
                 most {:.3e} ({MAX_ENCLOSING_RATIO} times the reach) or render with --backend cpu",
                it.kind,
                it.number,
                secondary_name(scene, it),
                size / reach,
                size * f32::EPSILON as f64 / 2.0,
                if what.starts_with("sphere") {
                    "radius"
                } else {
                    "size"
                },
                MAX_ENCLOSING_RATIO * reach,
            )));
        }
    }
    Ok(())
}

/// The centre and radius of the item if it is a sphere.
fn sphere_of(scene: &Scene, it: &crate::rules::Item) -> Option<(glam::DVec3, f64)> {
    if it.kind != "object" {
        return None;
    }
    match scene.objects.get(it.number - 1)?.shape {
        crate::Shape::Sphere { center, radius } => Some((center, radius)),
        _ => None,
    }
}

/// "mirror" or "refractive": what a secondary item's (first) material is.
fn secondary_name(scene: &Scene, it: &crate::rules::Item) -> &'static str {
    let kind = |m: crate::MaterialId| scene.materials.get(m.0).map(|m| m.kind);
    let first = if it.kind == "object" {
        scene
            .objects
            .get(it.number - 1)
            .and_then(|o| kind(o.material))
    } else {
        scene.instances.get(it.number - 1).and_then(|i| {
            let mesh = scene.meshes.get(i.mesh.0)?;
            let mut ids = i.material.into_iter().chain(mesh.materials.iter().copied());
            ids.find_map(|m| kind(m).filter(|k| *k != crate::MaterialKind::Diffuse))
        })
    };
    match first {
        Some(crate::MaterialKind::Mirror) => "mirror",
        _ => "refractive",
    }
}

/// How many times its own size a bounded object may be from where the GPU places the scene:
/// 2^16. f32 resolves 2^-24 of a coordinate's magnitude, so
/// there its surface points and normals are known to 2^-8 of its size, a shading error of
/// at most about 1/255; farther, what it shows depends on f32's rounding. Such an object is
/// off in the distance, left out of the placement ([`crate::rules::NEAR_GAP`]): a sphere of
/// radius 0.5 at 1e9 beside a scene at the origin, an instance at 1e15.
pub const MAX_DISTANCE_RATIO: f64 = 65_536.0;

/// How many times a checker's cube side the points it is looked up at may be from where the
/// GPU places the scene: 2^12. There f32 resolves 2^-12 of a side, a quarter of the checker's
/// inset ([`crate::scene::CHECKER_INSET`], 2^-10 of a side), so the cube behind a surface that lies
/// on a cube's face is still the one the CPU finds. A thing's points are judged at the
/// camera's distance from the origin plus twice the thing's from the camera (a floor seen 60
/// degrees from straight down). Round three: cubes of 1e-5 on a floor 14 away, 88% of the
/// pixels off; of 0.5 seen from 1.4e5 away, as many.
pub const MAX_CHECKER_RATIO: f64 = 4096.0;

/// Refuses a scene with a thing the GPU's f32 cannot place beside the rest: a bounded object
/// farther than [`MAX_DISTANCE_RATIO`] times its size from where the scene is placed, a
/// checker whose cubes are smaller than 1/[`MAX_CHECKER_RATIO`] of the distance they are seen
/// at, or an instance scaled below f32's smallest normal number (flushed to 0 on the GPU: the
/// instance vanished, round three). The first two only where the scene is placed: packed in
/// world coordinates (the bench's "world f32" rows, a measurement of what placing buys), its
/// f32 errors are what is measured. The mirror or glass thing around the camera
/// ([`enclosing_resolved`]) too. Gives where the scene is packed ([`crate::rules::origin`], or
/// the world's origin unplaced), so that the packing need not work it out again.
pub(super) fn placeable(scene: &Scene) -> Result<DVec3> {
    // The scene's items once for every rule (500k triangles: 0.1 s a pass).
    let items = crate::rules::items(scene);
    enclosing_resolved(scene, &items)?;
    normal_scales(scene)?;
    let used = scene.used_materials();
    in_range(scene, &used)?;
    iors_resolved(scene, &used)?;
    if !scene.render.numerics.camera_relative {
        return Ok(DVec3::ZERO);
    }
    let (origin, near) = crate::rules::placement(scene, &items);
    resolved_where_placed(scene, &items, origin)?;
    triangles_resolved(scene, &items, origin, near)?;
    camera_off_planes(scene, &items, origin)?;
    Ok(origin)
}

/// The distance and checker rules of [`placeable`].
fn resolved_where_placed(scene: &Scene, items: &[crate::rules::Item], origin: DVec3) -> Result<()> {
    let eye = scene.camera.position;
    let camera = eye.distance(origin);
    let median = crate::rules::median_size(items);
    for it in items {
        // The camera's own distance is left to [`narrow_enough`]: it moves the whole image by
        // 2^-24 of it, which is under a sample's angle.
        let far = it.farthest(origin);
        let size = it.size;
        // Judged against its size or the median object's, the larger: a sliver of a mesh
        // beside the rest is under a pixel, whatever f32 makes of it.
        let scale = size.max(median);
        if size > 0.0 && far > MAX_DISTANCE_RATIO * scale {
            let of = match scale > size {
                true => format!("the scene's median object ({})", short(scale)),
                false => "its size".to_string(),
            };
            return Err(Error::Limits(format!(
                "{} is {} across and {} from where the GPU places the scene (among what the \
                 camera sees near it, {}): f32 resolves {} there, more than 1/256 of {of}, and \
                 the GPU's image of it would silently be another; keep it within {} of that \
                 point ({MAX_DISTANCE_RATIO} times that), make it larger, or render with \
                 --backend cpu",
                label(scene, it),
                short(size),
                short(far),
                point(origin),
                short(far * f32::EPSILON as f64 / 2.0),
                short(MAX_DISTANCE_RATIO * scale),
            )));
        }
        let Some(cube) = it.checker else { continue };
        // Where its cells are seen: the camera's distance plus twice its own from the thing
        // (a floor seen 60 degrees from straight down; a ground quad 2000 across is seen near
        // the camera, not at its far corner).
        let seen = camera + 2.0 * it.distance(eye);
        if seen > MAX_CHECKER_RATIO * cube {
            return Err(Error::Limits(format!(
                "{} has a checker of cubes {} across, seen {} from where the GPU places the \
                 scene ({}): f32 resolves {} there, more than 1/{MAX_CHECKER_RATIO} of a cube, \
                 and its cells would silently land elsewhere on the GPU; make the cubes at \
                 least {} (1/{MAX_CHECKER_RATIO} of that distance), bring the camera nearer, \
                 or render with --backend cpu",
                label(scene, it),
                short(cube),
                short(seen),
                point(origin),
                short(seen * f32::EPSILON as f64 / 2.0),
                short(seen / MAX_CHECKER_RATIO),
            )));
        }
    }
    Ok(())
}

/// The scale rule of [`placeable`].
fn normal_scales(scene: &Scene) -> Result<()> {
    for (i, inst) in scene.instances.iter().enumerate() {
        let s = inst.transform.scale.abs().min_element();
        if s < f32::MIN_POSITIVE as f64 {
            return Err(Error::Limits(format!(
                "instance {} (of mesh `{}`): its scale {} is below f32's smallest normal number \
                 ({}), which the GPU flushes to 0 (the instance would vanish); scale it by at \
                 least that or render with --backend cpu",
                i + 1,
                scene
                    .meshes
                    .get(inst.mesh.0)
                    .map_or("?".into(), |m| crate::escape(&m.name, 40)),
                short(s),
                short(f32::MIN_POSITIVE as f64),
            )));
        }
    }
    Ok(())
}

/// What a message calls an item: its number and what it is, with where, so that a user finds
/// it in the scene file (the objects' numbers count a mesh's triangles and a quad's two).
fn label(scene: &Scene, it: &crate::rules::Item) -> String {
    let centre = it
        .bounds
        .map_or(glam::DVec3::ZERO, |b| 0.5 * b.min + 0.5 * b.max);
    let what = match (it.kind, sphere_of(scene, it)) {
        ("instance", _) => match scene.instances.get(it.number - 1) {
            Some(i) => match scene.meshes.get(i.mesh.0) {
                Some(m) => format!("of mesh `{}`", crate::escape(&m.name, 40)),
                None => "of a mesh".to_string(),
            },
            None => "of a mesh".to_string(),
        },
        (_, Some((_, radius))) => format!("a sphere of radius {}", short(radius)),
        _ if it.plane.is_some() => "a plane".to_string(),
        _ => "a triangle".to_string(),
    };
    match it.plane {
        Some((p, _)) => format!("{} {} ({what} through {})", it.kind, it.number, point(p)),
        None => format!("{} {} ({what} at {})", it.kind, it.number, point(centre)),
    }
}

/// A point as the messages write it.
fn point(p: glam::DVec3) -> String {
    format!("[{}, {}, {}]", short(p.x), short(p.y), short(p.z))
}
