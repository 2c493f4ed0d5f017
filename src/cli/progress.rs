//! The progress of long work on stderr: a bar on a terminal, a line every so often in a log
//! (WHITTED_PROGRESS_SECONDS), nothing with `--quiet`.

use std::io::IsTerminal;
use std::sync::Once;
use std::time::{Duration, Instant};

use anyhow::{Result, bail};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// `--quiet`: no progress on stderr ([`Progress`]).
pub(crate) static QUIET: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// How often a render whose stderr is not a terminal prints a progress line, and after how
/// long the first: a log of a long render shows it is alive and how far it is. The
/// environment's WHITTED_PROGRESS_SECONDS replaces it (the tests print them sooner): a
/// number of seconds, at least 0 and below 1e9; anything else is refused
/// ([`check_environment`]) rather than taken as the default.
fn progress_line_every() -> Result<Duration> {
    let Some(raw) = std::env::var_os("WHITTED_PROGRESS_SECONDS") else {
        return Ok(Duration::from_secs(10));
    };
    let text = raw.to_string_lossy();
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && (0.0..1e9).contains(&s) => Ok(Duration::from_secs_f64(s)),
        _ => bail!(
            "WHITTED_PROGRESS_SECONDS={}: expected a number of seconds, at least 0 and below \
             1e9 (e.g. 10 or 0.5)",
            whitted::escape(&text, 40)
        ),
    }
}

/// Refuses, before any work, an environment variable of the program's that does not say
/// what it must (WHITTED_PROGRESS_SECONDS; WHITTED_MAX_MEMORY and WHITTED_MAX_RAYS are read
/// where they apply).
pub(crate) fn check_environment() -> Result<()> {
    progress_line_every().map(|_| ())
}

/// Progress on stderr, unless `--quiet`: on a terminal a bar that appears only once the work
/// has taken about a second; otherwise (a log file, a pipe) a plain line every
/// [`progress_line_every`] of a long render, with the share done, the elapsed time and an
/// estimate of the time left.
pub(super) struct Progress {
    bar: ProgressBar,
    start: Instant,
    show: Once,
    terminal: bool,
    /// The scenes of a batch's bar ([`Progress::batch`]).
    scenes: Option<usize>,
    /// When the last plain line was printed (or the work began).
    last_line: std::sync::Mutex<Instant>,
    /// How often a plain line is printed.
    every: Duration,
}

impl Progress {
    pub(super) fn new() -> Progress {
        Progress::with_template("{bar:40} {percent:>3}% of the samples, {eta} left")
    }

    /// A bar over a batch of `scenes` scenes ([`Progress::set_in_batch`]).
    pub(super) fn batch(scenes: usize) -> Progress {
        let mut p = Progress::with_template(&format!(
            "{{bar:40}} {{percent:>3}}% of {scenes} scenes, {{eta}} left"
        ));
        p.scenes = Some(scenes);
        p
    }

    /// Moves a batch's bar to `done` of `total` camera samples of its scene `index` of
    /// `scenes`: each scene is an equal share of the bar (the next scene's size is not known
    /// before it is loaded, and loading them all first would hold every one in memory).
    pub(super) fn set_in_batch(&self, index: usize, scenes: usize, done: u64, total: u64) {
        const SHARE: u64 = 1 << 20;
        let part = (done as u128 * SHARE as u128 / total.max(1) as u128) as u64;
        self.set(
            index as u64 * SHARE + part.min(SHARE),
            scenes as u64 * SHARE,
        );
    }

    pub(super) fn with_template(template: &str) -> Progress {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        if let Ok(style) = ProgressStyle::with_template(template) {
            bar.set_style(style);
        }
        let start = Instant::now();
        Progress {
            bar,
            start,
            show: Once::new(),
            terminal: std::io::stderr().is_terminal(),
            scenes: None,
            last_line: std::sync::Mutex::new(start),
            every: progress_line_every().unwrap_or(Duration::from_secs(10)),
        }
    }

    /// Moves the bar to `done` of `total` camera samples (from any thread).
    pub(super) fn set(&self, done: u64, total: u64) {
        if QUIET.load(std::sync::atomic::Ordering::Relaxed) {
            return;
        }
        let elapsed = self.start.elapsed();
        if !self.terminal {
            self.line(done, total, elapsed);
        } else if elapsed > Duration::from_secs(1) {
            self.show
                .call_once(|| self.bar.set_draw_target(ProgressDrawTarget::stderr()));
        }
        if self.bar.length() != Some(total) {
            self.bar.set_length(total);
        }
        self.bar.set_position(done);
    }
}

impl Progress {
    /// The plain progress line of a stderr that is not a terminal, when it is due.
    fn line(&self, done: u64, total: u64, elapsed: Duration) {
        let Ok(mut last) = self.last_line.try_lock() else {
            return;
        };
        if last.elapsed() < self.every || done >= total {
            return;
        }
        *last = Instant::now();
        let share = done as f64 / total.max(1) as f64;
        let left = if share > 0.0 {
            format!(
                ", about {:.0} s left",
                elapsed.as_secs_f64() * (1.0 - share) / share
            )
        } else {
            String::new()
        };
        let of = match self.scenes {
            Some(n) => format!("of {n} scenes"),
            None => format!("of the samples ({done} of {total})"),
        };
        tell!(
            "progress: {:.0}% {of}, {:.0} s elapsed{left}",
            100.0 * share,
            elapsed.as_secs_f64()
        );
    }

    /// Runs `f` (which prints) with the bar out of the way.
    pub(super) fn suspend<R>(&self, f: impl FnOnce() -> R) -> R {
        self.bar.suspend(f)
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
