//! A refused study file ([`StudyError`]: the file, the line and key where known, what is wrong)
//! and how a key's line is found in the file's text ([`find_line`], [`find_case_line`]; [`At`]
//! builds the error of a key from both).

use std::path::{Path, PathBuf};

/// A refused study file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}{}: {}{message}", file.display(), line.map(|l| format!(":{l}")).unwrap_or_default(), key.as_ref().map(|k| format!("key `{k}`: ")).unwrap_or_default())]
pub struct StudyError {
    /// The study file.
    pub file: PathBuf,
    /// 1-based line, where known.
    pub line: Option<usize>,
    /// The key, where known.
    pub key: Option<String>,
    /// What is wrong.
    pub message: String,
}

/// The line (1-based) of `key = …` inside the `n`-th occurrence of table `table` (`budget`,
/// `parameter`, … ; empty for the top level), if it can be found.
pub fn find_line(text: &str, table: &str, n: usize, key: &str) -> Option<usize> {
    let mut current = String::new();
    let mut seen: std::collections::HashMap<String, usize> = Default::default();
    let mut occurrence = 0usize;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim();
        if let Some(h) = t.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            current = h.trim().to_string();
            let c = seen.entry(current.clone()).or_default();
            occurrence = *c;
            *c += 1;
            continue;
        }
        if let Some(h) = t.strip_prefix('[').and_then(|r| r.split(']').next()) {
            current = h.trim().to_string();
            occurrence = 0;
            continue;
        }
        if current == table && occurrence == n {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim() == key {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}

/// The line (1-based) of the `n`-th `[[table]]` header (`population.case`), or of `[table]`.
pub(super) fn find_case_line(text: &str, table: &str, n: usize) -> Option<usize> {
    let header = format!("[[{table}]]");
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == header)
        .nth(n)
        .or_else(|| {
            let single = format!("[{table}]");
            text.lines().enumerate().find(|(_, l)| l.trim() == single)
        })
        .map(|(i, _)| i + 1)
}

/// The study file being read, to which its errors point.
#[derive(Debug, Clone, Copy)]
pub(super) struct At<'a> {
    /// The file as given.
    pub path: &'a Path,
    /// Its text.
    pub text: &'a str,
}

impl At<'_> {
    /// The error of `key` in the `n`-th `table` (empty: the top level), reported as `full_key`.
    pub fn err(
        &self,
        table: &str,
        n: usize,
        key: &str,
        full_key: impl Into<String>,
        message: impl Into<String>,
    ) -> StudyError {
        self.line(find_line(self.text, table, n, key), full_key, message)
    }

    /// The error of `key` at a line found otherwise (or none).
    pub fn line(
        &self,
        line: Option<usize>,
        key: impl Into<String>,
        message: impl Into<String>,
    ) -> StudyError {
        StudyError {
            file: self.path.to_path_buf(),
            line,
            key: Some(key.into()),
            message: message.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_of_keys() {
        let t = "system = \"x\"\n[[parameter]]\nkey = \"a\"\n[[parameter]]\nkey = \"b\"\nlower = 3\n[budget]\nmax_evaluations = -1\n";
        assert_eq!(find_line(t, "parameter", 1, "lower"), Some(6));
        assert_eq!(find_line(t, "budget", 0, "max_evaluations"), Some(8));
        assert_eq!(find_line(t, "", 0, "system"), Some(1));
    }

    #[test]
    fn lines_of_tables() {
        let t = "[population]\nsize = 2\n[[population.case]]\na = 1\n[[population.case]]\nb = 2\n";
        assert_eq!(find_case_line(t, "population.case", 1), Some(5));
        assert_eq!(find_case_line(t, "population", 0), Some(1));
        assert_eq!(find_case_line(t, "budget", 0), None);
        let at = At {
            path: Path::new("s.toml"),
            text: t,
        };
        let e = at.err("population.case", 1, "b", "population.case[1].b", "no");
        assert_eq!(
            (e.line, e.key.as_deref()),
            (Some(6), Some("population.case[1].b"))
        );
        assert_eq!(e.to_string(), "s.toml:6: key `population.case[1].b`: no");
    }
}
