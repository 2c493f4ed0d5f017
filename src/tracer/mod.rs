//! The f64 ray tracer of the reference: a recursive `trace` that reads like the laboratory's
//! pseudo-code, the closest-hit and shadow queries beneath it and the shading of a hit. The CPU
//! backend (crate::cpu) renders with it, and the ray-tree probe (crate::raytree) that bounds a
//! render on either backend counts rays with it; so it sits beneath both, and the GPU backend
//! never reaches the CPU backend.

pub mod intersect;

use glam::DVec3;

pub use intersect::Ray;

use std::borrow::Cow;

use crate::rules::{
    GRAZING, Leaving, TIE, barycentric, bend, phong, reflect, refract, shades_flat, tie_limit,
    wins_tie,
};
use crate::scene::{
    CameraBasis, Material, MaterialId, MaterialKind, Placed, RayOffset, Scene, Shape, SphereFormula,
};
use crate::{Result, sample};

/// The closest hit of a ray: where, the normal there, how far, and which object.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intersection {
    /// The hit point.
    pub point: DVec3,
    /// Unit geometric normal turned to face the incoming ray: it decides the side (entering
    /// or leaving) and the direction new rays are offset along.
    pub normal: DVec3,
    /// Unit shading normal, on the same side as `normal`: the interpolated vertex normal of
    /// a smooth triangle ([`shading_normal`]), else `normal` itself. The shading rules
    /// (Phong, reflected and refracted directions) use it.
    pub shading: DVec3,
    /// Distance from the ray's origin.
    pub distance: f64,
    /// Index of the primitive: of the object in [`Scene::objects`], or past them, of a
    /// triangle an instance places ([`Tracer::shape_of`]).
    pub object: usize,
    /// Whether the ray arrived on the side the outward normal points to (entering a solid).
    pub front_face: bool,
    /// The magnitude of the numbers `point` was computed from (the largest coordinate of the
    /// ray's origin, or the distance), which bounds its rounding error near zero.
    pub scale: f64,
    /// The object the hit tied with ([`TIE`]): the point lies on both, as on the edge where
    /// two walls meet. New rays leave along both normals ([`Tracer::offset_normal`]).
    pub tied: Option<usize>,
}

/// The reference's view of one scene: the scene plus its camera frame.
pub struct Tracer<'a> {
    scene: &'a Scene,
    basis: CameraBasis,
    /// Over the finite objects when there are more than [`crate::bvh::MIN_PRIMITIVES`], and
    /// over the instances (entries marked [`crate::bvh::INSTANCE`]) where there are any.
    bvh: Option<crate::bvh::Bvh>,
    /// The instances, with the first primitive index of each.
    placed: Vec<Placed>,
    /// A tree over each mesh's triangles, in its own space (None for a mesh no instance
    /// places).
    blas: Vec<Option<crate::bvh::Bvh>>,
    /// Objects the flat loop tests: all of them without a BVH, the planes with one.
    flat: Vec<usize>,
    sphere: SphereFormula,
    offset: RayOffset,
    /// The scene's max_depth, or what the ray-tree probe sets ([`Tracer::set_max_depth`]).
    max_depth: u32,
    /// A ray counter at or past this stops the tree ([`Tracer::set_ray_cap`]).
    ray_cap: u64,
}

