//! Objectives and constraints over named metrics.
//!
//! An objective is a weighted sum of terms; each term picks a metric by name (dotted for nested
//! objects, e.g. `saturation.winch`) and reduces it to a number:
//!
//! | reduce | meaning |
//! |---|---|
//! | `value` | a scalar metric as is (`force_error_max`, `rope_angle_max_deg`, `settle_cycle_hip`) |
//! | `mean`, `max`, `min`, `rms`, `abs_max`, `first`, `last` | over an array, restricted to the 1-based index range `from..=to` (gait: a cycle range; `last` = final RRMSE) |
//! | `settle` | cycles to reach a threshold: the first 1-based index from which every later value satisfies \|x − target\| ≤ tolerance (or x ≤ threshold); `never` if none |
//! | `settle_time` | the same index mapped through the array `times` (e.g. period → `ref_cycle_start`): period settling time |
//! | `overshoot` | max(x) − target over the range, at least 0 (period overshoot) |
//! | `count` | the length of an array (e.g. `estops`) |
//! | `max_of` | the largest number of an object or array (e.g. `saturation`: the worst drive) |
//!
//! A constraint reduces a metric the same way and bounds it (`max`, `min`); a violated constraint
//! makes the evaluation infeasible (status `infeasible`, objective = penalty).

use serde::Deserialize;
use serde_json::Value;

/// How a term reduces its metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Reduce {
    /// A scalar as is.
    #[default]
    Value,
    /// Mean over the range.
    Mean,
    /// Maximum over the range.
    Max,
    /// Minimum over the range.
    Min,
    /// Root mean square over the range.
    Rms,
    /// Largest absolute value over the range.
    AbsMax,
    /// First value of the range.
    First,
    /// Last value of the range.
    Last,
    /// First index from which the values stay within the threshold.
    Settle,
    /// Time of that index, from the array `times`.
    SettleTime,
    /// max − target, at least 0.
    Overshoot,
    /// Length of an array.
    Count,
    /// Largest number of an object or array.
    MaxOf,
}

/// A term: a reduced metric times a weight.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Term {
    /// Metric name (dotted for nested objects).
    pub metric: String,
    /// Reduction (default `value`).
    #[serde(default)]
    pub reduce: Reduce,
    /// First index of the range (1-based, inclusive; default 1).
    pub from: Option<i64>,
    /// Last index of the range (1-based, inclusive; default: the end).
    pub to: Option<i64>,
    /// `settle`: values ≤ threshold count as settled.
    pub threshold: Option<f64>,
    /// `settle`, `overshoot`: the target value.
    pub target: Option<f64>,
    /// `settle`: |x − target| ≤ tolerance counts as settled.
    pub tolerance: Option<f64>,
    /// `settle_time`: name of the array of times.
    pub times: Option<String>,
    /// Value of `settle`/`settle_time` when the values never settle (default: length + 1, resp.
    /// the last time plus one step).
    pub never: Option<f64>,
    /// Weight in the sum (default 1).
    #[serde(default = "one")]
    pub weight: f64,
}

fn one() -> f64 {
    1.0
}

/// One objective (`[[objective]]`): a weighted sum of terms, minimised.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Objective {
    /// Column name in the outputs.
    pub name: String,
    /// The terms (`[[objective.term]]`).
    #[serde(rename = "term")]
    pub terms: Vec<Term>,
}

/// A constraint (`[[constraint]]`): a reduced metric within bounds. Its fields are a term's
/// (without `weight`) plus `max` and `min`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Constraint {
    /// Name in messages (default: the metric).
    pub name: Option<String>,
    /// Metric name.
    pub metric: String,
    /// Reduction (default `value`).
    #[serde(default)]
    pub reduce: Reduce,
    /// As for a term.
    pub from: Option<i64>,
    /// As for a term.
    pub to: Option<i64>,
    /// As for a term.
    pub threshold: Option<f64>,
    /// As for a term.
    pub target: Option<f64>,
    /// As for a term.
    pub tolerance: Option<f64>,
    /// As for a term.
    pub times: Option<String>,
    /// As for a term.
    pub never: Option<f64>,
    /// Upper bound (inclusive).
    pub max: Option<f64>,
    /// Lower bound (inclusive).
    pub min: Option<f64>,
}

/// Look a (possibly dotted) metric up.
pub fn lookup<'a>(metrics: &'a Value, name: &str) -> Option<&'a Value> {
    if let Some(v) = metrics.get(name) {
        return Some(v);
    }
    let mut v = metrics;
    for part in name.split('.') {
        v = v.get(part)?;
    }
    Some(v)
}

