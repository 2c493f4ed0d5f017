//! Deterministic sample positions inside a pixel, written so that `shaders/rng.wgsl` computes
//! the same bits: u32 wrapping integer hashes, then a few f32 operations that are exact or
//! correctly rounded (IEEE + and /) on both sides.
//!
//! `samples = 1` is the pixel centre. For n > 1 the positions are Kensler's correlated
//! multi-jittered pattern ("Correlated Multi-Jittered Sampling", Pixar technical memo 13-01):
//! stratified in both axes and in 2D for any n (an m x k grid with m = ceil(sqrt n), of which
//! the first n cells are used), decorrelated between pixels by a hash of the pixel index.

/// The PCG output permutation as a 32-bit hash (Jarzynski & Olano, "Hash Functions for GPU
/// Rendering", JCGT 2020).
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// Kensler's hash-based permutation of `0..l`: element `i` under permutation `p`.
fn permute(i: u32, l: u32, p: u32) -> u32 {
    walk(i, l, p).0
}

/// The iterations of [`permute`]'s cycle walk (the GPU's loop budget charges a bound on it).
#[cfg(test)]
pub(crate) fn permute_walk(i: u32, l: u32, p: u32) -> u32 {
    walk(i, l, p).1
}

/// [`permute`]'s result and the iterations of its walk.
fn walk(mut i: u32, l: u32, p: u32) -> (u32, u32) {
    let mut steps = 0;
    let mut w = l - 1;
    w |= w >> 1;
    w |= w >> 2;
    w |= w >> 4;
    w |= w >> 8;
    w |= w >> 16;
    // Cycle-walking: hash within the next power of two until the result falls below l.
    loop {
        steps += 1;
        i ^= p;
        i = i.wrapping_mul(0xe170_893d);
        i ^= p >> 16;
        i ^= (i & w) >> 4;
        i ^= p >> 8;
        i = i.wrapping_mul(0x0929_eb3f);
        i ^= p >> 23;
        i ^= (i & w) >> 1;
        i = i.wrapping_mul(1 | (p >> 27));
        i = i.wrapping_mul(0x6935_fa69);
        i ^= (i & w) >> 11;
        i = i.wrapping_mul(0x74dc_b303);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0x9e50_1cc3);
        i ^= (i & w) >> 2;
        i = i.wrapping_mul(0xc860_a3df);
        i &= w;
        i ^= i >> 5;
        if i < l {
            break;
        }
    }
    ((i.wrapping_add(p)) % l, steps)
}

/// Kensler's hash to [0, 1). The top 24 bits become the mantissa exactly, so the conversion to
/// f32 involves no rounding on either side (Kensler's original multiplies the full word by a
/// constant, which rounds).
fn rand_unit(mut i: u32, p: u32) -> f32 {
    i ^= p;
    i ^= i >> 17;
    i ^= i >> 10;
    i = i.wrapping_mul(0xb365_34e5);
    i ^= i >> 12;
    i ^= i >> 21;
    i = i.wrapping_mul(0x93fc_4795);
    i ^= 0xdf6e_307f;
    i ^= i >> 17;
    i = i.wrapping_mul(1 | (p >> 18));
    (i >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The grid of the pattern for `n` samples: (columns m, rows k) with m * k >= n.
pub fn grid(n: u32) -> (u32, u32) {
    let m = (n as f64).sqrt().ceil() as u32;
    let m = m.max(1);
    (m, n.div_ceil(m))
}

/// Position of sample `s` (of `n`) inside pixel `pixel` (row-major index y * width + x), as
/// offsets in [0, 1) from the pixel's top-left corner.
///
/// ```
/// use whitted::sample::sample_offset;
/// assert_eq!(sample_offset(7, 0, 1), (0.5, 0.5));
/// let (x, y) = sample_offset(7, 3, 16);
/// assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
/// ```
pub fn sample_offset(pixel: u32, s: u32, n: u32) -> (f32, f32) {
    if n <= 1 {
        return (0.5, 0.5);
    }
    let (m, k) = grid(n);
    let p = pcg_hash(pixel);
    let sx = permute(s % m, m, p.wrapping_mul(0xa511_e9b3));
    let sy = permute(s / m, k, p.wrapping_mul(0x63d8_3595));
    let jx = rand_unit(s, p.wrapping_mul(0xa399_d265));
    let jy = rand_unit(s, p.wrapping_mul(0x711a_d6a5));
    let x = ((s % m) as f32 + (sy as f32 + jx) / k as f32) / m as f32;
    let y = ((s / m) as f32 + (sx as f32 + jy) / m as f32) / k as f32;
    (x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pcg_matches_an_independent_computation() {
        // Computed independently with Python's unbounded integers masked to 32 bits.
        assert_eq!(pcg_hash(0), 129_708_002);
        assert_eq!(pcg_hash(1), 2_831_084_092);
        assert_eq!(pcg_hash(12345), 4_099_845_390);
    }

    #[test]
    fn permute_is_a_permutation() {
        for l in [1, 2, 3, 5, 8, 13, 64] {
            for p in [0, 1, 0xdead_beef] {
                let mut seen: Vec<u32> = (0..l).map(|i| permute(i, l, p)).collect();
                seen.sort();
                assert_eq!(seen, (0..l).collect::<Vec<_>>(), "l={l} p={p}");
            }
        }
    }

    #[test]
    fn samples_are_stratified_in_both_axes() {
        for n in [4u32, 16, 64] {
            let (m, k) = grid(n);
            assert_eq!(m * k, n);
            let pts: Vec<_> = (0..n).map(|s| sample_offset(1234, s, n)).collect();
            // One sample per column of width 1/n and per row of height 1/n (n-rooks).
            let mut cols: Vec<u32> = pts.iter().map(|p| (p.0 * n as f32) as u32).collect();
            let mut rows: Vec<u32> = pts.iter().map(|p| (p.1 * n as f32) as u32).collect();
            cols.sort();
            rows.sort();
            assert_eq!(cols, (0..n).collect::<Vec<_>>());
            assert_eq!(rows, (0..n).collect::<Vec<_>>());
        }
    }
}
