//! Exact ties and concave edges: a ray through the edge where two walls meet hits both at the
//! same distance, and the point it finds lies on both. The tie rule (`whitted::cpu::TIE`: the
//! object listed first wins) makes both backends pick the same wall; the shadow-ray rule
//! (`whitted::cpu::Leaving`) keeps the other wall, met at t ~ 0, from shadowing the point.
//! Measured on the code before them (8e7a691), Cornell box 512x512: 36 (CPU) and 32 (GPU) of
//! the 1,020 diagonal pixels darker than every neighbour, and 64 pixels over 0.1 and 112 over
//! 1/255 between the backends, all on the diagonals. Now 0 and 0; 0 and 0 (held there).

use crate::common;

use common::edges::{darker_than_neighbours, diagonal, unlike_both_walls};
use common::{render_pair, report, scene, with_gpu, write_failure_images};
use glam::DVec3;
use whitted::gpu::ShaderChoice;
use whitted::metrics::difference;
use whitted::{Image, Material, Scene};

/// An edge pixel of a lit wall is at most this far (every channel) from one of its walls.
const WALL_TOLERANCE: f32 = 0.05;
/// Acne is darker than every neighbour by far more than this (an ambient term of 0.075
/// against a lit wall of 0.3 and more).
const ACNE_MARGIN: f64 = 0.02;

fn cornell(size: u32, moved: f64) -> Scene {
    let mut s = Scene::builtin("cornell").unwrap();
    s.render.width = size;
    s.render.height = size;
    s.translated(DVec3::splat(moved))
}

/// How much of the image an edge check may assume.
#[derive(Clone, Copy, PartialEq)]
enum Edges {
    /// Only walls beside the edge pixels: none may be unlike both of its walls, nor darker
    /// than every neighbour.
    WallsOnly,
    /// Other objects cross the edges too (the Cornell box's spheres and their shadows): no
    /// edge pixel darker than every neighbour.
    Crossed,
}

/// Renders `s` on both backends; asserts the edge pixels (`edge`) free of acne on each, and
/// at most `max_over_0_1` pixels over 0.1 and `max_over_1_255` over 1/255 between them.
fn assert_clean_edges(
    gpu: &whitted::GpuRenderer,
    name: &str,
    s: &Scene,
    (edge, kind): (&[(u32, u32)], Edges),
    max_over_0_1: usize,
    max_over_1_255: usize,
) {
    let (cpu, g) = render_pair(gpu, s, ShaderChoice::Auto);
    let d = difference(&cpu.image, &g.image).unwrap();
    report(name, &d);
    for (backend, img) in [("cpu", &cpu.image), ("gpu", &g.image)] {
        let dark = darker_than_neighbours(img, edge, ACNE_MARGIN);
        let unlike = match kind {
            Edges::WallsOnly => unlike_both_walls(img, edge, WALL_TOLERANCE),
            Edges::Crossed => Vec::new(),
        };
        eprintln!(
            "{name} ({backend}): {} edge pixels, {dark} darker than every neighbour, {} unlike \
             both walls",
            edge.len(),
            unlike.len()
        );
        if dark > 0 || !unlike.is_empty() {
            let paths = write_failure_images(&format!("{name}-{backend}"), &cpu.image, img);
            panic!(
                "{name} on the {backend}: {dark} acne pixels, unlike both walls at {:?}; {paths:?}",
                &unlike[..unlike.len().min(8)]
            );
        }
    }
    if d.over_0_1 > max_over_0_1 || d.over_1_255 > max_over_1_255 {
        let paths = write_failure_images(name, &cpu.image, &g.image);
        panic!(
            "{name}: {} px over 0.1 (at most {max_over_0_1}), {} over 1/255 (at most \
             {max_over_1_255}); {paths:?}",
            d.over_0_1, d.over_1_255
        );
    }
}

#[test]
fn cornell_box_edges_have_no_acne_and_both_backends_agree_at_512() {
    with_gpu("cornell_edges", |gpu| {
        let edge = diagonal(512);
        // Issue 14 asked for at most 0.02% over 1/255 (52 of 262,144 pixels) and 2 over 0.1;
        // measured 0 and 0 at the origin and moved by 1e5 with the scene placed relative to
        // the camera; placed at its own origin (rules::origin, issue 24) 1 pixel over 1/255
        // at the origin (largest error 0.0048, a shadow-edge pixel) and 0 over 0.1: held at 2.
        for moved in [0.0, 1e5] {
            let s = cornell(512, moved);
            let name = format!("cornell_512+{moved}");
            assert_clean_edges(gpu, &name, &s, (&edge, Edges::Crossed), 0, 2);
        }
    });
}

#[test]
fn box_corners_through_pixel_centres_at_even_and_odd_sizes() {
    with_gpu("box_corners", |gpu| {
        for (size, moved) in [(64, 0.0), (65, 0.0), (64, 1e5), (65, 1e5)] {
            let mut s = scene("hard/box_corners.toml");
            s.render.width = size;
            s.render.height = size;
            let s = s.translated(DVec3::splat(moved));
            let name = format!("box_corners_{size}+{moved}");
            assert_clean_edges(gpu, &name, &s, (&diagonal(size), Edges::WallsOnly), 0, 0);
        }
    });
}

