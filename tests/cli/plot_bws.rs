//! The BWS figures: `simulate bws` draws a run's figures; `rehabtune plot DIR` on a folder of runs
//! redraws them and adds the with/without position-control comparison. SVGs are well-formed XML with
//! the expected titles; PNGs have the figure's size and are not blank.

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

fn simulate(args: &[&str], out: &Path) {
    let st = bin()
        .args(["simulate", "bws"])
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
}

const ONE: (u32, u32) = (1200, 44 + 380);
const TWO: (u32, u32) = (1200, 44 + 2 * 380);

#[test]
fn bws_run_figures_and_position_control_comparison() {
    let root = fresh("plot-bws");
    simulate(&["--scenario", "squat"], &root.join("squat"));
    simulate(
        &["--scenario", "squat", "--no-position-control", "--no-plots"],
        &root.join("squat-nopc"),
    );
    simulate(&["--scenario", "walk"], &root.join("walk"));
    assert!(!root.join("squat-nopc/figures").exists(), "--no-plots");

    let f = root.join("squat/figures");
    check_svg(
        &f.join("bws_force.svg"),
        &[
            "BWS: vertical force (squat, position control on)",
            "force error (N)",
            "time (s)",
        ],
    );
    check_png(&f.join("bws_force.png"), TWO, 0.03);
    check_svg(
        &f.join("bws_plate2.svg"),
        &["plate-2 excursion (mm)", "±70 mm (claim B-3)"],
    );
    check_png(&f.join("bws_plate2.png"), ONE, 0.02);
    check_svg(
        &f.join("bws_patient.svg"),
        &["patient motion profile (squat)", "z_p (m)"],
    );
    check_png(&f.join("bws_patient.png"), TWO, 0.02);
    assert!(
        !f.join("bws_rope_angle.png").exists(),
        "rope angle only for walking"
    );

    let w = root.join("walk/figures");
    check_svg(
        &w.join("bws_rope_angle.svg"),
        &[
            "BWS: rope angle (walk, position control on)",
            "rope angle θ (deg)",
            "±0.1° (claim B-4)",
        ],
    );
    check_png(&w.join("bws_rope_angle.png"), TWO, 0.02);

    let out = bin().arg("plot").arg(&root).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let c = root.join("figures");
    check_svg(
        &c.join("bws_squat_position_control.svg"),
        &[
            "BWS squat: with and without plate-2 position control",
            "with position control",
            "without (winch braked)",
            "−250 mm (claim B-2)",
        ],
    );
    check_png(&c.join("bws_squat_position_control.png"), TWO, 0.03);
    assert!(
        root.join("squat-nopc/figures/bws_plate2.png").is_file(),
        "plot DIR draws every run"
    );
    assert!(
        !c.join("bws_walk_position_control.png").exists(),
        "walk has no pair"
    );
}
