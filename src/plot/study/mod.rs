//! The figures of a tuning study, drawn from `evaluations.parquet`, `pareto.parquet`,
//! `summary.json` and the study text stored in `best.toml` (or the log's header):
//!
//! - `study_history`: the objective of every evaluation in id order and the best so far
//!   (failed, diverged and infeasible evaluations as crosses along the top edge);
//! - `study_heatmap_<a>__<b>`: the objective over two grid parameters, the others at their best
//!   (grid studies; one file per pair);
//! - `study_slices`: the objective along each parameter, the others at their best (grid
//!   studies), or every evaluation projected onto that parameter (other solvers);
//! - `study_sensitivity`: every one-parameter slice around the best point on one plot, each
//!   parameter's offset from the best as a fraction of its range (for non-grid studies: the
//!   evaluations whose other parameters lie within ±10 % of their range of the best);
//! - `study_pareto` (two objectives): every feasible evaluation, the non-dominated front, the best
//!   point of the first objective.

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::data::{read_json, Frame};
use super::heatmap::Heatmap;
use super::scatter::{pareto_front, Scatter};
use super::style::{self, Dash};
use super::xy::{Marker, Series, XyChart};
use super::Figure;

/// Is `dir` a study folder?
pub fn is_study(dir: &Path) -> bool {
    dir.join("evaluations.parquet").is_file()
}

/// One parameter of the study.
#[derive(Debug, Clone)]
struct Param {
    key: String,
    lower: f64,
    upper: f64,
    log: bool,
}

impl Param {
    /// Short name: the last two segments of the dotted key (`hip.k_s`, `period.n_win`).
    fn short(&self) -> String {
        let parts: Vec<&str> = self.key.split('.').collect();
        parts[parts.len().saturating_sub(2)..].join(".")
    }

    /// Axis label with unit.
    fn label(&self) -> String {
        format!("{} ({})", self.short(), unit(&self.key))
    }

    /// Position in [0, 1] of the range (log-scaled parameters in log).
    fn unit(&self, v: f64) -> f64 {
        if self.log && self.lower > 0.0 && v > 0.0 {
            (v.ln() - self.lower.ln()) / (self.upper.ln() - self.lower.ln())
        } else {
            (v - self.lower) / (self.upper - self.lower)
        }
    }
}

/// The unit of a known tuning parameter (MODEL.md), "–" for dimensionless gains.
fn unit(key: &str) -> &'static str {
    match key {
        "gait.period.k_p" | "gait.period.k_i" => "1/s",
        "gait.desired_period" => "s",
        "gait.leg.body_mass" => "kg",
        k if k.starts_with("gait.human.") && k.ends_with(".stiffness") => "N·m/rad",
        k if k.starts_with("gait.human.") && k.ends_with(".damping") => "N·m·s/rad",
        "bws.rope_force.k_i" | "bws.rope_force.lambda" => "1/s",
        "bws.rope_force.k_d" => "s",
        "bws.rope_force.k_r" => "N·m·s/m",
        "bws.rope_force.phi" => "m/s",
        "bws.position_control.k_i" | "bws.position_control.lambda" => "1/s",
        "bws.position_control.k_r" => "N·m·s/rad",
        "bws.position_control.deadband" => "m",
        _ => "–",
    }
}

/// What the figures need from a study folder.
struct StudyData {
    name: String,
    params: Vec<Param>,
    objectives: Vec<String>,
    grid: bool,
    status: Vec<String>,
    id: Vec<f64>,
    /// Parameter values, per parameter.
    values: Vec<Vec<f64>>,
    /// Objective values, per objective.
    obj: Vec<Vec<f64>>,
    /// Row of the best evaluation.
    best: Option<usize>,
}

/// The study text: from `best.toml`, else from the first line of the evaluation log.
fn study_text(dir: &Path) -> Option<String> {
    if let Ok(t) = std::fs::read_to_string(dir.join("best.toml")) {
        if let Ok(v) = t.parse::<toml::Table>() {
            if let Some(s) = v.get("study_text").and_then(|s| s.as_str()) {
                return Some(s.to_string());
            }
        }
    }
    let log = std::fs::read_to_string(dir.join("evaluations.jsonl")).ok()?;
    let first: serde_json::Value = serde_json::from_str(log.lines().next()?).ok()?;
    first
        .get("study_text")
        .and_then(|s| s.as_str())
        .map(String::from)
}

