//! TOML scene loading: parse with spans, apply the defaults of the scene format (README, "Scene format"), validate, and
//! report every error with the file, line and column of the offending text.

use std::collections::BTreeMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use glam::DVec3;
use serde::Deserialize;
use toml::Spanned;

use super::{Camera, Light, Material, MaterialKind, Object, RenderSettings, Scene, Shape};
use crate::{Error, Result};

type S<T> = Option<Spanned<T>>;
type V3 = Exact<f64, 3>;

/// An array of exactly N elements: serde's fixed-size arrays would take the first N of a longer
/// TOML array and drop the rest without a word (`position = [0, 0, 5, 1]`, an RGBA colour).
#[derive(Clone, Copy, Debug)]
struct Exact<T, const N: usize>([T; N]);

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
struct RawScene {
    render: Option<Spanned<RawRender>>,
    camera: Option<Spanned<RawCamera>>,
    #[serde(default)]
    materials: BTreeMap<Spanned<String>, Spanned<RawMaterial>>,
    #[serde(default)]
    objects: Vec<Spanned<RawObject>>,
    #[serde(default)]
    lights: Vec<Spanned<RawLight>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRender {
    width: S<i64>,
    height: S<i64>,
    samples: S<i64>,
    max_depth: S<i64>,
    background: S<V3>,
    ambient: S<V3>,
    min_weight: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    position: S<V3>,
    look_at: S<V3>,
    up: S<V3>,
    fov: S<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    #[serde(rename = "type")]
    kind: S<String>,
    color: S<V3>,
    ambient: S<f64>,
    diffuse: S<f64>,
    specular: S<f64>,
    shininess: S<f64>,
    tint: S<V3>,
    ior: S<f64>,
    fresnel: S<bool>,
    shadow: S<bool>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    #[serde(rename = "type")]
    kind: S<String>,
    material: S<String>,
    center: S<V3>,
    radius: S<f64>,
    point: S<V3>,
    normal: S<V3>,
    vertices: S<Exact<V3, 3>>,
    corner: S<V3>,
    u: S<V3>,
    v: S<V3>,
    file: S<String>,
    scale: S<f64>,
    translate: S<V3>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    position: S<V3>,
    color: S<V3>,
    intensity: S<f64>,
}

/// Turns byte offsets into `file:line:column` errors.
struct Source<'a> {
    text: &'a str,
    origin: &'a str,
}

impl Source<'_> {
    fn error(&self, span: Range<usize>, message: impl Into<String>) -> Error {
        let at = span.start.min(self.text.len());
        let before = &self.text[..floor_char_boundary(self.text, at)];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let column = before[line_start..].chars().count() + 1;
        Error::Scene {
            origin: self.origin.to_string(),
            line,
            column,
            message: message.into(),
        }
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The spans of a table's keys, so that a [`FieldError`] can point at the value at fault.
struct Spans {
    table: Range<usize>,
    keys: Vec<(&'static str, Range<usize>)>,
}

impl Spans {
    fn new(table: Range<usize>) -> Spans {
        Spans {
            table,
            keys: Vec::new(),
        }
    }

    fn of(&self, key: &str) -> Range<usize> {
        self.keys
            .iter()
            .find(|(k, _)| *k == key)
            .map_or(self.table.clone(), |(_, s)| s.clone())
    }

    /// Takes the value of an optional key, remembering where it was written.
    fn take<T>(&mut self, key: &'static str, value: S<T>) -> Option<T> {
        value.map(|v| {
            self.keys.push((key, v.span()));
            v.into_inner()
        })
    }
}

/// The keys of each table, for the hint on a key found in the wrong one.
const TABLE_KEYS: [(&str, &[&str]); 5] = [
    ("[camera]", &["position", "look_at", "up", "fov"]),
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
        ],
    ),
    (
        "[[objects]]",
        &[
            "center", "radius", "point", "normal", "vertices", "corner", "u", "v", "file",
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
        ],
    ),
];

