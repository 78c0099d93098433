//! Study files refused before anything runs (continued): each solver's settings, phase chains,
//! and the line of the offending key in the message.

use super::*;

#[test]
fn study_files_solvers_and_phases() {
    let cases = vec![
        // Folded in from the former tune_bad_files.rs.
        case(
            "unknown_solver",
            grid().replace("name = \"grid\"", "name = \"gradient-descent\""),
            &["solver.name", "unknown solver `gradient-descent`", "nelder-mead"],
        ),
        // Each solver's own settings: another solver's is refused with the solver's own listed.
        case(
            "foreign_setting",
            synthetic(
                XY,
                "[solver]\nname = \"nelder-mead\"\nsigma = 0.3\n[budget]\nmax_evaluations = 20\n",
            ),
            &[
                "solver.sigma",
                "unknown field `sigma`",
                "initial_step",
                "sd_tolerance",
                "nelder-mead",
            ],
        ),
        case(
            "grid_samples",
            grid().replace("name = \"grid\"", "name = \"grid\"\nsamples = 10"),
            &["solver.samples", "unknown field `samples`", "batch"],
        ),
        case(
            "zero_batch",
            grid().replace("name = \"grid\"", "name = \"grid\"\nbatch = 0"),
            &["solver.batch", "allowed: an integer in [1, 1000000]"],
        ),
        case(
            "sigma_string",
            synthetic(
                XY,
                "[solver]\nname = \"cmaes\"\nsigma = \"wide\"\n[budget]\nmax_evaluations = 20\n",
            ),
            &["solver.sigma", "invalid type: string"],
        ),
        case(
            "negative_lambda",
            synthetic(
                XY,
                "[solver]\nname = \"cmaes\"\nlambda = -4\n[budget]\nmax_evaluations = 20\n",
            ),
            &["solver.lambda", "-4"],
        ),
        case(
            "unknown_key",
            grid().replace("points = 10\nstart = 0.8", "points = 10\nstep = 0.8"),
            &["unknown field `step`"],
        ),
        case(
            "unknown_config_key",
            grid().replace("gait.waveform.gains.hip.k_s", "gait.waveform.gains.hip.k_x"),
            &["gait.waveform.gains.hip.k_x", "not read by the synthetic system"],
        ),
        case(
            "bounds",
            grid().replace(
                "lower = 0.1\nupper = 1.0\npoints = 10\nstart = 0.2",
                "lower = 0.9\nupper = 0.5\npoints = 10",
            ),
            &["parameter[1].lower", "must be less than upper"],
        ),
        case(
            "config_range",
            grid().replace(
                "upper = 1.0\npoints = 10\nstart = 0.8",
                "upper = 1.5\npoints = 10\nstart = 0.8",
            ),
            &["gait.waveform.gains.hip.k_s", "1.5", "out of range", "(0, 1]"],
        ),
        case(
            "empty_grid",
            grid().replace("points = 10\nstart = 0.8", "points = 0"),
            &["parameter[0].points", "grid is empty"],
        ),
        case(
            "empty_values",
            grid().replace("points = 10\nstart = 0.8", "values = []"),
            &["parameter[0].values", "grid is empty"],
        ),
        case(
            "negative_budget",
            format!("{}[budget]\nmax_evaluations = -5\n", grid()),
            &["budget.max_evaluations", "-5"],
        ),
        case(
            "negative_wall",
            format!("{}[budget]\nwall_clock = -1.0\n", grid()),
            &["budget.wall_clock", "-1"],
        ),
        case(
            "bound_string",
            grid().replace(
                "upper = 1.0\npoints = 10\nstart = 0.8",
                "upper = \"one\"\npoints = 10",
            ),
            &["invalid type: string"],
        ),
        case(
            "syntax",
            grid().replace(
                "lower = 0.1\nupper = 1.0\npoints = 10\nstart = 0.8",
                "lower = 0.1\nupper = = 1.0",
            ),
            &[],
        ),
        case(
            "unknown_system",
            grid().replace("system = \"synthetic\"", "system = \"rocket\""),
            &["unknown system `rocket`"],
        ),
        case(
            "no_objective",
            grid().replace(
                "[[objective]]\nname = \"f\"\n[[objective.term]]\nmetric = \"f\"\n",
                "",
            ),
            &["objective", "need one or two"],
        ),
        // Phase chains: [solver] or [[phase]], each phase a known solver with its own budget.
        case(
            "phase_and_solver",
            synthetic(XY, &format!("[solver]\nname = \"grid\"\n{LHS_PHASE}")),
            &["key `solver`", "not both"],
        ),
        case(
            "no_solver_no_phase",
            synthetic(XY, "[budget]\nmax_evaluations = 10\n"),
            &["key `solver`", "no [solver] or [[phase]]"],
        ),
        case(
            "phase_unknown_solver",
            phases("name = \"simplex\"\nmax_evaluations = 10\n"),
            &["phase[1].name", "unknown solver `simplex`", "nelder-mead"],
        ),
        case(
            "phase_budget_0",
            phases("name = \"nelder-mead\"\nmax_evaluations = 0\n"),
            &["phase[1].max_evaluations", "allowed: an integer in [1, 1000000]"],
        ),
        case(
            "phase_budget_over_the_limit",
            phases("name = \"nelder-mead\"\nmax_evaluations = 2000000\n"),
            &["phase[1].max_evaluations", "allowed: an integer in [1, 1000000]"],
        ),
        case(
            "phase_budget_below_a_simplex",
            phases("name = \"nelder-mead\"\nmax_evaluations = 2\n"),
            &["phase[1].max_evaluations", "needs at least 3"],
        ),
        case(
            "phase_without_budget",
            phases("name = \"cmaes\"\n"),
            &["phase[1].name", "needs its own max_evaluations", "[3, 1000000]"],
        ),
        case(
            "phase_setting_of_another_solver",
            phases("name = \"nelder-mead\"\nmax_evaluations = 10\nsigma = 0.2\n"),
            &["phase[1].sigma", "initial_step", "max_evaluations"],
        ),
        case(
            "phase_best_over_the_simplex",
            phases("name = \"nelder-mead\"\nmax_evaluations = 10\nbest = 4\n"),
            &["phase[1].best", "allowed for `nelder-mead`: an integer in [0, 3]"],
        ),
        case(
            "phase_best_of_cmaes",
            phases("name = \"cmaes\"\nmax_evaluations = 10\nbest = 2\n"),
            &["phase[1].best", "[0, 1]"],
        ),
        case(
            "phase_best_of_the_first",
            synthetic(XY, "[[phase]]\nname = \"nelder-mead\"\nmax_evaluations = 10\nbest = 2\n"),
            &["phase[0].best", "the first phase starts from the study's start point"],
        ),
        case(
            "phase_chain_over_the_limit",
            synthetic(
                XY,
                "[[phase]]\nname = \"lhs\"\nsamples = 600000\n[[phase]]\nname = \"random\"\nsamples = 600000\n",
            ),
            &["phase[1].max_evaluations", "plan 1200000 evaluations", "1000000"],
        ),
        case(
            "phase_beside_a_study_budget",
            phases("name = \"nelder-mead\"\nmax_evaluations = 10\n[budget]\nmax_evaluations = 30\n"),
            &["budget.max_evaluations", "give each phase its own max_evaluations"],
        ),
    ];
    refuse_study_files("bad-study-files-b", &cases);
}

