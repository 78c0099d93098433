//! What a study leaves in its output folder: `evaluations.parquet` (one row per evaluation: id
//! (and, merged from restarts of a solver study, the restart; of a phase chain or a polished
//! study, the phase), parameters, every metric (arrays as one column per index, e.g. `rrmse_hip.3`), objective(s), status, message, wall time), `best.toml` (the
//! best feasible parameters with their objective(s), the study file's hash and text, the
//! tolerance for `rehabtune check`, and `[at_bound]`: each parameter of the best point that lies
//! at a bound of its range, `"lower"` or `"upper"`), `pareto.parquet` (two objectives: the non-dominated `ok`
//! evaluations) and `summary.json`. Everything but the wall-time column and `summary.json`'s
//! timing is a pure function of the records, which are in (restart, id) order: reproducible bit
//! for bit.

use std::collections::BTreeSet;
use std::path::Path;

use anyhow::Result;
use serde_json::json;

use super::budget::StopReason;
use super::log::{EvalStatus, Record};
use super::objective::pareto_front;
use super::space::Bound;
use super::spec::SolverSpec;
use super::Study;
use crate::output::{write_json, Column, Table};

/// The best `ok` record: lowest first objective, ties to the lowest (restart, id).
pub fn best(records: &[Record]) -> Option<&Record> {
    records
        .iter()
        .filter(|r| r.status == EvalStatus::Ok)
        .min_by(|a, b| {
            a.objectives[0]
                .total_cmp(&b.objectives[0])
                .then((a.restart, a.id).cmp(&(b.restart, b.id)))
        })
}

/// The parameters of the point `values` that lie at a bound of the range the study searches
/// (within 1 % of it on the parameter's scale: [`super::space::Parameter::at_bound`]; a grid study searches its
/// grid values).
pub fn at_bounds(study: &Study, values: &[f64]) -> Vec<(usize, Bound)> {
    let grid = matches!(study.solver, SolverSpec::Grid(_));
    study.space.at_bounds(values, grid)
}

/// One line per parameter of `values` at a bound: `key = value: at lower bound: widen the range`.
pub fn bound_notes(study: &Study, values: &[f64]) -> Vec<String> {
    at_bounds(study, values)
        .into_iter()
        .map(|(i, b)| {
            let key = &study.space.params[i].key;
            format!("{key} = {}: {}", values[i], b.advice())
        })
        .collect()
}

/// Records of restarts: the restarts' number, if any record has one.
fn has_restarts(records: &[Record]) -> bool {
    records.iter().any(|r| r.restart.is_some())
}

/// A study of several phases (a `[[phase]]` chain, or polished): its tables have a `phase`
/// column (0-based) and its summary a line per phase.
fn has_phases(study: &Study, records: &[Record]) -> bool {
    !study.chain.is_empty() || records.iter().any(|r| r.phase != 0)
}

/// Per phase (0-based, in order): its solver, its evaluations and its best feasible record —
/// the study's phases, then a `--polish` phase (phase index past them) if it ran.
pub fn phase_summary(study: &Study, records: &[Record]) -> serde_json::Value {
    let phases = study.phases();
    let last = records
        .iter()
        .map(|r| r.phase as usize + 1)
        .max()
        .unwrap_or(0);
    let rows: Vec<serde_json::Value> = (0..phases.len().max(last))
        .map(|i| {
            let of: Vec<Record> = records
                .iter()
                .filter(|r| r.phase as usize == i)
                .cloned()
                .collect();
            let solver = phases.get(i).map_or("nelder-mead (polish)", |p| p.solver.name());
            json!({
                "phase": i,
                "solver": solver,
                "evaluations": of.len(),
                "best": best(&of).map(|b| json!({"id": b.id, study.objectives[0].name.clone(): b.objectives[0]})),
            })
        })
        .collect();
    json!(rows)
}

