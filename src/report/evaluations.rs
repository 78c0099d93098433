//! The evaluations table of a study page: every row of `evaluations.parquet` as JSON data for
//! the page's script, which sorts (click or keyboard on a header), filters by status and shows
//! the rows in pages, so 10 000 evaluations open without a freeze.
//!
//! Columns: `id`; any column another part of rehabtune adds that is not a float (a restart, a
//! shard, a phase: shown generically); the parameters; the objectives; each constraint's metric
//! where the table holds it; status, message and wall time. Metric columns stay in the Parquet
//! file.

use std::path::Path;

use serde_json::{json, Value};

use super::html::esc;
use crate::plot::data::Frame;

/// A constraint as the table shows it.
#[derive(Debug, Clone)]
pub struct ConstraintCol {
    /// Its name.
    pub label: String,
    /// The metric it bounds.
    pub metric: String,
    /// Lower bound.
    pub min: Option<f64>,
    /// Upper bound.
    pub max: Option<f64>,
}

/// What the table needs to know of the study.
pub struct Spec<'a> {
    /// Parameter keys.
    pub params: &'a [String],
    /// Objective names.
    pub objectives: &'a [String],
    /// Constraints.
    pub constraints: &'a [ConstraintCol],
    /// Id of the best evaluation.
    pub best: Option<u64>,
}

const TAIL: [&str; 3] = ["status", "message", "wall_time"];

/// The table data (`columns`, `rows`, `best`, `objective`) from `dir/evaluations.parquet`.
pub fn data(dir: &Path, spec: &Spec) -> anyhow::Result<Value> {
    let ev = Frame::read(&dir.join("evaluations.parquet"))?;
    let names = ev.names();
    let mut cols: Vec<(String, &str, String)> = vec![("id".into(), "id", "evaluation id".into())];
    let known = |n: &str| {
        n == "id"
            || TAIL.contains(&n)
            || spec.params.iter().any(|p| p == n)
            || spec.objectives.iter().any(|o| o == n)
    };
    for n in &names {
        if !known(n) && !ev.is_float(n) {
            cols.push((n.clone(), "run", n.clone()));
        }
    }
    for p in spec.params {
        cols.push((p.clone(), "param", format!("parameter {p}")));
    }
    for o in spec.objectives {
        cols.push((o.clone(), "objective", format!("objective {o} (minimised)")));
    }
    for c in spec.constraints {
        if names.contains(&c.metric) && !cols.iter().any(|x| x.0 == c.metric) {
            let bounds = match (c.min, c.max) {
                (Some(a), Some(b)) => format!("{a} ≤ {} ≤ {b}", c.metric),
                (Some(a), None) => format!("{} ≥ {a}", c.metric),
                (None, Some(b)) => format!("{} ≤ {b}", c.metric),
                (None, None) => c.metric.clone(),
            };
            cols.push((
                c.metric.clone(),
                "constraint",
                format!("constraint {}: {bounds}", c.label),
            ));
        }
    }
    for t in TAIL {
        if names.iter().any(|n| n == t) {
            cols.push((
                t.into(),
                if t == "wall_time" { "time" } else { t },
                t.into(),
            ));
        }
    }
    let mut columns = Vec::new();
    let mut values: Vec<Vec<Value>> = Vec::new();
    for (name, group, title) in &cols {
        let group: &str = group;
        let numeric = ev.is_numeric(name);
        let integer = numeric && !ev.is_float(name);
        let v: Vec<Value> = if numeric {
            ev.f64(name)?
                .into_iter()
                .map(|x| match integer && x.is_finite() {
                    true => Value::from(x as i64),
                    false => Value::from(x),
                })
                .collect()
        } else {
            ev.str(name)?.into_iter().map(Value::from).collect()
        };
        columns.push(json!({"name": name, "group": group, "kind": if numeric {"num"} else {"str"}, "title": title}));
        values.push(v);
    }
    let rows: Vec<Value> = (0..ev.height())
        .map(|i| Value::Array(values.iter().map(|c| c[i].clone()).collect()))
        .collect();
    let objective = cols.iter().position(|c| c.1 == "objective");
    Ok(json!({"columns": columns, "rows": rows, "best": spec.best, "objective": objective}))
}

/// The table's HTML: the controls and an empty table the script fills, and the data.
pub fn html(data: &Value) -> String {
    let n = data["rows"].as_array().map_or(0, Vec::len);
    format!(
        "<div id=\"evals\" class=\"evals\" data-rows=\"{n}\">\n\
         <div class=\"controls\" role=\"group\" aria-label=\"table controls\">\n\
         <fieldset id=\"evals-status\"><legend>status</legend></fieldset>\n\
         <label>rows per page <select id=\"evals-size\">\
         <option>50</option><option selected>100</option><option>500</option><option>1000</option>\
         <option value=\"all\">all</option></select></label>\n\
         <button type=\"button\" id=\"evals-prev\">previous</button>\
         <button type=\"button\" id=\"evals-next\">next</button>\n\
         <span id=\"evals-info\" aria-live=\"polite\"></span></div>\n\
         <p class=\"hint\">Click a column header (or focus it and press Enter) to sort; again to reverse. \
         Numbers show 5 significant digits; hover for the full value. Link a view with \
         <code>#sort=objective</code>, <code>#sort=COLUMN&amp;dir=desc</code>, \
         <code>#status=ok</code>, <code>#size=all</code>, <code>#page=2</code>.</p>\n\
         <div class=\"scroll\"><table id=\"evals-table\" class=\"data\"><caption>{}</caption>\
         <thead></thead><tbody></tbody></table></div>\n\
         <noscript><p>The evaluations table needs JavaScript; every row is in \
         <code>evaluations.parquet</code>.</p></noscript>\n\
         <script type=\"application/json\" id=\"evals-data\">{}</script>\n</div>\n",
        esc(&format!("{n} evaluations")),
        super::html::script_json(data)
    )
}
