//! A heatmap over two discrete axes (e.g. two grid parameters of a study) with a colour bar, missing
//! cells in grey and an optional outlined cell (the best point).

use plotters::coord::ranged1d::SegmentValue;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::style::{self, FONT};
use super::xy::err;

/// Viridis, sampled at nine points (matplotlib's values), interpolated linearly.
const VIRIDIS: [(u8, u8, u8); 9] = [
    (68, 1, 84),
    (71, 44, 122),
    (59, 81, 139),
    (44, 113, 142),
    (33, 144, 141),
    (39, 173, 129),
    (92, 200, 99),
    (170, 220, 50),
    (253, 231, 37),
];

/// The viridis colour at `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (VIRIDIS.len() - 1) as f64;
    let i = (x.floor() as usize).min(VIRIDIS.len() - 2);
    let f = x - i as f64;
    let lerp = |a: u8, b: u8| (a as f64 + f * (b as f64 - a as f64)).round() as u8;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    RGBColor(lerp(a.0, b.0), lerp(a.1, b.1), lerp(a.2, b.2))
}

/// A heatmap panel.
#[derive(Debug, Clone, Default)]
pub struct Heatmap {
    /// Panel caption.
    pub caption: Option<String>,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Colour-bar label with unit.
    pub z_label: String,
    /// Values along x (one per column).
    pub xs: Vec<f64>,
    /// Values along y (one per row).
    pub ys: Vec<f64>,
    /// `z[iy][ix]`; NaN = no evaluation.
    pub z: Vec<Vec<f64>>,
    /// Cell to outline, (ix, iy).
    pub best: Option<(usize, usize)>,
    /// Colour on a log scale (positive values only).
    pub log_z: bool,
}

impl Heatmap {
    /// Colour range (in colour-scale units: log10 if `log_z`).
    fn z_range(&self) -> (f64, f64) {
        let (lo, hi) = self
            .z
            .iter()
            .flatten()
            .map(|&v| self.tz(v))
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
        if !lo.is_finite() {
            (0.0, 1.0)
        } else if hi - lo < 1e-12 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        }
    }

    fn tz(&self, v: f64) -> f64 {
        if self.log_z {
            if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        } else {
            v
        }
    }

    /// Draw into `area`.
    pub fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        let (w, _) = area.dim_in_pixel();
        let (main, bar) = area.split_horizontally(w.saturating_sub(140));
        let (nx, ny) = (self.xs.len().max(1) as i32, self.ys.len().max(1) as i32);
        let (z0, z1) = self.z_range();

        let mut b = ChartBuilder::on(&main);
        b.margin(10).x_label_area_size(48).y_label_area_size(84);
        if let Some(c) = &self.caption {
            b.caption(c, (FONT, style::CAPTION_SIZE).into_font());
        }
        let mut chart = b
            .build_cartesian_2d((0..nx - 1).into_segmented(), (0..ny - 1).into_segmented())
            .map_err(err)?;
        let fmt = |vals: &[f64], v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => vals
                .get(*i as usize)
                .map_or(String::new(), |x| style::tick(*x)),
            SegmentValue::Last => String::new(),
        };
        let xf = |v: &SegmentValue<i32>| fmt(&self.xs, v);
        let yf = |v: &SegmentValue<i32>| fmt(&self.ys, v);
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style((FONT, style::LABEL_SIZE).into_font())
            .label_style((FONT, style::TICK_SIZE).into_font())
            .x_label_formatter(&xf)
            .y_label_formatter(&yf)
            .x_labels(nx.min(12) as usize)
            .y_labels(ny.min(12) as usize)
            .draw()
            .map_err(err)?;
        let edge = |i: i32, n: i32| {
            if i + 1 >= n {
                SegmentValue::Last
            } else {
                SegmentValue::Exact(i + 1)
            }
        };
        for iy in 0..ny {
            for ix in 0..nx {
                let v = self
                    .z
                    .get(iy as usize)
                    .and_then(|r| r.get(ix as usize))
                    .copied()
                    .map_or(f64::NAN, |v| self.tz(v));
                let c = if v.is_finite() {
                    viridis((v - z0) / (z1 - z0))
                } else {
                    RGBColor(200, 200, 200)
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (SegmentValue::Exact(ix), SegmentValue::Exact(iy)),
                            (edge(ix, nx), edge(iy, ny)),
                        ],
                        c.filled(),
                    )))
                    .map_err(err)?;
            }
        }
        if let Some((bx, by)) = self.best {
            let (bx, by) = (bx as i32, by as i32);
            // A closed path, not a rectangle: the SVG backend ignores a rectangle's stroke width.
            let (x0, x1) = (SegmentValue::Exact(bx), edge(bx, nx));
            let (y0, y1) = (SegmentValue::Exact(by), edge(by, ny));
            let ring = vec![
                (x0.clone(), y0.clone()),
                (x1.clone(), y0.clone()),
                (x1, y1.clone()),
                (x0.clone(), y1),
                (x0, y0),
            ];
            for (color, width) in [(WHITE, 5), (RED, 3)] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        ring.clone(),
                        color.stroke_width(width),
                    )))
                    .map_err(err)?;
            }
        }

        // Colour bar: a thin chart whose y axis is the colour scale.
        let mut cb = ChartBuilder::on(&bar);
        cb.margin_top(if self.caption.is_some() { 44 } else { 16 })
            .margin_bottom(58)
            .margin_right(4)
            .right_y_label_area_size(80);
        let mut cbar = cb.build_cartesian_2d(0.0..1.0, z0..z1).map_err(err)?;
        let log = self.log_z;
        let zs = (z1 - z0).abs();
        let zf = move |v: &f64| {
            if log {
                style::log_tick(*v)
            } else {
                style::tick(style::snap(*v, zs))
            }
        };
        cbar.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&self.z_label)
            .axis_desc_style((FONT, style::LABEL_SIZE).into_font())
            .label_style((FONT, style::TICK_SIZE).into_font())
            .y_label_formatter(&zf)
            .y_labels(6)
            .draw()
            .map_err(err)?;
        let steps = 100;
        cbar.draw_series((0..steps).map(|i| {
            let a = z0 + (z1 - z0) * i as f64 / steps as f64;
            let b = z0 + (z1 - z0) * (i + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                viridis((i as f64 + 0.5) / steps as f64).filled(),
            )
        }))
        .map_err(err)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::viridis;
    use plotters::style::RGBColor;

    #[test]
    fn viridis_ends() {
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
        assert_eq!(viridis(f64::NAN), RGBColor(68, 1, 84));
    }
}
