//! The rows of `whitted bench` as the command line shows them: a text table printed as each
//! row is measured, the CSV file, and the error-against-time plot of the families.

use super::table::{self, Column, Table, column};
use crate::Result;
use crate::bench::{Options, Row, ScaleRow};

impl Table for Row {
    const COLUMNS: &'static [Column] = &[
        column("scene", 14, true),
        column("", 4, true),
        column("family", 9, true),
        column("config", 18, true),
        column("ms", 9, false),
        column("compile ms", 10, false),
        column("first ms", 9, false),
        column("driver ms", 9, false),
        column("Mrays/s", 9, false),
        column("RMSE", 10, false),
        column("FLIP", 9, false),
        column(">1/255", 8, false),
    ];
    const FIELDS: &'static [&'static str] = &[
        "scene",
        "backend",
        "family",
        "config",
        "ms",
        "compile_ms",
        "rays",
        "mrays_per_s",
        "rmse",
        "mean_flip",
        "share_over_1_255",
        "first_ms",
        "driver_ms",
    ];

    fn cells(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            self.backend.to_string(),
            self.family.to_string(),
            self.config.clone(),
            format!("{:.2}", self.ms),
            self.compile_ms
                .map_or("-".to_string(), |c| format!("{c:.0}")),
            self.first_ms.map_or("-".to_string(), |c| format!("{c:.0}")),
            self.driver_ms
                .map_or("-".to_string(), |c| format!("{c:.0}")),
            format!("{:.2}", self.mrays_per_s),
            format!("{:.2e}", self.rmse),
            format!("{:.2e}", self.flip),
            format!("{:.3}%", 100.0 * self.over_1_255),
        ]
    }

    fn values(&self) -> Vec<String> {
        vec![
            self.scene.clone(),
            self.backend.to_string(),
            self.family.to_string(),
            self.config.clone(),
            format!("{:.3}", self.ms),
            self.compile_ms.map_or(String::new(), |c| format!("{c:.1}")),
            self.rays.to_string(),
            format!("{:.3}", self.mrays_per_s),
            format!("{:.6e}", self.rmse),
            format!("{:.6e}", self.flip),
            format!("{:.6}", self.over_1_255),
            self.first_ms.map_or(String::new(), |c| format!("{c:.1}")),
            self.driver_ms.map_or(String::new(), |c| format!("{c:.1}")),
        ]
    }
}

impl Table for ScaleRow {
    const COLUMNS: &'static [Column] = &[
        column("mesh", 22, true),
        column("accel", 8, true),
        column("triangles", 9, false),
        column("build ms", 8, false),
        column("pack ms", 8, false),
        column("gpu cold ms", 11, false),
        column("driver ms", 9, false),
        column("gpu ms", 9, false),
        column("cpu ms", 9, false),
        column("speedup", 7, false),
        column("gpu Mray/s", 10, false),
        column("B/tri", 9, false),
        column("loops/ray", 10, false),
        column("nodes/ray", 9, false),
        column("prims/ray", 9, false),
        column(">1/255", 7, false),
    ];
    const FIELDS: &'static [&'static str] = &[
        "mesh",
        "triangles",
        "build_ms",
        "pack_ms",
        "gpu_ms",
        "cpu_ms",
        "rays",
        "gpu_bytes_per_triangle",
        "loops_per_ray",
        "share_over_1_255",
        "nodes_per_ray",
        "prims_per_ray",
        "gpu_first_ms",
        "gpu_driver_ms",
        "accel",
    ];

    fn cells(&self) -> Vec<String> {
        vec![
            self.name.clone(),
            self.accel.clone(),
            self.triangles.to_string(),
            format!("{:.1}", self.build_ms),
            format!("{:.1}", self.pack_ms),
            format!("{:.1}", self.gpu_first_ms),
            format!("{:.1}", self.gpu_driver_ms),
            format!("{:.1}", self.gpu_ms),
            format!("{:.1}", self.cpu_ms),
            format!("{:.2}", self.cpu_ms / self.gpu_ms.max(1e-9)),
            format!("{:.2}", self.rays as f64 / (self.gpu_ms * 1e-3) / 1e6),
            format!("{:.1}", self.gpu_bytes_per_triangle),
            format!("{:.1}", self.loops_per_ray),
            format!("{:.1}", self.nodes_per_ray),
            format!("{:.1}", self.prims_per_ray),
            format!("{:.2}%", 100.0 * self.over_1_255),
        ]
    }

    fn values(&self) -> Vec<String> {
        vec![
            self.name.clone(),
            self.triangles.to_string(),
            format!("{:.2}", self.build_ms),
            format!("{:.2}", self.pack_ms),
            format!("{:.2}", self.gpu_ms),
            format!("{:.2}", self.cpu_ms),
            self.rays.to_string(),
            format!("{:.2}", self.gpu_bytes_per_triangle),
            format!("{:.2}", self.loops_per_ray),
            format!("{:.6}", self.over_1_255),
            format!("{:.2}", self.nodes_per_ray),
            format!("{:.2}", self.prims_per_ray),
            format!("{:.2}", self.gpu_first_ms),
            format!("{:.2}", self.gpu_driver_ms),
            self.accel.clone(),
        ]
    }
}

impl Row {
    /// The header of the table `whitted bench` prints, one [`Row::table_line`] per row.
    pub fn table_header() -> String {
        table::header::<Row>()
    }

    /// The row as a line of the table under [`Row::table_header`].
    pub fn table_line(&self) -> String {
        table::line(self)
    }
}

impl ScaleRow {
    /// The header of the table `whitted bench --scaling` and `--meshes` print.
    pub fn table_header() -> String {
        table::header::<ScaleRow>()
    }

    /// The row as a line of the table under [`ScaleRow::table_header`].
    pub fn table_line(&self) -> String {
        table::line(self)
    }
}

/// The rows as CSV, one line per configuration under a header.
pub fn csv(rows: &[Row]) -> String {
    table::csv(rows)
}

/// The rows of the scaling or meshes run as CSV, one line per scene under a header.
pub fn scale_csv(rows: &[ScaleRow]) -> String {
    table::csv(rows)
}

/// The error-against-time plot of a run, encoded for `path`: SVG when its name ends in .svg,
/// else PNG (or EXR). Per scene, RMSE against median milliseconds, log-log, the sweeps (against
/// their converged references) and the checks (against the CPU at the same settings) in two
/// panels, one colour per family and backend.
pub fn plot(rows: &[Row], options: &Options, path: &std::path::Path) -> Result<Vec<u8>> {
    super::plot::bench(rows, options, path)
}

/// Checks the plot's file name (.svg, .png or .exr) and that its folder exists.
pub fn check_plot_path(path: &std::path::Path) -> Result<()> {
    super::plot::check_path(path)
}
