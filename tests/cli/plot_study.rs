//! The study figures on the synthetic system (fast): a two-objective grid study draws history,
//! heatmaps, slices, sensitivity and Pareto front; a Nelder–Mead study (run with `--no-plots`,
//! then `rehabtune plot DIR`) draws history and projections but no grid figures. SVGs are
//! well-formed XML with the expected titles; PNGs have the figure's size and are not blank.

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
    std::fs::create_dir_all(&d).unwrap();
    d
}

const PARAMS: &str = r#"system = "synthetic"
seed = 11
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
points = 10
start = 0.8
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
points = 10
start = 0.2
[[parameter]]
key = "gait.period.n_win"
lower = 1
upper = 8
kind = "integer"
points = 8
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
"#;

const SECOND: &str = r#"[[objective]]
name = "g"
[[objective.term]]
metric = "q_final"
[[objective.term]]
metric = "err"
reduce = "last"
weight = -0.5
"#;

fn study(dir: &Path, text: &str, extra: &[&str]) -> PathBuf {
    let file = dir.join("study.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let st = bin()
        .arg("study")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .args(["--quiet", "--threads", "1"])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    out
}

#[test]
fn grid_study_with_two_objectives_draws_every_study_figure() {
    let dir = fresh("plot-study-grid");
    let out = study(
        &dir,
        &format!("{PARAMS}{SECOND}[solver]\nname = \"grid\"\n"),
        &[],
    );
    let f = out.join("figures");
    let one = |h: u32| (1200, 44 + h);
    check_svg(
        &f.join("study_history.svg"),
        &[
            "Study out: optimisation history",
            "evaluation id",
            "best so far",
            "not ok (8; drawn at the top)",
        ],
    );
    check_png(&f.join("study_history.png"), one(2 * 380), 0.02);
    for (stem, title) in [
        (
            "study_heatmap_hip_k_s__knee_k_s",
            "f over hip.k_s and knee.k_s",
        ),
        (
            "study_heatmap_hip_k_s__period_n_win",
            "f over hip.k_s and period.n_win",
        ),
        (
            "study_heatmap_knee_k_s__period_n_win",
            "f over knee.k_s and period.n_win",
        ),
    ] {
        check_svg(&f.join(format!("{stem}.svg")), &[title, "(at the best)"]);
        check_png(&f.join(format!("{stem}.png")), one(560), 0.3);
    }
    check_svg(
        &f.join("study_slices.svg"),
        &[
            "f along each parameter",
            "hip.k_s (–)",
            "period.n_win (others at the best)",
        ],
    );
    check_png(&f.join("study_slices.png"), (1500, 44 + 2 * 400), 0.02);
    check_svg(
        &f.join("study_sensitivity.svg"),
        &[
            "sensitivity around the best point",
            "fraction of the range",
            "knee.k_s",
            "Monte-Carlo cloud",
        ],
    );
    // the closing sensitivity analysis: ±δ one at a time, and the Monte-Carlo cloud
    check_png(&f.join("study_sensitivity.png"), (1200, 44 + 2 * 380), 0.02);
    check_svg(
        &f.join("study_pareto.svg"),
        &["Pareto front", "g (study units)", "best f"],
    );
    check_png(&f.join("study_pareto.png"), one(560), 0.02);
}

#[test]
fn nelder_mead_study_is_redrawn_by_plot_without_grid_figures() {
    let dir = fresh("plot-study-nm");
    let text =
        format!("{PARAMS}[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 60\n");
    let out = study(&dir, &text, &["--no-plots"]);
    assert!(!out.join("figures").exists(), "--no-plots");
    let st = bin().arg("plot").arg(&out).output().unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    let f = out.join("figures");
    check_svg(&f.join("study_history.svg"), &["optimisation history"]);
    check_png(&f.join("study_history.png"), (1200, 44 + 380), 0.02);
    check_svg(&f.join("study_slices.svg"), &["hip.k_s (every evaluation)"]);
    let names: Vec<String> = std::fs::read_dir(&f)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        !names
            .iter()
            .any(|n| n.contains("heatmap") || n.contains("pareto")),
        "{names:?}"
    );
}
