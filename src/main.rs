//! The `whitted` command line: render a scene to PNG or EXR on the GPU or the CPU reference,
//! and compare the two. The commands themselves are in `cli/`; here are the command list, the
//! output macros and the one-line error contract.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use cli::{AdaptersArgs, BenchArgs, CheckArgs, CompareArgs, RenderArgs, StitchArgs};

/// Recursive (Whitted-style) ray tracing on the GPU, checked against a CPU reference.
///
/// SCENE is a path to a .toml scene file (format: docs/scene-format.md) or the name of a built-in scene
/// (`cornell`, the default: a matte Cornell box with a mirror sphere and a glass sphere).
#[derive(Parser)]
#[command(
    name = "whitted",
    version,
    about,
    long_about,
    after_long_help = "Environment:\n  \
    WHITTED_MAX_RAYS     the most rays a render may trace (a count such as 5e11; 0: no limit; \
    default 1e11); a render estimated past it is refused at once\n  \
    WHITTED_MAX_MEMORY   the memory a render may plan to use (bytes, or with K, M or G; default: \
    what the kernel reports as available)\n  \
    WGPU_BACKEND         which wgpu backend the GPU backend uses (vulkan, gl)\n  \
    WHITTED_PROGRESS_SECONDS  how often a render whose stderr is not a terminal prints a \
    progress line (default 10)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress on stderr: neither the bar (on a terminal) nor the plain progress lines
    /// a long render prints every 10 seconds when stderr is a file or a pipe (a log).
    #[arg(long, short, global = true)]
    quiet: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render scenes to PNG (8-bit, clamped, sRGB-encoded unless --linear) or EXR (linear
    /// 32-bit float) files: one, or several on one device (-o out/{name}.png), a shard of
    /// them, a region of the image, or the frames of a camera path (-o out/f{frame}.png).
    Render(RenderArgs),
    /// Render a scene on the GPU and on the CPU reference and print how far apart they are
    /// (or compare two image files: whitted compare A.exr B.png).
    ///
    /// The table gives the largest channel error, RMSE, PSNR, mean FLIP, the 99th and 99.9th
    /// percentile of the per-pixel error, the pixels over 1/255 and over 0.1, NaN/Inf counts
    /// and each backend's time. With a --max-... or --min-psnr threshold the exit status is 3
    /// when a measure misses it (1 is kept for errors), so scripts and CI can use it.
    Compare(CompareArgs),
    /// Check the GPU against the CPU reference on a suite of scenes, each against its bounds:
    /// the built-in suite of hard and parity scenes (the project's tests' own), or scene
    /// files with their `[check]` tables; a PASS or FAIL line each, a total, and reports for
    /// CI (--json, --junit, --csv), with a baseline of expected failures and a negative
    /// control that proves the bounds can fail.
    ///
    /// Exit status: 0 when every result is as expected, 3 when one is not (a fail, an
    /// unexpected pass, a fault the negative control missed), 1 when a scene could not be
    /// rendered (its result is an error; the other scenes still run and the reports are
    /// written) or the command itself failed (bad arguments, no adapter: no report is
    /// written).
    Check(CheckArgs),
    /// List every GPU adapter wgpu finds, on every API: index, name, API, device type,
    /// driver, ray queries, subgroup sizes (--adapter INDEX or NAME picks one).
    Adapters(AdaptersArgs),
    /// Measure speed against error: every configuration timed (a warm-up, then the median of
    /// --runs renders; compile time apart) and measured against a converged f64 CPU reference.
    ///
    /// Families: samples per pixel 1, 4, 16, 64 (against 1024), max_depth 1, 2, 3, 5, 8
    /// (against 64), min_weight 0, 1/1024, 1/255, 1/64 at depth 8 or more (against
    /// min_weight 0), GPU f32 against CPU f64, the generic / specialised / baked shader
    /// variants, and on the Cornell box (and the box moved by 1e5) robust numerics against the
    /// naive sphere formula, fixed epsilons and world-space f32 coordinates. Prints a table
    /// and writes it as CSV, and an error-against-time plot as PNG or SVG.
    Bench(BenchArgs),
    /// Put region EXR files (`render --region X,Y,W,H -o TILE.exr`) back into the full image,
    /// checking that they cover it exactly once. Each tile's file records its place and the
    /// full image's size.
    Stitch(StitchArgs),
}

/// Prints a line on standard output without panicking: when the reader has gone (a closed
/// pipe: `whitted ... | head -1`) nothing more is printed and the work goes on quietly, so
/// that its files are written and its exit status (compare's thresholds) is still the real
/// one; another failure (a full device) ends it with one line on standard error and status 1.
macro_rules! say {
    ($($arg:tt)*) => {
        $crate::say_line(format_args!($($arg)*))
    };
}

/// Prints a line on standard error, ignoring failure (there is nowhere left to report it).
macro_rules! tell {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

mod cli;

static STDOUT_GONE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn say_line(line: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    use std::sync::atomic::Ordering;
    if STDOUT_GONE.load(Ordering::Relaxed) {
        return;
    }
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{line}").and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            STDOUT_GONE.store(true, Ordering::Relaxed);
            return;
        }
        tell!("error: writing to standard output: {e}");
        std::process::exit(1);
    }
}

/// A failed allocation is one line and exit status 1, not an abort ([`whitted::oom`]).
#[global_allocator]
static ALLOCATOR: whitted::oom::OneLine = whitted::oom::OneLine;

