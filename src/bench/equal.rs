//! Adaptive sampling at equal error: for each adaptive row, the rays uniform sampling (the
//! samples family, same scene and backend) needs for the same RMSE against the same converged
//! reference, interpolated log-log between the sample counts that bracket it.

use super::Row;

/// One adaptive row against uniform sampling.
#[derive(Clone, Debug, PartialEq)]
pub struct EqualError {
    /// The scene.
    pub scene: String,
    /// "gpu" or "cpu".
    pub backend: &'static str,
    /// The adaptive configuration.
    pub config: String,
    /// Its rays and RMSE.
    pub rays: u64,
    /// RMSE against the converged reference.
    pub rmse: f64,
    /// The rays of uniform sampling at that RMSE: `Exact` interpolated between two sample
    /// counts; `AtLeast` more than the most samples measured (adaptive's error is below all of
    /// them); `AtMost` fewer than 1 sample's (its error is above them all).
    pub uniform: Uniform,
}

/// The rays uniform sampling needs for an error ([`EqualError::uniform`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Uniform {
    /// Interpolated.
    Exact(f64),
    /// More than this (the most samples measured).
    AtLeast(f64),
    /// At most this (1 sample a pixel).
    AtMost(f64),
}

impl EqualError {
    /// Adaptive's rays over uniform's at equal error (below 1: adaptive needs fewer), with
    /// the direction of a bound.
    pub fn words(&self) -> String {
        let (u, how) = match self.uniform {
            Uniform::Exact(u) => (u, ""),
            Uniform::AtLeast(u) => (u, "more than "),
            Uniform::AtMost(u) => (u, "at most "),
        };
        let ratio = self.rays as f64 / u.max(1.0);
        let bound = match self.uniform {
            Uniform::Exact(_) => "",
            Uniform::AtLeast(_) => "at most ",
            Uniform::AtMost(_) => "at least ",
        };
        format!(
            "{} {} {}: {} rays at RMSE {:.6}; uniform needs {how}{u:.0} rays for it: {bound}{ratio:.3} of uniform's rays",
            self.scene, self.backend, self.config, self.rays, self.rmse
        )
    }
}

/// Every adaptive row of `rows` against its scene's and backend's sample counts.
pub fn equal_error(rows: &[Row]) -> Vec<EqualError> {
    let mut out = Vec::new();
    for a in rows.iter().filter(|r| r.family == "adaptive") {
        let mut uniform: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r.family == "samples" && r.scene == a.scene && r.backend == a.backend)
            .map(|r| (r.rays as f64, r.rmse))
            .filter(|(x, e)| *x > 0.0 && *e > 0.0)
            .collect();
        uniform.sort_by(|p, q| p.0.total_cmp(&q.0));
        let Some(u) = at_error(&uniform, a.rmse) else {
            continue;
        };
        out.push(EqualError {
            scene: a.scene.clone(),
            backend: a.backend,
            config: a.config.clone(),
            rays: a.rays,
            rmse: a.rmse,
            uniform: u,
        });
    }
    out
}

/// The rays at error `e` on the curve `points` (rays ascending, error falling), log-log.
fn at_error(points: &[(f64, f64)], e: f64) -> Option<Uniform> {
    let (first, last) = (points.first()?, points.last()?);
    if e >= first.1 {
        return Some(Uniform::AtMost(first.0));
    }
    if e < last.1 {
        return Some(Uniform::AtLeast(last.0));
    }
    for w in points.windows(2) {
        let ((x0, e0), (x1, e1)) = (w[0], w[1]);
        if e <= e0 && e >= e1 {
            if e == e0 {
                return Some(Uniform::Exact(x0));
            }
            if e == e1 {
                return Some(Uniform::Exact(x1));
            }
            let s = (e.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return Some(Uniform::Exact((x0.ln() + s * (x1.ln() - x0.ln())).exp()));
        }
    }
    // Not falling monotonically where e lies: the fewest rays that reach it.
    points
        .iter()
        .find(|p| p.1 <= e)
        .map(|p| Uniform::Exact(p.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_are_interpolated_log_log_and_bounded_outside() {
        // Error halving for each fourfold of rays.
        let curve = [(100.0, 0.08), (400.0, 0.04), (1600.0, 0.02)];
        assert_eq!(at_error(&curve, 0.04), Some(Uniform::Exact(400.0)));
        let Some(Uniform::Exact(x)) = at_error(&curve, 0.04 / 2f64.sqrt()) else {
            panic!("not interpolated");
        };
        assert!((x - 800.0).abs() < 1e-6, "{x}");
        assert_eq!(at_error(&curve, 0.01), Some(Uniform::AtLeast(1600.0)));
        assert_eq!(at_error(&curve, 0.1), Some(Uniform::AtMost(100.0)));
        assert_eq!(at_error(&[], 0.1), None);
    }
}
