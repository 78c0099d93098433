//! Scoring: one point's runs (one per patient) to its [`Record`], a pure function of the study
//! and the runs' metrics. Objectives and constraints per patient, the population's aggregate,
//! the worst status with its message, the metrics' mean over the patients; a capped run
//! ([`super::bound`]) makes a capped record with the bound the runs so far give.

use std::collections::BTreeMap;

use serde_json::Value;

use super::bound::{run_bound, RunBound};
use super::log::{CapInfo, EvalStatus, Record};
use super::study::Study;

/// Score one point from its patients' runs (in patient order); `wall_time` in seconds.
pub fn score(
    study: &Study,
    id: u64,
    values: &[f64],
    runs: Vec<Result<Value, String>>,
    wall_time: f64,
) -> Record {
    let schema = &study.schema;
    let mut status = EvalStatus::Ok;
    let mut message: Option<String> = None;
    let mut per_obj: Vec<Vec<f64>> = vec![Vec::new(); study.objectives.len()];
    // The patient of each value (or bound) of the first objective, and the one found
    // infeasible for sure: which patient decided the aggregate.
    let mut first_of: Vec<usize> = Vec::new();
    let mut infeasible_by: Option<usize> = None;
    let mut sums: BTreeMap<String, (f64, usize, bool)> = BTreeMap::new();
    // Capped runs: any, infeasible for sure, simulated seconds (run, full).
    let (mut capped, mut decided, mut at, mut of) = (false, false, 0.0, 0.0);
    let worsen =
        |s: EvalStatus, m: String, status: &mut EvalStatus, message: &mut Option<String>| {
            if s > *status {
                *status = s;
                *message = Some(m);
            }
        };
    for (pi, run) in runs.into_iter().enumerate() {
        let who = if study.patients.is_empty() {
            String::new()
        } else {
            format!("patient {pi}: ")
        };
        let metrics = match run {
            Ok(m) => m,
            Err(e) => {
                worsen(
                    EvalStatus::Failed,
                    format!("{who}{e}"),
                    &mut status,
                    &mut message,
                );
                continue;
            }
        };
        let num = |k: &str| metrics.get(k).and_then(Value::as_f64);
        if metrics.get("status").and_then(Value::as_str) == Some("capped") {
            capped = true;
            at += num("capped_at").unwrap_or(0.0);
            of += num("duration").unwrap_or(0.0);
            match run_bound(schema, &study.objectives, &study.constraints, &metrics) {
                RunBound::Infeasible => {
                    decided = true;
                    infeasible_by.get_or_insert(pi);
                }
                RunBound::AtLeast(b) => {
                    per_obj[0].push(b);
                    first_of.push(pi);
                }
                // Never stopped so (the rule stops only what it bounds), or not run (an
                // earlier patient decided the item): no claim.
                RunBound::Unknown => {
                    per_obj[0].push(f64::MIN);
                    first_of.push(pi);
                }
            }
            continue;
        }
        // A finished run among capped ones: its whole length (where the model says).
        let end = num("end_time").unwrap_or(0.0);
        at += end;
        of += end;
        flatten(&metrics, "", &mut sums);
        match metrics.get("status").and_then(Value::as_str) {
            Some("ok") => {}
            Some(s) => {
                let at = metrics.get("diverged_at").and_then(Value::as_f64);
                let s = if s == "diverged" {
                    EvalStatus::Diverged
                } else {
                    EvalStatus::Failed
                };
                let m = match at {
                    Some(t) => format!("{who}diverged at t = {t} s"),
                    None => format!("{who}status {s}"),
                };
                worsen(s, m, &mut status, &mut message);
                continue;
            }
            None => {
                worsen(
                    EvalStatus::Failed,
                    format!("{who}metrics without status"),
                    &mut status,
                    &mut message,
                );
                continue;
            }
        }
        for (oi, (o, acc)) in study.objectives.iter().zip(per_obj.iter_mut()).enumerate() {
            match o.eval(&metrics) {
                Ok(v) if v.is_finite() => {
                    acc.push(v);
                    if oi == 0 {
                        first_of.push(pi);
                    }
                }
                Ok(v) => worsen(
                    EvalStatus::Failed,
                    format!("{who}objective {} = {v}", o.name),
                    &mut status,
                    &mut message,
                ),
                Err(e) => worsen(
                    EvalStatus::Failed,
                    format!("{who}objective {}: {e}", o.name),
                    &mut status,
                    &mut message,
                ),
            }
        }
        for c in &study.constraints {
            match c.violated(&metrics) {
                Ok(None) => {}
                Ok(Some(why)) => worsen(
                    EvalStatus::Infeasible,
                    format!("{who}{why}"),
                    &mut status,
                    &mut message,
                ),
                Err(e) => worsen(
                    EvalStatus::Failed,
                    format!("{who}constraint {}: {e}", c.label()),
                    &mut status,
                    &mut message,
                ),
            }
        }
    }
    let aggregate = |v: &[f64]| match &study.population {
        Some(p) => p.aggregate(v),
        None => v[0],
    };
    // The deciding patient of a `worst` population: the infeasible one, else the largest
    // value or bound of the first objective (the first such patient).
    let worst = study.patients.len() >= 2
        && study
            .population
            .as_ref()
            .is_some_and(|p| p.aggregate == super::population::Aggregate::Worst);
    let decided_by = worst
        .then(|| {
            infeasible_by.or_else(|| {
                let v = &per_obj[0];
                (0..v.len())
                    .filter(|&i| v[i] > f64::MIN)
                    .fold(None, |m: Option<usize>, i| match m {
                        Some(j) if v[j] >= v[i] => Some(j),
                        _ => Some(i),
                    })
                    .map(|i| first_of[i])
            })
        })
        .flatten()
        .map(|p| p as u32);
    if capped {
        // Infeasible for sure, or another patient's run ended otherwise than ok: the penalty,
        // exactly. Else the aggregate of the patients' bounds and values (monotone in each).
        let bound = if decided || status != EvalStatus::Ok {
            study.penalty
        } else {
            aggregate(&per_obj[0]).min(study.penalty)
        };
        let cap = CapInfo { bound, at, of };
        return Record {
            restart: None,
            phase: 0,
            id,
            params: values.to_vec(),
            status: EvalStatus::Capped,
            message: Some(format!("capped: {}", cap.describe())),
            objectives: vec![bound; study.objectives.len()],
            metrics: BTreeMap::new(),
            wall_time,
            cap: Some(cap),
            decided_by,
        };
    }
    let objectives = if status == EvalStatus::Ok {
        per_obj.iter().map(|v| aggregate(v)).collect()
    } else {
        vec![study.penalty; study.objectives.len()]
    };
    let metrics = sums
        .into_iter()
        .map(|(k, (s, n, missing))| (k, (!missing && n > 0).then(|| s / n as f64)))
        .collect();
    Record {
        restart: None,
        phase: 0,
        id,
        params: values.to_vec(),
        status,
        message,
        objectives,
        metrics,
        wall_time,
        cap: None,
        decided_by,
    }
}