impl<'a> Tracer<'a> {
    /// Prepares `scene` (which must be valid) for tracing.
    pub fn new(scene: &'a Scene) -> Result<Tracer<'a>> {
        let basis = scene
            .camera
            .basis()
            .map_err(|e| crate::Error::Invalid(format!("camera: {e}")))?;
        let n = scene.render.numerics;
        let placed = Placed::all(scene);
        let bvh = crate::bvh::scene_wanted(scene).then(|| crate::bvh::top_level(scene));
        let mut blas: Vec<Option<crate::bvh::Bvh>> = vec![None; scene.meshes.len()];
        for p in &placed {
            if blas[p.mesh].is_none() {
                blas[p.mesh] = Some(crate::bvh::mesh_tree(&scene.meshes[p.mesh]));
            }
        }
        let flat = (0..scene.objects.len())
            .filter(|&i| bvh.is_none() || !scene.objects[i].shape.is_bounded())
            .collect();
        Ok(Tracer {
            scene,
            basis,
            bvh,
            placed,
            blas,
            flat,
            sphere: n.sphere,
            offset: n.offset,
            max_depth: scene.render.max_depth,
            ray_cap: u64::MAX,
        })
    }

    /// The scene this tracer traces.
    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// The instance that places primitive `v`, and which triangle of its mesh it is; None
    /// for an object.
    fn instance_of(&self, v: usize) -> Option<(&Placed, usize)> {
        if v < self.scene.objects.len() {
            return None;
        }
        let k = self
            .placed
            .partition_point(|p| p.base <= v)
            .checked_sub(1)?;
        let p = &self.placed[k];
        Some((p, v - p.base))
    }

    /// The shape of primitive `v` ([`Intersection::object`]): an object's, or a triangle an
    /// instance places, placed as a mesh object of its transform would place it.
    pub fn shape_of(&self, v: usize) -> Cow<'a, Shape> {
        match self.instance_of(v) {
            None => Cow::Borrowed(&self.scene.objects[v].shape),
            Some((p, j)) => Cow::Owned(p.shape(&self.scene.meshes[p.mesh], j)),
        }
    }

