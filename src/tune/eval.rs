//! The evaluator: turns parameter points into logged [`Record`]s.
//!
//! It builds each configuration from the study's base layers, the patient's overrides and the
//! parameter values (the same validation as `--set`), runs the system, scores objectives and
//! constraints, aggregates over the population, and appends the record to the log. Batches run
//! in parallel on the current rayon pool; results are collected in id order, and everything that
//! decides the study (ids, the points, the budget, the best point) depends only on that order —
//! never on scheduling.

use std::collections::{BTreeMap, HashMap};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde_json::Value;

use super::budget::{Budget, StopReason, Stopped};
use super::log::{EvalStatus, LogWriter, Record};
use super::population::Patient;
use super::progress::Progress;
use super::study::Study;
use crate::config::Origin;
use crate::Config;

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
}

/// Evaluates points of a study.
pub struct Evaluator<'s> {
    study: &'s Study,
    log: Option<Mutex<LogWriter>>,
    cache: HashMap<u64, Record>,
    budget: Budget,
    state: Mutex<State>,
    progress: Progress,
    /// Configurations run together in lockstep ([`crate::core::lanes`]): 1, 2 or 4.
    lanes: usize,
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
        }
    }

    /// Run `lanes` configurations at a time in lockstep (1: one by one; the default is the
    /// CPU's [`crate::core::lane_width`]). The records do not depend on it.
    pub fn with_lanes(mut self, lanes: usize) -> Self {
        self.lanes = lanes.max(1);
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
    }

    /// The study.
    pub fn study(&self) -> &Study {
        self.study
    }

    /// The budget.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }

    /// Start phase `phase` (0-based) with its own budget of `max` evaluations (`None`: only the
    /// study's): its ids follow the last record's, its records carry its number.
    pub fn begin_phase(&self, phase: u32, max: Option<u64>) {
        let mut s = self.state.lock().unwrap();
        let first = s.records.keys().next_back().map_or(0, |k| k + 1);
        let done = s.records.len() as u64;
        s.phase = phase;
        s.phase_first = first;
        s.next_id = first;
        s.phase_limit = max.map_or(u64::MAX, |m| done.saturating_add(m));
        s.phase_spent = false;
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
        ranked.sort_by(|a, b| {
            (a.status != EvalStatus::Ok)
                .cmp(&(b.status != EvalStatus::Ok))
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

    /// Build one patient's configuration with the parameter values. A refused configuration is
    /// `Err`.
    fn configure(&self, pi: usize, patient: &Patient, values: &[f64]) -> Result<Config, String> {
        let study = self.study;
        let mut layers = study.base.clone();
        for (k, v) in patient {
            layers
                .set_value(k, v.clone(), Origin::Preset(format!("patient {pi}")))
                .map_err(|e| e.to_string())?;
        }
        for (p, v) in study.space.params.iter().zip(values) {
            layers
                .set_value(&p.key, p.toml(*v), Origin::Preset("study parameter".into()))
                .map_err(|e| e.to_string())?;
        }
        layers.build().map_err(|e| e.to_string())
    }

    /// Run a chunk of configurations through [`System::run_batch`] at `lanes`. A failed
    /// run and a panicking model are `Err`; if the batch panics, its configurations are run
    /// again one by one so that only the panicking one fails.
    fn run_chunk(&self, configs: &[&Config]) -> Vec<Result<Value, String>> {
        let system = &*self.study.system;
        let text = |r: anyhow::Result<Value>| r.map_err(|e| format!("{e:#}"));
        match catch(|| system.run_batch(configs, self.lanes)) {
            Ok(runs) => runs.into_iter().map(text).collect(),
            Err(_) if configs.len() > 1 => configs
                .iter()
                .map(|c| catch(|| system.run(c)).and_then(text))
                .collect(),
            Err(e) => vec![Err(e)],
        }
    }

    /// The study's patients (one without overrides when it has none).
    fn patients(&self) -> std::borrow::Cow<'_, [Patient]> {
        if self.study.patients.is_empty() {
            vec![Vec::new()].into()
        } else {
            self.study.patients.as_slice().into()
        }
    }

    /// Run one point (configuration values) and score it; no logging.
    pub fn evaluate(&self, id: u64, values: &[f64]) -> Record {
        let out = Mutex::new(None);
        self.evaluate_items(&[(id, values)], |_, r| {
            *out.lock().unwrap() = Some(r);
            Ok(())
        })
        .expect("no logging");
        out.into_inner().unwrap().expect("one record")
    }

    /// Run the items' (item, patient) configurations in a slice per thread (or two) through the
    /// lanes, the slices in parallel on the current rayon pool, and call `done(index, record)`
    /// for each item as soon
    /// as all its patients have run (from the worker that finished it).
    fn evaluate_items(
        &self,
        items: &[(u64, &[f64])],
        done: impl Fn(usize, Record) -> anyhow::Result<()> + Sync,
    ) -> anyhow::Result<()> {
        let patients = self.patients();
        let t0 = Instant::now();
        // Every item's patients; the refused configurations fail at once.
        let mut slots: Vec<Slot> = Vec::with_capacity(items.len());
        let mut jobs: Vec<(usize, usize, Config)> = Vec::new();
        for (ii, (_, values)) in items.iter().enumerate() {
            let mut slot = Slot {
                runs: vec![None; patients.len()],
                left: patients.len(),
                seconds: 0.0,
            };
            for (pi, patient) in patients.iter().enumerate() {
                match self.configure(pi, patient, values) {
                    Ok(c) => jobs.push((ii, pi, c)),
                    Err(e) => {
                        slot.runs[pi] = Some(Err(e));
                        slot.left -= 1;
                    }
                }
            }
            slots.push(slot);
        }
        // Patient-major: a chunk holds the same patient (the same scenario, typically) of
        // consecutive items, so that a batch simulator can run it in one lockstep group.
        jobs.sort_by_key(|&(ii, pi, _)| (pi, ii));
        let setup = t0.elapsed().as_secs_f64() / items.len().max(1) as f64;
        let finish = |ii: usize, slot: Slot| {
            let runs = slot.runs.into_iter().map(|r| r.expect("run")).collect();
            let (id, values) = items[ii];
            done(ii, self.score(id, values, runs, setup + slot.seconds))
        };
        // Items none of whose patients run (all refused) are done now.
        for (ii, slot) in slots.iter_mut().enumerate() {
            if slot.left == 0 {
                finish(ii, std::mem::take(slot))?;
            }
        }
        let slots = Mutex::new(slots);
        // In lanes, one slice of the jobs per thread (two per thread with several, for the
        // pool to even them out): a batch simulator streams its slice through its lanes, a
        // lane taking the next run the moment its run ends, so the more runs a slice holds the
        // less a lane idles. One lane: a job at a time. (The results do not depend on it.)
        let threads = rayon::current_num_threads().max(1);
        let slices = if threads == 1 { 1 } else { 2 * threads };
        let chunk = if self.lanes > 1 {
            jobs.len().div_ceil(slices).max(1)
        } else {
            1
        };
        jobs.par_chunks(chunk)
            .map(|chunk| {
                let t = Instant::now();
                let configs: Vec<&Config> = chunk.iter().map(|j| &j.2).collect();
                let runs = self.run_chunk(&configs);
                let share = t.elapsed().as_secs_f64() / chunk.len() as f64;
                let mut finished = Vec::new();
                {
                    let mut slots = slots.lock().unwrap();
                    for (&(ii, pi, _), run) in chunk.iter().zip(runs) {
                        let slot = &mut slots[ii];
                        slot.runs[pi] = Some(run);
                        slot.seconds += share;
                        slot.left -= 1;
                        if slot.left == 0 {
                            finished.push((ii, std::mem::take(slot)));
                        }
                    }
                }
                finished
                    .into_iter()
                    .try_for_each(|(ii, slot)| finish(ii, slot))
            })
            .collect::<Vec<anyhow::Result<()>>>()
            .into_iter()
            .collect()
    }

    /// Score one point from its patients' runs (in patient order); `wall_time` in seconds.
    fn score(
        &self,
        id: u64,
        values: &[f64],
        runs: Vec<Result<Value, String>>,
        wall_time: f64,
    ) -> Record {
        let study = self.study;
        let mut status = EvalStatus::Ok;
        let mut message: Option<String> = None;
        let mut per_obj: Vec<Vec<f64>> = vec![Vec::new(); study.objectives.len()];
        let mut sums: BTreeMap<String, (f64, usize, bool)> = BTreeMap::new();
        let worsen =
            |s: EvalStatus, m: String, status: &mut EvalStatus, message: &mut Option<String>| {
                if s > *status {
                    *status = s;
                    *message = Some(m);
                }
            };
        for (pi, run) in runs.into_iter().enumerate() {
            let who = if study.patients.is_empty() {
                String::new()
            } else {
                format!("patient {pi}: ")
            };
            let metrics = match run {
                Ok(m) => m,
                Err(e) => {
                    worsen(
                        EvalStatus::Failed,
                        format!("{who}{e}"),
                        &mut status,
                        &mut message,
                    );
                    continue;
                }
            };
            flatten(&metrics, "", &mut sums);
            match metrics.get("status").and_then(Value::as_str) {
                Some("ok") => {}
                Some(s) => {
                    let at = metrics.get("diverged_at").and_then(Value::as_f64);
                    let s = if s == "diverged" {
                        EvalStatus::Diverged
                    } else {
                        EvalStatus::Failed
                    };
                    let m = match at {
                        Some(t) => format!("{who}diverged at t = {t} s"),
                        None => format!("{who}status {s}"),
                    };
                    worsen(s, m, &mut status, &mut message);
                    continue;
                }
                None => {
                    worsen(
                        EvalStatus::Failed,
                        format!("{who}metrics without status"),
                        &mut status,
                        &mut message,
                    );
                    continue;
                }
            }
            for (o, acc) in study.objectives.iter().zip(per_obj.iter_mut()) {
                match o.eval(&metrics) {
                    Ok(v) if v.is_finite() => acc.push(v),
                    Ok(v) => worsen(
                        EvalStatus::Failed,
                        format!("{who}objective {} = {v}", o.name),
                        &mut status,
                        &mut message,
                    ),
                    Err(e) => worsen(
                        EvalStatus::Failed,
                        format!("{who}objective {}: {e}", o.name),
                        &mut status,
                        &mut message,
                    ),
                }
            }
            for c in &study.constraints {
                match c.violated(&metrics) {
                    Ok(None) => {}
                    Ok(Some(why)) => worsen(
                        EvalStatus::Infeasible,
                        format!("{who}{why}"),
                        &mut status,
                        &mut message,
                    ),
                    Err(e) => worsen(
                        EvalStatus::Failed,
                        format!("{who}constraint {}: {e}", c.label()),
                        &mut status,
                        &mut message,
                    ),
                }
            }
        }
        let objectives = if status == EvalStatus::Ok {
            per_obj
                .iter()
                .map(|v| match &study.population {
                    Some(p) => p.aggregate(v),
                    None => v[0],
                })
                .collect()
        } else {
            vec![study.penalty; study.objectives.len()]
        };
        let metrics = sums
            .into_iter()
            .map(|(k, (s, n, missing))| (k, (!missing && n > 0).then(|| s / n as f64)))
            .collect();
        Record {
            restart: None,
            phase: 0,
            id,
            params: values.to_vec(),
            status,
            message,
            objectives,
            metrics,
            wall_time,
        }
    }

    /// Evaluate `(id, values)` items (cached ones taken from the resumed log): their (item,
    /// patient) configurations run `lanes` at a time through `System::run_batch`, the chunks in
    /// parallel; each new record is logged as soon as all its patients have run. Returns the
    /// records in input order.
    pub fn run_batch(&self, items: &[(u64, Vec<f64>)]) -> anyhow::Result<Vec<Record>> {
        let phase = self.state.lock().unwrap().phase;
        let mut out: Vec<Option<Record>> = vec![None; items.len()];
        let mut new: Vec<(usize, (u64, &[f64]))> = Vec::new();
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
                None => new.push((k, (*id, values.as_slice()))),
            }
        }
        let fresh: Vec<(u64, &[f64])> = new.iter().map(|n| n.1).collect();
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
                s.best_seen = Some(s.best_seen.map_or(o, |b| b.min(o)));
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
            let better = match s.best {
                None => true,
                Some((b, bid)) => r.objectives[0] < b || (r.objectives[0] == b && r.id < bid),
            };
            if better {
                s.best = Some((r.objectives[0], r.id));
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
        if self.budget.out_of_time() {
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
        let records = self.run_batch(&items)?;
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

/// One item's runs as its chunks finish.
#[derive(Debug, Default)]
struct Slot {
    /// Patient by patient (None: not run yet).
    runs: Vec<Option<Result<Value, String>>>,
    /// Patients still running.
    left: usize,
    /// Its share of the chunks' wall time, s.
    seconds: f64,
}

/// Run `f`, a panic turned into the failure "the model panicked: …" (a failed evaluation, not
/// a failed study).
fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        format!("the model panicked: {what}")
    })
}

