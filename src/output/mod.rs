//! Output: result tables (Parquet, CSV) and JSON metrics. Models never touch this module; they
//! return plain data that is turned into tables here.

pub mod console;
pub mod table;

pub use table::{Column, Table};

use std::path::Path;

/// The folders a walk of a tree of results has entered, by canonical path (links resolved), so
/// that a link to a folder already seen (to itself, a parent, a sibling) is not entered again:
/// a walk of a tree with link loops ends, and visits each folder once.
#[derive(Debug, Default)]
pub struct Seen(std::collections::HashSet<std::path::PathBuf>);

impl Seen {
    /// A walk that starts at `root` (already entered).
    pub fn from_root(root: &Path) -> Self {
        let mut s = Seen::default();
        s.enter(root);
        s
    }

    /// Enter `dir`: false if it (or the folder it links to) was entered before, or cannot be
    /// resolved (a dangling link).
    pub fn enter(&mut self, dir: &Path) -> bool {
        std::fs::canonicalize(dir).is_ok_and(|c| self.0.insert(c))
    }
}

/// The subfolders of `dir` that may hold runs or studies — every folder but `figures/` — sorted
/// by name (so that walking a tree of results visits it in one order), leaving out those the
/// walk has `seen` (a link back into the tree).
pub fn result_subfolders(dir: &Path, seen: &mut Seen) -> std::io::Result<Vec<std::path::PathBuf>> {
    let mut subs: Vec<_> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_dir() && p.file_name().is_some_and(|n| n != "figures"))
        .collect();
    subs.sort();
    subs.retain(|p| seen.enter(p));
    Ok(subs)
}

/// Write a file whole or not at all: `write` fills a temporary file beside `path` (same folder,
/// so the rename cannot cross file systems), which is then renamed into place. A run stopped
/// part-way leaves the previous file (or none), never a truncated one. Parent folders are
/// created.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    use anyhow::Context;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let name = path
        .file_name()
        .ok_or_else(|| anyhow::anyhow!("{}: not a file path", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let mut file =
            std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        write(&mut file)?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("writing {}", path.display()))
}

/// Write `text` to `path` atomically ([`write_atomic`]).
pub fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    write_atomic(path, |f| Ok(f.write_all(text.as_bytes())?))
}

/// Write `value` as pretty JSON to `path` atomically, creating parent folders. Non-finite
/// numbers are written as `null` (serde_json's rule), never as NaN or infinity.
pub fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    write_text(path, &text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_writes_replace_whole_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("rehabtune-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("a.json");
        write_json(&path, &serde_json::json!({"x": f64::NAN, "y": 1.0})).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"x\": null"), "{text}");
        // A failing writer leaves the previous file and no temporary file.
        let failed = write_atomic(&path, |f| {
            use std::io::Write;
            f.write_all(b"partial")?;
            anyhow::bail!("disk full")
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.json")]);
        // Tables: NaN and infinity are written as null.
        let t = Table::new()
            .f64("a", vec![1.0, f64::NAN, f64::INFINITY])
            .with(
                "b",
                Column::OptF64(vec![Some(f64::NEG_INFINITY), None, Some(2.0)]),
            );
        let p = dir.join("t.parquet");
        t.write_parquet(&p).unwrap();
        use polars::prelude::{ParquetReader, SerReader};
        let df = ParquetReader::new(std::fs::File::open(&p).unwrap())
            .finish()
            .unwrap();
        assert_eq!(df.column("a").unwrap().null_count(), 2);
        assert_eq!(df.column("b").unwrap().null_count(), 2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
