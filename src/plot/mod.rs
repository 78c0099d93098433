//! Figures: paper-style plots of runs and studies, drawn with plotters into PNG and SVG from the
//! tables on disk, so that `rehabtune plot DIR` redraws them without simulating again.
//!
//! Building blocks, one concept per file: [`style`] (embedded font, sizes, palette, line
//! conventions), [`dash`] (patterned polylines), [`xy`] (the generic line/marker chart, its
//! series in [`series`] and point shapes in [`marker`]),
//! [`heatmap`], [`scatter`] (scatter and Pareto charts), [`figure`] (titled panel grids and
//! file output) and [`raster`] (text rasterisation for PNG). The figures of each system live in [`gait`] and [`bws`], those of tuning studies in [`study`] and of solver races in [`race`]. Like [`crate::output`], this module
//! only reads what the models wrote; the models never depend on it.

pub mod bws;
pub mod dash;
pub mod data;
pub mod figure;
pub mod full;
pub mod gait;
pub mod heatmap;
pub mod marker;
pub mod race;
pub mod raster;
pub mod scatter;
pub mod series;
pub mod study;
pub mod style;
pub mod xy;

use std::path::{Path, PathBuf};

pub use figure::{Figure, Panel};
pub use heatmap::Heatmap;
pub use scatter::Scatter;
pub use xy::{Marker, Series, XyChart};

/// The folder figures of the run or study in `dir` are written to.
pub fn figures_dir(dir: &Path) -> PathBuf {
    dir.join("figures")
}

/// Draw the figures of the run or study in `dir` itself (not its subfolders) into
/// `dir/figures`; returns the files written (empty if `dir` holds no known tables).
pub fn draw_folder(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let out = figures_dir(dir);
    let mut files = Vec::new();
    if gait::is_gait_run(dir) {
        files.extend(gait::draw(dir, &out)?);
    } else if bws::is_bws_run(dir) {
        files.extend(bws::draw(dir, &out)?);
    }
    if full::is_full_run(dir) {
        files.extend(full::draw(dir, &out)?);
    }
    if study::is_study(dir) {
        files.extend(study::draw(dir, &out)?);
    }
    if race::is_race(dir) {
        files.extend(race::draw(dir, &out)?);
    }
    Ok(files)
}

/// Draw every figure under `dir`: its own and those of every subfolder holding a run or a study.
/// A folder that cannot be drawn does not stop the others; the call fails afterwards, naming
/// every such folder, or if nothing under `dir` could be drawn.
pub fn plot_tree(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    anyhow::ensure!(dir.is_dir(), "{} is not a folder", dir.display());
    let mut files = Vec::new();
    let mut errors = Vec::new();
    walk(
        dir,
        &mut files,
        &mut errors,
        &mut crate::output::Seen::from_root(dir),
    )?;
    if !errors.is_empty() {
        anyhow::bail!(
            "drew {} files, but could not draw:\n{}",
            files.len(),
            errors.join("\n")
        );
    }
    anyhow::ensure!(
        !files.is_empty(),
        "no run or study tables found under {} (expected timeseries.parquet and cycles.parquet, \
         timeseries.parquet and metrics.json, or evaluations.parquet)",
        dir.display()
    );
    Ok(files)
}

fn walk(
    dir: &Path,
    files: &mut Vec<PathBuf>,
    errors: &mut Vec<String>,
    seen: &mut crate::output::Seen,
) -> anyhow::Result<()> {
    match draw_folder(dir) {
        Ok(f) => files.extend(f),
        Err(e) => errors.push(format!("  {}: {e:#}", dir.display())),
    }
    let subs = crate::output::result_subfolders(dir, seen)?;
    for s in &subs {
        walk(s, files, errors, seen)?;
    }
    // Figures that compare sibling runs (e.g. with and without position control).
    match bws::draw_comparisons(&subs, &figures_dir(dir)) {
        Ok(f) => files.extend(f),
        Err(e) => errors.push(format!("  {} (comparisons): {e:#}", dir.display())),
    }
    Ok(())
}
