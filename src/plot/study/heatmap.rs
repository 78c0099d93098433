//! `study_heatmap_<a>__<b>`: the objective over two grid parameters, the others at their best
//! (grid studies; one file per pair).

use super::{label, same, short, StudyData};
use crate::plot::heatmap::Heatmap;
use crate::plot::style;
use crate::plot::Figure;

/// The heatmap over parameters `a` and `b`, if the grid fills enough of it.
pub(super) fn heatmap(s: &StudyData, a: usize, b: usize) -> Option<Figure> {
    let (xa, yb) = (s.levels(a), s.levels(b));
    if xa.len() < 2 || yb.len() < 2 || xa.len() > 40 || yb.len() > 40 {
        return None;
    }
    let rows = s.at_best_except(&[a, b]);
    let mut z = vec![vec![f64::NAN; xa.len()]; yb.len()];
    let mut filled = 0;
    for &i in &rows {
        let ix = xa.iter().position(|&v| same(v, s.values[a][i]))?;
        let iy = yb.iter().position(|&v| same(v, s.values[b][i]))?;
        if s.ok(i) {
            z[iy][ix] = s.obj[0][i];
            filled += 1;
        }
    }
    if filled * 2 < xa.len() * yb.len() / 2 {
        return None;
    }
    let bi = s.best?;
    let best = (
        xa.iter().position(|&v| same(v, s.values[a][bi]))?,
        yb.iter().position(|&v| same(v, s.values[b][bi]))?,
    );
    let others: Vec<String> = (0..s.params.len())
        .filter(|&p| p != a && p != b)
        .map(|p| format!("{} = {}", short(&s.params[p]), style::tick(s.values[p][bi])))
        .collect();
    let caption = if others.is_empty() {
        format!("{}; best outlined in red, grey = not ok", s.objectives[0])
    } else {
        format!(
            "{} with {} (at the best); best outlined in red, grey = not ok",
            s.objectives[0],
            others.join(", ")
        )
    };
    let log_z = s.log_obj(0);
    let h = Heatmap {
        caption: Some(caption),
        x_label: label(&s.params[a]),
        y_label: label(&s.params[b]),
        z_label: s.obj_label(0),
        xs: xa,
        ys: yb,
        z,
        best: Some(best),
        log_z,
    };
    Some(
        Figure::new(&format!(
            "Study {}: {} over {} and {}",
            s.name,
            s.objectives[0],
            short(&s.params[a]),
            short(&s.params[b])
        ))
        .panel(h)
        .panel_height(560),
    )
}
