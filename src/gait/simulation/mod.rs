//! The closed loop of \[G\]: oscillator → impedance-controlled human–robot leg → once-per-cycle
//! waveform adaptation (G9–G11) and once-per-window period adaptation (G12–G15), integrated by
//! the fixed-step RK4 core with both adaptations as events between steps.
//!
//! State x = [φ, y_hip, z_hip, y_knee, z_knee, q1, q2, q̇1, q̇2].
//!
//! The loop is written once over the lane type ([`crate::core::lanes`]) and run by
//! [`core::stream_lanes`]: [`simulate`] is the one-lane instance; [`simulate_batch`] runs
//! configurations with one time step in lockstep, each for its own duration: the continuous dynamics and every step's
//! bookkeeping (the open RRMSE and period windows' sums, the test for a cycle's or window's
//! end, a runaway) in lane arithmetic, each lane's discrete events (the cycle-end refit, the
//! period update, the closing of a window) lane by lane, only at the steps where they occur.
//!
//! The batch entry is here; what a run is made of (its signals, series, result and job) in
//! `run`, the step loop in `step`, a lane's discrete state in `lane`, the lockstep's start and a
//! lane's start and result in `lane_model`, the model and its fit in `model`, the desired signal
//! in `desired`, the spasm in `spasm`, and the samples the waveform adaptation reads in
//! [`super::cycle_samples`].

mod desired;
mod lane;
mod lane_model;
mod model;
mod run;
mod spasm;
mod step;

use std::marker::PhantomData;

use crate::core::cap::CapCheck;
use crate::core::{self, BatchModel, Real};

use super::config::GaitConfig;
use lane::Lane;
pub use model::GaitModel;
use run::N;
pub use run::{initial_weights, GaitRun, JointSeries, Signals, TimeSeries};
pub(super) use run::{steps, GaitJob};
use step::GaitSim;

/// Simulate one run of the gait system. Fails on input that cannot be simulated: a desired
/// trajectory CSV that cannot be read, or limits that no reference can meet (a [`ConfigError`]).
///
/// [`ConfigError`]: crate::config::ConfigError
pub fn simulate(cfg: &GaitConfig, record: bool) -> anyhow::Result<GaitRun> {
    let model = GaitModel::new(cfg)?;
    simulate_model(&model, record)
}

/// Simulate with a prebuilt model: the one-lane instance of the batch loop.
pub fn simulate_model(model: &GaitModel, record: bool) -> anyhow::Result<GaitRun> {
    // the one-lane instance of the batch kernel, compiled with FMA where the CPU has it (the
    // fused multiply-adds of sin_cos inline, not libm calls; the same bits either way)
    simulate_models_batch(&[model], record, 1)
        .pop()
        .expect("one run per model")
}

/// What the lanes of a lockstep share: the time step `dt` (its bits). Everything else —
/// the duration, gains, leg and patient, oscillator, fit method and limits, desired and initial
/// trajectories, spasm, period source and window count — may differ lane by lane.
fn lockstep_key(cfg: &GaitConfig) -> u64 {
    cfg.dt.to_bits()
}

/// Simulate a batch of configurations without recording, up to `width` (1, 2, 4 or 8, see
/// [`crate::core::LANE_WIDTHS`]) in lockstep at a time; result `i` is bit for bit
/// `simulate(cfgs[i], false)`. The runs stream through the lanes ([`crate::core::stream`]):
/// those of one time step (`lockstep_key`) share a lockstep, the longest first, and a lane
/// whose run ends (its duration, a runaway) takes the next run at once while the others go on.
pub fn simulate_batch(cfgs: &[&GaitConfig], width: usize) -> Vec<anyhow::Result<GaitRun>> {
    simulate_batch_capped(cfgs, width, &[])
}

