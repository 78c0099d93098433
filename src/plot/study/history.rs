//! `study_history`: the objective of every evaluation in id order and the best so far (failed,
//! diverged and infeasible evaluations as crosses along the top edge).

use super::StudyData;
use crate::plot::style;
use crate::plot::xy::{Marker, Series, XyChart};
use crate::plot::Figure;

/// The history figure, one panel per objective.
pub(super) fn history(s: &StudyData) -> Figure {
    let mut fig = Figure::new(&format!("Study {}: optimisation history", s.name));
    for k in 0..s.objectives.len() {
        let ok: Vec<(f64, f64)> = (0..s.id.len())
            .filter(|&i| s.ok(i))
            .map(|i| (s.id[i], s.obj[k][i]))
            .collect();
        let mut best = Vec::new();
        let mut cur = f64::INFINITY;
        for &(x, y) in &ok {
            if y < cur {
                if let Some(&(_, prev)) = best.last() {
                    best.push((x, prev));
                }
                cur = y;
                best.push((x, y));
            }
        }
        if let (Some(&(_, y)), Some(last)) = (best.last(), s.id.last()) {
            best.push((*last, y));
        }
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
