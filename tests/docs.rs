//! The manual runs: every shell block of README.md and docs/*.md is run against the built
//! binary, so that what the manual shows is what the program does.
//!
//! The rules, which the manual's writers follow:
//!
//! - A fenced block tagged `sh`, `bash`, `shell` or `console` is run, unless the line just
//!   above it is `<!-- not run by the tests: REASON -->` (a second host, a scheduler, root, a
//!   build of the crate itself); such blocks are counted and their reasons printed.
//! - A `sh` / `bash` / `shell` block runs as one `sh -e` script; it must exit 0 and must call
//!   `whitted` (a block that runs nothing of the program has to say why it is not run).
//! - A `console` block is a session: each `$ COMMAND` line runs in `sh -c`, and the lines after
//!   it, up to the next `$`, are output it must print (on stdout or stderr): each such line,
//!   cut at `...`, must be found, its pieces in order, within one line of the output. A line
//!   `(exit status N)` says the status it must end with (0 otherwise).
//! - A `toml` block with `<!-- file: NAME -->` just above it is written to NAME before any
//!   block of its page runs, so that the scenes the manual shows are the ones it renders.
//! - A command (`$ whitted ...`) in a block of any other kind is an error: shown, it must run.
//! - A relative link (`](docs/x.md#anchor)`) must name a file that exists and, with an anchor,
//!   one of that file's headings.
//!
//! Each page runs in a folder of its own holding a copy of `tests/scenes`, with the built
//! binary first on the PATH as `whitted`, its blocks in the order of the page. Under
//! WHITTED_SKIP_GPU=1 the blocks that need a GPU are skipped (and said to be); without that
//! and without an adapter they fail, as the other GPU tests do.

use crate::common;

use common::binary::dir;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const NOT_RUN: &str = "<!-- not run by the tests:";
const FILE: &str = "<!-- file:";
/// The longest a block may take (a doc command should be small and quick).
const BLOCK_SECONDS: u64 = 90;

#[derive(Debug)]
struct Block {
    /// The 1-based line of its opening fence.
    line: usize,
    lang: String,
    body: String,
    /// The marker comment on the line just above the fence, if any.
    marker: Option<String>,
}

/// The fenced blocks of a Markdown text.
fn blocks(text: &str) -> Vec<Block> {
    let mut out = Vec::new();
    let mut open: Option<(usize, String, Option<String>, usize)> = None;
    let mut body = String::new();
    let mut previous: Option<&str> = None;
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        match &open {
            None => {
                if let Some(info) = trimmed.strip_prefix("```") {
                    let indent = line.len() - trimmed.len();
                    let marker = previous
                        .map(str::trim)
                        .filter(|p| p.starts_with("<!--"))
                        .map(str::to_string);
                    open = Some((i + 1, info.trim().to_string(), marker, indent));
                    body.clear();
                } else {
                    previous = Some(line);
                }
            }
            Some((start, lang, marker, indent)) => {
                if trimmed.starts_with("```") {
                    out.push(Block {
                        line: *start,
                        lang: lang.clone(),
                        body: std::mem::take(&mut body),
                        marker: marker.clone(),
                    });
                    open = None;
                    previous = Some(line);
                } else {
                    let cut = line.len().min(*indent);
                    let l = if line[..cut].trim().is_empty() {
                        &line[cut..]
                    } else {
                        line
                    };
                    body.push_str(l);
                    body.push('\n');
                }
            }
        }
    }
    if let Some((start, ..)) = open {
        out.push(Block {
            line: start,
            lang: "unclosed".into(),
            body,
            marker: None,
        });
    }
    out
}

/// The logical lines of a shell text: `\` continuations joined, comments and blank lines out.
fn commands(body: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    for line in body.lines() {
        if let Some(head) = line.strip_suffix('\\') {
            cur.push_str(head);
            cur.push(' ');
            continue;
        }
        cur.push_str(line);
        let l = cur.trim().to_string();
        cur.clear();
        if !l.is_empty() && !l.starts_with('#') {
            out.push(l);
        }
    }
    out
}

