//! TOML scene loading: parse with spans, apply the defaults of the scene format
//! (docs/scene-format.md), validate, and report every error with the file, line and column of the offending
//! text. The tables as TOML gives them are in `raw`, the positions in `source`, the messages of
//! keys that are not keys in `keys`, the objects in `object`, the camera path in `animation`;
//! this file reads the others.

mod animation;
mod keys;
mod object;
mod raw;
mod source;

use std::path::Path;

use toml::Spanned;

use super::{Camera, Light, Material, MaterialKind, RenderSettings, Scene};
use crate::Result;
use keys::misplaced_hint;
use raw::{RawCamera, RawKey, RawLight, RawMaterial, RawRender, RawScene, S, V3, v3};
use source::{Source, Spans};

pub(super) fn parse(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Scene> {
    let src = Source { text, origin };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        // An unknown type explains its unknown keys (`type = "box"` with `min` and `max`):
        // it is named rather than the first key.
        if let Some((span, message)) = unknown_type(text) {
            return src.error(span, message);
        }
        let span = e.span().unwrap_or(0..0);
        // A misspelt key of an object: the keys of its own type, not of every type.
        if let Some(message) = unknown_object_key(text, &span, e.message()) {
            return src.error(span, message);
        }
        src.error(span, misplaced_hint(e.message().trim_end()))
    })?;
    let mut scene = Scene::new();
    if let Some(r) = raw.render {
        scene.render = render(&src, r)?;
    }
    let Some(c) = raw.camera else {
        return Err(src.error(0..0, "missing [camera] table"));
    };
    let (camera, keys) = camera(&src, c)?;
    scene.camera = camera;
    scene.animation = animation::animation(&src, &scene.camera, raw.animation, keys)?;
    for (name, m) in raw.materials {
        let material = material(&src, name.get_ref(), m)?;
        scene.materials.push(material);
    }
    let own = scene.materials.len();
    for (name, m) in raw.meshes {
        object::mesh_def(&src, &mut scene, own, name.get_ref(), m, base_dir)?;
    }
    let mesh_bounds: Vec<crate::scene::aabb::Aabb> =
        scene.meshes.iter().map(|m| m.bounds()).collect();
    for o in raw.objects {
        object::object(&src, &mut scene, own, o, base_dir, &mesh_bounds)?;
    }
    for l in raw.lights {
        let light = light(&src, l)?;
        scene.lights.push(light);
    }
    if let Some(table) = raw.check {
        let mut bounds = crate::scene::bounds::Bounds::NONE;
        for (key, value) in table.into_inner() {
            bounds
                .set(key.get_ref(), *value.get_ref())
                .map_err(|e| src.error(key.span(), e))?;
        }
        scene.check = Some(bounds);
    }
    Ok(scene)
}

