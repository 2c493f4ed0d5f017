//! Surface materials (the `[materials.NAME]` tables): the kinds, the defaults of the scene
//! format, and constructors for code.

use glam::DVec3;

use super::check::{FieldError, Kind, check_finite, check_vec};

/// Index of a material in [`Scene::materials`](super::Scene::materials).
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
    /// A procedural checker (`checker = { color, size }`): [`Checker::color_at`] gives the
    /// colour at a hit in place of `color`.
    pub checker: Option<Checker>,
}

/// A checker of two colours in world space: the material's colour and `color` alternate in
/// cubes of side `size`, the cube of the point (0, 0, 0) to (size, size, size) the material's
/// own. The rule, both backends: at a hit P with normal N (facing the ray), the point
/// Q = P - (size / 1024) N just behind the surface, so that a surface lying on a cube's face
/// (a floor at y = 0) takes the colour of the cube behind it rather than a noise of both, and
/// with i = floor(Q.x / size) + floor(Q.y / size) + floor(Q.z / size) the material's colour
/// where i is even, `color` where it is odd.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Checker {
    /// The second colour (linear RGB).
    pub color: DVec3,
    /// The side of a cube, > 0.
    pub size: f64,
    /// Added to a point before its cube is found: 0 in the world, and where the scene is
    /// traced moved ([`crate::Scene::translated`]) minus the move, reduced modulo 2 size
    /// (which keeps every cube's colour), so that the checker stays where the world has it.
    pub shift: DVec3,
}

/// How far behind the surface a checker is looked up, in cube sides ([`Checker`]).
pub const CHECKER_INSET: f64 = 1.0 / 1024.0;

/// The checker's tie rule ([`Checker::color_seen`]): a point less than this share of its
/// distance from the camera below a cube's face takes the cube above it, 2^-16, on both
/// backends; at most [`CHECKER_SNAP_MAX`] of a side. f32 knows a point seen from D to about
/// 2^-24 D, so a point that f64 puts exactly on a face (a sample the symmetry of the view puts
/// there, as adaptive sampling's corners are) takes the same cube on the GPU. Round three:
/// README's balls.toml with `--adaptive 1/64`, 3 pixels over 0.1 and 181 over 1/255 without.
pub const CHECKER_SNAP: f64 = 1.0 / 65536.0;

/// The most of a side [`CHECKER_SNAP`] moves a face, 2^-12: a quarter of the inset, so that a
/// surface lying on a face keeps the cube behind it.
pub const CHECKER_SNAP_MAX: f64 = 1.0 / 4096.0;

impl Checker {
    /// Whether the cube of `q` (the point behind the surface, [`Checker`]) takes the second
    /// colour.
    pub fn odd(&self, q: DVec3) -> bool {
        let c = (q / self.size).floor();
        let i = c.x + c.y + c.z;
        i.rem_euclid(2.0) == 1.0
    }

    /// A checker of `color` in cubes of `size`, in world space.
    pub fn new(color: DVec3, size: f64) -> Checker {
        Checker {
            color,
            size,
            shift: DVec3::ZERO,
        }
    }

    /// `shift` plus `by`, reduced modulo 2 size to the residue nearest zero: each component in
    /// [-size, size]. Nearest zero, so that a scene placed by a small move (an origin of
    /// -0.25) gets a small shift: reduced to [0, 2 size) it was 2 size - 0.25, which a GPU's
    /// f32 rounds by 2^-24 of 2 size, and with cubes of 1e9 a point of the scene lost its
    /// place in its cube (round three: 26% of the pixels off).
    pub fn shifted(&self, by: DVec3) -> Checker {
        let period = 2.0 * self.size;
        let near = |v: f64| {
            let r = v.rem_euclid(period);
            if r > self.size { r - period } else { r }
        };
        let s = self.shift + by;
        Checker {
            shift: DVec3::new(near(s.x), near(s.y), near(s.z)),
            ..*self
        }
    }

    /// The colour at a hit `p` of normal `n` (facing the ray) of a material of colour `base`.
    pub fn color_at(&self, base: DVec3, p: DVec3, n: DVec3) -> DVec3 {
        self.color_seen(base, p, n, 0.0)
    }

    /// [`Checker::color_at`] of a point `seen` from the camera, with the tie rule: the point
    /// moved up by [`CHECKER_SNAP`] of `seen` (at most [`CHECKER_SNAP_MAX`] of a side) along
    /// each axis before its cube is found, so that one just below a face takes the cube above
    /// it on both backends.
    pub fn color_seen(&self, base: DVec3, p: DVec3, n: DVec3, seen: f64) -> DVec3 {
        let snap = (CHECKER_SNAP * seen).min(CHECKER_SNAP_MAX * self.size);
        if self.odd(p + self.shift - (self.size * CHECKER_INSET) * n + DVec3::splat(snap)) {
            self.color
        } else {
            base
        }
    }
}

