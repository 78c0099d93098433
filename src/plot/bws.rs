//! The figures of a body-weight-support run (\[B\] Fig. 9–17), drawn from `timeseries.parquet` and
//! `metrics.json` in the run folder:
//!
//! - `bws_force`: vertical force F_r cos θ against the desired F_d (step, squat, walking), and the
//!   force error (for the step, its first half second);
//! - `bws_rope_angle` (walking): rope angle θ with the 0.1° of claim B-4, and the gantry's tracking
//!   error x_p − x;
//! - `bws_plate2`: plate-2 excursion x_r − x_r(end of pretension);
//! - `bws_patient` (squat, walking): the patient motion profile x_p, z_p (\[B\] Fig. 9–10).
//!
//! A folder holding runs of one scenario with and without position control also gets
//! `bws_<scenario>_position_control`: plate-2 excursion and force error of both on one plot.
//! Measured quantities are solid, desired ones dashed.

use std::path::{Path, PathBuf};

use super::data::{points, read_json, Frame};
use super::style::{self, Dash};
use super::xy::{Series, XyChart};
use super::Figure;

/// Is `dir` a BWS run folder?
pub fn is_bws_run(dir: &Path) -> bool {
    dir.join("timeseries.parquet").is_file()
        && read_json(&dir.join("metrics.json"))
            .ok()
            .is_some_and(|m| m.get("position_control").is_some() && m.get("scenario").is_some())
}

/// What the figures need from a run.
struct Run {
    scenario: String,
    position_control: bool,
    /// Start of the analysis window (end of pretension; 0 for the step's excursion), s.
    t_ref: f64,
    t: Vec<f64>,
    frame: Frame,
}

impl Run {
    fn read(dir: &Path) -> anyhow::Result<Self> {
        let m = read_json(&dir.join("metrics.json"))?;
        let scenario = m
            .get("scenario")
            .and_then(|v| v.as_str())
            .unwrap_or("?")
            .to_string();
        let position_control = m
            .get("position_control")
            .and_then(|v| v.as_bool())
            .unwrap_or(true);
        let window = m
            .get("force_window_start")
            .and_then(|v| v.as_f64())
            .unwrap_or(0.0);
        let t_ref = if scenario == "step" { 0.0 } else { window };
        let frame = Frame::read(&dir.join("timeseries.parquet"))?;
        let t = frame.f64("t")?;
        Ok(Run {
            scenario,
            position_control,
            t_ref,
            t,
            frame,
        })
    }

    fn label(&self) -> String {
        format!(
            "{}, position control {}",
            self.scenario,
            if self.position_control { "on" } else { "off" }
        )
    }

    /// F_r cos θ.
    fn vertical_force(&self) -> anyhow::Result<Vec<f64>> {
        let f = self.frame.f64("F_r")?;
        let th = self.frame.f64("theta")?;
        Ok(f.iter().zip(&th).map(|(f, t)| f * t.cos()).collect())
    }

    /// F_r cos θ − F_d.
    fn force_error(&self) -> anyhow::Result<Vec<f64>> {
        let fd = self.frame.f64("F_d")?;
        Ok(self
            .vertical_force()?
            .iter()
            .zip(&fd)
            .map(|(f, d)| f - d)
            .collect())
    }

    /// x_r(t) − x_r(t_ref), in mm.
    fn excursion_mm(&self) -> anyhow::Result<Vec<f64>> {
        let x_r = self.frame.f64("x_r")?;
        let i = self
            .t
            .iter()
            .position(|&t| t >= self.t_ref - 1e-9)
            .unwrap_or(0);
        let x0 = x_r.get(i).copied().unwrap_or(0.0);
        Ok(x_r.iter().map(|x| (x - x0) * 1e3).collect())
    }

    /// Points of `y` from `t0` on.
    fn after(&self, y: &[f64], t0: f64) -> Vec<(f64, f64)> {
        points(&self.t, y)
            .into_iter()
            .filter(|p| p.0 >= t0 - 1e-9)
            .collect()
    }
}

/// Draw every figure of the BWS run in `dir` into `out`; returns the files written.
pub fn draw(dir: &Path, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let run = Run::read(dir)?;
    let mut files = Vec::new();
    files.extend(force(&run)?.save(out, "bws_force")?);
    if run.scenario == "walk" {
        files.extend(rope_angle(&run)?.save(out, "bws_rope_angle")?);
    }
    files.extend(plate2(&run)?.save(out, "bws_plate2")?);
    if run.scenario != "step" {
        files.extend(patient(&run)?.save(out, "bws_patient")?);
    }
    Ok(files)
}

fn force(run: &Run) -> anyhow::Result<Figure> {
    let fv = run.vertical_force()?;
    let fd = run.frame.f64("F_d")?;
    let e = run.force_error()?;
    let main = XyChart::new("time (s)", "vertical force (N)")
        .caption("Vertical force on the patient")
        .series(Series::line("F_r cos θ (measured)", points(&run.t, &fv)).color(style::color(0)))
        .series(
            Series::line("F_d (desired)", points(&run.t, &fd))
                .color(style::color(1))
                .dash(Dash::Dashed),
        );
    let detail = if run.scenario == "step" {
        let t_end = run.t_ref + 0.5;
        XyChart::new("time (s)", "vertical force (N)")
            .caption("Pretension step, first 0.5 s")
            .series(
                Series::line(
                    "F_r cos θ (measured)",
                    points(&run.t, &fv)
                        .into_iter()
                        .filter(|p| p.0 <= t_end)
                        .collect(),
                )
                .color(style::color(0)),
            )
            .series(
                Series::line(
                    "F_d (desired)",
                    points(&run.t, &fd)
                        .into_iter()
                        .filter(|p| p.0 <= t_end)
                        .collect(),
                )
                .color(style::color(1))
                .dash(Dash::Dashed),
            )
            .x_range(0.0, t_end)
    } else {
        XyChart::new("time (s)", "force error (N)")
            .caption(&format!(
                "Force error F_r cos θ − F_d after pretension (t ≥ {} s)",
                style::tick(run.t_ref)
            ))
            .series(Series::line("F_r cos θ − F_d", run.after(&e, run.t_ref)).width(1))
            .hline(2.5, "±2.5 N (claim B-5)")
            .hline(-2.5, "")
    };
    Ok(
        Figure::new(&format!("BWS: vertical force ({})", run.label()))
            .panel(main)
            .panel(detail),
    )
}

