//! The page of one simulation run (`simulate gait|bws|full`): its metrics and its figures.

use std::path::Path;

use serde_json::Value;

use super::html::{esc, num, table, Page};
use crate::plot::data::read_json;

/// The page of the run in `dir` (`metrics.json`, `figures/*.svg`).
pub fn page(dir: &Path) -> anyhow::Result<String> {
    let m = read_json(&dir.join("metrics.json"))?;
    let name = dir
        .file_name()
        .map_or("run".into(), |n| n.to_string_lossy().into_owned());
    let mut page = Page::new(&format!("Run {name}"));
    page.section("metrics", "Metrics");
    let mut rows = Vec::new();
    flatten(&m, "", &mut rows);
    page.raw(&table(
        "metrics",
        &["metric", "value"].map(String::from),
        &rows,
    ));
    page.section("figures", "Figures");
    page.raw(&super::figures_html(dir));
    Ok(page.finish())
}

/// Metric rows: scalars as they are, arrays of numbers summarised (count, first, last, min, max).
fn flatten(v: &Value, prefix: &str, rows: &mut Vec<Vec<String>>) {
    let key = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        Value::Object(o) => {
            for (k, x) in o {
                match x {
                    Value::Object(_) => flatten(x, &key(k), rows),
                    other => rows.push(vec![format!("<code>{}</code>", esc(&key(k))), cell(other)]),
                }
            }
        }
        other => rows.push(vec![esc(prefix), cell(other)]),
    }
}

fn cell(v: &Value) -> String {
    match v {
        Value::Number(n) => num(n.as_f64().unwrap_or(f64::NAN)),
        Value::Null => "—".into(),
        Value::Array(a) => {
            let xs: Vec<f64> = a.iter().filter_map(Value::as_f64).collect();
            if xs.len() == a.len() && !xs.is_empty() {
                let lo = xs.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = xs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                format!(
                    "{} values: first {}, last {}, min {}, max {}",
                    xs.len(),
                    num(xs[0]),
                    num(xs[xs.len() - 1]),
                    num(lo),
                    num(hi)
                )
            } else {
                format!("{} entries", a.len())
            }
        }
        Value::String(s) => esc(s),
        Value::Bool(b) => b.to_string(),
        Value::Object(_) => String::new(),
    }
}