/// The `whitted` invocations of a command line: the words after each `whitted` that is a
/// command word (at the start, or after a command such as `parallel ... --wd .`).
fn invocations(line: &str) -> Vec<Vec<String>> {
    let words: Vec<&str> = line.split_whitespace().collect();
    let mut out = Vec::new();
    for (i, w) in words.iter().enumerate() {
        if *w == "whitted" && (i == 0 || !words[i - 1].starts_with('-')) {
            let rest = words[i + 1..]
                .iter()
                .take_while(|w| !matches!(**w, "|" | "&&" | ";" | ":::" | "||"))
                .map(|w| w.trim_matches(|c| c == '\'' || c == '"').to_string())
                .collect();
            out.push(rest);
        }
    }
    out
}

/// Whether a `whitted` invocation opens the GPU.
fn needs_gpu(args: &[String]) -> bool {
    let has = |a: &str| args.iter().any(|x| x == a);
    let cpu = args
        .windows(2)
        .any(|w| w[0] == "--backend" && w[1] == "cpu");
    match args.first().map(String::as_str) {
        Some("render") => !cpu && !has("--help"),
        Some("bench") => !has("--help"),
        Some("compare") => {
            // Two image files given (not the --diff sheet) compare without rendering.
            let mut images = 0;
            let mut skip = false;
            for a in &args[1..] {
                if skip {
                    skip = false;
                    continue;
                }
                if a == "--diff" {
                    skip = true;
                } else if !a.starts_with('-') && (a.ends_with(".png") || a.ends_with(".exr")) {
                    images += 1;
                }
            }
            images < 2 && !has("--help")
        }
        _ => false,
    }
}

#[derive(Debug, Default)]
struct Report {
    failures: Vec<String>,
    blocks_run: usize,
    commands_run: usize,
    not_run: Vec<String>,
    skipped: usize,
    files_written: usize,
}

/// Runs `script` in `sh` (`-e` for a script, `-c` for a command) in `dir`, the built binary
/// first on the PATH; its status and its output, stdout then stderr.
fn shell(dir: &Path, flag: &str, script: &str) -> (Option<i32>, String) {
    let bin = Path::new(env!("CARGO_BIN_EXE_whitted")).parent().unwrap();
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let child = Command::new("sh")
        .args([flag, script])
        .current_dir(dir)
        .env("PATH", path)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let Some(o) = common::binary::wait_within(child, BLOCK_SECONDS) else {
        return (None, format!("still running after {BLOCK_SECONDS} s"));
    };
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    (o.status.code(), text)
}

/// Whether one line of `output` holds the pieces of `expected` (cut at `...`) in order.
fn shows(output: &str, expected: &str) -> bool {
    let pieces: Vec<&str> = expected
        .split("...")
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .collect();
    output.lines().any(|line| {
        let mut at = 0;
        pieces.iter().all(|p| match line[at..].find(p) {
            Some(i) => {
                at += i + p.len();
                true
            }
            None => false,
        })
    })
}

fn tail(s: &str) -> String {
    let lines: Vec<&str> = s.lines().collect();
    lines[lines.len().saturating_sub(8)..].join("\n")
}

/// A console block: each `$ COMMAND` with the output lines and the status it claims.
fn run_console(dir: &Path, body: &str, at: &str, report: &mut Report) {
    let mut sessions: Vec<(String, Vec<String>, i32)> = Vec::new();
    for line in body.lines() {
        if let Some(cmd) = line.strip_prefix("$ ") {
            sessions.push((cmd.trim().to_string(), Vec::new(), 0));
        } else if let Some(last) = sessions.last_mut() {
            let l = line.trim();
            if let Some(n) = l
                .strip_prefix("(exit status ")
                .and_then(|r| r.strip_suffix(')'))
            {
                match n.parse() {
                    Ok(n) => last.2 = n,
                    Err(_) => report.failures.push(format!("{at}: bad `{l}`")),
                }
            } else if !l.is_empty() {
                last.1.push(l.to_string());
            }
        } else if !line.trim().is_empty() {
            report
                .failures
                .push(format!("{at}: output before any `$ ` command: {line}"));
        }
    }
    if sessions.is_empty() {
        report.failures.push(format!("{at}: no `$ ` command"));
    }
    for (cmd, expected, status) in sessions {
        report.commands_run += invocations(&cmd).len();
        let (code, out) = shell(dir, "-c", &cmd);
        if code != Some(status) {
            report.failures.push(format!(
                "{at}: `{cmd}` exited {code:?}, the manual says {status}:\n{}",
                tail(&out)
            ));
        }
        for e in expected {
            if !shows(&out, &e) {
                report.failures.push(format!(
                    "{at}: `{cmd}` did not print `{e}`; it printed:\n{}",
                    tail(&out)
                ));
            }
        }
    }
}

