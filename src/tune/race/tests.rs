//! The race's derived study files and plans, from the shipped studies.

use super::*;

use crate::tune::spec::SolverSpec;

fn study_of(name: &str) -> Study {
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("studies/{name}.toml"));
    Study::load(&f).unwrap()
}

fn evals(n: u64) -> RunBudget {
    RunBudget::new(Some(n), None).unwrap()
}

#[test]
fn seeds_are_a_count_or_a_list() {
    assert_eq!(parse_seeds("3").unwrap(), vec![1, 2, 3]);
    assert_eq!(parse_seeds("1,2,5").unwrap(), vec![1, 2, 5]);
    assert_eq!(parse_seeds("7,").unwrap(), vec![7]);
    for bad in ["0", "-1", "x", "1,1", ",", "1001"] {
        assert!(parse_seeds(bad).unwrap_err().contains("--seeds"), "{bad}");
    }
}

#[test]
fn solvers_are_known_names_each_once() {
    assert_eq!(parse_solvers("lhs, pso").unwrap(), vec!["lhs", "pso"]);
    let e = parse_solvers("lhs,simplex").unwrap_err();
    assert!(e.contains("`simplex`") && e.contains("cmaes"), "{e}");
    assert!(parse_solvers("pso,pso").is_err());
    assert!(check_budget(0).is_err() && check_budget(MAX_EVALUATIONS + 1).is_err());
    assert!(check_budget(1).is_ok());
}

/// Every shipped study (every system, population and constraint set they have) derives a
/// valid run for every solver; a grid needs `points` on every parameter.
#[test]
fn every_shipped_study_derives_a_valid_run_for_every_solver() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 5, "{files:?}");
    for f in files {
        let study = Study::load(&f).unwrap();
        for solver in SOLVERS {
            let text = derive_text(&study, solver, 7, evals(600)).unwrap();
            let grid_ok = study.space.grid_size().is_some();
            match Study::from_text(&f, &text) {
                Ok(run) => {
                    assert_eq!(run.solver.name(), *solver);
                    assert_eq!((run.seed, run.budget.max_evaluations), (7, Some(600)));
                    assert_eq!(run.budget.wall_clock, None);
                    assert_eq!(run.patients, study.patients, "{}", f.display());
                    assert_eq!(run.objectives, study.objectives);
                    assert_eq!(run.space.params, study.space.params);
                    // A one-solver study's own candidate keeps its settings (a chain's
                    // one-solver candidates take the defaults: checked below).
                    if study.chain.is_empty()
                        && *solver == study.solver.name()
                        && !study.solver.is_sampling()
                    {
                        assert_eq!(run.solver, study.solver, "own settings kept");
                    }
                }
                Err(e) => assert!(
                    *solver == "grid" && !grid_ok,
                    "{} with {solver}: {e}",
                    f.display()
                ),
            }
        }
        // A chain study's own chain as a candidate keeps every phase's settings.
        if !study.chain.is_empty() {
            let own: Vec<&str> = study.chain.iter().map(|p| p.solver.name()).collect();
            let text = derive_text(&study, &own.join("+"), 7, evals(600)).unwrap();
            let run = Study::from_text(&f, &text).unwrap();
            let solvers = |s: &Study| s.chain.iter().map(|p| p.solver.clone()).collect::<Vec<_>>();
            assert_eq!(
                solvers(&run),
                solvers(&study),
                "{}: own chain kept",
                f.display()
            );
        }
    }
}

