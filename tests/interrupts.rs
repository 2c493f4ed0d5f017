//! Interrupted renders (Ctrl-C, SIGTERM: docs/command-line.md, "Hostile and unlucky inputs"),
//! through the real binary on the CPU backend: exit status 130, no temporary file left and an
//! earlier output left as it was; in a batch, the outputs already written kept and named.

use crate::common;

use common::binary::{cpu_render, dir, stderr, still, temporaries, whitted, write};
use std::process::Stdio;
use std::time::{Duration, Instant};

#[test]
fn an_interrupted_render_leaves_no_temporary_file_and_the_old_output() {
    let d = dir("interrupt");
    let out = d.join("out.exr");
    std::fs::write(&out, b"an earlier render").unwrap();
    for signal in ["INT", "TERM"] {
        let child = cpu_render(&out, 4096)
            .args(["--samples", "64"])
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Wait until the temporary file exists (it is created before the render starts).
        let start = Instant::now();
        while temporaries(&d).is_empty() && start.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert_eq!(temporaries(&d).len(), 1, "the output is prepared first");
        let signo = if signal == "INT" {
            libc::SIGINT
        } else {
            libc::SIGTERM
        };
        // SAFETY: signals a child of this process that has not been waited for.
        #[allow(unsafe_code)]
        let rc = unsafe { libc::kill(child.id() as libc::pid_t, signo) };
        assert_eq!(rc, 0);
        let o = child.wait_with_output().unwrap();
        assert_eq!(o.status.code(), Some(130), "SIG{signal}: {}", stderr(&o));
        assert!(stderr(&o).contains("interrupted"), "{}", stderr(&o));
        assert!(
            temporaries(&d).is_empty(),
            "SIG{signal}: {:?}",
            temporaries(&d)
        );
        assert_eq!(std::fs::read(&out).unwrap(), b"an earlier render");
    }
}

#[test]
fn an_interrupted_batch_names_the_outputs_it_keeps() {
    // Item 13: SIGTERM in the third scene of a batch said "no output was written", while the
    // first two were written and kept.
    let d = dir("three-interrupt");
    let small = write(&d, "a.toml", &still(8));
    std::fs::copy(&small, d.join("b.toml")).unwrap();
    let slow = write(
        &d,
        "c.toml",
        &still(2048).replace("[render]\n", "[render]\nsamples = 64\n"),
    );
    let child = whitted()
        .args(["render", "--backend", "cpu", "-o"])
        .arg(d.join("{name}.png"))
        .arg(&small)
        .arg(d.join("b.toml"))
        .arg(&slow)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    // Until b.png is in place and c.png's temporary file is there: the third scene runs.
    let third_runs = || d.join("b.png").exists() && !common::binary::temporaries(&d).is_empty();
    while !third_runs() && start.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // SAFETY: signals a child of this process that has not been waited for.
    #[allow(unsafe_code)]
    let rc = unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGTERM) };
    assert_eq!(rc, 0);
    let o = common::binary::wait_within(child, 60).expect("it stops");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    let err = stderr(&o);
    assert!(
        err.contains("interrupted: 2 outputs written before it are kept (")
            && err.contains("a.png, ")
            && err.contains("b.png); the work in progress was not written"),
        "{err}"
    );
    assert!(!d.join("c.png").exists() && common::binary::temporaries(&d).is_empty());
}
