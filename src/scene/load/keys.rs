//! The keys of the scene file's tables, for the messages of a key that is not one: each
//! object type's keys ([`OBJECT_KEYS`], the one list the object checks read) and the tables a
//! misplaced key belongs in ([`TABLE_KEYS`]). The keys themselves are the fields of the
//! structs in `raw.rs`; the tests below check every list here against them, so that a key
//! added there and forgotten here fails a test.

use std::ops::Range;

use glam::DVec3;

use super::raw::{RawObject, v3};
use super::source::{Source, Spans};
use crate::Result;
use crate::scene::Shape;

/// Each object type of the scene file and the geometry keys it takes (besides `type` and
/// `material`): the one list the loader's checks and messages read.
pub(super) const OBJECT_KEYS: [(&str, &[&str]); 6] = [
    ("sphere", &["center", "radius"]),
    ("plane", &["point", "normal"]),
    ("triangle", &["vertices"]),
    ("quad", &["corner", "u", "v"]),
    ("mesh", &["file", "scale", "rotate", "translate", "smooth"]),
    ("instance", &["mesh", "scale", "rotate", "translate"]),
];

/// Makes the shapes of one object of a geometric type from its keys.
pub(super) type Build = fn(&mut Geometry) -> Result<Vec<Shape>>;

/// The object types whose shapes follow from their keys alone, each with how its shapes are
/// made (a quad is two triangles); `mesh` and `instance` load a file or place a mesh
/// (object.rs). A new geometric type is its line here and in [`OBJECT_KEYS`].
pub(super) const SHAPES: [(&str, Build); 4] = [
    ("sphere", |g| {
        Ok(vec![Shape::Sphere {
            center: g.vec("center")?,
            radius: g.num("radius")?,
        }])
    }),
    ("plane", |g| {
        Ok(vec![Shape::Plane {
            point: g.vec("point")?,
            normal: g.vec("normal")?,
        }])
    }),
    ("triangle", |g| {
        Ok(vec![Shape::Triangle {
            vertices: g.vertices("vertices")?,
        }])
    }),
    ("quad", |g| {
        let (c, u, v) = (g.vec("corner")?, g.vec("u")?, g.vec("v")?);
        Ok(Shape::quad(c, u, v).to_vec())
    }),
];

/// The geometry keys of one object table, each taken (its position kept for messages) as its
/// type's shapes are made ([`SHAPES`]).
pub(super) struct Geometry<'a> {
    /// The scene file.
    pub(super) src: &'a Source<'a>,
    /// Where the table and its keys are written.
    pub(super) sp: &'a mut Spans,
    /// The table.
    pub(super) o: RawObject,
    /// Its type.
    pub(super) kind: &'a str,
}

impl Geometry<'_> {
    fn need(&self, key: &str) -> crate::Error {
        let what = format!("{} object needs `{key}`", self.kind);
        self.src.error(self.sp.table.clone(), what)
    }

    /// The vector of `key` (center, point, normal, corner, u or v).
    pub(super) fn vec(&mut self, key: &'static str) -> Result<DVec3> {
        let value = match key {
            "center" => self.o.center.take(),
            "point" => self.o.point.take(),
            "normal" => self.o.normal.take(),
            "corner" => self.o.corner.take(),
            "u" => self.o.u.take(),
            "v" => self.o.v.take(),
            _ => None,
        };
        let v = self.sp.take(key, value);
        v.map(v3).ok_or_else(|| self.need(key))
    }

    /// The number of `key` (radius).
    pub(super) fn num(&mut self, key: &'static str) -> Result<f64> {
        let value = match key {
            "radius" => self.o.radius.take(),
            _ => None,
        };
        let v = self.sp.take(key, value);
        v.ok_or_else(|| self.need(key))
    }

    /// The three points of `key` (vertices).
    pub(super) fn vertices(&mut self, key: &'static str) -> Result<[DVec3; 3]> {
        let value = match key {
            "vertices" => self.o.vertices.take(),
            _ => None,
        };
        let v = self.sp.take(key, value);
        v.map(|v| v.0.map(v3)).ok_or_else(|| self.need(key))
    }
}

/// The object types, as a message lists them: `sphere, plane, ..., mesh or instance`.
pub(super) fn type_names() -> String {
    let names: Vec<&str> = OBJECT_KEYS.iter().map(|(name, _)| *name).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(", "),
    }
}

/// The message for an object type that is none of [`OBJECT_KEYS`].
pub(super) fn unknown_object_type(kind: &str) -> String {
    let names: Vec<&str> = OBJECT_KEYS.iter().map(|(name, _)| *name).collect();
    format!(
        "unknown object type `{}` (expected {})",
        crate::escape(kind, 40),
        names.join(", ")
    )
}

