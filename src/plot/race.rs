//! `race`: the figure of a solver race (`rehabtune race`), drawn from `race_history.parquet` and
//! `race.json`: the best objective so far against the number of evaluations, one line per solver
//! (the median over its seeds) in a shaded band from the lowest to the highest seed; a log y axis
//! when the values span more than two decades, as in the study history.

use std::path::{Path, PathBuf};

use super::data::{read_json, Frame};
use super::style;
use super::xy::{Series, XyChart};
use super::Figure;

/// Is `dir` a race folder?
pub fn is_race(dir: &Path) -> bool {
    dir.join("race_history.parquet").is_file() && dir.join("race.json").is_file()
}

/// Draw `out/race.png` and `out/race.svg` from the race folder `dir`; returns the files.
pub fn draw(dir: &Path, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let meta = read_json(&dir.join("race.json"))?;
    let h = Frame::read(&dir.join("race_history.parquet"))?;
    let solver = h.str("solver")?;
    let k = h.f64("evaluations")?;
    let [med, lo, hi] = ["best_median", "best_min", "best_max"].map(|c| h.f64(c));
    let (med, lo, hi) = (med?, lo?, hi?);
    let objective = meta["objective"].as_str().unwrap_or("objective");
    let seeds = meta["seeds"].as_array().map_or(0, Vec::len);
    let name = meta["study_file"]
        .as_str()
        .and_then(|f| Path::new(f).file_stem())
        .map_or_else(
            || super::gait::run_name(dir),
            |s| s.to_string_lossy().into(),
        );
    let positive = lo.iter().all(|v| *v > 0.0);
    let span = hi.iter().copied().fold(f64::NEG_INFINITY, f64::max)
        / lo.iter().copied().fold(f64::INFINITY, f64::min);
    let mut c = XyChart::new(
        "evaluations",
        &format!(
            "best {objective} so far ({})",
            super::study::objective_unit(objective)
        ),
    )
    .caption(&format!(
        "median over {seeds} seeds, band: lowest to highest seed; {} per run",
        per_run(&meta)
    ));
    let order: Vec<String> = meta["solvers"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|s| s.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    for (j, s) in order.iter().enumerate() {
        let rows: Vec<usize> = (0..solver.len()).filter(|&i| &solver[i] == s).collect();
        let color = style::color(j);
        c = c
            .band(rows.iter().map(|&i| (k[i], lo[i], hi[i])).collect(), color)
            .series(
                Series::line(s, rows.iter().map(|&i| (k[i], med[i])).collect())
                    .color(color)
                    .width(2),
            );
    }
    if positive && span > 100.0 {
        c = c.y_log();
    }
    Figure::new(&format!("Race {name}: best so far against evaluations"))
        .panel(c)
        .save(out, "race")
}

/// A race's budget per run from its `race.json`: "1000 evaluations", "15 s of wall time".
fn per_run(meta: &serde_json::Value) -> String {
    match (meta["budget"].as_u64(), meta["wall_clock"].as_f64()) {
        (Some(b), None) => format!("{b} evaluations"),
        (None, Some(w)) => format!("{w} s of wall time"),
        (Some(b), Some(w)) => format!("{w} s of wall time or {b} evaluations"),
        (None, None) => "no budget".into(),
    }
}
