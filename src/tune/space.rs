//! The parameter space: each parameter is a dotted configuration key with bounds, a linear or
//! logarithmic scale, a real or integer kind and, for grid studies, its grid points.
//!
//! Solvers work in the unit cube [0, 1]^d; [`Space::to_values`] maps a unit point to
//! configuration values (clamping to the bounds, so no solver ever evaluates outside them, and
//! rounding integers).
//!
//! [`Space::at_bounds`] says which parameters of a point lie at a bound of the searched range
//! (within [`BOUND_MARGIN`] of it): the box is then likely too small there.

use serde::Deserialize;

/// Linear or logarithmic scale.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Uniform in the value.
    #[default]
    Linear,
    /// Uniform in log(value); bounds must be positive.
    Log,
}

/// Real or integer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// A float.
    #[default]
    Real,
    /// An integer (e.g. `n_win`); values are rounded.
    Integer,
}

/// The share of a parameter's range (on its own scale) within which a value counts as at a
/// bound.
pub const BOUND_MARGIN: f64 = 0.01;

/// Which end of a parameter's searched range a value lies at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// At the lower end.
    Lower,
    /// At the upper end.
    Upper,
}

impl Bound {
    /// `lower` or `upper`, as written in `best.toml` and `summary.json`.
    pub fn as_str(self) -> &'static str {
        match self {
            Bound::Lower => "lower",
            Bound::Upper => "upper",
        }
    }

    /// The advice shown beside the value.
    pub fn advice(self) -> &'static str {
        match self {
            Bound::Lower => "at lower bound: widen the range",
            Bound::Upper => "at upper bound: widen the range",
        }
    }
}

/// One parameter as written in a study file (`[[parameter]]`).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Dotted configuration key, e.g. `gait.waveform.gains.hip.k_s`.
    pub key: String,
    /// Lower bound (inclusive).
    pub lower: f64,
    /// Upper bound (inclusive).
    pub upper: f64,
    /// Scale of the search (default linear).
    #[serde(default)]
    pub scale: Scale,
    /// Real or integer (default real).
    #[serde(default)]
    pub kind: Kind,
    /// Grid: this many points evenly spaced on the scale, bounds included.
    pub points: Option<i64>,
    /// Grid: explicit values (instead of `points`).
    pub values: Option<Vec<f64>>,
    /// Start value for local solvers (default: the middle of the range on its scale).
    pub start: Option<f64>,
}

