//! The evaluator: turns parameter points into logged [`Record`]s.
//!
//! It builds each configuration from the study's base layers, the patient's overrides and the
//! parameter values (the same validation as `--set`), runs the system, scores objectives and
//! constraints, aggregates over the population, and appends the record to the log. Batches run
//! in parallel on the current rayon pool; results are collected in id order, and everything that
//! decides the study (ids, the points, the budget, the best point) depends only on that order —
//! never on scheduling. The session (ids, phases, budget, log, best) is here; running the
//! configurations is `exec`, scoring them [`super::score`].

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;
use std::time::{Duration, Instant};

use super::budget::{Budget, StopReason, Stopped};
use super::log::{EvalStatus, LogWriter, Record};
use super::progress::Progress;
use super::study::Study;

mod exec;
mod speculate;

/// An item to evaluate: its id, its point (values) and its cap.
type Item<'a> = (u64, &'a [f64], Option<f64>);

#[derive(Debug, Default)]
struct State {
    records: BTreeMap<u64, Record>,
    next_id: u64,
    best: Option<(f64, u64)>,
    stop: Option<StopReason>,
    new: u64,
    /// The lowest first objective of any evaluation finished so far, for the progress bar
    /// (`best` is updated per batch, in id order).
    best_seen: Option<f64>,
    /// The running phase (0-based), written into its records.
    phase: u32,
    /// The first id of the running phase.
    phase_first: u64,
    /// The number of records at which the running phase's budget is spent.
    phase_limit: u64,
    /// The running phase's budget cut a batch.
    phase_spent: bool,
    /// The running phase's own wall-clock deadline.
    phase_deadline: Option<Instant>,
    /// The best points the later phases start from (0: none follows).
    keep: usize,
    /// How many finished records each patient decided ([`Record::decided_by`]).
    decisive: Vec<u64>,
}

/// Evaluates points of a study.
pub struct Evaluator<'s> {
    study: &'s Study,
    log: Option<Mutex<LogWriter>>,
    cache: HashMap<u64, Record>,
    budget: Budget,
    state: Mutex<State>,
    progress: Progress,
    /// Configurations run together in lockstep ([`crate::core::lanes`]): 1, 2, 4 or 8.
    lanes: usize,
    /// Stop runs once their answer is decided ([`super::bound`]; `--no-cap`: false).
    capping: bool,
    /// Run on the calling thread, as one thread, without a rayon pool ([`Evaluator::inline`]).
    inline: bool,
}

impl<'s> Evaluator<'s> {
    /// An evaluator appending to `log` (if any), with logged records `cache` from a resume.
    pub fn new(
        study: &'s Study,
        log: Option<LogWriter>,
        cache: Vec<Record>,
        budget: Budget,
        progress: Progress,
    ) -> Self {
        Evaluator {
            study,
            log: log.map(Mutex::new),
            cache: cache.into_iter().map(|r| (r.id, r)).collect(),
            budget,
            state: Mutex::new(State {
                phase_limit: u64::MAX,
                ..State::default()
            }),
            progress,
            lanes: crate::core::lane_width(),
            capping: true,
            inline: false,
        }
    }

    /// Cap runs (the default) or run every evaluation to its end (`--no-cap`). The study's
    /// points and best do not depend on it.
    pub fn with_capping(mut self, capping: bool) -> Self {
        self.capping = capping;
        self
    }

    /// Does capping apply (not `--no-cap`)?
    pub fn capping(&self) -> bool {
        self.capping
    }

    /// Run `lanes` configurations at a time in lockstep (1: one by one; the default is the
    /// CPU's [`crate::core::lane_width`]). The records do not depend on it.
    pub fn with_lanes(mut self, lanes: usize) -> Self {
        self.lanes = lanes.max(1);
        self
    }

    /// Run every batch on the calling thread, as one thread would (no rayon pool, so no hand-over
    /// to a worker and back: what one evaluation from Python costs beyond its runs). The
    /// records do not depend on it.
    pub fn inline(mut self) -> Self {
        self.inline = true;
        self
    }

    /// An evaluator of `study` with its own budget, no log and no progress output: for
    /// evaluations that are not part of a study's record (checks, sensitivity, library use).
    pub fn unlogged(study: &'s Study) -> Self {
        Self::new(
            study,
            None,
            Vec::new(),
            study.budget.start(u64::MAX),
            Progress::new(false, 0),
        )
        .with_capping(false)
    }