/// [`simulate_batch`] with a cap rule per configuration (`caps[i]` for `cfgs[i]`; missing:
/// none): a lane whose rule fires at a reference cycle's end stops there
/// ([`crate::core::cap`]), its run marked [`GaitRun::capped`]; every other lane is bit for bit
/// its uncapped run.
pub fn simulate_batch_capped(
    cfgs: &[&GaitConfig],
    width: usize,
    caps: &[Option<&CapCheck<'_>>],
) -> Vec<anyhow::Result<GaitRun>> {
    let models: Vec<anyhow::Result<GaitModel>> = cfgs.iter().map(|c| GaitModel::new(c)).collect();
    let (built, rules): (Vec<&GaitModel>, Vec<Option<&CapCheck>>) = models
        .iter()
        .enumerate()
        .filter_map(|(i, m)| Some((m.as_ref().ok()?, caps.get(i).copied().flatten())))
        .unzip();
    let mut runs = simulate_models_capped(&built, &rules, false, width).into_iter();
    models
        .into_iter()
        .map(|m| match m {
            Ok(_) => runs.next().expect("a run per model"),
            Err(e) => Err(e),
        })
        .collect()
}

/// [`simulate_batch`] of prebuilt models, recording each lane's time series with `record`:
/// result `i` is bit for bit [`simulate_model`]`(models[i], record)`.
pub fn simulate_models_batch(
    models: &[&GaitModel],
    record: bool,
    width: usize,
) -> Vec<anyhow::Result<GaitRun>> {
    simulate_models_capped(models, &[], record, width)
}

/// [`simulate_models_batch`] with a cap rule per model (missing: none): the rule travels
/// with its run through the lanes.
fn simulate_models_capped<'m>(
    models: &[&'m GaitModel],
    caps: &[Option<&'m CapCheck<'m>>],
    record: bool,
    width: usize,
) -> Vec<anyhow::Result<GaitRun>> {
    let jobs = models
        .iter()
        .enumerate()
        .map(|(i, &m)| {
            let cap = caps.get(i).copied().flatten();
            (lockstep_key(&m.cfg), (), steps(&m.cfg), (m, cap))
        })
        .collect();
    let batch = GaitBatch {
        record,
        _models: PhantomData,
    };
    core::run_batch(&batch, jobs, width)
}

/// The gait as a [`BatchModel`]: a job is a model and its cap rule.
struct GaitBatch<'m> {
    record: bool,
    _models: PhantomData<&'m ()>,
}

impl<'m> BatchModel<N> for GaitBatch<'m> {
    type Job = GaitJob<'m>;
    type Result = anyhow::Result<GaitRun>;
    type Lanes<F: Real> = GaitSim<'m, F>;
    fn lanes<F: Real>(&self, &(first, _): &GaitJob<'m>) -> GaitSim<'m, F> {
        match Lane::new(first, self.record) {
            Ok(lane) => GaitSim::new(lane, self.record),
            // The first job fails at its start too; any lane of a model that fits will do
            // until then (a lane is never stepped before its job starts).
            Err(_) => GaitSim::new(Lane::blank(first, self.record), self.record),
        }
    }
    fn dt(&self, (first, _): &GaitJob<'m>) -> f64 {
        first.cfg.dt
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::config::Condition;

    /// Everything a run reports and records, exactly: the metrics JSON, the weights after every
    /// cycle, and the time series' t, φ, Ω and the hip's q.
    fn fingerprint(r: &GaitRun) -> String {
        let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let ts = r.timeseries.as_ref().expect("recorded");
        format!(
            "{}\n{:?}\n{:?}",
            serde_json::to_string(&r.metrics).unwrap(),
            r.weight_history
                .iter()
                .map(|[h, k]| (bits(h), bits(k)))
                .collect::<Vec<_>>(),
            [&ts.t, &ts.phi, &ts.omega, &ts.joints[0].q].map(|v| bits(v)),
        )
    }

    /// One lockstep of four lanes of four durations (and gains), recording: each lane equals
    /// its one-lane run bit for bit, its series, cycles and metrics ending at its own end while
    /// the longer lanes go on.
    #[test]
    fn one_lockstep_of_different_durations_equals_the_one_lane_runs() {
        let models: Vec<GaitModel> = [(3.0, 0.2), (6.0, 0.5), (4.5, 0.8), (5.2, 0.35)]
            .iter()
            .map(|&(duration, k_s)| {
                let mut c = Condition::Three.config();
                c.duration = duration;
                c.waveform.gains.hip.k_s = k_s;
                GaitModel::new(&c).unwrap()
            })
            .collect();
        let refs: Vec<&GaitModel> = models.iter().collect();
        let one: Vec<String> = refs
            .iter()
            .map(|m| fingerprint(&simulate_model(m, true).unwrap()))
            .collect();
        for (width, lanes) in [(4, 0..4), (2, 0..2), (2, 2..4)] {
            let got = simulate_models_batch(&refs[lanes.clone()], true, width);
            for (r, i) in got.iter().zip(lanes.clone()) {
                let r = r.as_ref().unwrap();
                let ts = r.timeseries.as_ref().unwrap();
                assert_eq!(ts.t.len(), steps(&models[i].cfg) + 1, "run {i}");
                assert_eq!(fingerprint(r), one[i], "run {i} at width {width}");
            }
        }
    }
}
