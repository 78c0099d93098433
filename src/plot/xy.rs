//! The generic x–y chart: several series (lines in solid, dashed, dash-dot or dotted; markers; or
//! both), axis labels with units, optional horizontal and vertical reference lines, and a legend
//! drawn beside the plot so it never hides data.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::dash::PatternPath;
use super::data::decimate;
pub use super::marker::{marker, Marker, MarkerElement};
pub use super::series::{Mark, Series};
use super::style::{self, Dash, FONT};

/// A reference line across the plot.
#[derive(Debug, Clone)]
pub struct RefLine {
    /// Position in data units (y for horizontal, x for vertical).
    pub value: f64,
    /// Legend entry; empty for none.
    pub label: String,
    /// Vertical (x = value) instead of horizontal (y = value).
    pub vertical: bool,
    /// Pattern.
    pub dash: Dash,
    /// Colour.
    pub color: RGBColor,
}

/// A shaded band between a lower and an upper curve (a spread over seeds, a confidence band),
/// drawn under the data series and lines.
#[derive(Debug, Clone)]
pub struct Band {
    /// (x, lower, upper) in data units, in increasing x; non-finite rows are dropped.
    pub points: Vec<(f64, f64, f64)>,
    /// Colour (drawn translucent).
    pub color: RGBColor,
}

/// An x–y chart, one panel of a [`super::Figure`].
#[derive(Debug, Clone, Default)]
pub struct XyChart {
    /// Panel caption above the plot.
    pub caption: Option<String>,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// Data series, drawn in order.
    pub series: Vec<Series>,
    /// Reference lines, drawn under the data.
    pub refs: Vec<RefLine>,
    /// Shaded bands, drawn under the reference lines and the data.
    pub bands: Vec<Band>,
    /// Fixed x range (else from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (else from the data and reference lines, padded).
    pub y_range: Option<(f64, f64)>,
    /// Logarithmic y axis (positive values only).
    pub y_log: bool,
    /// Logarithmic x axis (positive values only).
    pub x_log: bool,
}

impl XyChart {
    /// An empty chart with axis labels (include the unit, e.g. "time (s)").
    pub fn new(x_label: &str, y_label: &str) -> Self {
        XyChart {
            x_label: x_label.to_string(),
            y_label: y_label.to_string(),
            ..XyChart::default()
        }
    }

    /// Set the panel caption.
    pub fn caption(mut self, c: &str) -> Self {
        self.caption = Some(c.to_string());
        self
    }

    /// Add a series.
    pub fn series(mut self, s: Series) -> Self {
        self.series.push(s);
        self
    }

    /// Add a shaded band between the lower and upper values at each x ([`Band`]).
    pub fn band(mut self, points: Vec<(f64, f64, f64)>, color: RGBColor) -> Self {
        self.bands.push(Band { points, color });
        self
    }

    /// Add a horizontal reference line y = `value`, dashed grey.
    pub fn hline(mut self, value: f64, label: &str) -> Self {
        self.refs.push(RefLine {
            value,
            label: label.to_string(),
            vertical: false,
            dash: Dash::Dashed,
            color: style::REFERENCE_GREY,
        });
        self
    }

    /// Add a vertical reference line x = `value`, dotted grey.
    pub fn vline(mut self, value: f64, label: &str) -> Self {
        self.refs.push(RefLine {
            value,
            label: label.to_string(),
            vertical: true,
            dash: Dash::Dotted,
            color: style::REFERENCE_GREY,
        });
        self
    }

    /// Fix the x range.
    pub fn x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fix the y range.
    pub fn y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Use a logarithmic y axis.
    pub fn y_log(mut self) -> Self {
        self.y_log = true;
        self
    }

    /// Use a logarithmic x axis.
    pub fn x_log(mut self) -> Self {
        self.x_log = true;
        self
    }

    /// Are there any data points to draw?
    pub fn has_data(&self) -> bool {
        self.series
            .iter()
            .any(|s| s.points.iter().any(|p| p.0.is_finite() && p.1.is_finite()))
    }

    fn ty(&self, y: f64) -> f64 {
        log_or(self.y_log, y)
    }

    fn tx(&self, x: f64) -> f64 {
        log_or(self.x_log, x)
    }