fn rope_angle(run: &Run) -> anyhow::Result<Figure> {
    let th: Vec<f64> = run
        .frame
        .f64("theta")?
        .into_iter()
        .map(f64::to_degrees)
        .collect();
    let x_p = run.frame.f64("x_p")?;
    let x = run.frame.f64("x")?;
    let err: Vec<f64> = x_p.iter().zip(&x).map(|(a, b)| (a - b) * 1e3).collect();
    let angle = XyChart::new("time (s)", "rope angle θ (deg)")
        .caption("Rope angle during walking")
        .series(Series::line("θ", points(&run.t, &th)).width(1))
        .hline(0.1, "±0.1° (claim B-4)")
        .hline(-0.1, "");
    let track = XyChart::new("time (s)", "x_p − x (mm)")
        .caption("Gantry tracking error (patient minus trolley position)")
        .series(
            Series::line("x_p − x", points(&run.t, &err))
                .color(style::color(2))
                .width(1),
        )
        .hline(0.0, "");
    Ok(Figure::new(&format!("BWS: rope angle ({})", run.label()))
        .panel(angle)
        .panel(track))
}

fn plate2(run: &Run) -> anyhow::Result<Figure> {
    let ex = run.excursion_mm()?;
    let mut chart = XyChart::new("time (s)", "plate-2 excursion (mm)")
        .caption(&format!(
            "Plate-2 position x_r − x_r(t = {} s)",
            style::tick(run.t_ref)
        ))
        .series(Series::line("x_r excursion", run.after(&ex, run.t_ref)));
    if run.scenario == "squat" {
        chart = chart.hline(70.0, "±70 mm (claim B-3)").hline(-70.0, "");
    }
    Ok(Figure::new(&format!("BWS: plate-2 position ({})", run.label())).panel(chart))
}

fn patient(run: &Run) -> anyhow::Result<Figure> {
    let x_p = run.frame.f64("x_p")?;
    let z_p = run.frame.f64("z_p")?;
    let fig = Figure::new(&format!("BWS: patient motion profile ({})", run.scenario))
        .panel(
            XyChart::new("time (s)", "x_p (m)")
                .caption("Horizontal patient position (walking direction)")
                .series(Series::line("x_p", points(&run.t, &x_p))),
        )
        .panel(
            XyChart::new("time (s)", "z_p (m)")
                .caption("Vertical patient position")
                .series(Series::line("z_p", points(&run.t, &z_p)).color(style::color(1))),
        );
    Ok(fig)
}

/// For every scenario run both with and without position control among the run folders `dirs`,
/// draw `bws_<scenario>_position_control` into `out`; returns the files written.
pub fn draw_comparisons(dirs: &[PathBuf], out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut runs = Vec::new();
    for d in dirs.iter().filter(|d| is_bws_run(d)) {
        runs.push(Run::read(d)?);
    }
    let mut files = Vec::new();
    let mut scenarios: Vec<&str> = runs.iter().map(|r| r.scenario.as_str()).collect();
    scenarios.sort();
    scenarios.dedup();
    for sc in scenarios {
        let on = runs.iter().find(|r| r.scenario == sc && r.position_control);
        let off = runs
            .iter()
            .find(|r| r.scenario == sc && !r.position_control);
        let (Some(on), Some(off)) = (on, off) else {
            continue;
        };
        let mut ex = XyChart::new("time (s)", "plate-2 excursion (mm)").caption(&format!(
            "Plate-2 position x_r − x_r(t = {} s)",
            style::tick(on.t_ref)
        ));
        let mut fe = XyChart::new("time (s)", "force error (N)").caption(&format!(
            "Force error F_r cos θ − F_d (t ≥ {} s)",
            style::tick(on.t_ref)
        ));
        for (i, (r, name, dash)) in [
            (on, "with position control", Dash::Solid),
            (off, "without (winch braked)", Dash::Dashed),
        ]
        .into_iter()
        .enumerate()
        {
            ex = ex.series(
                Series::line(name, r.after(&r.excursion_mm()?, r.t_ref))
                    .color(style::color(i))
                    .dash(dash),
            );
            fe = fe.series(
                Series::line(name, r.after(&r.force_error()?, r.t_ref))
                    .color(style::color(i))
                    .dash(dash)
                    .width(1),
            );
        }
        if sc == "squat" {
            ex = ex.hline(70.0, "±70 mm (claim B-3)").hline(-70.0, "");
            ex = ex.hline(-250.0, "−250 mm (claim B-2)");
            if let Some(r) = ex.refs.last_mut() {
                r.dash = Dash::Dotted;
                r.color = style::color(1);
            }
        }
        let fig = Figure::new(&format!(
            "BWS {sc}: with and without plate-2 position control"
        ))
        .panel(ex)
        .panel(fe);
        files.extend(fig.save(out, &format!("bws_{sc}_position_control"))?);
    }
    Ok(files)
}