/// `message` of an unknown field, with a hint when the field belongs to another table: a
/// deleted `[camera]` header leaves its keys in the table above, where they are unknown.
fn misplaced_hint(message: &str) -> String {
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

fn v3(a: V3) -> DVec3 {
    DVec3::from_array(a.0)
}

pub(super) fn parse(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Scene> {
    let src = Source { text, origin };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        src.error(span, misplaced_hint(e.message().trim_end()))
    })?;
    let mut scene = Scene::new();

    if let Some(render) = raw.render {
        let mut sp = Spans::new(render.span());
        let r = render.into_inner();
        let d = RenderSettings::default();
        let int = |sp: &mut Spans, key: &'static str, v: S<i64>, default: u32| -> Result<u32> {
            let span = v.as_ref().map(|v| v.span());
            match sp.take(key, v) {
                None => Ok(default),
                Some(n) => u32::try_from(n).map_err(|_| {
                    src.error(
                        span.unwrap_or(0..0),
                        format!("{key} must be a non-negative integer, got {n}"),
                    )
                }),
            }
        };
        scene.render = RenderSettings {
            width: int(&mut sp, "width", r.width, d.width)?,
            height: int(&mut sp, "height", r.height, d.height)?,
            samples: int(&mut sp, "samples", r.samples, d.samples)?,
            max_depth: int(&mut sp, "max_depth", r.max_depth, d.max_depth)?,
            background: sp.take("background", r.background).map_or(d.background, v3),
            ambient: sp.take("ambient", r.ambient).map_or(d.ambient, v3),
            min_weight: sp.take("min_weight", r.min_weight).unwrap_or(d.min_weight),
            numerics: d.numerics,
        };
        scene
            .render
            .validate()
            .map_err(|e| src.error(sp.of(e.key), e.message))?;
    }

    let Some(camera) = raw.camera else {
        return Err(src.error(0..0, "missing [camera] table"));
    };
    {
        let mut sp = Spans::new(camera.span());
        let c = camera.into_inner();
        let d = Camera::default();
        scene.camera = Camera {
            position: sp.take("position", c.position).map_or(d.position, v3),
            look_at: sp.take("look_at", c.look_at).map_or(d.look_at, v3),
            up: sp.take("up", c.up).map_or(d.up, v3),
            fov: sp.take("fov", c.fov).unwrap_or(d.fov),
        };
        scene
            .camera
            .basis()
            .map_err(|e| src.error(sp.of(e.key), e.message))?;
    }

    for (name, m) in raw.materials {
        let material = material(&src, name.get_ref(), m)?;
        scene.materials.push(material);
    }

    for o in raw.objects {
        object(&src, &mut scene, o, base_dir)?;
    }

    for l in raw.lights {
        let mut sp = Spans::new(l.span());
        let l = l.into_inner();
        let Some(position) = sp.take("position", l.position) else {
            return Err(src.error(sp.table, "a light needs `position`"));
        };
        let light = Light {
            position: v3(position),
            color: sp.take("color", l.color).map_or(DVec3::ONE, v3),
            intensity: sp.take("intensity", l.intensity).unwrap_or(1.0),
        };
        light
            .validate()
            .map_err(|e| src.error(sp.of(e.key), e.message))?;
        scene.lights.push(light);
    }
    Ok(scene)
}

fn material(src: &Source, name: &str, m: Spanned<RawMaterial>) -> Result<Material> {
    let mut sp = Spans::new(m.span());
    let m = m.into_inner();
    let kind_span = m.kind.as_ref().map_or(sp.table.clone(), |k| k.span());
    let kind_name = sp.take("type", m.kind).unwrap_or_else(|| "diffuse".into());
    // `tint`, `ior` and `fresnel` are accepted on every type (the format's own example
    // writes them on a diffuse material) and used only where the type needs them.
    let ior = sp.take("ior", m.ior).unwrap_or(1.5);
    let fresnel = sp.take("fresnel", m.fresnel).unwrap_or(false);
    let kind = match kind_name.as_str() {
        "diffuse" => MaterialKind::Diffuse,
        "mirror" => MaterialKind::Mirror,
        "refractive" => MaterialKind::Refractive { ior, fresnel },
        other => {
            return Err(src.error(
                kind_span,
                format!(
                    "unknown material type `{other}` (expected \"diffuse\", \"mirror\" or \"refractive\")"
                ),
            ));
        }
    };
    let d = Material::new(name, kind);
    let material = Material {
        name: name.to_string(),
        kind,
        color: sp.take("color", m.color).map_or(d.color, v3),
        ambient: sp.take("ambient", m.ambient).unwrap_or(d.ambient),
        diffuse: sp.take("diffuse", m.diffuse).unwrap_or(d.diffuse),
        specular: sp.take("specular", m.specular).unwrap_or(d.specular),
        shininess: sp.take("shininess", m.shininess).unwrap_or(d.shininess),
        tint: sp.take("tint", m.tint).map_or(d.tint, v3),
        shadow: sp.take("shadow", m.shadow).unwrap_or(d.shadow),
    };
    material
        .validate()
        .map_err(|e| src.error(sp.of(e.key), format!("material `{name}`: {}", e.message)))?;
    Ok(material)
}

