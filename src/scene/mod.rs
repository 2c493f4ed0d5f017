//! The neutral scene model read by both backends: objects, lights, materials, camera, settings.
//! Each part lives in its own file; this one holds the [`Scene`] that gathers them, its
//! building calls, and the built-in scenes.

pub mod aabb;
mod animation;
pub mod bounds;
mod builtin;
mod camera;
mod check;
mod instance;
mod light;
pub mod limits;
mod load;
mod material;
pub mod mesh;
mod settings;
pub(crate) mod shape;
pub(crate) mod transform;
mod validate;

use glam::DVec3;

pub use animation::{Animation, CameraKey, Interpolation, MAX_FRAMES};
pub use builtin::BUILTIN_NAMES;
pub use camera::{Camera, CameraBasis};
pub use check::FieldError;
pub(crate) use instance::Placed;
pub use instance::{Instance, MeshDef, MeshId};
pub use light::Light;
pub use material::{
    CHECKER_INSET, CHECKER_SNAP, CHECKER_SNAP_MAX, Checker, Material, MaterialId, MaterialKind,
};
pub use settings::{Accel, Numerics, RayOffset, RenderSettings, SphereFormula};
pub use shape::{Object, Primitive, Shape, SmoothTriangle};
pub use transform::MeshTransform;

use crate::{Error, Result};

/// A scene: lists of objects and lights, the materials they use, a camera and render settings.
///
/// Build one in code, with the calls that do what the scene file's objects do:
///
/// ```
/// use whitted::glam::DVec3;
/// use whitted::{Light, Material, MeshTransform, Scene, Shape};
///
/// let mut scene = Scene::new();
/// let white = scene.add_material(Material::diffuse("white", DVec3::splat(0.75)));
/// let glass = scene.add_material(Material::glass("glass", 1.5));
/// scene.add_object(Shape::Sphere { center: DVec3::ZERO, radius: 1.0 }, glass);
/// scene.add_quad(DVec3::splat(-1.0), 2.0 * DVec3::X, 2.0 * DVec3::Z, white); // two triangles
/// let tetrahedron = [[DVec3::X, DVec3::Y, DVec3::Z], [DVec3::ZERO, DVec3::Y, DVec3::X]];
/// scene.add_mesh(&tetrahedron, MeshTransform::new(0.5, DVec3::new(0.0, 1.0, 0.0)), white)?;
/// scene.add_light(Light::new(DVec3::new(0.0, 5.0, 5.0)));
/// assert_eq!((scene.object_count(), scene.light_count()), (5, 1));
/// scene.validate()?;
/// # Ok::<(), whitted::Error>(())
/// ```
///
/// or load one from TOML (see [`Scene::from_toml_str`] and [`Scene::load`]).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Scene {
    /// Resolution, samples, depth, background and ambient light.
    pub render: RenderSettings,
    /// The camera.
    pub camera: Camera,
    /// All materials; objects refer to them by [`MaterialId`].
    pub materials: Vec<Material>,
    /// All objects (quads and meshes already expanded into triangles).
    pub objects: Vec<Object>,
    /// All point lights.
    pub lights: Vec<Light>,
    /// Meshes defined once (the scene file's `[meshes.NAME]`), placed by `instances`; not
    /// rendered by themselves.
    pub meshes: Vec<MeshDef>,
    /// Placements of `meshes` (objects of type `instance`); their triangles come after
    /// `objects` in the order that decides ties, instance after instance.
    pub instances: Vec<Instance>,
    /// A camera path (`[animation]` and `[[camera.keys]]`), or None: [`Scene::frame`] gives
    /// the scene of one of its frames.
    pub animation: Option<Animation>,
    /// The bounds `whitted check` holds this scene to (the file's `[check]` table), or None
    /// for the documented defaults ([`bounds::Bounds::DEFAULT`]). Rendering ignores it.
    pub check: Option<bounds::Bounds>,
}