fn main() -> ExitCode {
    // SAFETY: first thing in main, before any other thread exists.
    #[allow(unsafe_code)]
    unsafe {
        whitted::gpu::quiet_headless_vulkan();
    }
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        // --help and --version print as usual.
        Err(e) if !e.use_stderr() => {
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        // A usage error in one line (the contract is one line on stderr): its first line,
        // with clap's tip and list of possible values where it gives them, and the help of
        // the subcommand it is about.
        Err(e) => {
            tell!("{}", usage_line(&e.to_string()));
            return ExitCode::from(2);
        }
    };

    if cli.quiet {
        cli::QUIET.store(true, std::sync::atomic::Ordering::Relaxed);
    }
    if let Err(e) = cli::check_environment() {
        tell!("error: {}", one_line(&e));
        return ExitCode::FAILURE;
    }
    if let Command::Bench(args) = &cli.command
        && !args.start_up
    {
        cold_driver_cache();
    }
    // Ctrl-C or SIGTERM: no temporary output file is left behind; those written are kept.
    let _ = ctrlc::set_handler(|| {
        whitted::fsio::remove_pending();
        tell!("{}", interrupted(&whitted::fsio::written()));
        std::process::exit(130);
    });
    let result = match cli.command {
        Command::Render(args) => cli::render(args).map(|()| ExitCode::SUCCESS),
        Command::Compare(args) => cli::compare(args),
        Command::Check(args) => cli::check(args),
        Command::Adapters(args) => cli::adapters(args).map(|()| ExitCode::SUCCESS),
        Command::Bench(args) => cli::bench(args).map(|()| ExitCode::SUCCESS),
        Command::Stitch(args) => cli::stitch(args).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            tell!("error: {}", one_line(&e));
            ExitCode::FAILURE
        }
    }
}

/// The line an interrupt prints: which outputs were written and are kept (a batch's earlier
/// scenes, a path's earlier frames), at most five by name; what was in progress is not.
fn interrupted(written: &[std::path::PathBuf]) -> String {
    let Some(last) = written.last() else {
        return "interrupted: no output was written".to_string();
    };
    let name = |p: &std::path::PathBuf| whitted::escape(&p.to_string_lossy(), 200);
    let mut names: Vec<String> = written.iter().take(5).map(name).collect();
    if written.len() > 6 {
        names.push(format!("{} more", written.len() - 6));
    }
    if written.len() > 5 {
        names.push(name(last));
    }
    format!(
        "interrupted: {} written before it {} kept ({}); the work in progress was not written",
        match written.len() {
            1 => "the output".to_string(),
            n => format!("{n} outputs"),
        },
        if written.len() == 1 { "is" } else { "are" },
        names.join(", ")
    )
}

/// An error as one line: the chain of causes joined, skipping a cause that an outer message
/// already quotes (the library's errors include their source in their text); escaped, since
/// names from a scene may hold terminal escapes, and at most 2,000 characters.
fn one_line(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for c in e.chain() {
        let c = c.to_string();
        if msg.contains(&c) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&c);
    }
    whitted::escape(&msg.replace('\n', " "), 2000)
}

/// clap's usage error `text` (several lines) as one line: the error, its `tip:` and
/// `[possible values: ...]` lines, and where to look (`whitted render --help`).
fn usage_line(text: &str) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut lines = text.lines().map(str::trim).peekable();
    while let Some(line) = lines.next() {
        let first = parts.is_empty() && !line.is_empty();
        if first || line.starts_with("tip:") || line.starts_with("[possible values:") {
            let mut part = line.to_string();
            // A line that ends in a colon lists what it is about on the lines below it (the
            // missing arguments): they join it.
            if line.ends_with(':') {
                let mut listed = Vec::new();
                while let Some(next) = lines.peek().filter(|l| !l.is_empty()) {
                    listed.push(next.to_string());
                    lines.next();
                }
                part = format!("{part} {}", listed.join(", "));
            }
            parts.push(part);
        }
    }
    if parts.is_empty() {
        parts.push("error: invalid arguments".to_string());
    }
    let sub = std::env::args().nth(1).filter(|a| {
        ["render", "compare", "check", "adapters", "bench", "stitch"].contains(&a.as_str())
    });
    let help = match sub {
        Some(s) => format!("whitted {s} --help"),
        None => "whitted --help".to_string(),
    };
    format!("{} (see {help})", parts.join("; "))
}

/// `whitted bench` times each scene's first render as a new process's with an empty driver
/// cache would be (cold): Mesa's shader cache is switched off (its documented
/// MESA_SHADER_CACHE_DISABLE), so that every new renderer compiles its shaders in the driver
/// again, unless the user has chosen a cache (MESA_SHADER_CACHE_DIR) or set that switch.
/// (`--start-up` gives each child process a cache of its own instead.)
fn cold_driver_cache() {
    if std::env::var_os("MESA_SHADER_CACHE_DIR").is_none()
        && std::env::var_os("MESA_SHADER_CACHE_DISABLE").is_none()
    {
        // SAFETY: called in main after parsing the command line and before the Ctrl-C
        // handler's thread or any other thread exists.
        #[allow(unsafe_code)]
        unsafe {
            std::env::set_var("MESA_SHADER_CACHE_DISABLE", "true");
        }
    }
}
