//! The morning report: `report.html`, one self-contained page per study (the answer first, what
//! ran, every evaluation in a sortable, filterable table, the figures, the sensitivity results)
//! and per `reproduce` folder (the claims table, every figure, run times). It is written at the
//! end of `study`, `merge` and `reproduce`, and by `rehabtune report DIR` for any existing
//! folder or tree of them.
//!
//! Like [`crate::plot`], the pages are built from the files a run left on disk (`summary.json`,
//! `best.toml`, `evaluations.parquet`, `sensitivity.parquet`, `figures/*.svg`); the models never
//! depend on this module. The one evaluation a study page may run is the start point's, through
//! the study's own evaluator, when no logged evaluation sits exactly there. A page is one file:
//! inline CSS, vanilla JavaScript (the table only), inline SVG; no external URL, no network.

pub mod captions;
pub mod evaluations;
pub mod html;
pub mod reproduce;
pub mod run;
pub mod study;
mod study_ran;
pub mod summary;

use std::path::{Path, PathBuf};

/// File name of the page inside a folder.
pub const REPORT_FILE: &str = "report.html";

/// What a folder holds, as far as reports go.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A tuning study (`evaluations.parquet`).
    Study,
    /// The output of `reproduce` (`summary.json` with the claims).
    Reproduce,
    /// One simulation run (`metrics.json`).
    Run,
}

/// The kind of folder `dir` is, if any.
pub fn kind(dir: &Path) -> Option<Kind> {
    if crate::plot::study::is_study(dir) {
        Some(Kind::Study)
    } else if reproduce::is_reproduce(dir) {
        Some(Kind::Reproduce)
    } else if dir.join("metrics.json").is_file() {
        Some(Kind::Run)
    } else {
        None
    }
}

/// Write `dir/report.html` for the study, reproduce folder or run in `dir`; `None` if `dir` is
/// none of them. The page is written beside and renamed over the old one, so a failed write
/// leaves the previous page.
pub fn write_folder(dir: &Path) -> anyhow::Result<Option<PathBuf>> {
    let html = match kind(dir) {
        Some(Kind::Study) => study::page(dir)?,
        Some(Kind::Reproduce) => reproduce::page(dir, None)?,
        Some(Kind::Run) => run::page(dir)?,
        None => return Ok(None),
    };
    save(dir, &html).map(Some)
}

/// Write `html` as `dir/report.html` (through a temporary file and a rename).
pub fn save(dir: &Path, html: &str) -> anyhow::Result<PathBuf> {
    let path = dir.join(REPORT_FILE);
    let tmp = dir.join(".report.html.partial");
    std::fs::write(&tmp, html).map_err(|e| anyhow::anyhow!("writing {}: {e}", tmp.display()))?;
    std::fs::rename(&tmp, &path).map_err(|e| anyhow::anyhow!("writing {}: {e}", path.display()))?;
    Ok(path)
}

/// After a run: write the folder's page; a page that cannot be written is a warning, not a
/// failed run (its tables are on disk; `rehabtune report DIR` retries). Fails only when stdout
/// is closed ([`crate::output::console::ClosedStdout`]).
pub fn write_after_run(dir: &Path) -> anyhow::Result<()> {
    match write_folder(dir) {
        Ok(Some(p)) => crate::outln!("report {}", p.display()),
        Ok(None) => {}
        Err(e) => eprintln!("warning: report not written: {e:#} (retry with `rehabtune report`)"),
    }
    Ok(())
}

/// Write the page of `dir` and of every folder below it (a `reproduce` folder's page covers its
/// experiments). A folder that fails does not stop the others; the call fails afterwards,
/// naming each, or if no folder under `dir` could hold a page.
pub fn report_tree(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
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
            "wrote {} pages, but could not write:\n{}",
            files.len(),
            errors.join("\n")
        );
    }
    anyhow::ensure!(
        !files.is_empty(),
        "no study, reproduce folder or run under {} (expected evaluations.parquet, summary.json \
         with claims, or metrics.json)",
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
    let k = kind(dir);
    match write_folder(dir) {
        Ok(f) => files.extend(f),
        Err(e) => errors.push(format!("  {}: {e:#}", dir.display())),
    }
    if k == Some(Kind::Reproduce) {
        return Ok(());
    }
    let subs = crate::output::result_subfolders(dir, seen)?;
    for s in &subs {
        walk(s, files, errors, seen)?;
    }
    Ok(())
}

/// The SVG figures of a folder (`dir/figures/*.svg`), sorted by name.
pub fn svg_figures(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(crate::plot::figures_dir(dir))
        .map(|rd| {
            rd.filter_map(|e| e.ok())
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|e| e == "svg"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// The figures section of a folder: each SVG inline with its caption, or why it is missing.
pub fn figures_html(dir: &Path) -> String {
    let figs = svg_figures(dir);
    if figs.is_empty() {
        return format!(
            "<p>No figures in {} (draw them with <code>rehabtune plot {}</code>).</p>\n",
            html::esc(&crate::plot::figures_dir(dir).display().to_string()),
            html::esc(&dir.display().to_string())
        );
    }
    let mut s = String::new();
    for f in figs {
        let stem = f
            .file_stem()
            .map_or(String::new(), |s| s.to_string_lossy().into_owned());
        match html::figure(&f, &captions::caption(&stem)) {
            Ok(h) => s.push_str(&h),
            Err(e) => s.push_str(&format!(
                "<p class=\"warn\">{}</p>\n",
                html::esc(&format!("{e:#}"))
            )),
        }
    }
    s
}
