//! The closed-loop body-weight-support simulation of \[B\]: the plant of `docs/model.md` §2 integrated
//! by RK4 at its own step through [`crate::core::stream_lanes`], the three controllers of
//! §3 sampled at their own rate with zero-order hold, the safety monitor (B11–B14) and the
//! metrics, for one scenario. One configuration ([`simulate`]) is the one-lane instance of the
//! batch ([`simulate_batch`]): the plants of a batch are integrated in lockstep, each lane with
//! its own parameters, scenario and time, and the control tick — controllers, safety, metrics —
//! runs in lockstep too, masked per lane; a lane whose run ends takes the next run of the
//! batch on the next tick ([`crate::core::stream`]).

//!
//! The batch entry is here; what a run is made of (its series, result and job) in `run`, the
//! step loop (the plant, the control tick) in `step`, a lane's setup, start and result in
//! `lane`, the patient's motion per lane in `inputs`.

use std::marker::PhantomData;
use std::sync::Arc;

use super::config::{Bounds, BwsConfig, Switching};
use super::motion_table::MotionTable;
use super::plant::N;
use super::scenario::{CsvError, Scenario};
use crate::core::cap::CapCheck;
use crate::core::{run_batch, BatchModel, Real};
pub(super) use run::BwsJob;
pub use run::{BwsRun, BwsSeries};
use step::Loop;

mod inputs;
mod lane;
mod run;
mod step;

/// Simulate the configured scenario; with `record` the time series is kept (one row per control
/// tick). Divergence is reported in the metrics, never as a panic or NaN figures; the only error
/// is an unreadable CSV patient motion.
pub fn simulate(cfg: &BwsConfig, record: bool) -> Result<BwsRun, CsvError> {
    let scenario = Scenario::new(cfg)?;
    Ok(simulate_scenario(
        cfg,
        &scenario,
        cfg.scenario.kind.name(),
        record,
    ))
}

/// Simulate a scenario built elsewhere (e.g. the coupled gait of [`crate::full`]) with the
/// plant, controllers and safety of `cfg`; `name` is the scenario's name in the metrics.
/// `cfg.scenario` is not read.
pub fn simulate_scenario(cfg: &BwsConfig, scenario: &Scenario, name: &str, record: bool) -> BwsRun {
    // The one-lane instance of the batch kernel (compiled with FMA where the CPU has it).
    run_jobs(&[(cfg, scenario, name, None)], 1, record)
        .pop()
        .expect("one run")
}

/// One run of a batch: its configuration, scenario, scenario name and cap rule.
type Run<'a> = (
    &'a BwsConfig,
    &'a Scenario,
    &'a str,
    Option<&'a CapCheck<'a>>,
);

/// The plant step's bits, the steps per control tick, position control on, the switching
/// function and the bounds.
type LockstepKey = (u64, usize, bool, Switching, Bounds);

/// What a batch must share to run in lockstep: the plant step, the plant steps per control
/// tick, the winch brake (position control off), the switching function and the bounds of the
/// sliding-mode laws. The scenario (motion, pretension, start height, duration) is per lane.
fn lockstep_key(cfg: &BwsConfig) -> LockstepKey {
    (
        cfg.control.plant_step.to_bits(),
        cfg.control.steps_per_tick().unwrap_or(1),
        cfg.position_control.enabled,
        cfg.control.switching,
        cfg.control.bounds,
    )
}

/// Simulate a batch of configurations, up to `width` (1, 2, 4 or 8, [`crate::core::lanes`]) in
/// lockstep: result `i` is bit for bit [`simulate`]`(cfgs[i], false)`. The runs stream through
/// the lanes ([`crate::core::stream`]): grouped by what the lockstep shares
/// (`lockstep_key`), the runs of one scenario together and the longest first, a lane taking
/// the next run the moment its run ends. No time series is recorded.
pub fn simulate_batch(cfgs: &[&BwsConfig], width: usize) -> Vec<Result<BwsRun, CsvError>> {
    simulate_batch_capped(cfgs, width, &[])
}