#[test]
fn an_acute_concave_edge_through_pixel_centres() {
    with_gpu("wedge_60", |gpu| {
        let s = scene("hard/wedge_60.toml");
        let (w, h) = (s.render.width, s.render.height);
        // The centre column, where it shows the wedge (its top and bottom rows show the
        // background past the wedge's ends).
        let column: Vec<(u32, u32)> = (h / 4..h - h / 4).map(|y| (w / 2, y)).collect();
        assert_clean_edges(gpu, "wedge_60", &s, (&column, Edges::WallsOnly), 0, 0);
    });
}

/// The negative control of both acne measures: a clean render of the box with some edge
/// pixels replaced by what acne leaves there (the ambient term only) fails both.
#[test]
fn the_edge_measures_see_ambient_only_pixels() {
    let mut s = scene("hard/box_corners.toml");
    s.render.width = 65;
    s.render.height = 65;
    let clean = whitted::cpu::render(&s).unwrap().image;
    let edge = diagonal(65);
    assert_eq!(darker_than_neighbours(&clean, &edge, ACNE_MARGIN), 0);
    assert!(unlike_both_walls(&clean, &edge, WALL_TOLERANCE).is_empty());
    let mut acne = clean.clone();
    let spoiled = [(10, 10), (20, 44), (50, 50), (44, 20)];
    for &(x, y) in &spoiled {
        // Ambient only: 0.1 x the wall's colour (the tests' scenes have ambient light 1).
        let p = &mut acne.pixels[(y * 65 + x) as usize];
        *p = p.map(|c| 0.1 * c / 0.8);
    }
    assert_eq!(
        darker_than_neighbours(&acne, &edge, ACNE_MARGIN),
        spoiled.len()
    );
    assert_eq!(
        unlike_both_walls(&acne, &edge, WALL_TOLERANCE).len(),
        spoiled.len()
    );
}

/// Two coincident quads of different materials, each split into `k` x `k` quads (a BVH
/// past 64 triangles), listed `first` before the other.
fn coincident(k: u32, first_red: bool) -> Scene {
    let mut s = Scene::new();
    s.render.width = 48;
    s.render.height = 48;
    s.render.max_depth = 0;
    s.render.background = DVec3::ZERO;
    s.camera.position = DVec3::new(0.2, 0.3, 3.0);
    s.camera.look_at = DVec3::ZERO;
    let red = s.add_material(Material::diffuse("red", DVec3::new(1.0, 0.0, 0.0)));
    let green = s.add_material(Material::diffuse("green", DVec3::new(0.0, 1.0, 0.0)));
    let order = if first_red {
        [red, green]
    } else {
        [green, red]
    };
    for (copy, m) in order.into_iter().enumerate() {
        let step = 2.0 / k as f64;
        for i in 0..k {
            for j in 0..k {
                let corner = DVec3::new(-1.0 + i as f64 * step, -1.0 + j as f64 * step, 0.0);
                // Tilted, off the axes, so that rounding differs from pixel to pixel.
                let tilt = |p: DVec3| DVec3::new(p.x, p.y, 0.3 * p.x - 0.17 * p.y);
                let u = tilt(corner + DVec3::X * step) - tilt(corner);
                let v = tilt(corner + DVec3::Y * step) - tilt(corner);
                if copy == 0 {
                    s.add_quad(tilt(corner), u, v, m);
                } else {
                    // The same quad split along its other diagonal: the two copies'
                    // distances round differently, pixel by pixel.
                    s.add_quad(tilt(corner) + u, v, -u, m);
                }
            }
        }
    }
    s.add_light(whitted::Light::new(DVec3::new(0.0, 0.0, 3.0)));
    s
}

/// How many pixels are mostly red and mostly green.
fn red_green(img: &Image) -> (usize, usize) {
    let red = img.pixels.iter().filter(|p| p[0] > 2.0 * p[1]).count();
    let green = img.pixels.iter().filter(|p| p[1] > 2.0 * p[0]).count();
    (red, green)
}

#[test]
fn coincident_surfaces_show_the_object_listed_first_on_every_path() {
    with_gpu("coincident", |gpu| {
        // k = 1: four triangles, a flat loop (and the baked shader); k = 8: 256, a BVH.
        for k in [1, 8] {
            for first_red in [true, false] {
                let s = coincident(k, first_red);
                let cpu = whitted::cpu::render(&s).unwrap().image;
                let (r, g) = red_green(&cpu);
                let (winner, loser) = if first_red { (r, g) } else { (g, r) };
                eprintln!("coincident k={k} first_red={first_red}: cpu red {r} green {g}");
                assert!(
                    winner > 500,
                    "k={k}: the quads cover the image: {r} red, {g} green"
                );
                assert_eq!(
                    loser, 0,
                    "k={k}: the object listed second showed on the CPU"
                );
                for choice in [
                    ShaderChoice::Generic,
                    ShaderChoice::Specialised,
                    ShaderChoice::Baked,
                ] {
                    if k > 1 && choice == ShaderChoice::Baked {
                        continue;
                    }
                    let img = gpu
                        .run(&whitted::Request::new(&s).shader(choice))
                        .map(|r| r.render)
                        .unwrap()
                        .image;
                    let d = difference(&cpu, &img).unwrap();
                    assert_eq!(
                        (d.over_0_1, red_green(&img)),
                        (0, red_green(&cpu)),
                        "k={k} first_red={first_red} {choice:?}"
                    );
                }
            }
        }
    });
}
