//! The neutral scene model read by both backends: objects, lights, materials, camera, settings.

mod load;

use glam::DVec3;

use crate::{Error, Result};

/// What a scene is loaded for, which sets how much memory it takes
/// ([`Scene::memory_estimate_for`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Work {
    /// A render on the CPU reference, into a PNG or (`exr`) an EXR.
    Cpu {
        /// Whether the output is an EXR file.
        exr: bool,
    },
    /// A render on the GPU, into either format.
    Gpu,
    /// Both backends and their difference (`compare`, and `bench`).
    Compare,
}

/// Names accepted by [`Scene::builtin`]: the laboratory's Cornell box, and two of the hard
/// scenes of tests/scenes/hard that `whitted bench` measures by default.
pub const BUILTIN_NAMES: &[&str] = &["cornell", "tir_dense", "grazing_plane"];

const CORNELL_TOML: &str = include_str!("../scenes/cornell.toml");
const TIR_DENSE_TOML: &str = include_str!("../../tests/scenes/hard/tir_dense.toml");
const GRAZING_PLANE_TOML: &str = include_str!("../../tests/scenes/hard/grazing_plane.toml");

/// Per-render settings (the `[render]` table), read alike by both backends.
#[derive(Clone, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels, 1..=16384.
    pub width: u32,
    /// Image height in pixels, 1..=16384.
    pub height: u32,
    /// Rays per pixel, 1..=4096 (1 = through the pixel centre).
    pub samples: u32,
    /// Secondary rays allowed along one camera path, 0..=64.
    pub max_depth: u32,
    /// Colour returned by a ray that hits nothing (linear RGB).
    pub background: DVec3,
    /// Ambient light intensity Ia (linear RGB).
    pub ambient: DVec3,
    /// Adaptive tree depth (Hall and Greenberg 1983): a secondary ray whose weight - the
    /// product of the tints and Fresnel factors along its path, the largest magnitude of its
    /// RGB components - is below this is not traced (it contributes black). 0 traces every
    /// ray; otherwise at least f32's smallest normal number, 1.2e-38.
    pub min_weight: f64,
    /// How both renderers guard against rounding error. Not part of the scene file: the
    /// robust default is what the format means; the naive variants exist to measure what the
    /// care buys (`whitted compare` and `whitted bench` take them as flags).
    pub numerics: Numerics,
}

/// Numerical methods of intersection and ray spawning, on both backends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Numerics {
    /// How ray-sphere intersections are solved.
    pub sphere: SphereFormula,
    /// How a new ray's origin is moved off the surface it leaves.
    pub offset: RayOffset,
    /// Whether the GPU gets the scene moved (in f64) so that the camera sits at the origin,
    /// or in world coordinates rounded to f32. The CPU reference works in f64 world
    /// coordinates either way.
    pub camera_relative: bool,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            sphere: SphereFormula::Stable,
            offset: RayOffset::Scaled,
            camera_relative: true,
        }
    }
}

impl Numerics {
    /// Whether these are the robust defaults.
    pub fn is_robust(&self) -> bool {
        *self == Numerics::default()
    }
}

/// The ray-sphere solver.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SphereFormula {
    /// Haines et al. (Ray Tracing Gems ch. 7): no catastrophic cancellation.
    #[default]
    Stable,
    /// The textbook (-b +- sqrt(b^2 - 4ac)) / 2a, which loses small far spheres in f32.
    Naive,
}

/// The self-intersection guard for secondary and shadow rays.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum RayOffset {
    /// Wachter & Binder (Ray Tracing Gems ch. 6): an offset proportional to the point's
    /// magnitude, along the geometric normal.
    #[default]
    Scaled,
    /// A fixed distance along the normal, whatever the scale of the scene.
    Fixed(f64),
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 512,
            height: 512,
            samples: 1,
            max_depth: 5,
            background: DVec3::ZERO,
            ambient: DVec3::ONE,
            min_weight: 0.0,
            numerics: Numerics::default(),
        }
    }
}

/// Limits of [`RenderSettings`], shared by validation and documentation.
pub mod limits {
    /// Largest width or height.
    pub const MAX_DIMENSION: u32 = 16384;
    /// Largest samples per pixel.
    pub const MAX_SAMPLES: u32 = 4096;
    /// Largest max_depth.
    pub const MAX_DEPTH: u32 = 64;
    /// Largest magnitude of a coordinate or length: its square, and dot products of such
    /// vectors, stay well inside f32's range (3.4e38) on the GPU.
    pub const MAX_COORDINATE: f64 = 1e15;
    /// Largest magnitude of a colour, coefficient, intensity, tint, shininess or ior: products
    /// of the five or so of them in one shading term stay inside f32's range on the GPU.
    pub const MAX_RADIOMETRIC: f64 = 1e6;
}

