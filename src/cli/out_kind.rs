//! What an `--out` folder already holds, so that no command writes into a folder that holds
//! another kind of result: `study` (and `--polish`) into a study folder only, `race` into a race
//! folder, `simulate` into a run folder, `reproduce` into a `reproduce` folder; each may
//! continue its own kind (`--resume`, a re-run), and refuses (exit 2, before anything is
//! written) a non-empty folder of another kind or of unknown files, naming the folder and what
//! it holds. Hidden entries and `*.toml` files (a study or configuration file kept beside its
//! results, as `race` keeps a run's `study.toml`) do not count.

use std::path::{Path, PathBuf};

use super::study::UsageError;
use crate::tune::log::LOG_FILE;

/// The kinds of result folders the commands write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutKind {
    /// A study (`study`, `merge`): `evaluations.jsonl`, `evaluations.parquet`.
    Study,
    /// A race: `race.json`, run folders `<solver>/seed-<k>/`.
    Race,
    /// One `simulate` run: `metrics.json`, `timeseries.parquet`.
    Run,
    /// The output of `reproduce`: `summary.json` with the claims.
    Reproduce,
}

impl OutKind {
    /// The kind as a phrase of a message.
    pub fn name(self) -> &'static str {
        match self {
            OutKind::Study => "a study folder",
            OutKind::Race => "a race folder",
            OutKind::Run => "a simulation run folder",
            OutKind::Reproduce => "a `reproduce` folder",
        }
    }
}

/// The entries of `dir` that count: not hidden, not a `*.toml` file.
fn entries(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.path()).collect())
        .unwrap_or_default();
    v.retain(|p| {
        let name = p.file_name().map(|n| n.to_string_lossy().to_string());
        let name = name.unwrap_or_default();
        !(name.starts_with('.') || (p.is_file() && name.ends_with(".toml")))
    });
    v.sort();
    v
}

/// A race's run folder below `dir`: `dir/<solver>/seed-<k>/`.
fn has_race_runs(dir: &Path) -> bool {
    entries(dir).iter().filter(|p| p.is_dir()).any(|s| {
        entries(s).iter().any(|r| {
            r.is_dir()
                && r.file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with("seed-"))
        })
    })
}

/// What `dir` holds: `None` if it is missing or holds nothing that counts; else the kind (or
/// `None` inside: unknown files) and the file that shows it.
pub fn holds(dir: &Path) -> Option<(Option<OutKind>, PathBuf)> {
    let found = entries(dir);
    let first = found.first()?.clone();
    let file = |name: &str| Some(dir.join(name)).filter(|p| p.exists());
    let kind = if let Some(f) = file("race.json").or_else(|| file("race.parquet")) {
        (Some(OutKind::Race), f)
    } else if crate::report::reproduce::is_reproduce(dir) {
        (Some(OutKind::Reproduce), dir.join("summary.json"))
    } else if let Some(f) = file(LOG_FILE).or_else(|| file("evaluations.parquet")) {
        (Some(OutKind::Study), f)
    } else if let Some(f) = file("metrics.json").or_else(|| file("timeseries.parquet")) {
        (Some(OutKind::Run), f)
    } else if has_race_runs(dir) {
        (Some(OutKind::Race), first)
    } else {
        (None, first)
    };
    Some(kind)
}

/// `dir` holds run folders and nothing else.
fn only_runs(dir: &Path) -> bool {
    entries(dir)
        .iter()
        .all(|p| p.is_dir() && matches!(holds(p), Some((Some(OutKind::Run), _))))
}

/// Refuse an `--out` that holds something other than `want` (or unknown files).
pub fn check_kind(out: &Path, want: OutKind) -> Result<(), UsageError> {
    match holds(out) {
        None => Ok(()),
        Some((Some(k), _)) if k == want => Ok(()),
        // A `reproduce` stopped before its summary: only its experiments' run folders.
        Some((None, _)) if want == OutKind::Reproduce && only_runs(out) => Ok(()),
        Some((k, shown)) => Err(UsageError(format!(
            "--out {}: the folder holds {} ({}), not {}; refusing to write into it: choose \
             another folder",
            out.display(),
            k.map_or("other files", OutKind::name),
            shown.display(),
            want.name()
        ))),
    }
}

/// `path` made absolute with its links resolved, as far as it exists (the rest appended): a
/// folder that is yet to be created compares with existing ones.
pub fn resolved(path: &Path) -> PathBuf {
    let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut cur = abs.as_path();
    loop {
        if let Ok(c) = std::fs::canonicalize(cur) {
            return rest.iter().rev().fold(c, |p, r| p.join(r));
        }
        match (cur.parent(), cur.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_os_string());
                cur = parent;
            }
            _ => return abs,
        }
    }
}

/// Refuse an `--out` that is one of `inputs` or lies inside one (`merge` would write into what
/// it reads).
pub fn check_outside(out: &Path, inputs: &[PathBuf]) -> Result<(), UsageError> {
    let o = resolved(out);
    for i in inputs {
        if o.starts_with(resolved(i)) {
            return Err(UsageError(format!(
                "--out {}: inside the input folder {}; refusing to write into an input: \
                 choose a folder outside every input",
                out.display(),
                i.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_folder_is_the_kind_its_files_show() {
        let d = std::env::temp_dir().join(format!("rehabtune-outkind-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        assert!(holds(&d).is_none());
        std::fs::write(d.join("study.toml"), "").unwrap();
        std::fs::write(d.join(".hidden"), "").unwrap();
        assert!(
            holds(&d).is_none(),
            "a study file and hidden files do not count"
        );
        assert!(check_kind(&d, OutKind::Run).is_ok());
        std::fs::write(d.join("metrics.json"), "{}").unwrap();
        assert_eq!(holds(&d).unwrap().0, Some(OutKind::Run));
        let e = check_kind(&d, OutKind::Study).unwrap_err().0;
        assert!(
            e.contains("a simulation run folder") && e.contains("metrics.json"),
            "{e}"
        );
        std::fs::write(d.join(LOG_FILE), "").unwrap();
        assert_eq!(holds(&d).unwrap().0, Some(OutKind::Study));
        let inner = d.join("a/b");
        assert!(check_outside(&inner, std::slice::from_ref(&d)).is_err());
        assert!(check_outside(&d.join("../elsewhere"), std::slice::from_ref(&d)).is_ok());
        let _ = std::fs::remove_dir_all(&d);
    }
}