fn numbers(v: &Value) -> Option<Vec<f64>> {
    match v {
        Value::Array(a) => a
            .iter()
            .map(|x| {
                x.as_f64()
                    .or(if x.is_null() { Some(f64::NAN) } else { None })
            })
            .collect(),
        _ => None,
    }
}

impl Term {
    /// `metric` reduced by `reduce` over its whole range, weight 1, no settings: the term a
    /// study file's `[[objective.term]]` with only these two keys gives.
    pub fn new(metric: &str, reduce: Reduce) -> Self {
        Term {
            metric: metric.into(),
            reduce,
            from: None,
            to: None,
            threshold: None,
            target: None,
            tolerance: None,
            times: None,
            never: None,
            weight: 1.0,
        }
    }

    fn range<'a>(&self, x: &'a [f64]) -> Result<&'a [f64], String> {
        let from = self.from.unwrap_or(1).max(1) as usize;
        let to = self
            .to
            .map_or(x.len(), |t| (t.max(0) as usize).min(x.len()));
        if from > to {
            return Err(format!(
                "metric `{}` has {} values; range {from}..={to} is empty",
                self.metric,
                x.len()
            ));
        }
        Ok(&x[from - 1..to])
    }

    fn settled(&self, x: f64) -> bool {
        if let (Some(t), Some(tol)) = (self.target, self.tolerance) {
            (x - t).abs() <= tol
        } else if let Some(th) = self.threshold {
            x <= th
        } else {
            false
        }
    }

    /// The term's value before weighting. `Err` names what is missing.
    pub fn eval(&self, metrics: &Value) -> Result<f64, String> {
        let v =
            lookup(metrics, &self.metric).ok_or_else(|| format!("no metric `{}`", self.metric))?;
        let arr = || {
            numbers(v).ok_or_else(|| format!("metric `{}` is not an array of numbers", self.metric))
        };
        let out = match self.reduce {
            Reduce::Value => match v {
                Value::Null => self.never.ok_or_else(|| {
                    format!("metric `{}` is null (set `never` to score it)", self.metric)
                })?,
                _ => v
                    .as_f64()
                    .ok_or_else(|| format!("metric `{}` is not a number", self.metric))?,
            },
            Reduce::Count => match v {
                Value::Array(a) => a.len() as f64,
                _ => return Err(format!("metric `{}` is not an array", self.metric)),
            },
            Reduce::MaxOf => {
                let xs: Vec<f64> = match v {
                    Value::Object(o) => o.values().filter_map(Value::as_f64).collect(),
                    Value::Array(a) => a.iter().filter_map(Value::as_f64).collect(),
                    other => other.as_f64().into_iter().collect(),
                };
                xs.into_iter().fold(f64::NEG_INFINITY, f64::max)
            }
            Reduce::Settle | Reduce::SettleTime => {
                let all = arr()?;
                let x = self.range(&all)?;
                let offset = self.from.unwrap_or(1).max(1) as usize - 1;
                // First index k (within the range) from which all later values are settled.
                let mut k = x.len();
                while k > 0 && self.settled(x[k - 1]) {
                    k -= 1;
                }
                let settled = k < x.len();
                let index = offset + k + 1; // 1-based
                if self.reduce == Reduce::Settle {
                    if settled {
                        index as f64
                    } else {
                        self.never.unwrap_or((all.len() + 1) as f64)
                    }
                } else {
                    let tname = self.times.as_deref().ok_or("`settle_time` needs `times`")?;
                    let times = lookup(metrics, tname)
                        .and_then(numbers)
                        .ok_or_else(|| format!("no array metric `{tname}`"))?;
                    if settled && index <= times.len() {
                        times[index - 1]
                    } else {
                        match self.never {
                            Some(n) => n,
                            None => {
                                let last = times.last().copied().unwrap_or(0.0);
                                let step = if times.len() > 1 {
                                    last - times[times.len() - 2]
                                } else {
                                    1.0
                                };
                                last + step
                            }
                        }
                    }
                }
            }
            _ => {
                let all = arr()?;
                let x = self.range(&all)?;
                match self.reduce {
                    Reduce::Mean => x.iter().sum::<f64>() / x.len() as f64,
                    Reduce::Max => x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                    Reduce::Min => x.iter().copied().fold(f64::INFINITY, f64::min),
                    Reduce::Rms => (x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64).sqrt(),
                    Reduce::AbsMax => x.iter().map(|v| v.abs()).fold(0.0, f64::max),
                    Reduce::First => x[0],
                    Reduce::Last => x[x.len() - 1],
                    Reduce::Overshoot => {
                        let t = self.target.ok_or("`overshoot` needs `target`")?;
                        (x.iter().copied().fold(f64::NEG_INFINITY, f64::max) - t).max(0.0)
                    }
                    _ => unreachable!(),
                }
            }
        };
        Ok(out)
    }
}