impl StudyData {
    fn read(dir: &Path) -> anyhow::Result<Self> {
        let name = super::gait::run_name(dir);
        let text = study_text(dir).with_context(|| {
            format!(
                "{}: no study text (best.toml or evaluations.jsonl) to tell parameters from metrics",
                dir.display()
            )
        })?;
        let doc: toml::Table = text.parse().context("parsing the stored study text")?;
        let num = |v: Option<&toml::Value>| {
            v.and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        };
        let params: Vec<Param> = doc
            .get("parameter")
            .and_then(|p| p.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|p| {
                        Some(Param {
                            key: p.get("key")?.as_str()?.to_string(),
                            lower: num(p.get("lower")).unwrap_or(0.0),
                            upper: num(p.get("upper")).unwrap_or(1.0),
                            log: p.get("scale").and_then(|s| s.as_str()) == Some("log"),
                        })
                    })
                    .collect()
            })
            .unwrap_or_default();
        let objectives: Vec<String> = doc
            .get("objective")
            .and_then(|p| p.as_array())
            .map(|a| {
                a.iter()
                    .filter_map(|o| Some(o.get("name")?.as_str()?.to_string()))
                    .collect()
            })
            .unwrap_or_default();
        anyhow::ensure!(
            !params.is_empty() && !objectives.is_empty(),
            "{}: the study text names no parameter or objective",
            dir.display()
        );
        let grid = doc
            .get("solver")
            .and_then(|s| s.get("name"))
            .and_then(|n| n.as_str())
            == Some("grid");
        let ev = Frame::read(&dir.join("evaluations.parquet"))?;
        let status = ev.str("status")?;
        let id = ev.f64("id")?;
        let values = params
            .iter()
            .map(|p| ev.f64(&p.key))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let obj = objectives
            .iter()
            .map(|o| ev.f64(o))
            .collect::<anyhow::Result<Vec<_>>>()?;
        // The best: summary.json's id, else the lowest first objective among `ok` rows.
        let best_id = read_json(&dir.join("summary.json"))
            .ok()
            .and_then(|s| s.get("best")?.get("id")?.as_f64());
        let best = best_id
            .and_then(|b| id.iter().position(|&i| i == b))
            .or_else(|| {
                (0..id.len())
                    .filter(|&i| status[i] == "ok" && obj[0][i].is_finite())
                    .min_by(|&a, &b| obj[0][a].total_cmp(&obj[0][b]))
            });
        Ok(StudyData {
            name,
            params,
            objectives,
            grid,
            status,
            id,
            values,
            obj,
            best,
        })
    }

    fn ok(&self, i: usize) -> bool {
        self.status[i] == "ok" && self.obj.iter().all(|o| o[i].is_finite())
    }

    fn obj_label(&self, k: usize) -> String {
        let n = &self.objectives[k];
        let u = if n.contains("rrmse") {
            "–"
        } else if n.contains("force") {
            "N"
        } else {
            "study units"
        };
        format!("{n} ({u})")
    }

    /// Is a log scale better for objective `k` (all feasible values positive, > 2 decades)?
    fn log_obj(&self, k: usize) -> bool {
        let v: Vec<f64> = (0..self.id.len())
            .filter(|&i| self.ok(i))
            .map(|i| self.obj[k][i])
            .collect();
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        lo > 0.0 && hi / lo > 100.0
    }

    /// Rows whose parameters other than `free` equal the best's.
    fn at_best_except(&self, free: &[usize]) -> Vec<usize> {
        let Some(b) = self.best else {
            return Vec::new();
        };
        (0..self.id.len())
            .filter(|&i| {
                (0..self.params.len())
                    .filter(|p| !free.contains(p))
                    .all(|p| same(self.values[p][i], self.values[p][b]))
            })
            .collect()
    }

    /// Sorted distinct values of parameter `p`.
    fn levels(&self, p: usize) -> Vec<f64> {
        let mut v: Vec<f64> = self.values[p]
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| same(*a, *b));
        v
    }
}