/// A pinhole camera (the `[camera]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: DVec3,
    /// Point the camera looks at.
    pub look_at: DVec3,
    /// Approximate up direction; must not be parallel to the view direction.
    pub up: DVec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov: f64,
}

impl Default for Camera {
    fn default() -> Self {
        Camera {
            position: DVec3::new(0.0, 0.0, 3.9),
            look_at: DVec3::ZERO,
            up: DVec3::Y,
            fov: 40.0,
        }
    }
}

/// The orthonormal frame of a camera: forward, right and true up, as the README ("Scene format") defines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraBasis {
    /// normalize(look_at - position).
    pub forward: DVec3,
    /// normalize(forward x up).
    pub right: DVec3,
    /// right x forward.
    pub up: DVec3,
    /// tan(fov / 2).
    pub tan_half_fov: f64,
}

impl CameraBasis {
    /// The unit direction of the camera ray through the point (px, py) of a `width` x
    /// `height` image, in pixels from its top-left corner (a pixel's centre is x + 0.5), as the
    /// scene format defines it (README, "Camera rays and sampling"). The one formula of the
    /// reference and of the tests; the shader has its own in f32.
    pub fn direction(&self, px: f64, py: f64, width: u32, height: u32) -> DVec3 {
        let (w, h) = (width as f64, height as f64);
        let sx = (2.0 * px / w - 1.0) * self.tan_half_fov * w / h;
        let sy = (1.0 - 2.0 * py / h) * self.tan_half_fov;
        (sx * self.right + sy * self.up + self.forward).normalize()
    }
}

impl Camera {
    /// The camera's frame, or why it has none (position equal to look_at, up parallel to the
    /// view direction or zero, fov out of range, non-finite numbers).
    pub fn basis(&self) -> Result<CameraBasis, FieldError> {
        check_vec("position", self.position, Kind::Geometry)?;
        check_vec("look_at", self.look_at, Kind::Geometry)?;
        check_vec("up", self.up, Kind::Geometry)?;
        check_finite("fov", self.fov, Kind::Geometry)?;
        let to = self.look_at - self.position;
        if !to.is_finite() || to.length() == 0.0 {
            return Err(FieldError::new(
                "look_at",
                "camera look_at equals its position: there is no view direction",
            ));
        }
        let forward = to.normalize();
        let side = forward.cross(self.up);
        // Relative test: |f x up| = |up| sin(angle); below 1e-9 |up| the frame is meaningless.
        if side.length() <= 1e-9 * self.up.length() || self.up.length_squared() == 0.0 {
            return Err(FieldError::new(
                "up",
                "camera up is zero or parallel to the view direction",
            ));
        }
        if !(self.fov > 0.0 && self.fov < 180.0) {
            return Err(FieldError::new(
                "fov",
                format!("camera fov must be in (0, 180) degrees, got {}", self.fov),
            ));
        }
        let right = side.normalize();
        Ok(CameraBasis {
            forward,
            right,
            up: right.cross(forward),
            tan_half_fov: (self.fov.to_radians() * 0.5).tan(),
        })
    }
}

/// Index of a material in [`Scene::materials`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaterialId(pub usize);

/// How a material treats the ray that hits it, beyond the local Phong term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MaterialKind {
    /// Local Phong term only.
    Diffuse,
    /// Local term plus `tint` times the mirror-reflected ray.
    Mirror,
    /// Local term plus `tint` times the refracted ray (or the reflected one under total
    /// internal reflection); with `fresnel`, both rays weighted by the exact Fresnel reflectance.
    Refractive {
        /// Index of refraction of the inside (the outside is 1.0); > 0.
        ior: f64,
        /// Trace both rays, weighted by the dielectric Fresnel reflectance.
        fresnel: bool,
    },
}

/// A surface material (a `[materials.NAME]` table).
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name objects refer to it by.
    pub name: String,
    /// Diffuse, mirror or refractive.
    pub kind: MaterialKind,
    /// Colour C (linear RGB).
    pub color: DVec3,
    /// Ambient coefficient ka.
    pub ambient: f64,
    /// Diffuse coefficient kd.
    pub diffuse: f64,
    /// Specular coefficient ks.
    pub specular: f64,
    /// Phong exponent n, >= 0.
    pub shininess: f64,
    /// Multiplies the colour the secondary ray brings back (mirror and refractive).
    pub tint: DVec3,
    /// Whether the object blocks shadow rays.
    pub shadow: bool,
}

