//! What a study ran, on its page ([`super::study`]): the study file's settings, the budget and
//! how it ended, the evaluations, and the phases of a chain or a polished study.

use serde_json::Value;

use super::html::{esc, facts, num, table, Page};
use crate::tune::Study;

/// A TOML value as short text.
fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Table(t) => t
            .iter()
            .map(|(k, v)| format!("{k} = {}", toml_text(v)))
            .collect::<Vec<_>>()
            .join(", "),
        other => other.to_string(),
    }
}

pub(super) fn what_ran(
    page: &mut Page,
    study: &Study,
    doc: &toml::Table,
    summary: &Value,
    data: &Value,
) {
    page.section("ran", "What ran");
    let t = |k: &str| doc.get(k).map(toml_text);
    let n = data["rows"].as_array().map_or(0, Vec::len);
    let mut f: Vec<(String, String)> = vec![
        ("system".into(), esc(study.system.name())),
        (
            "preset".into(),
            esc(&t("preset").unwrap_or_else(|| "defaults".into())),
        ),
        (
            "solver and settings".into(),
            esc(&t("solver").or_else(|| t("phase")).unwrap_or_default()),
        ),
        (
            "budget".into(),
            esc(&t("budget").unwrap_or_else(|| "none: the solver's plan or convergence".into())),
        ),
        (
            "stop reason".into(),
            esc(summary["stop_reason"].as_str().unwrap_or("not recorded")),
        ),
        ("seed".into(), study.seed.to_string()),
        ("penalty".into(), num(study.penalty)),
    ];
    if let Some(p) = t("population") {
        f.push((
            "population".into(),
            esc(&format!("{} patients; {p}", study.patients.len())),
        ));
    }
    f.push(("evaluations".into(), n.to_string()));
    let mut counts: Vec<String> = Vec::new();
    if let Some(c) = summary["status_counts"].as_object() {
        counts = c.iter().map(|(k, v)| format!("{k} {v}")).collect();
    }
    f.push(("counts by status".into(), esc(&counts.join(" · "))));
    if let Some(c) = summary.get("capping") {
        let g = |k: &str| c[k].as_f64().unwrap_or(f64::NAN);
        f.push((
            "capping".into(),
            esc(&format!(
                "{} evaluations stopped once decided: {} simulated s of {} s run, {} s saved",
                c["capped"],
                num(g("capped_simulated_s")),
                num(g("capped_full_s")),
                num(g("simulated_s_saved"))
            )),
        ));
    }
    let run = &summary["run"];
    if let Some(obj) = run.as_object() {
        for (k, v) in obj {
            if k == "wall_time" || v.is_null() {
                continue;
            }
            let v = match v {
                Value::String(s) => s.clone(),
                Value::Array(a) if k == "shard" && a.len() == 2 => format!("{} of {}", a[0], a[1]),
                other => other.to_string(),
            };
            f.push((k.replace('_', " "), esc(&v)));
        }
    }
    if run.get("threads").is_none_or(|v| v.is_null()) {
        f.push(("threads".into(), "not recorded".into()));
    }
    match run["wall_time"].as_f64() {
        Some(w) => {
            let new = n as f64 - run["resumed_from"].as_f64().unwrap_or(0.0);
            f.push(("wall time (evaluations)".into(), format!("{} s", num(w))));
            f.push(("evaluations per second".into(), num(new / w)));
        }
        None => f.push(("wall time".into(), "not recorded".into())),
    }
    if let Some(w) = summary["wall_time_total"].as_f64() {
        f.push((
            "evaluation time, summed".into(),
            format!(
                "{} s ({} s per evaluation)",
                num(w),
                num(w / n.max(1) as f64)
            ),
        ));
    }
    f.push((
        "study file".into(),
        format!(
            "<code>{}</code> (hash {})",
            esc(&study.path.display().to_string()),
            esc(&study.hash)
        ),
    ));
    page.raw(&facts(&f));
    page.raw("<details><summary>The study file's text</summary>\n");
    page.pre(&study.text);
    page.raw("</details>\n");
}

/// The phases of a `[[phase]]` chain or a polished study (`summary.json`'s `phases`): solver,
/// evaluations and best, one row each. Empty for a single solver.
pub(super) fn phases(summary: &Value) -> String {
    let Some(rows) = summary["phases"].as_array() else {
        return String::new();
    };
    let header: Vec<String> = ["phase", "solver", "evaluations", "best id", "best"]
        .map(String::from)
        .to_vec();
    let rows: Vec<Vec<String>> = rows
        .iter()
        .map(|r| {
            let best = r["best"].as_object();
            let value = best
                .and_then(|b| b.iter().find(|(k, _)| *k != "id"))
                .and_then(|(_, v)| v.as_f64());
            vec![
                r["phase"].to_string(),
                esc(r["solver"].as_str().unwrap_or("")),
                r["evaluations"].to_string(),
                best.and_then(|b| b.get("id"))
                    .map_or("—".into(), |v| v.to_string()),
                value.map_or("no feasible evaluation".into(), num),
            ]
        })
        .collect();
    format!("<h3>Phases</h3>\n{}", table("phases", &header, &rows))
}