impl Material {
    /// A material of the given kind with the defaults of the scene format
    /// (docs/scene-format.md), which depend on the type: colour 0.75 grey, tint white, and
    /// - diffuse: ambient (ka) 0.1, diffuse (kd) 0.7, specular (ks) 0, shininess 32;
    /// - mirror and refractive: ka = kd = 0 (no local colour: what they show is what their
    ///   rays bring back) and the laboratory spheres' highlight, ks 0.5, shininess 50;
    ///
    /// and `shadow` true for diffuse and mirror, false for refractive. The constructors below
    /// start from these; [`Material::classic`] has the earlier defaults, the diffuse ones for
    /// every type.
    ///
    /// ```
    /// use whitted::{Material, MaterialKind};
    ///
    /// let glass = Material::new("glass", MaterialKind::Refractive { ior: 1.5, fresnel: true });
    /// assert_eq!((glass.ambient, glass.diffuse, glass.specular, glass.shininess), (0.0, 0.0, 0.5, 50.0));
    /// ```
    pub fn new(name: &str, kind: MaterialKind) -> Material {
        let classic = Material::classic(name, kind);
        match kind {
            MaterialKind::Diffuse => classic,
            MaterialKind::Mirror | MaterialKind::Refractive { .. } => {
                classic.with_phong(0.0, 0.0, 0.5, 50.0)
            }
        }
    }

    /// A material of the given kind with the defaults every type had before they depended on
    /// the type (and that MTL files still start from): colour 0.75 grey, ka 0.1, kd 0.7, ks 0,
    /// shininess 32, tint white, `shadow` false for refractive. A mirror or glass of these
    /// defaults shows a milky local term over what its rays bring back.
    pub fn classic(name: &str, kind: MaterialKind) -> Material {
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
            checker: None,
        }
    }

    /// A `type = "diffuse"` material of colour `color`, otherwise with the defaults of
    /// [`Material::new`] (ka 0.1, kd 0.7, ks 0, shininess 32, blocks shadows).
    ///
    /// ```
    /// use whitted::{Material, glam::DVec3};
    ///
    /// let red = Material::diffuse("red", DVec3::new(0.75, 0.15, 0.15));
    /// assert_eq!((red.ambient, red.diffuse, red.specular), (0.1, 0.7, 0.0));
    /// ```
    pub fn diffuse(name: &str, color: DVec3) -> Material {
        Material {
            color,
            ..Material::new(name, MaterialKind::Diffuse)
        }
    }

    /// A `type = "mirror"` material whose reflection is multiplied by `tint`, otherwise with the
    /// defaults of [`Material::new`]: like the scene file's, no local colour (ka = kd = 0) and
    /// a highlight of ks 0.5, shininess 50, unless [`Material::with_phong`] changes them.
    pub fn mirror(name: &str, tint: DVec3) -> Material {
        Material {
            tint,
            ..Material::new(name, MaterialKind::Mirror)
        }
    }

    /// A `type = "refractive"` material of index of refraction `ior` (> 0; the outside is
    /// 1.0), traced with the refracted ray only (`fresnel = false`), tint white, casting no
    /// shadow, otherwise with the defaults of [`Material::new`].
    pub fn glass(name: &str, ior: f64) -> Material {
        Material::refractive(name, ior, false)
    }

    /// A `type = "refractive"` material with `ior` and `fresnel` as the scene file's keys of
    /// those names (`fresnel`: trace both rays, weighted by the dielectric Fresnel
    /// reflectance), otherwise as [`Material::glass`].
    pub fn refractive(name: &str, ior: f64, fresnel: bool) -> Material {
        Material::new(name, MaterialKind::Refractive { ior, fresnel })
    }

    /// This material with the Phong coefficients of the local term: `ambient` (ka), `diffuse`
    /// (kd), `specular` (ks) and `shininess` (n). Other fields can be set the same way with
    /// struct update syntax: `Material { shadow: false, ..Material::mirror("m", tint) }`.
    ///
    /// ```
    /// use whitted::{Material, glam::DVec3};
    ///
    /// // The Cornell box's mirror sphere: no local colour, a highlight.
    /// let mirror = Material::mirror("mirror", DVec3::ONE).with_phong(0.0, 0.0, 0.5, 50.0);
    /// assert_eq!(mirror.shininess, 50.0);
    /// ```
    pub fn with_phong(self, ambient: f64, diffuse: f64, specular: f64, shininess: f64) -> Material {
        Material {
            ambient,
            diffuse,
            specular,
            shininess,
            ..self
        }
    }

    /// The colour of the local term at a hit `p` of normal `n` (facing the ray): `color`, or
    /// the checker's there.
    pub fn color_at(&self, p: DVec3, n: DVec3) -> DVec3 {
        match &self.checker {
            None => self.color,
            Some(c) => c.color_at(self.color, p, n),
        }
    }

    /// [`Material::color_at`] of a point seen from the camera at `eye`, with the checker's tie
    /// rule ([`Checker::color_seen`]): what both backends shade with. The distance is only
    /// worked out for a checker (the tracer calls this at every hit).
    pub fn color_seen(&self, p: DVec3, n: DVec3, eye: DVec3) -> DVec3 {
        match &self.checker {
            None => self.color,
            Some(c) => c.color_seen(self.color, p, n, p.distance(eye)),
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
        if let Some(c) = &self.checker {
            check_vec("checker", c.color, Kind::Radiometric)?;
            check_finite("checker", c.size, Kind::Geometry)?;
            if c.size <= 0.0 {
                return Err(FieldError::new(
                    "checker",
                    format!("checker size must be > 0, got {}", c.size),
                ));
            }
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