/// A mesh transform's rule broken in code, as an error of the library.
fn check_transform(transform: &MeshTransform) -> Result<()> {
    transform
        .validate()
        .map_err(|e| Error::Invalid(format!("mesh: {e}")))
}

impl Scene {
    /// Whether each material is used by an object, an instance or a mesh an instance places
    /// with its own materials (each mesh's read once, however many instances place it): what
    /// the ray-tree bound and the GPU's refusals judge, a material nothing uses refusing
    /// nothing.
    pub fn used_materials(&self) -> Vec<bool> {
        let mut used = vec![false; self.materials.len()];
        let mut mark = |id: MaterialId| {
            if let Some(u) = used.get_mut(id.0) {
                *u = true;
            }
        };
        self.objects.iter().for_each(|o| mark(o.material));
        let mut whole = vec![false; self.meshes.len()];
        for i in &self.instances {
            match i.material {
                Some(id) => mark(id),
                None => {
                    if let Some(w) = whole.get_mut(i.mesh.0) {
                        *w = true;
                    }
                }
            }
        }
        for (m, _) in self.meshes.iter().zip(&whole).filter(|(_, w)| **w) {
            m.materials.iter().for_each(|id| mark(*id));
        }
        used
    }

    /// An empty scene with the default camera and settings.
    pub fn new() -> Scene {
        Scene::default()
    }

    /// Adds a material and returns its id. A material of the same name is replaced.
    pub fn add_material(&mut self, material: Material) -> MaterialId {
        if let Some(id) = self.material_id(&material.name) {
            self.materials[id.0] = material;
            return id;
        }
        self.materials.push(material);
        MaterialId(self.materials.len() - 1)
    }

    /// The id of the material called `name`, if there is one.
    pub fn material_id(&self, name: &str) -> Option<MaterialId> {
        self.materials
            .iter()
            .position(|m| m.name == name)
            .map(MaterialId)
    }

    /// Adds an object made of `material`.
    pub fn add_object(&mut self, shape: Shape, material: MaterialId) {
        self.objects.push(Object { shape, material });
    }

    /// Adds the parallelogram `corner`, `corner + u`, `corner + u + v`, `corner + v` made of
    /// `material`, as its two triangles ([`Shape::quad`]): what a `quad` object of the scene
    /// file adds.
    pub fn add_quad(&mut self, corner: DVec3, u: DVec3, v: DVec3, material: MaterialId) {
        for shape in Shape::quad(corner, u, v) {
            self.add_object(shape, material);
        }
    }

    /// Adds the triangles of `mesh` (from [`crate::scene::mesh::load_obj`], or made in code)
    /// placed by `transform`, made of `material`, flat: what a `mesh` object of the scene file
    /// adds with its `scale`, `rotate` and `translate`. A transform the scene file would
    /// refuse (a scale of zero, a number that is not finite) is an [`Error::Invalid`] and adds
    /// nothing.
    pub fn add_mesh(
        &mut self,
        mesh: &[[DVec3; 3]],
        transform: MeshTransform,
        material: MaterialId,
    ) -> Result<()> {
        check_transform(&transform)?;
        for shape in transform.place(mesh) {
            self.add_object(shape, material);
        }
        Ok(())
    }

