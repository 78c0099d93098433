//! The study page: the answer first (the best gains against the start point, each scored by the
//! study's objectives, a note beside each parameter at a bound of its range, and the commands
//! that re-check and resume it), what ran, every
//! evaluation, the figures and the sensitivity of the best point.

use std::path::Path;

use anyhow::Context;
use serde_json::Value;

use super::evaluations::{self, ConstraintCol, Spec};
use super::html::{esc, num, table, Page};
use super::study_ran::{phases, what_ran};
use crate::plot::data::{read_json, Frame};
use crate::tune::eval::Evaluator;
use crate::tune::Study;

/// A scored point: objectives, status and message.
struct Scored {
    objectives: Vec<f64>,
    status: String,
    message: String,
    /// Where the score comes from.
    source: String,
}

/// The page of the study in `dir`.
pub fn page(dir: &Path) -> anyhow::Result<String> {
    let text = crate::plot::study::study_text(dir).with_context(|| {
        format!(
            "{}: no study text (best.toml or evaluations.jsonl)",
            dir.display()
        )
    })?;
    let file = read_json(&dir.join("summary.json"))
        .ok()
        .and_then(|s| s["study_file"].as_str().map(String::from))
        .unwrap_or_else(|| "study.toml".into());
    let study = Study::from_text(Path::new(&file), &text)
        .with_context(|| format!("{}: the stored study text", dir.display()))?;
    let (summary, damaged) = super::summary::checked(dir, &study)?;
    let doc: toml::Table = text.parse().unwrap_or_default();
    let params: Vec<String> = study.space.params.iter().map(|p| p.key.clone()).collect();
    let objectives: Vec<String> = study.objectives.iter().map(|o| o.name.clone()).collect();
    let constraints: Vec<ConstraintCol> = study
        .constraints
        .iter()
        .map(|c| ConstraintCol {
            label: c.label(),
            metric: c.metric.clone(),
            min: c.min,
            max: c.max,
        })
        .collect();
    let best_id = summary["best"]["id"].as_u64();
    let data = evaluations::data(
        dir,
        &Spec {
            params: &params,
            objectives: &objectives,
            constraints: &constraints,
            best: best_id,
        },
    )?;
    let name = dir
        .file_name()
        .map_or("study".into(), |n| n.to_string_lossy().into_owned());
    let mut page = Page::new(&format!("Study {name}"));
    let description = doc.get("description").and_then(|d| d.as_str());
    page.para(&format!(
        "{}{} on the {} system; study file {}.",
        description.map_or(String::new(), |d| format!("{d}: ")),
        study
            .phases()
            .iter()
            .map(|p| p.solver.name())
            .collect::<Vec<_>>()
            .join(" then "),
        study.system.name(),
        study.path.display()
    ));
    page.raw(
        "<nav><a href=\"#answer\">answer</a> · <a href=\"#ran\">what ran</a> · \
              <a href=\"#evaluations\">evaluations</a> · <a href=\"#figures\">figures</a> · \
              <a href=\"#sensitivity\">sensitivity</a></nav>\n",
    );
    if let Some(note) = damaged {
        page.raw(&format!("<p class=\"warn\">{}</p>\n", esc(&note)));
    }
    answer(&mut page, dir, &study, &summary, &data);
    page.raw(&not_a_local_optimum(&summary));
    what_ran(&mut page, &study, &doc, &summary, &data);
    page.raw(&phases(&summary));
    page.section("evaluations", "Evaluations");
    page.raw(&evaluations::html(&data));
    page.section("figures", "Figures");
    page.raw(&super::figures_html(dir));
    page.section("sensitivity", "Sensitivity of the best point");
    page.raw(&sensitivity(dir, &params, &objectives));
    Ok(page.finish())
}

/// The start point: the study's `start` values (the middle of the range where none is given),
/// scored from the logged evaluation there, else by one unlogged evaluation.
fn start_score(study: &Study, start: &[f64], data: &Value) -> Scored {
    let cols = data["columns"].as_array().cloned().unwrap_or_default();
    let at = |n: &str| cols.iter().position(|c| c["name"] == n);
    let pcols: Vec<Option<usize>> = study.space.params.iter().map(|p| at(&p.key)).collect();
    let ocols: Vec<Option<usize>> = study.objectives.iter().map(|o| at(&o.name)).collect();
    let rows = data["rows"].as_array().cloned().unwrap_or_default();
    let hit = rows.iter().find(|r| {
        pcols.iter().zip(start).all(|(c, v)| {
            c.and_then(|c| r[c].as_f64())
                .is_some_and(|x| x.to_bits() == v.to_bits())
        })
    });
    if let Some(r) = hit {
        let s = at("status").and_then(|c| r[c].as_str()).unwrap_or("ok");
        return Scored {
            objectives: ocols
                .iter()
                .map(|c| c.and_then(|c| r[c].as_f64()).unwrap_or(f64::NAN))
                .collect(),
            status: s.to_string(),
            message: at("message")
                .and_then(|c| r[c].as_str())
                .unwrap_or("")
                .to_string(),
            source: format!("the study's evaluation #{}", r[0]),
        };
    }
    let rec = Evaluator::unlogged(study).evaluate(0, start);
    Scored {
        objectives: rec.objectives,
        status: rec.status.to_string(),
        message: rec.message.unwrap_or_default(),
        source: "one evaluation made for this page (not a study evaluation)".into(),
    }
}