impl Parameter {
    /// Problems with this parameter, as (field, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        let mut e = Vec::new();
        if !(self.lower.is_finite() && self.upper.is_finite()) {
            let (field, v) = if self.lower.is_finite() {
                ("upper", self.upper)
            } else {
                ("lower", self.lower)
            };
            e.push((
                field,
                format!("{field} = {v}; bounds must be finite numbers"),
            ));
        } else if self.lower >= self.upper {
            e.push((
                "lower",
                format!(
                    "lower = {} must be less than upper = {}",
                    self.lower, self.upper
                ),
            ));
        }
        if self.scale == Scale::Log && self.lower <= 0.0 {
            e.push((
                "lower",
                format!("a log-scale parameter needs lower > 0, got {}", self.lower),
            ));
        }
        if self.kind == Kind::Integer
            && self.lower.is_finite()
            && self.upper.is_finite()
            && self.lower.ceil() > self.upper.floor()
        {
            e.push((
                "lower",
                format!(
                    "an integer parameter needs an integer within [{}, {}]; there is none",
                    self.lower, self.upper
                ),
            ));
        }
        let max = super::budget::MAX_EVALUATIONS;
        if let Some(p) = self.points {
            if p < 1 {
                e.push((
                    "points",
                    format!("the grid is empty: points = {p}, need at least 1"),
                ));
            } else if p as u64 > max {
                e.push((
                    "points",
                    format!("points = {p}; the limit is {max} evaluations per study"),
                ));
            }
        }
        if let Some(v) = &self.values {
            if v.is_empty() {
                e.push(("values", "the grid is empty: values = []".to_string()));
            }
            if let Some(bad) = v.iter().find(|x| !(**x >= self.lower && **x <= self.upper)) {
                e.push((
                    "values",
                    format!("value {bad} lies outside [{}, {}]", self.lower, self.upper),
                ));
            }
        }
        if let Some(s) = self.start {
            if !(s >= self.lower && s <= self.upper) {
                e.push((
                    "start",
                    format!("start = {s} lies outside [{}, {}]", self.lower, self.upper),
                ));
            }
        }
        e
    }

    /// Value at unit coordinate `u` (clamped to [0, 1]).
    pub fn value(&self, u: f64) -> f64 {
        let u = if u.is_nan() { 0.5 } else { u.clamp(0.0, 1.0) };
        let v = match self.scale {
            Scale::Linear => self.lower + u * (self.upper - self.lower),
            Scale::Log if u == 0.0 => self.lower,
            Scale::Log if u == 1.0 => self.upper,
            Scale::Log => (self.lower.ln() + u * (self.upper.ln() - self.lower.ln())).exp(),
        };
        self.finish(v)
    }

    /// Unit coordinate of a value.
    pub fn unit(&self, v: f64) -> f64 {
        let u = match self.scale {
            Scale::Linear => (v - self.lower) / (self.upper - self.lower),
            Scale::Log => (v.ln() - self.lower.ln()) / (self.upper.ln() - self.lower.ln()),
        };
        u.clamp(0.0, 1.0)
    }

    /// The value as the solvers run it: clamped to the bounds, an integer parameter rounded to
    /// the nearest integer within them.
    pub fn finish(&self, v: f64) -> f64 {
        let v = v.clamp(self.lower, self.upper);
        match self.kind {
            Kind::Real => v,
            Kind::Integer => v.round().clamp(self.lower.ceil(), self.upper.floor()),
        }
    }

    /// The grid points of this parameter (sorted, duplicates from integer rounding removed).
    /// `None` if the parameter gives neither `points` nor `values`.
    pub fn grid(&self) -> Option<Vec<f64>> {
        let mut v: Vec<f64> = if let Some(values) = &self.values {
            values.iter().map(|x| self.finish(*x)).collect()
        } else {
            let n = self.points? as usize;
            if n == 1 {
                vec![self.value(0.5)]
            } else {
                (0..n)
                    .map(|i| self.value(i as f64 / (n - 1) as f64))
                    .collect()
            }
        };
        v.sort_by(f64::total_cmp);
        v.dedup();
        Some(v)
    }

    /// The start value (its own or the middle of the range).
    pub fn start_value(&self) -> f64 {
        self.start
            .map_or_else(|| self.value(0.5), |s| self.finish(s))
    }

    /// The end of the searched range `v` lies at, if any.
    ///
    /// - A real parameter: within [`BOUND_MARGIN`] of the range from a bound, measured on its
    ///   scale (a log-scale parameter in log space).
    /// - An integer parameter: at the first or last integer of the range (a range holding a
    ///   single integer is a fixed value, never flagged).
    /// - With `grid` (a grid study, which searches only the grid) and explicit `values`: at the
    ///   smallest or largest of the values (they are numbers, so ordered; a single value is
    ///   never flagged). A grid of `points` spans the bounds, so the rules above apply.
    pub fn at_bound(&self, v: f64, grid: bool) -> Option<Bound> {
        let explicit = grid && self.values.is_some();
        let (lo, hi) = if explicit {
            let g = self.grid()?;
            (g[0], g[g.len() - 1])
        } else if self.kind == Kind::Integer {
            (self.lower.ceil(), self.upper.floor())
        } else {
            (self.lower, self.upper)
        };
        if lo >= hi || !v.is_finite() {
            return None;
        }
        if explicit || self.kind == Kind::Integer {
            return if v <= lo {
                Some(Bound::Lower)
            } else if v >= hi {
                Some(Bound::Upper)
            } else {
                None
            };
        }
        let u = self.unit(v);
        if u <= BOUND_MARGIN {
            Some(Bound::Lower)
        } else if u >= 1.0 - BOUND_MARGIN {
            Some(Bound::Upper)
        } else {
            None
        }
    }

    /// The value as a TOML value of the right kind.
    pub fn toml(&self, v: f64) -> toml::Value {
        match self.kind {
            Kind::Real => toml::Value::Float(v),
            Kind::Integer => toml::Value::Integer(v as i64),
        }
    }
}

/// The parameter space of a study.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Space {
    /// The parameters, in study-file order.
    pub params: Vec<Parameter>,
}

impl Space {
    /// Number of parameters.
    pub fn dim(&self) -> usize {
        self.params.len()
    }

    /// Configuration values of a unit point.
    pub fn to_values(&self, u: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(u)
            .map(|(p, u)| p.value(*u))
            .collect()
    }

    /// Unit point of configuration values.
    pub fn to_unit(&self, v: &[f64]) -> Vec<f64> {
        self.params.iter().zip(v).map(|(p, v)| p.unit(*v)).collect()
    }

    /// The start point in the unit cube.
    pub fn start_unit(&self) -> Vec<f64> {
        self.params
            .iter()
            .map(|p| p.unit(p.start_value()))
            .collect()
    }