    /// [`Scene::add_mesh`] with `normals[i]`, the normals at the corners of triangle i, for
    /// smooth shading: [`Shape::SmoothTriangle`]s, their normals transformed by the inverse
    /// transpose of the transform and normalised (e.g. from
    /// [`crate::scene::mesh::vertex_normals`]). Lists of different lengths are an
    /// [`Error::Invalid`] and add nothing.
    ///
    /// ```
    /// use whitted::{Material, MeshTransform, Scene, Shape, mesh};
    ///
    /// let mut scene = Scene::new();
    /// let white = scene.add_material(Material::new("white", whitted::MaterialKind::Diffuse));
    /// let ball = mesh::icosphere(2);
    /// scene.add_smooth_mesh(&ball, &mesh::vertex_normals(&ball), MeshTransform::default(), white)?;
    /// assert!(matches!(scene.objects[0].shape, Shape::SmoothTriangle { .. }));
    /// # Ok::<(), whitted::Error>(())
    /// ```
    pub fn add_smooth_mesh(
        &mut self,
        mesh: &[[DVec3; 3]],
        normals: &[[DVec3; 3]],
        transform: MeshTransform,
        material: MaterialId,
    ) -> Result<()> {
        check_transform(&transform)?;
        let shapes = transform
            .place_smooth(mesh, normals)
            .map_err(|e| Error::Invalid(format!("mesh: {e}")))?;
        for shape in shapes {
            self.add_object(shape, material);
        }
        Ok(())
    }

    /// Loads the OBJ file at `path` and adds it as a `mesh` object of the scene file with
    /// `material` and no `smooth` key does: smooth where the file has vertex normals
    /// ([`crate::scene::mesh::load_obj_mesh`]), all of `material` (MTL files are not opened), with
    /// `path` taken as it is (relative to the working directory, not to a scene file).
    pub fn add_obj(
        &mut self,
        path: impl AsRef<std::path::Path>,
        transform: MeshTransform,
        material: MaterialId,
    ) -> Result<()> {
        check_transform(&transform)?;
        let mesh =
            crate::scene::mesh::load_obj_mesh(path, crate::scene::mesh::ObjOptions::default())?;
        match &mesh.normals {
            Some(normals) => self.add_smooth_mesh(&mesh.triangles, normals, transform, material),
            None => self.add_mesh(&mesh.triangles, transform, material),
        }
    }

    /// Defines a mesh for instances to place ([`Scene::add_instance`]); it is not rendered by
    /// itself. A mesh of the same name is replaced.
    ///
    /// ```
    /// use whitted::glam::DVec3;
    /// use whitted::{Instance, Material, MeshDef, MeshTransform, Scene, mesh};
    ///
    /// let mut scene = Scene::new();
    /// let white = scene.add_material(Material::diffuse("white", DVec3::splat(0.75)));
    /// let ball = scene.add_mesh_def(MeshDef::new("ball", mesh::icosphere(2), white));
    /// for k in 0..3 {
    ///     let at = MeshTransform::new(0.3, DVec3::new(k as f64 - 1.0, 0.0, 0.0));
    ///     scene.add_instance(Instance::new(ball, at))?;
    /// }
    /// assert_eq!((scene.object_count(), scene.instances.len()), (0, 3));
    /// scene.validate()?;
    /// # Ok::<(), whitted::Error>(())
    /// ```
    pub fn add_mesh_def(&mut self, mesh: MeshDef) -> MeshId {
        if let Some(i) = self.meshes.iter().position(|m| m.name == mesh.name) {
            self.meshes[i] = mesh;
            return MeshId(i);
        }
        self.meshes.push(mesh);
        MeshId(self.meshes.len() - 1)
    }

    /// The id of the mesh defined as `name`, if there is one.
    pub fn mesh_id(&self, name: &str) -> Option<MeshId> {
        self.meshes.iter().position(|m| m.name == name).map(MeshId)
    }

    /// Places a defined mesh: what an `instance` object of the scene file adds. A transform
    /// the scene file would refuse is an [`Error::Invalid`] and adds nothing.
    pub fn add_instance(&mut self, instance: Instance) -> Result<()> {
        check_transform(&instance.transform)?;
        self.instances.push(instance);
        Ok(())
    }

    /// How many triangles the instances place (each instance counts its mesh's).
    pub fn instanced_triangles(&self) -> u64 {
        self.instances
            .iter()
            .map(|i| {
                self.meshes
                    .get(i.mesh.0)
                    .map_or(0, |m| m.triangles.len() as u64)
            })
            .sum()
    }