/// Flatten the numeric leaves of a metrics object into running sums (sum, count, any missing):
/// nested objects as `a.b`, arrays of numbers as `name.1`, `name.2`, … (1-based, e.g. the RRMSE
/// of each cycle).
fn flatten(v: &Value, prefix: &str, out: &mut BTreeMap<String, (f64, usize, bool)>) {
    if let Value::Object(o) = v {
        for (k, x) in o {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match x {
                Value::Number(n) => {
                    let e = out.entry(key).or_insert((0.0, 0, false));
                    match n.as_f64() {
                        Some(f) if f.is_finite() => {
                            e.0 += f;
                            e.1 += 1;
                        }
                        _ => e.2 = true,
                    }
                }
                Value::Null => {
                    out.entry(key).or_insert((0.0, 0, false)).2 = true;
                }
                Value::Object(_) => flatten(x, &key, out),
                Value::Array(a) if a.iter().all(|v| v.is_number() || v.is_null()) => {
                    // Per-cycle (per-window) values: one column per index, 1-based.
                    for (i, v) in a.iter().enumerate() {
                        let e = out
                            .entry(format!("{key}.{}", i + 1))
                            .or_insert((0.0, 0, false));
                        match v.as_f64() {
                            Some(f) if f.is_finite() => {
                                e.0 += f;
                                e.1 += 1;
                            }
                            _ => e.2 = true,
                        }
                    }
                }
                _ => {}
            }
        }
    }
}
