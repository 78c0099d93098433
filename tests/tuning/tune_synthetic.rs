//! The solvers on the synthetic system (known optimum f = 0 at x = 0.3, y = 0.6, n = 4; a
//! diverging region x > 0.9 and y > 0.9), through the library.

use crate::tune_common;

use std::path::Path;

use rehabtune::tune::budget::StopReason;
use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::log::{EvalStatus, Record};
use rehabtune::tune::progress::Progress;
use rehabtune::tune::{report, solver, Study};
use tune_common::*;

fn run(text: &str, threads: usize) -> (Vec<Record>, StopReason) {
    let study = Study::from_text(Path::new("test.toml"), text).expect("valid study");
    let budget = study.budget.start(u64::MAX);
    let ev = Evaluator::new(&study, None, Vec::new(), budget, Progress::new(false, 0));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let stop = pool.install(|| solver::run(&ev, None)).expect("study runs");
    (ev.finish(), stop)
}

fn best(records: &[Record]) -> &Record {
    report::best(records).expect("a feasible evaluation")
}

#[test]
fn grid_finds_the_known_optimum_and_records_the_diverging_region() {
    let text = synthetic(
        &format!("{XY}{N}"),
        "[solver]\nname = \"grid\"\nbatch = 7\n",
    );
    let (records, stop) = run(&text, 2);
    assert_eq!(stop, StopReason::Completed);
    assert_eq!(records.len(), 10 * 10 * 8);
    assert!(records.iter().enumerate().all(|(i, r)| r.id == i as u64));
    let b = best(&records);
    // The grid contains the optimum exactly (0.1 + 0.1·k up to rounding).
    assert!((b.params[0] - 0.3).abs() < 1e-12, "{:?}", b.params);
    assert!((b.params[1] - 0.6).abs() < 1e-12, "{:?}", b.params);
    assert_eq!(b.params[2], 4.0);
    assert!(b.objectives[0] < 1e-20);
    // x = y = 1.0 lies in the diverging region: recorded as failed runs with the penalty.
    let diverged: Vec<&Record> = records
        .iter()
        .filter(|r| r.status == EvalStatus::Diverged)
        .collect();
    assert_eq!(diverged.len(), 8, "one per n at x = y = 1");
    for r in diverged {
        assert!(r.params[0] > 0.9 && r.params[1] > 0.9);
        assert_eq!(r.objectives[0], 1e6);
        assert!(r.message.as_deref().unwrap().contains("diverged at t ="));
    }
}

#[test]
fn nelder_mead_finds_the_known_optimum() {
    let text = synthetic(
        XY,
        "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 400\n",
    );
    let (records, _) = run(&text, 1);
    let b = best(&records);
    assert!((b.params[0] - 0.3).abs() < 1e-3, "{:?}", b.params);
    assert!((b.params[1] - 0.6).abs() < 1e-3, "{:?}", b.params);
    // n_win stays at its default 2: f = 0.01·(2 − 4)² = 0.04 at the optimum of x, y.
    assert!(b.objectives[0] < 0.04 + 1e-5, "{}", b.objectives[0]);
    // The start point is the parameters' `start`.
    assert!((records[0].params[0] - 0.8).abs() < 1e-12);
    assert!(records.len() <= 400);
}

#[test]
fn swarm_and_cmaes_approach_the_optimum_within_budget() {
    for name in ["pso", "cmaes"] {
        let text = synthetic(
            XY,
            &format!("[solver]\nname = \"{name}\"\n[budget]\nmax_evaluations = 300\n"),
        );
        let (records, stop) = run(&text, 2);
        assert_eq!(stop, StopReason::MaxEvaluations, "{name}");
        assert_eq!(records.len(), 300, "{name}");
        let b = best(&records);
        assert!(b.objectives[0] < 0.04 + 1e-3, "{name}: {}", b.objectives[0]);
        // Bounds respected: no evaluation outside them.
        assert!(records
            .iter()
            .all(|r| r.params[..2].iter().all(|v| (0.1..=1.0).contains(v))));
    }
}

/// Simulated annealing with its default temperature (the objective at the start point) and
/// step: within 300 evaluations the best point is within 0.001 of the optimum's objective 0.04;
/// the start is evaluated once; and scaling the objective by 0.01 changes nothing but the
/// scale (the same points are visited: acceptance does not depend on the objective's units).
#[test]
fn annealing_with_default_temperature_is_scale_free_and_finds_the_optimum() {
    let mut visited = Vec::new();
    for scale in [1.0, 0.01] {
        let text = synthetic(
            XY,
            "[solver]\nname = \"annealing\"\n[budget]\nmax_evaluations = 300\n",
        )
        .replace(
            "metric = \"f\"",
            &format!("metric = \"f\"\nweight = {scale}"),
        );
        let (records, _) = run(&text, 1);
        let b = best(&records);
        assert!(
            b.objectives[0] < (0.04 + 1e-3) * scale,
            "scale {scale}: best {} at {:?}",
            b.objectives[0],
            b.params
        );
        assert!((records[0].params[0] - 0.8).abs() < 1e-12);
        assert_ne!(
            records[1].params, records[0].params,
            "the start is evaluated once"
        );
        visited.push(records.iter().map(|r| r.params.clone()).collect::<Vec<_>>());
    }
    assert_eq!(visited[0], visited[1]);
}

