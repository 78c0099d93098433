//! Output: result tables (Parquet, CSV) and JSON metrics. Models never touch this module; they
//! return plain data that is turned into tables here.

pub mod table;

pub use table::{Column, Table};

use std::path::Path;

/// Write `value` as pretty JSON to `path`, creating parent folders.
pub fn write_json(path: &Path, value: &serde_json::Value) -> anyhow::Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let mut text = serde_json::to_string_pretty(value)?;
    text.push('\n');
    std::fs::write(path, text)?;
    Ok(())
}
