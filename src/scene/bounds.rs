//! The bounds `whitted check` holds a GPU image to against the CPU reference: a scene file's
//! `[check]` table, the defaults, and the built-in suite's (`whitted check` judges them).

/// What one comparison may show. None is no bound on that measure.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Bounds {
    /// The largest channel error.
    pub max_abs: Option<f64>,
    /// The RMSE over every channel.
    pub max_rmse: Option<f64>,
    /// The PSNR in dB (peak 1), at least.
    pub min_psnr: Option<f64>,
    /// The mean FLIP error of the 8-bit encodings.
    pub max_flip: Option<f64>,
    /// The share of pixels with a channel more than 1/255 off.
    pub max_over_1_255: Option<f64>,
    /// The share of pixels with a channel more than 0.1 off.
    pub max_over_0_1: Option<f64>,
    /// How far the GPU's ray count may be from the CPU's, as a share of the CPU's.
    pub max_ray_diff: Option<f64>,
}

/// The keys of a `[check]` table, in the order they are judged and printed.
pub const KEYS: [&str; 7] = [
    "max_abs",
    "max_rmse",
    "min_psnr",
    "max_flip",
    "max_over_1_255",
    "max_over_0_1",
    "max_ray_diff",
];

/// The bound on ray counts that the built-in suite's scenes are held to: f32 and f64 put a
/// few shadow and secondary rays on different sides of an edge (at most 0.0195% measured on
/// them, the mirror chain).
pub const SUITE_RAY_DIFF: f64 = 0.0005;

impl Bounds {
    /// The bounds of a scene without a `[check]` table: at most 0.2% of its pixels over 1/255,
    /// 0.05% over 0.1 (the silhouette flips of f32 against f64; 2 of 4096 at 64x64), and ray
    /// counts within 0.1% (compare's default).
    pub const DEFAULT: Bounds = Bounds {
        max_abs: None,
        max_rmse: None,
        min_psnr: None,
        max_flip: None,
        max_over_1_255: Some(0.002),
        max_over_0_1: Some(0.0005),
        max_ray_diff: Some(0.001),
    };

    /// No pixel over 1/255 (so none over 0.1), rays within [`SUITE_RAY_DIFF`].
    pub const EXACT: Bounds = Bounds {
        max_abs: Some(1.0 / 255.0),
        max_rmse: None,
        min_psnr: None,
        max_flip: None,
        max_over_1_255: Some(0.0),
        max_over_0_1: Some(0.0),
        max_ray_diff: Some(SUITE_RAY_DIFF),
    };

    /// At most `over_1_255` of `pixels` over 1/255 and `over_0_1` over 0.1, no error above
    /// `max_abs`, rays within [`SUITE_RAY_DIFF`].
    pub const fn counts(pixels: u32, over_1_255: u32, over_0_1: u32, max_abs: f64) -> Bounds {
        Bounds {
            max_abs: Some(max_abs),
            max_rmse: None,
            min_psnr: None,
            max_flip: None,
            max_over_1_255: Some(over_1_255 as f64 / pixels as f64),
            max_over_0_1: Some(over_0_1 as f64 / pixels as f64),
            max_ray_diff: Some(SUITE_RAY_DIFF),
        }
    }

    /// No bound at all: a `[check]` table starts from this and sets the keys it names.
    pub const NONE: Bounds = Bounds {
        max_abs: None,
        max_rmse: None,
        min_psnr: None,
        max_flip: None,
        max_over_1_255: None,
        max_over_0_1: None,
        max_ray_diff: None,
    };

    /// The bound of `key` (one of [`KEYS`]), or an error naming the keys there are.
    pub fn slot(&mut self, key: &str) -> Result<&mut Option<f64>, String> {
        Ok(match key {
            "max_abs" => &mut self.max_abs,
            "max_rmse" => &mut self.max_rmse,
            "min_psnr" => &mut self.min_psnr,
            "max_flip" => &mut self.max_flip,
            "max_over_1_255" => &mut self.max_over_1_255,
            "max_over_0_1" => &mut self.max_over_0_1,
            "max_ray_diff" => &mut self.max_ray_diff,
            _ => {
                return Err(format!(
                    "unknown key `{}` in [check] (its keys: {})",
                    crate::escape(key, 60),
                    KEYS.join(", ")
                ));
            }
        })
    }

    /// Sets `key` to `value`, refusing a value that is not a finite number at least 0 (a
    /// share at most 1).
    pub fn set(&mut self, key: &str, value: f64) -> Result<(), String> {
        self.slot(key)?;
        if !value.is_finite() || value < 0.0 {
            return Err(format!(
                "{key} must be a finite number at least 0, got {value}"
            ));
        }
        if key.starts_with("max_over") && value > 1.0 {
            return Err(format!(
                "{key} is a share of the pixels (0 to 1), got {value}"
            ));
        }
        *self.slot(key)? = Some(value);
        Ok(())
    }

    /// The bounds set, by key, in [`KEYS`] order.
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        let mut copy = *self;
        KEYS.iter()
            .filter_map(|k| copy.slot(k).ok().and_then(|v| v.map(|v| (*k, v))))
            .collect()
    }
}