    /// The order in which an item's `n` patients run: those that decided the most finished
    /// records first ([`Record::decided_by`]), ties in patient order. Capping stops an item at
    /// the first run that decides it, and the later ones do not run, so the patient that is
    /// usually the worst goes first. It depends on the finished batches only.
    pub(super) fn patient_order(&self, n: usize) -> Vec<usize> {
        let s = self.state.lock().unwrap();
        let count = |p: usize| s.decisive.get(p).copied().unwrap_or(0);
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by_key(|&p| std::cmp::Reverse(count(p)));
        order
    }

    /// The study.
    pub fn study(&self) -> &Study {
        self.study
    }

    /// The budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }

    /// Start phase `phase` (0-based) with its own budget of `max` evaluations and `wall_clock`
    /// seconds (`None`: only the study's): its ids follow the last record's, its records carry
    /// its number. A phase resumed from a log that holds a later phase's records is held to
    /// the evaluations it logged, without a clock: it ended there (at its clock) when it ran.
    pub fn begin_phase(&self, phase: u32, max: Option<u64>, wall_clock: Option<f64>) {
        let mut s = self.state.lock().unwrap();
        let first = s.records.keys().next_back().map_or(0, |k| k + 1);
        let done = s.records.len() as u64;
        let ended = wall_clock.is_some() && self.cache.values().any(|r| r.phase > phase);
        let (max, wall_clock) = if ended {
            let logged = self.cache.values().filter(|r| r.phase == phase).count() as u64;
            (Some(max.map_or(logged, |m| m.min(logged))), None)
        } else {
            (max, wall_clock)
        };
        s.phase = phase;
        s.phase_first = first;
        s.next_id = first;
        s.phase_limit = max.map_or(u64::MAX, |m| done.saturating_add(m));
        s.phase_spent = false;
        s.phase_deadline = wall_clock
            .and_then(|w| Duration::try_from_secs_f64(w).ok())
            .and_then(|d| Instant::now().checked_add(d));
    }

    /// How many of the best points so far a later phase starts from (0: none follows): a
    /// solver's caps must leave them exact.
    pub fn set_keep(&self, k: usize) {
        self.state.lock().unwrap().keep = k;
    }

    /// [`Evaluator::set_keep`]'s value.
    pub fn keep(&self) -> usize {
        self.state.lock().unwrap().keep
    }

