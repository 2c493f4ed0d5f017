//! Unit normals in 32 bits: the octahedral encoding the triangles carry to the GPU.

use glam::DVec3;

/// A unit vector as two 16-bit signed-normalised numbers on the octahedron (Cigolle et al.,
/// "A Survey of Efficient Representations for Independent Unit Vectors", JCGT 2014): at most
/// about 6e-5 radians off, far below 1/255 in any shading term. The shader decodes it with
/// `unpack2x16snorm` (shaders/primitives.wgsl, `decode_normal`).
pub fn encode_normal(n: DVec3) -> u32 {
    let l1 = n.x.abs() + n.y.abs() + n.z.abs();
    if !(l1 > 0.0 && l1.is_finite()) {
        return encode_normal(DVec3::Z);
    }
    let (mut x, mut y) = (n.x / l1, n.y / l1);
    if n.z < 0.0 {
        let sign = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
        (x, y) = ((1.0 - y.abs()) * sign(x), (1.0 - x.abs()) * sign(y));
    }
    let q = |v: f64| ((v.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    q(x) | (q(y) << 16)
}

/// The inverse of [`encode_normal`], as the shader computes it (for tests).
pub fn decode_normal(bits: u32) -> DVec3 {
    let s = |v: u16| (v as i16 as f64 / 32767.0).clamp(-1.0, 1.0);
    let (x, y) = (s(bits as u16), s((bits >> 16) as u16));
    let mut n = DVec3::new(x, y, 1.0 - x.abs() - y.abs());
    let t = (-n.z).max(0.0);
    n.x += if n.x >= 0.0 { -t } else { t };
    n.y += if n.y >= 0.0 { -t } else { t };
    n.normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedral_normals_round_trip_within_1e4() {
        let mut worst: f64 = 0.0;
        for i in 0..2000 {
            // A spiral over the sphere, both hemispheres and the poles.
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / 2000.0;
            let phi = i as f64 * 2.399963;
            let r = (1.0 - z * z).sqrt();
            let n = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            worst = worst.max(decode_normal(encode_normal(n)).angle_between(n));
        }
        for n in [
            DVec3::X,
            DVec3::Y,
            DVec3::Z,
            -DVec3::X,
            -DVec3::Y,
            -DVec3::Z,
        ] {
            worst = worst.max(decode_normal(encode_normal(n)).angle_between(n));
        }
        assert!(worst < 1e-4, "{worst}");
    }
}
