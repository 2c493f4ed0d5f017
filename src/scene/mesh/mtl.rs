//! MTL material libraries: read (as regular files of bounded size), checked line by line where
//! tobj would panic or say nothing of where, and mapped onto the scene's materials
//! (docs/scene-format.md, "MTL materials").

use std::collections::HashMap;
use std::path::Path;

use glam::DVec3;

use super::MtlLog;
use crate::{Material, MaterialKind};

/// The MTL file an OBJ in `folder` names as `name` (its `mtllib`), if it lies in that folder
/// or below it, links resolved: an OBJ from elsewhere (an uploaded scene) must not make the
/// renderer read, and report on, any file the process can read. WHITTED_MTL_ANYWHERE=1 lifts
/// the rule (docs/command-line.md, "Hostile and unlucky inputs").
pub(super) fn confined(folder: &Path, name: &Path) -> Result<std::path::PathBuf, String> {
    let file = folder.join(name);
    if std::env::var("WHITTED_MTL_ANYWHERE").as_deref() == Ok("1") {
        return Ok(file);
    }
    let shown = crate::escape(&name.to_string_lossy(), 120);
    let outside = || {
        format!(
            "mtllib `{shown}` is outside the OBJ's folder: MTL files are read only from the \
             OBJ's folder and below (set WHITTED_MTL_ANYWHERE=1 to allow others)"
        )
    };
    // An absolute name is judged like any other, by where it leads (round three: one into the
    // OBJ's own folder was refused).
    let base = folder
        .canonicalize()
        .or_else(|_| Path::new(".").canonicalize())
        .map_err(|e| format!("the OBJ's folder: {e}"))?;
    match file.canonicalize() {
        Ok(real) if real.starts_with(&base) => Ok(file),
        Ok(_) => Err(outside()),
        // A file that is not there is refused by the read, which says so; a name that climbs
        // out of the folder is refused here first.
        // An absolute name of a missing file: by where its folder is (the read then says
        // the file is missing).
        Err(_) if name.is_absolute() => match file.parent().map(Path::canonicalize) {
            Some(Ok(dir)) if dir.starts_with(&base) => Ok(file),
            _ => Err(outside()),
        },
        Err(_)
            if name
                .components()
                .any(|c| c == std::path::Component::ParentDir) =>
        {
            Err(outside())
        }
        Err(_) => Ok(file),
    }
}

/// Reads the MTL file at `path` for tobj's material loader, noting in `log` the first error
/// (naming the file), the file, and which materials it defines.
pub(super) fn load(path: &Path, log: &mut MtlLog) -> tobj::MTLLoadResult {
    // An MTL file named again (by a second `mtllib` line) is not read again: its materials
    // are already known (tobj keeps them across its calls).
    if log.files.iter().any(|f| f == path) {
        return Ok((Vec::new(), HashMap::new()));
    }
    log.files.push(path.to_path_buf());
    let parsed = read(path);
    match parsed {
        Ok((materials, map)) => {
            for m in &materials {
                log.source.insert(m.name.clone(), path.to_path_buf());
            }
            Ok((materials, map))
        }
        Err(message) => {
            if log.error.is_none() {
                log.error = Some(format!("MTL file {}: {message}", path.display()));
            }
            // What tobj is told matters not: `log` is checked first.
            Err(tobj::LoadError::OpenFileFailed)
        }
    }
}