/// GitHub's anchor of a heading.
fn slug(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
        .map(|c| if c == ' ' { '-' } else { c })
        .collect()
}

fn anchors(text: &str) -> Vec<String> {
    let mut in_code = false;
    let mut out = Vec::new();
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.starts_with('#') {
            out.push(slug(line.trim_start_matches('#')));
        }
    }
    out
}

/// Every relative link of a page names a file that exists, and a heading of it if it has an
/// anchor. `base` is the page's folder.
fn check_links(name: &str, text: &str, base: &Path, report: &mut Report) {
    let mut rest = text;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let Some(end) = rest.find(')') else { break };
        let target = &rest[..end];
        if target.contains("://") || target.starts_with("mailto:") {
            continue;
        }
        let (file, anchor) = match target.split_once('#') {
            Some((f, a)) => (f, Some(a)),
            None => (target, None),
        };
        let path = if file.is_empty() {
            None
        } else {
            Some(base.join(file))
        };
        let linked = match &path {
            Some(p) => match std::fs::read_to_string(p) {
                Ok(t) => Some(t),
                Err(_) if p.exists() => None,
                Err(_) => {
                    report
                        .failures
                        .push(format!("{name}: link to a missing file `{target}`"));
                    continue;
                }
            },
            None => Some(text.to_string()),
        };
        if let (Some(a), Some(t)) = (anchor, linked)
            && !anchors(&t).iter().any(|h| h == a)
        {
            report.failures.push(format!(
                "{name}: link `{target}`: no heading with that anchor"
            ));
        }
    }
}

/// Checks one page: writes its files into `dir`, runs its blocks there (when `run`), checks
/// its links against the files beside `base`.
fn check_page(name: &str, text: &str, base: &Path, dir: &Path, report: &mut Report) {
    check_links(name, text, base, report);
    let all = blocks(text);
    let skip_gpu = std::env::var("WHITTED_SKIP_GPU").as_deref() == Ok("1");
    for b in &all {
        if let Some(m) = &b.marker
            && let Some(file) = m.strip_prefix(FILE).and_then(|r| r.strip_suffix("-->"))
        {
            let file = file.trim();
            if file.is_empty() || file.contains("..") || file.starts_with('/') {
                report
                    .failures
                    .push(format!("{name}:{}: bad file marker `{m}`", b.line));
                continue;
            }
            let path = dir.join(file);
            std::fs::create_dir_all(path.parent().unwrap()).unwrap();
            std::fs::write(path, &b.body).unwrap();
            report.files_written += 1;
        }
    }
    for (k, b) in all.iter().enumerate() {
        let at = format!("{name}:{}", b.line);
        let shell_block = matches!(b.lang.as_str(), "sh" | "bash" | "shell");
        if !shell_block && b.lang != "console" {
            if b.lang == "unclosed" {
                report.failures.push(format!("{at}: an unclosed block"));
            }
            for l in b.body.lines() {
                if l.trim_start().starts_with("$ whitted") {
                    report.failures.push(format!(
                        "{at}: a command in a `{}` block, which the tests do not run: make it \
                         a sh or console block",
                        b.lang
                    ));
                }
            }
            continue;
        }
        if let Some(m) = &b.marker
            && let Some(reason) = m.strip_prefix(NOT_RUN)
        {
            let reason = reason.trim_end_matches("-->").trim();
            if reason.is_empty() {
                report
                    .failures
                    .push(format!("{at}: a not-run marker must say why"));
            } else {
                report.not_run.push(format!("{at}: {reason}"));
            }
            continue;
        }
        let lines: Vec<String> = if shell_block {
            commands(&b.body)
        } else {
            b.body
                .lines()
                .filter_map(|l| l.strip_prefix("$ "))
                .map(str::to_string)
                .collect()
        };
        let calls: Vec<Vec<String>> = lines.iter().flat_map(|l| invocations(l)).collect();
        if calls.is_empty() {
            report.failures.push(format!(
                "{at}: a block that runs no `whitted` command: mark it `{NOT_RUN} REASON -->`"
            ));
            continue;
        }
        if skip_gpu && calls.iter().any(|c| needs_gpu(c)) {
            eprintln!("{at}: skipped (WHITTED_SKIP_GPU=1): needs the GPU");
            report.skipped += 1;
            continue;
        }
        let start = Instant::now();
        if shell_block {
            let script = dir.join(format!(".block-{k}.sh"));
            std::fs::write(&script, &b.body).unwrap();
            let (code, out) = shell(dir, "-e", script.to_str().unwrap());
            if code != Some(0) {
                report.failures.push(format!(
                    "{at}: exited {code:?}:\n{}\n--- its output:\n{}",
                    b.body.trim_end(),
                    tail(&out)
                ));
            }
            report.commands_run += calls.len();
        } else {
            run_console(dir, &b.body, &at, report);
        }
        report.blocks_run += 1;
        eprintln!(
            "{at}: ran {} whitted command(s) in {:.1} s",
            calls.len(),
            start.elapsed().as_secs_f64()
        );
    }
}

