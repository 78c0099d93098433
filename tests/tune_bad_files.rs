//! Bad study files are refused before anything runs, with an error naming the file and the line
//! or key, and exit status 2.

mod tune_common;

use tune_common::*;

/// `:N:` for the 1-based line of the first line of `text` that contains `needle`.
fn at(text: &str, needle: &str) -> String {
    let n = text
        .lines()
        .position(|l| l.contains(needle))
        .expect("needle in text")
        + 1;
    format!(":{n}:")
}

fn refused_at(name: &str, text: &str, needle: &str, expect: &[&str]) {
    let line = at(text, needle);
    let mut all = vec![line.as_str()];
    all.extend_from_slice(expect);
    refused(name, text, &all);
}

fn refused(name: &str, text: &str, expect: &[&str]) {
    let dir = tmp(&format!("bad-{name}"));
    let file = write(&dir, &format!("{name}.toml"), text);
    let out = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            dir.join("o").to_str().unwrap(),
        ],
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(&format!("{name}.toml")),
        "{name}: no file name in: {err}"
    );
    for e in expect {
        assert!(err.contains(e), "{name}: `{e}` missing from: {err}");
    }
    assert!(!dir.join("o").join("evaluations.parquet").exists());
}

fn grid() -> String {
    synthetic(XY, "[solver]\nname = \"grid\"\n")
}

#[test]
fn unknown_solver() {
    refused_at(
        "unknown_solver",
        &grid().replace("name = \"grid\"", "name = \"gradient-descent\""),
        "gradient-descent",
        &[
            "solver.name",
            "unknown solver `gradient-descent`",
            "nelder-mead",
        ],
    );
}

#[test]
fn setting_of_another_solver() {
    // `sigma` is CMA-ES's: refused under Nelder–Mead with Nelder–Mead's own settings listed.
    let nm = synthetic(
        XY,
        "[solver]\nname = \"nelder-mead\"\nsigma = 0.3\n[budget]\nmax_evaluations = 20\n",
    );
    refused_at(
        "foreign_setting",
        &nm,
        "sigma",
        &[
            "solver.sigma",
            "unknown field `sigma`",
            "initial_step",
            "sd_tolerance",
            "nelder-mead",
        ],
    );
    refused_at(
        "grid_samples",
        &grid().replace("name = \"grid\"", "name = \"grid\"\nsamples = 10"),
        "samples = 10",
        &["solver.samples", "unknown field `samples`", "batch"],
    );
}

#[test]
fn solver_setting_out_of_range_or_of_the_wrong_type() {
    refused_at(
        "zero_batch",
        &grid().replace("name = \"grid\"", "name = \"grid\"\nbatch = 0"),
        "batch = 0",
        &["solver.batch", "allowed: an integer >= 1"],
    );
    let cmaes = |setting: &str| {
        synthetic(
            XY,
            &format!("[solver]\nname = \"cmaes\"\n{setting}\n[budget]\nmax_evaluations = 20\n"),
        )
    };
    refused_at(
        "sigma_string",
        &cmaes("sigma = \"wide\""),
        "wide",
        &["solver.sigma", "invalid type: string"],
    );
    refused_at(
        "negative_lambda",
        &cmaes("lambda = -4"),
        "lambda",
        &["solver.lambda", "-4"],
    );
}

#[test]
fn unknown_key_in_the_study_file() {
    refused_at(
        "unknown_key",
        &grid().replace("points = 10\nstart = 0.8", "points = 10\nstep = 0.8"),
        "step",
        &["unknown field `step`"],
    );
}

#[test]
fn unknown_configuration_key_of_a_parameter() {
    refused(
        "unknown_config_key",
        &grid().replace("gait.waveform.gains.hip.k_s", "gait.waveform.gains.hip.k_x"),
        &["gait.waveform.gains.hip.k_x", "unknown field `k_x`"],
    );
}

#[test]
fn lower_not_below_upper() {
    refused_at(
        "bounds",
        &grid().replace(
            "lower = 0.1\nupper = 1.0\npoints = 10\nstart = 0.2",
            "lower = 0.9\nupper = 0.5\npoints = 10",
        ),
        "lower = 0.9",
        &["parameter[1].lower", "must be less than upper"],
    );
}

#[test]
fn bounds_outside_the_configuration_range() {
    refused(
        "config_range",
        &grid().replace(
            "upper = 1.0\npoints = 10\nstart = 0.8",
            "upper = 1.5\npoints = 10\nstart = 0.8",
        ),
        &[
            "gait.waveform.gains.hip.k_s",
            "1.5",
            "out of range",
            "(0, 1]",
        ],
    );
}

#[test]
fn empty_grid() {
    refused_at(
        "empty_grid",
        &grid().replace("points = 10\nstart = 0.8", "points = 0"),
        "points = 0",
        &["parameter[0].points", "grid is empty"],
    );
    refused_at(
        "empty_values",
        &grid().replace("points = 10\nstart = 0.8", "values = []"),
        "values = []",
        &["parameter[0].values", "grid is empty"],
    );
}

#[test]
fn negative_budget() {
    refused_at(
        "negative_budget",
        &format!("{}[budget]\nmax_evaluations = -5\n", grid()),
        "max_evaluations",
        &["budget.max_evaluations", "-5"],
    );
    refused(
        "negative_wall",
        &format!("{}[budget]\nwall_clock = -1.0\n", grid()),
        &["budget.wall_clock", "-1"],
    );
}

#[test]
fn parameter_that_is_not_a_number() {
    // A bound given as a string: a TOML type error with its line.
    refused_at(
        "bound_string",
        &grid().replace(
            "upper = 1.0\npoints = 10\nstart = 0.8",
            "upper = \"one\"\npoints = 10",
        ),
        "\"one\"",
        &["invalid type: string"],
    );
    // A key whose configuration value is not a number.
    refused(
        "key_not_number",
        &grid().replace("gait.waveform.gains.hip.k_s", "gait.desired.source"),
        &["gait.desired.source", "refused by the configuration"],
    );
}

#[test]
fn toml_syntax_error() {
    refused_at(
        "syntax",
        &grid().replace(
            "lower = 0.1\nupper = 1.0\npoints = 10\nstart = 0.8",
            "lower = 0.1\nupper = = 1.0",
        ),
        "= =",
        &[],
    );
}

#[test]
fn unknown_system_and_missing_objective() {
    refused_at(
        "unknown_system",
        &grid().replace("system = \"synthetic\"", "system = \"rocket\""),
        "rocket",
        &["unknown system `rocket`"],
    );
    refused(
        "no_objective",
        &grid().replace(
            "[[objective]]\nname = \"f\"\n[[objective.term]]\nmetric = \"f\"\n",
            "",
        ),
        &["objective", "need one or two"],
    );
}

#[test]
fn missing_file() {
    let out = run_expect(&["study", "/nonexistent/study.toml"], 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/study.toml"));
}
