//! Metric schemas: the names and shapes of the metrics each system produces, and which reductions
//! of [`super::objective`] fit which shape.
//!
//! A study's objectives and constraints (and `eval --objective`) are checked against the system's
//! schema before the first evaluation ([`Schema::check_term`]), so a misspelt metric, a `mean`
//! over a scalar, an `overshoot` without a target or an empty index range is refused up front with
//! the metrics that exist, instead of penalising every evaluation. The declared schemas are tested
//! against what the systems actually produce ([`Schema::of_metrics`], `tests/bad_input.rs`), so
//! they cannot drift from the models.

use std::fmt;

use serde_json::Value;

use super::objective::{Constraint, Objective, Reduce, Term};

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

/// Every metric of a system: dotted names (members of groups and nested objects included) and
/// their shapes, in declaration order.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Schema {
    /// (dotted name, shape).
    pub entries: Vec<(String, Shape)>,
}

/// A refused term: the term's field at fault and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TermError {
    /// The field (`metric`, `reduce`, `from`, `to`, `target`, `times`, `weight`, …).
    pub field: &'static str,
    /// What is wrong, naming the metrics that would fit.
    pub message: String,
}

impl Schema {
    /// A schema from (name, shape) pairs; a group's members are added as scalars by
    /// [`Schema::group`].
    pub fn new(entries: &[(&str, Shape)]) -> Self {
        Schema {
            entries: entries.iter().map(|(n, s)| (n.to_string(), *s)).collect(),
        }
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
        Schema { entries }
    }

    /// Check a term (or a constraint's term) against the schema: the metric exists, the
    /// reduction fits its shape, the reduction's settings are given, apply to it and are finite,
    /// and the range `from..=to` is a non-empty 1-based range.
    pub fn check_term(&self, system: &str, t: &Term) -> Result<(), TermError> {
        let bad = |field: &'static str, message: String| Err(TermError { field, message });
        let r = reduce_name(t.reduce);
        let Some(shape) = self.get(&t.metric) else {
            return bad(
                "metric",
                format!(
                    "the {system} system has no metric `{}`; its metrics: {}",
                    t.metric,
                    self.names(&[Shape::Scalar, Shape::Series, Shape::Group, Shape::Events])
                ),
            );
        };
        let ok = accepts(t.reduce);
        if !ok.contains(&shape) {
            let hint = match shape {
                Shape::Scalar => " (use reduce = \"value\")".to_string(),
                Shape::Events => " (use reduce = \"count\")".to_string(),
                Shape::Group => " (use reduce = \"max_of\" or address a member)".to_string(),
                _ => String::new(),
            };
            return bad(
                "reduce",
                format!(
                    "reduce = \"{r}\" needs {}; metric `{}` is {shape}{hint}; metrics that fit: {}",
                    ok.iter()
                        .map(|s| s.describe())
                        .collect::<Vec<_>>()
                        .join(" or "),
                    t.metric,
                    self.names(ok)
                ),
            );
        }
        // Settings of the reduction: required, applicable, finite.
        let needs_level = matches!(t.reduce, Reduce::Settle | Reduce::SettleTime);
        let applies = |field: &str| -> bool {
            match field {
                "from" | "to" => ranged(t.reduce),
                "threshold" | "tolerance" => needs_level,
                "target" => needs_level || t.reduce == Reduce::Overshoot,
                "times" => t.reduce == Reduce::SettleTime,
                "never" => needs_level || t.reduce == Reduce::Value,
                _ => true,
            }
        };
        let given: [(&'static str, bool); 7] = [
            ("from", t.from.is_some()),
            ("to", t.to.is_some()),
            ("threshold", t.threshold.is_some()),
            ("target", t.target.is_some()),
            ("tolerance", t.tolerance.is_some()),
            ("times", t.times.is_some()),
            ("never", t.never.is_some()),
        ];
        for (field, is) in given {
            if is && !applies(field) {
                return bad(
                    field,
                    format!("`{field}` does not apply to reduce = \"{r}\""),
                );
            }
        }
        for (field, v) in [
            ("threshold", t.threshold),
            ("target", t.target),
            ("tolerance", t.tolerance),
            ("never", t.never),
            ("weight", Some(t.weight)),
        ] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return bad(field, format!("{field} = {v}; allowed: a finite number"));
                }
            }
        }
        if let Some(tol) = t.tolerance {
            if tol < 0.0 {
                return bad("tolerance", format!("tolerance = {tol}; allowed: >= 0"));
            }
        }
        if needs_level && t.threshold.is_none() && !(t.target.is_some() && t.tolerance.is_some()) {
            return bad(
                "reduce",
                format!("reduce = \"{r}\" needs `threshold`, or `target` and `tolerance`"),
            );
        }
        if t.threshold.is_some() && (t.target.is_some() || t.tolerance.is_some()) {
            return bad(
                "threshold",
                "give `threshold`, or `target` and `tolerance`, not both".into(),
            );
        }
        if t.reduce == Reduce::Overshoot && t.target.is_none() {
            return bad("reduce", "reduce = \"overshoot\" needs `target`".into());
        }
        if t.reduce == Reduce::SettleTime {
            let Some(times) = &t.times else {
                return bad(
                    "reduce",
                    format!(
                        "reduce = \"settle_time\" needs `times`, an array metric of times: {}",
                        self.names(&[Shape::Series])
                    ),
                );
            };
            if self.get(times) != Some(Shape::Series) {
                return bad(
                    "times",
                    format!(
                        "times = \"{times}\" is not an array metric of the {system} system; \
                         array metrics: {}",
                        self.names(&[Shape::Series])
                    ),
                );
            }
        }
        for (field, v) in [("from", t.from), ("to", t.to)] {
            if let Some(v) = v {
                if v < 1 {
                    return bad(
                        field,
                        format!("{field} = {v}; allowed: a 1-based index >= 1"),
                    );
                }
            }
        }
        if let (Some(f), Some(to)) = (t.from, t.to) {
            if f > to {
                return bad(
                    "from",
                    format!("from = {f} > to = {to}: the range {f}..={to} is empty"),
                );
            }
        }
        Ok(())
    }
}

