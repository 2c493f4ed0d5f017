//! The parity suite: the bounds a GPU image is held to against the CPU reference, the verdict
//! on one comparison, and (in [`suite`]) the built-in scenes with the bounds the tests hold
//! them to, one table that `whitted check` and the tests both read.
//!
//! A measure that is a share of pixels (`max_over_1_255`, `max_over_0_1`) is compared as a
//! count: at most `floor(share * pixels)` pixels, so a bound set from a count holds exactly.
//! A NaN or Inf pixel on either side fails every check, whatever its bounds.

pub mod suite;

pub use crate::scene::bounds::{Bounds, KEYS, SUITE_RAY_DIFF};

use glam::DVec3;

use crate::metrics::ErrorReport;
use crate::scene::Scene;

/// What one comparison measured: the images' difference and both ray counts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measures {
    /// Every image measure (with the worst pixel).
    pub report: ErrorReport,
    /// The CPU reference's rays.
    pub cpu_rays: u64,
    /// The GPU's rays.
    pub gpu_rays: u64,
}

impl Measures {
    /// The GPU's ray count's distance from the CPU's, as a share of the CPU's (signed).
    pub fn ray_diff(&self) -> f64 {
        (self.gpu_rays as f64 - self.cpu_rays as f64) / self.cpu_rays.max(1) as f64
    }

    /// The value of the measure `key` bounds (the shares of pixels as shares).
    pub fn value(&self, key: &str) -> f64 {
        let d = &self.report.difference;
        let share = |n: usize| n as f64 / d.pixels.max(1) as f64;
        match key {
            "max_abs" => d.max_abs as f64,
            "max_rmse" => d.rmse,
            "min_psnr" => self.report.psnr,
            "max_flip" => self.report.flip_mean as f64,
            "max_over_1_255" => share(d.over_1_255),
            "max_over_0_1" => share(d.over_0_1),
            "max_ray_diff" => self.ray_diff().abs(),
            _ => f64::NAN,
        }
    }

    /// Whether the measure `key` is within `bound`, and how close it comes to it (its share of
    /// the bound: above 1 misses it).
    fn within(&self, key: &str, bound: f64) -> (bool, f64) {
        let d = &self.report.difference;
        let v = self.value(key);
        let allowed = |share: f64| (share * d.pixels as f64 + 1e-9).floor() as usize;
        let ratio = |v: f64, b: f64| {
            if b > 0.0 {
                v / b
            } else if v > 0.0 {
                f64::INFINITY
            } else {
                0.0
            }
        };
        match key {
            "min_psnr" => (
                v >= bound,
                if v.is_infinite() {
                    0.0
                } else {
                    bound / v.max(1e-300)
                },
            ),
            "max_over_1_255" => {
                let n = allowed(bound);
                (d.over_1_255 <= n, ratio(d.over_1_255 as f64, n as f64))
            }
            "max_over_0_1" => {
                let n = allowed(bound);
                (d.over_0_1 <= n, ratio(d.over_0_1 as f64, n as f64))
            }
            _ => (v <= bound, ratio(v, bound)),
        }
    }
}

/// The verdict on one comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct Verdict {
    /// Every bound held and no pixel is NaN or Inf.
    pub pass: bool,
    /// The measure that decided: the first bound missed, or (a pass) the one nearest its
    /// bound; `non_finite` for NaN/Inf pixels; None for a pass with no bound set.
    pub measure: Option<&'static str>,
    /// That measure's value.
    pub value: f64,
    /// Its bound.
    pub bound: f64,
}

impl Verdict {
    /// The verdict in words: `max_over_0_1 0.000488 > 0.000244 (2 pixels, at most 1)`.
    pub fn describe(&self, m: &Measures) -> String {
        let d = &m.report.difference;
        let Some(key) = self.measure else {
            return "no bound set".to_string();
        };
        if key == "non_finite" {
            return format!(
                "NaN/Inf pixels: {} in the CPU's image, {} in the GPU's",
                d.non_finite_a, d.non_finite_b
            );
        }
        let op = match (key == "min_psnr", self.pass) {
            (false, true) => "<=",
            (false, false) => ">",
            (true, true) => ">=",
            (true, false) => "<",
        };
        let counted = |n: usize| {
            let at_most = (self.bound * d.pixels as f64 + 1e-9).floor() as usize;
            format!(" ({n} of {} pixels, at most {at_most})", d.pixels)
        };
        let extra = match key {
            "max_over_1_255" => counted(d.over_1_255),
            "max_over_0_1" => counted(d.over_0_1),
            "max_ray_diff" => format!(" (cpu {} rays, gpu {})", m.cpu_rays, m.gpu_rays),
            _ => String::new(),
        };
        format!(
            "{key} {} {op} {}{extra}",
            figure(self.value),
            figure(self.bound)
        )
    }
}

