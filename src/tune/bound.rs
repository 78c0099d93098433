//! Lower bounds of objectives from a running simulation, and the cap rule built on them
//! (exact adaptive capping: a run is stopped only once its answer is decided).
//!
//! Each metric of a system's schema declares what its partial value says about its final
//! value ([`Partial`]: rising, falling, or a prefix of its final array). A term's reduction
//! turns that into an interval [lo, hi] that holds the term's final value ([`term_interval`]);
//! a weighted sum takes lo for a non-negative weight and hi for a negative one
//! ([`objective_lower`]); a constraint whose interval lies outside its bounds is violated
//! whatever the rest of the run does ([`violated_for_sure`]): the run is infeasible, its
//! objectives are the penalty. A population aggregate (`worst`, `mean`, `cvar`) is monotone in
//! each patient's value, so the aggregate of the patients' lower bounds bounds it.
//!
//! The objective of a run that ends in any other way than `ok` is the penalty, so the bound of
//! an evaluation is min(objective's lower bound, penalty): it holds whatever happens later.
//!
//! A run of several stages (the full system: the gait, then the BWS on its motion) lists the
//! sections of its metrics that a finished stage has fixed under `final` ([`FINAL`]): a term
//! on them is exact, whatever its reduction.

use serde_json::Value;

use super::objective::{lookup, Constraint, Objective, Reduce, Term};
use super::schema::{Partial, Schema};

pub use crate::core::cap::FINAL;

/// Is `metric` (`gait.rrmse_hip`) in a section of `m` that is final?
fn is_final(m: &Value, metric: &str) -> bool {
    let Some(sections) = m.get(FINAL).and_then(Value::as_array) else {
        return false;
    };
    let section = metric.split('.').next().unwrap_or(metric);
    metric.contains('.') && sections.iter().any(|s| s.as_str() == Some(section))
}

/// The numbers of an array metric (null as NaN), or None.
fn numbers(v: &Value) -> Option<Vec<f64>> {
    v.as_array()?
        .iter()
        .map(|x| x.as_f64().or(x.is_null().then_some(f64::NAN)))
        .collect()
}

/// An interval [lo, hi] that holds a term's final value (before weighting), from the metrics
/// of a run so far; `None` for an end that is not known.
pub fn term_interval(schema: &Schema, t: &Term, m: &Value) -> (Option<f64>, Option<f64>) {
    let none = (None, None);
    if is_final(m, &t.metric) {
        // A finished stage's metric: its term's value is known exactly.
        return match t.eval(m) {
            Ok(x) if x.is_finite() => (Some(x), Some(x)),
            _ => none,
        };
    }
    let Some(kind) = schema.partial(&t.metric) else {
        return none;
    };
    let Some(v) = lookup(m, &t.metric) else {
        return none;
    };
    let finite = |x: f64| x.is_finite().then_some(x);
    match (kind, t.reduce) {
        (Partial::Rising, Reduce::Value) => (v.as_f64().and_then(finite), None),
        (Partial::Falling, Reduce::Value) => (None, v.as_f64().and_then(finite)),
        (Partial::Prefix { .. }, Reduce::Count) => (v.as_array().map(|a| a.len() as f64), None),
        (Partial::Prefix { nonneg, increasing }, r) => {
            let Some(all) = numbers(v) else { return none };
            let from = t.from.unwrap_or(1).max(1) as usize;
            let end =
                t.to.map_or(all.len(), |to| (to.max(0) as usize).min(all.len()));
            let x: &[f64] = if from <= end {
                &all[from - 1..end]
            } else {
                &[]
            };
            if x.iter().any(|v| v.is_nan()) {
                return none;
            }
            let max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            // The length of the final range, where the term fixes it.
            let span = t.to.map(|to| (to - from as i64 + 1).max(1) as f64);
            match r {
                Reduce::Max if !x.is_empty() => (Some(max), None),
                Reduce::AbsMax if !x.is_empty() => {
                    (Some(x.iter().map(|v| v.abs()).fold(0.0, f64::max)), None)
                }
                Reduce::Min if !x.is_empty() => {
                    (None, Some(x.iter().copied().fold(f64::INFINITY, f64::min)))
                }
                Reduce::First if !x.is_empty() => (Some(x[0]), Some(x[0])),
                Reduce::Overshoot => {
                    let Some(target) = t.target else { return none };
                    (
                        Some(if x.is_empty() {
                            0.0
                        } else {
                            (max - target).max(0.0)
                        }),
                        None,
                    )
                }
                // Σ over the known part of a non-negative range of known length, over that
                // length: the final mean (over at most that many values) is no less.
                Reduce::Mean if nonneg => (span.map(|n| x.iter().sum::<f64>() / n), None),
                Reduce::Rms => (
                    span.map(|n| (x.iter().map(|v| v * v).sum::<f64>() / n).sqrt()),
                    None,
                ),
                Reduce::Settle | Reduce::SettleTime => {
                    // The last unsettled index so far: the final settling index is after it.
                    let k = x.iter().rposition(|&v| !settled(t, v)).map_or(0, |k| k + 1);
                    let index = from + k; // 1-based, ≥ the final index
                    let lo = if r == Reduce::Settle {
                        Some(index as f64)
                    } else {
                        settle_time_lower(schema, t, m, index)
                    };
                    (lo.map(|lo| t.never.map_or(lo, |n| lo.min(n))), None)
                }
                _ => {
                    let _ = increasing;
                    none
                }
            }
        }
        _ => none,
    }
}

