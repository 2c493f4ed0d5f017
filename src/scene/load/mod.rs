//! TOML scene loading: parse with spans, apply the defaults of the scene format (README, "Scene
//! format"), validate, and report every error with the file, line and column of the offending
//! text. The tables as TOML gives them are in `raw`, the positions in `source`, the objects in
//! `object`; this file reads the others.

mod object;
mod raw;
mod source;

use std::path::Path;

use toml::Spanned;

use super::{Camera, Light, Material, MaterialKind, RenderSettings, Scene};
use crate::Result;
use raw::{RawCamera, RawLight, RawMaterial, RawRender, RawScene, S, v3};
use source::{Source, Spans, misplaced_hint};

pub(super) fn parse(text: &str, origin: &str, base_dir: Option<&Path>) -> Result<Scene> {
    let src = Source { text, origin };
    let raw: RawScene = toml::from_str(text).map_err(|e| {
        let span = e.span().unwrap_or(0..0);
        src.error(span, misplaced_hint(e.message().trim_end()))
    })?;
    let mut scene = Scene::new();
    if let Some(r) = raw.render {
        scene.render = render(&src, r)?;
    }
    let Some(c) = raw.camera else {
        return Err(src.error(0..0, "missing [camera] table"));
    };
    scene.camera = camera(&src, c)?;
    for (name, m) in raw.materials {
        let material = material(&src, name.get_ref(), m)?;
        scene.materials.push(material);
    }
    let own = scene.materials.len();
    for (name, m) in raw.meshes {
        object::mesh_def(&src, &mut scene, own, name.get_ref(), m, base_dir)?;
    }
    let mesh_bounds: Vec<crate::bvh::Aabb> = scene.meshes.iter().map(|m| m.bounds()).collect();
    for o in raw.objects {
        object::object(&src, &mut scene, own, o, base_dir, &mesh_bounds)?;
    }
    for l in raw.lights {
        let light = light(&src, l)?;
        scene.lights.push(light);
    }
    Ok(scene)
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
                        _ => (1, MAX_DIMENSION),
                    };
                    format!("must be in {lo}..={hi}")
                };
                src.error(span.unwrap_or(0..0), format!("{key} {what}, got {n}"))
            }),
        }
    };
    let accel_span = r.accel.as_ref().map(|v| v.span());
    let accel = match sp.take("accel", r.accel) {
        None => d.accel,
        Some(name) => crate::scene::Accel::from_name(&name).ok_or_else(|| {
            src.error(
                accel_span.unwrap_or(0..0),
                format!(
                    "accel must be one of {}, got `{}`",
                    crate::scene::Accel::NAMES.join(", "),
                    crate::escape(&name, 40)
                ),
            )
        })?,
    };
    let settings = RenderSettings {
        width: int(&mut sp, "width", r.width, d.width)?,
        height: int(&mut sp, "height", r.height, d.height)?,
        samples: int(&mut sp, "samples", r.samples, d.samples)?,
        max_depth: int(&mut sp, "max_depth", r.max_depth, d.max_depth)?,
        background: sp.take("background", r.background).map_or(d.background, v3),
        ambient: sp.take("ambient", r.ambient).map_or(d.ambient, v3),
        min_weight: sp.take("min_weight", r.min_weight).unwrap_or(d.min_weight),
        numerics: d.numerics,
        accel,
    };
    settings
        .validate()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok(settings)
}

/// The `[camera]` table, checked.
fn camera(src: &Source, camera: Spanned<RawCamera>) -> Result<Camera> {
    let mut sp = Spans::new(camera.span());
    let c = camera.into_inner();
    let d = Camera::default();
    let camera = Camera {
        position: sp.take("position", c.position).map_or(d.position, v3),
        look_at: sp.take("look_at", c.look_at).map_or(d.look_at, v3),
        up: sp.take("up", c.up).map_or(d.up, v3),
        fov: sp.take("fov", c.fov).unwrap_or(d.fov),
    };
    camera
        .basis()
        .map_err(|e| src.error(sp.of(e.key), e.message))?;
    Ok(camera)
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
    let d = Material::new(name, kind);
    let material = Material {
        color: sp.take("color", m.color).map_or(d.color, v3),
        ambient: sp.take("ambient", m.ambient).unwrap_or(d.ambient),
        diffuse: sp.take("diffuse", m.diffuse).unwrap_or(d.diffuse),
        specular: sp.take("specular", m.specular).unwrap_or(d.specular),
        shininess: sp.take("shininess", m.shininess).unwrap_or(d.shininess),
        tint: sp.take("tint", m.tint).map_or(d.tint, v3),
        shadow: sp.take("shadow", m.shadow).unwrap_or(d.shadow),
        ..d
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
