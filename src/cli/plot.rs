//! `rehabtune plot DIR`: redraw every figure of the runs and studies under a folder from their
//! tables, without simulating again.

use std::path::PathBuf;

use clap::Args;

/// Arguments of `plot`.
#[derive(Debug, Clone, Args)]
pub struct PlotArgs {
    /// A run or study folder, or a folder of them (searched recursively).
    pub dir: PathBuf,
}

/// Run `plot`.
pub fn plot(args: &PlotArgs) -> anyhow::Result<i32> {
    if !args.dir.is_dir() {
        return Err(super::study::UsageError(format!(
            "{}: not a folder (give a run or study folder, or a folder of them)",
            args.dir.display()
        ))
        .into());
    }
    let files = crate::plot::plot_tree(&args.dir)?;
    for f in &files {
        crate::outln!("wrote {}", f.display());
    }
    Ok(0)
}
