//! `rehabtune reproduce`: every experiment of both papers with the defaults, their tables, and
//! `summary.json` / `summary.md` with each claim of `docs/model.md` §4 checked, and `report.html`
//! (the claims, every figure, the run times).

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::Args;

use crate::output::write_json;
use crate::reproduce::{self, Claim, Experiment, Outcome, Results};

/// Arguments of `reproduce`.
#[derive(Debug, Clone, Args)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "results/paper")]
    pub out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    pub no_plots: bool,
}

/// Run `reproduce`; exit 0 only if every claim passes.
pub fn run(args: &ReproduceArgs) -> anyhow::Result<i32> {
    let t0 = Instant::now();
    super::study::check_out(&args.out)?;
    super::out_kind::check_kind(&args.out, super::out_kind::OutKind::Reproduce)?;
    super::study::create_out(&args.out)?;
    let experiments = reproduce::experiments();
    let (outcomes, seconds): (Vec<Outcome>, Vec<f64>) =
        reproduce::run_all_timed(&experiments, true)?
            .into_iter()
            .unzip();
    for (e, o) in experiments.iter().zip(&outcomes) {
        write_experiment(&args.out.join(&e.name), o)?;
    }
    let claims = reproduce::evaluate(&Results::new(&experiments, &outcomes));
    write_summary(&args.out, &experiments, &outcomes, &claims)?;
    if !args.no_plots {
        let drawn = crate::plot::plot_tree(&args.out)?;
        crate::outln!("drew {} figures", drawn.len());
    }
    let times = crate::report::reproduce::RunTimes {
        total: t0.elapsed().as_secs_f64(),
        experiments: experiments
            .iter()
            .map(|e| e.name.clone())
            .zip(seconds)
            .collect(),
    };
    match crate::report::reproduce::page(&args.out, Some(&times))
        .and_then(|html| crate::report::save(&args.out, &html))
    {
        Ok(p) => crate::outln!("report {}", p.display()),
        Err(e) => eprintln!("warning: report not written: {e:#}"),
    }
    crate::out!("{}", summary_markdown(&claims));
    let passed = claims.iter().filter(|c| c.pass).count();
    crate::outln!(
        "{passed}/{} claims pass; {} experiments in {:.2} s; wrote {}",
        claims.len(),
        experiments.len(),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(if passed == claims.len() { 0 } else { 1 })
}

fn write_experiment(dir: &Path, o: &Outcome) -> anyhow::Result<()> {
    match o {
        Outcome::Gait(run) => super::gait::write_outputs(dir, run),
        Outcome::Bws(run) => {
            super::bws::series_table(run).write_parquet(&dir.join("timeseries.parquet"))?;
            write_json(&dir.join("metrics.json"), &run.to_json())
        }
    }
}

/// The `summary.json` object.
pub fn summary_json(
    experiments: &[Experiment],
    outcomes: &[Outcome],
    claims: &[Claim],
) -> serde_json::Value {
    let exps: Vec<_> = experiments
        .iter()
        .zip(outcomes)
        .map(|(e, o)| {
            let status = match o {
                Outcome::Gait(r) => r.metrics.status.to_string(),
                Outcome::Bws(r) => format!("{:?}", r.metrics.status).to_lowercase(),
            };
            serde_json::json!({ "name": e.name, "status": status })
        })
        .collect();
    serde_json::json!({
        "all_pass": claims.iter().all(|c| c.pass),
        "claims": claims,
        "experiments": exps,
    })
}

fn write_summary(
    dir: &Path,
    experiments: &[Experiment],
    outcomes: &[Outcome],
    claims: &[Claim],
) -> anyhow::Result<()> {
    write_json(
        &dir.join("summary.json"),
        &summary_json(experiments, outcomes, claims),
    )?;
    crate::output::write_text(&dir.join("summary.md"), &summary_markdown(claims))?;
    Ok(())
}

/// The claims as a Markdown table.
pub fn summary_markdown(claims: &[Claim]) -> String {
    let mut s = String::from(
        "| claim | paper | reproduced | tolerance | result |\n|---|---|---|---|---|\n",
    );
    let cell = |t: &str| t.replace('|', "\\|");
    for c in claims {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            c.id,
            cell(c.statement),
            cell(&c.figure),
            cell(c.tolerance),
            if c.pass { "pass" } else { "**FAIL**" }
        ));
    }
    s
}