    /// Data series in plot coordinates (log applied, non-finite dropped, dense lines decimated).
    fn plot_points(&self, s: &Series) -> Vec<(f64, f64)> {
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|&(x, y)| (self.tx(x), self.ty(y)))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect();
        match s.mark {
            Mark::Line(_) => decimate(&pts, 1500),
            _ => pts,
        }
    }

    /// A band's outline in plot coordinates: the upper curve forward, the lower one back.
    fn band_outline(&self, b: &Band) -> Vec<(f64, f64)> {
        let rows: Vec<(f64, f64, f64)> = b
            .points
            .iter()
            .map(|&(x, lo, hi)| (self.tx(x), self.ty(lo), self.ty(hi)))
            .filter(|p| p.0.is_finite() && p.1.is_finite() && p.2.is_finite())
            .collect();
        let upper = rows.iter().map(|p| (p.0, p.2));
        let lower = rows.iter().rev().map(|p| (p.0, p.1));
        upper.chain(lower).collect()
    }

    fn ranges(&self, data: &[Vec<(f64, f64)>]) -> ((f64, f64), (f64, f64)) {
        let span = |vals: &mut dyn Iterator<Item = f64>| {
            vals.filter(|v| v.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                    (a.min(v), b.max(v))
                })
        };
        let pad = |(lo, hi): (f64, f64), frac: f64| {
            if !lo.is_finite() {
                (0.0, 1.0)
            } else if hi - lo <= 1e-12 * lo.abs().max(1.0) {
                let d = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
                (lo - d, hi + d)
            } else {
                let d = frac * (hi - lo);
                (lo - d, hi + d)
            }
        };
        let x = self
            .x_range
            .map(|(a, b)| (self.tx(a), self.tx(b)))
            .unwrap_or_else(|| {
                let mut it = data.iter().flatten().map(|p| p.0).chain(
                    self.refs
                        .iter()
                        .filter(|r| r.vertical)
                        .map(|r| self.tx(r.value)),
                );
                let (lo, hi) = span(&mut it);
                let markers = self.series.iter().any(|s| !matches!(s.mark, Mark::Line(_)));
                pad((lo, hi), if markers { 0.03 } else { 0.0 })
            });
        let y = match self.y_range {
            Some((lo, hi)) => (self.ty(lo), self.ty(hi)),
            None => {
                let mut it = data.iter().flatten().map(|p| p.1).chain(
                    self.refs
                        .iter()
                        .filter(|r| !r.vertical)
                        .map(|r| self.ty(r.value)),
                );
                pad(span(&mut it), 0.06)
            }
        };
        (x, y)
    }

    /// Legend entries: (label, colour, mark, width).
    fn legend_entries(&self) -> Vec<(String, RGBColor, Mark, u32)> {
        let mut v: Vec<_> = self
            .series
            .iter()
            .filter(|s| !s.name.is_empty())
            .map(|s| (s.name.clone(), s.color, s.mark, s.width))
            .collect();
        v.extend(
            self.refs
                .iter()
                .filter(|r| !r.label.is_empty())
                .map(|r| (r.label.clone(), r.color, Mark::Line(r.dash), 1)),
        );
        v
    }

    /// Width (px) the legend needs beside the plot in `area` (0 without entries).
    pub fn legend_width<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> u32 {
        let font = TextStyle::from((FONT, style::LEGEND_SIZE).into_font());
        let (w, _) = area.dim_in_pixel();
        self.legend_entries()
            .iter()
            .map(|e| {
                area.estimate_text_size(&e.0, &font)
                    .map_or(8 * e.0.len() as u32, |s| s.0)
            })
            .max()
            .map_or(0, |t| (t + 70).min(w / 3))
    }

    /// Draw into `area` with a legend as wide as it needs.
    pub fn draw<DB: DrawingBackend>(&self, area: &DrawingArea<DB, Shift>) -> anyhow::Result<()> {
        self.draw_with_legend(area, self.legend_width(area))
    }

    /// Draw into `area`, keeping `legend_w` px on the right for the legend (so that panels stacked
    /// in a figure share their x axis extent).
    pub fn draw_with_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        legend_w: u32,
    ) -> anyhow::Result<()> {
        let entries = self.legend_entries();
        let legend_font = TextStyle::from((FONT, style::LEGEND_SIZE).into_font());
        let (w, _) = area.dim_in_pixel();
        let (plot_area, legend_area) = area.split_horizontally(w - legend_w.min(w / 2));

        let data: Vec<Vec<(f64, f64)>> = self.series.iter().map(|s| self.plot_points(s)).collect();
        let bands: Vec<Vec<(f64, f64)>> = self.bands.iter().map(|b| self.band_outline(b)).collect();
        let extent: Vec<Vec<(f64, f64)>> = data.iter().chain(&bands).cloned().collect();
        let ((x0, x1), (y0, y1)) = self.ranges(&extent);

        let mut builder = ChartBuilder::on(&plot_area);
        builder
            .margin_top(8)
            .margin_left(8)
            .margin_right(16)
            .margin_bottom(4)
            .x_label_area_size(48)
            .y_label_area_size(84);
        if let Some(c) = &self.caption {
            // A caption wider than its panel is set smaller rather than clipped.
            let (pw, _) = plot_area.dim_in_pixel();
            let fits = |size: u32| {
                plot_area
                    .estimate_text_size(c, &TextStyle::from((FONT, size).into_font()))
                    .map_or(true, |s| s.0 + 16 <= pw)
            };
            let size = (12..=style::CAPTION_SIZE)
                .rev()
                .find(|&s| fits(s))
                .unwrap_or(12);
            builder.caption(c, (FONT, size).into_font());
        }
        let mut chart = builder.build_cartesian_2d(x0..x1, y0..y1).map_err(err)?;
        let log = self.y_log;
        let (xs, ys) = ((x1 - x0).abs(), (y1 - y0).abs());
        let xlog = self.x_log;
        let xfmt = move |v: &f64| {
            if xlog {
                style::log_tick(*v)
            } else {
                style::tick(style::snap(*v, xs))
            }
        };
        let yfmt = move |v: &f64| {
            if log {
                style::log_tick(*v)
            } else {
                style::tick(style::snap(*v, ys))
            }
        };
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style((FONT, style::LABEL_SIZE).into_font())
            .label_style((FONT, style::TICK_SIZE).into_font())
            .x_label_formatter(&xfmt)
            .y_label_formatter(&yfmt)
            .x_labels(10)
            .y_labels(8)
            .bold_line_style(RGBColor(215, 215, 215))
            .light_line_style(RGBColor(242, 242, 242))
            .draw()
            .map_err(err)?;

        for (b, outline) in self.bands.iter().zip(&bands) {
            if outline.len() >= 3 {
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        outline.clone(),
                        b.color.mix(0.18).filled(),
                    )))
                    .map_err(err)?;
            }
        }
        for r in &self.refs {
            let pts = if r.vertical {
                let v = self.tx(r.value);
                vec![(v, y0), (v, y1)]
            } else {
                let v = self.ty(r.value);
                vec![(x0, v), (x1, v)]
            };
            chart
                .draw_series(std::iter::once(PatternPath::new(
                    pts,
                    r.dash,
                    r.color.stroke_width(1),
                )))
                .map_err(err)?;
        }
        for (s, pts) in self.series.iter().zip(&data) {
            let line = match s.mark {
                Mark::Line(d) | Mark::LinePoints(d, _) => Some(d),
                Mark::Points(_) => None,
            };
            if let Some(d) = line {
                chart
                    .draw_series(std::iter::once(PatternPath::new(
                        pts.clone(),
                        d,
                        s.color.stroke_width(s.width),
                    )))
                    .map_err(err)?;
            }
            if let Mark::Points(m) | Mark::LinePoints(_, m) = s.mark {
                let (c, r) = (s.color, s.size as i32);
                chart
                    .draw_series(pts.iter().map(|&p| marker(p, m, r, c)))
                    .map_err(err)?;
            }
        }

        if !entries.is_empty() {
            let top = if self.caption.is_some() { 44 } else { 16 };
            let style = legend_font
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            for (i, (label, color, mark, width)) in entries.iter().enumerate() {
                let y = top + 26 * i as i32;
                let (x, len) = (6, 40);
                let line = match mark {
                    Mark::Line(d) | Mark::LinePoints(d, _) => Some(*d),
                    Mark::Points(_) => None,
                };
                if let Some(d) = line {
                    legend_area
                        .draw(&PatternPath::new(
                            vec![(x, y), (x + len, y)],
                            d,
                            color.stroke_width(*width),
                        ))
                        .map_err(err)?;
                }
                if let Mark::Points(m) | Mark::LinePoints(_, m) = mark {
                    legend_area
                        .draw(&marker((x + len / 2, y), *m, 4, *color))
                        .map_err(err)?;
                }
                legend_area
                    .draw_text(label, &style, (x + len + 10, y))
                    .map_err(err)?;
            }
        }
        Ok(())
    }
}

/// log10 of `v` if `log` (NaN for v ≤ 0), else `v`.
fn log_or(log: bool, v: f64) -> f64 {
    if !log {
        v
    } else if v > 0.0 {
        v.log10()
    } else {
        f64::NAN
    }
}

/// Turn a drawing error (generic over the backend) into an `anyhow` error.
pub fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow::anyhow!("drawing failed: {e}")
}
