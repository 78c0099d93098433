//! Point markers of the charts: the shapes ([`Marker`]) and the plotters element that draws one
//! ([`MarkerElement`], made by [`marker`]).

use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;

/// Marker shapes for point series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// Filled circle.
    Circle,
    /// Filled square.
    Square,
    /// Filled triangle.
    Triangle,
    /// Open circle (for large point clouds).
    Ring,
    /// Diagonal cross.
    Cross,
}

/// A marker element at `p`.
pub fn marker<C>(p: C, m: Marker, r: i32, color: RGBColor) -> MarkerElement<C> {
    MarkerElement {
        pos: p,
        marker: m,
        radius: r,
        color,
    }
}

/// A point marker of a chosen shape.
pub struct MarkerElement<C> {
    pos: C,
    marker: Marker,
    radius: i32,
    color: RGBColor,
}

impl<'a, C> PointCollection<'a, C> for &'a MarkerElement<C> {
    type Point = &'a C;
    type IntoIter = std::iter::Once<&'a C>;
    fn point_iter(self) -> Self::IntoIter {
        std::iter::once(&self.pos)
    }
}

impl<C, DB: DrawingBackend> Drawable<DB> for MarkerElement<C> {
    fn draw<I: Iterator<Item = (i32, i32)>>(
        &self,
        mut pos: I,
        backend: &mut DB,
        _: (u32, u32),
    ) -> Result<(), plotters_backend::DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = pos.next() else {
            return Ok(());
        };
        let r = self.radius;
        let fill = self.color.filled();
        match self.marker {
            Marker::Circle => backend.draw_circle((x, y), r as u32, &fill, true),
            Marker::Ring => {
                backend.draw_circle((x, y), r as u32, &self.color.stroke_width(1), false)
            }
            Marker::Square => backend.draw_rect((x - r, y - r), (x + r, y + r), &fill, true),
            Marker::Triangle => {
                let h = r + 1;
                backend.fill_polygon(vec![(x, y - h), (x - h, y + h), (x + h, y + h)], &fill)
            }
            Marker::Cross => {
                let st = self.color.stroke_width(2);
                backend.draw_line((x - r, y - r), (x + r, y + r), &st)?;
                backend.draw_line((x - r, y + r), (x + r, y - r), &st)
            }
        }
    }
}
