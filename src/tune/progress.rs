//! The progress line of a running study on stderr, drawn by `indicatif`: a bar of the
//! evaluations done out of the planned number (a spinner when the plan is open-ended), their
//! rate, the time left and the best objective so far. The bar is drawn only when stderr is a
//! terminal; off a terminal (a Slurm task log, `nohup`, a pipe) the same facts are a plain line
//! (`progress: 120/400 evaluations, 3.2/s, ETA 1m 27s, best 1.234568e-2`) at most every
//! [`Progress::lines_every`] seconds (`--progress-every`, default 60) and once at the end.
//! Never with `--quiet`. It reads the evaluator's counts and decides nothing, so it cannot
//! change a result.

use std::io::IsTerminal;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The default interval of the plain progress lines off a terminal, s.
pub const DEFAULT_LINES_EVERY: f64 = 60.0;

/// The progress of a study's evaluations.
#[derive(Debug, Clone)]
pub struct Progress {
    bar: ProgressBar,
    /// Plain lines on stderr (off a terminal): their state.
    lines: Option<Arc<Mutex<Lines>>>,
}

/// The state of the plain progress lines.
#[derive(Debug)]
struct Lines {
    every: Duration,
    start: Instant,
    /// When the last line was printed (`None`: none yet).
    last: Option<Instant>,
    /// Evaluations done at the first update (resumed ones), not counted in the rate.
    first: Option<u64>,
}

impl Progress {
    /// Report progress towards `total` evaluations (0: unknown) on stderr if `enabled` and
    /// stderr is a terminal.
    /// Off a terminal, a plain line every [`DEFAULT_LINES_EVERY`] seconds at most.
    pub fn new(enabled: bool, total: u64) -> Self {
        let target = if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let mut p = Self::with_target(target, total);
        if enabled && !std::io::stderr().is_terminal() {
            p = p.with_lines(DEFAULT_LINES_EVERY);
        }
        p
    }

    /// Off a terminal, print the plain line at most every `seconds` (≥ 0, finite); no effect on
    /// a terminal or when the progress is not shown.
    pub fn lines_every(mut self, seconds: f64) -> Self {
        if self.lines.is_some() {
            self = self.with_lines(seconds);
        }
        self
    }

    /// Print plain lines (to stderr) at most every `seconds`, whatever stderr is.
    pub fn with_lines(mut self, seconds: f64) -> Self {
        self.lines = Some(Arc::new(Mutex::new(Lines {
            every: Duration::from_secs_f64(seconds.max(0.0)),
            start: Instant::now(),
            last: None,
            first: None,
        })));
        self
    }

    /// The plain line of `done` evaluations (at the `end`: always due); `None` if no line is
    /// due or none are printed.
    fn line(&self, done: u64, end: bool) -> Option<String> {
        let lines = self.lines.as_ref()?;
        let mut l = lines.lock().expect("progress lock");
        let now = Instant::now();
        let first = *l.first.get_or_insert(done);
        let due = end
            || l.last
                .map_or(now - l.start >= l.every, |t| now - t >= l.every);
        if !due {
            return None;
        }
        l.last = Some(now);
        let secs = (now - l.start).as_secs_f64();
        let rate = if secs > 0.0 {
            done.saturating_sub(first) as f64 / secs
        } else {
            0.0
        };
        let best = self.bar.message();
        Some(match self.bar.length() {
            Some(total) => {
                let left = total.saturating_sub(done);
                let eta = if end || left == 0 {
                    "done".to_string()
                } else if rate > 0.0 {
                    format!("ETA {}", clock(left as f64 / rate))
                } else {
                    "ETA -".to_string()
                };
                format!("progress: {done}/{total} evaluations, {rate:.2}/s, {eta}, {best}")
            }
            None => format!(
                "progress: {done} evaluations, {rate:.2}/s, {} elapsed, {best}",
                clock(secs)
            ),
        })
    }

