//! Metric schemas: the names and shapes of the metrics each system produces, and which reductions
//! of [`super::objective`] fit which shape.
//!
//! A study's objectives and constraints (and `eval --objective`) are checked against the system's
//! schema before the first evaluation ([`Schema::check_term`]), so a misspelt metric, a `mean`
//! over a scalar, an `overshoot` without a target or an empty index range is refused up front with
//! the metrics that exist, instead of penalising every evaluation. The declared schemas are tested
//! against what the systems actually produce ([`Schema::of_metrics`], `tests/cli/bad_input/schema.rs`), so
//! they cannot drift from the models.

use std::fmt;

use serde_json::Value;

use super::objective::Reduce;

/// The shape of one metric.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// A number (possibly `null`, e.g. a settling time that never came).
    Scalar,
    /// An array of numbers indexed from 1 (per cycle, per window, per reference cycle).
    Series,
    /// An object of numbers (e.g. `saturation`: one figure per drive); its members are scalars.
    Group,
    /// A list of events (objects or tuples): only countable.
    Events,
    /// Text or a flag (`status`, `scenario`): not a number, no reduction applies.
    Label,
    /// An object of metrics (the full system's `gait`, `bws`, `coupling`); address its members.
    Nested,
}

impl Shape {
    /// The shape in words, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Shape::Scalar => "a scalar",
            Shape::Series => "a per-cycle array",
            Shape::Group => "an object of numbers",
            Shape::Events => "an event list",
            Shape::Label => "text",
            Shape::Nested => "a nested object",
        }
    }
}

impl fmt::Display for Shape {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.describe())
    }
}

/// The shapes a reduction accepts.
pub fn accepts(reduce: Reduce) -> &'static [Shape] {
    match reduce {
        Reduce::Value => &[Shape::Scalar],
        Reduce::Count => &[Shape::Series, Shape::Events],
        Reduce::MaxOf => &[Shape::Group, Shape::Series],
        Reduce::Mean
        | Reduce::Max
        | Reduce::Min
        | Reduce::Rms
        | Reduce::AbsMax
        | Reduce::First
        | Reduce::Last
        | Reduce::Settle
        | Reduce::SettleTime
        | Reduce::Overshoot => &[Shape::Series],
    }
}

/// A reduction's name as written in a study file.
pub fn reduce_name(reduce: Reduce) -> &'static str {
    match reduce {
        Reduce::Value => "value",
        Reduce::Mean => "mean",
        Reduce::Max => "max",
        Reduce::Min => "min",
        Reduce::Rms => "rms",
        Reduce::AbsMax => "abs_max",
        Reduce::First => "first",
        Reduce::Last => "last",
        Reduce::Settle => "settle",
        Reduce::SettleTime => "settle_time",
        Reduce::Overshoot => "overshoot",
        Reduce::Count => "count",
        Reduce::MaxOf => "max_of",
    }
}

/// Does the reduction work on an index range `from..=to`?
fn ranged(reduce: Reduce) -> bool {
    accepts(reduce) == [Shape::Series]
}

/// What a metric's value part-way through a run says about its final value (for capping,
/// [`super::bound`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partial {
    /// A scalar that only grows while the run goes on (a running maximum, a count, a last
    /// exceedance time, a sum of non-negative terms): the partial value ≤ the final value.
    Rising,
    /// A scalar that only falls (a running minimum): the partial value ≥ the final value.
    Falling,
    /// An array (or event list) whose entries, once there, are final and to which more may be
    /// appended (per-cycle values, events); `nonneg`: its entries are ≥ 0, `increasing`: they
    /// increase (times).
    Prefix {
        /// Entries are ≥ 0.
        nonneg: bool,
        /// Entries increase with the index.
        increasing: bool,
    },
}

/// Every metric of a system: dotted names (members of groups and nested objects included) and
/// their shapes, in declaration order, and what the partial values of some say about their
/// final values.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Schema {
    /// (dotted name, shape).
    pub entries: Vec<(String, Shape)>,
    /// (dotted name, partial-value kind) of the metrics a running simulation bounds; a metric
    /// not listed bounds nothing.
    pub partial: Vec<(String, Partial)>,
}

impl Schema {
    /// A schema from (name, shape) pairs; a group's members are added as scalars by
    /// [`Schema::group`].
    pub fn new(entries: &[(&str, Shape)]) -> Self {
        Schema {
            entries: entries.iter().map(|(n, s)| (n.to_string(), *s)).collect(),
            partial: Vec::new(),
        }
    }

    /// Declare what the partial values of `metrics` say about their final values.
    pub fn bounds(mut self, metrics: &[(&str, Partial)]) -> Self {
        self.partial
            .extend(metrics.iter().map(|(n, p)| (n.to_string(), *p)));
        self
    }

    /// What the partial value of `name` says about its final value, if anything.
    pub fn partial(&self, name: &str) -> Option<Partial> {
        self.partial
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| *p)
    }

    /// Add a group `name` with scalar `members`.
    pub fn group(mut self, name: &str, members: &[&str]) -> Self {
        self.entries.push((name.to_string(), Shape::Group));
        for m in members {
            self.entries.push((format!("{name}.{m}"), Shape::Scalar));
        }
        self
    }

    /// Add `other` nested under `prefix`.
    pub fn nest(mut self, prefix: &str, other: Schema) -> Self {
        self.entries.push((prefix.to_string(), Shape::Nested));
        for (n, s) in other.entries {
            self.entries.push((format!("{prefix}.{n}"), s));
        }
        for (n, p) in other.partial {
            self.partial.push((format!("{prefix}.{n}"), p));
        }
        self
    }

    /// The shape of a metric.
    pub fn get(&self, name: &str) -> Option<Shape> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, s)| *s)
    }

    /// The names of the metrics of the given shapes, comma-separated.
    pub fn names(&self, shapes: &[Shape]) -> String {
        let v: Vec<&str> = self
            .entries
            .iter()
            .filter(|(_, s)| shapes.contains(s))
            .map(|(n, _)| n.as_str())
            .collect();
        if v.is_empty() {
            "(none)".into()
        } else {
            v.join(", ")
        }
    }

    /// The schema of a produced metrics object (for testing the declared schemas). An empty
    /// array has no telling shape and is reported as [`Shape::Events`] only if `events` lists it.
    pub fn of_metrics(metrics: &Value) -> Schema {
        fn walk(v: &Value, prefix: &str, out: &mut Vec<(String, Shape)>) {
            let Value::Object(o) = v else { return };
            for (k, x) in o {
                let name = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                match x {
                    Value::Number(_) | Value::Null => out.push((name, Shape::Scalar)),
                    Value::String(_) | Value::Bool(_) => out.push((name, Shape::Label)),
                    Value::Array(a) if a.iter().all(|y| y.is_number() || y.is_null()) => {
                        out.push((name, Shape::Series))
                    }
                    Value::Array(_) => out.push((name, Shape::Events)),
                    Value::Object(m) if m.values().all(|y| y.is_number() || y.is_null()) => {
                        out.push((name.clone(), Shape::Group));
                        walk(x, &name, out);
                    }
                    Value::Object(_) => {
                        out.push((name.clone(), Shape::Nested));
                        walk(x, &name, out);
                    }
                }
            }
        }
        let mut entries = Vec::new();
        walk(metrics, "", &mut entries);
        Schema {
            entries,
            partial: Vec::new(),
        }
    }
}

mod check;
mod systems;

pub use check::{check_study, StudyTermError, TermError};
pub use systems::{bws, full, gait, synthetic};