/// The materials of one MTL file, or what is wrong with it (not naming it).
fn read(path: &Path) -> Result<(Vec<tobj::Material>, HashMap<String, usize>), String> {
    let bytes = crate::fsio::read_regular(path, crate::fsio::MAX_MTL_BYTES, "MTL file")
        .map_err(super::reason)?;
    let text =
        String::from_utf8(bytes).map_err(|_| "the MTL file is not UTF-8 text".to_string())?;
    // A byte-order mark (some Windows editors write one) is not part of the first line.
    let text = text.strip_prefix('\u{feff}').unwrap_or(&text);
    // Refused before it is parsed if its materials would not fit (each takes far more than
    // its line: tobj's record, its name twice and the maps').
    let materials = text
        .lines()
        .filter(|l| l.split_whitespace().next() == Some("newmtl"))
        .count() as u64;
    crate::memory::check(
        &format!("reading this MTL file of {materials} materials"),
        materials.saturating_mul(crate::memory::MTL_BYTES_PER_MATERIAL) + 4 * text.len() as u64,
    )
    .map_err(|e| e.to_string())?;
    let text = checked(text)?;
    tobj::load_mtl_buf(&mut text.as_bytes()).map_err(|e| format!("malformed MTL: {e}"))
}

/// The MTL text with its colours written out as three numbers, or the first line tobj would
/// misread: tobj panics on a colour of fewer than three numbers, ignores a fourth, and names
/// no line in its errors. A colour of one number is the MTL format's grey (r = g = b).
fn checked(text: &str) -> Result<String, String> {
    let mut out = String::with_capacity(text.len() + 64);
    for (i, line) in text.lines().enumerate() {
        let at = |what: String| format!("line {}: {what}", i + 1);
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("");
        let values: Vec<&str> = words.collect();
        let number = |w: &str| w.parse::<f64>().ok();
        match key {
            "Ka" | "Kd" | "Ks" | "Ke" | "Tf" => {
                if values
                    .first()
                    .is_some_and(|w| *w == "spectral" || *w == "xyz")
                {
                    return Err(at(format!(
                        "`{key} {}` is not supported: give 1 or 3 numbers (linear RGB)",
                        values[0]
                    )));
                }
                if !(values.len() == 1 || values.len() == 3) {
                    return Err(at(format!(
                        "`{key}` needs 1 or 3 numbers, got {}",
                        values.len()
                    )));
                }
                if let Some(k) = values.iter().position(|w| number(w).is_none()) {
                    return Err(at(format!(
                        "`{key}` needs numbers; its value {} is not one",
                        k + 1
                    )));
                }
                let rgb = if values.len() == 1 {
                    [values[0]; 3]
                } else {
                    [values[0], values[1], values[2]]
                };
                out.push_str(&format!("{key} {} {} {}\n", rgb[0], rgb[1], rgb[2]));
                continue;
            }
            "Ns" | "Ni" | "d" if values.len() != 1 || number(values[0]).is_none() => {
                let got = match values.len() {
                    0 => "none".to_string(),
                    1 => "a value that is not a number".to_string(),
                    n => format!("{n} values"),
                };
                return Err(at(format!("`{key}` needs one number, got {got}")));
            }
            "illum" => {
                let model = values.first().and_then(|w| w.parse::<u8>().ok());
                if values.len() != 1 || model.is_none_or(|m| m > 10) {
                    return Err(at(
                        "illum must be an MTL illumination model, a whole number from 0 to 10"
                            .to_string(),
                    ));
                }
            }
            _ => {}
        }
        out.push_str(line);
        out.push('\n');
    }
    Ok(out)
}