/// The evaluations table.
pub fn table(study: &Study, records: &[Record]) -> Table {
    let mut t = Table::new();
    if has_restarts(records) {
        t = t.with(
            "restart",
            Column::I64(
                records
                    .iter()
                    .map(|r| r.restart.map_or(0, i64::from))
                    .collect(),
            ),
        );
    }
    if has_phases(study, records) {
        t = t.with(
            "phase",
            Column::I64(records.iter().map(|r| i64::from(r.phase)).collect()),
        );
    }
    t = t.with(
        "id",
        Column::I64(records.iter().map(|r| r.id as i64).collect()),
    );
    for (i, p) in study.space.params.iter().enumerate() {
        t = t.f64(&p.key, records.iter().map(|r| r.params[i]).collect());
    }
    let names: BTreeSet<&String> = records.iter().flat_map(|r| r.metrics.keys()).collect();
    // Indexed metrics (`rrmse_hip.10`) in numeric order after their name.
    let mut names: Vec<&String> = names.into_iter().collect();
    let order = |k: &str| -> (String, u64) {
        match k.rsplit_once('.') {
            Some((base, i)) if !i.is_empty() && i.bytes().all(|b| b.is_ascii_digit()) => {
                (base.to_string(), i.parse().unwrap_or(0))
            }
            _ => (k.to_string(), 0),
        }
    };
    names.sort_by_key(|k| order(k));
    let reserved: BTreeSet<String> = study
        .space
        .params
        .iter()
        .map(|p| p.key.clone())
        .chain(study.objectives.iter().map(|o| o.name.clone()))
        .chain(["id", "restart", "status", "message", "wall_time"].map(String::from))
        .chain(has_phases(study, records).then(|| "phase".to_string()))
        .collect();
    for name in names {
        let col = if reserved.contains(name) {
            format!("metric.{name}")
        } else {
            name.clone()
        };
        t = t.with(
            &col,
            Column::OptF64(
                records
                    .iter()
                    .map(|r| r.metrics.get(name).copied().flatten())
                    .collect(),
            ),
        );
    }
    for (i, o) in study.objectives.iter().enumerate() {
        t = t.f64(&o.name, records.iter().map(|r| r.objectives[i]).collect());
    }
    t = t
        .with(
            "status",
            Column::Str(records.iter().map(|r| r.status.to_string()).collect()),
        )
        .with(
            "message",
            Column::Str(
                records
                    .iter()
                    .map(|r| r.message.clone().unwrap_or_default())
                    .collect(),
            ),
        )
        .f64("wall_time", records.iter().map(|r| r.wall_time).collect());
    if records.iter().any(|r| r.cap.is_some()) {
        // Capped evaluations ([`EvalStatus::Capped`]): the bound, where each stopped (simulated
        // seconds over its patients) and the share of its full runs simulated.
        let col = |f: fn(&super::log::CapInfo) -> f64| {
            Column::OptF64(records.iter().map(|r| r.cap.as_ref().map(f)).collect())
        };
        t = t
            .with("cap_bound", col(|c| c.bound))
            .with("cap_stopped_at", col(|c| c.at))
            .with("cap_full_time", col(|c| c.of))
            .with("cap_share", col(|c| c.share()));
    }
    t
}

/// `best.toml` text: identification, the tolerance, the study's text, then the parameters and
/// objectives, and `[at_bound]` when a parameter of the best point lies at a bound (also named
/// in the opening comment).
pub fn best_toml(study: &Study, best: &Record) -> String {
    #[derive(serde::Serialize)]
    struct BestFile {
        study_file: String,
        study_hash: String,
        system: String,
        id: i64,
        #[serde(skip_serializing_if = "Option::is_none")]
        restart: Option<i64>,
        #[serde(skip_serializing_if = "Option::is_none")]
        phase: Option<i64>,
        tolerance: f64,
        study_text: String,
        parameters: toml::Table,
        objectives: toml::Table,
        #[serde(skip_serializing_if = "toml::Table::is_empty")]
        at_bound: toml::Table,
    }
    let mut parameters = toml::Table::new();
    for (p, v) in study.space.params.iter().zip(&best.params) {
        parameters.insert(p.key.clone(), p.toml(*v));
    }
    let mut objectives = toml::Table::new();
    for (o, v) in study.objectives.iter().zip(&best.objectives) {
        objectives.insert(o.name.clone(), (*v).into());
    }
    let mut at_bound = toml::Table::new();
    for (i, b) in at_bounds(study, &best.params) {
        at_bound.insert(study.space.params[i].key.clone(), b.as_str().into());
    }
    let mut notes = String::new();
    for n in bound_notes(study, &best.params) {
        notes.push_str(&format!("# {n}\n"));
    }
    let doc = BestFile {
        study_file: study.path.display().to_string(),
        study_hash: study.hash.clone(),
        system: study.system.name().to_string(),
        id: best.id as i64,
        restart: best.restart.map(i64::from),
        phase: (best.phase != 0).then_some(i64::from(best.phase)),
        tolerance: study.tolerance,
        study_text: study.text.clone(),
        parameters,
        objectives,
        at_bound,
    };
    format!(
        "# Best evaluation of a rehabtune study; `rehabtune check` re-evaluates it.\n{notes}{}",
        toml::to_string(&doc).expect("best.toml serialises")
    )
}

