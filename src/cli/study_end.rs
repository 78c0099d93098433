//! The end of a study run (`rehabtune study`, `rehabtune merge`): the sensitivity analysis of
//! its best point, its figures and the closing lines printed.

use std::path::Path;

use anyhow::Result;

use crate::tune::eval::Evaluator;
use crate::tune::log;
use crate::tune::{report, sensitivity, Study};

/// The sensitivity points of the study's best point `best` (parameter values), from their own
/// evaluator: they are not study evaluations (not logged, outside the budget), and depend only
/// on the best point and the study's seed.
pub fn analyse(study: &Study, best: &[f64]) -> Vec<sensitivity::Point> {
    let sev = Evaluator::unlogged(study);
    sensitivity::analyse(
        &sev,
        best,
        sensitivity::DELTA,
        sensitivity::SAMPLES,
        study.seed,
    )
}

/// Write `out/sensitivity.parquet`: the local sensitivity analysis of the best of `records`
/// (nothing without a feasible evaluation; `points`: already evaluated). A point that beats the
/// best is noted in `out/summary.json` and returned.
pub fn write_sensitivity(
    study: &Study,
    records: &[log::Record],
    out: &Path,
    pool: &rayon::ThreadPool,
    points: Option<Vec<sensitivity::Point>>,
) -> Result<Option<sensitivity::Better>> {
    let Some(b) = report::best(records) else {
        return Ok(None);
    };
    let pts = points.unwrap_or_else(|| pool.install(|| analyse(study, &b.params)));
    sensitivity::table(study, &pts).write_parquet(&out.join("sensitivity.parquet"))?;
    let better =
        sensitivity::better(&pts, b.objectives[0]).map(|p| sensitivity::Better::of(study, p, b));
    if let Some(better) = &better {
        sensitivity::note_summary(&out.join("summary.json"), better)?;
    }
    Ok(better)
}

/// Draw the figures of the study folder `out`. The tables are written; a figure that cannot be
/// drawn is a warning, not a failed run.
pub fn draw_figures(out: &Path) {
    if let Err(e) = crate::plot::draw_folder(out) {
        eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
    }
}

/// Print the closing lines: per phase (of a chain or a polished study) its solver, evaluations
/// and best; then the number of evaluations, how the study ended and its best; then one line per
/// parameter of the best at a bound of its range.
pub fn print_best(study: &Study, records: &[log::Record], how: &str) -> Result<()> {
    if !study.chain.is_empty() || records.iter().any(|r| r.phase != 0) {
        for p in report::phase_summary(study, records)
            .as_array()
            .into_iter()
            .flatten()
        {
            let best = p["best"]
                .as_object()
                .map_or("no feasible evaluation".into(), |b| {
                    let v = &b[&study.objectives[0].name];
                    format!("best #{}: {} = {v}", b["id"], study.objectives[0].name)
                });
            crate::outln!(
                "phase {} ({}): {} evaluations; {best}",
                p["phase"],
                p["solver"].as_str().unwrap_or(""),
                p["evaluations"]
            );
        }
    }
    match report::best(records) {
        Some(b) => {
            let params: Vec<String> = study
                .space
                .params
                .iter()
                .zip(&b.params)
                .map(|(p, v)| format!("{}={v}", p.key))
                .collect();
            let mut restart = b.restart.map_or(String::new(), |k| format!("restart {k} "));
            if b.phase != 0 {
                restart.push_str(&format!("phase {} ", b.phase));
            }
            crate::outln!(
                "{} evaluations ({how}); best {restart}#{}: {} = {} at {}",
                records.len(),
                b.id,
                study.objectives[0].name,
                b.objectives[0],
                params.join(" ")
            );
            for note in report::bound_notes(study, &b.params) {
                crate::outln!("  {note}");
            }
        }
        None => crate::outln!(
            "{} evaluations ({how}); no feasible evaluation",
            records.len()
        ),
    }
    Ok(())
}
