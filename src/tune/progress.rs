//! The progress line of a running study on stderr, drawn by `indicatif`: a bar of the
//! evaluations done out of the planned number (a spinner when the plan is open-ended), their
//! rate, the time left and the best objective so far. It is drawn only when stderr is a terminal
//! (hidden in logs and pipes) and never with `--quiet`; it reads the evaluator's counts and
//! decides nothing, so it cannot change a result.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The progress of a study's evaluations.
#[derive(Debug, Clone)]
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// Report progress towards `total` evaluations (0: unknown) on stderr if `enabled` and
    /// stderr is a terminal.
    pub fn new(enabled: bool, total: u64) -> Self {
        let target = if enabled {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        Self::with_target(target, total)
    }

    /// Report to `target` (tests draw to a hidden target and read the bar's state).
    pub fn with_target(target: ProgressDrawTarget, total: u64) -> Self {
        let (len, template) = if total > 0 {
            (
                Some(total),
                "evaluations {pos}/{len} {wide_bar} {per_sec}  ETA {eta}  {msg}",
            )
        } else {
            (
                None,
                "{spinner} evaluations {pos}  {per_sec}  {elapsed}  {msg}",
            )
        };
        let style = ProgressStyle::with_template(template).expect("the templates are valid");
        let bar = ProgressBar::with_draw_target(len, target).with_style(style);
        bar.set_message("best -");
        Progress { bar }
    }

    /// `done` evaluations so far, the best (first) objective among them `best`.
    pub fn update(&self, done: u64, best: Option<f64>) {
        if let Some(b) = best {
            self.bar.set_message(format!("best {b:.6e}"));
        }
        self.bar.set_position(done);
    }

    /// The study's end: the final counts stay on the terminal.
    pub fn finish(&self, done: u64, best: Option<f64>) {
        self.update(done, best);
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
}
