//! How long a study's per-cycle series can be: the terms (of objectives and constraints) with
//! a `from`, and the longest array each metric can have in any evaluation, over the base, every
//! checked parameter value and every patient ([`SeriesBounds`]), so that a `from` beyond every
//! evaluation's series is refused before the first run.

use super::super::objective::{Constraint, Objective};
use super::super::system::System;
use crate::Config;

/// The terms (of objectives and constraints) with a `from`, and the longest array each metric
/// can have in any evaluation, where the system bounds it ([`System::series_bound`]).
pub(super) struct SeriesBounds {
    /// (table, occurrence, key, metric, from).
    terms: Vec<(&'static str, usize, String, String, i64)>,
    /// Metric → (bound, what it follows from), the largest seen.
    bounds: std::collections::BTreeMap<String, (usize, String)>,
}

impl SeriesBounds {
    pub(super) fn new(objectives: &[Objective], constraints: &[Constraint]) -> Self {
        let mut terms = Vec::new();
        let mut occurrence = 0;
        for (i, o) in objectives.iter().enumerate() {
            for (j, t) in o.terms.iter().enumerate() {
                if let Some(f) = t.from {
                    let key = format!("objective[{i}].term[{j}].from");
                    terms.push(("objective.term", occurrence, key, t.metric.clone(), f));
                }
                occurrence += 1;
            }
        }
        for (i, c) in constraints.iter().enumerate() {
            if let Some(f) = c.from {
                let key = format!("constraint[{i}].from");
                terms.push(("constraint", i, key, c.metric.clone(), f));
            }
        }
        SeriesBounds {
            terms,
            bounds: Default::default(),
        }
    }

    /// Take the bounds of one configuration an evaluation may run.
    pub(super) fn see(&mut self, system: &dyn System, config: &Config) {
        for (_, _, _, metric, _) in &self.terms {
            if let Some((n, why)) = system.series_bound(config, metric) {
                let e = self
                    .bounds
                    .entry(metric.clone())
                    .or_insert((0, String::new()));
                if n > e.0 || e.1.is_empty() {
                    *e = (n, why);
                }
            }
        }
    }

    /// The first term whose range is empty in every evaluation: (table, occurrence, field,
    /// key, message).
    pub(super) fn empty_range(
        &self,
    ) -> Option<(&'static str, usize, &'static str, String, String)> {
        self.terms.iter().find_map(|(table, n, key, metric, from)| {
            let (bound, why) = self.bounds.get(metric)?;
            (*from > *bound as i64).then(|| {
                (
                    *table,
                    *n,
                    "from",
                    key.clone(),
                    format!(
                        "from = {from}, but `{metric}` has at most {bound} entries in any \
                         evaluation of this study ({why}); allowed: from <= {bound}"
                    ),
                )
            })
        })
    }
}