/// What capping saved ([`EvalStatus::Capped`]): the capped evaluations, the simulated seconds
/// they ran and would have run, and the seconds saved; None when nothing was capped.
pub fn capping_summary(records: &[Record]) -> Option<serde_json::Value> {
    let caps: Vec<&super::log::CapInfo> = records.iter().filter_map(|r| r.cap.as_ref()).collect();
    if caps.is_empty() {
        return None;
    }
    let at: f64 = caps.iter().map(|c| c.at).sum();
    let of: f64 = caps.iter().map(|c| c.of).sum();
    Some(json!({
        "capped": caps.len(),
        "capped_simulated_s": at,
        "capped_full_s": of,
        "simulated_s_saved": of - at,
    }))
}

/// `summary.json`'s `status_counts`: the evaluations of each status (`capped` only where some
/// were).
pub fn status_counts(records: &[Record]) -> serde_json::Map<String, serde_json::Value> {
    let mut counts = serde_json::Map::new();
    for s in EvalStatus::ALL {
        let n = records.iter().filter(|r| r.status == s).count();
        if s != EvalStatus::Capped || n > 0 {
            counts.insert(s.to_string(), n.into());
        }
    }
    counts
}

/// `summary.json`'s `best`: the best record's id, parameters, objectives, the parameters at a
/// bound, and its restart and phase where it has them.
pub fn best_json(study: &Study, b: &Record) -> serde_json::Value {
    let mut j = json!({
        "id": b.id,
        "parameters": study.space.params.iter().zip(&b.params).map(|(p, v)| (p.key.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "objectives": study.objectives.iter().zip(&b.objectives).map(|(o, v)| (o.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "at_bound": at_bounds(study, &b.params).into_iter().map(|(i, b)| (study.space.params[i].key.clone(), json!(b.as_str()))).collect::<serde_json::Map<_, _>>(),
    });
    if let Some(k) = b.restart {
        j["restart"] = json!(k);
    }
    if b.phase != 0 {
        j["phase"] = json!(b.phase);
    }
    j
}

/// Write every output of a finished (or merged) study.
pub fn write(
    study: &Study,
    records: &[Record],
    stop: StopReason,
    out: &Path,
    extra: serde_json::Value,
) -> Result<()> {
    std::fs::create_dir_all(out)?;
    table(study, records).write_parquet(&out.join("evaluations.parquet"))?;
    let best = best(records);
    let best_path = out.join("best.toml");
    match best {
        Some(b) => crate::output::write_text(&best_path, &best_toml(study, b))?,
        None => {
            let _ = std::fs::remove_file(&best_path);
        }
    }
    if study.objectives.len() == 2 {
        let ok: Vec<&Record> = records
            .iter()
            .filter(|r| r.status == EvalStatus::Ok)
            .collect();
        let pts: Vec<Vec<f64>> = ok.iter().map(|r| r.objectives.clone()).collect();
        let front: Vec<Record> = pareto_front(&pts)
            .into_iter()
            .map(|i| ok[i].clone())
            .collect();
        table(study, &front).write_parquet(&out.join("pareto.parquet"))?;
    }
    let counts = status_counts(records);
    let summary = json!({
        "study_file": study.path.display().to_string(),
        "study_hash": study.hash,
        "system": study.system.name(),
        "solver": study.solver.name(),
        "seed": study.seed,
        "evaluations": records.len(),
        "status_counts": counts,
        "stop_reason": stop,
        "best": best.map(|b| best_json(study, b)),
        "wall_time_total": records.iter().map(|r| r.wall_time).sum::<f64>(),
        "run": extra,
    });
    let mut summary = summary;
    if let Some(c) = capping_summary(records) {
        summary["capping"] = c;
    }
    if has_phases(study, records) {
        summary["phases"] = phase_summary(study, records);
    }
    write_json(&out.join("summary.json"), &summary)
}
