//! Configurations and `--set` (ranges, names, types, the layer) and CSV motions (file and
//! line) refused before anything runs.

use super::*;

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
        // Folded in from the former config_errors tests: ranges, names and types.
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
