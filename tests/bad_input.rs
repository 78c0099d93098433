//! Bad input never runs, never crashes, never leaves a mess (issue 12): one table per interface
//! (study file, configuration and `--set`, CSV motion, command line, damaged study folder,
//! `eval`, `check`) of inputs and the expected exit status and message fragments. A new
//! interface joins as a new table here. Every refused case must also leave no output folder
//! and print no panic.
//!
//! And the schema test: every system runs once, and the metrics it produces are exactly its
//! declared schema, so the validation of objectives cannot drift from the models.

mod tune_common;

use std::path::{Path, PathBuf};

use rehabtune::tune::schema::{Schema, Shape};
use tune_common::*;

/// One row of a table: a name, the input, the expected exit status and message fragments.
struct Case {
    name: &'static str,
    input: String,
    code: i32,
    expect: &'static [&'static str],
}

fn case(name: &'static str, input: impl Into<String>, expect: &'static [&'static str]) -> Case {
    Case {
        name,
        input: input.into(),
        code: 2,
        expect,
    }
}

/// Run the binary with `args`; check the status, the fragments (in stderr), no panic and that
/// `out` (if any) was not created.
fn expect(c: &Case, args: &[String], out: Option<&Path>) {
    let o = bin().args(args).output().expect("binary runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(c.code),
        "{}: rehabtune {args:?}\nstdout: {}\nstderr: {err}",
        c.name,
        String::from_utf8_lossy(&o.stdout)
    );
    for e in c.expect {
        assert!(err.contains(e), "{}: `{e}` missing from: {err}", c.name);
    }
    assert!(!err.contains("panicked"), "{}: {err}", c.name);
    if let Some(out) = out {
        assert!(
            !out.exists(),
            "{}: a refused run left {}",
            c.name,
            out.display()
        );
    }
}

/// A first `[[phase]]`: a small Latin hypercube.
const LHS_PHASE: &str = "[[phase]]\nname = \"lhs\"\nsamples = 5\n";

/// A synthetic chain: the Latin hypercube, then a `[[phase]]` with `second` in it.
fn phases(second: &str) -> String {
    synthetic(XY, &format!("{LHS_PHASE}[[phase]]\n{second}"))
}

fn s(x: &str) -> String {
    x.to_string()
}

/// A synthetic grid study.
fn grid() -> String {
    synthetic(XY, "[solver]\nname = \"grid\"\n")
}

/// A synthetic grid study with `term` as its objective's term.
fn with_term(term: &str) -> String {
    format!(
        "system = \"synthetic\"\n{XY}[[objective]]\nname = \"f\"\n[[objective.term]]\n{term}\n[solver]\nname = \"grid\"\n"
    )
}

/// Six gait gains with 100 grid points each.
fn grid_100_pow_6() -> String {
    let mut t = String::from("system = \"gait\"\npreset = 1\n");
    for j in ["hip", "knee"] {
        for g in ["k_s", "k_v", "k_a"] {
            t += &format!(
                "[[parameter]]\nkey = \"gait.waveform.gains.{j}.{g}\"\nlower = 0.1\nupper = 1.0\npoints = 100\n"
            );
        }
    }
    t + "[[objective]]\nname = \"r\"\n[[objective.term]]\nmetric = \"rrmse_hip\"\nreduce = \"last\"\n[solver]\nname = \"grid\"\n"
}

#[test]
fn study_files() {
    let cases = vec![
        // The metric schema: unknown metrics and reductions that do not fit.
        case(
            "unknown_metric",
            with_term("metric = \"ff\""),
            &["objective[0].term[0].metric", "no metric `ff`", "err"],
        ),
        case(
            "mean_over_scalar",
            with_term("metric = \"f\"\nreduce = \"mean\""),
            &["objective[0].term[0].reduce", "per-cycle array", "is a scalar"],
        ),
        case(
            "overshoot_without_target",
            with_term("metric = \"err\"\nreduce = \"overshoot\""),
            &["needs `target`"],
        ),
        case(
            "settle_time_without_times",
            with_term("metric = \"err\"\nreduce = \"settle_time\"\nthreshold = 0.1"),
            &["needs `times`"],
        ),
        case(
            "settle_time_times_not_array",
            with_term(
                "metric = \"err\"\nreduce = \"settle_time\"\nthreshold = 0.1\ntimes = \"f\"",
            ),
            &["objective[0].term[0].times", "not an array metric"],
        ),
        case(
            "from_above_to",
            with_term("metric = \"err\"\nreduce = \"mean\"\nfrom = 4\nto = 2"),
            &["objective[0].term[0].from", "from = 4 > to = 2"],
        ),
        case(
            "to_zero",
            with_term("metric = \"err\"\nreduce = \"mean\"\nto = 0"),
            &["objective[0].term[0].to", "to = 0"],
        ),
        case(
            "from_zero",
            with_term("metric = \"err\"\nreduce = \"mean\"\nfrom = 0"),
            &["from = 0", ">= 1"],
        ),
        case(
            "from_negative",
            with_term("metric = \"err\"\nreduce = \"mean\"\nfrom = -3"),
            &["from = -3"],
        ),
        case(
            "range_on_scalar",
            with_term("metric = \"f\"\nfrom = 2"),
            &["`from` does not apply"],
        ),
        case(
            "nan_weight",
            with_term("metric = \"f\"\nweight = nan"),
            &["objective[0].term[0].weight", "NaN"],
        ),
        case(
            "infinite_weight",
            with_term("metric = \"f\"\nweight = inf"),
            &["weight = inf"],
        ),
        case(
            "constraint_unknown_metric",
            format!("{}[[constraint]]\nmetric = \"estops\"\nreduce = \"count\"\nmax = 0\n", grid()),
            &["constraint[0].metric", "no metric `estops`"],
        ),
        case(
            "constraint_min_above_max",
            format!("{}[[constraint]]\nmetric = \"f\"\nmin = 2\nmax = 1\n", grid()),
            &["constraint[0].min", "no value satisfies"],
        ),
        // Parameters.
        case(
            "parameter_of_another_system",
            grid().replace("gait.waveform.gains.knee.k_s", "bws.rope_force.k_p"),
            &["parameter[1].key", "not read by the synthetic system"],
        ),
        case(
            "gait_parameter_in_bws_study",
            "system = \"bws\"\npreset = \"step\"\n[[parameter]]\nkey = \"gait.period.k_p\"\nlower = 0.1\nupper = 1\npoints = 2\n[[objective]]\nname = \"e\"\n[[objective.term]]\nmetric = \"force_error_max\"\n[solver]\nname = \"grid\"\n",
            &["`gait.period.k_p` is not read by the bws system"],
        ),
        case(
            "config_of_another_system",
            format!("{}[config]\nbws.desired_force = 300.0\n", grid_100_pow_6()
                .replace("points = 100", "points = 1")),
            &["config.bws", "reads no `bws.*` keys"],
        ),
        case(
            "integer_without_integer",
            synthetic(
                "[[parameter]]\nkey = \"gait.period.n_win\"\nlower = 1.2\nupper = 1.8\nkind = \"integer\"\npoints = 3\n",
                "[solver]\nname = \"grid\"\n",
            ),
            &["parameter[0].lower", "there is none"],
        ),
        // Plans that cannot fit.
        case(
            "grid_1e9_points",
            grid().replace("points = 10\nstart = 0.8", "points = 1000000000"),
            &["parameter[0].points", "the limit is 1000000"],
        ),
        case(
            "grid_100_pow_6",
            grid_100_pow_6(),
            &["the plan has 1000000000000 points", "the limit is 1000000"],
        ),
        case(
            "samples_1e9",
            synthetic(XY, "[solver]\nname = \"random\"\nsamples = 1000000000\n"),
            &["solver.samples", "the limit is 1000000"],
        ),
        case(
            "population_1e9",
            format!("{}[population]\nsize = 1000000000\n", grid()),
            &["population.size", "1000000000"],
        ),
        case(
            "budget_1e12",
            synthetic(XY, "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 1000000000000\n"),
            &["budget.max_evaluations", "[1, 1000000]"],
        ),
        case(
            "from_beyond_the_run",
            grid_100_pow_6()
                .replace("points = 100", "points = 1")
                .replace("reduce = \"last\"", "reduce = \"mean\"\nfrom = 16"),
            &[
                "objective[0].term[0].from",
                "`rrmse_hip` has at most 15 entries",
                "gait.duration = 30 s / gait.desired_period = 2 s",
            ],
        ),
        case(
            "upper_infinite",
            grid().replace("upper = 1.0\npoints = 10\nstart = 0.8", "upper = inf\npoints = 10"),
            &["parameter[0].upper", "upper = inf", "finite"],
        ),
        case(
            "vary_range_reversed",
            format!(
                "{}[population]\nsize = 2\n[[population.vary]]\nkey = \"gait.period.n_win\"\nrange = [6.0, 2.0]\n",
                grid()
            ),
            &["population.vary[0]", "need finite a <= b"],
        ),
        case(
            "objective_without_name",
            grid().replace("name = \"f\"", "name = \"\""),
            &["objective[0].name", "needs a name"],
        ),
        case(
            "tolerance_infinite",
            format!("{}[check]\ntolerance = inf\n", grid()),
            &["check.tolerance", "tolerance = inf", "finite"],
        ),
        // Sizes a solver allocates or evaluates per step, and a deadline past any clock.
        case(
            "pso_particles_1e9",
            synthetic(XY, "[solver]\nname = \"pso\"\nparticles = 1000000000\n"),
            &["solver.particles", "[1, 1000000]"],
        ),
        case(
            "cmaes_lambda_1e9",
            synthetic(XY, "[solver]\nname = \"cmaes\"\nlambda = 1000000000\n"),
            &["solver.lambda", "[1, 1000000]"],
        ),
        case(
            "cmaes_sigma_1e300",
            synthetic(XY, "[solver]\nname = \"cmaes\"\nsigma = 1e300\n"),
            &["solver.sigma", "(0, 1]"],
        ),
        case(
            "nelder_mead_step_2",
            synthetic(XY, "[solver]\nname = \"nelder-mead\"\ninitial_step = 2.0\n"),
            &["solver.initial_step", "(0, 1]"],
        ),
        case(
            "wall_clock_1e300",
            format!("{}[budget]\nwall_clock = 1e300\n", grid()),
            &["budget.wall_clock", "1e300", "(0, 1e9]"],
        ),
        // Populations: every key a patient sets is one the system reads and not a parameter.
        case(
            "case_key_of_another_system",
            format!("{}[population]\n[[population.case]]\nbws.scenario.kind = \"walk\"\n", grid()),
            &["population.case[0].bws.scenario.kind", "not read by the synthetic system"],
        ),
        case(
            "vary_a_parameter",
            format!(
                "{}[population]\nsize = 2\n[[population.vary]]\nkey = \"gait.waveform.gains.hip.k_s\"\nscale = [0.5, 1.5]\n",
                grid()
            ),
            &["population.vary[0].key", "is a study parameter", "varies nothing"],
        ),
        case(
            "case_sets_a_parameter",
            format!(
                "{}[population]\n[[population.case]]\ngait.waveform.gains.knee.k_s = 0.5\n",
                grid()
            ),
            &["population.case[0].gait.waveform.gains.knee.k_s", "is a study parameter"],
        ),
        case(
            "trajectory_without_gait",
            format!("{}[population]\nsize = 2\ntrajectory = true\n", grid()),
            &["population.trajectory", "no desired gait trajectory"],
        ),
        case(
            "trajectory_sd_negative",
            format!("{}[population]\ntrajectory_sd = -1.0\n", grid()),
            &["population.trajectory_sd", "-1", "(0, 10]"],
        ),
        case(
            "trajectory_harmonics_1e9",
            format!("{}[population]\ntrajectory_harmonics = 1000000000\n", grid()),
            &["population.trajectory_harmonics", "[0, 49]"],
        ),
        // Files a configuration names, read before the first evaluation: the base's and
        // every patient's.
        case(
            "csv_motion_in_population_case",
            "system = \"bws\"\npreset = \"step\"\n[[parameter]]\nkey = \"bws.rope_force.k_p\"\nlower = 0.1\nupper = 1\npoints = 2\n[[objective]]\nname = \"e\"\n[[objective.term]]\nmetric = \"force_error_max\"\n[solver]\nname = \"grid\"\n[population]\n[[population.case]]\nbws.scenario.kind = \"walk\"\n[[population.case]]\nbws.scenario.kind = \"csv\"\nbws.scenario.csv.path = \"/nonexistent/case.csv\"\n",
            &["population.case[1]", "/nonexistent/case.csv", "cannot read"],
        ),
        case(
            "desired_csv_in_population_case",
            format!(
                "{}[population]\n[[population.case]]\ngait.desired.source = \"csv\"\ngait.desired.csv = \"/nonexistent/normative.csv\"\n",
                grid_100_pow_6().replace("points = 100", "points = 1")
            ),
            &["population.case[0]", "/nonexistent/normative.csv", "cannot read"],
        ),
        case(
            "missing_csv_motion",
            "system = \"bws\"\n[config]\nbws.scenario.kind = \"csv\"\nbws.scenario.csv.path = \"/nonexistent/motion.csv\"\n[[parameter]]\nkey = \"bws.rope_force.k_p\"\nlower = 0.1\nupper = 1\npoints = 2\n[[objective]]\nname = \"e\"\n[[objective.term]]\nmetric = \"force_error_max\"\n[solver]\nname = \"grid\"\n",
            &["/nonexistent/motion.csv", "cannot read"],
        ),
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
            &["phase[1].best", "allowed for `nelder-mead`: an integer in [1, 3]"],
        ),
        case(
            "phase_best_of_cmaes",
            phases("name = \"cmaes\"\nmax_evaluations = 10\nbest = 2\n"),
            &["phase[1].best", "[1, 1]"],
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
    let dir = tmp("bad-study-files");
    for c in &cases {
        let file = write(&dir, &format!("{}.toml", c.name), &c.input);
        let out = dir.join(format!("{}-out", c.name));
        let args = [
            s("study"),
            file.display().to_string(),
            s("--out"),
            out.display().to_string(),
            s("--quiet"),
        ];
        expect(c, &args, Some(&out));
        // Every message names the file.
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{}.toml", c.name)),
            "{}: {err}",
            c.name
        );
    }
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

/// The command of a configuration row: `simulate gait --condition 1`, `simulate full
/// --condition 1` or `simulate bws --scenario SCENARIO`.
fn simulate(system: &str) -> Vec<String> {
    match system {
        "gait" | "full" => vec![s("simulate"), s(system), s("--condition"), s("1")],
        scenario => vec![s("simulate"), s("bws"), s("--scenario"), s(scenario)],
    }
}

#[test]
fn configurations_and_set() {
    let dir = tmp("bad-config");
    let file = |name: &str, text: &str| write(&dir, name, text).display().to_string();
    let syntax = file("syntax.toml", "[gait]\ndt = 0.001\nduration = = 3\n");
    let unknown = file("unknown.toml", "[gait.leg]\nbody_mas = 70\n");
    let range = file("range.toml", "[gait.period]\nn_win = 0\n");
    // (system or BWS scenario, case): each line of the input is one option and its value.
    let cases: Vec<(&str, Case)> = vec![
        // The step limit blames the key that was set, with its source.
        (
            "gait",
            case(
                "gait_duration",
                "--set gait.duration=1e9",
                &[
                    "--set gait.duration=1e9: key `gait.duration`",
                    "1e8 steps",
                    "gait.dt = 0.001",
                ],
            ),
        ),
        (
            "gait",
            case(
                "gait_dt",
                "--set gait.dt=1e-9",
                &["--set gait.dt=1e-9", "key `gait.dt`", "1e8 steps"],
            ),
        ),
        (
            "walk",
            case(
                "bws_walk_duration",
                "--set bws.control.plant_step=1e-4\n--set bws.scenario.walk.duration=1e4",
                &[
                    "--set bws.scenario.walk.duration=1e4",
                    "key `bws.scenario.walk.duration`",
                    "1e8 steps",
                ],
            ),
        ),
        // Every check two keys decide together blames the one set last.
        (
            "gait",
            case(
                "fourier_counts",
                "--set gait.desired.fourier.hip.a=[1.0, 2.0]",
                &[
                    "--set gait.desired.fourier.hip.a=[1.0, 2.0]: key `gait.desired.fourier.hip.a`",
                    "(with gait.desired.fourier.hip.b = 4)",
                ],
            ),
        ),
        (
            "step",
            case(
                "pelvis_above_the_gantry",
                "--set bws.gantry.height=0.9",
                &[
                    "--set bws.gantry.height=0.9: key `bws.gantry.height`",
                    "(0, gantry.height) = (0, 0.9)",
                    "(with bws.patient.z0 = 1)",
                ],
            ),
        ),
        (
            "squat",
            case(
                "squat_below_the_pelvis",
                "--set bws.patient.z0=0.4",
                &[
                    "--set bws.patient.z0=0.4: key `bws.patient.z0`",
                    "(-gantry.height, patient.z0) = (-2, 0.4)",
                    "bws.scenario.squat.depth = 0.5",
                ],
            ),
        ),
        (
            "gait",
            case(
                "degenerate_trajectory",
                "--set gait.desired.fourier.knee.b=[0.0, 0.0]\n--set gait.desired.fourier.knee.a=[0.0, 0.0]",
                &["gait.desired.fourier.knee.a", "a trajectory that varies"],
            ),
        ),
        // A file the configuration names is read before the output folder is made.
        (
            "gait",
            case(
                "desired_csv_missing",
                "--set gait.desired.source=\"csv\"\n--set gait.desired.csv=\"/nonexistent/normative.csv\"",
                &["/nonexistent/normative.csv", "key `gait.desired.csv`", "cannot read"],
            ),
        ),
        (
            "gait",
            case(
                "recording_too_large",
                "--set gait.duration=100000",
                &["recording gait.duration = 100000 s", "GB", "the limit is"],
            ),
        ),
        (
            "gait",
            case(
                "nan_gain",
                "--set gait.waveform.gains.hip.k_s=nan",
                &["gait.waveform.gains.hip.k_s", "NaN", "(0, 1]"],
            ),
        ),
        (
            "full",
            case(
                "full_stance_blend_nan",
                "--set full.stance_blend=nan",
                &["--set full.stance_blend=nan", "key `full.stance_blend`", "[0, 0.2]"],
            ),
        ),
        // Folded in from the former tests/config_errors.rs: ranges, names and types.
        (
            "gait",
            case(
                "gain_above_one",
                "--set gait.waveform.gains.hip.k_s=1.5",
                &["gait.waveform.gains.hip.k_s", "1.5", "(0, 1]"],
            ),
        ),
        (
            "gait",
            case(
                "gain_zero",
                "--set gait.waveform.gains.knee.k_a=0",
                &["gait.waveform.gains.knee.k_a", "(0, 1]"],
            ),
        ),
        (
            "gait",
            case(
                "one_kernel",
                "--set gait.oscillator.kernels=1",
                &["gait.oscillator.kernels", "1", "[2, 10000]"],
            ),
        ),
        (
            "gait",
            case("dt_zero", "--set gait.dt=0", &["gait.dt", "(0, 0.005]"]),
        ),
        (
            "gait",
            case("dt_negative", "--set gait.dt=-0.001", &["gait.dt", "-0.001"]),
        ),
        (
            "gait",
            case(
                "dt_too_large",
                "--set gait.dt=0.006",
                &["gait.dt", "0.006", "(0, 0.005]"],
            ),
        ),
        (
            "gait",
            case(
                "negative_mass",
                "--set gait.leg.body_mass=-70",
                &["gait.leg.body_mass", "-70", "[20, 250]"],
            ),
        ),
        (
            "gait",
            case(
                "zero_period",
                "--set gait.desired_period=0",
                &["gait.desired_period", "[0.5, 10]"],
            ),
        ),
        (
            "gait",
            case(
                "negative_initial_period",
                "--set gait.initial_period=-1.5",
                &["gait.initial_period", "-1.5"],
            ),
        ),
        (
            "gait",
            case(
                "unknown_key",
                "--set gait.oscillator.kernel=100",
                &["gait.oscillator.kernel", "unknown field"],
            ),
        ),
        (
            "gait",
            case(
                "wrong_type",
                "--set gait.dt=fast",
                &["gait.dt", "invalid type", "fast"],
            ),
        ),
        (
            "gait",
            case(
                "unknown_variant",
                "--set gait.period.source=ankle",
                &["gait.period.source", "ankle"],
            ),
        ),
        (
            "gait",
            case(
                "no_equals",
                "--set gait.dt",
                &["gait.dt", "dotted.key=value"],
            ),
        ),
        (
            "gait",
            case(
                "file_syntax",
                format!("--config {syntax}"),
                &["syntax.toml", "line 3"],
            ),
        ),
        (
            "gait",
            case(
                "file_unknown_key",
                format!("--config {unknown}"),
                &["unknown.toml", "gait.leg.body_mas"],
            ),
        ),
        (
            "gait",
            case(
                "file_range",
                format!("--config {range}"),
                &["range.toml", "gait.period.n_win"],
            ),
        ),
        (
            "gait",
            case(
                "file_missing",
                "--config /nonexistent/cfg.toml",
                &["/nonexistent/cfg.toml"],
            ),
        ),
    ];
    for (system, c) in &cases {
        let out = dir.join(c.name);
        let mut args = simulate(system);
        args.push(s("--no-plots"));
        for line in c.input.lines() {
            let (option, value) = line.split_once(' ').unwrap_or((line, ""));
            args.extend([s(option), s(value)]);
        }
        args.extend([s("--out"), out.display().to_string()]);
        expect(c, &args, Some(&out));
        if c.name == "gait_duration" {
            let o = bin().args(&args).output().unwrap();
            let err = String::from_utf8_lossy(&o.stderr);
            assert!(!err.contains("preset condition"), "{err}");
        }
    }
}

#[test]
fn csv_motions() {
    let cases = vec![
        case(
            "ends_at_1e9",
            "t,x_p,z_p\n0,0,1.0\n1e9,0,1.0\n",
            &[
                "ends_at_1e9.csv",
                "the motion ends at t = 1000000000 s",
                "limit is 1e8 steps",
            ],
        ),
        case(
            "not_numbers",
            "t,x_p,z_p\n0,0,1.0\n1,zero,1.0\n",
            &["not_numbers.csv:3", "not three numbers"],
        ),
        case(
            "decreasing",
            "0,0,1.0\n1,0,1.0\n0.5,0,1.0\n",
            &["decreasing.csv:3", "does not increase"],
        ),
        case(
            "one_row",
            "0,0,1.0\n",
            &["one_row.csv", "at least 2 samples"],
        ),
        case("nan", "0,0,1.0\n1,nan,1.0\n", &["nan.csv:2", "non-finite"]),
        case(
            "two_columns",
            "0,0\n1,0\n",
            &["two_columns.csv:1", "expected 3 columns"],
        ),
        // The pelvis height lies where `bws.patient.z0` may: above the floor, below the gantry.
        case(
            "below_the_floor",
            "t,x_p,z_p\n0,0,1.0\n1,0,-0.2\n",
            &["below_the_floor.csv:3", "z_p = -0.2 m", "(0, 2)"],
        ),
        case(
            "above_the_gantry",
            "0,0,1.0\n1,0,2.5\n",
            &["above_the_gantry.csv:2", "z_p = 2.5 m", "bws.gantry.height"],
        ),
        // A header is the first row that is not a comment; a second one is not.
        case(
            "two_headers",
            "# recorded 2026\nt,x_p,z_p\nt,x_p,z_p\n0,0,1.0\n1,0,1.0\n",
            &["two_headers.csv:3", "not three numbers"],
        ),
        case("missing", "", &["/nonexistent/motion.csv: cannot read"]),
    ];
    let dir = tmp("bad-csv");
    for c in &cases {
        let file = match c.name {
            "missing" => PathBuf::from("/nonexistent/motion.csv"),
            _ => write(&dir, &format!("{}.csv", c.name), &c.input),
        };
        let out = dir.join(c.name);
        let args = [
            s("simulate"),
            s("bws"),
            s("--scenario"),
            s("step"),
            s("--set"),
            s("bws.scenario.kind=\"csv\""),
            s("--set"),
            format!("bws.scenario.csv.path=\"{}\"", file.display()),
            s("--out"),
            out.display().to_string(),
        ];
        expect(c, &args, Some(&out));
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.matches("os error").count() <= 1,
            "the reason twice: {err}"
        );
    }
    // A header after comment lines is still a header.
    let file = write(
        &dir,
        "commented.csv",
        "# recorded 2026\nt,x_p,z_p\n0,0,1.0\n1,0,1.0\n",
    );
    run_expect(
        &[
            "eval",
            "--system",
            "bws",
            "--set",
            "bws.scenario.kind=\"csv\"",
            "--set",
            &format!("bws.scenario.csv.path=\"{}\"", file.display()),
        ],
        0,
    );
}

fn small_study(dir: &Path) -> PathBuf {
    write(
        dir,
        "small.toml",
        &synthetic(
            &XY.replace("points = 10", "points = 2"),
            "[solver]\nname = \"grid\"\n",
        ),
    )
}

#[test]
fn command_lines() {
    let dir = tmp("bad-cli");
    let study = small_study(&dir).display().to_string();
    let file = write(&dir, "a-file", "x").display().to_string();
    let mut cases: Vec<(Case, Vec<String>, Option<PathBuf>)> = vec![
        (
            case("threads_0", "--threads 0", &["--threads 0", "[1, 256]"]),
            vec![s("--threads"), s("0")],
            Some(dir.join("threads_0")),
        ),
        (
            case(
                "threads_1e6",
                "--threads 1000000",
                &["--threads 1000000", "[1, 256]"],
            ),
            vec![s("--threads"), s("1000000")],
            Some(dir.join("threads_1e6")),
        ),
        (
            case("lanes_3", "--lanes 3", &["--lanes 3", "1, 2 or 4"]),
            vec![s("--lanes"), s("3")],
            Some(dir.join("lanes_3")),
        ),
        (
            case("shard_0", "--shard 0/2", &["--shard 0/2"]),
            vec![s("--shard"), s("0/2")],
            Some(dir.join("shard_0")),
        ),
        (
            case("shard_3_of_2", "--shard 3/2", &["--shard 3/2"]),
            vec![s("--shard"), s("3/2")],
            Some(dir.join("shard_3_of_2")),
        ),
        (
            case("out_is_a_file", "--out FILE", &["a-file", "not a folder"]),
            vec![],
            None,
        ),
        (
            case("out_under_a_file", "--out FILE/x", &["a-file", "is a file"]),
            vec![],
            None,
        ),
        (
            case(
                "out_cannot_be_created",
                "--out /proc/…",
                &[
                    "--out /proc/rehabtune-bad-input/study",
                    "cannot create the folder",
                ],
            ),
            vec![],
            None,
        ),
    ];
    cases.extend([
        (
            case("polish_0", "--polish 0", &["--polish 0", "[3, 1000000]"]),
            vec![s("--polish"), s("0")],
            Some(dir.join("polish_0")),
        ),
        (
            case(
                "polish_with_shard",
                "--polish --shard 1/2",
                &["--polish with --shard"],
            ),
            vec![s("--polish"), s("20"), s("--shard"), s("1/2")],
            Some(dir.join("polish_with_shard")),
        ),
    ]);
    for (c, extra, out) in &cases {
        let target = match c.name {
            "out_is_a_file" => file.clone(),
            "out_under_a_file" => format!("{file}/x"),
            "out_cannot_be_created" => s("/proc/rehabtune-bad-input/study"),
            _ => out.as_ref().unwrap().display().to_string(),
        };
        let mut args = vec![s("study"), study.clone(), s("--out"), target, s("--quiet")];
        args.extend(extra.iter().cloned());
        expect(c, &args, out.as_deref());
    }
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "x");
    let c = case("missing_study_file", "", &["/nonexistent/study.toml"]);
    expect(&c, &[s("study"), s("/nonexistent/study.toml")], None);
    let c = case("bench_lanes_8", "", &["--lanes 8", "1, 2 or 4"]);
    expect(&c, &[s("bench"), s("bws"), s("--lanes"), s("8")], None);
    let c = case("bench_gait_lanes_3", "", &["--lanes 3", "1, 2 or 4"]);
    expect(&c, &[s("bench"), s("gait"), s("--lanes"), s("3")], None);
    // The refused `--threads 0` left nothing: the corrected command runs.
    let out = dir.join("threads_0");
    run_expect(
        &[
            "study",
            &study,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "1",
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    // Other commands refuse an --out that cannot be created before they run, and a plot of
    // what is not a folder.
    let c = case(
        "simulate_out_cannot_be_created",
        "",
        &[
            "--out /proc/rehabtune-bad-input/run",
            "cannot create the folder",
        ],
    );
    expect(
        &c,
        &[
            s("simulate"),
            s("bws"),
            s("--scenario"),
            s("step"),
            s("--out"),
            s("/proc/rehabtune-bad-input/run"),
        ],
        None,
    );
    let c = case("plot_not_a_folder", "", &["a-file", "not a folder"]);
    expect(&c, &[s("plot"), file.clone()], None);
    // Other commands refuse an --out under a file too.
    let c = case("simulate_out_file", "", &["a-file", "is a file"]);
    expect(
        &c,
        &[
            s("simulate"),
            s("gait"),
            s("--condition"),
            s("1"),
            s("--out"),
            format!("{file}/run"),
        ],
        None,
    );
}

#[test]
fn damaged_study_folders() {
    let dir = tmp("bad-folders");
    let study = small_study(&dir).display().to_string();
    let ran = dir.join("ran");
    run_expect(
        &[
            "study",
            &study,
            "--out",
            ran.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    let log = std::fs::read_to_string(ran.join("evaluations.jsonl")).unwrap();
    // A folder holding `log` as its evaluation log.
    let folder = |name: &str, log: &str| {
        let d = dir.join(name);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("evaluations.jsonl"), log).unwrap();
        d
    };
    let garbage = folder("garbage", "garbage\n");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let mut lines: Vec<&str> = log.split_inclusive('\n').collect();
    lines.insert(2, "garbage\n");
    let corrupt = folder("corrupt", &lines.concat());
    // The log of another version of the study, ending in a torn line: refused untouched.
    let other_text = std::fs::read_to_string(&study)
        .unwrap()
        .replace("seed = 11", "seed = 12");
    let other_study = write(&dir, "other.toml", &other_text);
    let other = dir.join("other");
    run_expect(
        &[
            "study",
            other_study.to_str().unwrap(),
            "--out",
            other.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    let torn = format!(
        "{}{{\"id\":9,\"par",
        std::fs::read_to_string(other.join("evaluations.jsonl")).unwrap()
    );
    let other = folder("other", &torn);
    let resume = || vec![s("--resume")];
    let cases: Vec<(Case, &PathBuf, Vec<String>)> = vec![
        (
            case("resume_without_log", "", &["--resume", "evaluations.jsonl"]),
            &empty,
            resume(),
        ),
        (
            case("resume_garbage_log", "", &["--resume", "not a study log"]),
            &garbage,
            resume(),
        ),
        (
            case(
                "resume_corrupt_record",
                "",
                &["corrupt/evaluations.jsonl:3: corrupt record"],
            ),
            &corrupt,
            resume(),
        ),
        (
            case(
                "resume_another_version",
                "",
                &[
                    "different version of the study file",
                    "refusing to mix them",
                ],
            ),
            &other,
            resume(),
        ),
        (
            case(
                "resume_as_a_shard",
                "",
                &["is the log of the unsharded study, not of shard 1/2"],
            ),
            &ran,
            vec![s("--resume"), s("--shard"), s("1/2")],
        ),
        (
            case("run_twice", "", &["a study already ran here"]),
            &ran,
            vec![],
        ),
    ];
    // Every file of a folder, with its contents.
    let contents = |d: &Path| -> Vec<(PathBuf, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .map(|p| (p.clone(), std::fs::read(&p).unwrap_or_default()))
            .collect();
        v.sort();
        v
    };
    for (c, folder, extra) in &cases {
        let before = contents(folder);
        let mut args = vec![
            s("study"),
            study.clone(),
            s("--out"),
            folder.display().to_string(),
            s("--quiet"),
        ];
        args.extend(extra.iter().cloned());
        expect(c, &args, None);
        assert!(contents(folder) == before, "{}: the folder changed", c.name);
    }
    // A log edited behind the study's back (a record at a point the study does not ask for) is
    // bad input, for a sampling study and for Nelder–Mead, whose initial simplex argmin
    // evaluates with `unwrap` (this panicked).
    let nm = write(
        &dir,
        "nm.toml",
        &synthetic(
            XY,
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 10\n",
        ),
    );
    for (name, file) in [("edited_grid", PathBuf::from(&study)), ("edited_nm", nm)] {
        let out = dir.join(name);
        let args = |resume: bool| {
            let mut v = vec![
                s("study"),
                file.display().to_string(),
                s("--out"),
                out.display().to_string(),
                s("--quiet"),
                s("--no-plots"),
                s("--no-sensitivity"),
            ];
            if resume {
                v.push(s("--resume"));
            }
            v
        };
        let a: Vec<String> = args(false);
        run_expect(&a.iter().map(String::as_str).collect::<Vec<_>>(), 0);
        let log_path = out.join("evaluations.jsonl");
        let log = std::fs::read_to_string(&log_path).unwrap();
        let mut lines: Vec<String> = log.lines().map(String::from).collect();
        let mut r: serde_json::Value = serde_json::from_str(&lines[2]).unwrap();
        r["params"][0] = serde_json::json!(0.123);
        lines[2] = r.to_string();
        std::fs::write(&log_path, lines.join("\n") + "\n").unwrap();
        let c = case(
            name,
            "",
            &["--resume", "the log belongs to another study or version"],
        );
        expect(&c, &args(true), None);
    }
    // A merge whose --out cannot be created is refused before it writes.
    let c = case(
        "merge_out_cannot_be_created",
        "",
        &[
            "--out /proc/rehabtune-bad-input/merged",
            "cannot create the folder",
        ],
    );
    let args = [
        s("merge"),
        ran.display().to_string(),
        s("--out"),
        s("/proc/rehabtune-bad-input/merged"),
        s("--no-plots"),
    ];
    expect(&c, &args, None);
}

#[test]
fn eval() {
    let dir = tmp("bad-eval");
    let study = small_study(&dir).display().to_string();
    let bws_study = write(
        &dir,
        "bws.toml",
        "system = \"bws\"\npreset = \"step\"\n[[parameter]]\nkey = \"bws.rope_force.k_p\"\nlower = 0.1\nupper = 1\npoints = 2\n[[objective]]\nname = \"e\"\n[[objective.term]]\nmetric = \"force_error_max\"\n[solver]\nname = \"grid\"\n",
    )
    .display()
    .to_string();
    let cases: Vec<(Case, Vec<&str>)> = vec![
        (
            case(
                "unknown_metric",
                "",
                &["--objective ff", "no metric `ff`", "err"],
            ),
            vec!["--system", "synthetic", "--objective", "ff"],
        ),
        (
            case(
                "mean_over_scalar",
                "",
                &["--objective f:mean", "per-cycle array"],
            ),
            vec!["--system", "synthetic", "--objective", "f:mean"],
        ),
        (
            case("from_above_to", "", &["from = 5 > to = 3"]),
            vec!["--system", "synthetic", "--objective", "err:mean:5:3"],
        ),
        (
            case("from_zero", "", &["from = 0"]),
            vec!["--system", "synthetic", "--objective", "err:mean:0"],
        ),
        (
            case("unknown_reduce", "", &["--objective err:median"]),
            vec!["--system", "synthetic", "--objective", "err:median"],
        ),
        (
            case(
                "set_nan",
                "",
                &[
                    "gait.waveform.gains.hip.k_s",
                    "outside the study's bounds",
                    "[0.1, 1]",
                ],
            ),
            vec![
                "--study",
                &study,
                "--set",
                "gait.waveform.gains.hip.k_s=nan",
            ],
        ),
        (
            case(
                "set_outside_bounds",
                "",
                &["gait.waveform.gains.hip.k_s", "= 5", "[0.1, 1]"],
            ),
            vec!["--study", &study, "--set", "gait.waveform.gains.hip.k_s=5"],
        ),
        (
            case("set_not_number", "", &["not a number"]),
            vec![
                "--study",
                &study,
                "--set",
                "gait.waveform.gains.hip.k_s=abc",
            ],
        ),
        (case("no_system", "", &["--system or --study"]), vec![]),
        (
            case(
                "objective_from_beyond_the_run",
                "",
                &[
                    "--objective rrmse_hip:mean:3",
                    "at most 2 entries",
                    "from <= 2",
                ],
            ),
            vec![
                "--system",
                "gait",
                "--set",
                "gait.duration=4",
                "--objective",
                "rrmse_hip:mean:3",
            ],
        ),
        (
            case(
                "objective_five_parts",
                "",
                &[
                    "--objective err:mean:1:2:3",
                    "expected METRIC[:REDUCE[:FROM[:TO]]]",
                ],
            ),
            vec!["--system", "synthetic", "--objective", "err:mean:1:2:3"],
        ),
        (
            case("study_and_system", "", &["--system", "cannot be used with"]),
            vec!["--study", &study, "--system", "gait"],
        ),
        (
            case(
                "study_and_objective",
                "",
                &["--objective", "cannot be used with"],
            ),
            vec!["--study", &study, "--objective", "err"],
        ),
        (
            case(
                "set_key_of_another_system",
                "",
                &[
                    "--set bws.desired_force=300",
                    "not read by the synthetic system",
                ],
            ),
            vec!["--system", "synthetic", "--set", "bws.desired_force=300"],
        ),
        (
            case(
                "study_set_missing_csv",
                "",
                &["/nonexistent/motion.csv", "cannot read"],
            ),
            vec![
                "--study",
                &bws_study,
                "--set",
                "bws.scenario.kind=\"csv\"",
                "--set",
                "bws.scenario.csv.path=\"/nonexistent/motion.csv\"",
            ],
        ),
    ];
    for (c, extra) in &cases {
        let mut args = vec![s("eval")];
        args.extend(extra.iter().map(|x| x.to_string()));
        expect(c, &args, None);
    }
}

#[test]
fn eval_runs_an_integer_parameter_as_the_solvers_round_it() {
    let dir = tmp("eval-integer");
    let file = write(
        &dir,
        "n.toml",
        &synthetic(&format!("{XY}{N}"), "[solver]\nname = \"grid\"\n"),
    );
    let out = run_expect(
        &[
            "eval",
            "--study",
            file.to_str().unwrap(),
            "--set",
            "gait.period.n_win=2.5",
        ],
        0,
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    // 2.5 rounds to 3 (half away from zero), and 3 is what is reported, as an integer.
    assert_eq!(v["parameters"]["gait.period.n_win"], serde_json::json!(3));
    assert_eq!(v["given"]["gait.period.n_win"], serde_json::json!(2.5));
    let f = v["objective"].as_f64().unwrap();
    let expected = rehabtune::tune::system::Synthetic::f(0.8, 0.2, 3.0);
    assert!((f - expected).abs() < 1e-12, "{f} vs {expected}");
}

#[test]
fn check() {
    let dir = tmp("bad-check");
    let study = small_study(&dir).display().to_string();
    let ran = dir.join("ran");
    run_expect(
        &[
            "study",
            &study,
            "--out",
            ran.to_str().unwrap(),
            "--quiet",
            "--no-plots",
            "--no-sensitivity",
        ],
        0,
    );
    let best = std::fs::read_to_string(ran.join("best.toml")).unwrap();
    let tol_line = best
        .lines()
        .find(|l| l.starts_with("tolerance"))
        .unwrap()
        .to_string();
    let obj = best
        .lines()
        .rev()
        .find(|l| l.starts_with("f = "))
        .unwrap()
        .to_string();
    // The line in `[parameters]` (a 2-point grid's best is at a bound: `[at_bound]` names it too).
    let param = best
        .lines()
        .skip_while(|l| *l != "[parameters]")
        .find(|l| l.starts_with("\"gait.waveform.gains.hip.k_s\""))
        .unwrap()
        .to_string();
    let cases = vec![
        case(
            "tolerance_nan",
            best.replace(&tol_line, "tolerance = nan"),
            &["tolerance", "NaN", ">= 0"],
        ),
        case(
            "tolerance_negative",
            best.replace(&tol_line, "tolerance = -1.0"),
            &["tolerance", "-1", ">= 0"],
        ),
        case(
            "objective_nan",
            best.replace(&obj, "f = nan"),
            &["missing finite number `f`"],
        ),
        case(
            "parameter_outside_bounds",
            best.replace(&param, "\"gait.waveform.gains.hip.k_s\" = 7.0"),
            &["parameters.gait.waveform.gains.hip.k_s", "7", "[0.1, 1]"],
        ),
        case(
            "missing_parameters",
            best.replace(&param, ""),
            &["missing number"],
        ),
        case(
            "stray_parameter",
            best.replace(&param, &format!("{param}\n\"gait.period.n_win\" = 3")),
            &[
                "parameters.gait.period.n_win",
                "not a parameter of the study",
            ],
        ),
        case(
            "unknown_key",
            best.replace(&tol_line, &format!("{tol_line}\ntolerence = 1.0")),
            &["unknown key `tolerence`", "tolerance"],
        ),
        case(
            "study_text_refused",
            best.replace("name = \"grid\"", "name = \"gridx\""),
            &["study_text", "unknown solver `gridx`"],
        ),
    ];
    for c in &cases {
        let f = write(&dir, &format!("{}.toml", c.name), &c.input);
        // Refused before anything runs, even after a good file.
        let args = [
            s("check"),
            ran.join("best.toml").display().to_string(),
            f.display().to_string(),
        ];
        let o = bin().args(&args).output().unwrap();
        assert!(o.stdout.is_empty(), "{}: output before the refusal", c.name);
        expect(c, &args, None);
    }
    run_expect(&["check", ran.join("best.toml").to_str().unwrap()], 0);
}

/// The produced metrics of one run have exactly the declared shapes (an empty array may be an
/// event list), and every declared metric is produced.
fn assert_schema(name: &str, declared: &Schema, metrics: &serde_json::Value) {
    let produced = Schema::of_metrics(metrics);
    for (n, shape) in &produced.entries {
        let d = declared.get(n);
        let empty_array = rehabtune::tune::objective::lookup(metrics, n)
            .and_then(|v| v.as_array())
            .is_some_and(|a| a.is_empty());
        assert!(
            d == Some(*shape) || (empty_array && d == Some(Shape::Events)),
            "{name}: produced metric `{n}` is {shape}, declared {d:?}"
        );
    }
    for (n, _) in &declared.entries {
        assert!(
            produced.get(n).is_some(),
            "{name}: declared metric `{n}` is not produced"
        );
    }
}

#[test]
fn the_schemas_are_what_the_systems_produce() {
    use rehabtune::tune::system_by_name;
    for (name, preset) in [
        ("synthetic", None),
        ("gait", Some(toml::Value::Integer(3))),
        ("bws", Some(toml::Value::String("squat".into()))),
        ("full", Some(toml::Value::Integer(1))),
    ] {
        let system = system_by_name(name).unwrap();
        let mut config = system.base(preset.as_ref()).unwrap();
        config.gait.duration = 8.0;
        let metrics = system.run(&config).unwrap();
        assert_eq!(metrics["status"], "ok", "{name}: {metrics}");
        assert_schema(name, &system.schema(), &metrics);
    }
}
