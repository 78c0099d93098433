//! `eval` and `check`: refused inputs, and the integer parameter as the solvers round it.

use super::*;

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