/// Refuses an unknown type, and any geometry key present that the type does not take, at its
/// position.
pub(super) fn check_keys(
    src: &Source,
    o: &RawObject,
    kind: &str,
    kind_span: Range<usize>,
) -> Result<()> {
    let Some(&(_, allowed)) = OBJECT_KEYS.iter().find(|(name, _)| *name == kind) else {
        return Err(src.error(kind_span, unknown_object_type(kind)));
    };
    for (key, span) in &present_keys(o) {
        if let Some(span) = span
            && !allowed.contains(key)
        {
            return Err(src.error(span.clone(), not_a_key(key, kind, allowed)));
        }
    }
    Ok(())
}

/// Each geometry key of [`RawObject`] (every key of [`OBJECT_KEYS`]) and where it is written,
/// if it is.
fn present_keys(o: &RawObject) -> [(&'static str, Option<Range<usize>>); 14] {
    [
        ("center", o.center.as_ref().map(|v| v.span())),
        ("radius", o.radius.as_ref().map(|v| v.span())),
        ("point", o.point.as_ref().map(|v| v.span())),
        ("normal", o.normal.as_ref().map(|v| v.span())),
        ("vertices", o.vertices.as_ref().map(|v| v.span())),
        ("corner", o.corner.as_ref().map(|v| v.span())),
        ("u", o.u.as_ref().map(|v| v.span())),
        ("v", o.v.as_ref().map(|v| v.span())),
        ("file", o.file.as_ref().map(|v| v.span())),
        ("scale", o.scale.as_ref().map(|v| v.span())),
        ("rotate", o.rotate.as_ref().map(|v| v.span())),
        ("translate", o.translate.as_ref().map(|v| v.span())),
        ("smooth", o.smooth.as_ref().map(|v| v.span())),
        ("mesh", o.mesh.as_ref().map(|v| v.span())),
    ]
}

/// The message for `key`, which an object of type `kind` (keys `allowed`) does not take, with
/// the key it was probably meant to be (`raduis`: `radius`).
pub(super) fn not_a_key(key: &str, kind: &str, allowed: &[&str]) -> String {
    let near = allowed
        .iter()
        .chain(&["type", "material"])
        .find(|k| edit_distance(k, key) <= 2)
        .map_or(String::new(), |k| format!("; did you mean `{k}`?"));
    format!(
        "`{}` is not a key of {} {kind} object (its keys: type, material, {}){near}",
        crate::escape(key, 40),
        if kind == "instance" { "an" } else { "a" },
        allowed.join(", ")
    )
}

/// Levenshtein distance between two short strings (keys), by characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

/// The keys of each table, for the hint on a key found in the wrong one.
pub(super) const TABLE_KEYS: [(&str, &[&str]); 7] = [
    ("[camera]", &["position", "look_at", "up", "fov"]),
    ("[animation]", &["frames", "interpolation"]),
    (
        // Its other keys are [camera]'s, which the hint names already.
        "[[camera.keys]]",
        &["frame"],
    ),
    (
        "[render]",
        &[
            "width",
            "height",
            "samples",
            "max_depth",
            "background",
            "ambient",
            "min_weight",
            "adaptive",
            "adaptive_depth",
            "accel",
            "png",
        ],
    ),
    (
        "[[objects]]",
        &[
            "center", "radius", "point", "normal", "vertices", "corner", "u", "v", "file", "mesh",
        ],
    ),
    ("[[lights]]", &["position", "color", "intensity"]),
    (
        "[materials.NAME]",
        &[
            "color",
            "ambient",
            "ior",
            "fresnel",
            "tint",
            "shininess",
            "specular",
            "diffuse",
            "checker",
        ],
    ),
];

/// `message` of an unknown field, with a hint when the field belongs to another table: a
/// deleted `[camera]` header leaves its keys in the table above, where they are unknown.
pub(super) fn misplaced_hint(message: &str) -> String {
    let field = message
        .strip_prefix("unknown field `")
        .and_then(|rest| rest.split('`').next());
    let Some(field) = field else {
        return message.to_string();
    };
    let tables: Vec<&str> = TABLE_KEYS
        .iter()
        .filter(|(_, keys)| keys.contains(&field))
        .map(|(table, _)| *table)
        .collect();
    if tables.is_empty() {
        return message.to_string();
    }
    format!(
        "{message}; `{field}` belongs in {}: is its table header missing above it?",
        tables.join(" or ")
    )
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeSet;

    use super::super::raw::{
        RawAnimation, RawCamera, RawKey, RawLight, RawMaterial, RawMesh, RawRender,
    };
    use super::*;

    /// The keys of a table as serde reads them: the field names its derived `Deserialize`
    /// passes to `deserialize_struct` (renamed ones as written, `type`), caught here.
    fn keys_of<'de, T: serde::Deserialize<'de>>() -> BTreeSet<&'static str> {
        struct Catch<'a>(&'a mut &'static [&'static str]);
        impl<'de> serde::Deserializer<'de> for Catch<'_> {
            type Error = serde::de::value::Error;
            fn deserialize_any<V: serde::de::Visitor<'de>>(
                self,
                _: V,
            ) -> Result<V::Value, Self::Error> {
                Err(serde::de::Error::custom("not a struct"))
            }
            fn deserialize_struct<V: serde::de::Visitor<'de>>(
                self,
                _: &'static str,
                fields: &'static [&'static str],
                _: V,
            ) -> Result<V::Value, Self::Error> {
                *self.0 = fields;
                Err(serde::de::Error::custom("only its fields were wanted"))
            }
            serde::forward_to_deserialize_any! {
                bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes
                byte_buf option unit unit_struct newtype_struct seq tuple tuple_struct map enum
                identifier ignored_any
            }
        }
        let mut fields: &'static [&'static str] = &[];
        let _ = T::deserialize(Catch(&mut fields));
        assert!(
            !fields.is_empty(),
            "{} has no fields",
            std::any::type_name::<T>()
        );
        fields.iter().copied().collect()
    }

    fn set(keys: &[&'static str]) -> BTreeSet<&'static str> {
        keys.iter().copied().collect()
    }

    #[test]
    fn the_object_keys_are_the_raw_objects_fields() {
        let geometry: BTreeSet<&str> = OBJECT_KEYS.iter().flat_map(|(_, k)| *k).copied().collect();
        let mut fields = keys_of::<RawObject>();
        assert!(fields.remove("type") && fields.remove("material"));
        assert_eq!(geometry, fields, "OBJECT_KEYS against RawObject");
        let o: RawObject = toml::from_str("").unwrap();
        let present: BTreeSet<&str> = present_keys(&o).iter().map(|(k, _)| *k).collect();
        assert_eq!(present, fields, "present_keys against RawObject");
        // A `[meshes.NAME]` table takes a mesh object's keys and its material.
        let (_, mesh) = OBJECT_KEYS.iter().find(|(t, _)| *t == "mesh").unwrap();
        let mut mesh = set(mesh);
        mesh.insert("material");
        assert_eq!(
            mesh,
            keys_of::<RawMesh>(),
            "the mesh object against RawMesh"
        );
    }

    /// Each table of the hint's list, with the keys of its struct in raw.rs that the hint
    /// does not name (today's messages, kept as they are; a key added to raw.rs must be added
    /// to one list or the other).
    #[test]
    fn the_hints_table_keys_are_the_raw_tables_fields() {
        let tables: [(&str, BTreeSet<&str>, &[&str]); 7] = [
            ("[camera]", keys_of::<RawCamera>(), &["keys"]),
            ("[animation]", keys_of::<RawAnimation>(), &[]),
            (
                "[[camera.keys]]",
                keys_of::<RawKey>(),
                // [camera]'s, which the hint names already.
                &["position", "look_at", "up", "fov"],
            ),
            ("[render]", keys_of::<RawRender>(), &[]),
            (
                "[[objects]]",
                keys_of::<RawObject>(),
                &["type", "material", "scale", "rotate", "translate", "smooth"],
            ),
            ("[[lights]]", keys_of::<RawLight>(), &[]),
            (
                "[materials.NAME]",
                keys_of::<RawMaterial>(),
                &["type", "shadow"],
            ),
        ];
        assert_eq!(tables.len(), TABLE_KEYS.len());
        for ((table, fields, unhinted), (name, hinted)) in tables.iter().zip(&TABLE_KEYS) {
            assert_eq!(table, name);
            let mut listed = set(hinted);
            let before = listed.len();
            listed.extend(unhinted.iter().copied());
            assert_eq!(
                listed.len(),
                before + unhinted.len(),
                "{table}: a key in both lists"
            );
            assert_eq!(&listed, fields, "{table}: TABLE_KEYS against raw.rs");
        }
        // Not in the hint's list at all: the `[meshes.NAME]` tables (RawMesh, checked above).
    }

    #[test]
    fn every_geometric_type_has_its_shapes() {
        // Every type but mesh and instance (which load a file or place a mesh) is made by its
        // line of SHAPES, and SHAPES names no type OBJECT_KEYS lacks.
        let types: BTreeSet<&str> = OBJECT_KEYS.iter().map(|(n, _)| *n).collect();
        let built: BTreeSet<&str> = SHAPES.iter().map(|(n, _)| *n).collect();
        let geometric: BTreeSet<&str> = (types.iter().copied())
            .filter(|n| *n != "mesh" && *n != "instance")
            .collect();
        assert_eq!(built, geometric);
        assert_eq!(
            type_names(),
            "sphere, plane, triangle, quad, mesh or instance"
        );
    }
}
