//! `rehabtune report DIR`: write `report.html` for the study, `reproduce` folder or run in a
//! folder, or for every one below it, from the files on disk.

use std::path::PathBuf;

use clap::Args;

/// Arguments of `report`.
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// A study, `reproduce` or run folder, or a folder of them (searched recursively).
    pub dir: PathBuf,
}

/// Run `report`; a path that is not a folder is bad input (exit 2).
pub fn run(args: &ReportArgs) -> anyhow::Result<i32> {
    if !args.dir.is_dir() {
        return Err(super::study::UsageError(format!(
            "{}: not a folder (give a study, `reproduce` or run folder, or a folder of them)",
            args.dir.display()
        ))
        .into());
    }
    for f in crate::report::report_tree(&args.dir)? {
        crate::outln!("wrote {}", f.display());
    }
    Ok(0)
}
