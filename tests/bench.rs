//! `whitted bench` (docs/command-line.md, "bench"), through the real binary: its rows are what
//! was rendered, whatever the scene file samples (a file with `adaptive` gives the rows of the
//! same file without). The table, the CSV, the plot and the families are tests/cli.rs.

use crate::common;

use common::binary::{dir, gpu_skipped, stderr, still, whitted, within, write};

#[test]
fn bench_rows_are_what_was_rendered_whatever_the_file_samples() {
    // Item 14: `bench --families samples` of a scene whose file sets `adaptive` rendered the
    // adaptive configuration in every row, labelled "1 spp" to "64 spp".
    if gpu_skipped("bench_rows_are_what_was_rendered") {
        return;
    }
    let d = dir("three-bench-adaptive");
    let plain = still(8);
    let rays = |name: &str, text: &str| -> Vec<String> {
        let scene = write(&d, name, text);
        let csv = d.join("b.csv");
        let o = within(
            whitted()
                .args(["bench", "--width", "16", "--height", "16", "--runs", "1"])
                .args(["--reference-samples", "4", "--families", "samples"])
                .arg("--csv")
                .arg(&csv)
                .arg(&scene),
            300,
        );
        assert!(o.status.success(), "{}", stderr(&o));
        let table = std::fs::read_to_string(&csv).unwrap();
        let mut lines = table.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let at = |c: &str| header.iter().position(|h| *h == c).unwrap();
        lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                format!("{} {} {}", f[at("backend")], f[at("config")], f[at("rays")])
            })
            .collect()
    };
    let sampled = plain.replace(
        "[render]\n",
        "[render]\nadaptive = 0.01\nadaptive_depth = 3\n",
    );
    let (a, b) = (rays("plain.toml", &plain), rays("adaptive.toml", &sampled));
    assert_eq!(a.len(), 8, "{a:?}");
    assert_eq!(
        a, b,
        "the rows of a file with `adaptive` are the rows without"
    );
}
