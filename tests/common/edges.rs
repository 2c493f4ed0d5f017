//! Where two walls meet: the pixels whose centres lie exactly on a box's corner edges (the
//! image diagonals, for a square image and a camera on the box's axis), and the two measures
//! of acne there: pixels darker than every neighbour, and pixels unlike both of their walls.

use whitted::Image;

/// The pixels of a square `n` x `n` image on its two diagonals, the border left out (a pixel
/// there has no neighbour on one side). For a symmetric camera on the axis of a box these are
/// the pixels whose centres lie on the box's four corner edges (where they are inside the box).
pub fn diagonal(n: u32) -> Vec<(u32, u32)> {
    let mut px: Vec<(u32, u32)> = (1..n.saturating_sub(1))
        .flat_map(|i| [(i, i), (n - 1 - i, i)])
        .collect();
    px.sort_unstable();
    px.dedup();
    px
}

fn luminance(img: &Image, x: u32, y: u32) -> f64 {
    let [r, g, b] = img.pixels[(y * img.width + x) as usize];
    (r as f64 + g as f64 + b as f64) / 3.0
}

/// Of `pixels`, those darker than each of their eight neighbours by more than `margin` (in
/// mean channel value): the measure of acne, a shadow ray blocked at t ~ 0 by the
/// other wall leaves the point its ambient term only, far below every neighbour.
pub fn darker_than_neighbours(img: &Image, pixels: &[(u32, u32)], margin: f64) -> usize {
    pixels
        .iter()
        .filter(|&&(x, y)| {
            let c = luminance(img, x, y);
            (-1i32..=1)
                .flat_map(|dy| (-1i32..=1).map(move |dx| (dx, dy)))
                .filter(|&d| d != (0, 0))
                .all(|(dx, dy)| {
                    let (nx, ny) = (x as i32 + dx, y as i32 + dy);
                    luminance(img, nx as u32, ny as u32) > c + margin
                })
        })
        .count()
}

/// Of the pixels on the main diagonal (x = y) and the anti-diagonal, those unlike both of the
/// walls beside them: every channel more than `tolerance` away from the neighbour on one side
/// of the diagonal and from the one on the other side (x +- 1). A point on an edge lies on
/// both walls; shaded correctly it looks like one of them.
pub fn unlike_both_walls(img: &Image, pixels: &[(u32, u32)], tolerance: f32) -> Vec<(u32, u32)> {
    let px = |x: u32, y: u32| img.pixels[(y * img.width + x) as usize];
    let close = |a: [f32; 3], b: [f32; 3]| (0..3).all(|i| (a[i] - b[i]).abs() <= tolerance);
    pixels
        .iter()
        .copied()
        .filter(|&(x, y)| {
            let c = px(x, y);
            !close(c, px(x - 1, y)) && !close(c, px(x + 1, y))
        })
        .collect()
}
