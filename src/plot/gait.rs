//! The figures of a gait run (\[G\] Fig. 4–6), drawn from `timeseries.parquet`, `cycles.parquet` and
//! `metrics.json` in the run folder:
//!
//! - `gait_joints`: hip and knee over time — reference y_r solid, actual q dash-dot, desired y_d
//!   dashed (the paper's conventions), in degrees;
//! - `gait_joints_zoom`: the same over the first and the last two desired periods, side by side;
//! - `gait_rrmse`: RRMSE (G20) per desired-period window for hip and knee, with the settle
//!   thresholds;
//! - `gait_period`: the phase deviation Δs (G12) over time, and the reference period — 2π/Ω and the
//!   measured duration of each reference cycle — with the desired period marked.

use std::path::{Path, PathBuf};

use super::data::{points, read_json, Frame};
use super::style::{self, role};
use super::xy::{Marker, Series, XyChart};
use super::Figure;

const JOINTS: [(&str, &str); 2] = [("hip", "Hip"), ("knee", "Knee")];

/// Is `dir` a gait run folder?
pub fn is_gait_run(dir: &Path) -> bool {
    dir.join("cycles.parquet").is_file() && dir.join("timeseries.parquet").is_file()
}

/// Draw every gait figure of the run in `dir` into `out`; returns the files written.
pub fn draw(dir: &Path, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let name = run_name(dir);
    let ts = Frame::read(&dir.join("timeseries.parquet"))?;
    let cycles = Frame::read(&dir.join("cycles.parquet"))?;
    let metrics = read_json(&dir.join("metrics.json")).unwrap_or(serde_json::Value::Null);
    let mut files = Vec::new();
    files.extend(joints(&ts, &name)?.save(out, "gait_joints")?);
    let t_d = metrics
        .get("desired_period")
        .and_then(|v| v.as_f64())
        .unwrap_or(2.0);
    files.extend(joints_zoom(&ts, &name, t_d)?.save(out, "gait_joints_zoom")?);
    files.extend(rrmse(&cycles, &metrics, &name)?.save(out, "gait_rrmse")?);
    files.extend(period(&ts, &cycles, &metrics, &name)?.save(out, "gait_period")?);
    Ok(files)
}

/// The folder's name, for figure titles.
pub fn run_name(dir: &Path) -> String {
    let d = dir.canonicalize().unwrap_or_else(|_| dir.to_path_buf());
    d.file_name()
        .map_or_else(|| d.display().to_string(), |n| n.to_string_lossy().into())
}

fn deg(v: Vec<f64>) -> Vec<f64> {
    v.into_iter().map(f64::to_degrees).collect()
}

/// Hip and knee over time: reference (solid), actual (dash-dot), desired (dashed).
pub fn joints(ts: &Frame, name: &str) -> anyhow::Result<Figure> {
    let t = ts.f64("t")?;
    let mut fig = Figure::new(&format!(
        "Joint trajectories: reference, actual and desired ({name})"
    ));
    for (j, label) in JOINTS {
        let y_r = deg(ts.f64(&format!("y_r_{j}"))?);
        let q = deg(ts.f64(&format!("q_{j}"))?);
        let y_d = deg(ts.f64(&format!("y_d_{j}"))?);
        let chart = XyChart::new("time (s)", &format!("{label} flexion angle (deg)"))
            .caption(&format!("{label} joint"))
            .series(
                Series::line("reference y_r", points(&t, &y_r))
                    .color(style::color(0))
                    .dash(role::REFERENCE),
            )
            .series(
                Series::line("actual q", points(&t, &q))
                    .color(style::color(1))
                    .dash(role::ACTUAL),
            )
            .series(
                Series::line("desired y_d", points(&t, &y_d))
                    .color(style::color(2))
                    .dash(role::DESIRED),
            );
        fig = fig.panel(chart);
    }
    Ok(fig)
}

