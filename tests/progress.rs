//! Progress lines (docs/command-line.md, the paragraph on `--quiet` at its top): a long render
//! whose stderr is a log, not a terminal, prints `progress: ...% of the samples ..., ... s
//! elapsed` lines, and `--quiet` none. A bad WHITTED_PROGRESS_SECONDS is refused in
//! tests/bad_input.rs.

use crate::common;

use common::binary::{dir, stderr, whitted, within};

#[test]
fn a_long_render_in_a_log_prints_progress_lines_unless_quiet() {
    let d = dir("progress");
    let render = |quiet: bool| {
        let mut c = whitted();
        c.env("WHITTED_PROGRESS_SECONDS", "0.05")
            .args([
                "render",
                "--backend",
                "cpu",
                "--width",
                "256",
                "--height",
                "256",
            ])
            .args(["--samples", "16", "-o"])
            .arg(d.join("p.png"));
        if quiet {
            c.arg("--quiet");
        }
        within(&mut c, 120)
    };
    let o = render(false);
    assert!(o.status.success(), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.lines().any(|l| l.starts_with("progress: ")
            && l.contains("% of the samples")
            && l.contains("s elapsed")),
        "{err}"
    );
    let o = render(true);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "", "--quiet");
}