/// The scene material of the MTL material `m` (from the MTL file `file`), named as in the MTL
/// file, checked by the rules the scene file's materials obey; an error names the material,
/// its file and the MTL key at fault.
pub(super) fn material(m: &tobj::Material, file: &str) -> Result<Material, String> {
    let name = crate::escape(&m.name, 60);
    let bad = |key: &str, what: String| format!("material `{name}` of {file}, {key}: {what}");
    let illum = m.illumination_model.unwrap_or(2);
    let ks = m.specular.map(DVec3::from_array);
    let kind = kind(m, illum);
    // MTL's own keys (Ka, Kd, Ks, Ns) decide the local term, from the classic defaults.
    let base = Material::classic(&m.name, kind);
    let dissolve = m.dissolve.unwrap_or(1.0);
    if !(0.0..=1.0).contains(&dissolve) {
        return Err(bad(
            "d",
            format!("dissolve must be in [0, 1], got {dissolve}"),
        ));
    }
    let (ambient, diffuse, specular) = local_terms(m, illum, ks, &base);
    let tint = match kind {
        MaterialKind::Mirror => ks.unwrap_or(DVec3::ONE),
        MaterialKind::Refractive { .. } => transmission_filter(m).unwrap_or(DVec3::ONE),
        MaterialKind::Diffuse => DVec3::ONE,
    };
    let material = Material {
        color: m.diffuse.map_or(base.color, DVec3::from_array),
        ambient,
        diffuse,
        specular,
        shininess: m.shininess.unwrap_or(base.shininess),
        tint,
        // A surface that lets light through (d < 1) lets shadow rays through too.
        shadow: base.shadow && dissolve >= 1.0,
        ..base
    };
    material
        .validate()
        .map_err(|e| bad(mtl_key(e.key, kind), e.message))?;
    Ok(material)
}

/// The kind of surface an MTL illumination model (`illum`) names: 3, 5 and 8 reflect, 4, 6,
/// 7 and 9 refract (7 with Fresnel), the rest are diffuse.
fn kind(m: &tobj::Material, illum: u8) -> MaterialKind {
    match illum {
        3 | 5 | 8 => MaterialKind::Mirror,
        4 | 6 | 7 | 9 => MaterialKind::Refractive {
            ior: m.optical_density.unwrap_or(1.5),
            fresnel: illum == 7,
        },
        _ => MaterialKind::Diffuse,
    }
}

/// The material's transmission filter (`Tf`), which tobj keeps as text.
fn transmission_filter(m: &tobj::Material) -> Option<DVec3> {
    let text = m.unknown_param.get("Tf")?;
    let v: Vec<f64> = text
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    // `checked` wrote every Tf as three numbers.
    Some(DVec3::new(
        v.first().copied().unwrap_or(1.0),
        v.get(1).copied().unwrap_or(1.0),
        v.get(2).copied().unwrap_or(1.0),
    ))
}

/// The ambient, diffuse and specular weights of the local term by illumination model, from
/// the MTL's Ka and Ks (`ks`) and the classic defaults (`base`).
fn local_terms(
    m: &tobj::Material,
    illum: u8,
    ks: Option<DVec3>,
    base: &Material,
) -> (f64, f64, f64) {
    let ambient = || {
        m.ambient
            .map_or(base.ambient, |a| largest(DVec3::from_array(a)))
    };
    match illum {
        // "Colour on, ambient off": Kd as it is, lit by nothing.
        0 => (1.0, 0.0, 0.0),
        // "Colour on, ambient on": no highlight.
        1 => (ambient(), 1.0, 0.0),
        _ => (ambient(), 1.0, ks.map_or(0.0, largest)),
    }
}

