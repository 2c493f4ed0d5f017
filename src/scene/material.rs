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
}

impl Material {
    /// A material of the given kind with the defaults of the scene format (README, "Scene
    /// format"): colour 0.75 grey, ambient (ka) 0.1, diffuse (kd) 0.7, specular (ks) 0,
    /// shininess 32, tint white, and `shadow` true for diffuse and mirror, false for
    /// refractive. The constructors below start from these.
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
    /// defaults of [`Material::new`]: like the scene file's, it keeps a local Phong term of
    /// colour 0.75, ka 0.1 and kd 0.7 unless [`Material::with_phong`] changes it.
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
