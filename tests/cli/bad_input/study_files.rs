//! Study files refused before anything runs: the metric schema, parameters, plans, sizes,
//! populations, files a configuration names (the solvers and phases are `solvers.rs`).

use super::*;

#[test]
fn study_files_schema_parameters_plans() {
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
    ];
    refuse_study_files("bad-study-files-a", &cases);
}