impl Objective {
    /// Σ weight · term.
    pub fn eval(&self, metrics: &Value) -> Result<f64, String> {
        let mut s = 0.0;
        for t in &self.terms {
            s += t.weight * t.eval(metrics)?;
        }
        Ok(s)
    }
}

impl Constraint {
    /// The constraint's name.
    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| self.metric.clone())
    }

    /// The reduced metric as a term.
    pub fn term(&self) -> Term {
        Term {
            metric: self.metric.clone(),
            reduce: self.reduce,
            from: self.from,
            to: self.to,
            threshold: self.threshold,
            target: self.target,
            tolerance: self.tolerance,
            times: self.times.clone(),
            never: self.never,
            weight: 1.0,
        }
    }

    /// `Ok(None)` if satisfied, `Ok(Some(why))` if violated.
    pub fn violated(&self, metrics: &Value) -> Result<Option<String>, String> {
        let v = self.term().eval(metrics)?;
        let bad = v.is_nan() || self.max.is_some_and(|m| v > m) || self.min.is_some_and(|m| v < m);
        Ok(bad.then(|| {
            format!(
                "constraint {}: {v} not within [{}, {}]",
                self.label(),
                self.min.map_or("-inf".into(), |m| m.to_string()),
                self.max.map_or("inf".into(), |m| m.to_string())
            )
        }))
    }
}

/// Indices of the non-dominated points (all objectives minimised), in input order.
pub fn pareto_front(points: &[Vec<f64>]) -> Vec<usize> {
    let dominates = |a: &[f64], b: &[f64]| {
        a.iter().zip(b).all(|(x, y)| x <= y) && a.iter().zip(b).any(|(x, y)| x < y)
    };
    (0..points.len())
        .filter(|&i| !(0..points.len()).any(|j| j != i && dominates(&points[j], &points[i])))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn term(metric: &str, reduce: Reduce) -> Term {
        Term::new(metric, reduce)
    }

    #[test]
    fn reductions() {
        let m = json!({"r": [0.3, 0.1, 0.05, 0.04], "p": [1.5, 2.1, 1.98, 2.0],
                       "t": [0.0, 1.5, 3.6, 5.6], "sat": {"a": 0.1, "b": 0.3}, "e": [{}, {}]});
        let mut t = term("r", Reduce::Mean);
        t.from = Some(2);
        t.to = Some(3);
        assert!((t.eval(&m).unwrap() - 0.075).abs() < 1e-12);
        assert_eq!(term("r", Reduce::Last).eval(&m).unwrap(), 0.04);
        let mut s = term("r", Reduce::Settle);
        s.threshold = Some(0.06);
        assert_eq!(s.eval(&m).unwrap(), 3.0);
        s.threshold = Some(0.01);
        assert_eq!(s.eval(&m).unwrap(), 5.0);
        let mut st = term("p", Reduce::SettleTime);
        st.target = Some(2.0);
        st.tolerance = Some(0.05);
        st.times = Some("t".into());
        assert_eq!(st.eval(&m).unwrap(), 3.6);
        let mut o = term("p", Reduce::Overshoot);
        o.target = Some(2.0);
        assert!((o.eval(&m).unwrap() - 0.1).abs() < 1e-12);
        assert_eq!(term("sat", Reduce::MaxOf).eval(&m).unwrap(), 0.3);
        assert_eq!(term("sat.a", Reduce::Value).eval(&m).unwrap(), 0.1);
        assert_eq!(term("e", Reduce::Count).eval(&m).unwrap(), 2.0);
        assert!(term("nope", Reduce::Value).eval(&m).is_err());
    }

    #[test]
    fn front() {
        let p = vec![
            vec![1.0, 3.0],
            vec![2.0, 2.0],
            vec![2.0, 3.0],
            vec![3.0, 1.0],
        ];
        assert_eq!(pareto_front(&p), vec![0, 1, 3]);
    }
}
