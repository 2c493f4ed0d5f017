//! The scenes compiled into the crate (src/scenes/), and how a name on the command line
//! picks a built-in scene or a file.

use super::{Scene, load};
use crate::{Error, Result};

/// Names accepted by [`Scene::builtin`]: the laboratory's Cornell box, and two hard scenes
/// (derived from it, beside it in src/scenes/) that `whitted bench` measures by default.
pub const BUILTIN_NAMES: &[&str] = &["cornell", "tir_dense", "grazing_plane"];

const CORNELL_TOML: &str = include_str!("../scenes/cornell.toml");
const TIR_DENSE_TOML: &str = include_str!("../scenes/tir_dense.toml");
const GRAZING_PLANE_TOML: &str = include_str!("../scenes/grazing_plane.toml");

impl Scene {
    /// A scene compiled into the crate, by name (see [`BUILTIN_NAMES`]).
    ///
    /// ```
    /// let cornell = whitted::Scene::builtin("cornell").unwrap();
    /// assert_eq!(cornell.object_count(), 12); // five quads of two triangles, two spheres
    /// ```
    pub fn builtin(name: &str) -> Result<Scene> {
        match name {
            "cornell" => load::parse(CORNELL_TOML, "builtin:cornell", None),
            "tir_dense" => load::parse(TIR_DENSE_TOML, "builtin:tir_dense", None),
            "grazing_plane" => load::parse(GRAZING_PLANE_TOML, "builtin:grazing_plane", None),
            _ => Err(Error::UnknownBuiltin(name.to_string())),
        }
    }

    /// Loads `spec` as a built-in scene if it is one of [`BUILTIN_NAMES`], otherwise as a file:
    /// a built-in name always means the built-in, so that a file or folder of that name in the
    /// working directory cannot take its place (write `./cornell` to load such a file).
    pub fn open(spec: &str) -> Result<Scene> {
        if BUILTIN_NAMES.contains(&spec) {
            return Scene::builtin(spec);
        }
        let path = std::path::Path::new(spec);
        // A link counts as a file even when what it names is missing (the load then says so).
        let there = path.exists() || std::fs::symlink_metadata(path).is_ok();
        if there || spec.ends_with(".toml") || spec.contains(std::path::MAIN_SEPARATOR) {
            Scene::load(path)
        } else {
            Scene::builtin(spec)
        }
    }
}