fn object(
    src: &Source,
    scene: &mut Scene,
    o: Spanned<RawObject>,
    base_dir: Option<&Path>,
) -> Result<()> {
    let mut sp = Spans::new(o.span());
    let o = o.into_inner();
    let Some(kind) = o.kind else {
        return Err(src.error(
            sp.table,
            "an object needs `type` (sphere, plane, triangle, quad or mesh)",
        ));
    };
    let kind_span = kind.span();
    let kind = kind.into_inner();
    let Some(material_name) = o.material else {
        return Err(src.error(sp.table, format!("{kind} object needs `material`")));
    };
    let material_span = material_name.span();
    let material_name = material_name.into_inner();

    // Which keys each type takes; any other geometry key present is an error at its position.
    let present: [(&str, Option<Range<usize>>); 11] = [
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
        ("translate", o.translate.as_ref().map(|v| v.span())),
    ];
    let allowed: &[&str] = match kind.as_str() {
        "sphere" => &["center", "radius"],
        "plane" => &["point", "normal"],
        "triangle" => &["vertices"],
        "quad" => &["corner", "u", "v"],
        "mesh" => &["file", "scale", "translate"],
        other => {
            return Err(src.error(
                kind_span,
                format!(
                    "unknown object type `{other}` (expected sphere, plane, triangle, quad or mesh)"
                ),
            ));
        }
    };
    for (key, span) in &present {
        if let Some(span) = span
            && !allowed.contains(key)
        {
            return Err(src.error(
                span.clone(),
                format!(
                    "`{key}` is not a key of a {kind} object (its keys: type, material, {})",
                    allowed.join(", ")
                ),
            ));
        }
    }
    let Some(material) = scene.material_id(&material_name) else {
        // At most 20 names, each shown escaped and cut short: a scene may define 100k.
        let mut known: Vec<String> = scene
            .materials
            .iter()
            .take(20)
            .map(|m| crate::escape(&m.name, 40))
            .collect();
        if scene.materials.len() > 20 {
            known.push(format!("and {} more", scene.materials.len() - 20));
        }
        return Err(src.error(
            material_span,
            format!(
                "material `{}` is not defined (defined: {})",
                crate::escape(&material_name, 40),
                if known.is_empty() {
                    "none".to_string()
                } else {
                    known.join(", ")
                }
            ),
        ));
    };
    let table = sp.table.clone();
    let need = |key: &str| src.error(table.clone(), format!("{kind} object needs `{key}`"));

    let shapes = match kind.as_str() {
        "sphere" => vec![Shape::Sphere {
            center: v3(sp.take("center", o.center).ok_or_else(|| need("center"))?),
            radius: sp.take("radius", o.radius).ok_or_else(|| need("radius"))?,
        }],
        "plane" => vec![Shape::Plane {
            point: v3(sp.take("point", o.point).ok_or_else(|| need("point"))?),
            normal: v3(sp.take("normal", o.normal).ok_or_else(|| need("normal"))?),
        }],
        "triangle" => {
            let v = sp
                .take("vertices", o.vertices)
                .ok_or_else(|| need("vertices"))?;
            vec![Shape::Triangle {
                vertices: v.0.map(v3),
            }]
        }
        "quad" => {
            let c = v3(sp.take("corner", o.corner).ok_or_else(|| need("corner"))?);
            let u = v3(sp.take("u", o.u).ok_or_else(|| need("u"))?);
            let v = v3(sp.take("v", o.v).ok_or_else(|| need("v"))?);
            vec![
                Shape::Triangle {
                    vertices: [c, c + u, c + u + v],
                },
                Shape::Triangle {
                    vertices: [c, c + u + v, c + v],
                },
            ]
        }
        _ => {
            let file_span = o.file.as_ref().map(|f| f.span());
            let file = sp.take("file", o.file).ok_or_else(|| need("file"))?;
            let scale = sp.take("scale", o.scale).unwrap_or(1.0);
            let translate = v3(sp.take("translate", o.translate).unwrap_or(Exact([0.0; 3])));
            if !(scale.is_finite() && scale != 0.0) {
                return Err(src.error(
                    sp.of("scale"),
                    format!("scale must be a finite, non-zero number, got {scale}"),
                ));
            }
            if !translate.is_finite() {
                return Err(src.error(sp.of("translate"), "translate must hold finite numbers"));
            }
            let path = base_dir.map_or_else(|| PathBuf::from(&file), |d| d.join(&file));
            let triangles = crate::mesh::load_obj(&path).map_err(|msg| {
                src.error(
                    file_span.clone().unwrap_or(table.clone()),
                    format!("mesh file {}: {msg}", path.display()),
                )
            })?;
            triangles
                .into_iter()
                .map(|t| Shape::Triangle {
                    vertices: t.map(|p| p * scale + translate),
                })
                .collect()
        }
    };
    for shape in shapes {
        shape.validate().map_err(|e| {
            // A quad's triangles are checked as `vertices`; point at the quad's own keys.
            let key = if kind == "quad" && e.key == "vertices" {
                "corner"
            } else {
                e.key
            };
            src.error(sp.of(key), e.message)
        })?;
        scene.objects.push(Object { shape, material });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        match parse(text, "t.toml", None) {
            Ok(_) => panic!("expected an error for:\n{text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn positions_are_one_based_lines_and_columns() {
        let e = err("[camera]\nfov = 0\n");
        assert_eq!(
            e,
            "t.toml:2:7: camera fov must be in (0, 180) degrees, got 0"
        );
    }

    #[test]
    fn unknown_key_inside_an_array_of_tables_is_located() {
        let e = err(
            "[camera]\n[materials.m]\n[[objects]]\ntype = \"sphere\"\nradius = 1\ncenter = [0,0,0]\nmaterial = \"m\"\ncolour = 1\n",
        );
        assert!(e.starts_with("t.toml:8:1:"), "{e}");
        assert!(e.contains("colour"), "{e}");
    }
}