/// A key whose value is one of `names` (`accel = "auto"`), read by `from_name`: None where the
/// key is absent, an error naming the choices where the value is none of them.
fn named<T>(
    src: &Source,
    sp: &mut Spans,
    (key, value): (&'static str, S<String>),
    names: &[&str],
    from_name: fn(&str) -> Option<T>,
) -> Result<Option<T>> {
    let span = value.as_ref().map(|v| v.span()).unwrap_or(0..0);
    let Some(name) = sp.take(key, value) else {
        return Ok(None);
    };
    from_name(&name).map(Some).ok_or_else(|| {
        src.error(
            span,
            format!(
                "{key} must be one of {}, got `{}`",
                names.join(", "),
                crate::escape(&name, 40)
            ),
        )
    })
}

/// The `[render]` table, checked.
fn render(src: &Source, render: Spanned<RawRender>) -> Result<RenderSettings> {
    let mut sp = Spans::new(render.span());
    let r = render.into_inner();
    let d = RenderSettings::default();
    let int = |sp: &mut Spans, key: &'static str, v: S<i64>, default: u32| -> Result<u32> {
        let span = v.as_ref().map(|v| v.span());
        match sp.take(key, v) {
            None => Ok(default),
            Some(n) => u32::try_from(n).map_err(|_| {
                let what = if n < 0 {
                    "must be a non-negative integer".to_string()
                } else {
                    use crate::scene::limits::*;
                    let (lo, hi) = match key {
                        "samples" => (1, MAX_SAMPLES),
                        "max_depth" => (0, MAX_DEPTH),
                        "adaptive_depth" => (1, MAX_ADAPTIVE_DEPTH),
                        _ => (1, MAX_DIMENSION),
                    };
                    format!("must be in {lo}..={hi}")
                };
                src.error(span.unwrap_or(0..0), format!("{key} {what}, got {n}"))
            }),
        }
    };
    let accel = named(
        src,
        &mut sp,
        ("accel", r.accel),
        &crate::scene::Accel::NAMES,
        crate::scene::Accel::from_name,
    )?
    .unwrap_or(d.accel);
    let png = named(
        src,
        &mut sp,
        ("png", r.png),
        &crate::image::PngEncoding::NAMES,
        crate::image::PngEncoding::from_name,
    )?
    .unwrap_or(d.png);
    let settings = RenderSettings {
        width: int(&mut sp, "width", r.width, d.width)?,
        height: int(&mut sp, "height", r.height, d.height)?,
        samples: int(&mut sp, "samples", r.samples, d.samples)?,
        max_depth: int(&mut sp, "max_depth", r.max_depth, d.max_depth)?,
        background: sp.take("background", r.background).map_or(d.background, v3),
        ambient: sp.take("ambient", r.ambient).map_or(d.ambient, v3),
        min_weight: sp.take("min_weight", r.min_weight).unwrap_or(d.min_weight),
        adaptive: sp.take("adaptive", r.adaptive).unwrap_or(d.adaptive),
        adaptive_depth: int(
            &mut sp,
            "adaptive_depth",
            r.adaptive_depth,
            d.adaptive_depth,
        )?,
        numerics: d.numerics,
        accel,
        png,
    };
    settings
        .validate()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok(settings)
}

/// For serde's "unknown field `key`" at `span` inside an `[[objects]]` table of a known
/// type, the message that names that type's own keys ([`keys::not_a_key`]).
fn unknown_object_key(text: &str, span: &std::ops::Range<usize>, message: &str) -> Option<String> {
    #[derive(serde::Deserialize)]
    struct Typed {
        #[serde(rename = "type")]
        kind: Option<String>,
    }
    #[derive(serde::Deserialize)]
    struct Loose {
        #[serde(default)]
        objects: Vec<Spanned<Typed>>,
    }
    let key = message.strip_prefix("unknown field `")?.split('`').next()?;
    // Only the error of an object table: serde's list of expected keys is an object's (a
    // light's or a material's has no `vertices`).
    if !message.contains("`vertices`") {
        return None;
    }
    let loose: Loose = toml::from_str(text).ok()?;
    // The last object that starts before the key (a table's span may end at its header).
    let object = loose
        .objects
        .iter()
        .rfind(|o| o.span().start <= span.start)?;
    let kind = object.get_ref().kind.as_deref()?;
    let (_, allowed) = keys::OBJECT_KEYS.iter().find(|(name, _)| *name == kind)?;
    Some(keys::not_a_key(key, kind, allowed))
}

/// A checker's table `{ color = [r, g, b], size = s }` (numbers, integers or floats), or
/// None where it is anything else; the ranges are checked with the material.
fn checker(v: &toml::Value) -> Option<crate::scene::Checker> {
    let t = v.as_table()?;
    if t.len() != 2 {
        return None;
    }
    let number = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
    let c = t.get("color")?.as_array()?;
    let color: Vec<f64> = c.iter().map(number).collect::<Option<_>>()?;
    let [r, g, b] = color[..] else {
        return None;
    };
    let size = number(t.get("size")?)?;
    Some(crate::scene::Checker::new(glam::DVec3::new(r, g, b), size))
}

/// The material types whose names the loader knows, for [`unknown_type`].
const MATERIAL_TYPES: [&str; 3] = ["diffuse", "mirror", "refractive"];