#[test]
fn study_errors_name_the_line() {
    // The line of the offending key, for the term, parameter and solver checks.
    let sigma = synthetic(
        XY,
        "[solver]\nname = \"nelder-mead\"\ninitial_step = 0.2\nsigma = 0.3\n[budget]\nmax_evaluations = 20\n",
    );
    let batch = grid().replace("name = \"grid\"", "name = \"grid\"\nbatch = 0");
    for (name, text, needle) in [
        (
            "term",
            with_term("metric = \"err\"\nreduce = \"mean\"\nfrom = 4\nto = 2"),
            "from = 4",
        ),
        ("sigma", sigma, "sigma = 0.3"),
        ("batch", batch, "batch = 0"),
        (
            "phase_budget",
            phases("name = \"pso\"\nmax_evaluations = 0\n"),
            "max_evaluations = 0",
        ),
    ] {
        let line = text.lines().position(|l| l == needle).unwrap() + 1;
        let dir = tmp(&format!("bad-study-line-{name}"));
        let file = write(&dir, "line.toml", &text);
        let out = run_expect(&["study", file.to_str().unwrap(), "--quiet"], 2);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(&format!("line.toml:{line}:")), "{name}: {err}");
    }
    let dir = tmp("bad-study-line");
    // A refused patient names the header line of its [[population.case]].
    let text = format!(
        "{}[population]\n[[population.case]]\ngait.period.n_win = 2\n[[population.case]]\ngait.period.n_win = 0\n",
        grid()
    );
    let line = text
        .lines()
        .enumerate()
        .filter(|(_, l)| *l == "[[population.case]]")
        .nth(1)
        .unwrap()
        .0
        + 1;
    let file = write(&dir, "case.toml", &text);
    let out = run_expect(&["study", file.to_str().unwrap(), "--quiet"], 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("case.toml:{line}: key `population.case[1]`")),
        "{err}"
    );
    assert!(err.contains("patient 0 in population.case[1]"), "{err}");
}
