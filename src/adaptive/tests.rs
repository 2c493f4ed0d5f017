//! The rule on made-up images: a sample is a function of the image point, traced through a
//! [`Trace`] that records every point it was asked for.

use super::*;
use std::collections::HashSet;

/// Renders `region` of an image whose colour at (x, y) is `f`, returning the outcome and
/// every point traced (as image points, in order).
fn run(
    rule: Rule,
    region: crate::Region,
    f: impl Fn(f64, f64) -> f32,
) -> (crate::Image, Outcome, Vec<(f32, f32)>) {
    let mut traced = Vec::new();
    let mut trace = |points: Points, side: u32| {
        Ok((0..points.len())
            .map(|i| {
                let (x, y) = points.at(i, side);
                traced.push((x, y));
                Sample {
                    color: [f(x as f64, y as f64); 3],
                    rays: 1,
                }
            })
            .collect())
    };
    let (image, o) = render(rule, region, &mut trace, &|_, _| {}).unwrap();
    (image, o, traced)
}

const RULE: Rule = Rule {
    threshold: 1.0 / 64.0,
    depth: 2,
};

#[test]
fn a_flat_image_takes_only_the_corner_samples() {
    let region = crate::Region::full(5, 3);
    let (image, o, traced) = run(RULE, region, |_, _| 0.5);
    assert_eq!(o.samples, 6 * 4);
    assert_eq!(traced.len(), 24);
    assert_eq!(o.split_pixels(), 0);
    assert!(image.pixels.iter().all(|p| *p == [0.5; 3]));
    // Every ray owned by one pixel: they add up.
    assert_eq!(o.pixel_rays.iter().sum::<u64>(), 24);
    assert_eq!(o.rays, 24);
}

#[test]
fn an_edge_is_split_to_the_depth_and_each_point_traced_once() {
    // A vertical edge at x = 2.3: white to its left.
    let edge = |x: f64, _: f64| if x < 2.3 { 1.0 } else { 0.0 };
    let region = crate::Region::full(5, 2);
    let (image, o, traced) = run(RULE, region, edge);
    let unique: HashSet<(u32, u32)> = traced
        .iter()
        .map(|(x, y)| (x.to_bits(), y.to_bits()))
        .collect();
    assert_eq!(unique.len(), traced.len(), "a point traced twice");
    assert_eq!(o.samples as usize, traced.len());
    // Only column 2 straddles the edge; its quarter squares at x 2.25..2.5 split again.
    for j in 0..2 {
        for i in 0..5 {
            let m = o.masks[(j * 5 + i) as usize];
            assert_eq!(m != 0, i == 2, "pixel ({i}, {j}) mask {m:b}");
        }
    }
    // Level 0, and of level 1 the two left quadrants (whose right corners at x = 2.5 are
    // black, the left ones white).
    let m = o.masks[2];
    assert_eq!(m, mask_bit(0, 0, 0) | mask_bit(1, 0, 0) | mask_bit(1, 0, 1));
    // Coverage: leaves of width 1/4 at x 2.0..2.25 (white), 2.25..2.5 (mean of corners
    // 1 and 0: 0.5); the right half black: 0.25 + 0.125.
    assert_eq!(image.get(2, 0), [0.375; 3]);
    assert_eq!(image.get(1, 0), [1.0; 3]);
    assert_eq!(image.get(3, 1), [0.0; 3]);
}

#[test]
fn the_threshold_is_strict_in_eight_bit_steps() {
    let rule = Rule {
        threshold: 2.0 / 255.0,
        depth: 1,
    };
    let two = [[0.0; 3], [0.0; 3], [0.0; 3], [2.0 / 255.0; 3]];
    assert!(
        !rule.differ(&two),
        "a difference of exactly T does not split"
    );
    let three = [[0.0; 3], [0.0; 3], [0.0; 3], [3.0 / 255.0; 3]];
    assert!(rule.differ(&three));
    // Values that round to the same codes do not split, whatever their difference.
    let near = [
        [0.5 / 255.0 + 1e-4; 3],
        [0.0; 3],
        [0.0; 3],
        [1.4 / 255.0; 3],
    ];
    assert!(!rule.differ(&near));
    // Any one channel splits.
    let red = [[1.0, 0.0, 0.0], [0.0; 3], [0.0; 3], [0.0; 3]];
    assert!(rule.differ(&red));
    // Past 1 and below 0 the codes saturate.
    let bright = [[2.0; 3], [1.0; 3], [1.0; 3], [5.0; 3]];
    assert!(!rule.differ(&bright));
    assert_eq!((code(-1.0), code(f32::NAN), code(0.5)), (0, 0, 128));
}

#[test]
fn a_region_is_its_part_of_the_full_render_bit_for_bit() {
    let f = |x: f64, y: f64| ((x * 0.7).sin() * (y * 1.3).cos()).abs() as f32;
    let rule = Rule {
        threshold: 1.0 / 255.0,
        depth: 3,
    };
    let (full_image, full, _) = run(rule, crate::Region::full(9, 7), f);
    let region = crate::Region {
        x: 3,
        y: 2,
        width: 4,
        height: 3,
    };
    let (part_image, part, _) = run(rule, region, f);
    assert!(full.split_pixels() > 0);
    for j in 0..3 {
        for i in 0..4 {
            let (fi, pi) = (((j + 2) * 9 + i + 3) as usize, (j * 4 + i) as usize);
            assert_eq!(full.masks[fi], part.masks[pi], "({i}, {j})");
            let (a, b) = (full_image.pixels[fi], part_image.pixels[pi]);
            assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits), "({i}, {j})");
        }
    }
}

#[test]
fn decisions_that_differ_are_counted() {
    let f = |x: f64, y: f64| (0.3 * x + 0.1 * y).fract() as f32;
    let region = crate::Region::full(8, 8);
    let (_, a, _) = run(RULE, region, f);
    let (_, b, _) = run(RULE, region, f);
    assert_eq!(a.split_differently(&b), 0);
    let coarse = Rule {
        threshold: 0.25,
        ..RULE
    };
    let (_, c, _) = run(coarse, region, f);
    assert!(
        a.split_differently(&c) > 0,
        "a coarser threshold splits less"
    );
}

#[test]
fn mask_bits_are_distinct_up_to_depth_four() {
    let mut seen: Mask = 0;
    for level in 0..4 {
        for b in 0..(1 << level) {
            for a in 0..(1 << level) {
                let bit = mask_bit(level, a, b);
                assert_eq!(bit.count_ones(), 1);
                assert_eq!(seen & bit, 0, "level {level} ({a}, {b})");
                seen |= bit;
            }
        }
    }
    assert_eq!(seen.count_ones(), 85);
}

#[test]
fn codes_round_exactly_as_f64_round_does() {
    let exact = |c: f32| (c.clamp(0.0, 1.0) as f64 * 255.0).round() as u8;
    // Every step's boundary, (k + 1/2) / 255, and the f32 values a few units either side.
    for k in 0..255u32 {
        let b = ((k as f64 + 0.5) / 255.0) as f32;
        for d in -4i32..=4 {
            let c = f32::from_bits((b.to_bits() as i32 + d) as u32);
            assert_eq!(code(c), exact(c), "{c:e}");
        }
    }
    // And a sweep of the whole range.
    for i in 0..=1_000_000u32 {
        let c = i as f32 / 1e6;
        assert_eq!(code(c), exact(c), "{c:e}");
    }
}