    /// Report to `target` (tests draw to a hidden target and read the bar's state).
    pub fn with_target(target: ProgressDrawTarget, total: u64) -> Self {
        const BAR: &str = "evaluations {pos}/{len} {wide_bar} {per_sec}  ETA {eta}  {msg}";
        const SPINNER: &str = "{spinner} evaluations {pos}  {per_sec}  {elapsed}  {msg}";
        // Parsed once per process: an unlogged evaluation (one `evaluate` from Python) builds
        // a hidden progress bar, and parsing its template cost more than the rest of its setup.
        static STYLES: std::sync::OnceLock<[ProgressStyle; 2]> = std::sync::OnceLock::new();
        let [bar, spinner] = STYLES.get_or_init(|| {
            [BAR, SPINNER]
                .map(|t| ProgressStyle::with_template(t).expect("the templates are valid"))
        });
        let (len, style) = if total > 0 {
            (Some(total), bar.clone())
        } else {
            (None, spinner.clone())
        };
        let bar = ProgressBar::with_draw_target(len, target).with_style(style);
        bar.set_message("best -");
        Progress { bar, lines: None }
    }

    /// `done` evaluations so far, the best (first) objective among them `best`.
    pub fn update(&self, done: u64, best: Option<f64>) {
        if let Some(b) = best {
            self.bar.set_message(format!("best {b:.6e}"));
        }
        self.bar.set_position(done);
        if let Some(line) = self.line(done, false) {
            eprintln!("{line}");
        }
    }

    /// The study's end: the final counts stay on the terminal (or are the last plain line).
    pub fn finish(&self, done: u64, best: Option<f64>) {
        if let Some(b) = best {
            self.bar.set_message(format!("best {b:.6e}"));
        }
        self.bar.set_position(done);
        if let Some(line) = self.line(done, true) {
            eprintln!("{line}");
        }
        self.bar.finish();
    }

    /// Evaluations done so far.
    pub fn position(&self) -> u64 {
        self.bar.position()
    }

    /// The message after the bar (`best …`).
    pub fn message(&self) -> String {
        self.bar.message()
    }

    /// The planned number of evaluations, if known.
    pub fn total(&self) -> Option<u64> {
        self.bar.length()
    }
}

/// `seconds` as `1h 02m`, `3m 07s` or `42s`.
fn clock(seconds: f64) -> String {
    let s = seconds.max(0.0).round() as u64;
    match (s / 3600, s / 60 % 60, s % 60) {
        (0, 0, s) => format!("{s}s"),
        (0, m, s) => format!("{m}m {s:02}s"),
        (h, m, _) => format!("{h}h {m:02}m"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_best_so_far() {
        let p = Progress::with_target(ProgressDrawTarget::hidden(), 40);
        assert_eq!((p.position(), p.total()), (0, Some(40)));
        assert_eq!(p.message(), "best -");
        p.update(3, Some(0.25));
        p.update(4, None);
        assert_eq!(p.position(), 4);
        assert_eq!(p.message(), "best 2.500000e-1");
        p.finish(40, Some(1e-3));
        assert_eq!(
            (p.position(), p.message().as_str()),
            (40, "best 1.000000e-3")
        );
        assert_eq!(Progress::new(false, 0).total(), None);
    }

    #[test]
    fn plain_lines_say_done_of_planned_rate_eta_and_best() {
        let p = Progress::with_target(ProgressDrawTarget::hidden(), 40).with_lines(0.0);
        p.bar.set_message("best 2.5e-1");
        let l = p.line(10, false).expect("due at once with a 0 s interval");
        assert!(l.starts_with("progress: 10/40 evaluations, "), "{l}");
        assert!(l.contains("/s, ETA ") && l.ends_with("best 2.5e-1"), "{l}");
        assert!(p.line(40, true).unwrap().contains("40/40 evaluations"));
        let slow = Progress::with_target(ProgressDrawTarget::hidden(), 0).with_lines(3600.0);
        assert_eq!(slow.line(1, false), None, "not due before its interval");
        assert!(
            slow.line(2, true).unwrap().contains("2 evaluations"),
            "the end always prints"
        );
        assert_eq!(
            Progress::new(false, 5).line(1, true),
            None,
            "hidden: no lines"
        );
        assert_eq!(clock(3.2), "3s");
        assert_eq!(clock(187.0), "3m 07s");
        assert_eq!(clock(3720.0), "1h 02m");
    }
}
