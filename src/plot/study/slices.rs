//! `study_slices`: the objective along each parameter, the others at their best (grid studies),
//! or every evaluation projected onto that parameter (other solvers).

use super::{label, same, short, StudyData};
use crate::plot::style;
use crate::plot::xy::{Marker, Series, XyChart};
use crate::plot::Figure;
use crate::tune::space::Scale;

/// For parameter `p`: (value, objective) of the slice through the best point, if the study has one.
pub(super) fn slice(s: &StudyData, p: usize) -> Vec<(f64, f64)> {
    let mut pts: Vec<(f64, f64)> = s
        .at_best_except(&[p])
        .into_iter()
        .filter(|&i| s.ok(i))
        .map(|i| (s.values[p][i], s.obj[0][i]))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    pts.dedup_by(|a, b| same(a.0, b.0));
    pts
}

/// The slices figure, one panel per parameter.
pub(super) fn slices(s: &StudyData) -> Figure {
    let bi = s.best.expect("caller checks");
    let cols = if s.params.len() > 1 { 2 } else { 1 };
    let mut fig = Figure::new(&format!(
        "Study {}: {} along each parameter",
        s.name, s.objectives[0]
    ))
    .columns(cols)
    .panel_height(400);
    let log = s.log_obj(0);
    for (p, param) in s.params.iter().enumerate() {
        let sl = slice(s, p);
        let mut c = XyChart::new(&label(param), &s.obj_label(0));
        if param.scale == Scale::Log {
            c = c.x_log();
        }
        if s.grid && sl.len() >= 2 {
            c = c
                .caption(&format!("{} (others at the best)", short(param)))
                .series(
                    Series::line("slice", sl)
                        .color(style::color(0))
                        .marker(Marker::Circle),
                );
        } else {
            let all: Vec<(f64, f64)> = (0..s.id.len())
                .filter(|&i| s.ok(i))
                .map(|i| (s.values[p][i], s.obj[0][i]))
                .collect();
            c = c
                .caption(&format!("{} (every evaluation)", short(param)))
                .series(Series::points("evaluation", all, Marker::Ring).size(3));
        }
        c = c
            .series(
                Series::points(
                    "best",
                    vec![(s.values[p][bi], s.obj[0][bi])],
                    Marker::Square,
                )
                .color(style::color(6))
                .size(5),
            )
            .vline(s.values[p][bi], "");
        if log {
            c = c.y_log();
        }
        fig = fig.panel(c);
    }
    fig
}
