//! The engine on the real systems: Nelder–Mead from the paper's gains on condition 1 of \[G\]
//! reaches an objective at least as good as the best point of a 5×5 grid; every shipped study
//! validates and its start point evaluates `ok`.

use std::path::Path;

use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::log::{EvalStatus, Record};
use rehabtune::tune::progress::Progress;
use rehabtune::tune::{report, solver, Study};

fn run(text: &str) -> Vec<Record> {
    let study = Study::from_text(Path::new("test.toml"), text).expect("valid study");
    let ev = Evaluator::unlogged(&study);
    solver::run(&ev, None).expect("study runs");
    ev.finish()
}

/// Condition 1 over 12 s (6 cycles); hip and knee k_s, the other gains at the paper's values.
fn condition_1(solver: &str) -> String {
    format!(
        r#"
system = "gait"
preset = 1
seed = 1
[config]
gait.duration = 12.0
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
points = 5
start = 0.65
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
points = 5
start = 0.5
[[objective]]
name = "rrmse"
[[objective.term]]
metric = "rrmse_hip"
reduce = "mean"
[[objective.term]]
metric = "rrmse_knee"
reduce = "mean"
{solver}
"#
    )
}

#[test]
fn nelder_mead_from_the_paper_gains_beats_a_5x5_grid_on_condition_1() {
    let grid = run(&condition_1("[solver]\nname = \"grid\"\n"));
    assert_eq!(grid.len(), 25);
    assert!(grid.iter().all(|r| r.status == EvalStatus::Ok));
    let g = report::best(&grid).unwrap();
    let nm = run(&condition_1(
        "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 80\n",
    ));
    // It started at the paper's gains…
    assert_eq!(nm[0].params, vec![0.65, 0.5]);
    let paper = nm[0].objectives[0];
    let n = report::best(&nm).unwrap();
    // …improved on them, and is at least as good as the grid's best point.
    assert!(
        n.objectives[0] < paper,
        "{} vs paper {paper}",
        n.objectives[0]
    );
    assert!(
        n.objectives[0] <= g.objectives[0],
        "Nelder–Mead {} at {:?} vs grid {} at {:?}",
        n.objectives[0],
        n.params,
        g.objectives[0],
        g.params
    );
}

#[test]
fn shipped_studies_validate_and_their_start_points_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut names = Vec::new();
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            names.push(path);
        }
    }
    names.sort();
    let expected = [
        "bws_force",
        "bws_position",
        "gait_period",
        "gait_robust",
        "gait_waveform",
    ];
    for e in expected {
        assert!(
            names.iter().any(|p| p.file_stem().unwrap() == e),
            "studies/{e}.toml missing"
        );
    }
    for path in names {
        let study = Study::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let ev = Evaluator::new(
            &study,
            None,
            Vec::new(),
            study.budget.start(1),
            Progress::new(false, 0),
        );
        let start: Vec<f64> = study.space.params.iter().map(|p| p.start_value()).collect();
        let r = ev.evaluate(0, &start);
        assert_eq!(
            r.status,
            EvalStatus::Ok,
            "{}: {:?}",
            path.display(),
            r.message
        );
        assert!(r.objectives[0].is_finite() && r.objectives[0] < study.penalty);
        if study.population.is_some() {
            assert!(study.patients.len() >= 2, "{}", path.display());
        }
    }
}
