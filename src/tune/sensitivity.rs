//! Local sensitivity of a study's best point (issue 5): each parameter moved by ±δ of its range
//! (in its own scale: log-scaled parameters in log), then a seeded Monte-Carlo cloud of points
//! with every parameter perturbed uniformly within ±δ. The table (`sensitivity.parquet`) says how
//! sharp the optimum is and which gain matters, so a user can judge how precisely a tuned gain
//! must be set on the robot.
//!
//! A feasible point of either kind with a lower first objective than the study's best means
//! the best is not a local optimum ([`better`], [`Better`]): the study says so on stdout, in
//! `summary.json` (`sensitivity_better`), its figure and its report, and `study --polish` runs
//! a local phase from that point. It is information, not a failure: the exit status stays 0.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use std::collections::BTreeMap;
use std::path::Path;

use serde::Serialize;

use super::eval::Evaluator;
use super::log::{EvalStatus, Record};
use super::Study;
use crate::output::{write_json, Column, Table};

/// Default half-width of the perturbations, as a fraction of each parameter's range.
pub const DELTA: f64 = 0.05;
/// Default number of Monte-Carlo points.
pub const SAMPLES: usize = 32;

/// One perturbed point: how it was made, its unit coordinates and its evaluation.
#[derive(Debug, Clone)]
pub struct Point {
    /// `best`, `minus`, `plus` or `cloud`.
    pub kind: &'static str,
    /// The moved parameter (one-at-a-time points), else empty.
    pub parameter: String,
    /// Offset of the moved parameter, fraction of its range (0 for `best` and `cloud`).
    pub offset: f64,
    /// The evaluation.
    pub record: Record,
}

/// Evaluate the sensitivity points around `best` (parameter values). Points are evaluated in
/// one batch (lanes over the current pool) and returned in plan order, so the result does not
/// depend on the thread count or the lane width.
pub fn analyse(ev: &Evaluator, best: &[f64], delta: f64, samples: usize, seed: u64) -> Vec<Point> {
    let space = &ev.study().space;
    let u0 = space.to_unit(best);
    let mut plan: Vec<(&'static str, String, f64, Vec<f64>)> =
        vec![("best", String::new(), 0.0, u0.clone())];
    for (i, p) in space.params.iter().enumerate() {
        for (kind, s) in [("minus", -1.0), ("plus", 1.0)] {
            let mut u = u0.clone();
            u[i] = (u0[i] + s * delta).clamp(0.0, 1.0);
            plan.push((kind, p.key.clone(), u[i] - u0[i], u));
        }
    }
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x5e45_171e);
    for _ in 0..samples {
        let u: Vec<f64> = u0
            .iter()
            .map(|&c| (c + rng.random_range(-delta..=delta)).clamp(0.0, 1.0))
            .collect();
        plan.push(("cloud", String::new(), 0.0, u));
    }
    // In one batch through the lanes (the points are independent, and a lane's record is its
    // one-lane run's), not one scalar evaluation per point.
    let items: Vec<(u64, Vec<f64>)> = plan
        .iter()
        .enumerate()
        .map(|(k, (_, _, _, u))| (k as u64, space.to_values(u)))
        .collect();
    let records = ev.evaluate_many(&items);
    plan.into_iter()
        .zip(records)
        .map(|((kind, parameter, offset, _), record)| Point {
            kind,
            parameter,
            offset,
            record,
        })
        .collect()
}

/// The feasible point with the lowest first objective, if it is lower than `best` (the
/// study's best): the best is then not a local optimum. Ties to the first in plan order.
pub fn better(points: &[Point], best: f64) -> Option<&Point> {
    points
        .iter()
        .filter(|p| p.record.status == EvalStatus::Ok && p.record.objectives[0] < best)
        .min_by(|a, b| a.record.objectives[0].total_cmp(&b.record.objectives[0]))
}

/// A sensitivity point that beats the study's best, as the summary states it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Better {
    /// `minus`, `plus` or `cloud`.
    pub kind: String,
    /// The moved parameter of a one-at-a-time point, else empty.
    pub parameter: String,
    /// Its offset, fraction of the range (0 for the cloud).
    pub offset: f64,
    /// Its parameter values, by key.
    pub parameters: BTreeMap<String, f64>,
    /// The first objective's name.
    pub objective: String,
    /// Its first objective.
    pub value: f64,
    /// The study's best first objective.
    pub best: f64,
}

impl Better {
    /// The point `p` against the study's best record `best`.
    pub fn of(study: &Study, p: &Point, best: &Record) -> Better {
        Better {
            kind: p.kind.to_string(),
            parameter: p.parameter.clone(),
            offset: p.offset,
            parameters: study
                .space
                .params
                .iter()
                .zip(&p.record.params)
                .map(|(q, v)| (q.key.clone(), *v))
                .collect(),
            objective: study.objectives[0].name.clone(),
            value: p.record.objectives[0],
            best: best.objectives[0],
        }
    }
}

/// The line that tells the user (and whether to suggest `--polish`).
pub fn better_note(study: &Study, b: &Better, suggest: bool) -> String {
    let at: Vec<String> = b
        .parameters
        .iter()
        .map(|(k, v)| format!("{k}={v}"))
        .collect();
    let how = if b.kind == "cloud" {
        "in the Monte-Carlo cloud".to_string()
    } else {
        format!(
            "with {} moved {:+.1} % of its range",
            b.parameter,
            b.offset * 100.0
        )
    };
    let polish = if suggest {
        format!(
            "; polish it with `rehabtune study {} --polish`",
            study.path.display()
        )
    } else {
        String::new()
    };
    format!(
        "note: the best is not a local optimum: the sensitivity analysis found {} = {} (best {}) \
         {how}, at {}{polish}",
        b.objective,
        b.value,
        b.best,
        at.join(" ")
    )
}

/// Add `sensitivity_better` to the study's `summary.json`.
pub fn note_summary(path: &Path, b: &Better) -> anyhow::Result<()> {
    let text = std::fs::read_to_string(path)?;
    let mut summary: serde_json::Value = serde_json::from_str(&text)?;
    summary["sensitivity_better"] = serde_json::to_value(b)?;
    write_json(path, &summary)
}

/// The points as a table: kind, parameter, offset, every parameter value, every objective,
/// status.
pub fn table(study: &Study, points: &[Point]) -> Table {
    let mut t = Table::new()
        .with(
            "kind",
            Column::Str(points.iter().map(|p| p.kind.to_string()).collect()),
        )
        .with(
            "parameter",
            Column::Str(points.iter().map(|p| p.parameter.clone()).collect()),
        )
        .f64("offset", points.iter().map(|p| p.offset).collect());
    for (i, p) in study.space.params.iter().enumerate() {
        t = t.f64(&p.key, points.iter().map(|x| x.record.params[i]).collect());
    }
    for (i, o) in study.objectives.iter().enumerate() {
        t = t.f64(
            &o.name,
            points.iter().map(|x| x.record.objectives[i]).collect(),
        );
    }
    t.with(
        "status",
        Column::Str(points.iter().map(|p| p.record.status.to_string()).collect()),
    )
}