/// The pages of the manual: README.md and every docs/*.md.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![Path::new(ROOT).join("README.md")];
    let mut docs: Vec<PathBuf> = std::fs::read_dir(Path::new(ROOT).join("docs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    pages.extend(docs);
    pages
}

/// A folder holding what the manual's commands use: a copy of tests/scenes.
fn workdir(name: &str) -> PathBuf {
    let d = dir(&format!("docs-{name}"));
    copy_tree(
        &Path::new(ROOT).join("tests/scenes"),
        &d.join("tests/scenes"),
    );
    d
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_tree(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

#[test]
fn every_command_in_the_manual_runs() {
    let start = Instant::now();
    let mut total = Report::default();
    for page in pages() {
        let name = page
            .strip_prefix(ROOT)
            .unwrap()
            .display()
            .to_string()
            .trim_start_matches('/')
            .to_string();
        let text = std::fs::read_to_string(&page).unwrap();
        let d = workdir(&name.replace(['/', '.'], "-"));
        let mut r = Report::default();
        check_page(&name, &text, page.parent().unwrap(), &d, &mut r);
        eprintln!(
            "{name}: {} blocks run ({} whitted commands), {} not run, {} skipped, {} files",
            r.blocks_run,
            r.commands_run,
            r.not_run.len(),
            r.skipped,
            r.files_written
        );
        total.failures.append(&mut r.failures);
        total.blocks_run += r.blocks_run;
        total.commands_run += r.commands_run;
        total.not_run.append(&mut r.not_run);
        total.skipped += r.skipped;
        total.files_written += r.files_written;
        if total.failures.is_empty() {
            let _ = std::fs::remove_dir_all(&d);
        }
    }
    eprintln!("not run, each with its reason:");
    for n in &total.not_run {
        eprintln!("  {n}");
    }
    eprintln!(
        "the manual: {} blocks run ({} whitted commands), {} marked not run, {} skipped, {} \
         files written, in {:.1} s",
        total.blocks_run,
        total.commands_run,
        total.not_run.len(),
        total.skipped,
        total.files_written,
        start.elapsed().as_secs_f64()
    );
    assert!(
        total.failures.is_empty(),
        "{} failure(s) in the manual:\n\n{}",
        total.failures.len(),
        total.failures.join("\n\n")
    );
    if std::env::var("WHITTED_SKIP_GPU").as_deref() != Ok("1") {
        assert!(total.commands_run >= 30, "{} commands", total.commands_run);
    }
}

// The checker's own tests, on synthetic pages: each failure it must report (the negative
// controls) and the forms it must accept.

fn check_synthetic(name: &str, text: &str) -> Report {
    let d = dir(&format!("docs-synthetic-{name}"));
    let mut r = Report::default();
    check_page(name, text, &d, &d, &mut r);
    let _ = std::fs::remove_dir_all(&d);
    r
}

#[test]
fn a_wrong_option_in_a_shown_command_fails() {
    let good = "```sh\nwhitted render --backend cpu --width 8 --height 8 -o x.png\n```\n";
    let r = check_synthetic("good", good);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert_eq!((r.blocks_run, r.commands_run), (1, 1));
    let bad = good.replace("--width 8", "--wide 8");
    let r = check_synthetic("bad", &bad);
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
    assert!(r.failures[0].contains("--wide"), "{}", r.failures[0]);
}

#[test]
fn a_console_block_must_print_what_it_shows_with_its_status() {
    let page = |out: &str, status: &str| {
        format!("```console\n$ whitted render --width 0 --backend cpu\n{out}\n{status}\n```\n")
    };
    let said = "error: invalid value '0' for '--width <WIDTH>': ... is not in 1..=16384";
    let r = check_synthetic("console-good", &page(said, "(exit status 2)"));
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    // The wrong status, the wrong message, and no status at all (0 is then claimed).
    let r = check_synthetic("console-status", &page(said, "(exit status 1)"));
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
    let r = check_synthetic(
        "console-text",
        &page("error: the width is wrong", "(exit status 2)"),
    );
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
    let r = check_synthetic("console-zero", &page(said, ""));
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
}

#[test]
fn every_block_is_run_or_says_why_not() {
    let marked = "<!-- not run by the tests: needs a second host -->\n```sh\nssh h whitted\n```\n";
    let r = check_synthetic("marked", marked);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert_eq!(r.not_run, ["marked:2: needs a second host"]);
    // No reason; a block that runs nothing of whitted unmarked; a command in a text block.
    for page in [
        "<!-- not run by the tests: -->\n```sh\nwhitted --version\n```\n",
        "```sh\ncargo build --release\n```\n",
        "```text\n$ whitted render -o x.png\n```\n",
        "```sh\nwhitted --version\n",
    ] {
        let r = check_synthetic("unmarked", page);
        assert_eq!(r.failures.len(), 1, "{page}: {:?}", r.failures);
    }
}

#[test]
fn a_file_block_is_written_before_the_commands_run() {
    let page = "```sh\nwhitted render s.toml --backend cpu -o s.png\n```\n\n\
        <!-- file: s.toml -->\n```toml\n[render]\nwidth = 8\nheight = 8\n[camera]\n\
        position = [0, 0, 3]\n```\n";
    let r = check_synthetic("file", page);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    assert_eq!(r.files_written, 1);
    // A scene the loader refuses fails the block that renders it.
    let r = check_synthetic("file-bad", &page.replace("width = 8", "width = 0"));
    assert_eq!(r.failures.len(), 1, "{:?}", r.failures);
}

#[test]
fn links_name_files_and_headings_that_exist() {
    let d = dir("docs-links");
    std::fs::write(
        d.join("other.md"),
        "# Title\n\n## The loop budget: no ray is lost\n",
    )
    .unwrap();
    let mut r = Report::default();
    let page = "[a](other.md) [b](other.md#the-loop-budget-no-ray-is-lost) [c](#here)\n# Here\n";
    check_links("p", page, &d, &mut r);
    assert!(r.failures.is_empty(), "{:?}", r.failures);
    check_links("p", "[a](missing.md) [b](other.md#nowhere)", &d, &mut r);
    assert_eq!(r.failures.len(), 2, "{:?}", r.failures);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn the_gpu_commands_are_told_apart() {
    let words = |s: &str| -> Vec<String> { s.split(' ').map(str::to_string).collect() };
    assert!(needs_gpu(&words("render -o x.png")));
    assert!(!needs_gpu(&words("render --backend cpu -o x.png")));
    assert!(needs_gpu(&words("compare --diff d.png")));
    assert!(!needs_gpu(&words("compare a.exr b.png --diff d.png")));
    assert!(needs_gpu(&words("bench --runs 1")));
    assert!(!needs_gpu(&words("stitch out.exr a.exr")));
    let calls = invocations("parallel -j 2 whitted render a.toml --shard {}/2 ::: 0 1");
    assert_eq!(calls, [words("render a.toml --shard {}/2")]);
}