    /// The `k`-th lowest first objective of the `ok` records so far (of finished batches), if
    /// there are `k`: the cap of a sampling solver's next batch, which leaves the `k` best
    /// exact.
    pub fn kth_best_ok(&self, k: usize) -> Option<f64> {
        let s = self.state.lock().unwrap();
        let mut v: Vec<f64> = s
            .records
            .values()
            .filter(|r| r.status == EvalStatus::Ok)
            .map(|r| r.objectives[0])
            .collect();
        if v.len() < k.max(1) {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some(v[k.max(1) - 1])
    }

    /// The first id of the running phase.
    pub fn phase_first_id(&self) -> u64 {
        self.state.lock().unwrap().phase_first
    }

    /// The unit points of the `k` best records so far (feasible first, then by first objective,
    /// ties to the lowest id), best first: where a later phase starts.
    pub fn best_units(&self, k: usize) -> Vec<Vec<f64>> {
        let s = self.state.lock().unwrap();
        let mut ranked: Vec<&Record> = s.records.values().collect();
        // A capped record's objective is a bound: it ranks after every other (its true value
        // is no better than the cap it was stopped at, which the solver chose so).
        ranked.sort_by(|a, b| {
            (a.status == EvalStatus::Capped)
                .cmp(&(b.status == EvalStatus::Capped))
                .then((a.status != EvalStatus::Ok).cmp(&(b.status != EvalStatus::Ok)))
                .then(a.objectives[0].total_cmp(&b.objectives[0]))
                .then(a.id.cmp(&b.id))
        });
        ranked
            .iter()
            .take(k)
            .map(|r| self.study.space.to_unit(&r.params))
            .collect()
    }

    /// Every record so far, in id order.
    pub fn records(&self) -> Vec<Record> {
        self.state
            .lock()
            .unwrap()
            .records
            .values()
            .cloned()
            .collect()
    }

    /// Run one point (configuration values) and score it; no logging.
    pub fn evaluate(&self, id: u64, values: &[f64]) -> Record {
        self.evaluate_capped(id, values, None)
    }

    /// Run many points (`(id, values)`) and score them, through the lanes over the current
    /// rayon pool; no logging. The records in input order, each bit for bit what
    /// [`Evaluator::evaluate`] gives it (a lane's run is its one-lane run).
    pub fn evaluate_many(&self, items: &[(u64, Vec<f64>)]) -> Vec<Record> {
        let items: Vec<Item> = items
            .iter()
            .map(|(id, values)| (*id, values.as_slice(), None))
            .collect();
        self.records_of(&items)
    }

    /// The records of `items`, in their order ([`Evaluator::evaluate_items`], no logging).
    fn records_of(&self, items: &[Item]) -> Vec<Record> {
        let out: Vec<Mutex<Option<Record>>> = items.iter().map(|_| Mutex::new(None)).collect();
        self.evaluate_items(items, |k, r| {
            *out[k].lock().unwrap() = Some(r);
            Ok(())
        })
        .expect("no logging");
        out.into_iter()
            .map(|r| r.into_inner().unwrap().expect("one record per item"))
            .collect()
    }

    /// [`Evaluator::evaluate`], stopped once the first objective is known to be at least `cap`
    /// (or the run infeasible; with capping on): `eval --cap`.
    pub fn evaluate_capped(&self, id: u64, values: &[f64], cap: Option<f64>) -> Record {
        let mut records = self.records_of(&[(id, values, cap)]);
        records.pop().expect("one record")
    }

    /// Evaluate `(id, values)` items (cached ones taken from the resumed log): their (item,
    /// patient) configurations run `lanes` at a time through [`crate::tune::System::run_batch`], the chunks in
    /// parallel; each new record is logged as soon as all its patients have run. Returns the
    /// records in input order.
    pub fn run_batch(&self, items: &[(u64, Vec<f64>)]) -> anyhow::Result<Vec<Record>> {
        self.run_batch_capped(items, &[])
    }

    /// [`Evaluator::run_batch`] with a cap per item (`caps[k]` for `items[k]`; missing: none):
    /// the value the solver's next decision about it depends on ([`super::bound`]).
    pub fn run_batch_capped(
        &self,
        items: &[(u64, Vec<f64>)],
        caps: &[Option<f64>],
    ) -> anyhow::Result<Vec<Record>> {
        let phase = self.state.lock().unwrap().phase;
        let mut out: Vec<Option<Record>> = vec![None; items.len()];
        let mut new: Vec<(usize, Item)> = Vec::new();
        for (k, (id, values)) in items.iter().enumerate() {
            match self.cache.get(id) {
                Some(r) => {
                    let same = r.params.len() == values.len()
                        && r.params
                            .iter()
                            .zip(values)
                            .all(|(a, b)| a.to_bits() == b.to_bits());
                    if !same || r.phase != phase {
                        return Err(super::log::LogMismatch(format!(
                            "the log's evaluation {id} was at {:?} in phase {}, the study now \
                             asks for {:?} in phase {phase}: the log belongs to another study \
                             or version",
                            r.params, r.phase, values
                        ))
                        .into());
                    }
                    out[k] = Some(r.clone());
                }
                None => new.push((k, (*id, values.as_slice(), caps.get(k).copied().flatten()))),
            }
        }
        let fresh: Vec<Item> = new.iter().map(|n| n.1).collect();
        let records = Mutex::new(Vec::with_capacity(fresh.len()));
        self.evaluate_items(&fresh, |ii, mut r| {
            r.phase = phase;
            if let Some(log) = &self.log {
                log.lock().unwrap().write(&r)?;
            }
            let (done, best) = {
                let mut s = self.state.lock().unwrap();
                s.new += 1;
                let o = r.objectives[0];
                if r.status != EvalStatus::Capped {
                    s.best_seen = Some(s.best_seen.map_or(o, |b| b.min(o)));
                }
                (s.records.len() as u64 + s.new, s.best_seen)
            };
            self.progress.update(done, best);
            records.lock().unwrap().push((new[ii].0, r));
            Ok(())
        })?;
        for (k, r) in records.into_inner().unwrap() {
            out[k] = Some(r);
        }
        let out: Vec<Record> = out.into_iter().map(|r| r.expect("evaluated")).collect();
        let mut s = self.state.lock().unwrap();
        for r in &out {
            // A capped record is never the best: its true value is at least its cap.
            let better = r.status != EvalStatus::Capped
                && match s.best {
                    None => true,
                    Some((b, bid)) => r.objectives[0] < b || (r.objectives[0] == b && r.id < bid),
                };
            if better {
                s.best = Some((r.objectives[0], r.id));
            }
            if let Some(p) = r.decided_by {
                let p = p as usize;
                if s.decisive.len() <= p {
                    s.decisive.resize(p + 1, 0);
                }
                s.decisive[p] += 1;
            }
            s.records.insert(r.id, r.clone());
        }
        s.new = 0;
        if s.stop.is_none() && s.best.is_some_and(|b| self.budget.reached(b.0)) {
            s.stop = Some(StopReason::Target);
        }
        Ok(out)
    }

    /// Has the study been told to stop (target reached, budget or time exhausted)?
    pub fn stop_reason(&self) -> Option<StopReason> {
        let s = self.state.lock().unwrap();
        if let Some(r) = s.stop {
            return Some(r);
        }
        let done = s.records.len() as u64;
        if done >= self.budget.max_evaluations || done >= s.phase_limit || s.phase_spent {
            return Some(StopReason::MaxEvaluations);
        }
        if self.budget.interrupted() {
            return Some(StopReason::Interrupted);
        }
        if self.budget.out_of_time() || s.phase_deadline.is_some_and(|d| Instant::now() >= d) {
            return Some(StopReason::WallClock);
        }
        None
    }

    /// Note why the study stopped (first reason wins); a spent budget ends the running phase
    /// only (the study's budget is spent when its last phase's is).
    pub fn set_stop(&self, r: StopReason) {
        let mut s = self.state.lock().unwrap();
        if r == StopReason::MaxEvaluations {
            s.phase_spent = true;
        } else {
            s.stop.get_or_insert(r);
        }
    }

    /// For solver-driven studies: evaluate unit-cube points with fresh sequential ids, returning
    /// their first objective. Refuses with [`Stopped`] once the budget is exhausted; a batch that
    /// would overrun `max_evaluations` is cut and refused after its evaluated part is logged.
    /// `force`: ignore a reached target or wall-clock limit (for solver phases that cannot
    /// stop, such as Nelder–Mead's initial simplex).
    pub fn solver_batch(&self, units: &[Vec<f64>], force: bool) -> anyhow::Result<Vec<f64>> {
        self.solver_batch_capped(units, &[], force)
    }

    /// [`Evaluator::solver_batch`] with a cap per point (`caps[i]` for `units[i]`; missing:
    /// none): a capped point's objective is its bound, at least its cap.
    pub fn solver_batch_capped(
        &self,
        units: &[Vec<f64>],
        caps: &[Option<f64>],
        force: bool,
    ) -> anyhow::Result<Vec<f64>> {
        match self.stop_reason() {
            Some(StopReason::MaxEvaluations) => {
                return Err(Stopped(StopReason::MaxEvaluations).into())
            }
            Some(r) if !force => return Err(Stopped(r).into()),
            _ => {}
        }
        let (first, n) = {
            let mut s = self.state.lock().unwrap();
            let done = s.records.len() as u64;
            let remaining = self
                .budget
                .max_evaluations
                .min(s.phase_limit)
                .saturating_sub(done);
            let n = (units.len() as u64).min(remaining);
            let first = s.next_id;
            s.next_id += n;
            (first, n as usize)
        };
        let items: Vec<(u64, Vec<f64>)> = units[..n]
            .iter()
            .enumerate()
            .map(|(i, u)| (first + i as u64, self.study.space.to_values(u)))
            .collect();
        let records = self.run_batch_capped(&items, caps)?;
        if n < units.len() {
            self.set_stop(StopReason::MaxEvaluations);
            return Err(Stopped(StopReason::MaxEvaluations).into());
        }
        Ok(records.iter().map(|r| r.objectives[0]).collect())
    }

    /// Every record so far, in id order, and the final progress line.
    pub fn finish(self) -> Vec<Record> {
        let s = self.state.into_inner().unwrap();
        let best = s.best.map(|b| b.0);
        let n = s.records.len() as u64;
        self.progress.finish(n, best);
        s.records.into_values().collect()
    }
}
