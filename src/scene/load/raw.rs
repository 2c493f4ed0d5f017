//! The scene file as TOML gives it: every table and key, each value with its span, before
//! the defaults of the format are applied.

use std::collections::BTreeMap;

use glam::DVec3;
use serde::Deserialize;
use toml::Spanned;

pub(super) type S<T> = Option<Spanned<T>>;
pub(super) type V3 = Exact<f64, 3>;

/// An array of exactly N elements: serde's fixed-size arrays would take the first N of a longer
/// TOML array and drop the rest without a word (`position = [0, 0, 5, 1]`, an RGBA colour).
#[derive(Clone, Copy, Debug)]
pub(super) struct Exact<T, const N: usize>(pub(super) [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exact<T, N> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = Vec::<T>::deserialize(d)?;
        let len = v.len();
        v.try_into().map(Exact).map_err(|_| {
            serde::de::Error::invalid_length(len, &format!("exactly {N} elements").as_str())
        })
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    pub(super) render: Option<Spanned<RawRender>>,
    pub(super) camera: Option<Spanned<RawCamera>>,
    pub(super) animation: Option<Spanned<RawAnimation>>,
    #[serde(default)]
    pub(super) materials: BTreeMap<Spanned<String>, Spanned<RawMaterial>>,
    #[serde(default)]
    pub(super) meshes: BTreeMap<Spanned<String>, Spanned<RawMesh>>,
    #[serde(default)]
    pub(super) objects: Vec<Spanned<RawObject>>,
    #[serde(default)]
    pub(super) lights: Vec<Spanned<RawLight>>,
    /// `whitted check`'s bounds: each key one of [`crate::scene::bounds::KEYS`], each value a number.
    pub(super) check: Option<Spanned<BTreeMap<Spanned<String>, Spanned<f64>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRender {
    pub(super) width: S<i64>,
    pub(super) height: S<i64>,
    pub(super) samples: S<i64>,
    pub(super) max_depth: S<i64>,
    pub(super) background: S<V3>,
    pub(super) ambient: S<V3>,
    pub(super) min_weight: S<f64>,
    pub(super) adaptive: S<f64>,
    pub(super) adaptive_depth: S<i64>,
    pub(super) accel: S<String>,
    pub(super) png: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawCamera {
    pub(super) position: S<V3>,
    pub(super) look_at: S<V3>,
    pub(super) up: S<V3>,
    pub(super) fov: S<f64>,
    pub(super) keys: Option<Vec<Spanned<RawKey>>>,
}

/// One `[[camera.keys]]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawKey {
    pub(super) frame: S<i64>,
    pub(super) position: S<V3>,
    pub(super) look_at: S<V3>,
    pub(super) up: S<V3>,
    pub(super) fov: S<f64>,
}

/// The `[animation]` table.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAnimation {
    pub(super) frames: S<i64>,
    pub(super) interpolation: S<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMaterial {
    #[serde(rename = "type")]
    pub(super) kind: S<String>,
    pub(super) color: S<V3>,
    pub(super) ambient: S<f64>,
    pub(super) diffuse: S<f64>,
    pub(super) specular: S<f64>,
    pub(super) shininess: S<f64>,
    pub(super) tint: S<V3>,
    pub(super) ior: S<f64>,
    pub(super) fresnel: S<bool>,
    pub(super) shadow: S<bool>,
    /// `checker = { color = [..], size = .. }`, read by hand for a message that shows the
    /// form (serde's would say "expected a sequence" of `checker = [0.2, 0.2, 0.6]`).
    pub(super) checker: S<toml::Value>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawObject {
    #[serde(rename = "type")]
    pub(super) kind: S<String>,
    pub(super) material: S<String>,
    pub(super) center: S<V3>,
    pub(super) radius: S<f64>,
    pub(super) point: S<V3>,
    pub(super) normal: S<V3>,
    pub(super) vertices: S<Exact<V3, 3>>,
    pub(super) corner: S<V3>,
    pub(super) u: S<V3>,
    pub(super) v: S<V3>,
    pub(super) file: S<String>,
    pub(super) scale: S<Scale>,
    pub(super) rotate: S<V3>,
    pub(super) translate: S<V3>,
    pub(super) smooth: S<bool>,
    pub(super) mesh: S<String>,
}

/// A `[meshes.NAME]` table: a mesh object's keys but `type`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMesh {
    pub(super) file: S<String>,
    pub(super) material: S<String>,
    pub(super) smooth: S<bool>,
    pub(super) scale: S<Scale>,
    pub(super) rotate: S<V3>,
    pub(super) translate: S<V3>,
}

/// A mesh's `scale`: one number for all three axes, or one for each.
#[derive(Clone, Copy, Debug)]
pub(super) enum Scale {
    Uniform(f64),
    PerAxis([f64; 3]),
}

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visit;
        impl<'de> serde::de::Visitor<'de> for Visit {
            type Value = Scale;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Scale, E> {
                Ok(Scale::Uniform(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(self, seq: A) -> Result<Scale, A::Error> {
                let v = Exact::<f64, 3>::deserialize(
                    serde::de::value::SeqAccessDeserializer::new(seq),
                )?;
                Ok(Scale::PerAxis(v.0))
            }
        }
        d.deserialize_any(Visit)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    pub(super) position: S<V3>,
    pub(super) color: S<V3>,
    pub(super) intensity: S<f64>,
}

pub(super) fn v3(a: V3) -> DVec3 {
    DVec3::from_array(a.0)
}
