//! What the commands print on stdout, through [`outln!`](crate::outln) and
//! [`out!`](crate::out): a closed stdout (`rehabtune eval … | head -c 10`, `race … | true`)
//! is the error [`ClosedStdout`], which the command line turns into a quiet exit with status
//! 141 (128 + SIGPIPE, what a shell reports for a Unix tool a closed pipe stopped), never a
//! panic. An error, not a signal: a command stops where it printed, after the files it wrote
//! (each written whole through a temporary name and a rename) and before any later ones.

use std::io::Write;

/// The exit status of a command whose stdout was closed.
pub const CLOSED_STDOUT_STATUS: i32 = 141;

/// stdout was closed by its reader (a broken pipe).
#[derive(Debug, thiserror::Error)]
#[error("stdout is closed (broken pipe)")]
pub struct ClosedStdout;

/// Write `args` to stdout and flush; a broken pipe is [`ClosedStdout`], any other failure an
/// error naming stdout.
pub fn print(args: std::fmt::Arguments<'_>) -> anyhow::Result<()> {
    let mut o = std::io::stdout().lock();
    match o.write_fmt(args).and_then(|()| o.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ClosedStdout.into()),
        Err(e) => Err(anyhow::anyhow!("writing to stdout: {e}")),
    }
}

/// `println!` that returns from the enclosing function with [`ClosedStdout`] when stdout is
/// closed (the function returns an `anyhow::Result`).
#[macro_export]
macro_rules! outln {
    () => { $crate::output::console::print(format_args!("\n"))? };
    ($($t:tt)*) => { $crate::output::console::print(format_args!("{}\n", format_args!($($t)*)))? };
}

/// `print!` that returns from the enclosing function with [`ClosedStdout`] when stdout is
/// closed.
#[macro_export]
macro_rules! out {
    ($($t:tt)*) => { $crate::output::console::print(format_args!($($t)*))? };
}

/// A figure for a printed line: `x` with `precision` decimals, or `-` if it is not finite (a
/// diverged run's figures are reported by its status, never printed as NaN or inf).
pub fn fig(x: f64, precision: usize) -> String {
    if x.is_finite() {
        format!("{x:.precision$}")
    } else {
        "-".into()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn figures_that_are_not_finite_print_as_a_dash() {
        assert_eq!(super::fig(1.23456, 2), "1.23");
        assert_eq!(super::fig(f64::NAN, 2), "-");
        assert_eq!(super::fig(f64::NEG_INFINITY, 2), "-");
    }
}
