//! The built-in parity suite: every scene the parity and hard-case tests hold the GPU to, with
//! its bounds, in one table. `whitted check` with no scene runs it; the tests take each
//! scene's bounds from here (tests/common's `assert_suite`), so nothing is kept twice.
//!
//! The bounds were set from what llvmpipe (LLVM 15.0.6, 256 bits) measured on Mesa 22.3.6
//! and 25.0.7 with wgpu 30; in each entry's words are the measured pixels over 1/255, over 0.1
//! and the largest error. A scene that measured 0 is held at 0 ([`Bounds::EXACT`]).

use super::Bounds;
use crate::scene::Scene;
use crate::{Error, Result};

/// Where a suite scene comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// A built-in scene ([`Scene::builtin`]).
    Builtin(&'static str),
    /// A scene file of tests/scenes (its path there, and its text, embedded in the binary).
    File(&'static str, &'static str),
}

/// One scene of the suite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Entry {
    /// Its name in reports (and in a baseline file).
    pub name: &'static str,
    /// The scene.
    pub source: Source,
    /// A square size the scene is rendered at instead of its own.
    pub size: Option<u32>,
    /// A max_depth instead of the scene's.
    pub max_depth: Option<u32>,
    /// What the comparison may show.
    pub bounds: Bounds,
    /// What it tests, and what was measured.
    pub about: &'static str,
}

impl Entry {
    /// The scene, as the suite renders it.
    pub fn scene(&self) -> Result<Scene> {
        let mut s = match self.source {
            Source::Builtin(name) => Scene::builtin(name)?,
            Source::File(path, text) => Scene::from_toml_str(text, path)?,
        };
        if let Some(n) = self.size {
            s.render.width = n;
            s.render.height = n;
        }
        if let Some(d) = self.max_depth {
            s.render.max_depth = d;
        }
        Ok(s)
    }
}

macro_rules! file {
    ($rel:literal) => {
        Source::File(
            concat!("tests/scenes/", $rel),
            include_str!(concat!("../../tests/scenes/", $rel)),
        )
    };
}

const fn entry(name: &'static str, source: Source, bounds: Bounds, about: &'static str) -> Entry {
    Entry {
        name,
        source,
        size: None,
        max_depth: None,
        bounds,
        about,
    }
}

const fn cornell(
    name: &'static str,
    depth: Option<u32>,
    bounds: Bounds,
    about: &'static str,
) -> Entry {
    Entry {
        name,
        source: Source::Builtin("cornell"),
        size: Some(256),
        max_depth: depth,
        bounds,
        about,
    }
}

/// The Cornell box at 256x256 with max_depth 2 or more [2, 1, 0.335]: one pixel where the
/// glass sphere's silhouette flips, and its neighbour.
const CORNELL_256: Bounds = Bounds::counts(256 * 256, 3, 1, 0.4);