impl Material {
    /// A material of the given kind with the defaults of the scene format (README, "Scene format") (`shadow` is true for
    /// diffuse and mirror, false for refractive).
    pub fn new(name: &str, kind: MaterialKind) -> Material {
        Material {
            name: name.to_string(),
            kind,
            color: DVec3::splat(0.75),
            ambient: 0.1,
            diffuse: 0.7,
            specular: 0.0,
            shininess: 32.0,
            tint: DVec3::ONE,
            shadow: !matches!(kind, MaterialKind::Refractive { .. }),
        }
    }

    /// Checks the rules of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        for (key, v) in [("color", self.color), ("tint", self.tint)] {
            check_vec(key, v, Kind::Radiometric)?;
        }
        for (key, v) in [
            ("ambient", self.ambient),
            ("diffuse", self.diffuse),
            ("specular", self.specular),
        ] {
            check_finite(key, v, Kind::Radiometric)?;
        }
        check_finite("shininess", self.shininess, Kind::Radiometric)?;
        if self.shininess < 0.0 {
            return Err(FieldError::new(
                "shininess",
                format!("shininess must be >= 0, got {}", self.shininess),
            ));
        }
        if let MaterialKind::Refractive { ior, .. } = self.kind {
            check_finite("ior", ior, Kind::Radiometric)?;
            if ior <= 0.0 {
                return Err(FieldError::new(
                    "ior",
                    format!("ior must be > 0, got {ior}"),
                ));
            }
        }
        Ok(())
    }
}

/// The geometry of an object.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// A sphere; radius > 0.
    Sphere {
        /// Centre.
        center: DVec3,
        /// Radius, > 0.
        radius: f64,
    },
    /// An infinite plane through `point` with the (non-zero, not necessarily unit) `normal`.
    Plane {
        /// A point on the plane.
        point: DVec3,
        /// The plane's normal; must not be zero.
        normal: DVec3,
    },
    /// A triangle (quads and meshes are expanded into these at load time).
    Triangle {
        /// The three corners.
        vertices: [DVec3; 3],
    },
}

impl Shape {
    /// Checks the rules of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        match self {
            Shape::Sphere { center, radius } => {
                check_vec("center", *center, Kind::Geometry)?;
                check_finite("radius", *radius, Kind::Geometry)?;
                if *radius <= 0.0 {
                    return Err(FieldError::new(
                        "radius",
                        format!("radius must be > 0, got {radius}"),
                    ));
                }
            }
            Shape::Plane { point, normal } => {
                check_vec("point", *point, Kind::Geometry)?;
                check_vec("normal", *normal, Kind::Geometry)?;
                if normal.length_squared() == 0.0 {
                    return Err(FieldError::new("normal", "plane normal must not be zero"));
                }
            }
            Shape::Triangle { vertices } => {
                for v in vertices {
                    check_vec("vertices", *v, Kind::Geometry)?;
                }
            }
        }
        Ok(())
    }
}

/// One object: a shape and the material it is made of.
#[derive(Clone, Debug, PartialEq)]
pub struct Object {
    /// Its geometry.
    pub shape: Shape,
    /// Index into [`Scene::materials`].
    pub material: MaterialId,
}

/// A point light (a `[[lights]]` table); no distance attenuation.
#[derive(Clone, Debug, PartialEq)]
pub struct Light {
    /// Where it is.
    pub position: DVec3,
    /// Its colour (linear RGB).
    pub color: DVec3,
    /// Multiplies `color`.
    pub intensity: f64,
}

impl Light {
    /// A white light of intensity 1 at `position`.
    pub fn new(position: DVec3) -> Light {
        Light {
            position,
            color: DVec3::ONE,
            intensity: 1.0,
        }
    }

    /// Il = color * intensity.
    pub fn radiance(&self) -> DVec3 {
        self.color * self.intensity
    }

    /// Checks the rules of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        check_vec("position", self.position, Kind::Geometry)?;
        check_vec("color", self.color, Kind::Radiometric)?;
        check_finite("intensity", self.intensity, Kind::Radiometric)
    }
}

/// A scene: lists of objects and lights, the materials they use, a camera and render settings.
///
/// Build one in code:
///
/// ```
/// use glam::DVec3;
/// use whitted::{Light, Material, MaterialKind, Scene, Shape};
///
/// let mut scene = Scene::new();
/// let white = scene.add_material(Material::new("white", MaterialKind::Diffuse));
/// scene.add_object(Shape::Sphere { center: DVec3::ZERO, radius: 1.0 }, white);
/// scene.add_light(Light::new(DVec3::new(0.0, 5.0, 5.0)));
/// assert_eq!((scene.object_count(), scene.light_count()), (1, 1));
/// scene.validate().unwrap();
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
}

