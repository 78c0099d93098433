//! Checks of a study's terms against a system's schema, before the first evaluation: the
//! metric exists, the reduction fits its shape, its settings are given and apply.

use super::{accepts, ranged, reduce_name, Schema, Shape};
use crate::tune::objective::{Constraint, Objective, Reduce, Term};

/// A refused term: the term's field at fault and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TermError {
    /// The field (`metric`, `reduce`, `from`, `to`, `target`, `times`, `weight`, …).
    pub field: &'static str,
    /// What is wrong, naming the metrics that would fit.
    pub message: String,
}

impl Schema {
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
/// `study::find_line` counts), the field, the full key and the message.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tune::schema::{full, gait};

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