/// Hip and knee over the first and the last two desired periods (`period` s each).
pub fn joints_zoom(ts: &Frame, name: &str, period: f64) -> anyhow::Result<Figure> {
    let t = ts.f64("t")?;
    let t_end = t.iter().copied().fold(0.0, f64::max);
    let span = (2.0 * period).min(t_end);
    let windows = [
        ("first", 0.0, span),
        ("last", (t_end - span).max(0.0), t_end),
    ];
    let mut fig = Figure::new(&format!(
        "Joint trajectories at the start and at the end ({name})"
    ))
    .columns(2);
    for (j, label) in JOINTS {
        let y_r = deg(ts.f64(&format!("y_r_{j}"))?);
        let q = deg(ts.f64(&format!("q_{j}"))?);
        let y_d = deg(ts.f64(&format!("y_d_{j}"))?);
        for (which, a, b) in windows {
            let cut = |y: &[f64]| -> Vec<(f64, f64)> {
                points(&t, y)
                    .into_iter()
                    .filter(|p| p.0 >= a && p.0 <= b)
                    .collect()
            };
            fig = fig.panel(
                XyChart::new("time (s)", &format!("{label} flexion angle (deg)"))
                    .caption(&format!("{label}, {which} {} s", style::tick(b - a)))
                    .x_range(a, b)
                    .series(
                        Series::line("reference y_r", cut(&y_r))
                            .color(style::color(0))
                            .dash(role::REFERENCE),
                    )
                    .series(
                        Series::line("actual q", cut(&q))
                            .color(style::color(1))
                            .dash(role::ACTUAL),
                    )
                    .series(
                        Series::line("desired y_d", cut(&y_d))
                            .color(style::color(2))
                            .dash(role::DESIRED),
                    ),
            );
        }
    }
    Ok(fig)
}

/// RRMSE per window for hip and knee, with the settle thresholds of `metrics.json`.
pub fn rrmse(cycles: &Frame, metrics: &serde_json::Value, name: &str) -> anyhow::Result<Figure> {
    let k = cycles.f64("cycle")?;
    let thr = metrics.get("settle_threshold").and_then(|v| v.as_array());
    let mut chart = XyChart::new("cycle k (window of one desired period)", "RRMSE (–)")
        .caption("RRMSE between reference and desired trajectory per cycle (G20)");
    let markers = [Marker::Circle, Marker::Square];
    let dashes = [style::Dash::Solid, style::Dash::Dashed];
    for (i, (j, label)) in JOINTS.iter().enumerate() {
        let y = cycles.f64(&format!("rrmse_{j}"))?;
        chart = chart.series(
            Series::line(label, points(&k, &y))
                .color(style::color(i))
                .dash(dashes[i])
                .marker(markers[i]),
        );
    }
    for (i, (_, label)) in JOINTS.iter().enumerate() {
        if let Some(v) = thr.and_then(|a| a.get(i)).and_then(|v| v.as_f64()) {
            chart = chart.hline(v, &format!("{label} settle threshold {}", style::tick(v)));
            if let Some(r) = chart.refs.last_mut() {
                r.color = style::color(i);
                r.dash = style::Dash::Dotted;
            }
        }
    }
    let max_k = k.iter().copied().fold(1.0, f64::max);
    let chart = chart.x_range(0.5, max_k + 0.5);
    Ok(Figure::new(&format!("Gait: RRMSE per cycle ({name})")).panel(chart))
}

/// Δs over time, and the reference period over time with the desired period.
pub fn period(
    ts: &Frame,
    cycles: &Frame,
    metrics: &serde_json::Value,
    name: &str,
) -> anyhow::Result<Figure> {
    let t = ts.f64("t")?;
    let ds = ts.f64("delta_s")?;
    let omega = ts.f64("omega")?;
    let inst: Vec<f64> = omega.iter().map(|w| std::f64::consts::TAU / w).collect();
    let start = cycles.f64("ref_cycle_start")?;
    let dur = cycles.f64("period")?;
    let ends: Vec<f64> = start.iter().zip(&dur).map(|(s, d)| s + d).collect();
    let desired = metrics
        .get("desired_period")
        .and_then(|v| v.as_f64())
        .unwrap_or(f64::NAN);

    let t_end = t.iter().copied().fold(0.0, f64::max);
    let phase = XyChart::new("time (s)", "Δs (rad)")
        .x_range(0.0, t_end)
        .caption("Phase deviation Δs (G12)")
        .series(Series::line("Δs", points(&t, &ds)).width(1))
        .hline(0.0, "");
    let mut per = XyChart::new("time (s)", "period (s)")
        .caption("Reference period")
        .x_range(0.0, t_end)
        .series(Series::line("2π/Ω (instantaneous)", points(&t, &inst)).color(style::color(0)))
        .series(
            Series::points(
                "measured cycle duration (at cycle end)",
                points(&ends, &dur),
                Marker::Circle,
            )
            .color(style::color(1))
            .size(5),
        );
    if desired.is_finite() {
        per = per.hline(
            desired,
            &format!("desired period T_d = {} s", style::tick(desired)),
        );
        if let Some(r) = per.refs.last_mut() {
            r.color = style::color(2);
        }
    }
    Ok(Figure::new(&format!(
        "Gait: phase deviation and reference period ({name})"
    ))
    .panel(phase)
    .panel(per))
}
