//! Class 5: data files and absurd values. Every CSV is refused with its file and line when a
//! value is not a finite number in its range (the gait's desired trajectory as the BWS motion);
//! every period, frequency, mass and length key has a physical range; a run that diverges is
//! reported as diverged and prints or writes no NaN figure.

use super::*;

/// The normative CSV with `row`'s `column` (1-based field) replaced by `value`.
fn normative_with(row: usize, column: usize, value: &str) -> String {
    let text = std::fs::read_to_string("data/gait_normative.csv").unwrap();
    let mut data = 0;
    let mut lines = Vec::new();
    for l in text.lines() {
        let is_data = !l.starts_with('#') && l.starts_with(|c: char| c.is_ascii_digit());
        if is_data {
            data += 1;
        }
        if is_data && data == row {
            let mut f: Vec<&str> = l.split(',').collect();
            f[column - 1] = value;
            lines.push(f.join(","));
        } else {
            lines.push(l.to_string());
        }
    }
    lines.join("\n") + "\n"
}

#[test]
fn every_csv_names_its_file_and_line() {
    let dir = tmp("hostile-csv");
    let set_csv = |p: &Path| {
        vec![
            "--set".to_string(),
            "gait.desired.source=\"csv\"".into(),
            "--set".into(),
            format!("gait.desired.csv=\"{}\"", p.display()),
        ]
    };
    for (name, row, col, value, fragment) in [
        ("nan", 3, 2, "NaN", "hip_flexion_mean_deg = NaN"),
        ("inf", 5, 4, "inf", "knee_flexion_mean_deg = inf"),
        ("negative_sd", 7, 3, "-1", "hip_flexion_sd_deg = -1"),
        ("pct_out_of_range", 2, 1, "150", "gait_cycle_pct = 150"),
        ("pct_not_increasing", 4, 1, "0", "increasing"),
    ] {
        let csv = write(
            &dir,
            &format!("{name}.csv"),
            &normative_with(row, col, value),
        );
        let out = dir.join(format!("out-{name}"));
        let mut args = vec!["simulate", "gait", "--condition", "1", "--out", s(&out)];
        let set = set_csv(&csv);
        args.extend(set.iter().map(String::as_str));
        let o = expect(&args, 2, &[s(&csv), "line ", fragment, "allowed"]);
        assert!(!out.exists(), "{name}: a refused run left its folder");
        assert!(o.stdout.is_empty(), "{name}");
        // The same file through eval of the gait system.
        let mut e = vec!["eval", "--system", "gait"];
        e.extend(set.iter().map(String::as_str));
        expect(&e, 2, &[s(&csv), fragment]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn absurd_physical_values_are_refused_with_their_range() {
    let dir = tmp("hostile-absurd");
    for (system, set, fragment) in [
        ("gait", "gait.desired_period=1e-6", "[0.5, 10]"),
        ("gait", "gait.initial_period=1e3", "[0.5, 10]"),
        ("gait", "gait.leg.body_mass=1e-300", "[20, 250]"),
        ("gait", "gait.leg.body_height=30", "[1, 2.5]"),
        ("gait", "gait.leg.exo_shank_mass=1e4", "[0, 50]"),
        ("bws", "bws.patient.mass=1e6", "[20, 250]"),
        ("bws", "bws.gantry.height=1e3", "[0.5, 5]"),
        ("bws", "bws.winch.drum_radius=7", "(0, 0.5]"),
        ("bws", "bws.scenario.walk.frequency=90", "[0, 5]"),
    ] {
        let out = dir.join("out");
        let key = set.split('=').next().unwrap();
        let preset = if system == "gait" {
            ["--condition", "1"]
        } else {
            ["--scenario", "walk"]
        };
        expect(
            &[
                "simulate",
                system,
                preset[0],
                preset[1],
                "--out",
                s(&out),
                "--set",
                set,
            ],
            2,
            &[key, fragment],
        );
        assert!(!out.exists(), "{set}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_diverged_run_is_reported_without_nan_figures() {
    let dir = tmp("hostile-diverged");
    let out = dir.join("run");
    // A knee impedance of 5e7 N·m/rad: the explicit integration runs away.
    let o = bin()
        .args([
            "simulate",
            "gait",
            "--condition",
            "1",
            "--no-plots",
            "--out",
            s(&out),
            "--set",
            "gait.robot.knee.stiffness=5e7",
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "{text}");
    assert!(text.contains("status diverged"), "{text}");
    let lower = text.to_lowercase();
    assert!(!lower.contains("nan") && !lower.contains("inf "), "{text}");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(metrics["status"], "diverged", "{metrics}");
    let _ = std::fs::remove_dir_all(&dir);
}