/// [`simulate_batch`] with a cap rule per configuration (`caps[i]` for `cfgs[i]`; missing:
/// none): a lane whose rule fires stops there ([`crate::core::cap`]), its run marked
/// [`BwsRun::capped`], and takes the next run at once; every other run is bit for bit its
/// uncapped run. The rule and the cap state belong to the run, not to the lane.
pub fn simulate_batch_capped(
    cfgs: &[&BwsConfig],
    width: usize,
    caps: &[Option<&CapCheck<'_>>],
) -> Vec<Result<BwsRun, CsvError>> {
    let scenarios: Vec<Result<Scenario, CsvError>> =
        cfgs.iter().map(|c| Scenario::new(c)).collect();
    let runs: Vec<Run> = cfgs
        .iter()
        .zip(&scenarios)
        .enumerate()
        .filter_map(|(i, (c, sc))| {
            let cap = caps.get(i).copied().flatten();
            Some((*c, sc.as_ref().ok()?, c.scenario.kind.name(), cap))
        })
        .collect();
    let mut done = run_jobs(&runs, width, false).into_iter();
    scenarios
        .into_iter()
        .map(|sc| match sc {
            Ok(_) => Ok(done.next().expect("a run per scenario")),
            Err(e) => Err(e),
        })
        .collect()
}

/// The plant steps of a run of `cfg` on `scenario`: round(duration / plant step).
fn plant_steps(cfg: &BwsConfig, scenario: &Scenario) -> usize {
    (scenario.duration / cfg.control.plant_step).round() as usize
}

/// Simulate configurations each on its own scenario (the coupled gaits of [`crate::full`]),
/// up to `width` (1, 2, 4 or 8) in lockstep, each `(cfg, scenario, name)` as in
/// [`simulate_scenario`]: result `i` is bit for bit
/// [`simulate_scenario`]`(cfg, scenario, name, false)`. The lanes of a lockstep may run
/// different scenarios; they share the `lockstep_key`. No time series is recorded.
pub fn simulate_scenarios_batch(
    runs: &[(&BwsConfig, &Scenario, &str)],
    width: usize,
) -> Vec<BwsRun> {
    let runs: Vec<Run> = runs.iter().map(|&(c, s, n)| (c, s, n, None)).collect();
    run_jobs(&runs, width, false)
}

/// [`simulate_scenarios_batch`] with a cap rule per run (the fourth entry; `None`: none), as
/// [`simulate_batch_capped`]: a capped run is marked [`BwsRun::capped`], every other run is bit
/// for bit its uncapped run.
pub fn simulate_scenarios_batch_capped<'a>(
    runs: &[(
        &'a BwsConfig,
        &'a Scenario,
        &'a str,
        Option<&'a CapCheck<'a>>,
    )],
    width: usize,
) -> Vec<BwsRun> {
    run_jobs(runs, width, false)
}

/// The BWS as a [`BatchModel`].
struct BwsBatch<'a> {
    record: bool,
    _jobs: PhantomData<&'a ()>,
}

impl<'a> BatchModel<N> for BwsBatch<'a> {
    type Job = BwsJob<'a>;
    type Result = BwsRun;
    type Lanes<F: Real> = Loop<'a, F>;
    fn lanes<F: Real>(&self, first: &BwsJob<'a>) -> Loop<'a, F> {
        Loop::fresh(first, self.record).sys
    }
    fn dt(&self, first: &BwsJob<'a>) -> f64 {
        first.cfg.control.plant_step
    }
}

/// Stream `runs` through lanes of up to `width`; a walking scenario that two or more runs
/// share reads its motion from a table ([`MotionTable::shared`]), another one the table the
/// process keeps or builds once it recurs ([`MotionTable::reused`]).
fn run_jobs<'a>(runs: &[Run<'a>], width: usize, record: bool) -> Vec<BwsRun> {
    // Each run's scenario number: the first run's index with an equal scenario.
    let ids: Vec<usize> = (0..runs.len())
        .map(|i| {
            let s = runs[i].1;
            (0..i)
                .find(|&j| std::ptr::eq(runs[j].1, s) || *runs[j].1 == *s)
                .unwrap_or(i)
        })
        .collect();
    let mut tables: Vec<Option<Option<Arc<MotionTable>>>> = vec![None; runs.len()];
    let jobs = runs
        .iter()
        .enumerate()
        .map(|(i, &(cfg, scenario, name, cap))| {
            let steps = plant_steps(cfg, scenario);
            let id = ids[i];
            let dt = cfg.control.plant_step;
            let table = tables[id]
                .get_or_insert_with(|| {
                    if ids.iter().filter(|&&j| j == id).count() >= 2 || runs.len() == 1 {
                        MotionTable::shared(scenario, dt, steps)
                    } else {
                        MotionTable::reused(scenario, dt, steps)
                    }
                })
                .clone();
            let job = BwsJob {
                cfg,
                scenario,
                name,
                id,
                steps,
                table,
                cap,
            };
            (lockstep_key(cfg), id, steps, job)
        })
        .collect();
    let model = BwsBatch {
        record,
        _jobs: PhantomData,
    };
    run_batch(&model, jobs, width)
}
