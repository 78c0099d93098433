//! Speculative patients: an item's patients run side by side on threads that would otherwise
//! idle, where the exact order runs them one after the other.
//!
//! Under capping, an item's patients run in [`super::Evaluator::patient_order`] and a patient
//! whose earlier patient was capped does not run: the item is decided, and that patient's run
//! is recorded as a capped marker of its full duration. Each patient's own cap rule depends only
//! on the item's cap, never on another patient's run, so the later patients may run at the same
//! time as the earlier ones, provided that every later run is settled as the order would have it
//! once all of the item's runs are in ([`Speculation::settle`]): a run after a capped patient
//! becomes the marker; every other run is its own, bit for bit. A later run stops the moment an
//! earlier patient of its item is capped (its work is wasted then, not its result). This is what
//! keeps the second core busy while a solver evaluates one point at a time (Nelder–Mead's
//! steps, a polish): its squat and its walk run on two threads together instead of one after
//! the other. Records, ids and budgets are unchanged.
//!
//! Threads, not lanes: a squat and a walk in two lanes of one lockstep cost as much as the two
//! run one after the other in one lane (measured on `bws_force`'s polish: 7.7 s against 7.0 s),
//! as a lane step of the BWS costs about what two scalar steps do, so the evaluator speculates
//! only when every run of the batch has a thread of its own.

use std::sync::atomic::{AtomicBool, Ordering::Relaxed};

use serde_json::Value;

use crate::tune::bound::CapRule;

/// The shared state of one speculative pass over `items` items of `order.len()` patients.
pub(super) struct Speculation<'o> {
    /// The patients' order.
    order: &'o [usize],
    /// Per (item, patient), `item * patients + patient`: its own rule stopped it.
    fired: Vec<AtomicBool>,
    /// Per (item, patient): it was stopped because an earlier patient's rule fired.
    by_earlier: Vec<AtomicBool>,
}

impl<'o> Speculation<'o> {
    /// A pass over `items` items whose patients run in `order`.
    pub fn new(items: usize, order: &'o [usize]) -> Self {
        let n = items * order.len();
        let flags = || (0..n).map(|_| AtomicBool::new(false)).collect();
        Speculation {
            order,
            fired: flags(),
            by_earlier: flags(),
        }
    }

    fn at(&self, item: usize, patient: usize) -> usize {
        item * self.order.len() + patient
    }

    /// The stop rule of item `item`'s patient `patient` with its own `rule`: stop once an
    /// earlier patient of the item has been stopped by its rule (that patient's run is the
    /// marker then, whatever this run does), or once its own rule says so.
    pub fn stop(&self, item: usize, patient: usize, rule: &CapRule<'_>, m: &Value) -> bool {
        let earlier = self
            .order
            .iter()
            .take_while(|&&q| q != patient)
            .any(|&q| self.fired[self.at(item, q)].load(Relaxed));
        if earlier {
            self.by_earlier[self.at(item, patient)].store(true, Relaxed);
            return true;
        }
        let stop = rule.stop(m);
        if stop {
            self.fired[self.at(item, patient)].store(true, Relaxed);
        }
        stop
    }

    /// Settle item `item`'s runs (patient by patient, all in) as the order would have them: a
    /// patient after a capped one is decided, `marker(patient)` (None: the patient was
    /// refused, its failure stands); a run stopped for an earlier patient whose run did not end
    /// capped after all is run again on its own, `rerun(patient)`.
    pub fn settle(
        &self,
        item: usize,
        runs: &mut [Option<Result<Value, String>>],
        marker: impl Fn(usize) -> Option<Value>,
        rerun: impl Fn(usize) -> Result<Value, String>,
    ) {
        for (k, &p) in self.order.iter().enumerate() {
            let decided = self.order[..k].iter().any(|&q| is_capped(&runs[q]));
            if decided {
                if let Some(m) = marker(p) {
                    runs[p] = Some(Ok(m));
                }
            } else if self.by_earlier[self.at(item, p)].load(Relaxed) {
                runs[p] = Some(rerun(p));
            }
        }
    }
}

/// Did this run end capped (its own rule, or a decided patient's marker)?
pub(super) fn is_capped(run: &Option<Result<Value, String>>) -> bool {
    matches!(run, Some(Ok(m)) if m.get("status").and_then(Value::as_str) == Some("capped"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn ok(v: f64) -> Option<Result<Value, String>> {
        Some(Ok(json!({"status": "ok", "value": v})))
    }

    fn capped() -> Option<Result<Value, String>> {
        Some(Ok(json!({"status": "capped", "capped_at": 1.0})))
    }

    /// Patients run in the order 2, 0, 1: what settling makes of each patient's run.
    #[test]
    fn a_run_after_a_capped_patient_is_the_marker_and_a_needless_stop_is_run_again() {
        let order = [2, 0, 1];
        let spec = Speculation::new(3, &order);
        let marker = |p: usize| Some(json!({"status": "capped", "marker": p}));
        let rerun = |p: usize| Ok(json!({"status": "ok", "rerun": p}));
        // Item 0: the first patient (2) capped; both later runs, whatever they did, are markers.
        let mut runs = vec![ok(1.0), ok(2.0), capped()];
        spec.settle(0, &mut runs, marker, rerun);
        assert_eq!(runs[0], marker(0).map(Ok));
        assert_eq!(runs[1], marker(1).map(Ok));
        assert_eq!(runs[2], capped());
        // Item 1: nothing capped; the runs stand.
        let mut runs = vec![ok(1.0), ok(2.0), ok(3.0)];
        spec.settle(1, &mut runs, marker, rerun);
        assert_eq!(runs, vec![ok(1.0), ok(2.0), ok(3.0)]);
        // Item 2: patient 1 was stopped for an earlier patient whose run then did not end
        // capped (and patient 0 is refused: its failure stands); it is run again.
        spec.by_earlier[spec.at(2, 1)].store(true, Relaxed);
        let mut runs = vec![Some(Err("refused".into())), capped(), ok(3.0)];
        spec.settle(2, &mut runs, |_| None, rerun);
        assert_eq!(runs[0], Some(Err("refused".into())));
        assert_eq!(runs[1], Some(rerun(1)));
        assert_eq!(runs[2], ok(3.0));
    }

    /// The second patient in the order after a capped first one keeps no result of its own, so
    /// a refused patient after a capped one keeps its failure (`marker` None).
    #[test]
    fn a_refused_patient_keeps_its_failure() {
        let order = [0, 1];
        let spec = Speculation::new(1, &order);
        let mut runs = vec![capped(), Some(Err("refused".into()))];
        spec.settle(0, &mut runs, |_| None, |_| unreachable!());
        assert_eq!(runs[1], Some(Err("refused".into())));
    }
}
