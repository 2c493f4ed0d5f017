//! Where a scene is placed before it is traced: the origin both backends move it to
//! ([`origin`], [`placed`]), chosen from what the camera sees, and the scene's things as the
//! placement and the GPU's refusals of unresolvable things see them ([`items`]).

use glam::DVec3;

use crate::scene::Scene;
use crate::scene::aabb::Aabb;

/// An origin at least this far from the world's (in its largest coordinate) makes the
/// reference trace the scene moved to it ([`placed`]); nearer, moving would change nothing
/// worth a copy of the scene. The GPU always packs relative to [`origin`].
pub const PLACE_FROM: f64 = 1024.0;

/// The former name of [`PLACE_FROM`], when the scene was placed relative to its camera.
pub const CAMERA_RELATIVE_FROM: f64 = PLACE_FROM;

/// How many times the median object's size an object may be and still count in [`origin`]'s
/// box (a power of two).
pub const OUTLIER: f64 = 16.0;

/// How many times farther from the camera than the nearest plane or object (plus the median
/// object's size) an object may be and still count in [`origin`]'s box: 2^4. Farther, it is
/// off in the distance (a sphere at 1e9 beside a room at the world's origin, an orange ball
/// moved 1000 above the fresnel scene), where pulling the origin to it would cost the near
/// scene, which most of the image shows, its precision (round three: 40% of the GPU's pixels
/// off at 1e9; at 1e3, 16 pixels over 0.1 through the glass). What is left out is still
/// traced relative to the origin, where f32 resolves 2^-24 of its distance: the GPU refuses
/// it where that is more than [`crate::gpu::MAX_DISTANCE_RATIO`]'s share of its size.
/// Measured on the fresnel scene with the orange ball moved up by y (lavapipe, 96x96): at 10
/// and 30, inside the gap, 7 and 13 pixels over 1/255 and none over 0.1; from 100 to 30000,
/// outside it, 0 over 1/255. A power of two.
pub const NEAR_GAP: f64 = 16.0;

/// One geometric thing of a scene, as [`origin`] and the GPU's refusals see it: an object
/// (sphere, plane, triangle) or an instance, with its box or plane and what its materials
/// ask of the precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Item {
    /// "object" or "instance", as the scene file's errors name them.
    pub kind: &'static str,
    /// Its number among the scene's objects or instances, from 1.
    pub number: usize,
    /// The box around it; None for a plane.
    pub bounds: Option<Aabb>,
    /// Its largest side (0 for a plane): an instance's from its mesh scaled and turned, not
    /// from its box where it is placed (at 1e15 the box's corners round to 0.125).
    pub size: f64,
    /// A plane's point and unit normal; None for a bounded thing.
    pub plane: Option<(DVec3, DVec3)>,
    /// Whether one of its materials sends rays on (mirror or refractive).
    pub secondary: bool,
    /// The smallest checker cube side of its materials, if one has a checker.
    pub checker: Option<f64>,
}

impl Item {
    /// The distance from `p` to its nearest point (0 inside its box).
    pub fn distance(&self, p: DVec3) -> f64 {
        match (self.bounds, self.plane) {
            (Some(b), _) => (b.min - p).max(p - b.max).max(DVec3::ZERO).length(),
            (None, Some((point, normal))) => (p - point).dot(normal).abs(),
            (None, None) => 0.0,
        }
    }

    /// The distance from `p` to its box's farthest corner (for a plane, [`Item::distance`]).
    pub fn farthest(&self, p: DVec3) -> f64 {
        match self.bounds {
            Some(b) => (b.min - p).abs().max((b.max - p).abs()).length(),
            None => self.distance(p),
        }
    }
}

