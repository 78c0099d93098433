//! `study_history`: the objective of every evaluation in id order and the best so far (failed,
//! diverged and infeasible evaluations as crosses along the top edge); for merged restarts of a
//! solver study, one best-so-far curve per restart over its own evaluation ids.

use super::StudyData;
use crate::plot::style;
use crate::plot::xy::{Marker, Series, XyChart};
use crate::plot::Figure;

/// The steps of the best so far through `ok` points in id order, held to `last`.
fn best_so_far(ok: &[(f64, f64)], last: Option<f64>) -> Vec<(f64, f64)> {
    let mut best = Vec::new();
    let mut cur = f64::INFINITY;
    for &(x, y) in ok {
        if y < cur {
            if let Some(&(_, prev)) = best.last() {
                best.push((x, prev));
            }
            cur = y;
            best.push((x, y));
        }
    }
    if let (Some(&(_, y)), Some(last)) = (best.last(), last) {
        best.push((last, y));
    }
    best
}

/// Merged restarts: every restart's evaluations and its best so far, one colour per restart.
fn restart_history(s: &StudyData) -> Figure {
    let fig = Figure::new(&format!(
        "Study {}: optimisation history of each restart",
        s.name
    ));
    let mut restarts: Vec<f64> = s.restart.clone();
    restarts.sort_by(f64::total_cmp);
    restarts.dedup();
    let mut c =
        XyChart::new("evaluation id (within its restart)", &s.obj_label(0)).caption(&format!(
            "{} per evaluation and best so far, {} restarts",
            s.objectives[0],
            restarts.len()
        ));
    for (j, &k) in restarts.iter().enumerate() {
        let rows: Vec<usize> = (0..s.id.len()).filter(|&i| s.restart[i] == k).collect();
        let ok: Vec<(f64, f64)> = rows
            .iter()
            .filter(|&&i| s.ok(i))
            .map(|&i| (s.id[i], s.obj[0][i]))
            .collect();
        let last = rows
            .iter()
            .map(|&i| s.id[i])
            .fold(None, |m: Option<f64>, x| Some(m.map_or(x, |m| m.max(x))));
        let best = best_so_far(&ok, last);
        c = c
            .series(
                Series::points("", ok, Marker::Ring)
                    .color(style::color(j))
                    .size(2),
            )
            .series(
                Series::line(&format!("restart {k}"), best)
                    .color(style::color(j))
                    .width(2),
            );
    }
    if s.log_obj(0) {
        c = c.y_log();
    }
    fig.panel(c)
}

/// The history figure, one panel per objective (one panel of every restart's curves for merged
/// restarts).
pub(super) fn history(s: &StudyData) -> Figure {
    if !s.restart.is_empty() {
        return restart_history(s);
    }
    let mut fig = Figure::new(&format!("Study {}: optimisation history", s.name));
    for k in 0..s.objectives.len() {
        let ok: Vec<(f64, f64)> = (0..s.id.len())
            .filter(|&i| s.ok(i))
            .map(|i| (s.id[i], s.obj[k][i]))
            .collect();
        let best = best_so_far(&ok, s.id.last().copied());
        let top = ok.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let failed: Vec<(f64, f64)> = (0..s.id.len())
            .filter(|&i| !s.ok(i))
            .map(|i| (s.id[i], top))
            .collect();
        let mut c = XyChart::new("evaluation id", &s.obj_label(k))
            .caption(&format!("{} per evaluation", s.objectives[k]))
            .series(
                Series::points("evaluation", ok, Marker::Ring)
                    .color(style::color(0))
                    .size(3),
            )
            .series(
                Series::line("best so far", best)
                    .color(style::color(1))
                    .width(2),
            );
        if !failed.is_empty() {
            c = c.series(
                Series::points(
                    &format!("not ok ({}; drawn at the top)", failed.len()),
                    failed,
                    Marker::Cross,
                )
                .color(style::color(3))
                .size(3),
            );
        }
        if s.log_obj(k) {
            c = c.y_log();
        }
        fig = fig.panel(c);
    }
    fig
}