/// A measure or a bound for a line: six significant digits at most, trailing zeros dropped,
/// an exponent outside 1e-4..1e6.
pub fn figure(v: f64) -> String {
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    if (1e-4..1e6).contains(&v.abs()) {
        let digits = (5 - v.abs().log10().floor() as i32).max(0) as usize;
        let t = format!("{v:.digits$}");
        let t = if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        };
        return t;
    }
    let t = format!("{v:.5e}");
    match t.split_once('e') {
        Some((m, e)) => format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.')),
        None => t,
    }
}

/// Judges `m` against `bounds`: NaN/Inf first, then each bound in [`KEYS`] order.
pub fn judge(bounds: &Bounds, m: &Measures) -> Verdict {
    let d = &m.report.difference;
    if d.non_finite_a > 0 || d.non_finite_b > 0 {
        return Verdict {
            pass: false,
            measure: Some("non_finite"),
            value: (d.non_finite_a + d.non_finite_b) as f64,
            bound: 0.0,
        };
    }
    let mut nearest: Option<(f64, Verdict)> = None;
    for (key, bound) in bounds.entries() {
        let (ok, closeness) = m.within(key, bound);
        let v = Verdict {
            pass: ok,
            measure: Some(key),
            value: m.value(key),
            bound,
        };
        if !ok {
            return v;
        }
        if nearest.as_ref().is_none_or(|(c, _)| closeness > *c) {
            nearest = Some((closeness, v));
        }
    }
    nearest.map(|(_, v)| v).unwrap_or(Verdict {
        pass: true,
        measure: None,
        value: 0.0,
        bound: 0.0,
    })
}

/// The faults the negative control may put into the GPU side's scene, in the order it tries
/// them, each with its description: the first light moved by 2% of the scene's size (across
/// the line from the scene's centre to it), the first object moved by 5% of its own size (a
/// plane by 5% of the scene's, along its normal), the first object's material 5% darker.
/// `whitted check --negative-control` puts in the first whose reference image shows it
/// ([`visible`]).
pub fn faults(scene: &Scene) -> Vec<(Scene, String)> {
    let mut bounds = crate::scene::aabb::Aabb::EMPTY;
    let mut grow = |b: &crate::scene::aabb::Aabb| {
        if b.min.x <= b.max.x {
            bounds.min = bounds.min.min(b.min);
            bounds.max = bounds.max.max(b.max);
        }
    };
    for o in &scene.objects {
        if let Some(b) = o.shape.bounds() {
            grow(&b);
        }
    }
    for i in &scene.instances {
        if let Some(m) = scene.meshes.get(i.mesh.0) {
            grow(&i.bounds(&m.bounds()));
        }
    }
    let cam = crate::scene::aabb::Aabb {
        min: scene.camera.position,
        max: scene.camera.position,
    };
    grow(&cam);
    let size = (bounds.max - bounds.min).length().max(1e-300);
    let centre = (bounds.min + bounds.max) / 2.0;
    let mut out = Vec::new();
    if let Some(light) = scene.lights.first() {
        let v = (light.position - centre).normalize_or_zero();
        let axes = [DVec3::X, DVec3::Y, DVec3::Z];
        let e = axes
            .into_iter()
            .min_by(|a, b| a.dot(v).abs().total_cmp(&b.dot(v).abs()))
            .unwrap_or(DVec3::X);
        let dir = (e - e.dot(v) * v).normalize_or(DVec3::X);
        let mut s = scene.clone();
        s.lights[0].position += dir * (0.02 * size);
        out.push((
            s,
            format!(
                "light 1 moved by {} (2% of the scene's size)",
                figure(0.02 * size)
            ),
        ));
    }
    if let Some(o) = scene.objects.first() {
        // 5% of a triangle's longest edge, of a finite shape's box (a sphere's diameter), or
        // of the scene along an infinite plane's normal.
        let (by, what) = match (o.shape.triangle(), o.shape.bounds(), o.shape.plane()) {
            (Some(v), _, _) => (DVec3::X * (0.05 * longest(v)), "of its size"),
            (None, Some(b), _) => (
                DVec3::X * (0.05 * (b.max - b.min).max_element()),
                "of its size",
            ),
            (None, None, normal) => (
                normal.map_or(DVec3::Y, |(_, n)| n.normalize_or(DVec3::Y)) * (0.05 * size),
                "of the scene's size",
            ),
        };
        let mut s = scene.clone();
        s.objects[0].shape.translate(by);
        out.push((
            s,
            format!("object 1 moved by {} (5% {what})", figure(by.length())),
        ));
        let mut s = scene.clone();
        if let Some(m) = s.materials.get_mut(o.material.0) {
            m.color *= 0.95;
            let what = format!("the material `{}` of object 1 made 5% darker", m.name);
            out.push((s, what));
        }
    }
    out
}

