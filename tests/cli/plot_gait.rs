//! The gait figures: `simulate gait` draws them, `rehabtune plot DIR` redraws them from the tables
//! alone; every SVG is well-formed XML with the expected title, every PNG has the figure's size and
//! is not blank.

use crate::plot_support;

use std::path::{Path, PathBuf};
use std::process::Command;

use plot_support::{check_png, check_svg};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rehabtune"))
}

fn fresh(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// (stem, expected title fragment, expected size)
const FIGURES: [(&str, &str, (u32, u32)); 4] = [
    ("gait_joints", "Joint trajectories", (1200, 44 + 2 * 380)),
    (
        "gait_joints_zoom",
        "at the start and at the end",
        (1500, 44 + 2 * 380),
    ),
    ("gait_rrmse", "RRMSE per cycle", (1200, 44 + 380)),
    (
        "gait_period",
        "phase deviation and reference period",
        (1200, 44 + 2 * 380),
    ),
];

#[test]
fn simulate_draws_and_plot_redraws_the_gait_figures() {
    let dir = fresh("plot-gait-c3");
    let st = bin()
        .args(["simulate", "gait", "--condition", "3", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let figs = dir.join("figures");
    for (stem, title, size) in FIGURES {
        check_svg(&figs.join(format!("{stem}.svg")), &[title]);
        check_png(&figs.join(format!("{stem}.png")), size, 0.03);
    }
    check_svg(
        &figs.join("gait_joints.svg"),
        &[
            "reference y_r",
            "actual q",
            "desired y_d",
            "Hip flexion angle (deg)",
        ],
    );
    check_svg(
        &figs.join("gait_period.svg"),
        &[
            "time (s)",
            "Δs (rad)",
            "period (s)",
            "desired period T_d = 2 s",
        ],
    );
    check_svg(&figs.join("gait_rrmse.svg"), &["RRMSE (–)", "Hip", "Knee"]);

    // Redraw from the tables alone: remove the figures, run `plot DIR` on the parent folder.
    std::fs::remove_dir_all(&figs).unwrap();
    let out = bin()
        .arg("plot")
        .arg(dir.parent().unwrap().join("plot-gait-c3"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for (stem, _, size) in FIGURES {
        check_png(&figs.join(format!("{stem}.png")), size, 0.03);
        assert!(figs.join(format!("{stem}.svg")).is_file());
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        stdout.lines().filter(|l| l.starts_with("wrote ")).count(),
        2 * FIGURES.len()
    );
}

#[test]
fn no_plots_skips_the_figures() {
    let dir = fresh("plot-gait-noplots");
    let st = bin()
        .args([
            "simulate",
            "gait",
            "--condition",
            "1",
            "--no-plots",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    assert!(st.status.success());
    assert!(dir.join("timeseries.parquet").is_file());
    assert!(!dir.join("figures").exists());
}

#[test]
fn plot_refuses_a_folder_without_tables() {
    let dir = fresh("plot-empty");
    std::fs::create_dir_all(&dir).unwrap();
    let out = bin().arg("plot").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no run or study tables"));
    let out = bin().arg("plot").arg(dir.join("missing")).output().unwrap();
    assert!(!out.status.success());
}

#[test]
fn a_broken_folder_is_named_and_the_others_are_still_drawn() {
    let root = fresh("plot-broken");
    let st = bin()
        .args([
            "simulate",
            "gait",
            "--condition",
            "1",
            "--no-plots",
            "--out",
        ])
        .arg(root.join("good"))
        .output()
        .unwrap();
    assert!(st.status.success());
    // A study folder whose table is not Parquet.
    std::fs::create_dir_all(root.join("bad")).unwrap();
    std::fs::write(root.join("bad/evaluations.parquet"), "not parquet").unwrap();
    let out = bin().arg("plot").arg(&root).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("could not draw") && err.contains("bad"),
        "{err}"
    );
    assert!(root.join("good/figures/gait_joints.png").is_file());
}