fn answer(page: &mut Page, dir: &Path, study: &Study, summary: &Value, data: &Value) {
    page.section("answer", "The answer");
    let best = &summary["best"];
    let Some(best_id) = best["id"].as_u64() else {
        page.para(
            "No feasible evaluation: every evaluation failed, diverged or was infeasible \
                   (see the status counts and messages below).",
        );
        return;
    };
    let start: Vec<f64> = study.space.params.iter().map(|p| p.start_value()).collect();
    let s = start_score(study, &start, data);
    let values: Vec<f64> = study
        .space
        .params
        .iter()
        .map(|p| best["parameters"][&p.key].as_f64().unwrap_or(f64::NAN))
        .collect();
    let bounds = crate::tune::report::at_bounds(study, &values);
    let mut rows = Vec::new();
    for (i, (p, v0)) in study.space.params.iter().zip(&start).enumerate() {
        let b = values[i];
        let flag = bounds
            .iter()
            .find(|(j, _)| *j == i)
            .map_or(String::new(), |(_, bound)| {
                format!(" <span class=\"warn\">{}</span>", esc(bound.advice()))
            });
        let origin = if p.start.is_some() {
            "study start"
        } else {
            "middle of range"
        };
        rows.push(vec![
            format!("<code>{}</code>", esc(&p.key)),
            format!("{} <small>({origin})</small>", num(*v0)),
            format!("<b>{}</b>{flag}", num(b)),
            num(b - v0),
            format!("[{}, {}]", num(p.lower), num(p.upper)),
        ]);
    }
    let head = |h: &[&str]| h.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    page.raw(&format!("<p>Best: evaluation <b>#{best_id}</b>.</p>\n"));
    if !bounds.is_empty() {
        page.raw(&format!(
            "<p class=\"warn\">{} of the best point within 1 % of a bound of its range \
             (on its scale): the optimum may lie outside the box.</p>\n",
            match bounds.len() {
                1 => "One parameter".to_string(),
                n => format!("{n} parameters"),
            }
        ));
    }
    page.raw(&table(
        "answer",
        &head(&["parameter", "start", "best", "change", "range"]),
        &rows,
    ));
    let mut rows = Vec::new();
    for (i, o) in study.objectives.iter().enumerate() {
        let b = best["objectives"][&o.name].as_f64().unwrap_or(f64::NAN);
        let a = s.objectives.get(i).copied().unwrap_or(f64::NAN);
        let gain = if s.status == "ok" {
            let rel = if a != 0.0 {
                format!(" ({:.1} %)", 100.0 * (a - b) / a.abs())
            } else {
                String::new()
            };
            format!("{}{}", num(a - b), esc(&rel))
        } else {
            format!("start is {} (scored as the penalty)", esc(&s.status))
        };
        rows.push(vec![
            format!("<code>{}</code>", esc(&o.name)),
            num(a),
            format!("<b>{}</b>", num(b)),
            gain,
        ]);
    }
    page.raw(&table(
        "answer",
        &head(&["objective (minimised)", "start", "best", "improvement"]),
        &rows,
    ));
    let mut note = format!("Start point scored from {}; status {}", s.source, s.status);
    if !s.message.is_empty() {
        note.push_str(&format!(": {}", s.message));
    }
    page.para(&format!("{note}."));
    let d = dir.display().to_string();
    let shard = summary["run"]["shard"]
        .as_array()
        .map(|a| format!(" --shard {}/{}", a[0], a[1]))
        .unwrap_or_default();
    // The folder as it was given (a relative path stays relative): the commands are what a
    // user types from where the page was written. A folder without its log (a committed or
    // copied result) cannot be resumed: the study is run again instead.
    if dir.join(crate::tune::log::LOG_FILE).is_file() {
        page.raw("<p>Re-check the best gains (exit 0 only within their tolerance), and resume the study:</p>\n");
        page.pre(&format!(
            "rehabtune check {d}/best.toml\nrehabtune study {} --out {d} --resume{shard}",
            study.path.display()
        ));
    } else {
        page.raw(
            "<p>Re-check the best gains (exit 0 only within their tolerance), and run the \
             study again (this folder keeps no evaluation log to resume):</p>\n",
        );
        page.pre(&format!(
            "rehabtune check {d}/best.toml\nrehabtune study {}{shard}",
            study.path.display()
        ));
    }
}
/// The sensitivity results as a table: the one-at-a-time points around the best, and the
/// Monte-Carlo cloud summarised.
fn sensitivity(dir: &Path, params: &[String], objectives: &[String]) -> String {
    let path = dir.join("sensitivity.parquet");
    if !path.is_file() {
        return "<p>No sensitivity analysis in this folder (a shard, a merge, or \
                <code>--no-sensitivity</code>).</p>\n"
            .into();
    }
    let read = || -> anyhow::Result<String> {
        let t = Frame::read(&path)?;
        let kind = t.str("kind")?;
        let par = t.str("parameter")?;
        let off = t.f64("offset")?;
        let status = t.str("status")?;
        let obj: Vec<Vec<f64>> = objectives
            .iter()
            .map(|o| t.f64(o))
            .collect::<anyhow::Result<_>>()?;
        let vals: Vec<Vec<f64>> = params
            .iter()
            .map(|p| t.f64(p))
            .collect::<anyhow::Result<_>>()?;
        let b = kind.iter().position(|k| k == "best");
        let mut header: Vec<String> = ["point", "parameter", "offset (of range)", "value"]
            .map(String::from)
            .to_vec();
        header.extend(objectives.iter().cloned());
        header.push(format!("Δ {} vs best", objectives[0]));
        header.push("status".into());
        let mut rows = Vec::new();
        let mut cloud = Vec::new();
        for i in 0..t.height() {
            if kind[i] == "cloud" {
                cloud.push(i);
                continue;
            }
            let pv = params
                .iter()
                .position(|p| *p == par[i])
                .map_or(f64::NAN, |p| vals[p][i]);
            let mut r = vec![
                esc(&kind[i]),
                format!("<code>{}</code>", esc(&par[i])),
                format!("{:+.1} %", 100.0 * off[i]),
                num(pv),
            ];
            r.extend(obj.iter().map(|o| num(o[i])));
            r.push(b.map_or(String::new(), |b| num(obj[0][i] - obj[0][b])));
            r.push(esc(&status[i]));
            rows.push(r);
        }
        let mut s = table("sensitivity", &header, &rows);
        if !cloud.is_empty() {
            let mut v: Vec<f64> = cloud
                .iter()
                .filter(|&&i| status[i] == "ok")
                .map(|&i| obj[0][i])
                .collect();
            v.sort_by(f64::total_cmp);
            let ok = v.len();
            let q = |f: f64| {
                v.get(((ok as f64 - 1.0) * f).round() as usize)
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            s.push_str(&format!(
                "<p>Monte-Carlo cloud: {} points, every parameter moved at random within the ± offset above; {ok} ok; \
                 {} min {}, median {}, max {}.</p>\n",
                cloud.len(), esc(&objectives[0]), num(q(0.0)), num(q(0.5)), num(q(1.0))
            ));
        }
        Ok(s)
    };
    read().unwrap_or_else(|e| format!("<p class=\"warn\">{}</p>\n", esc(&format!("{e:#}"))))
}

/// A visible note when the sensitivity analysis found a feasible point better than the best
/// (`summary.json`'s `sensitivity_better`): the best is not a local optimum. Empty otherwise.
fn not_a_local_optimum(summary: &Value) -> String {
    let b = &summary["sensitivity_better"];
    let (Some(value), Some(best)) = (b["value"].as_f64(), b["best"].as_f64()) else {
        return String::new();
    };
    let at: Vec<String> = b["parameters"]
        .as_object()
        .map(|m| {
            m.iter()
                .map(|(k, v)| {
                    format!(
                        "<code>{}</code> = {}",
                        esc(k),
                        num(v.as_f64().unwrap_or(f64::NAN))
                    )
                })
                .collect()
        })
        .unwrap_or_default();
    let how = match b["kind"].as_str() {
        Some("cloud") => "in the Monte-Carlo cloud".to_string(),
        _ => format!(
            "with <code>{}</code> moved {:+.1} % of its range",
            esc(b["parameter"].as_str().unwrap_or("")),
            100.0 * b["offset"].as_f64().unwrap_or(0.0)
        ),
    };
    format!(
        "<p class=\"warn\"><strong>The best is not a local optimum.</strong> The sensitivity \
         analysis found {} = {} (the best: {}) {how}, at {}. Run <code>rehabtune study FILE \
         --polish</code> to polish it with a local phase from there.</p>\n",
        esc(b["objective"].as_str().unwrap_or("the objective")),
        num(value),
        num(best),
        at.join(", ")
    )
}