/// Every scene of the suite, in the order it runs.
pub const SUITE: &[Entry] = &[
    cornell(
        "cornell_256",
        None,
        CORNELL_256,
        "the laboratory's box at 256x256 [2, 1, 0.335]: the glass sphere's silhouette flips one pixel",
    ),
    cornell(
        "cornell_depth_0",
        Some(0),
        Bounds::EXACT,
        "the box with no secondary rays [0, 0, 0.00024]",
    ),
    cornell(
        "cornell_depth_1",
        Some(1),
        Bounds::EXACT,
        "the box with one bounce [0, 0, 0.00024]",
    ),
    cornell(
        "cornell_depth_64",
        Some(64),
        CORNELL_256,
        "the box at max_depth 64 [2, 1, 0.335]",
    ),
    entry(
        "mirror_chain",
        file!("parity/mirror_chain.toml"),
        Bounds::counts(96 * 96, 2, 0, 0.05),
        "two facing mirror walls, a chain of reflections to max_depth 8 [1, 0, 0.0256]",
    ),
    entry(
        "glass_in_out",
        file!("parity/glass_in_out.toml"),
        Bounds::EXACT,
        "refraction into and out of spheres and boxes [0, 0, 0]",
    ),
    entry(
        "total_internal",
        file!("parity/total_internal.toml"),
        Bounds::EXACT,
        "total internal reflection [0, 0, 0]",
    ),
    entry(
        "fresnel",
        file!("parity/fresnel.toml"),
        Bounds::counts(96 * 96, 8, 0, 0.05),
        "fresnel ray trees, whose deep weights f32 and f64 sum differently (bounds set when it measured [7, 0, 0.0269]; [0, 0, 0.0019] on Mesa 22.3.6 and 25.0.7 with this version)",
    ),
    entry(
        "triangles_planes",
        file!("parity/triangles_planes.toml"),
        Bounds::EXACT,
        "triangles and planes [0, 0, 0]",
    ),
    entry(
        "supersampled",
        file!("parity/supersampled.toml"),
        Bounds::EXACT,
        "stratified supersampling [0, 0, 0]",
    ),
    entry(
        "camera_inside_glass",
        file!("hard/camera_inside_glass.toml"),
        Bounds::EXACT,
        "the camera at the centre of a glass sphere [0, 0, 0]",
    ),
    entry(
        "ior_one",
        file!("hard/ior_one.toml"),
        Bounds::EXACT,
        "a glass sphere of ior 1, which must vanish [0, 0, 0]",
    ),
    entry(
        "tir_dense",
        Source::Builtin("tir_dense"),
        Bounds::EXACT,
        "total internal reflection in a slab and sphere of ior 2.42, seen steeply [0, 0, 0]",
    ),
    entry(
        "facing_mirrors",
        file!("hard/facing_mirrors.toml"),
        Bounds::EXACT,
        "two facing mirrors at max_depth 32, no lights [0, 0, 0]",
    ),
    entry(
        "closed_box_inside",
        file!("hard/closed_box_inside.toml"),
        Bounds::EXACT,
        "the camera inside a closed box of twelve triangles, looking at a corner [0, 0, 0]",
    ),
    entry(
        "degenerate_triangles",
        file!("hard/degenerate_triangles.toml"),
        Bounds::counts(64 * 64, 3, 3, 0.5),
        "degenerate triangles and needles 1e-7 wide, which f32 and f64 hit differently [3, 3, 0.5]",
    ),
    entry(
        "light_inside_sphere",
        file!("hard/light_inside_sphere.toml"),
        Bounds::EXACT,
        "a point light inside an opaque sphere, over a floor [0, 0, 0]",
    ),
    entry(
        "light_on_surface",
        file!("hard/light_on_surface.toml"),
        Bounds::counts(64 * 64, 0, 0, 0.05),
        "a point light lying exactly on the floor, under a sphere [0, 0, under 1/255]",
    ),
    entry(
        "phong_extremes",
        file!("hard/phong_extremes.toml"),
        Bounds::EXACT,
        "Phong highlights at shininess 0, 1 and 1000, lit from the side [0, 0, 0]",
    ),
    entry(
        "translated_1e5",
        file!("hard/translated_1e5.toml"),
        Bounds::EXACT,
        "the Cornell box moved by (1e5, 1e5, 1e5) [0, 0, 0]",
    ),
    entry(
        "scaled_1e3",
        file!("hard/scaled_1e3.toml"),
        Bounds::EXACT,
        "the box scaled by 1000 [0, 0, 0]",
    ),
    entry(
        "scaled_1e-3",
        file!("hard/scaled_1e-3.toml"),
        Bounds::EXACT,
        "the box scaled by 1/1000 [0, 0, 0]",
    ),
    entry(
        "far_sphere",
        file!("hard/far_sphere.toml"),
        Bounds::EXACT,
        "a unit sphere 1e4 from the camera through a very narrow field of view [0, 0, 0]",
    ),
    entry(
        "grazing_plane",
        Source::Builtin("grazing_plane"),
        Bounds::EXACT,
        "grazing rays and a grazing light on a large plane [0, 0, 0]",
    ),
    entry(
        "contact_shadows",
        file!("hard/contact_shadows.toml"),
        Bounds::EXACT,
        "contact shadows of spheres on a plane and on each other [0, 0, 0]",
    ),
];

/// The suite entry named `name`, or an error listing the names there are.
pub fn entry_named(name: &str) -> Result<&'static Entry> {
    SUITE.iter().find(|e| e.name == name).ok_or_else(|| {
        Error::Invalid(format!(
            "no scene of the built-in suite is named `{}` (its scenes: {})",
            crate::escape(name, 80),
            SUITE.iter().map(|e| e.name).collect::<Vec<_>>().join(", ")
        ))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_suite_scene_loads_and_names_are_unique() {
        assert!(SUITE.len() >= 20);
        for (i, e) in SUITE.iter().enumerate() {
            e.scene().unwrap_or_else(|err| panic!("{}: {err}", e.name));
            assert!(SUITE[..i].iter().all(|o| o.name != e.name), "{}", e.name);
        }
    }
}
