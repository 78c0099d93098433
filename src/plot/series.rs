//! One data series of an x–y chart ([`Series`]): its points, legend entry, colour and how it
//! is drawn ([`Mark`]: a line of a dash pattern, markers, or both), built in a chain from
//! [`Series::line`] or [`Series::points`].

use plotters::prelude::*;

use super::marker::Marker;
use super::style::{self, Dash};

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// A line only.
    Line(Dash),
    /// Markers only.
    Points(Marker),
    /// A line through markers.
    LinePoints(Dash, Marker),
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend entry; empty for none.
    pub name: String,
    /// (x, y) in data units; non-finite pairs are dropped when drawn.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Line and marker style.
    pub mark: Mark,
    /// Stroke width (px).
    pub width: u32,
    /// Marker radius (px).
    pub size: u32,
}

impl Series {
    /// A solid line in the first palette colour.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Self {
        Series {
            name: name.to_string(),
            points,
            color: style::color(0),
            mark: Mark::Line(Dash::Solid),
            width: style::LINE_WIDTH,
            size: 4,
        }
    }

    /// Markers only.
    pub fn points(name: &str, points: Vec<(f64, f64)>, marker: Marker) -> Self {
        Series {
            mark: Mark::Points(marker),
            ..Series::line(name, points)
        }
    }

    /// Set the colour.
    pub fn color(mut self, c: RGBColor) -> Self {
        self.color = c;
        self
    }

    /// Set the line pattern (keeps markers if any).
    pub fn dash(mut self, d: Dash) -> Self {
        self.mark = match self.mark {
            Mark::Line(_) => Mark::Line(d),
            Mark::Points(m) | Mark::LinePoints(_, m) => Mark::LinePoints(d, m),
        };
        self
    }

    /// Add markers to a line.
    pub fn marker(mut self, m: Marker) -> Self {
        self.mark = match self.mark {
            Mark::Line(d) | Mark::LinePoints(d, _) => Mark::LinePoints(d, m),
            Mark::Points(_) => Mark::Points(m),
        };
        self
    }

    /// Set the stroke width.
    pub fn width(mut self, w: u32) -> Self {
        self.width = w;
        self
    }

    /// Set the marker radius.
    pub fn size(mut self, s: u32) -> Self {
        self.size = s;
        self
    }
}