fn same(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1e-300)
}

/// Draw every figure of the study in `dir` into `out`; returns the files written.
pub fn draw(dir: &Path, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let s = StudyData::read(dir)?;
    let mut files = Vec::new();
    files.extend(history(&s).save(out, "study_history")?);
    if s.best.is_some() {
        if s.grid {
            for a in 0..s.params.len() {
                for b in a + 1..s.params.len() {
                    if let Some(f) = heatmap(&s, a, b) {
                        let stem = format!(
                            "study_heatmap_{}__{}",
                            s.params[a].short().replace('.', "_"),
                            s.params[b].short().replace('.', "_")
                        );
                        files.extend(f.save(out, &stem)?);
                    }
                }
            }
        }
        files.extend(slices(&s).save(out, "study_slices")?);
        let local = dir.join("sensitivity.parquet");
        let fig = if local.is_file() {
            Some(local_sensitivity(&s, &Frame::read(&local)?)?)
        } else {
            sensitivity(&s)
        };
        if let Some(f) = fig {
            files.extend(f.save(out, "study_sensitivity")?);
        }
    }
    if s.objectives.len() == 2 {
        files.extend(pareto(&s, dir)?.save(out, "study_pareto")?);
    }
    Ok(files)
}

fn history(s: &StudyData) -> Figure {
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

fn heatmap(s: &StudyData, a: usize, b: usize) -> Option<Figure> {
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
        .map(|p| format!("{} = {}", s.params[p].short(), style::tick(s.values[p][bi])))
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
        x_label: s.params[a].label(),
        y_label: s.params[b].label(),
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
            s.params[a].short(),
            s.params[b].short()
        ))
        .panel(h)
        .panel_height(560),
    )
}

/// For parameter `p`: (value, objective) of the slice through the best point, if the study has one.
fn slice(s: &StudyData, p: usize) -> Vec<(f64, f64)> {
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

fn slices(s: &StudyData) -> Figure {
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
        let mut c = XyChart::new(&param.label(), &s.obj_label(0));
        if param.log {
            c = c.x_log();
        }
        if s.grid && sl.len() >= 2 {
            c = c
                .caption(&format!("{} (others at the best)", param.short()))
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
                .caption(&format!("{} (every evaluation)", param.short()))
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

/// Half-width of the neighbourhood of the best point used for the sensitivity of non-grid studies,
/// as a fraction of each parameter's range.
const NEIGHBOURHOOD: f64 = 0.1;

fn sensitivity(s: &StudyData) -> Option<Figure> {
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
            Series::line(&param.short(), exact)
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
            Series::points(&param.short(), near, markers[p % 3]).size(4)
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
fn local_sensitivity(s: &StudyData, t: &Frame) -> anyhow::Result<Figure> {
    let kind = t.str("kind")?;
    let moved = t.str("parameter")?;
    let offset = t.f64("offset")?;
    let obj = t.f64(&s.objectives[0])?;
    let best = kind
        .iter()
        .position(|k| k == "best")
        .map_or(f64::NAN, |i| obj[i]);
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
            Series::line(&param.short(), pts)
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
    let mc = XyChart::new(
        "largest parameter offset from the best (fraction of the range)",
        &s.obj_label(0),
    )
    .caption("Monte-Carlo cloud: every parameter perturbed within ±δ")
    .series(Series::points("perturbed points", cloud, Marker::Circle).color(style::color(0)))
    .series(Series::points("best point", vec![(0.0, best)], Marker::Square).color(style::color(1)))
    .hline(best, "");
    Ok(Figure::new(&format!(
        "Study {}: sensitivity around the best point",
        s.name
    ))
    .panel(one)
    .panel(mc))
}

fn pareto(s: &StudyData, dir: &Path) -> anyhow::Result<Figure> {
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
