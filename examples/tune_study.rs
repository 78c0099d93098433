//! A tuning study through the library: the period-adaptation gains K_p, K_i of \[G\] condition 2
//! by Nelder–Mead (argmin), scored by the period's settling time and overshoot. The same study
//! as a file runs with `rehabtune study`; this shows the pieces: a [`Study`] (parsed from TOML
//! text), an [`Evaluator`] (runs the system, scores, keeps the budget) and the solver driver.
//!
//! `cargo run --release --example tune_study`

use std::path::Path;

use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::{report, solver, Study};

const STUDY: &str = r#"
system = "gait"
preset = 2
seed = 1
penalty = 100.0

[[parameter]]
key = "gait.period.k_p"
lower = 0.5
upper = 10.0
scale = "log"
start = 2.5
[[parameter]]
key = "gait.period.k_i"
lower = 0.1
upper = 5.0
scale = "log"
start = 1.1

[[objective]]
name = "period"
[[objective.term]]
metric = "period"
reduce = "settle_time"
times = "ref_cycle_start"
target = 2.0
tolerance = 0.01
[[objective.term]]
metric = "period"
reduce = "overshoot"
target = 2.0
weight = 10.0

[solver]
name = "nelder-mead"
initial_step = 0.2

[budget]
max_evaluations = 80
"#;

fn main() -> anyhow::Result<()> {
    let study = Study::from_text(Path::new("example.toml"), STUDY)?;
    let ev = Evaluator::unlogged(&study);
    let stop = solver::run(&ev, None)?;
    let records = ev.finish();
    let best = report::best(&records).expect("a feasible evaluation");
    println!("{} evaluations ({stop:?})", records.len());
    for (p, v) in study.space.params.iter().zip(&best.params) {
        println!("  {} = {v:.4}", p.key);
    }
    println!(
        "  objective {:.4} (settling time, s, + 10 × overshoot, s)",
        best.objectives[0]
    );
    Ok(())
}