/// The time of the 1-based `index` in the array `times` (rising entries), or its last known
/// time when the run has not reached it: no later than the final settling time.
fn settle_time_lower(schema: &Schema, t: &Term, m: &Value, index: usize) -> Option<f64> {
    let name = t.times.as_deref()?;
    if schema.partial(name)
        != Some(Partial::Prefix {
            nonneg: true,
            increasing: true,
        })
    {
        return None;
    }
    let times = numbers(lookup(m, name)?)?;
    let v = times.get(index - 1).or(times.last()).copied()?;
    v.is_finite().then_some(v)
}

/// The term's own test of a settled value (as [`Term::eval`]).
fn settled(t: &Term, x: f64) -> bool {
    if let (Some(target), Some(tol)) = (t.target, t.tolerance) {
        (x - target).abs() <= tol
    } else if let Some(th) = t.threshold {
        x <= th
    } else {
        false
    }
}

/// A lower bound of the objective's final value (if the run ends `ok`), or None.
pub fn objective_lower(schema: &Schema, o: &Objective, m: &Value) -> Option<f64> {
    let mut s = 0.0;
    for t in &o.terms {
        let (lo, hi) = term_interval(schema, t, m);
        let end = if t.weight >= 0.0 { lo } else { hi };
        s += t.weight * end?;
    }
    s.is_finite().then_some(s)
}

/// Is the constraint violated whatever the rest of the run does (its interval lies outside
/// its bounds)? E.g. `estops` count ≤ 0 at the first e-stop.
pub fn violated_for_sure(schema: &Schema, c: &Constraint, m: &Value) -> bool {
    let (lo, hi) = term_interval(schema, &c.term(), m);
    lo.zip(c.max).is_some_and(|(lo, max)| lo > max)
        || hi.zip(c.min).is_some_and(|(hi, min)| hi < min)
}

/// What the metrics of one patient's run so far say about its evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunBound {
    /// A constraint is violated for sure: the evaluation is infeasible, its objectives the
    /// penalty.
    Infeasible,
    /// The first objective is at least this (if the run ends `ok`).
    AtLeast(f64),
    /// Nothing is known.
    Unknown,
}

/// The first objective's bound and the constraints' verdict from one run's metrics so far.
pub fn run_bound(
    schema: &Schema,
    objectives: &[Objective],
    constraints: &[Constraint],
    m: &Value,
) -> RunBound {
    if constraints.iter().any(|c| violated_for_sure(schema, c, m)) {
        return RunBound::Infeasible;
    }
    match objectives
        .first()
        .and_then(|o| objective_lower(schema, o, m))
    {
        Some(b) => RunBound::AtLeast(b),
        None => RunBound::Unknown,
    }
}

/// The stop rule of one patient's run: stop when its evaluation is infeasible for sure, or
/// when its first objective's bound (at most the penalty) reaches `cap` (`None`: only the
/// infeasible are stopped).
pub struct CapRule<'s> {
    /// The system's schema.
    pub schema: &'s Schema,
    /// The study's objectives.
    pub objectives: &'s [Objective],
    /// The study's constraints.
    pub constraints: &'s [Constraint],
    /// The study's penalty.
    pub penalty: f64,
    /// The cap of this run's first objective.
    pub cap: Option<f64>,
}

impl CapRule<'_> {
    /// Is the run decided (stop it)?
    pub fn stop(&self, m: &Value) -> bool {
        match run_bound(self.schema, self.objectives, self.constraints, m) {
            RunBound::Infeasible => true,
            RunBound::AtLeast(b) => self.cap.is_some_and(|cap| b.min(self.penalty) >= cap),
            RunBound::Unknown => false,
        }
    }
}