/// Where a study's objective or constraint is refused: the study-file table (`objective.term` or
/// `constraint`) and its occurrence (0-based, counted over the whole file, as
/// [`super::study::find_line`] counts), the field, the full key and the message.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct StudyTermError {
    /// `objective.term` or `constraint`.
    pub table: &'static str,
    /// Occurrence of that table in the file.
    pub occurrence: usize,
    /// The field at fault.
    pub field: &'static str,
    /// Full key, e.g. `objective[0].term[1].reduce`.
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// Check every objective term and constraint of a study against `schema`; constraint bounds
/// must be finite and `min <= max`.
pub fn check_study(
    system: &str,
    schema: &Schema,
    objectives: &[Objective],
    constraints: &[Constraint],
) -> Result<(), StudyTermError> {
    let mut occurrence = 0;
    for (i, o) in objectives.iter().enumerate() {
        for (j, t) in o.terms.iter().enumerate() {
            schema.check_term(system, t).map_err(|e| StudyTermError {
                table: "objective.term",
                occurrence,
                field: e.field,
                key: format!("objective[{i}].term[{j}].{}", e.field),
                message: e.message,
            })?;
            occurrence += 1;
        }
    }
    for (i, c) in constraints.iter().enumerate() {
        let fail = |field: &'static str, message: String| StudyTermError {
            table: "constraint",
            occurrence: i,
            field,
            key: format!("constraint[{i}].{field}"),
            message,
        };
        schema
            .check_term(system, &c.term())
            .map_err(|e| fail(e.field, e.message))?;
        for (field, v) in [("max", c.max), ("min", c.min)] {
            if let Some(v) = v {
                if !v.is_finite() {
                    return Err(fail(
                        field,
                        format!("{field} = {v}; allowed: a finite number"),
                    ));
                }
            }
        }
        if let (Some(lo), Some(hi)) = (c.min, c.max) {
            if lo > hi {
                return Err(fail(
                    "min",
                    format!("min = {lo} > max = {hi}: no value satisfies the constraint"),
                ));
            }
        }
    }
    Ok(())
}

