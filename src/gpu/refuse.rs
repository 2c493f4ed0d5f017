//! The refusals of a scene before the GPU renders it, where its f32 would silently draw another
//! image than the CPU's: camera samples too close together to tell apart, and a mirror or
//! refractive object around the camera too large for the rest of the scene, and things too
//! far or too small for f32 beside the rest ([`placeable`]).

use crate::{Error, Result, Scene, short};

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
pub(super) fn enclosing_resolved(scene: &Scene) -> Result<()> {
    let eye = scene.camera.position;
    let items = crate::rules::items(scene);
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
/// inset ([`crate::CHECKER_INSET`], 2^-10 of a side), so the cube behind a surface that lies
/// on a cube's face is still the one the CPU finds. A plane's points are judged at the
/// camera's distance from the origin plus twice its height above the plane (the floor seen
/// 60 degrees from straight down). Round three: cubes of 1e-5 on a floor 14 away, 88% of the
/// pixels off; of 0.5 seen from 1.4e5 away, as many.
pub const MAX_CHECKER_RATIO: f64 = 4096.0;

/// Refuses a scene with a thing the GPU's f32 cannot place beside the rest: a bounded object
/// farther than [`MAX_DISTANCE_RATIO`] times its size from where the scene is placed, a
/// checker whose cubes are smaller than 1/[`MAX_CHECKER_RATIO`] of the distance they are seen
/// at, or an instance scaled below f32's smallest normal number (flushed to 0 on the GPU: the
/// instance vanished, round three). The first two only where the scene is placed: packed in
/// world coordinates (the bench's "world f32" rows, a measurement of what placing buys), its
/// f32 errors are what is measured.
pub(super) fn placeable(scene: &Scene) -> Result<()> {
    normal_scales(scene)?;
    in_range(scene)?;
    iors_resolved(scene)?;
    if scene.render.numerics.camera_relative {
        resolved_where_placed(scene)?;
        triangles_resolved(scene)?;
        camera_off_planes(scene)?;
    }
    Ok(())
}

/// The largest index of refraction, and the inverse of the smallest, the GPU renders: 2^7.
/// Past it the directions a refraction leaves in crowd within 1/ior of the normal, and f32's
/// rounding decides total internal reflection differently from f64. Measured on the
/// total_internal parity scene (64x64, lavapipe): ior 128 0 pixels over 0.1, 200 2, 400 10,
/// 1000 40 (1%); an ior of 1.3e-8 in an opened water box, 54 of 576 (round three's fuzzer).
pub const MAX_IOR: f64 = 128.0;

/// Refuses a refractive material whose ior is past [`MAX_IOR`] or below its inverse.
fn iors_resolved(scene: &Scene) -> Result<()> {
    for m in &scene.materials {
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
fn camera_off_planes(scene: &Scene) -> Result<()> {
    let origin = crate::rules::origin(scene);
    let eye = scene.camera.position;
    for it in crate::rules::items(scene) {
        let Some((point, normal)) = it.plane else {
            continue;
        };
        let ulp = |v: glam::DVec3| (v - origin).abs().dot(normal.abs()) * f32::EPSILON as f64;
        // And at least 2^-40 of the camera's and the plane's distance from the origin: nearer,
        // where one backend takes a hit at t ~ 0 the other does not (a camera 1e-17 above a
        // floor 10 away, half the image apart; 1e-15 none).
        let far = (eye - origin).abs().max_element() + (point - origin).abs().max_element();
        let resolution = (ulp(eye) + ulp(point)).max(far * 2f64.powi(-40));
        let height = (eye - point).dot(normal).abs();
        if height < MIN_PLANE_HEIGHT * resolution {
            return Err(Error::Limits(format!(
                "the camera is {} from the plane of {}, where the GPU's f32 resolves its height \
                 only to {}: which side its rays leave from would silently be f32's rounding; \
                 move it at least {} off the plane ({MIN_PLANE_HEIGHT} times that) or render \
                 with --backend cpu",
                short(height),
                label(scene, &it),
                short(resolution),
                short(MIN_PLANE_HEIGHT * resolution)
            )));
        }
    }
    Ok(())
}

/// How many times the median object's size a triangle that reaches the rest of the scene may
/// be on the GPU: 2^15. Its f32 intersection is known to 2^-24 of its extent, so near the
/// rest its surface is off by up to 2^-9 of the median object, which shadows and contacts
/// show. Measured on the glass_in_out parity scene (median about 1) with a quad's edge made
/// long (64x64, lavapipe): 1e4 1 pixel over 1/255, 3e4 4, 1e5 15 and 11 over 0.1 (round
/// three's fuzzer).
pub const MAX_TRIANGLE_RATIO: f64 = 32_768.0;

/// Refuses a triangle more than [`MAX_TRIANGLE_RATIO`] times the rest of the scene's size that
/// reaches where the scene is placed (its box within its size of the origin): a triangle
/// object, or an instance's largest triangle as scaled. The rest's size is the median of the
/// other bounded things, or without any the camera's distance from the origin (a mesh
/// instance stretched by 1e11 around the camera over a floor: 258 of 576 pixels over 1/255).
fn triangles_resolved(scene: &Scene) -> Result<()> {
    let items = crate::rules::items(scene);
    let origin = crate::rules::origin(scene);
    let median = crate::rules::median_size(&items);
    let bounded = items.iter().filter(|i| i.bounds.is_some()).count();
    let camera = scene.camera.position.distance(origin);
    // Each mesh's largest triangle extent along each axis, in its own space.
    let extents: Vec<glam::DVec3> = (scene.meshes.iter())
        .map(|m| {
            (m.triangles.iter()).fold(glam::DVec3::ZERO, |e, t| {
                e.max(t[0].max(t[1]).max(t[2]) - t[0].min(t[1]).min(t[2]))
            })
        })
        .collect();
    for it in &items {
        let triangle = match it.kind {
            "object" => match scene.objects.get(it.number - 1).map(|o| &o.shape) {
                Some(crate::Shape::Triangle { .. }) => it.size,
                _ => continue,
            },
            _ => match scene.instances.get(it.number - 1) {
                Some(i) => extents
                    .get(i.mesh.0)
                    .map_or(0.0, |e| (i.transform.scale.abs() * *e).length()),
                None => continue,
            },
        };
        // The rest: with the thing itself the only bounded one, or the larger of two (which
        // the median then is), the camera's distance.
        let rest = if bounded > 1 { median } else { camera };
        let rest = if rest == it.size && bounded <= 2 {
            camera
        } else {
            rest
        };
        if rest > 0.0 && triangle > MAX_TRIANGLE_RATIO * rest && it.distance(origin) < triangle {
            return Err(Error::Limits(format!(
                "{} has a triangle {} across, {} times the size of the rest of the scene ({}): \
                 near the rest f32 finds its surface only to {} (2^-24 of its size), and the \
                 GPU's shadows and contacts there would silently be others; keep its triangles \
                 at most {} across ({MAX_TRIANGLE_RATIO} times the rest) or render with \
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

/// The largest value a ray's colour may reach on the GPU: 2^96, leaving f32 (whose largest is
/// about 2^128) room for the sums and products of shading.
const MAX_VALUE_LOG2: f64 = 96.0;

/// Refuses tints above 1 that over `max_depth` bounces carry the brightest local term past
/// [`MAX_VALUE_LOG2`]: f32 overflows where f64 does not (round three's fuzzer: a mirror chain
/// with a tint of -1e5 at depth 8, 181 of 576 pixels off).
fn in_range(scene: &Scene) -> Result<()> {
    let tinted = scene
        .materials
        .iter()
        .filter(|m| m.kind != crate::MaterialKind::Diffuse);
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
    let local = (scene.materials.iter())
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

/// The distance and checker rules of [`placeable`].
fn resolved_where_placed(scene: &Scene) -> Result<()> {
    let origin = crate::rules::origin(scene);
    let eye = scene.camera.position;
    let camera = eye.distance(origin);
    for it in crate::rules::items(scene) {
        // The camera's own distance is left to [`narrow_enough`]: it moves the whole image by
        // 2^-24 of it, which is under a sample's angle.
        let far = it.farthest(origin);
        let size = it.size;
        if size > 0.0 && far > MAX_DISTANCE_RATIO * size {
            return Err(Error::Limits(format!(
                "{} is {} across and {} from where the GPU places the scene (among what the \
                 camera sees near it, {}): f32 resolves {} there, more than \
                 1/{MAX_DISTANCE_RATIO} of its size, and the GPU's image of it would silently \
                 be another; keep it within {} of that point ({MAX_DISTANCE_RATIO} times its \
                 size), make it larger, or render with --backend cpu",
                label(scene, &it),
                short(size),
                short(far),
                point(origin),
                short(far * f32::EPSILON as f64 / 2.0),
                short(MAX_DISTANCE_RATIO * size),
            )));
        }
        let Some(cube) = it.checker else { continue };
        let seen = match it.plane {
            Some(_) => camera + 2.0 * it.distance(eye),
            None => far.max(camera),
        };
        if seen > MAX_CHECKER_RATIO * cube {
            return Err(Error::Limits(format!(
                "{} has a checker of cubes {} across, seen {} from where the GPU places the \
                 scene ({}): f32 resolves {} there, more than 1/{MAX_CHECKER_RATIO} of a cube, \
                 and its cells would silently land elsewhere on the GPU; make the cubes at \
                 least {} (1/{MAX_CHECKER_RATIO} of that distance), bring the camera nearer, \
                 or render with --backend cpu",
                label(scene, &it),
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