impl Scene {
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

    /// Checks every rule of the format on a scene built in code (a loaded scene has passed
    /// them already, with file positions in its errors).
    pub fn validate(&self) -> Result<()> {
        let invalid = |what: String| Error::Invalid(what);
        self.render
            .validate()
            .map_err(|e| invalid(format!("render: {e}")))?;
        self.camera
            .basis()
            .map_err(|e| invalid(format!("camera: {e}")))?;
        for m in &self.materials {
            m.validate()
                .map_err(|e| invalid(format!("material `{}`: {e}", m.name)))?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            o.shape
                .validate()
                .map_err(|e| invalid(format!("object {i}: {e}")))?;
            if o.material.0 >= self.materials.len() {
                return Err(invalid(format!(
                    "object {i}: material id {} does not exist",
                    o.material.0
                )));
            }
        }
        for (i, l) in self.lights.iter().enumerate() {
            l.validate()
                .map_err(|e| invalid(format!("light {i}: {e}")))?;
        }
        Ok(())
    }

    /// A generous estimate of the peak memory of `work` on this scene, in bytes: a fixed part,
    /// and parts per pixel and per object, as measured at 1024x1024 and 4096x4096 and with a
    /// mesh of 1e6 triangles (README, "Memory"), with about a quarter more for safety.
    pub fn memory_estimate_for(&self, work: Work) -> u64 {
        // Measured peaks: CPU 15.2 B/px (PNG), 34.4 (EXR), plus about 10 MB; GPU 36.6 B/px
        // plus 157 MB (lavapipe and LLVM); compare 111 B/px at 4096x4096. Per object: CPU
        // about 200 B, and a copy of the objects (88 B each) where the reference moves the
        // scene to a far camera; GPU and compare about 410, and the CPU tracer of the
        // ray-tree probe where it runs.
        const MIB: u64 = 1 << 20;
        let (fixed, per_pixel, per_object) = match work {
            Work::Cpu { exr: false } => (64 * MIB, 20, 352),
            Work::Cpu { exr: true } => (64 * MIB, 44, 352),
            Work::Gpu => (256 * MIB, 48, 640),
            Work::Compare => (256 * MIB, 128, 640),
        };
        let pixels = self.render.width as u64 * self.render.height as u64;
        fixed + pixels * per_pixel + self.objects.len() as u64 * per_object
    }

    /// This scene moved by `by`, camera, objects and lights (in f64; the move of two nearby
    /// numbers is exact, so moving a scene to its camera costs it no precision).
    pub fn translated(&self, by: DVec3) -> Scene {
        let mut s = self.clone();
        s.camera.position += by;
        s.camera.look_at += by;
        for o in &mut s.objects {
            match &mut o.shape {
                Shape::Sphere { center, .. } => *center += by,
                Shape::Plane { point, .. } => *point += by,
                Shape::Triangle { vertices } => vertices.iter_mut().for_each(|v| *v += by),
            }
        }
        for l in &mut s.lights {
            l.position += by;
        }
        s
    }

    /// [`Scene::memory_estimate_for`] the dearest work, `compare`.
    pub fn memory_estimate(&self) -> u64 {
        self.memory_estimate_for(Work::Compare)
    }

    /// A generous estimate of the peak memory of parsing a scene file of `bytes` bytes: the
    /// TOML document takes about 38 bytes for each byte of text (measured with 1e4 to 3e5
    /// spheres: 3.3 KB per sphere of 90 bytes), so 44, and 16 MiB.
    pub fn parse_memory_estimate(bytes: u64) -> u64 {
        bytes.saturating_mul(44).saturating_add(16 << 20)
    }

    /// Things that are legal but probably not what the author meant (no objects, no lights).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.objects.is_empty() {
            w.push("the scene has no objects: every pixel is the background".to_string());
        }
        if self.lights.is_empty() {
            w.push("the scene has no lights: only the ambient term lights it".to_string());
        }
        w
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

    /// A scene compiled into the crate, by name (see [`BUILTIN_NAMES`]).
    ///
    /// ```
    /// let cornell = whitted::Scene::builtin("cornell").unwrap();
    /// assert_eq!(cornell.object_count(), 12); // five quads of two triangles, two spheres
    /// ```
    pub fn builtin(name: &str) -> Result<Scene> {
        match name {
            "cornell" => load::parse(CORNELL_TOML, "builtin:cornell", None),
            "tir_dense" => load::parse(TIR_DENSE_TOML, "builtin:tir_dense", None),
            "grazing_plane" => load::parse(GRAZING_PLANE_TOML, "builtin:grazing_plane", None),
            _ => Err(Error::UnknownBuiltin(name.to_string())),
        }
    }

    /// Loads `spec` as a built-in scene if it is one of [`BUILTIN_NAMES`], otherwise as a file:
    /// a built-in name always means the built-in, so that a file or folder of that name in the
    /// working directory cannot take its place (write `./cornell` to load such a file).
    pub fn open(spec: &str) -> Result<Scene> {
        if BUILTIN_NAMES.contains(&spec) {
            return Scene::builtin(spec);
        }
        let path = std::path::Path::new(spec);
        if path.exists() || spec.ends_with(".toml") || spec.contains(std::path::MAIN_SEPARATOR) {
            Scene::load(path)
        } else {
            Scene::builtin(spec)
        }
    }
}

