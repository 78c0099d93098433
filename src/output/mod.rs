//! Output: result tables (Parquet, CSV) and JSON metrics. Models never touch this module; they
//! return plain data that is turned into tables here.

pub mod table;

pub use table::{Column, Table};

use std::path::Path;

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
