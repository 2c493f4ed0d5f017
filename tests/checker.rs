//! Checker floors and cubes (docs/scene-format.md, "Checker") on both backends: the cube rule
//! at points worked out by hand, the cubes staying where the world has them when the scene
//! moves, the GPU against the CPU, and points on cube faces taking one cube on both (the
//! checker's tie rule, docs/numerics.md, "Ties"). Each image check has its negative control.
//! Checkers the GPU's f32 cannot resolve are refused: tests/f32_limits.rs.

use crate::common;
use common::binary::{agrees, dir, gpu_skipped, stderr, whitted, within, write};

const CHECKER: &str = "[render]\nwidth = 96\nheight = 64\n[camera]\nposition = [0, 1.2, 4]\n\
    [materials.floor]\ncolor = [0.9, 0.9, 0.9]\nchecker = { color = [0.1, 0.1, 0.1], size = 0.5 }\n\
    [materials.m]\ntype = \"mirror\"\n[materials.b]\ncolor = [0.8, 0.3, 0.2]\n\
    checker = { color = [0.2, 0.3, 0.8], size = 0.25 }\n[[objects]]\ntype = \"plane\"\n\
    point = [0, -1, 0]\nnormal = [0, 1, 0]\nmaterial = \"floor\"\n[[objects]]\ntype = \"sphere\"\n\
    center = [-0.6, 0, 0]\nradius = 0.7\nmaterial = \"m\"\n[[objects]]\ntype = \"sphere\"\n\
    center = [0.9, -0.3, 0.5]\nradius = 0.6\nmaterial = \"b\"\n[[lights]]\nposition = [2, 3, 3]\n";

#[test]
fn a_checker_floor_is_the_same_on_both_backends_and_where_the_world_puts_it() {
    let d = dir("checker");
    let scene = write(&d, "chk.toml", CHECKER);
    let s = whitted::Scene::load(&scene).unwrap();
    // The rule at points a test can work out: the floor at y = -1 lies on a cube face and
    // takes the cube below it; x in [0, 0.5) and z in [0, 0.5) with y in [-1.5, -1): cube
    // (0, -3, 0), odd: the second colour.
    let floor = &s.materials[s.material_id("floor").unwrap().0];
    let up = whitted::glam::DVec3::Y;
    let at = |x, z| floor.color_at(whitted::glam::DVec3::new(x, -1.0, z), up);
    assert_eq!(at(0.25, 0.25), whitted::glam::DVec3::splat(0.1));
    assert_eq!(at(0.75, 0.25), whitted::glam::DVec3::splat(0.9));
    assert_eq!(at(-0.25, 0.25), whitted::glam::DVec3::splat(0.9));
    // The CPU moved by 1e5 renders the same pixels (the checker stays in the world).
    let cpu = |s: &whitted::Scene| whitted::cpu::render(s).unwrap().image.to_rgb8();
    let moved = s.translated(whitted::glam::DVec3::splat(1e5));
    let here = cpu(&s);
    assert_eq!(cpu(&moved), here);
    // Negative control: one colour changed changes the image.
    let mut other = s.clone();
    let id = other.material_id("b").unwrap();
    other.materials[id.0].checker.as_mut().unwrap().color.z = 0.2;
    assert_ne!(cpu(&other), here);
    if gpu_skipped("a_checker_floor") {
        return;
    }
    // GPU against CPU: measured 24 of 6144 pixels over 1/255 (0.4%) at 128x96, all on cube
    // edges near the horizon where cubes are smaller than a pixel; none over 0.1.
    let moved = write(&d, "moved.toml", &moved_file());
    for (f, shader) in [(&scene, "auto"), (&moved, "auto"), (&scene, "generic")] {
        let o = within(
            whitted()
                .args(["compare", "--max-over-0-1", "0", "--max-over-1-255", "0.01"])
                .args(["--shader", shader])
                .arg(f),
            120,
        );
        assert!(
            o.status.success(),
            "{} {shader}: {}",
            f.display(),
            stderr(&o)
        );
    }
}

/// CHECKER moved by 1e5 along every axis, as a file.
fn moved_file() -> String {
    CHECKER
        .replace(
            "position = [0, 1.2, 4]",
            "position = [100000, 100001.2, 100004]\nlook_at = [100000, 100000, 100000]",
        )
        .replace("point = [0, -1, 0]", "point = [100000, 99999, 100000]")
        .replace(
            "center = [-0.6, 0, 0]",
            "center = [99999.4, 100000, 100000]",
        )
        .replace(
            "center = [0.9, -0.3, 0.5]",
            "center = [100000.9, 99999.7, 100000.5]",
        )
        .replace(
            "position = [2, 3, 3]",
            "position = [100002, 100003, 100003]",
        )
}

#[test]
fn checker_faces_take_one_cube_on_both_backends() {
    // Item 3: README's balls.toml with adaptive sampling at 1/64, whose corner samples land
    // on cube faces, had 3 pixels over 0.1 and 181 over 1/255: f64 put a sample on a face and
    // f32 just below it. The checker's tie rule (docs/numerics.md, "Ties") gives both one cube.
    let d = dir("three-checker-faces");
    if gpu_skipped("checker_faces_take_one_cube_on_both_backends") {
        return;
    }
    let readme =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let start = readme.find("<!-- file: balls.toml -->\n```toml\n").unwrap();
    let body = &readme[start..];
    let body = &body[body.find("[render]").unwrap()..];
    let balls = &body[..body.find("```").unwrap()];
    assert!(balls.contains("size = 0.5"));
    let adaptive = balls.replace("[render]\n", "[render]\nadaptive = 0.015625\n");
    agrees(&write(&d, "balls.toml", &adaptive));
}