impl RenderSettings {
    /// Checks the ranges of the format.
    pub fn validate(&self) -> Result<(), FieldError> {
        use limits::*;
        check_range("width", self.width, 1, MAX_DIMENSION)?;
        check_range("height", self.height, 1, MAX_DIMENSION)?;
        check_range("samples", self.samples, 1, MAX_SAMPLES)?;
        check_range("max_depth", self.max_depth, 0, MAX_DEPTH)?;
        check_vec("background", self.background, Kind::Radiometric)?;
        check_vec("ambient", self.ambient, Kind::Radiometric)?;
        check_finite("min_weight", self.min_weight, Kind::Radiometric)?;
        if self.min_weight < 0.0 {
            return Err(FieldError::new(
                "min_weight",
                format!("min_weight must be >= 0, got {}", self.min_weight),
            ));
        }
        // The GPU compares in f32: a smaller weight would round to 0 there, which means off.
        if self.min_weight > 0.0 && self.min_weight < f32::MIN_POSITIVE as f64 {
            return Err(FieldError::new(
                "min_weight",
                format!(
                    "min_weight must be 0 (off) or at least {:e}, got {:e}",
                    f32::MIN_POSITIVE,
                    self.min_weight
                ),
            ));
        }
        if let RayOffset::Fixed(e) = self.numerics.offset
            && !(e.is_finite() && e >= 0.0)
        {
            return Err(FieldError::new(
                "numerics",
                format!("a fixed ray offset must be finite and >= 0, got {e}"),
            ));
        }
        Ok(())
    }
}

/// A broken rule: which key of its table is at fault, and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    /// The key (as spelled in the scene file) whose value breaks the rule.
    pub key: &'static str,
    /// What is wrong, in words.
    pub message: String,
}

impl FieldError {
    fn new(key: &'static str, message: impl Into<String>) -> FieldError {
        FieldError {
            key,
            message: message.into(),
        }
    }
}

impl std::fmt::Display for FieldError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

fn check_range(key: &'static str, v: u32, lo: u32, hi: u32) -> Result<(), FieldError> {
    if v < lo || v > hi {
        return Err(FieldError::new(
            key,
            format!("{key} must be in {lo}..={hi}, got {v}"),
        ));
    }
    Ok(())
}

/// Which magnitude limit a number obeys.
#[derive(Clone, Copy)]
enum Kind {
    /// A coordinate or length ([`limits::MAX_COORDINATE`]).
    Geometry,
    /// A colour, coefficient, intensity ([`limits::MAX_RADIOMETRIC`]).
    Radiometric,
}

impl Kind {
    fn limit(self) -> f64 {
        match self {
            Kind::Geometry => limits::MAX_COORDINATE,
            Kind::Radiometric => limits::MAX_RADIOMETRIC,
        }
    }
}

fn check_finite(key: &'static str, v: f64, kind: Kind) -> Result<(), FieldError> {
    if !v.is_finite() {
        return Err(FieldError::new(
            key,
            format!("{key} must be a finite number, got {v}"),
        ));
    }
    if v.abs() > kind.limit() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must be a finite number of magnitude at most {:e}, got {v:e}",
                kind.limit()
            ),
        ));
    }
    Ok(())
}

fn check_vec(key: &'static str, v: DVec3, kind: Kind) -> Result<(), FieldError> {
    if !v.is_finite() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must hold finite numbers, got [{}, {}, {}]",
                v.x, v.y, v.z
            ),
        ));
    }
    if v.abs().max_element() > kind.limit() {
        return Err(FieldError::new(
            key,
            format!(
                "{key} must hold finite numbers of magnitude at most {:e}, got [{:e}, {:e}, {:e}]",
                kind.limit(),
                v.x,
                v.y,
                v.z
            ),
        ));
    }
    Ok(())
}
