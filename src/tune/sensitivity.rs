//! Local sensitivity of a study's best point (issue 5): each parameter moved by ±δ of its range
//! (in its own scale: log-scaled parameters in log), then a seeded Monte-Carlo cloud of points
//! with every parameter perturbed uniformly within ±δ. The table (`sensitivity.parquet`) says how
//! sharp the optimum is and which gain matters, so a user can judge how precisely a tuned gain
//! must be set on the robot.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rayon::prelude::*;

use super::eval::Evaluator;
use super::log::Record;
use crate::output::{Column, Table};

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
/// parallel and returned in plan order, so the result does not depend on the thread count.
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
    plan.into_par_iter()
        .enumerate()
        .map(|(k, (kind, parameter, offset, u))| Point {
            kind,
            parameter,
            offset,
            record: ev.evaluate(k as u64, &space.to_values(&u)),
        })
        .collect()
}

/// The points as a table: kind, parameter, offset, every parameter value, every objective,
/// status.
pub fn table(ev: &Evaluator, points: &[Point]) -> Table {
    let study = ev.study();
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