/// A chain candidate derives a `[[phase]]` study whose phase budgets add up to the race's
/// budget, the local phase last with a quarter of it; a chain study raced with one solver
/// loses its phases.
#[test]
fn a_chain_candidate_derives_a_phase_chain_of_the_budget() {
    assert_eq!(chain_budgets(2, 600), vec![450, 150]);
    assert_eq!(chain_budgets(3, 601), vec![226, 225, 150]);
    assert_eq!(parse_solvers("lhs+nelder-mead,pso").unwrap().len(), 2);
    assert!(parse_solvers("lhs+simplex").is_err());
    assert!(parse_solvers("pso@ipop")
        .unwrap_err()
        .contains("cmaes@ipop"));
    let text = derive_text(&study_of("bws_force"), "cmaes@ipop", 1, evals(600)).unwrap();
    let run = Study::from_text(Path::new("x.toml"), &text).unwrap();
    let SolverSpec::Cmaes(c) = &run.solver else {
        panic!("not cmaes")
    };
    assert!(c.ipop && c.tol_x() == 1e-8 && c.tol_fun() == 1e-6);
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/bws_force.toml");
    let study = Study::load(&f).unwrap();
    let text = derive_text(&study, "lhs+nelder-mead", 3, evals(600)).unwrap();
    let run = Study::from_text(&f, &text).unwrap();
    let phases = run.phases();
    assert_eq!(phases.len(), 2);
    assert_eq!(phases[0].solver.name(), "lhs");
    assert_eq!(phases[1].solver.name(), "nelder-mead");
    assert_eq!(run.budget.max_evaluations, Some(600));
    assert_eq!(run.seed, 3);
    let single = derive_text(&run, "pso", 3, evals(600)).unwrap();
    let back = Study::from_text(&f, &single).unwrap();
    assert!(back.chain.is_empty());
    assert_eq!(back.solver.name(), "pso");
}

/// At equal wall time a single solver gets the study's `wall_clock` (and no evaluation
/// limit without `--budget`), a chain's phases shares of it (the last a quarter) and the
/// study none; a hypercube needs `--budget` for its size; the flags are checked.
#[test]
fn a_wall_clock_race_gives_each_run_and_phase_its_time() {
    let f = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/bws_force.toml");
    let study = Study::load(&f).unwrap();
    let clock = RunBudget::new(None, Some(12.0)).unwrap();
    let run = Study::from_text(&f, &derive_text(&study, "pso", 1, clock).unwrap()).unwrap();
    assert_eq!(run.budget.wall_clock, Some(12.0));
    assert_eq!(run.budget.max_evaluations, None);
    let text = derive_text(&study, "pso+nelder-mead", 1, clock).unwrap();
    let run = Study::from_text(&f, &text).unwrap();
    assert_eq!(run.budget.wall_clock, None);
    let phases = run.phases();
    let clocks: Vec<Option<f64>> = phases.iter().map(|p| p.wall_clock).collect();
    assert_eq!(clocks, [Some(9.0), Some(3.0)]);
    assert!(phases
        .iter()
        .all(|p| p.max_evaluations == Some(MAX_EVALUATIONS / 2)));
    let e = derive_text(&study, "lhs+nelder-mead", 1, clock).unwrap_err();
    assert!(e.contains("--budget") && e.contains("`lhs`"), "{e}");
    let both = RunBudget::new(Some(800), Some(12.0)).unwrap();
    let text = derive_text(&study, "lhs+nelder-mead", 1, both).unwrap();
    let run = Study::from_text(&f, &text).unwrap();
    assert_eq!(run.budget.max_evaluations, Some(800));
    assert_eq!(run.phases()[1].wall_clock, Some(3.0));
    assert_eq!(chain_shares(3, 12.0), vec![4.5, 4.5, 3.0]);
    assert!(RunBudget::new(None, None)
        .unwrap_err()
        .contains("--wall-clock"));
    for w in [0.0, -1.0, f64::NAN, 2e9] {
        assert!(RunBudget::new(None, Some(w))
            .unwrap_err()
            .contains("(0, 1e9]"));
    }
    assert_eq!(both.describe(), "12 s of wall time or 800 evaluations");
}

#[test]
fn median_of_odd_and_even_counts() {
    assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
    assert_eq!(median(&[4.0, 1.0, 2.0, 3.0]), Some(2.5));
    assert_eq!(median(&[]), None);
}
