//! `study_sensitivity`: every one-parameter slice around the best point on one plot, each
//! parameter's offset from the best as a fraction of its range (for non-grid studies: the
//! evaluations whose other parameters lie within ±10 % of their range of the best); or, when
//! the study left `sensitivity.parquet`, its one-at-a-time moves and Monte-Carlo cloud — with
//! the feasible point that beats the best, if any, marked and named in the title and caption
//! (the best is then not a local optimum).

use super::slices::slice;
use super::{short, StudyData};
use crate::plot::data::Frame;
use crate::plot::style::{self, Dash};
use crate::plot::xy::{Marker, Series, XyChart};
use crate::plot::Figure;

/// Half-width of the neighbourhood of the best point used for the sensitivity of non-grid studies,
/// as a fraction of each parameter's range.
const NEIGHBOURHOOD: f64 = 0.1;

/// The sensitivity figure from the study's own evaluations, if any parameter has two points.
pub(super) fn sensitivity(s: &StudyData) -> Option<Figure> {
    let bi = s.best?;
    let dashes = [Dash::Solid, Dash::Dashed, Dash::DashDot, Dash::Dotted];
    let markers = [Marker::Circle, Marker::Square, Marker::Triangle];
    let mut c = XyChart::new(
        "offset from the best (fraction of the range; log-scaled parameters in log)",
        &s.obj_label(0),
    );
    let mut any = false;
    let mut exact_only = true;
    for (p, param) in s.params.iter().enumerate() {
        let u0 = param.unit(s.values[p][bi]);
        let exact: Vec<(f64, f64)> = slice(s, p)
            .into_iter()
            .map(|(v, y)| (param.unit(v) - u0, y))
            .collect();
        let series = if exact.len() >= 2 {
            Series::line(&short(param), exact)
                .dash(dashes[(p / 7) % dashes.len()])
                .marker(markers[p % 3])
        } else {
            // No exact slice (not a grid): evaluations near the best in every other parameter.
            let near: Vec<(f64, f64)> = (0..s.id.len())
                .filter(|&i| s.ok(i))
                .filter(|&i| {
                    s.params.iter().enumerate().all(|(q, pq)| {
                        q == p
                            || (pq.unit(s.values[q][i]) - pq.unit(s.values[q][bi])).abs()
                                <= NEIGHBOURHOOD
                    })
                })
                .map(|i| (param.unit(s.values[p][i]) - u0, s.obj[0][i]))
                .collect();
            if near.len() < 2 {
                continue;
            }
            exact_only = false;
            Series::points(&short(param), near, markers[p % 3]).size(4)
        };
        any = true;
        c = c.series(series.color(style::color(p)));
    }
    if !any {
        return None;
    }
    let how = if exact_only {
        "others held".to_string()
    } else {
        format!(
            "others within ±{} % of their range",
            (NEIGHBOURHOOD * 100.0).round()
        )
    };
    c = c
        .caption(&format!(
            "{}: one parameter moved from the best point, {how}",
            s.objectives[0]
        ))
        .vline(0.0, "best point");
    if s.log_obj(0) {
        c = c.y_log();
    }
    Some(
        Figure::new(&format!(
            "Study {}: sensitivity around the best point",
            s.name
        ))
        .panel(c),
    )
}

/// The study's closing sensitivity analysis (`sensitivity.parquet`): each parameter moved ±δ of
/// its range from the best point, and the Monte-Carlo cloud against its distance from the best.
pub(super) fn local_sensitivity(s: &StudyData, t: &Frame) -> anyhow::Result<Figure> {
    let kind = t.str("kind")?;
    let moved = t.str("parameter")?;
    let offset = t.f64("offset")?;
    let obj = t.f64(&s.objectives[0])?;
    let status = t.str("status")?;
    let best = kind
        .iter()
        .position(|k| k == "best")
        .map_or(f64::NAN, |i| obj[i]);
    // The feasible point that beats the best, if any: the best is then not a local optimum.
    let better = (0..kind.len())
        .filter(|&i| status[i] == "ok" && obj[i] < best)
        .min_by(|&i, &j| obj[i].total_cmp(&obj[j]));
    let markers = [Marker::Circle, Marker::Square, Marker::Triangle];
    let mut one = XyChart::new(
        "offset from the best (fraction of the range; log-scaled parameters in log)",
        &s.obj_label(0),
    )
    .caption(&format!("{}: one parameter at a time, ±δ", s.objectives[0]))
    .vline(0.0, "best point");
    for (p, param) in s.params.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = (0..kind.len())
            .filter(|&i| moved[i] == param.key)
            .map(|i| (offset[i], obj[i]))
            .collect();
        pts.push((0.0, best));
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        one = one.series(
            Series::line(&short(param), pts)
                .marker(markers[p % 3])
                .color(style::color(p)),
        );
    }
    let values: Vec<Vec<f64>> = s
        .params
        .iter()
        .map(|p| t.f64(&p.key))
        .collect::<anyhow::Result<_>>()?;
    let bi = kind.iter().position(|k| k == "best");
    let cloud: Vec<(f64, f64)> = (0..kind.len())
        .filter(|&i| kind[i] == "cloud")
        .filter_map(|i| {
            let b = bi?;
            let d = s
                .params
                .iter()
                .enumerate()
                .map(|(q, pq)| (pq.unit(values[q][i]) - pq.unit(values[q][b])).abs())
                .fold(0.0, f64::max);
            Some((d, obj[i]))
        })
        .collect();
    let mut mc = XyChart::new(
        "largest parameter offset from the best (fraction of the range)",
        &s.obj_label(0),
    )
    .caption("Monte-Carlo cloud: every parameter perturbed within ±δ")
    .series(Series::points("perturbed points", cloud, Marker::Circle).color(style::color(0)))
    .series(Series::points("best point", vec![(0.0, best)], Marker::Square).color(style::color(1)))
    .hline(best, "");
    let mut title = format!("Study {}: sensitivity around the best point", s.name);
    if let Some(i) = better {
        // Marked where it is drawn: its offset (one at a time) or its distance (the cloud).
        let mark = |x: f64| {
            Series::points("better than the best", vec![(x, obj[i])], Marker::Triangle)
                .color(style::color(3))
                .size(6)
        };
        let at: Vec<String> = s
            .params
            .iter()
            .zip(&values)
            .map(|(p, v)| format!("{} = {}", short(p), num(v[i])))
            .collect();
        let note = format!(
            "not a local optimum: {} = {} < {} at {}",
            s.objectives[0],
            num(obj[i]),
            num(best),
            at.join(", ")
        );
        if kind[i] == "cloud" {
            let d = bi.map_or(0.0, |b| {
                s.params
                    .iter()
                    .enumerate()
                    .map(|(q, pq)| (pq.unit(values[q][i]) - pq.unit(values[q][b])).abs())
                    .fold(0.0, f64::max)
            });
            mc = mc
                .series(mark(d))
                .caption(&format!("Monte-Carlo cloud, ±δ; {note}"));
        } else {
            one = one
                .series(mark(offset[i]))
                .caption(&format!("{}: one at a time, ±δ; {note}", s.objectives[0]));
        }
        title = format!("Study {}: the best point is not a local optimum", s.name);
    }
    Ok(Figure::new(&title).panel(one).panel(mc))
}

/// A number for a caption: four significant digits (scientific outside [1e-3, 1e5)).
fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || !(1e-3..1e5).contains(&a) {
        return format!("{v:.3e}");
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}
