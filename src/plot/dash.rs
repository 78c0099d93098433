//! A polyline stroked with an on/off pattern in pixels (solid, dashed, dash-dot, dotted).
//!
//! plotters 0.3.7 has `DashedLineSeries` (one dash length, one gap) but no dash-dot; this element
//! generalises its algorithm to any pattern and keeps the pattern's phase along the whole path, so
//! densely sampled data (many points per pixel) still shows its dashes.

use plotters::element::{Drawable, PointCollection};
use plotters::prelude::{DrawingBackend, ShapeStyle};
use plotters_backend::{BackendCoord, DrawingErrorKind};

use super::style::Dash;

/// A path drawn with a dash pattern.
pub struct PatternPath<Coord> {
    points: Vec<Coord>,
    pattern: &'static [f32],
    style: ShapeStyle,
}

impl<Coord> PatternPath<Coord> {
    /// A path through `points` stroked as `dash` with `style`.
    pub fn new(points: Vec<Coord>, dash: Dash, style: ShapeStyle) -> Self {
        PatternPath {
            points,
            pattern: dash.pattern(),
            style,
        }
    }
}

impl<'a, Coord> PointCollection<'a, Coord> for &'a PatternPath<Coord> {
    type Point = &'a Coord;
    type IntoIter = &'a [Coord];
    fn point_iter(self) -> &'a [Coord] {
        &self.points
    }
}

impl<Coord, DB: DrawingBackend> Drawable<DB> for PatternPath<Coord> {
    fn draw<I: Iterator<Item = BackendCoord>>(
        &self,
        points: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        if self.pattern.is_empty() {
            return backend.draw_path(points, &self.style);
        }
        for run in split_pattern(points.map(|(x, y)| (x as f32, y as f32)), self.pattern) {
            backend.draw_path(run, &self.style)?;
        }
        Ok(())
    }
}

/// Cut a polyline into the "on" pieces of `pattern` (lengths in the points' unit).
pub fn split_pattern(
    points: impl IntoIterator<Item = (f32, f32)>,
    pattern: &[f32],
) -> Vec<Vec<BackendCoord>> {
    let to_i = |p: (f32, f32)| (p.0.round() as i32, p.1.round() as i32);
    let mut points = points.into_iter();
    let mut runs = Vec::new();
    let Some(mut start) = points.next() else {
        return runs;
    };
    let mut idx = 0;
    let mut left = pattern[0];
    let mut current = vec![to_i(start)];
    for end in points {
        loop {
            let (dx, dy) = (end.0 - start.0, end.1 - start.1);
            let d = dx.hypot(dy);
            if d <= left {
                left -= d;
                start = end;
                if idx % 2 == 0 {
                    current.push(to_i(start));
                }
                break;
            }
            let t = left / d;
            start = (start.0 + dx * t, start.1 + dy * t);
            if idx % 2 == 0 {
                current.push(to_i(start));
                runs.push(std::mem::take(&mut current));
            } else {
                current = vec![to_i(start)];
            }
            idx = (idx + 1) % pattern.len();
            left = pattern[idx];
        }
    }
    if idx % 2 == 0 && current.len() > 1 {
        runs.push(current);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::split_pattern;

    #[test]
    fn dashes_follow_the_pattern_across_points() {
        // A 30 px horizontal line in 1 px steps, pattern 5 on / 5 off: three dashes.
        let pts = (0..=30).map(|x| (x as f32, 0.0));
        let runs = split_pattern(pts, &[5.0, 5.0]);
        assert_eq!(runs.len(), 3);
        assert_eq!(runs[0].first(), Some(&(0, 0)));
        assert_eq!(runs[0].last(), Some(&(5, 0)));
        assert_eq!(runs[1].first(), Some(&(10, 0)));
        assert_eq!(runs[2].last(), Some(&(25, 0)));
    }

    #[test]
    fn dash_dot_has_long_and_short_pieces() {
        let pts = [(0.0, 0.0), (50.0, 0.0)];
        let runs = split_pattern(pts, &[12.0, 5.0, 3.0, 5.0]);
        let lengths: Vec<i32> = runs.iter().map(|r| r.last().unwrap().0 - r[0].0).collect();
        assert_eq!(&lengths[..3], &[12, 3, 12]);
    }
}