/// The MTL key that gave a scene material's field (`key`, as the validation names it).
fn mtl_key(key: &'static str, kind: MaterialKind) -> &'static str {
    match key {
        "color" => "Kd",
        "ambient" => "Ka",
        "specular" => "Ks",
        "shininess" => "Ns",
        "ior" => "Ni",
        "tint" if matches!(kind, MaterialKind::Mirror) => "Ks",
        "tint" => "Tf",
        other => other,
    }
}

/// The largest component of an MTL colour, or NaN when one is not finite (so that the
/// material's validation refuses it: `max_element` would skip a NaN).
fn largest(v: DVec3) -> f64 {
    if v.is_finite() {
        v.max_element()
    } else {
        f64::NAN
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parsed(text: &str) -> Result<Material, String> {
        let text = checked(text)?;
        let (m, _) = tobj::load_mtl_buf(&mut text.as_bytes()).map_err(|e| e.to_string())?;
        material(&m[0], "t.mtl")
    }

    #[test]
    fn the_mapping_of_the_readme() {
        let red =
            parsed("newmtl red\nKd 0.8 0.1 0.1\nKa 0.2 0.1 0\nKs 0.5 0.25 0\nNs 50\n").unwrap();
        let want =
            Material::diffuse("red", DVec3::new(0.8, 0.1, 0.1)).with_phong(0.2, 1.0, 0.5, 50.0);
        assert_eq!(red, want);
        let mirror = parsed("newmtl m\nillum 3\nKs 0.9 0.8 0.7\n").unwrap();
        assert_eq!(mirror.kind, MaterialKind::Mirror);
        assert_eq!(
            (mirror.tint, mirror.specular),
            (DVec3::new(0.9, 0.8, 0.7), 0.9)
        );
        let glass = parsed("newmtl g\nillum 7\nNi 1.33\nTf 0.9\n").unwrap();
        assert_eq!(
            glass.kind,
            MaterialKind::Refractive {
                ior: 1.33,
                fresnel: true
            }
        );
        assert_eq!((glass.tint, glass.shadow), (DVec3::splat(0.9), false));
        let plain = parsed("newmtl g\nillum 4\n").unwrap();
        assert_eq!(
            plain.kind,
            MaterialKind::Refractive {
                ior: 1.5,
                fresnel: false
            }
        );
        let flat = parsed("newmtl f\nillum 0\nKd 1 0 0\nKs 1 1 1\n").unwrap();
        assert_eq!((flat.ambient, flat.diffuse, flat.specular), (1.0, 0.0, 0.0));
        let faded = parsed("newmtl f\nd 0.5\n").unwrap();
        assert!(!faded.shadow && faded.kind == MaterialKind::Diffuse);
        // Defaults: the scene format's, except kd = 1.
        let bare = parsed("newmtl b\n").unwrap();
        assert_eq!(
            bare,
            Material::new("b", MaterialKind::Diffuse).with_phong(0.1, 1.0, 0.0, 32.0)
        );
    }

    #[test]
    fn bad_lines_and_values_are_refused_with_where() {
        let e = |t: &str| parsed(t).unwrap_err();
        assert_eq!(
            e("newmtl a\nKd 1 1\n"),
            "line 2: `Kd` needs 1 or 3 numbers, got 2"
        );
        assert_eq!(
            e("newmtl a\nKd 1 x 1\n"),
            "line 2: `Kd` needs numbers; its value 2 is not one"
        );
        // No value of the file is quoted (a file that is not MTL must not be echoed).
        assert!(!e("Kd hunter2-SECRET-TOKEN\n").contains("hunter2"));
        assert!(!e("d /run/postgresql 2775 postgres\n").contains("postgres"));
        assert!(!e("illum root:x:0:0\n").contains("root"));
        assert_eq!(
            e("newmtl a\nNs\n"),
            "line 2: `Ns` needs one number, got none"
        );
        assert_eq!(
            e("newmtl a\nillum 11\n"),
            "line 2: illum must be an MTL illumination model, a whole number from 0 to 10"
        );
        assert_eq!(
            e("newmtl a\nNs -1\n"),
            "material `a` of t.mtl, Ns: shininess must be >= 0, got -1"
        );
        assert_eq!(
            e("newmtl a\nKd nan 1 1\n"),
            "material `a` of t.mtl, Kd: color must hold finite numbers, got [NaN, 1, 1]"
        );
        // A NaN beside finite numbers in Ka or Ks (whose largest component is taken).
        for key in ["Ka", "Ks"] {
            let got = e(&format!("newmtl a\n{key} nan 0.2 0\n"));
            assert!(
                got.starts_with(&format!("material `a` of t.mtl, {key}: ")),
                "{got}"
            );
            assert!(got.contains("NaN"), "{got}");
        }
        assert_eq!(
            e("newmtl a\nillum 6\nNi 0\n"),
            "material `a` of t.mtl, Ni: ior must be > 0, got 0"
        );
        assert_eq!(
            e("newmtl a\nd 2\n"),
            "material `a` of t.mtl, d: dissolve must be in [0, 1], got 2"
        );
    }
}
