//! The `[[objects]]` tables: which keys each type takes, the material it names, and the shapes
//! it adds (a quad's two triangles, a mesh file's triangles placed by its transform).

use std::ops::Range;
use std::path::{Path, PathBuf};

use toml::Spanned;

use super::raw::{RawObject, v3};
use super::source::{Source, Spans};
use crate::scene::{MaterialId, MeshTransform, Scene, Shape};
use crate::{Error, Result};

/// Adds the shapes of one object table to `scene`, each checked, every error at its key.
pub(super) fn object(
    src: &Source,
    scene: &mut Scene,
    o: Spanned<RawObject>,
    base_dir: Option<&Path>,
) -> Result<()> {
    let mut sp = Spans::new(o.span());
    let mut o = o.into_inner();
    let Some(kind) = o.kind.take() else {
        return Err(src.error(
            sp.table,
            "an object needs `type` (sphere, plane, triangle, quad or mesh)",
        ));
    };
    let kind_span = kind.span();
    let kind = kind.into_inner();
    let Some(material_name) = o.material.take() else {
        return Err(src.error(sp.table, format!("{kind} object needs `material`")));
    };
    check_keys(src, &o, &kind, kind_span)?;
    let material = material_id(src, scene, material_name)?;
    for shape in shapes(src, &mut sp, o, &kind, base_dir)? {
        shape.validate().map_err(|e| {
            // A quad's triangles are checked as `vertices`; point at the quad's own keys.
            let key = if kind == "quad" && e.key == "vertices" {
                "corner"
            } else {
                e.key
            };
            src.error(sp.of(key), e.message)
        })?;
        scene.add_object(shape, material);
    }
    Ok(())
}

/// Refuses an unknown type, and any geometry key present that the type does not take, at its
/// position.
fn check_keys(src: &Source, o: &RawObject, kind: &str, kind_span: Range<usize>) -> Result<()> {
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
    let allowed: &[&str] = match kind {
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
    Ok(())
}

/// The id of the material an object names, or an error listing (some of) those defined.
fn material_id(src: &Source, scene: &Scene, name: Spanned<String>) -> Result<MaterialId> {
    let span = name.span();
    let name = name.into_inner();
    if let Some(id) = scene.material_id(&name) {
        return Ok(id);
    }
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
    Err(src.error(
        span,
        format!(
            "material `{}` is not defined (defined: {})",
            crate::escape(&name, 40),
            if known.is_empty() {
                "none".to_string()
            } else {
                known.join(", ")
            }
        ),
    ))
}

/// The shapes of an object of type `kind` (checked by [`check_keys`]), not yet validated.
fn shapes(
    src: &Source,
    sp: &mut Spans,
    o: RawObject,
    kind: &str,
    base_dir: Option<&Path>,
) -> Result<Vec<Shape>> {
    let table = sp.table.clone();
    let need = |key: &str| src.error(table.clone(), format!("{kind} object needs `{key}`"));
    Ok(match kind {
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
            Shape::quad(c, u, v).to_vec()
        }
        _ => mesh(src, sp, o, &need, base_dir)?,
    })
}

/// A mesh object's triangles: its transform checked, then its file (relative to the scene
/// file's folder) loaded and placed, as [`Scene::add_mesh`] places them.
fn mesh(
    src: &Source,
    sp: &mut Spans,
    o: RawObject,
    need: &dyn Fn(&str) -> Error,
    base_dir: Option<&Path>,
) -> Result<Vec<Shape>> {
    let file_span = o.file.as_ref().map_or(sp.table.clone(), |f| f.span());
    let file = sp.take("file", o.file).ok_or_else(|| need("file"))?;
    let d = MeshTransform::default();
    let transform = MeshTransform::new(
        sp.take("scale", o.scale).unwrap_or(d.scale),
        sp.take("translate", o.translate).map_or(d.translate, v3),
    );
    transform
        .validate()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    let path = base_dir.map_or_else(|| PathBuf::from(&file), |d| d.join(&file));
    let triangles =
        crate::mesh::load_obj(&path).map_err(|e| src.error(file_span, e.to_string()))?;
    Ok(transform.place(&triangles))
}
