//! The `reproduce` page: the claims table (the paper's statement, the reproduced figure, the
//! tolerance, pass or fail), every figure with its caption, and the run times.
//!
//! Run times are not in `summary.json` (which must stay byte-identical when `results/paper` is
//! regenerated); `reproduce` hands them over, and the page keeps them in a JSON element, so that
//! `rehabtune report` rewriting the page later keeps them too.

use std::path::Path;

use serde_json::{json, Value};

use super::html::{esc, num, table, Page};
use crate::plot::data::read_json;

/// Id of the page's JSON element holding the run times.
const TIMES_ID: &str = "run-times";

/// Wall times of a `reproduce` run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTimes {
    /// The whole run, s.
    pub total: f64,
    /// Each experiment's simulation, s, by name.
    pub experiments: Vec<(String, f64)>,
}

impl RunTimes {
    fn to_json(&self) -> Value {
        json!({
            "total": self.total,
            "experiments": self.experiments.iter().map(|(n, t)| json!({"name": n, "seconds": t})).collect::<Vec<_>>(),
        })
    }

    fn from_json(v: &Value) -> Option<Self> {
        Some(RunTimes {
            total: v["total"].as_f64()?,
            experiments: v["experiments"]
                .as_array()?
                .iter()
                .filter_map(|e| Some((e["name"].as_str()?.to_string(), e["seconds"].as_f64()?)))
                .collect(),
        })
    }

    /// The run times kept in an existing page, if any.
    pub fn from_page(html: &str) -> Option<Self> {
        let open = format!("<script type=\"application/json\" id=\"{TIMES_ID}\">");
        let a = html.find(&open)? + open.len();
        let b = a + html[a..].find("</script>")?;
        Self::from_json(&serde_json::from_str(&html[a..b]).ok()?)
    }
}

/// Is `dir` the output of `reproduce` (a `summary.json` with the claims)?
pub fn is_reproduce(dir: &Path) -> bool {
    read_json(&dir.join("summary.json")).is_ok_and(|s| s["claims"].is_array())
}

/// The page of the `reproduce` folder `dir`; `times` from the run that just ended, else those
/// kept in the folder's existing page.
pub fn page(dir: &Path, times: Option<&RunTimes>) -> anyhow::Result<String> {
    let summary = read_json(&dir.join("summary.json"))?;
    let kept = std::fs::read_to_string(dir.join(super::REPORT_FILE))
        .ok()
        .and_then(|h| RunTimes::from_page(&h));
    let times = times.cloned().or(kept);
    let claims = summary["claims"].as_array().cloned().unwrap_or_default();
    let passed = claims.iter().filter(|c| c["pass"] == true).count();
    let mut page = Page::new("Reproduced claims of [G] and [B]");
    page.para(&format!(
        "{passed} of {} claims pass. [G]: gait-trajectory adaptation (Luo et al. 2016); [B]: active \
         body-weight support (Yu et al. 2016). Regenerate with `rehabtune reproduce`.",
        claims.len()
    ));
    page.raw(
        "<nav><a href=\"#claims\">claims</a> · <a href=\"#times\">run times</a> · \
              <a href=\"#figures\">figures</a></nav>\n",
    );
    page.section("claims", "Claims");
    let header: Vec<String> = ["claim", "paper", "reproduced", "tolerance", "result"]
        .map(String::from)
        .to_vec();
    let rows: Vec<Vec<String>> = claims
        .iter()
        .map(|c| {
            let s = |k: &str| esc(c[k].as_str().unwrap_or(""));
            let pass = c["pass"] == true;
            vec![
                format!("<b>{}</b>", s("id")),
                s("statement"),
                s("figure"),
                s("tolerance"),
                if pass {
                    "<span class=\"pass\">pass</span>".into()
                } else {
                    "<span class=\"fail\">FAIL</span>".into()
                },
            ]
        })
        .collect();
    page.raw(&table("claims", &header, &rows));
    page.section("times", "Run times");
    let exps = summary["experiments"]
        .as_array()
        .cloned()
        .unwrap_or_default();
    match &times {
        Some(t) => {
            page.para(&format!("The whole run (simulations, tables, claims, figures): {:.2} s wall time; the experiments run in parallel.", t.total));
            let rows: Vec<Vec<String>> = exps
                .iter()
                .map(|e| {
                    let n = e["name"].as_str().unwrap_or("");
                    let s = t
                        .experiments
                        .iter()
                        .find(|x| x.0 == n)
                        .map_or(f64::NAN, |x| x.1);
                    vec![
                        format!("<code>{}</code>", esc(n)),
                        esc(e["status"].as_str().unwrap_or("")),
                        num(s),
                    ]
                })
                .collect();
            page.raw(&table(
                "times",
                &["experiment", "status", "simulation (s)"].map(String::from),
                &rows,
            ));
            page.json(TIMES_ID, &t.to_json());
        }
        None => {
            page.para("Run times not recorded: they are taken when `rehabtune reproduce` writes this page.");
        }
    }
    page.section("figures", "Figures");
    if crate::plot::figures_dir(dir).is_dir() {
        page.raw("<h3>Comparisons</h3>\n");
        page.raw(&super::figures_html(dir));
    }
    for e in &exps {
        let n = e["name"].as_str().unwrap_or("");
        page.raw(&format!("<h3 id=\"fig-{0}\">{0}</h3>\n", esc(n)));
        page.raw(&super::figures_html(&dir.join(n)));
    }
    Ok(page.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_times_survive_a_rewrite_of_the_page() {
        let t = RunTimes {
            total: 3.25,
            experiments: vec![("gait-c1".into(), 0.5), ("bws-walk".into(), 1.0 / 3.0)],
        };
        let mut p = Page::new("x");
        p.json(TIMES_ID, &t.to_json());
        assert_eq!(RunTimes::from_page(&p.finish()), Some(t));
        assert_eq!(RunTimes::from_page("<html></html>"), None);
    }
}
