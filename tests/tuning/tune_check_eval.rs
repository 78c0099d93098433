//! `rehabtune check` (regression checks of stored best gains) and `rehabtune eval` (one
//! evaluation as JSON, for external optimisers).

use crate::tune_common;

use tune_common::*;

#[test]
fn check_passes_on_stored_gains_and_fails_on_a_changed_objective() {
    let dir = tmp("check");
    let file = write(&dir, "s.toml", &synthetic(XY, "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 60\n[check]\ntolerance = 1e-12\n"));
    let out = dir.join("out");
    run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ],
        0,
    );
    let best = out.join("best.toml");
    let o = run_expect(&["check", best.to_str().unwrap()], 0);
    assert!(String::from_utf8_lossy(&o.stdout).contains("ok f ="));
    // Shift the stored objective beyond the tolerance: the check fails with status 1.
    let text = std::fs::read_to_string(&best).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let f = doc["objectives"]["f"].as_float().unwrap();
    let mut doc2 = doc.clone();
    doc2["objectives"]
        .as_table_mut()
        .unwrap()
        .insert("f".into(), (f + 1e-6).into());
    let moved = write(&dir, "moved.toml", &toml::to_string(&doc2).unwrap());
    let o = run_expect(
        &["check", best.to_str().unwrap(), moved.to_str().unwrap()],
        1,
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains("FAIL f ="));
    // Bad input: status 2.
    let junk = write(&dir, "junk.toml", "this is = = not toml");
    run_expect(&["check", junk.to_str().unwrap()], 2);
    run_expect(&["check", dir.join("missing.toml").to_str().unwrap()], 2);
}

#[test]
fn eval_prints_metrics_and_objective_as_json() {
    let o = run_expect(
        &[
            "eval",
            "--system",
            "synthetic",
            "--set",
            "gait.waveform.gains.hip.k_s=0.5",
            "--objective",
            "err:mean:2:3",
        ],
        0,
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Defaults: knee k_s = 0.5, n_win = 2.
    let f = 0.2f64 * 0.2 + 2.0 * (0.5f64 - 0.6).powi(2) + 0.01 * 4.0;
    assert_eq!(v["metrics"]["status"], "ok");
    assert!((v["metrics"]["f"].as_f64().unwrap() - f).abs() < 1e-12);
    let want = f * ((1.0 + 1.0 / 2.0) + (1.0 + 1.0 / 3.0)) / 2.0;
    assert!((v["objective"].as_f64().unwrap() - want).abs() < 1e-12);
    // A bad value is refused with exit 2, naming the key.
    let o = run_expect(
        &[
            "eval",
            "--system",
            "synthetic",
            "--set",
            "gait.waveform.gains.hip.k_s=3",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("gait.waveform.gains.hip.k_s"));
    // With a study: its objective, the --set value as the parameter.
    let dir = tmp("eval");
    let file = write(
        &dir,
        "s.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n"),
    );
    let o = run_expect(
        &[
            "eval",
            "--study",
            file.to_str().unwrap(),
            "--set",
            "gait.waveform.gains.hip.k_s=0.3",
            "--set",
            "gait.waveform.gains.knee.k_s=0.6",
        ],
        0,
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "ok");
    assert!(
        (v["objective"].as_f64().unwrap() - 0.04).abs() < 1e-12,
        "{v}"
    );
}

#[test]
fn wall_clock_budget_and_no_progress_bar_off_a_terminal() {
    let dir = tmp("progress");
    // A grid far too large for a 0.3 s wall-clock budget: the study stops cleanly, with outputs.
    let params = XY.replace("points = 10", "points = 100");
    let file = write(
        &dir,
        "w.toml",
        &synthetic(
            &format!("{params}{N}"),
            "[solver]\nname = \"grid\"\nbatch = 8\n[budget]\nwall_clock = 0.3\n",
        ),
    );
    let out = dir.join("out");
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            "2",
        ],
        0,
    );
    // The progress bar is drawn only on a terminal: the test's stderr is a pipe, which gets
    // plain progress lines instead (here the closing one only: the default interval is 60 s).
    let err = String::from_utf8_lossy(&o.stderr);
    let lines: Vec<&str> = err.lines().filter(|l| l.contains("evaluations")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(
        lines[0].starts_with("progress: ") && lines[0].contains("/80000 evaluations"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stop_reason"], "wall_clock");
    let n = summary["evaluations"].as_u64().unwrap();
    assert!(n > 0 && n < 80_000, "{n}");
    assert_eq!(parquet(&out.join("evaluations.parquet")).height() as u64, n);
}

/// x's optimum (0.3) lies below its box [0.5, 1], y's (0.6) above its log-scale box [0.1, 0.4],
/// n's (4) inside [1, 8]: the best point is flagged at x's lower and y's upper bound in the
/// closing lines, `summary.json`, `best.toml` (which `check` still accepts) and the report.
#[test]
fn a_best_point_at_the_bounds_is_flagged_everywhere() {
    let dir = tmp("bounds");
    let params = "[[parameter]]\nkey = \"gait.waveform.gains.hip.k_s\"\nlower = 0.5\nupper = 1.0\n\
        [[parameter]]\nkey = \"gait.waveform.gains.knee.k_s\"\nlower = 0.1\nupper = 0.4\nscale = \"log\"\n\
        [[parameter]]\nkey = \"gait.period.n_win\"\nlower = 1\nupper = 8\nkind = \"integer\"\n";
    let file = write(
        &dir,
        "b.toml",
        &synthetic(
            params,
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 150\n",
        ),
    );
    let out = dir.join("out");
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--no-plots",
        ],
        0,
    );
    let x = "gait.waveform.gains.hip.k_s";
    let y = "gait.waveform.gains.knee.k_s";
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains(&format!("  {x} = 0.5: at lower bound: widen the range")),
        "{stdout}"
    );
    assert!(
        stdout.contains(&format!("  {y} = 0.4: at upper bound: widen the range")),
        "{stdout}"
    );
    assert!(!stdout.contains("n_win = "), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        summary["best"]["at_bound"],
        serde_json::json!({x: "lower", y: "upper"})
    );
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    let doc: toml::Table = best.parse().unwrap();
    let at: toml::Table =
        toml::from_str(&format!("\"{x}\" = \"lower\"\n\"{y}\" = \"upper\"\n")).unwrap();
    assert_eq!(doc["at_bound"].as_table(), Some(&at));
    assert!(best.contains(&format!("# {x} = 0.5: at lower bound: widen the range")));
    run_expect(&["check", out.join("best.toml").to_str().unwrap()], 0);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    for advice in [
        "at lower bound: widen the range",
        "at upper bound: widen the range",
    ] {
        assert_eq!(html.matches(advice).count(), 1, "{advice}");
    }
    // An interior best carries no flag: the same study with boxes around the optimum.
    let inside = params
        .replace("lower = 0.5", "lower = 0.1")
        .replace("upper = 0.4", "upper = 1.0");
    let file = write(
        &dir,
        "i.toml",
        &synthetic(
            &inside,
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 150\n",
        ),
    );
    let out = dir.join("inside");
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--no-plots",
        ],
        0,
    );
    assert!(!String::from_utf8_lossy(&o.stdout).contains("widen the range"));
    let best = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(!best
        .parse::<toml::Table>()
        .unwrap()
        .contains_key("at_bound"));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(!html.contains("widen the range"));
}