    /// The material of primitive `v`.
    pub fn material_of(&self, v: usize) -> &'a Material {
        let id = match self.instance_of(v) {
            None => self.scene.objects[v].material,
            Some((p, j)) => p.material(&self.scene.meshes[p.mesh], j),
        };
        &self.scene.materials[id.0]
    }

    /// Calls `visit(v, shape, material)` for every primitive in a leaf of the scene's tree
    /// the ray reaches (the triangles of an instance it reaches, through the tree of its
    /// mesh, with the ray moved into the mesh's space for the boxes only: each triangle is
    /// placed and tested in the scene's space); stops when `visit` returns true.
    fn visit_tree(
        &self,
        ray: &Ray,
        t_max: &dyn Fn() -> f64,
        visit: &mut dyn FnMut(usize, &Shape, MaterialId) -> bool,
    ) {
        let Some(bvh) = &self.bvh else {
            return;
        };
        bvh.traverse(ray.origin, ray.direction, t_max, |r| {
            let r = r as u32;
            if r & crate::bvh::INSTANCE == 0 {
                let o = &self.scene.objects[r as usize];
                return visit(r as usize, &o.shape, o.material);
            }
            let p = &self.placed[(r & !crate::bvh::INSTANCE) as usize];
            let (Some(blas), def) = (&self.blas[p.mesh], &self.scene.meshes[p.mesh]) else {
                return false;
            };
            let o = p.inverse * (ray.origin - p.translate);
            let d = p.inverse * ray.direction;
            let mut stop = false;
            blas.traverse(o, d, t_max, |j| {
                stop = visit(p.base + j, &p.shape(def, j), p.material(def, j));
                stop
            });
            stop
        });
    }

    /// Traces as if the scene's max_depth were `d` (the ray-tree probe of [`crate::raytree`]).
    pub fn set_max_depth(&mut self, d: u32) {
        self.max_depth = d;
    }

    /// Stops tracing (every further ray brings back black) once the ray counter passed to
    /// [`Tracer::trace`] reaches `cap`: a backstop, for a render that is then thrown away.
    pub fn set_ray_cap(&mut self, cap: u64) {
        self.ray_cap = cap;
    }

    /// The camera ray through the point (x + sx, y + sy) of the image, as the scene format
    /// (docs/scene-format.md, "Camera rays and sampling") defines it.
    pub fn camera_ray(&self, x: u32, y: u32, sx: f64, sy: f64) -> Ray {
        let r = &self.scene.render;
        Ray {
            origin: self.scene.camera.position,
            direction: self
                .basis
                .direction(x as f64 + sx, y as f64 + sy, r.width, r.height),
        }
    }

    /// The average of the pixel's samples; `rays` counts every ray traced.
    pub fn pixel(&self, x: u32, y: u32, rays: &mut u64) -> DVec3 {
        let r = &self.scene.render;
        let index = y * r.width + x;
        let mut sum = DVec3::ZERO;
        for s in 0..r.samples {
            let (sx, sy) = sample::sample_offset(index, s, r.samples);
            let ray = self.camera_ray(x, y, sx as f64, sy as f64);
            sum += self.trace(&ray, 0, rays);
        }
        sum / r.samples as f64
    }

    /// The closest object the ray meets, if any, under the tie rule ([`TIE`], [`wins_tie`]):
    /// of hits within a relative distance [`TIE`] of each other, the lowest object index.
    pub fn closest_hit(&self, ray: &Ray) -> Option<Intersection> {
        let best = std::cell::Cell::new(None::<(usize, intersect::Hit)>);
        let tied = std::cell::Cell::new(None::<usize>);
        let t_max = || best.get().map_or(f64::INFINITY, |(_, h)| tie_limit(h.t));
        let test = |i: usize, shape: &Shape, _: MaterialId| {
            if let Some(hit) = intersect::intersect_with(shape, ray, t_max(), self.sphere) {
                let previous = best.get();
                if previous.is_none_or(|(j, b)| wins_tie(hit.t, i as u32, b.t, j as u32)) {
                    best.set(Some((i, hit)));
                }
                // Of a tie, the object that lost is remembered (consider in ties.wgsl).
                tied.set(match previous {
                    Some((j, b)) if hit.t >= b.t - TIE * b.t => Some(i.max(j)),
                    _ => None,
                });
            }
            false
        };
        for &i in &self.flat {
            let o = &self.scene.objects[i];
            test(i, &o.shape, o.material);
        }
        self.visit_tree(ray, &t_max, &mut |i, shape, m| test(i, shape, m));
        let best = best.get();
        best.map(|(object, hit)| {
            let front_face = hit.normal.dot(ray.direction) < 0.0;
            let point = ray.origin + hit.t * ray.direction;
            let normal = if front_face { hit.normal } else { -hit.normal };
            Intersection {
                point,
                normal,
                shading: shading_normal(&self.shape_of(object), point, normal),
                distance: hit.t,
                object,
                front_face,
                scale: ray.origin.abs().max_element().max(hit.t),
                tied: tied.get(),
            }
        })
    }

    /// The direction new rays from `hit` (of a ray of direction `d`) are offset along: its
    /// facing normal, or where it tied with another object (the point lies on both) the mean
    /// of both facing normals, so that the origin leaves both surfaces (at a concave edge the
    /// other wall would otherwise be met at t ~ 0, in front or behind as rounding falls).
    pub fn offset_normal(&self, hit: &Intersection, d: DVec3) -> DVec3 {
        let Some(j) = hit.tied else {
            return hit.normal;
        };
        let other = intersect::normal_at(&self.shape_of(j), hit.point);
        let sum = hit.normal + if other.dot(d) > 0.0 { -other } else { other };
        let len = sum.length();
        if len > 1e-3 { sum / len } else { hit.normal }
    }

    /// The origin of a new ray from `hit`, moved off its surface along `n` (the offset normal
    /// or its opposite): by the ray offset, and from a tied hit also by 4 TIE times the
    /// distance. A tied hit may lie up to TIE times the distance behind the other surface
    /// (the two hits are within that along the ray), far more than f64's offset: without
    /// the extra the origin could stay behind it and the other wall shadow the point.
    pub fn spawn_from(&self, hit: &Intersection, n: DVec3) -> DVec3 {
        let o = intersect::spawn_origin(hit.point, n, hit.scale, self.offset);
        if hit.tied.is_some() {
            o + crate::rules::TIE_LEAVE * hit.distance * n
        } else {
            o
        }
    }

    /// Whether an object that blocks shadows lies on the ray before `distance`; stops at the
    /// first one found.
    pub fn occluded(&self, ray: &Ray, distance: f64) -> bool {
        self.occluded_leaving(ray, distance, None)
    }

    /// [`Tracer::occluded`] for a shadow ray that leaves a surface point ([`Leaving`]): a
    /// flat object whose plane passes within the tolerance of the ray's origin, and which
    /// the ray leaves towards the side the shaded ray came from, does not block it (at a
    /// concave edge the point lies on both walls, and the other wall is met at t ~ 0).
    pub fn occluded_leaving(&self, ray: &Ray, distance: f64, leaving: Option<&Leaving>) -> bool {
        let blocks = |shape: &Shape, material: MaterialId| {
            if !self.scene.materials[material.0].shadow {
                return false;
            }
            let Some(hit) = intersect::intersect_shadow(shape, ray, distance, self.sphere) else {
                return false;
            };
            let flat = shape.is_flat();
            !(flat && leaving.is_some_and(|l| l.leaves(hit.normal, hit.t, ray.direction)))
        };
        let objects = &self.scene.objects;
        if self
            .flat
            .iter()
            .any(|&i| blocks(&objects[i].shape, objects[i].material))
        {
            return true;
        }
        let mut found = false;
        self.visit_tree(ray, &|| distance, &mut |_, shape, m| {
            found = blocks(shape, m);
            found
        });
        found
    }

    /// Whether this tracer uses a BVH (scenes of more than [`crate::bvh::MIN_PRIMITIVES`]
    /// spheres and triangles).
    pub fn has_bvh(&self) -> bool {
        self.bvh.is_some()
    }

    /// The colour a ray brings back; `depth` is the number of secondary rays before it.
    pub fn trace(&self, ray: &Ray, depth: u32, rays: &mut u64) -> DVec3 {
        self.trace_weighted(ray, depth, DVec3::ONE, rays)
    }

    /// [`Tracer::trace`] for a ray whose colour will be multiplied by `weight` (the product of
    /// the tints and Fresnel factors along its path): a secondary ray whose weight falls below
    /// `min_weight` is not traced.
    pub fn trace_weighted(&self, ray: &Ray, depth: u32, weight: DVec3, rays: &mut u64) -> DVec3 {
        if *rays >= self.ray_cap {
            return DVec3::ZERO;
        }
        *rays += 1;
        let Some(hit) = self.closest_hit(ray) else {
            return self.scene.render.background;
        };
        let m = self.material_of(hit.object);
        let local = self.local(&hit, ray.direction, rays);
        // A secondary ray is spawned only from a hit at depth < max_depth; one that cannot be
        // spawned contributes black.
        if depth >= self.max_depth {
            return local;
        }
        // The weight of a secondary ray: this ray's, times the tint, times the Fresnel factor.
        let w = weight * m.tint;
        let min = self.scene.render.min_weight;
        let traced = |w: DVec3| min == 0.0 || w.abs().max_element() >= min;
        let off = self.offset_normal(&hit, ray.direction);
        let reflected = |rays: &mut u64, w: DVec3| {
            if !traced(w) {
                return DVec3::ZERO;
            }
            let r = Ray {
                origin: self.spawn_from(&hit, off),
                direction: reflection(&hit, ray.direction),
            };
            self.trace_weighted(&r, depth + 1, w, rays)
        };
        match m.kind {
            MaterialKind::Diffuse => local,
            MaterialKind::Mirror => local + m.tint * reflected(rays, w),
            MaterialKind::Refractive { ior, fresnel } => {
                // The normal faces the incoming medium: entering, n1 = 1 and n2 = ior.
                let (n1, n2) = if hit.front_face {
                    (1.0, ior)
                } else {
                    (ior, 1.0)
                };
                let refracted = refraction(&hit, ray.direction, n1, n2);
                let Some((dir_t, f)) = refracted else {
                    // Total internal reflection: the reflected ray is traced instead (F = 1).
                    return local + m.tint * reflected(rays, w);
                };
                let transmitted = |rays: &mut u64, w: DVec3| {
                    if !traced(w) {
                        return DVec3::ZERO;
                    }
                    let r = Ray {
                        origin: self.spawn_from(&hit, -off),
                        direction: dir_t,
                    };
                    self.trace_weighted(&r, depth + 1, w, rays)
                };
                if fresnel {
                    let mut c = DVec3::ZERO;
                    if f > 0.0 {
                        c += f * reflected(rays, w * f);
                    }
                    if f < 1.0 {
                        c += (1.0 - f) * transmitted(rays, w * (1.0 - f));
                    }
                    local + m.tint * c
                } else {
                    local + m.tint * transmitted(rays, w)
                }
            }
        }
    }

    /// The local Phong term: ambient, plus diffuse and specular from every light that is on
    /// the normal's side and not shadowed.
    pub fn local(&self, hit: &Intersection, dir: DVec3, rays: &mut u64) -> DVec3 {
        let scene = self.scene;
        let m = self.material_of(hit.object);
        let n = hit.shading;
        let v = -dir;
        let color = m.color_seen(hit.point, hit.normal, scene.camera.position);
        let mut c = color * m.ambient * scene.render.ambient;
        let off = self.offset_normal(hit, dir);
        let origin = self.spawn_from(hit, off);
        let leaving = Leaving::new(hit.point, origin, dir);
        for light in &scene.lights {
            let to_light = light.position - origin;
            let dist = to_light.length();
            if dist == 0.0 || !dist.is_finite() {
                continue;
            }
            // The shadow ray leaves from the moved origin, but the light is seen from the hit
            // itself, for the normal's side and the diffuse and specular terms: the move is
            // many of the tracer's rounding units (256 ulps of the hit's scale; 4.6 for a
            // point reached by a ray from 3e5 away in f32), and seen from there a light could
            // be on the other side, or shade the surface darker or brighter by the move over
            // its distance (docs/numerics.md, "The methods").
            let l = (light.position - hit.point).normalize_or_zero();
            let n_dot_l = n.dot(l);
            if n_dot_l <= GRAZING {
                continue;
            }
            *rays += 1;
            let direction = to_light / dist;
            // Surfaces within the tie band of the light (one it lies on) do not hide it.
            let reach = dist - TIE * dist;
            if self.occluded_leaving(&Ray { origin, direction }, reach, Some(&leaving)) {
                continue;
            }
            let il = light.radiance();
            let r = 2.0 * n_dot_l * n - l;
            c += color * m.diffuse * n_dot_l * il + m.specular * phong(r.dot(v), m.shininess) * il;
        }
        c
    }
}

