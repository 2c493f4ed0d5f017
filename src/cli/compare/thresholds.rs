//! `compare`'s thresholds: the measures against the bounds given, a line for each missed.

use super::{CompareArgs, ray_difference};
use crate::cli::number;
use whitted::RenderStats;
use whitted::metrics::ErrorReport;

/// `--max-ray-diff`'s default.
const MAX_RAY_DIFF: f64 = 0.001;

/// Checks the measures against the thresholds given, and the ray counts of renders (`stats`)
/// against `--max-ray-diff`, with a line on stderr for each one missed. True when one was.
pub(super) fn missed_thresholds(
    args: &CompareArgs,
    rep: &ErrorReport,
    stats: Option<&[RenderStats; 2]>,
) -> bool {
    let d = &rep.difference;
    let over = |n: usize| n as f64 / d.pixels.max(1) as f64;
    let checks = [
        ("max abs error", d.max_abs as f64, args.max_abs, false),
        ("RMSE", d.rmse, args.max_rmse, false),
        ("PSNR", rep.psnr, args.min_psnr, true),
        ("mean FLIP", rep.flip_mean as f64, args.max_flip, false),
        (
            "share over 1/255",
            over(d.over_1_255),
            args.max_over_1_255,
            false,
        ),
        ("share over 0.1", over(d.over_0_1), args.max_over_0_1, false),
    ];
    let mut failed = false;
    for (name, value, limit, is_min) in checks {
        let Some(limit) = limit else { continue };
        // A NaN measure never meets a threshold.
        let ok = if is_min {
            value.partial_cmp(&limit).is_some_and(|o| o.is_ge())
        } else {
            value.partial_cmp(&limit).is_some_and(|o| o.is_le())
        };
        if !ok {
            failed = true;
            tell!(
                "threshold exceeded: {name} is {}, {} {}",
                number(value, false),
                if is_min { "below" } else { "above" },
                number(limit, true)
            );
        }
    }
    // A ray count off by more than f32 against f64 explains means rays went missing (or
    // appeared): the image may still look close, so this fails even without thresholds.
    let max_ray_diff = args.max_ray_diff.unwrap_or(MAX_RAY_DIFF);
    if let Some(stats) = stats
        && let ray_diff = ray_difference(stats)
        && ray_diff
            .abs()
            .partial_cmp(&max_ray_diff)
            .is_none_or(|o| o.is_gt())
    {
        failed = true;
        tell!(
            "threshold exceeded: rays differ by {:+.4}% (gpu {} against cpu {}), more than {}%",
            100.0 * ray_diff,
            stats[1].rays,
            stats[0].rays,
            number(100.0 * max_ray_diff, true)
        );
    }
    // NaN or Inf on either side fails any threshold check.
    if (d.non_finite_a > 0 || d.non_finite_b > 0) && checks.iter().any(|c| c.2.is_some()) {
        failed = true;
        tell!("threshold exceeded: NaN/Inf pixels present");
    }
    failed
}
