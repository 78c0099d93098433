//! The figures of a tuning study, drawn from `evaluations.parquet`, `pareto.parquet`,
//! `summary.json` and the study text stored in `best.toml` (or the log's header):
//!
//! - `study_history`: the objective of every evaluation in id order and the best so far
//!   (failed, diverged and infeasible evaluations as crosses along the top edge); merged restarts
//!   of a solver study: one best-so-far curve per restart over its own evaluation ids;
//! - `study_heatmap_<a>__<b>`: the objective over two grid parameters, the others at their best
//!   (grid studies; one file per pair);
//! - `study_slices`: the objective along each parameter, the others at their best (grid
//!   studies), or every evaluation projected onto that parameter (other solvers);
//! - `study_sensitivity`: every one-parameter slice around the best point on one plot, each
//!   parameter's offset from the best as a fraction of its range (for non-grid studies: the
//!   evaluations whose other parameters lie within ±10 % of their range of the best);
//! - `study_pareto` (two objectives): every feasible evaluation, the non-dominated front, the best
//!   point of the first objective.

mod heatmap;
mod history;
mod pareto;
mod sensitivity;
mod slices;

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::data::{read_json, Frame};
use crate::tune::solver::SolverSpec;
use crate::tune::space::Parameter;
use crate::tune::study::StudyOutline;

/// Is `dir` a study folder?
pub fn is_study(dir: &Path) -> bool {
    dir.join("evaluations.parquet").is_file()
}

/// Short name of a parameter: the last two segments of its dotted key (`hip.k_s`,
/// `period.n_win`).
fn short(p: &Parameter) -> String {
    let parts: Vec<&str> = p.key.split('.').collect();
    parts[parts.len().saturating_sub(2)..].join(".")
}

/// Axis label of a parameter, with its unit.
fn label(p: &Parameter) -> String {
    format!("{} ({})", short(p), unit(&p.key))
}

/// The unit of a known tuning parameter (docs/model.md), "–" for dimensionless gains.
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

/// The unit of an objective, guessed from its name: RRMSE is dimensionless, a force error in N.
pub(crate) fn objective_unit(name: &str) -> &'static str {
    if name.contains("rrmse") {
        "–"
    } else if name.contains("force") {
        "N"
    } else {
        "study units"
    }
}

/// What the figures need from a study folder.
struct StudyData {
    name: String,
    params: Vec<Parameter>,
    objectives: Vec<String>,
    grid: bool,
    status: Vec<String>,
    id: Vec<f64>,
    /// The restart of each evaluation (merged restarts of a solver study), else empty.
    restart: Vec<f64>,
    /// Parameter values, per parameter.
    values: Vec<Vec<f64>>,
    /// Objective values, per objective.
    obj: Vec<Vec<f64>>,
    /// Row of the best evaluation.
    best: Option<usize>,
}

/// The study text: from `best.toml`, else from the first line of the evaluation log.
pub fn study_text(dir: &Path) -> Option<String> {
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
        let outline = StudyOutline::parse(&text)
            .map_err(|e| anyhow::anyhow!("{}: the stored study text: {e}", dir.display()))?;
        let params = outline.space.params;
        let objectives: Vec<String> = outline.objectives.into_iter().map(|o| o.name).collect();
        anyhow::ensure!(
            !params.is_empty() && !objectives.is_empty(),
            "{}: the study text names no parameter or objective",
            dir.display()
        );
        // A single grid (a chain's grid phase is followed by off-grid points).
        let grid = outline.chain.is_empty() && matches!(outline.solver, SolverSpec::Grid(_));
        let ev = Frame::read(&dir.join("evaluations.parquet"))?;
        let status = ev.str("status")?;
        let id = ev.f64("id")?;
        let restart = if ev.has("restart") {
            ev.f64("restart")?
        } else {
            Vec::new()
        };
        let values = params
            .iter()
            .map(|p| ev.f64(&p.key))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let obj = objectives
            .iter()
            .map(|o| ev.f64(o))
            .collect::<anyhow::Result<Vec<_>>>()?;
        // The best: summary.json's (restart and) id, else the lowest first objective among `ok`
        // rows.
        let summary_best = read_json(&dir.join("summary.json"))
            .ok()
            .and_then(|s| s.get("best").cloned());
        let best_id = summary_best.as_ref().and_then(|b| b.get("id")?.as_f64());
        let best_restart = summary_best
            .as_ref()
            .and_then(|b| b.get("restart")?.as_f64());
        let best = best_id
            .and_then(|b| {
                (0..id.len()).position(|i| {
                    id[i] == b && best_restart.is_none_or(|k| restart.get(i) == Some(&k))
                })
            })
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
            restart,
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
        format!("{n} ({})", objective_unit(n))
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
    files.extend(history::history(&s).save(out, "study_history")?);
    if s.best.is_some() {
        if s.grid {
            for a in 0..s.params.len() {
                for b in a + 1..s.params.len() {
                    if let Some(f) = heatmap::heatmap(&s, a, b) {
                        let stem = format!(
                            "study_heatmap_{}__{}",
                            short(&s.params[a]).replace('.', "_"),
                            short(&s.params[b]).replace('.', "_")
                        );
                        files.extend(f.save(out, &stem)?);
                    }
                }
            }
        }
        files.extend(slices::slices(&s).save(out, "study_slices")?);
        let local = dir.join("sensitivity.parquet");
        let fig = if local.is_file() {
            Some(sensitivity::local_sensitivity(&s, &Frame::read(&local)?)?)
        } else {
            sensitivity::sensitivity(&s)
        };
        if let Some(f) = fig {
            files.extend(f.save(out, "study_sensitivity")?);
        }
    }
    if s.objectives.len() == 2 {
        files.extend(pareto::pareto(&s, dir)?.save(out, "study_pareto")?);
    }
    Ok(files)
}