/// The first object or material of `text` (a scene file that failed to load) whose `type` is
/// none the loader knows, where it says so and the message: the reason for keys that are
/// unknown to every known type.
fn unknown_type(text: &str) -> Option<(std::ops::Range<usize>, String)> {
    #[derive(serde::Deserialize)]
    struct Typed {
        #[serde(rename = "type")]
        kind: Option<Spanned<toml::Value>>,
    }
    #[derive(serde::Deserialize)]
    struct Loose {
        #[serde(default)]
        objects: Vec<Typed>,
        #[serde(default)]
        materials: std::collections::BTreeMap<String, Typed>,
    }
    let loose: Loose = toml::from_str(text).ok()?;
    let objects: Vec<&str> = keys::OBJECT_KEYS.iter().map(|(name, _)| *name).collect();
    let unknown = |t: &Typed, known: &[&str]| {
        let kind = t.kind.as_ref()?;
        let name = kind.get_ref().as_str()?;
        (!known.contains(&name)).then(|| (kind.span(), name.to_string()))
    };
    if let Some((span, name)) = loose.objects.iter().find_map(|o| unknown(o, &objects)) {
        return Some((span, keys::unknown_object_type(&name)));
    }
    let (span, name) = loose
        .materials
        .values()
        .find_map(|m| unknown(m, &MATERIAL_TYPES))?;
    Some((
        span,
        format!(
            "unknown material type `{}` (expected {})",
            crate::escape(&name, 40),
            MATERIAL_TYPES.join(", ")
        ),
    ))
}

/// A camera's position, look_at, up and fov as given (their spans taken into `sp`), `base`'s
/// where not: the `[camera]` table over the default camera, a key over the table.
fn camera_fields(sp: &mut Spans, base: &Camera, given: (S<V3>, S<V3>, S<V3>, S<f64>)) -> Camera {
    let (position, look_at, up, fov) = given;
    Camera {
        position: sp.take("position", position).map_or(base.position, v3),
        look_at: sp.take("look_at", look_at).map_or(base.look_at, v3),
        up: sp.take("up", up).map_or(base.up, v3),
        fov: sp.take("fov", fov).unwrap_or(base.fov),
    }
}

/// The `[camera]` table, checked, and its `[[camera.keys]]`, unchecked.
fn camera(src: &Source, camera: Spanned<RawCamera>) -> Result<(Camera, Vec<Spanned<RawKey>>)> {
    let mut sp = Spans::new(camera.span());
    let c = camera.into_inner();
    let given = (c.position, c.look_at, c.up, c.fov);
    let camera = camera_fields(&mut sp, &Camera::default(), given);
    camera
        .basis()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok((camera, c.keys.unwrap_or_default()))
}

/// One `[[lights]]` table, checked.
fn light(src: &Source, l: Spanned<RawLight>) -> Result<Light> {
    let mut sp = Spans::new(l.span());
    let l = l.into_inner();
    let Some(position) = sp.take("position", l.position) else {
        return Err(src.error(sp.table, "a light needs `position`"));
    };
    let d = Light::new(v3(position));
    let light = Light {
        color: sp.take("color", l.color).map_or(d.color, v3),
        intensity: sp.take("intensity", l.intensity).unwrap_or(d.intensity),
        ..d
    };
    light
        .validate()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok(light)
}

/// One `[materials.NAME]` table, checked.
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
    let checker_span = m.checker.as_ref().map(|c| c.span()).unwrap_or(0..0);
    let checker = match sp.take("checker", m.checker) {
        None => None,
        Some(v) => Some(checker(&v).ok_or_else(|| {
            src.error(
                checker_span,
                format!(
                    "material `{}`: checker must be a table {{ color = [r, g, b], size = s }} \
                     (the second colour and the cube size), got {}",
                    crate::escape(name, 40),
                    crate::escape(&v.to_string(), 60)
                ),
            )
        })?),
    };
    let d = Material::new(name, kind);
    let material = Material {
        color: sp.take("color", m.color).map_or(d.color, v3),
        ambient: sp.take("ambient", m.ambient).unwrap_or(d.ambient),
        diffuse: sp.take("diffuse", m.diffuse).unwrap_or(d.diffuse),
        specular: sp.take("specular", m.specular).unwrap_or(d.specular),
        shininess: sp.take("shininess", m.shininess).unwrap_or(d.shininess),
        tint: sp.take("tint", m.tint).map_or(d.tint, v3),
        shadow: sp.take("shadow", m.shadow).unwrap_or(d.shadow),
        checker,
        // Every field spelled out: a new one is a compile error here, not a silent default.
        name: d.name,
        kind: d.kind,
    };
    material
        .validate()
        .map_err(|e| src.error(sp.of(e.key), format!("material `{name}`: {}", e.message)))?;
    Ok(material)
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