#[test]
fn target_stops_the_study_after_the_batch_that_reached_it() {
    let text = synthetic(
        &format!("{XY}{N}"),
        "[solver]\nname = \"grid\"\nbatch = 50\n[budget]\ntarget = 1e-9\n",
    );
    let (records, stop) = run(&text, 2);
    assert_eq!(stop, StopReason::Target);
    // The optimum is id 203 (x index 2, y index 5, n index 3): batches 0..=4 ran.
    assert_eq!(records.len(), 250);
}

#[test]
fn random_and_lhs_are_seeded_and_in_bounds() {
    for name in ["random", "lhs"] {
        let text = synthetic(XY, &format!("[solver]\nname = \"{name}\"\nsamples = 40\n"));
        let (a, _) = run(&text, 1);
        let (b, _) = run(&text, 2);
        assert_eq!(a.len(), 40);
        assert!(a.iter().zip(&b).all(|(x, y)| x.same_result(y)), "{name}");
        if name == "lhs" {
            // One sample per stratum in every dimension.
            let mut strata: Vec<usize> = a
                .iter()
                .map(|r| ((r.params[0] - 0.1) / 0.9 * 40.0) as usize)
                .collect();
            strata.sort();
            strata.dedup();
            assert_eq!(strata.len(), 40);
        }
    }
}

#[test]
fn constraints_make_evaluations_infeasible() {
    let text = format!(
        "{}\n[[constraint]]\nmetric = \"f\"\nmax = 0.1\n",
        synthetic(XY, "[solver]\nname = \"grid\"\n")
    );
    let (records, _) = run(&text, 2);
    for r in &records {
        if r.status == EvalStatus::Ok {
            assert!(r.metrics["f"].unwrap() <= 0.1);
        }
    }
    let inf = records
        .iter()
        .filter(|r| r.status == EvalStatus::Infeasible)
        .count();
    assert!(inf > 10, "{inf}");
}

#[test]
fn a_panicking_model_fails_one_evaluation_not_the_study() {
    let n = "[[parameter]]\nkey = \"gait.period.n_win\"\nlower = 1\nupper = 200\nkind = \"integer\"\nvalues = [4, 150]\n";
    let text = synthetic(&format!("{XY}{n}"), "[solver]\nname = \"grid\"\n");
    let (records, stop) = run(&text, 2);
    assert_eq!(stop, StopReason::Completed);
    assert_eq!(records.len(), 200);
    let failed: Vec<&Record> = records
        .iter()
        .filter(|r| r.status == EvalStatus::Failed)
        .collect();
    assert_eq!(failed.len(), 100);
    assert!(failed.iter().all(|r| r.params[2] == 150.0));
    assert!(failed[0].message.as_deref().unwrap().contains("panicked"));
    assert_eq!(best(&records).params[2], 4.0);
}

/// IPOP CMA-ES: with a loose `tol_x` the plain CMA-ES converges and ends its phase before the
/// budget; with `ipop = true` the same first run (the same records) is followed by restarts that
/// use the rest of the budget, the later ones with more offspring per generation, and the best
/// is no worse.
#[test]
fn ipop_cmaes_restarts_a_converged_run_with_a_larger_population() {
    let tail = |ipop: bool| {
        format!(
            "[solver]\nname = \"cmaes\"\ntol_x = 1e-3\nipop = {ipop}\n[budget]\nmax_evaluations = 600\n"
        )
    };
    let (plain, stop) = run(&synthetic(XY, &tail(false)), 2);
    assert_eq!(stop, StopReason::Completed, "converged at tol_x");
    assert!(plain.len() < 300, "{}", plain.len());
    let (ipop, stop) = run(&synthetic(XY, &tail(true)), 2);
    assert_eq!(stop, StopReason::MaxEvaluations);
    assert_eq!(ipop.len(), 600);
    for (a, b) in plain.iter().zip(&ipop) {
        assert_eq!(a.params, b.params, "the first run is the plain run");
        assert_eq!(a.objectives, b.objectives);
    }
    assert!(best(&ipop).objectives[0] <= best(&plain).objectives[0]);
    // The restarts start elsewhere: some point after the first run is far from its best.
    let first = &best(&plain).params;
    assert!(ipop[plain.len()..]
        .iter()
        .any(|r| (r.params[0] - first[0]).abs() > 0.2 || (r.params[1] - first[1]).abs() > 0.2));
}