/// The scene's objects, then its instances, as [`Item`]s: those whose box or plane is finite.
pub fn items(scene: &Scene) -> Vec<Item> {
    let of = |ids: &mut dyn Iterator<Item = crate::MaterialId>| {
        let (mut secondary, mut checker) = (false, None::<f64>);
        for m in ids.filter_map(|m| scene.materials.get(m.0)) {
            secondary |= m.kind != crate::MaterialKind::Diffuse;
            if let Some(c) = m.checker {
                checker = Some(checker.map_or(c.size, |s| s.min(c.size)));
            }
        }
        (secondary, checker)
    };
    let mut out = Vec::with_capacity(scene.objects.len() + scene.instances.len());
    for (i, o) in scene.objects.iter().enumerate() {
        let (secondary, checker) = of(&mut std::iter::once(o.material));
        let bounds = o.shape.bounds();
        // A plane's point and normal only for what has no box (a triangle has a plane too).
        let plane = match bounds {
            Some(_) => None,
            None => o.shape.plane().map(|(p, n)| (p, n.normalize())),
        };
        out.push(Item {
            kind: "object",
            number: i + 1,
            bounds,
            size: bounds.map_or(0.0, |b| (b.max - b.min).max_element()),
            plane,
            secondary,
            checker,
        });
    }
    // Each mesh's box and materials once: instances of one mesh are many (1e4 of a mesh of
    // 5e4 triangles is a scene the format takes).
    let meshes: Vec<(Aabb, (bool, Option<f64>))> = (scene.meshes.iter())
        .map(|m| {
            let mut ids: Vec<crate::MaterialId> = m.materials.clone();
            ids.sort_unstable_by_key(|id| id.0);
            ids.dedup();
            (m.bounds(), of(&mut ids.into_iter()))
        })
        .collect();
    for (i, inst) in scene.instances.iter().enumerate() {
        let Some((mesh_box, mesh_kind)) = meshes.get(inst.mesh.0) else {
            continue;
        };
        let (secondary, checker) = match inst.material {
            Some(m) => of(&mut std::iter::once(m)),
            None => *mesh_kind,
        };
        let local = crate::Instance {
            transform: crate::MeshTransform {
                translate: DVec3::ZERO,
                ..inst.transform
            },
            offset: DVec3::ZERO,
            ..*inst
        };
        let turned = local.placed_box(mesh_box);
        out.push(Item {
            kind: "instance",
            number: i + 1,
            bounds: Some(inst.bounds(mesh_box)),
            size: (turned.max - turned.min).max_element(),
            plane: None,
            secondary,
            checker,
        });
    }
    out.retain(|it| match (it.bounds, it.plane) {
        (Some(b), _) => {
            b.min.is_finite() && b.max.is_finite() && b.min.x <= b.max.x && it.size.is_finite()
        }
        (None, Some((p, n))) => p.is_finite() && n.is_finite(),
        (None, None) => false,
    });
    out
}

/// Where a scene is placed before it is rounded to f32 (the GPU) or traced far from the world's
/// origin (the CPU): the centre of the box around the bounded objects the camera sees near it,
/// snapped to a grid of 2^-8 of that box's size; without any, a point of its nearest planes.
///
/// Which objects count: not those more than [`OUTLIER`] times the median object's size (a
/// ground sphere of radius 1000 under spheres of 1 would leave the detail 1000 away, where
/// f32 resolves 6e-5), nor those more than [`NEAR_GAP`] times farther from the camera than the
/// nearest plane or object outside whose box it is (a sphere at 1e9 beside a floor at the
/// world's origin), nor one around the camera more than [`NEAR_GAP`] times that distance
/// across (a mirror tetrahedron scaled by 1e5 around a floor 3 below the camera: its centre
/// 1e4 away, the floor's cells lost). Lights
/// never count: a far point light (a sun at 1e5) is only a direction to the near scene, and
/// pulling the origin to it cost the checker floor its cells (round three: every pixel's
/// colours swapped). A plane counts by the foot of the world's origin on it, or, where that is
/// not near the camera, the foot of the camera on a grid of its height.
///
/// The camera only chooses which things count: frames of a camera move whose choice agrees
/// pack to the same bytes, so a baked shader compiled for one serves them all.
///
/// Why it keeps f32's precision: f32 resolves 2^-24 of a coordinate's magnitude. Relative to
/// this origin every object that counts is within the scene's size, so hit points and the
/// rays they spawn are as precise as in a scene at the world's origin, wherever it is placed
/// (1e15 away). The camera then sits at its distance D from the scene, known to D 2^-24: the
/// same as the error the geometry had when the scene was placed relative to the camera (every
/// object then D away), so camera rays lose nothing, and secondary rays gain. What does not
/// count and is too far to be resolved beside the rest, the GPU refuses
/// (docs/numerics.md, "Things too far or too small for f32").
pub fn origin(scene: &Scene) -> DVec3 {
    placement(scene, &items(scene)).0
}