    /// Adds a point light.
    pub fn add_light(&mut self, light: Light) {
        self.lights.push(light);
    }

    /// How many objects the scene holds (a quad counts as its two triangles).
    pub fn object_count(&self) -> usize {
        self.objects.len()
    }

    /// How many lights the scene holds.
    pub fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// The material of an object.
    pub fn material_of(&self, object: &Object) -> &Material {
        &self.materials[object.material.0]
    }

    /// This scene moved by `by`, camera, objects and lights (in f64; the move of two nearby
    /// numbers is exact, so moving a scene to its camera costs it no precision).
    pub fn translated(&self, by: DVec3) -> Scene {
        let mut s = self.clone();
        s.camera.position += by;
        s.camera.look_at += by;
        for o in &mut s.objects {
            o.shape.translate(by);
        }
        for i in &mut s.instances {
            i.offset += by;
        }
        for l in &mut s.lights {
            l.position += by;
        }
        for m in &mut s.materials {
            if let Some(c) = &mut m.checker {
                *c = c.shifted(-by);
            }
        }
        for k in s.animation.iter_mut().flat_map(|a| &mut a.keys) {
            k.camera.position += by;
            k.camera.look_at += by;
        }
        s
    }

    /// A generous estimate of the peak memory of parsing a scene file of `bytes` bytes: the
    /// TOML document takes about 38 bytes for each byte of text (measured with 1e4 to 3e5
    /// spheres: 3.3 KB per sphere of 90 bytes), so 44, and 16 MiB.
    pub fn parse_memory_estimate(bytes: u64) -> u64 {
        bytes.saturating_mul(44).saturating_add(16 << 20)
    }

    /// [`Scene::parse_memory_estimate`] of the file at `path`, with 160 bytes more for each
    /// array element past an array's first (each comma): an array of numbers takes about 150
    /// bytes an element (measured: a `background` of 10 million numbers, 20 MB of text, peaked
    /// at 1.51 GB), far more than its two bytes of text. The file is read in chunks, never
    /// held; one past the scene file's size cap is estimated by its size alone (the loader
    /// refuses it unread).
    pub fn parse_memory_estimate_of(path: &std::path::Path) -> std::io::Result<u64> {
        use std::io::Read;
        let len = std::fs::metadata(path)?.len();
        let base = Scene::parse_memory_estimate(len);
        if len > crate::fsio::MAX_SCENE_BYTES {
            return Ok(base);
        }
        let mut file = std::fs::File::open(path)?;
        let mut chunk = vec![0u8; 1 << 16];
        let mut commas = 0u64;
        loop {
            let n = file.read(&mut chunk)?;
            if n == 0 {
                break;
            }
            commas += chunk[..n].iter().filter(|&&b| b == b',').count() as u64;
        }
        Ok(base.saturating_add(commas.saturating_mul(160)))
    }

    /// Loads a scene from a TOML string; `origin` names it in error messages.
    ///
    /// ```
    /// let scene = whitted::Scene::from_toml_str(r#"
    ///     [camera]
    ///     [materials.white]
    ///     [[objects]]
    ///     type = "sphere"
    ///     center = [0, 0, 0]
    ///     radius = 1
    ///     material = "white"
    /// "#, "<example>").unwrap();
    /// assert_eq!(scene.object_count(), 1);
    ///
    /// let err = whitted::Scene::from_toml_str("[camera]\nfov = 200\n", "bad.toml").unwrap_err();
    /// assert!(err.to_string().starts_with("bad.toml:2:7:"), "{err}");
    /// ```
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scene> {
        load::parse(text, origin, None)
    }

    /// Loads a scene file; mesh paths are relative to its folder.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = crate::fsio::read_text(path, crate::fsio::MAX_SCENE_BYTES, "scene file")?;
        load::parse(&text, &path.display().to_string(), path.parent())
    }
}