fn longest(v: &[DVec3; 3]) -> f64 {
    (v[0] - v[1])
        .length()
        .max((v[1] - v[2]).length())
        .max((v[2] - v[0]).length())
}

/// Whether a fault shows in the reference: `faulty`'s image has at least 1% of its pixels
/// (and at least 2) more than 1/255 from `clean`'s, so that bounds that let it through are
/// too loose to test anything.
pub fn visible(clean: &crate::Image, faulty: &crate::Image) -> bool {
    crate::metrics::difference(clean, faulty)
        .is_ok_and(|d| d.over_1_255 >= 2 && d.over_1_255 as f64 >= 0.01 * d.pixels as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{Difference, ErrorReport};

    fn measures(pixels: usize, over_1_255: usize, over_0_1: usize, max_abs: f32) -> Measures {
        Measures {
            report: ErrorReport {
                difference: Difference {
                    pixels,
                    max_abs,
                    over_1_255,
                    over_0_1,
                    ..Difference::default()
                },
                psnr: 60.0,
                ..ErrorReport::default()
            },
            cpu_rays: 1000,
            gpu_rays: 1000,
        }
    }

    #[test]
    fn shares_are_judged_as_counts_and_the_first_miss_decides() {
        let b = Bounds::counts(4096, 3, 1, 0.5);
        assert!(judge(&b, &measures(4096, 3, 1, 0.4)).pass);
        let v = judge(&b, &measures(4096, 3, 2, 0.4));
        assert!(!v.pass);
        assert_eq!(v.measure, Some("max_over_0_1"));
        let v = judge(&b, &measures(4096, 4, 2, 0.6));
        assert_eq!(v.measure, Some("max_abs"));
        let mut m = measures(4096, 0, 0, 0.0);
        m.gpu_rays = 1001;
        assert_eq!(judge(&b, &m).measure, Some("max_ray_diff"));
        m.report.difference.non_finite_b = 1;
        assert_eq!(judge(&b, &m).measure, Some("non_finite"));
        assert!(judge(&Bounds::EXACT, &measures(10, 0, 0, 0.0)).pass);
        assert!(!judge(&Bounds::EXACT, &measures(10, 1, 0, 0.01)).pass);
    }

    #[test]
    fn check_keys_refuse_bad_values() {
        let mut b = Bounds::NONE;
        assert!(b.set("max_abs", 0.5).is_ok());
        assert!(b.set("max_abs", -1.0).is_err());
        assert!(b.set("max_abs", f64::NAN).is_err());
        assert!(b.set("max_over_0_1", 2.0).is_err());
        assert!(
            b.set("max_apples", 1.0)
                .unwrap_err()
                .contains("max_ray_diff")
        );
        assert_eq!(b.entries(), vec![("max_abs", 0.5)]);
        assert_eq!(figure(0.000244140625), "0.000244141");
        assert_eq!(figure(3.0), "3");
        assert_eq!(figure(1.0 / 255.0), "0.00392157");
        assert_eq!(figure(2e-7), "2e-7");
    }
}
