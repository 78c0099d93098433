//! A refused study file ([`StudyError`]: the file, the line and key where known, what is wrong)
//! and how a key's line is found in the file's text ([`find_line`]).

use std::path::PathBuf;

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
}