/// The metrics of the gait system \[G\] (`GaitMetrics`).
pub fn gait() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("rrmse_hip", Series),
        ("rrmse_knee", Series),
        ("window_start", Series),
        ("period", Series),
        ("ref_cycle_start", Series),
        ("settle_cycle_hip", Scalar),
        ("settle_cycle_knee", Scalar),
        ("settle_threshold", Series),
        ("final_period", Scalar),
        ("desired_period", Scalar),
        ("fit_failures", Events),
    ])
}

/// The metrics of the body-weight support \[B\] (`BwsMetrics`).
pub fn bws() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("stopped_at", Scalar),
        ("scenario", Label),
        ("position_control", Label),
        ("end_time", Scalar),
        ("desired_force", Scalar),
        ("force_error_max", Scalar),
        ("force_error_rms", Scalar),
        ("force_window_start", Scalar),
        ("rope_angle_max_deg", Scalar),
        ("plate2_min", Scalar),
        ("plate2_max", Scalar),
        ("rise_time", Scalar),
        ("settle_time", Scalar),
        ("steady_state_error", Scalar),
        ("estops", Events),
        ("slack_events", Events),
        ("slack_time", Scalar),
        ("rope_force_min", Scalar),
        ("rope_stretch_min", Scalar),
        ("control_ticks", Scalar),
    ])
    .group("saturation", &["cylinder", "winch", "gantry"])
}

/// The metrics of the full system: `gait.*`, `bws.*`, and `coupling.*` (`CouplingMetrics`, all
/// numbers).
pub fn full() -> Schema {
    Schema::new(&[("status", Shape::Label)])
        .nest("gait", gait())
        .nest("bws", bws())
        .group(
            "coupling",
            &[
                "stride_length",
                "pelvis_mean",
                "pelvis_peak_to_peak",
                "pelvis_peak_to_peak_last_cycle",
                "pelvis_bumps_last_cycle",
                "stance_changes_per_cycle",
                "speed_mean",
                "speed_min",
                "speed_max",
                "cycles",
                "gait_start",
            ],
        )
}

/// The metrics of the synthetic test system (a run that does not diverge).
pub fn synthetic() -> Schema {
    use Shape::*;
    Schema::new(&[
        ("status", Label),
        ("diverged_at", Scalar),
        ("f", Scalar),
        ("err", Series),
        ("q_final", Scalar),
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn term(metric: &str, reduce: Reduce) -> Term {
        Term::new(metric, reduce)
    }

    #[test]
    fn terms_are_checked_against_shapes() {
        let s = gait();
        assert!(s
            .check_term("gait", &term("rrmse_hip", Reduce::Mean))
            .is_ok());
        let e = s
            .check_term("gait", &term("rrmse_hipp", Reduce::Mean))
            .unwrap_err();
        assert_eq!(e.field, "metric");
        assert!(e.message.contains("rrmse_knee"), "{}", e.message);
        let e = s
            .check_term("gait", &term("final_period", Reduce::Mean))
            .unwrap_err();
        assert_eq!(e.field, "reduce");
        assert!(e.message.contains("scalar"), "{}", e.message);
        let e = s
            .check_term("gait", &term("period", Reduce::Overshoot))
            .unwrap_err();
        assert!(e.message.contains("target"), "{}", e.message);
        let mut st = term("period", Reduce::SettleTime);
        st.target = Some(2.0);
        st.tolerance = Some(0.1);
        assert!(s
            .check_term("gait", &st)
            .unwrap_err()
            .message
            .contains("times"));
        st.times = Some("ref_cycle_start".into());
        assert!(s.check_term("gait", &st).is_ok());
        let mut r = term("rrmse_hip", Reduce::Mean);
        r.from = Some(5);
        r.to = Some(3);
        assert_eq!(s.check_term("gait", &r).unwrap_err().field, "from");
        r.from = Some(0);
        r.to = None;
        assert_eq!(s.check_term("gait", &r).unwrap_err().field, "from");
        r.from = None;
        r.weight = f64::NAN;
        assert_eq!(s.check_term("gait", &r).unwrap_err().field, "weight");
        assert!(full()
            .check_term("full", &term("bws.saturation.winch", Reduce::Value))
            .is_ok());
        assert!(full()
            .check_term("full", &term("bws.saturation", Reduce::MaxOf))
            .is_ok());
    }
}
