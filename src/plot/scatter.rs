//! Scatter and Pareto charts: a point cloud (e.g. every evaluation of a study in two objectives),
//! its non-dominated front as a step line, and highlighted points.

use super::style::{self, Dash};
use super::xy::{Marker, Series, XyChart};

/// The non-dominated points of `pts` when both coordinates are minimised, sorted by x.
pub fn pareto_front(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in v {
        if front.last().is_none_or(|l| p.1 < l.1) {
            front.push(p);
        }
    }
    front
}

/// The staircase through a front sorted by x (the region it dominates has a step boundary).
pub fn staircase(front: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(2 * front.len());
    for (i, p) in front.iter().enumerate() {
        if i > 0 {
            out.push((p.0, front[i - 1].1));
        }
        out.push(*p);
    }
    out
}

/// A scatter chart builder.
#[derive(Debug, Clone)]
pub struct Scatter {
    chart: XyChart,
    groups: usize,
}

impl Scatter {
    /// An empty scatter chart with axis labels (with units).
    pub fn new(x_label: &str, y_label: &str) -> Self {
        Scatter {
            chart: XyChart::new(x_label, y_label),
            groups: 0,
        }
    }

    /// Set the panel caption.
    pub fn caption(mut self, c: &str) -> Self {
        self.chart = self.chart.caption(c);
        self
    }

    /// Add a group of points, coloured by its order.
    pub fn group(mut self, name: &str, pts: Vec<(f64, f64)>, marker: Marker) -> Self {
        let size = if pts.len() > 200 { 3 } else { 4 };
        self.chart = self.chart.series(
            Series::points(name, pts, marker)
                .color(style::color(self.groups))
                .size(size),
        );
        self.groups += 1;
        self
    }

    /// Add a Pareto front drawn as a staircase with markers on its points.
    pub fn front(mut self, name: &str, front: &[(f64, f64)]) -> Self {
        let c = style::color(self.groups);
        self.groups += 1;
        self.chart = self
            .chart
            .series(
                Series::line("", staircase(front))
                    .color(c)
                    .dash(Dash::Solid)
                    .width(2),
            )
            .series(
                Series::points(name, front.to_vec(), Marker::Circle)
                    .color(c)
                    .size(5),
            );
        self
    }

    /// Highlight one point (e.g. a chosen compromise) in black.
    pub fn highlight(mut self, name: &str, p: (f64, f64)) -> Self {
        self.chart = self.chart.series(
            Series::points(name, vec![p], Marker::Square)
                .color(style::color(6))
                .size(6),
        );
        self
    }

    /// Use a logarithmic y axis.
    pub fn y_log(mut self) -> Self {
        self.chart = self.chart.y_log();
        self
    }

    /// The finished chart.
    pub fn build(self) -> XyChart {
        self.chart
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_of_a_cloud() {
        let pts = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 1.0),
            (2.5, 3.0),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&pts), vec![(1.0, 5.0), (2.0, 3.0), (4.0, 1.0)]);
        assert_eq!(
            staircase(&[(1.0, 5.0), (2.0, 3.0)]),
            vec![(1.0, 5.0), (2.0, 5.0), (2.0, 3.0)]
        );
    }
}