    /// The parameters (by index) of the point `values` that lie at a bound of their searched
    /// range ([`Parameter::at_bound`]; `grid`: the study searches only its grid), in order.
    pub fn at_bounds(&self, values: &[f64], grid: bool) -> Vec<(usize, Bound)> {
        self.params
            .iter()
            .zip(values)
            .enumerate()
            .filter_map(|(i, (p, v))| p.at_bound(*v, grid).map(|b| (i, b)))
            .collect()
    }

    /// Number of points of the full-factorial grid (saturating; `None` if a parameter has no
    /// grid), without building it.
    pub fn grid_size(&self) -> Option<u64> {
        self.params.iter().try_fold(1u64, |n, p| {
            p.grid().map(|g| n.saturating_mul(g.len() as u64))
        })
    }

    /// The full-factorial grid in value space, last parameter fastest.
    pub fn grid(&self) -> Result<Vec<Vec<f64>>, (usize, String)> {
        let mut axes = Vec::new();
        for (i, p) in self.params.iter().enumerate() {
            match p.grid() {
                Some(g) => axes.push(g),
                None => {
                    return Err((
                        i,
                        "a grid study needs `points` or `values` for every parameter".into(),
                    ))
                }
            }
        }
        let mut out = vec![Vec::new()];
        for axis in &axes {
            let mut next = Vec::with_capacity(out.len() * axis.len());
            for prefix in &out {
                for v in axis {
                    let mut p = prefix.clone();
                    p.push(*v);
                    next.push(p);
                }
            }
            out = next;
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(lower: f64, upper: f64, scale: Scale, kind: Kind) -> Parameter {
        Parameter {
            key: "k".into(),
            lower,
            upper,
            scale,
            kind,
            points: Some(3),
            values: None,
            start: None,
        }
    }

    #[test]
    fn log_scale_and_integers() {
        let q = p(0.1, 10.0, Scale::Log, Kind::Real);
        assert!((q.value(0.5) - 1.0).abs() < 1e-12);
        assert!((q.unit(1.0) - 0.5).abs() < 1e-12);
        let n = p(1.0, 8.0, Scale::Linear, Kind::Integer);
        assert_eq!(n.grid().unwrap(), vec![1.0, 5.0, 8.0]);
        assert_eq!(n.value(2.0), 8.0);
        let s = Space { params: vec![q, n] };
        assert_eq!(s.grid().unwrap().len(), 9);
        assert_eq!(s.grid().unwrap()[1], vec![0.1, 5.0]);
    }

    #[test]
    fn at_bound_within_one_percent_on_the_scale() {
        let r = p(0.0, 10.0, Scale::Linear, Kind::Real);
        assert_eq!(r.at_bound(0.1, false), Some(Bound::Lower));
        assert_eq!(r.at_bound(0.11, false), None);
        assert_eq!(r.at_bound(9.9, false), Some(Bound::Upper));
        assert_eq!(r.at_bound(9.89, false), None);
        // Log scale: 1 % of the log range [ln 0.01, ln 100] is a factor 10^0.04 ≈ 1.096.
        let l = p(0.01, 100.0, Scale::Log, Kind::Real);
        assert_eq!(l.at_bound(0.0109, false), Some(Bound::Lower));
        assert_eq!(l.at_bound(0.0111, false), None);
        assert_eq!(l.at_bound(91.5, false), Some(Bound::Upper));
        assert_eq!(l.at_bound(90.0, false), None);
        // Integers: at the bound value only (1 % of [0.5, 8.5] would be 0.08).
        let n = p(0.5, 8.5, Scale::Linear, Kind::Integer);
        assert_eq!(n.at_bound(1.0, false), Some(Bound::Lower));
        assert_eq!(n.at_bound(2.0, false), None);
        assert_eq!(n.at_bound(8.0, false), Some(Bound::Upper));
        assert_eq!(
            p(1.2, 1.8, Scale::Linear, Kind::Integer).at_bound(1.0, false),
            None
        );
        // Explicit grid values: their ends in a grid study, the bounds otherwise.
        let mut v = p(0.0, 10.0, Scale::Linear, Kind::Real);
        v.values = Some(vec![5.0, 2.0, 4.0]);
        assert_eq!(v.at_bound(2.0, true), Some(Bound::Lower));
        assert_eq!(v.at_bound(4.0, true), None);
        assert_eq!(v.at_bound(5.0, true), Some(Bound::Upper));
        assert_eq!(v.at_bound(5.0, false), None);
        v.values = Some(vec![3.0]);
        assert_eq!(v.at_bound(3.0, true), None);
    }
}
