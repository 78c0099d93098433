//! `study_pareto` (two objectives): every feasible evaluation, the non-dominated front, the
//! best point of the first objective.

use std::path::Path;

use super::StudyData;
use crate::plot::data::Frame;
use crate::plot::scatter::{pareto_front, Scatter};
use crate::plot::xy::Marker;
use crate::plot::Figure;

/// The Pareto figure of a two-objective study.
pub(super) fn pareto(s: &StudyData, dir: &Path) -> anyhow::Result<Figure> {
    let all: Vec<(f64, f64)> = (0..s.id.len())
        .filter(|&i| s.ok(i))
        .map(|i| (s.obj[0][i], s.obj[1][i]))
        .collect();
    let front = match Frame::read(&dir.join("pareto.parquet")) {
        Ok(f) => {
            let mut v: Vec<(f64, f64)> = f
                .f64(&s.objectives[0])?
                .into_iter()
                .zip(f.f64(&s.objectives[1])?)
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        }
        Err(_) => pareto_front(&all),
    };
    let mut sc = Scatter::new(&s.obj_label(0), &s.obj_label(1))
        .caption(&format!(
            "{} feasible evaluations and their non-dominated front",
            all.len()
        ))
        .group("evaluation", all, Marker::Ring)
        .front(&format!("Pareto front ({} points)", front.len()), &front);
    if let Some(b) = s.best {
        sc = sc.highlight(
            &format!("best {}", s.objectives[0]),
            (s.obj[0][b], s.obj[1][b]),
        );
    }
    if s.log_obj(1) {
        sc = sc.y_log();
    }
    Ok(Figure::new(&format!("Study {}: Pareto front", s.name))
        .panel(sc.build())
        .panel_height(560))
}
