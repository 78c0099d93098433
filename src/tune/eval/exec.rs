//! Running an evaluator's configurations: each point's patients configured (the same
//! validation as `--set`), their cap rules ([`crate::tune::bound`]), the (item, patient) runs in
//! chunks of the lane width through [`crate::tune::System::run_batch_capped`], the chunks in
//! parallel on the current rayon pool, a panicking model turned into a failed evaluation.

use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;
use serde_json::Value;

use super::speculate::{is_capped, Speculation};
use super::Evaluator;
use crate::config::Origin;
use crate::core::cap::CapCheck;
use crate::tune::bound::CapRule;
use crate::tune::log::Record;
use crate::tune::population::{Aggregate, Patient};
use crate::tune::schema::Schema;
use crate::tune::score::score;
use crate::Config;

impl Evaluator<'_> {
    /// Build one patient's configuration with the parameter values. A refused configuration is
    /// `Err`.
    pub(super) fn configure(
        &self,
        pi: usize,
        patient: &Patient,
        values: &[f64],
    ) -> Result<Config, String> {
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

    /// Run a chunk of configurations through [`crate::tune::System::run_batch_capped`] at
    /// `lanes`. A failed run and a panicking model are `Err`; if the batch panics, its
    /// configurations are run again one by one so that only the panicking one fails.
    pub(super) fn run_chunk(
        &self,
        configs: &[&Config],
        caps: &[Option<&CapCheck<'_>>],
    ) -> Vec<Result<Value, String>> {
        let system = &*self.study.system;
        let text = |r: anyhow::Result<Value>| r.map_err(|e| format!("{e:#}"));
        match catch(|| system.run_batch_capped(configs, self.lanes, caps)) {
            Ok(runs) => runs.into_iter().map(text).collect(),
            Err(_) if configs.len() > 1 => configs
                .iter()
                .map(|c| catch(|| system.run(c)).and_then(text))
                .collect(),
            Err(e) => vec![Err(e)],
        }
    }

    /// The simulated seconds of a full evaluation of `values`: its patients' full runs, where
    /// the model knows them (0 where it does not, or the configuration is refused).
    pub fn full_seconds(&self, values: &[f64]) -> f64 {
        self.patients()
            .iter()
            .enumerate()
            .filter_map(|(pi, p)| self.configure(pi, p, values).ok())
            .filter_map(|c| self.study.system.duration(&c))
            .fold(0.0, |a, b| a + b)
    }

    /// The simulated seconds a record took: a capped one's part run
    /// ([`super::super::log::CapInfo::at`]), else its full runs ([`Evaluator::full_seconds`]).
    pub fn simulated_seconds(&self, record: &Record) -> f64 {
        record
            .cap
            .map_or_else(|| self.full_seconds(&record.params), |c| c.at)
    }

    /// The study's patients (one without overrides when it has none).
    pub(super) fn patients(&self) -> std::borrow::Cow<'_, [Patient]> {
        if self.study.patients.is_empty() {
            vec![Vec::new()].into()
        } else {
            self.study.patients.as_slice().into()
        }
    }

    /// Run the items' (item, patient) configurations in a slice per thread (or two) through the
    /// lanes, the slices in parallel on the current rayon pool, and call `done(index, record)`
    /// for each item as soon
    /// as all its patients have run (from the worker that finished it).
    pub(super) fn evaluate_items(
        &self,
        items: &[super::Item],
        done: impl Fn(usize, Record) -> anyhow::Result<()> + Sync,
    ) -> anyhow::Result<()> {
        let patients = self.patients();
        let schema = &self.study.schema;
        let t0 = Instant::now();
        // Every item's patients; the refused configurations fail at once.
        let mut slots: Vec<Slot> = Vec::with_capacity(items.len());
        let mut jobs: Vec<Job> = Vec::new();
        for (ii, &(_, values, cap)) in items.iter().enumerate() {
            let mut slot = Slot {
                runs: vec![None; patients.len()],
                left: patients.len(),
                seconds: 0.0,
            };
            for (pi, patient) in patients.iter().enumerate() {
                match self.configure(pi, patient, values) {
                    Ok(c) => jobs.push((ii, pi, c, self.cap_rule(schema, cap))),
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
        jobs.sort_by_key(|&(ii, pi, _, _)| (pi, ii));
        let setup = t0.elapsed().as_secs_f64() / items.len().max(1) as f64;
        let finish = |ii: usize, slot: Slot| {
            let runs = slot.runs.into_iter().map(|r| r.expect("run")).collect();
            let (id, values, _) = items[ii];
            done(
                ii,
                score(self.study, id, values, runs, setup + slot.seconds),
            )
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
        // lane taking the next run the moment its run ends or is capped, so the more runs a
        // slice holds the less a lane idles. One lane: a job at a time. (The results do not
        // depend on it: a run's cap rule travels with the run.) Patient by patient: an item one of
        // whose earlier patients was capped is decided (its aggregate is at least that bound,
        // or the penalty), and its later patients do not run; as that depends only on the
        // earlier patients' results, it does not depend on the threads.
        // The patients run in [`Evaluator::patient_order`]: the one that usually decides first.
        // When every run has a thread of its own (a solver's one point, a polish), the
        // patients run side by side instead, a run per thread, and are settled in that order
        // ([`Speculation`]): the same records.
        let threads = if self.inline {
            1
        } else {
            rayon::current_num_threads().max(1)
        };
        let slices = if threads == 1 { 1 } else { 2 * threads };
        let np = patients.len();
        let order = self.patient_order(np);
        let speculate = self.capping && np > 1 && threads > 1 && jobs.len() <= threads;
        let passes: Vec<&[usize]> = if speculate {
            vec![&order[..]]
        } else {
            order.chunks(1).collect()
        };
        let spec = speculate.then(|| Speculation::new(items.len(), &order));
        let marker = |job: &Job| {
            let of = self.study.system.duration(&job.2).unwrap_or(0.0);
            serde_json::json!({"status": "capped", "capped_at": 0.0, "duration": of})
        };
        // A speculative item's runs settled in the patients' order (a batch of at most one
        // run per thread: its jobs are found by a look through them).
        let settle = |ii: usize, slot: &mut Slot| {
            let Some(spec) = &spec else { return };
            let job = |p: usize| jobs.iter().find(|j| (j.0, j.1) == (ii, p));
            spec.settle(
                ii,
                &mut slot.runs,
                |p| job(p).map(marker),
                |p| {
                    let job = job(p).expect("a run that ran has its job");
                    let rule = job.3.as_ref().map(|r| move |m: &Value| r.stop(m));
                    let cap = rule.as_ref().map(|f| f as &CapCheck);
                    self.run_chunk(&[&job.2], &[cap]).pop().expect("one run")
                },
            );
        };
        for (k, pass) in passes.iter().enumerate() {
            let earlier = &order[..k];
            let mut group: Vec<&Job> = Vec::new();
            for job in pass
                .iter()
                .flat_map(|&p| jobs.iter().filter(move |j| j.1 == p))
            {
                let decided = self.capping && {
                    let slots = slots.lock().unwrap();
                    earlier.iter().any(|&q| is_capped(&slots[job.0].runs[q]))
                };
                if !decided {
                    group.push(job);
                    continue;
                }
                let finished = {
                    let mut slots = slots.lock().unwrap();
                    let slot = &mut slots[job.0];
                    slot.runs[job.1] = Some(Ok(marker(job)));
                    slot.left -= 1;
                    (slot.left == 0).then(|| std::mem::take(slot))
                };
                if let Some(slot) = finished {
                    finish(job.0, slot)?;
                }
            }
            let chunk = if self.lanes > 1 {
                group.len().div_ceil(slices).max(1)
            } else {
                1
            };
            let work = |chunk: &[&Job]| {
                let t = Instant::now();
                let configs: Vec<&Config> = chunk.iter().map(|j| &j.2).collect();
                let spec = spec.as_ref();
                let rules: Vec<_> = chunk
                    .iter()
                    .map(|&&(ii, pi, _, ref rule)| {
                        rule.as_ref().map(move |r| {
                            move |m: &Value| match spec {
                                Some(spec) => spec.stop(ii, pi, r, m),
                                None => r.stop(m),
                            }
                        })
                    })
                    .collect();
                let caps: Vec<Option<&CapCheck>> = rules
                    .iter()
                    .map(|r| r.as_ref().map(|f| f as &CapCheck))
                    .collect();
                let runs = self.run_chunk(&configs, &caps);
                let share = t.elapsed().as_secs_f64() / chunk.len() as f64;
                let mut finished = Vec::new();
                {
                    let mut slots = slots.lock().unwrap();
                    for (&&(ii, pi, _, _), run) in chunk.iter().zip(runs) {
                        let slot = &mut slots[ii];
                        slot.runs[pi] = Some(run);
                        slot.seconds += share;
                        slot.left -= 1;
                        if slot.left == 0 {
                            finished.push((ii, std::mem::take(slot)));
                        }
                    }
                }
                finished.into_iter().try_for_each(|(ii, mut slot)| {
                    settle(ii, &mut slot);
                    finish(ii, slot)
                })
            };
            // On the calling thread (one thread, no pool to hand the work to), or a chunk per
            // task of the current rayon pool; the records are the same.
            let done: Vec<anyhow::Result<()>> = if self.inline {
                group.chunks(chunk).map(work).collect()
            } else {
                group.par_chunks(chunk).map(work).collect()
            };
            done.into_iter().collect::<anyhow::Result<()>>()?;
        }
        Ok(())
    }

    /// The stop rule of one patient's run of an item capped at `cap` (None: only the runs
    /// infeasible for sure stop), or None when capping is off or nothing could stop it. A
    /// patient's run is capped at the item's cap when its own bound decides the aggregate:
    /// one patient, or the `worst`; a `mean` or `cvar` needs every patient and is not capped
    /// by value.
    pub(super) fn cap_rule<'a>(
        &'a self,
        schema: &'a Schema,
        cap: Option<f64>,
    ) -> Option<CapRule<'a>> {
        if !self.capping {
            return None;
        }
        let study = self.study;
        let single = study.objectives.len() == 1
            && study
                .population
                .as_ref()
                .is_none_or(|p| p.aggregate == Aggregate::Worst);
        let cap = cap.filter(|_| single).filter(|c| !c.is_nan());
        let bounded = |m: &str| schema.partial(m).is_some();
        let by_value =
            cap.is_some() && study.objectives[0].terms.iter().all(|t| bounded(&t.metric));
        let by_constraint = study.constraints.iter().any(|c| bounded(&c.metric));
        (by_value || by_constraint).then_some(CapRule {
            schema,
            objectives: &study.objectives,
            constraints: &study.constraints,
            penalty: study.penalty,
            cap: cap.filter(|_| by_value),
        })
    }
}

/// One (item, patient) run: its indices, configuration and cap rule.
type Job<'a> = (usize, usize, Config, Option<CapRule<'a>>);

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