/// The shading normal at `p` on `shape`, on the side of `normal` (the geometric normal turned
/// to face the ray): for a smooth triangle the vertex normals interpolated with the point's
/// barycentric coordinates ([`barycentric`]) and normalised, else `normal`. Where the
/// interpolated normal lies on the other side of the surface (vertex normals that disagree
/// with the winding) or is zero, the geometric normal is used.
pub fn shading_normal(shape: &crate::Shape, p: DVec3, normal: DVec3) -> DVec3 {
    let crate::Shape::SmoothTriangle(t) = shape else {
        return normal;
    };
    let (vertices, normals) = (&t.vertices, &t.normals);
    if shades_flat(vertices, normals) {
        return normal;
    }
    let b = barycentric(vertices, p);
    let n = normals.map(DVec3::normalize);
    let s = b.x * n[0] + b.y * n[1] + b.z * n[2];
    // Turned to the side of the facing geometric normal: the vertex normals are on the
    // winding's side, as the outward geometric normal is.
    let outward = intersect::normal_at(shape, p);
    let s = if outward.dot(normal) < 0.0 { -s } else { s };
    let len = s.length();
    if !(len > 0.0 && len.is_finite()) || s.dot(normal) <= 0.0 {
        return normal;
    }
    s / len
}

/// The direction of the ray a hit of a ray of direction `d` reflects: about the shading
/// normal, kept above the surface ([`bend`]).
pub fn reflection(hit: &Intersection, d: DVec3) -> DVec3 {
    bend(reflect(d, hit.shading), hit.normal, hit.shading)
}

/// The refracted direction of a hit (about the shading normal, from index `n1` into `n2`,
/// kept below the surface: [`bend`]) and the Fresnel reflectance, or None under total internal
/// reflection ([`refract`]).
pub fn refraction(hit: &Intersection, d: DVec3, n1: f64, n2: f64) -> Option<(DVec3, f64)> {
    refract(d, hit.shading, n1, n2).map(|(t, f)| (bend(t, -hit.normal, hit.shading), f))
}
