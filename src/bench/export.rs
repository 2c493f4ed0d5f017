//! `whitted bench --meshes --export`: a scene of triangles written out for another renderer
//! (tests/peers/mitsuba_whitted.py) to render the same scene.

use glam::DVec3;

use crate::Result;
use crate::Scene;

/// Writes a scene of triangles into `dir` for another renderer: one OBJ file per material
/// (`m<i>.obj`, world coordinates) and `scene.json` with the camera, the render settings, the
/// lights and each material's parameters, for tests/peers/mitsuba_whitted.py.
pub fn export(s: &Scene, dir: &std::path::Path) -> Result<()> {
    use std::fmt::Write;
    let io = |e: std::io::Error| crate::Error::Io {
        path: dir.display().to_string(),
        source: e,
    };
    if !s.instances.is_empty() {
        return Err(crate::Error::Invalid(
            "a scene with instances cannot be exported (only scenes of triangles)".into(),
        ));
    }
    std::fs::create_dir_all(dir).map_err(io)?;
    let mut objs = vec![String::new(); s.materials.len()];
    let mut counts = vec![0usize; s.materials.len()];
    for o in &s.objects {
        let Some(vertices) = o.shape.triangle() else {
            return Err(crate::Error::Invalid(
                "only scenes of triangles can be exported".into(),
            ));
        };
        let (obj, n) = (&mut objs[o.material.0], &mut counts[o.material.0]);
        for v in vertices {
            let _ = writeln!(obj, "v {} {} {}", v.x, v.y, v.z);
        }
        let _ = writeln!(obj, "f {} {} {}", 3 * *n + 1, 3 * *n + 2, 3 * *n + 3);
        *n += 1;
    }
    let v = |d: DVec3| format!("[{}, {}, {}]", d.x, d.y, d.z);
    let mut materials = Vec::new();
    for (i, m) in s.materials.iter().enumerate() {
        if counts[i] == 0 {
            continue;
        }
        crate::fsio::write_atomically(&dir.join(format!("m{i}.obj")), objs[i].as_bytes())?;
        let (kind, ior, fresnel) = match m.kind {
            crate::MaterialKind::Diffuse => ("diffuse", 1.0, false),
            crate::MaterialKind::Mirror => ("mirror", 1.0, false),
            crate::MaterialKind::Refractive { ior, fresnel } => ("refractive", ior, fresnel),
        };
        materials.push(format!(
            "{{\"file\": \"m{i}.obj\", \"kind\": \"{kind}\", \"color\": {}, \"ambient\": {}, \"diffuse\": {}, \"specular\": {}, \"shininess\": {}, \"tint\": {}, \"ior\": {ior}, \"fresnel\": {fresnel}, \"shadow\": {}}}",
            v(m.color),
            m.ambient,
            m.diffuse,
            m.specular,
            m.shininess,
            v(m.tint),
            m.shadow
        ));
    }
    let lights: Vec<String> = s
        .lights
        .iter()
        .map(|l| {
            format!(
                "{{\"position\": {}, \"radiance\": {}}}",
                v(l.position),
                v(l.radiance())
            )
        })
        .collect();
    let (c, r) = (&s.camera, &s.render);
    let json = format!(
        "{{\"width\": {}, \"height\": {}, \"samples\": {}, \"max_depth\": {}, \"min_weight\": {}, \"ambient\": {}, \"background\": {},\n \"camera\": {{\"position\": {}, \"look_at\": {}, \"up\": {}, \"fov\": {}}},\n \"lights\": [{}],\n \"materials\": [\n  {}\n ]}}\n",
        r.width,
        r.height,
        r.samples,
        r.max_depth,
        r.min_weight,
        v(r.ambient),
        v(r.background),
        v(c.position),
        v(c.look_at),
        v(c.up),
        c.fov,
        lights.join(", "),
        materials.join(",\n  ")
    );
    crate::fsio::write_atomically(&dir.join("scene.json"), json.as_bytes())
}