/// [`origin`] from the scene's [`items`], with the size of the box it is the centre of (the
/// largest side of the near scene; 0 where only planes count, or nothing does).
pub fn placement(scene: &Scene, items: &[Item]) -> (DVec3, f64) {
    let eye = scene.camera.position;
    let bounded: Vec<&Item> = items.iter().filter(|i| i.bounds.is_some()).collect();
    let median = median_size(items);
    let ordinary: Vec<&Item> = (bounded.iter().copied())
        .filter(|i| bounded.len() < 2 || i.size <= OUTLIER * median)
        .collect();
    let planes = || items.iter().filter(|i| i.plane.is_some());
    // The camera's neighbourhood, from what it is outside of: a mirror room scaled by 1e5
    // around it is no nearer than its walls.
    let inside = |i: &Item| i.bounds.is_some() && i.distance(eye) == 0.0;
    let nearest = (ordinary.iter().copied().chain(planes()))
        .filter(|i| !inside(i))
        .map(|i| i.distance(eye))
        .fold(f64::INFINITY, f64::min);
    let reach = NEAR_GAP * (nearest + median);
    let kept = (ordinary.iter())
        .filter(|i| i.distance(eye) <= reach)
        .filter(|i| !inside(i) || i.size <= NEAR_GAP * nearest)
        .filter_map(|i| i.bounds)
        .flat_map(|b| [b.min, b.max]);
    let plane_points = planes()
        .filter(|i| i.distance(eye) <= reach)
        .filter_map(|i| i.plane.map(|p| plane_anchor(p, eye, reach)));
    let Some((lo, hi)) = around(kept).or_else(|| around(plane_points)) else {
        return (DVec3::ZERO, 0.0);
    };
    let centre = 0.5 * lo + 0.5 * hi;
    let size = (hi - lo).max_element();
    // A grid of 2^-8 of the size (a power of two): a scene moved by a round amount gets an
    // origin moved by exactly that amount, and so the same bytes on the GPU.
    let grid = if size > 0.0 {
        2f64.powi(size.log2().floor() as i32 - 8)
    } else {
        2f64.powi(centre.abs().max_element().max(1.0).log2().floor() as i32 - 20)
    };
    let snapped = (centre / grid).round() * grid;
    (if snapped.is_finite() { snapped } else { centre }, size)
}

/// The median size of the bounded `items` (the upper one of an even count); 0 without any.
pub fn median_size(items: &[Item]) -> f64 {
    let mut sizes: Vec<f64> = (items.iter())
        .filter(|i| i.bounds.is_some())
        .map(|i| i.size)
        .collect();
    let mid = sizes.len() / 2;
    if sizes.is_empty() {
        0.0
    } else {
        *sizes.select_nth_unstable_by(mid, f64::total_cmp).1
    }
}

/// The point of a plane (`point`, unit `normal`) that [`origin`] counts: the foot of the
/// world's origin on it where that is within `reach` of the camera `eye`, else the foot of the
/// camera, on a grid of a power of two at most the camera's height above the plane (so that
/// a camera moving along the plane keeps its point over stretches as long as its height).
fn plane_anchor((point, normal): (DVec3, DVec3), eye: DVec3, reach: f64) -> DVec3 {
    let world = normal * point.dot(normal);
    if world.distance(eye) <= reach {
        return world;
    }
    let height = (eye - point).dot(normal);
    let foot = eye - normal * height;
    let grid = 2f64.powi(height.abs().max(1.0).log2().floor() as i32);
    let snapped = (foot / grid).round() * grid;
    // Back onto the plane, which the snapping left by at most a grid.
    snapped - normal * (snapped - point).dot(normal)
}

/// The box around the finite points given, or None.
fn around(points: impl Iterator<Item = DVec3>) -> Option<(DVec3, DVec3)> {
    points.filter(|p| p.is_finite()).fold(None, |b, p| match b {
        None => Some((p, p)),
        Some((lo, hi)) => Some((lo.min(p), hi.max(p))),
    })
}

/// The scene the CPU reference traces: `scene` itself, or, where its [`origin`] is at least
/// [`PLACE_FROM`] from the world's, the scene moved so that the origin is the world's, as the
/// GPU's packing does. f64 keeps 2^-52 of a coordinate's magnitude, so at 1e12 a hit point is
/// only known to 1e-4 and at 1e14 shadow rays start inside their own surface, while the scene
/// moved is as precise as at the origin.
pub fn placed(scene: &Scene) -> std::borrow::Cow<'_, Scene> {
    let o = origin(scene);
    if o.abs().max_element() >= PLACE_FROM {
        std::borrow::Cow::Owned(scene.translated(-o))
    } else {
        std::borrow::Cow::Borrowed(scene)
    }
}
