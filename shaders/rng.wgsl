// Sample positions inside a pixel: the same integer hashes and exactly rounded f32 steps as
// src/sample.rs, so that CPU and GPU trace the same rays bit for bit.

fn pcg_hash(v: u32) -> u32 {
    let state = v * 747796405u + 2891336453u;
    let word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

fn cmj_permute(i_in: u32, l: u32, p: u32) -> u32 {
    var w = l - 1u;
    w |= w >> 1u;
    w |= w >> 2u;
    w |= w >> 4u;
    w |= w >> 8u;
    w |= w >> 16u;
    var i = i_in;
    loop {
        i ^= p;
        i *= 0xe170893du;
        i ^= p >> 16u;
        i ^= (i & w) >> 4u;
        i ^= p >> 8u;
        i *= 0x0929eb3fu;
        i ^= p >> 23u;
        i ^= (i & w) >> 1u;
        i *= 1u | (p >> 27u);
        i *= 0x6935fa69u;
        i ^= (i & w) >> 11u;
        i *= 0x74dcb303u;
        i ^= (i & w) >> 2u;
        i *= 0x9e501cc3u;
        i ^= (i & w) >> 2u;
        i *= 0xc860a3dfu;
        i &= w;
        i ^= i >> 5u;
        if i < l {
            break;
        }
    }
    return (i + p) % l;
}

fn cmj_rand(i_in: u32, p: u32) -> f32 {
    var i = i_in;
    i ^= p;
    i ^= i >> 17u;
    i ^= i >> 10u;
    i *= 0xb36534e5u;
    i ^= i >> 12u;
    i ^= i >> 21u;
    i *= 0x93fc4795u;
    i ^= 0xdf6e307fu;
    i ^= i >> 17u;
    i *= 1u | (p >> 18u);
    // 24 bits: exact in f32, so no conversion rounding can differ between CPU and GPU.
    return f32(i >> 8u) * (1.0 / 16777216.0);
}

// Columns m = ceil(sqrt(n)) and rows k = ceil(n / m), computed in integers so that no
// floating-point sqrt can round differently from the host's.
fn cmj_grid(n: u32) -> vec2<u32> {
    var m = u32(sqrt(f32(n)));
    loop {
        if m * m >= n {
            break;
        }
        m += 1u;
    }
    loop {
        if m <= 1u || (m - 1u) * (m - 1u) < n {
            break;
        }
        m -= 1u;
    }
    m = max(m, 1u);
    return vec2<u32>(m, (n + m - 1u) / m);
}

// The most iterations cmj_permute's loop can take for a length l: it walks a cycle of a
// permutation of [0, w], w + 1 the next power of two >= l, until it lands below l, meeting each
// of the w + 1 - l values beyond l at most once. The trace entry point charges this bound to
// its loop budget before it computes a sample position.
fn permute_bound(l: u32) -> u32 {
    var w = max(l, 1u) - 1u;
    w |= w >> 1u;
    w |= w >> 2u;
    w |= w >> 4u;
    w |= w >> 8u;
    w |= w >> 16u;
    return w + 2u - max(l, 1u);
}

// Offset of sample s of n inside pixel `pixel` (row-major index), in [0, 1)^2; g is
// cmj_grid(n), computed once by the caller (its loops stay out of the caller's loops).
fn sample_offset(pixel: u32, s: u32, n: u32, g: vec2<u32>) -> vec2<f32> {
    if n <= 1u {
        return vec2<f32>(0.5, 0.5);
    }
    let m = g.x;
    let k = g.y;
    let p = pcg_hash(pixel);
    let sx = cmj_permute(s % m, m, p * 0xa511e9b3u);
    let sy = cmj_permute(s / m, k, p * 0x63d83595u);
    let jx = cmj_rand(s, p * 0xa399d265u);
    let jy = cmj_rand(s, p * 0x711ad6a5u);
    let x = (f32(s % m) + (f32(sy) + jx) / f32(k)) / f32(m);
    let y = (f32(s / m) + (f32(sx) + jy) / f32(m)) / f32(k);
    return vec2<f32>(x, y);
}
