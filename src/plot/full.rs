//! The figure of a full-system run (issue 7), drawn from `full_timeseries.parquet`: joint angles
//! of both legs, the pelvis height the body-weight support follows, the vertical force error and
//! the plate-2 excursion, stacked on one time axis.

use std::path::{Path, PathBuf};

use super::data::{points, Frame};
use super::gait::run_name;
use super::style::{self, role};
use super::xy::{Series, XyChart};
use super::Figure;

/// Is `dir` a full-system run folder?
pub fn is_full_run(dir: &Path) -> bool {
    dir.join("full_timeseries.parquet").is_file()
}

/// Draw the stacked figure of the run in `dir` into `out`.
pub fn draw(dir: &Path, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let ts = Frame::read(&dir.join("full_timeseries.parquet"))?;
    stacked(&ts, &run_name(dir))?.save(out, "full_stacked")
}

/// Joint angles, pelvis height, force error and plate-2 excursion over time.
pub fn stacked(ts: &Frame, name: &str) -> anyhow::Result<Figure> {
    let t = ts.f64("t")?;
    let deg = |c: &str| -> anyhow::Result<Vec<f64>> {
        Ok(ts.f64(c)?.into_iter().map(f64::to_degrees).collect())
    };
    let joints = XyChart::new("time (s)", "joint angle (deg)")
        .caption("Joint angles (leg A solid, leg B half a cycle later dashed)")
        .series(Series::line("hip A", points(&t, &deg("q_hip")?)).color(style::color(0)))
        .series(Series::line("knee A", points(&t, &deg("q_knee")?)).color(style::color(1)))
        .series(
            Series::line("hip B", points(&t, &deg("q_hip_b")?))
                .color(style::color(0))
                .dash(role::DESIRED),
        )
        .series(
            Series::line("knee B", points(&t, &deg("q_knee_b")?))
                .color(style::color(1))
                .dash(role::DESIRED),
        );
    let cm: Vec<f64> = ts.f64("z_p")?.into_iter().map(|v| v * 100.0).collect();
    let pelvis = XyChart::new("time (s)", "pelvis height z_p (cm)")
        .caption("Pelvis height (the patient motion of the BWS)")
        .series(Series::line("z_p", points(&t, &cm)).color(style::color(2)));
    let force = XyChart::new("time (s)", "force error (N)")
        .caption("Vertical force error F_r cos θ − F_d")
        .series(
            Series::line("force error", points(&t, &ts.f64("force_error")?)).color(style::color(3)),
        )
        .hline(2.5, "±2.5 N")
        .hline(-2.5, "");
    let mm: Vec<f64> = ts
        .f64("plate2_excursion")?
        .into_iter()
        .map(|v| v * 1e3)
        .collect();
    let plate = XyChart::new("time (s)", "plate-2 excursion (mm)")
        .caption("Plate-2 position x_r − x_r(end of pretension)")
        .series(Series::line("x_r excursion", points(&t, &mm)).color(style::color(4)));
    Ok(Figure::new(&format!(
        "Full system: adapted gait driving the body-weight support ({name})"
    ))
    .panel(joints)
    .panel(pelvis)
    .panel(force)
    .panel(plate))
}