/// Flatten the numeric leaves of a metrics object into running sums (sum, count, any missing):
/// nested objects as `a.b`, arrays of numbers as `name.1`, `name.2`, … (1-based, e.g. the RRMSE
/// of each cycle).
fn flatten(v: &Value, prefix: &str, out: &mut BTreeMap<String, (f64, usize, bool)>) {
    if let Value::Object(o) = v {
        for (k, x) in o {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match x {
                Value::Number(n) => {
                    let e = out.entry(key).or_insert((0.0, 0, false));
                    match n.as_f64() {
                        Some(f) if f.is_finite() => {
                            e.0 += f;
                            e.1 += 1;
                        }
                        _ => e.2 = true,
                    }
                }
                Value::Null => {
                    out.entry(key).or_insert((0.0, 0, false)).2 = true;
                }
                Value::Object(_) => flatten(x, &key, out),
                Value::Array(a) if a.iter().all(|v| v.is_number() || v.is_null()) => {
                    // Per-cycle (per-window) values: one column per index, 1-based.
                    for (i, v) in a.iter().enumerate() {
                        let e = out
                            .entry(format!("{key}.{}", i + 1))
                            .or_insert((0.0, 0, false));
                        match v.as_f64() {
                            Some(f) if f.is_finite() => {
                                e.0 += f;
                                e.1 += 1;
                            }
                            _ => e.2 = true,
                        }
                    }
                }
                _ => {}
            }
        }
    }
}
