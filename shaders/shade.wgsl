// The Phong highlight, reflection, and refraction by Snell's law with the exact Fresnel
// reflectance: the same rules as src/tracer/mod.rs (the lights are shade_lights and close_light
// in hit.wgsl).

// max(0, x)^n with 0^0 = 1; pow is exp2(n log2 x), which is wrong or NaN at x = 0.
fn phong(x: f32, n: f32) -> f32 {
    if n == 0.0 {
        return 1.0;
    }
    if x <= 0.0 {
        return 0.0;
    }
    return pow(x, n);
}

fn reflect_dir(d: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    return d - 2.0 * dot(n, d) * n;
}

struct Refraction {
    dir: vec3<f32>,
    fresnel: f32,
    // false under total internal reflection (or a degenerate direction)
    ok: bool,
}

// `n` faces the incoming medium of index n1. 1 - cos^2 is clamped at 0, total internal
// reflection is detected before the square root, and a zero vector is never normalised.
fn refract_dir(d: vec3<f32>, n: vec3<f32>, n1: f32, n2: f32) -> Refraction {
    let eta = n1 / n2;
    let cos_i = clamp(-dot(n, d), 0.0, 1.0);
    let sin2_i = max(1.0 - cos_i * cos_i, 0.0);
    let sin2_t = eta * eta * sin2_i;
    if sin2_t >= 1.0 {
        return Refraction(vec3<f32>(0.0), 1.0, false);
    }
    let cos_t = sqrt(1.0 - sin2_t);
    let t = eta * d + (eta * cos_i - cos_t) * n;
    let len = length(t);
    if !(len > 0.0 && len < T_INF) {
        return Refraction(vec3<f32>(0.0), 1.0, false);
    }
    let rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    let rp = (n1 * cos_t - n2 * cos_i) / (n1 * cos_t + n2 * cos_i);
    var f = 0.5 * (rs * rs + rp * rp);
    // NaN (0 / 0 at grazing incidence) counts as full reflection, as on the CPU.
    f = select(1.0, clamp(f, 0.0, 1.0), f == f && f < T_INF);
    return Refraction(t / len, f, true);
}
