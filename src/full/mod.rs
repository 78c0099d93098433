//! The full system (issue 7): the adapted gait of \[G\] drives the body-weight support of \[B\].
//!
//! One configuration ([`Config`]: `gait.*`, `bws.*`, `full.*`), one time base: the BWS clock t
//! runs from the start of its pretension; the gait starts at the end of pretension, gait time
//! t_g = t − t_pre. The coupling is **one-way by design**: the gait runs at its step (1 ms) and
//! its recorded joint trajectories become the patient motion x_p, z_p of the BWS (see
//! [`coupling`], equations (C1)–(C7)), interpolated by cubic Hermite between gait steps for the
//! BWS plant (RK4 at 2e-4 s) and its controllers (5 kHz). Nothing flows back, so the gait results
//! of a coupled run equal a gait-only run; the gait is therefore run to completion first and the
//! BWS second, in the same process, which is the same computation as interleaving them step by
//! step.
//!
//! As the gait period adapts (conditions 2 and 3) the BWS sees the rhythm change: the pelvis
//! bumps twice per oscillator cycle and the patient advances one stride per cycle.

pub mod config;
pub mod coupling;

use std::f64::consts::TAU;

use serde_json::json;

pub use config::{Config, FullConfig};
pub use coupling::Coupling;

use crate::bws::scenario::{Motion, Scenario};
use crate::bws::simulation::{simulate_scenario, simulate_scenarios_batch_capped};
use crate::bws::{BwsRun, Status};
use crate::core::cap::CapCheck;
use crate::gait::{self, GaitRun};

/// The coupling's own figures (the `coupling` object of `metrics.json`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CouplingMetrics {
    /// Stride length used, m.
    pub stride_length: f64,
    /// Mean hip height above the stance ankle, m.
    pub pelvis_mean: f64,
    /// Peak-to-peak pelvis height over the whole run, m.
    pub pelvis_peak_to_peak: f64,
    /// Peak-to-peak pelvis height over the last complete oscillator cycle, m.
    pub pelvis_peak_to_peak_last_cycle: Option<f64>,
    /// Local maxima of the pelvis height in the last complete cycle (2 in walking).
    pub pelvis_bumps_last_cycle: Option<usize>,
    /// Changes of the carrying leg per complete cycle, averaged (2 in walking).
    pub stance_changes_per_cycle: Option<f64>,
    /// Distance walked / gait duration, m/s.
    pub speed_mean: f64,
    /// Min forward speed after the onset, m/s.
    pub speed_min: f64,
    /// Max forward speed after the onset, m/s.
    pub speed_max: f64,
    /// Oscillator cycles completed.
    pub cycles: usize,
    /// BWS time at which the gait starts (the end of pretension; t = gait_start + t_g), s.
    pub gait_start: f64,
}

/// The coupled time series on the gait grid (BWS values sampled at the same instants).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FullSeries {
    /// BWS clock t = t_pre + t_g, s.
    pub t: Vec<f64>,
    /// Gait time t_g, s.
    pub t_gait: Vec<f64>,
    /// Oscillator phase φ, rad.
    pub phi: Vec<f64>,
    /// Ω, rad/s.
    pub omega: Vec<f64>,
    /// Leg A (the simulated leg) hip angle, rad.
    pub q_hip: Vec<f64>,
    /// Leg A knee, rad.
    pub q_knee: Vec<f64>,
    /// Leg B (half a cycle later) hip, rad.
    pub q_hip_b: Vec<f64>,
    /// Leg B knee, rad.
    pub q_knee_b: Vec<f64>,
    /// Carrying leg: 0 = A, 1 = B.
    pub stance: Vec<i64>,
    /// Hip height above the stance ankle h_p, m.
    pub pelvis: Vec<f64>,
    /// Patient x_p, z_p, m.
    pub x_p: Vec<f64>,
    /// z_p, m.
    pub z_p: Vec<f64>,
    /// Vertical force error F_r cos θ − F_d, N (None after the BWS stopped).
    pub force_error: Vec<Option<f64>>,
    /// Plate-2 position x_r, m.
    pub x_r: Vec<Option<f64>>,
    /// Plate-2 excursion x_r − x_r(t_pre), m.
    pub plate2_excursion: Vec<Option<f64>>,
    /// Rope angle θ, rad.
    pub theta: Vec<Option<f64>>,
}

/// One coupled run.
#[derive(Debug, Clone)]
pub struct FullRun {
    /// The gait run (its time series kept only when recording).
    pub gait: GaitRun,
    /// The BWS run on the coupled motion.
    pub bws: BwsRun,
    /// The coupling (patient motion, second leg, pelvis).
    pub coupling: Coupling,
    /// The coupling's figures.
    pub coupling_metrics: CouplingMetrics,
    /// The coupled series, when recorded.
    pub series: Option<FullSeries>,
}

impl FullRun {
    /// `"ok"` when the gait did not diverge and the BWS completed; else the BWS status or
    /// `"diverged"`.
    pub fn status(&self) -> &'static str {
        if !self.gait.metrics.ok() {
            return "diverged";
        }
        match self.bws.metrics.status {
            Status::Ok => "ok",
            Status::Diverged => "diverged",
            Status::Stopped => "stopped",
        }
    }

    /// The joint `metrics.json`: `{"status", "gait": …, "bws": …, "coupling": …}`.
    pub fn metrics_json(&self) -> serde_json::Value {
        json!({
            "status": self.status(),
            "gait": self.gait.metrics_json(),
            "bws": self.bws.to_json(),
            "coupling": serde_json::to_value(&self.coupling_metrics)
                .expect("coupling metrics serialise"),
        })
    }
}

/// Build the BWS scenario of a coupling: pretension from `cfg.bws.scenario.pretension`, then the
/// coupled motion for the gait's duration.
pub fn scenario(cfg: &Config, coupling: &Coupling) -> Scenario {
    let pretension = cfg.bws.scenario.pretension;
    Scenario {
        pretension,
        z0: cfg.bws.patient.z0,
        duration: pretension + coupling.motion.end(),
        motion: Motion::Sampled(coupling.motion.clone()),
    }
}

/// The coupling of a finished gait run (its time series must have been recorded).
pub fn couple_run(cfg: &Config, gait: &GaitRun) -> anyhow::Result<Coupling> {
    couple_with_model(cfg, &gait::GaitModel::new(&cfg.gait)?, gait)
}

/// [`couple_run`] with the gait's model already built.
fn couple_with_model(
    cfg: &Config,
    model: &gait::GaitModel,
    gait: &GaitRun,
) -> anyhow::Result<Coupling> {
    let ts = gait
        .timeseries
        .as_ref()
        .ok_or_else(|| anyhow::anyhow!("the coupling needs the gait's recorded time series"))?;
    let leg = model.leg;
    let stride = match cfg.full.stride_length {
        Some(l) => l,
        None => coupling::stride_length(&leg, &model.desired),
    };
    Ok(coupling::couple(
        ts,
        &model.initial,
        &leg,
        stride,
        &cfg.full,
        cfg.bws.patient.z0,
    ))
}

/// Simulate the full system: the gait of `cfg.gait` (its condition is already in the fields,
/// [`gait::Condition::apply`]), the coupling of `cfg.full`, the BWS of `cfg.bws` on that motion.
/// With `record` the three time series are kept.
pub fn simulate(cfg: &Config, record: bool) -> anyhow::Result<FullRun> {
    let model = gait::GaitModel::new(&cfg.gait)?;
    let mut gait_run = gait::simulate_model(&model, true)?;
    let coupling = couple_with_model(cfg, &model, &gait_run)?;
    let sc = scenario(cfg, &coupling);
    let bws = simulate_scenario(&cfg.bws, &sc, "full", record);
    let ts = gait_run.timeseries.as_ref().expect("recorded above");
    let coupling_metrics = coupling_metrics(ts, &coupling, cfg);
    let series = record.then(|| full_series(ts, &coupling, &bws, sc.pretension));
    if !record {
        gait_run.timeseries = None;
    }
    Ok(FullRun {
        gait: gait_run,
        bws,
        coupling,
        coupling_metrics,
        series,
    })
}

/// Simulate a batch of configurations without recording, up to `width` (1, 2, 4 or 8,
/// [`crate::core::lanes`]) in lockstep: result `i` is bit for bit [`simulate`]`(cfgs[i], false)`.
/// The gaits run through [`gait::simulate_models_batch`] (recording, for the coupling; grouped
/// by their time step, each lane for its own duration), each is coupled and its series dropped,
/// and the BWS runs on the coupled motions through
/// [`simulate_scenarios_batch`](crate::bws::simulation::simulate_scenarios_batch) (a lane per
/// configuration with its own motion; grouped by the BWS lockstep key, each lane for its own
/// duration, which a gait that diverges shortens). A configuration whose gait cannot be built
/// or fitted is an error in its own slot.
pub fn simulate_batch(cfgs: &[&Config], width: usize) -> Vec<anyhow::Result<FullRun>> {
    simulate_batch_capped(cfgs, width, &[])
}

/// The sections of the full system's metrics that are final while its BWS runs.
pub const FINAL_SECTIONS: [&str; 2] = ["gait", "coupling"];

/// The metrics a cap rule of the full system reads while the BWS runs: the finished gait's and
/// coupling's (final, so listed under `final`: their values are exact, whatever their
/// reduction) and the BWS's so far.
fn joint_partial(
    gait: &serde_json::Value,
    coupling: &serde_json::Value,
    bws: &serde_json::Value,
) -> serde_json::Value {
    let mut m = json!({
        "status": bws.get("status").cloned().unwrap_or(serde_json::Value::Null),
        "gait": gait,
        "bws": bws,
        "coupling": coupling,
    });
    m[crate::core::cap::FINAL] = json!(FINAL_SECTIONS);
    m
}

/// [`simulate_batch`] with a cap rule per configuration (`caps[i]` for `cfgs[i]`; missing:
/// none), checked while its BWS runs ([`crate::core::cap`]) on the joint metrics so far (the
/// finished gait's and coupling's, final, and the BWS's so far): a capped run's BWS stops
/// there, marked [`BwsRun::capped`]; every other run is bit for bit its uncapped run. The gaits
/// always run to their end (the coupling needs the whole gait).
pub fn simulate_batch_capped(
    cfgs: &[&Config],
    width: usize,
    caps: &[Option<&CapCheck<'_>>],
) -> Vec<anyhow::Result<FullRun>> {
    let models: Vec<anyhow::Result<gait::GaitModel>> =
        cfgs.iter().map(|c| gait::GaitModel::new(&c.gait)).collect();
    let gait_runs = {
        let built: Vec<&gait::GaitModel> = models.iter().filter_map(|m| m.as_ref().ok()).collect();
        gait::simulate_models_batch(&built, true, width)
    };
    let mut gait_runs = gait_runs.into_iter();
    // The coupling of each gait run, its figures and the BWS scenario; the gait's series dropped.
    let coupled: Vec<anyhow::Result<(GaitRun, Coupling, CouplingMetrics, Scenario)>> = cfgs
        .iter()
        .zip(models)
        .map(|(cfg, model)| {
            let model = model?;
            let mut gait_run = gait_runs.next().expect("a gait run per model")?;
            let coupling = couple_with_model(cfg, &model, &gait_run)?;
            let sc = scenario(cfg, &coupling);
            let ts = gait_run.timeseries.take().expect("recorded above");
            let metrics = coupling_metrics(&ts, &coupling, cfg);
            Ok((gait_run, coupling, metrics, sc))
        })
        .collect();
    // Each capped run's rule on the joint metrics: its gait's and coupling's, then the BWS's.
    let rules: Vec<Option<Box<CapCheck<'_>>>> = coupled
        .iter()
        .enumerate()
        .map(|(i, c)| {
            let cap = caps.get(i).copied().flatten()?;
            let (gait, _, metrics, _) = c.as_ref().ok()?;
            let gait = gait.metrics_json();
            let coupling = serde_json::to_value(metrics).expect("coupling metrics serialise");
            let rule: Box<CapCheck<'_>> =
                Box::new(move |bws: &serde_json::Value| cap(&joint_partial(&gait, &coupling, bws)));
            Some(rule)
        })
        .collect();
    let bws_runs = {
        let lanes: Vec<(
            &crate::bws::BwsConfig,
            &Scenario,
            &str,
            Option<&CapCheck<'_>>,
        )> = cfgs
            .iter()
            .zip(&coupled)
            .zip(&rules)
            .filter_map(|((cfg, c), rule)| {
                let c = c.as_ref().ok()?;
                Some((&cfg.bws, &c.3, "full", rule.as_deref()))
            })
            .collect();
        simulate_scenarios_batch_capped(&lanes, width)
    };
    let mut bws_runs = bws_runs.into_iter();
    coupled
        .into_iter()
        .map(|c| {
            let (gait, coupling, coupling_metrics, _) = c?;
            Ok(FullRun {
                gait,
                bws: bws_runs.next().expect("a BWS run per coupling"),
                coupling,
                coupling_metrics,
                series: None,
            })
        })
        .collect()
}

fn coupling_metrics(ts: &gait::TimeSeries, c: &Coupling, cfg: &Config) -> CouplingMetrics {
    let n = c.pelvis.len();
    let (lo, hi) = c
        .pelvis
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let phi0 = ts.phi.first().copied().unwrap_or(0.0);
    let phi_end = ts.phi.last().copied().unwrap_or(0.0);
    let cycles = ((phi_end - phi0) / TAU).floor().max(0.0) as usize;
    let last = (cycles >= 1).then(|| {
        let (a, b) = (phi0 + (cycles - 1) as f64 * TAU, phi0 + cycles as f64 * TAU);
        let idx: Vec<usize> = (0..n)
            .filter(|&k| ts.phi[k] >= a && ts.phi[k] < b)
            .collect();
        let v: Vec<f64> = idx.iter().map(|&k| c.pelvis[k]).collect();
        let (l, h) = v
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(x, y), &w| {
                (x.min(w), y.max(w))
            });
        (h - l, coupling::periodic_maxima(&v))
    });
    let changes = c.stance.windows(2).filter(|w| w[0] != w[1]).count();
    let after: Vec<f64> = (0..n)
        .filter(|&k| ts.t[k] >= cfg.full.onset)
        .map(|k| c.motion.xd[k])
        .collect();
    let (smin, smax) = after
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let duration = ts.t.last().copied().unwrap_or(0.0);
    CouplingMetrics {
        stride_length: c.stride_length,
        pelvis_mean: c.pelvis_mean,
        pelvis_peak_to_peak: if n > 0 { hi - lo } else { 0.0 },
        pelvis_peak_to_peak_last_cycle: last.map(|l| l.0),
        pelvis_bumps_last_cycle: last.map(|l| l.1),
        stance_changes_per_cycle: (cycles >= 1).then(|| changes as f64 / cycles as f64),
        speed_mean: if duration > 0.0 {
            c.motion.x.last().copied().unwrap_or(0.0) / duration
        } else {
            0.0
        },
        speed_min: if after.is_empty() { 0.0 } else { smin },
        speed_max: if after.is_empty() { 0.0 } else { smax },
        cycles,
        gait_start: cfg.bws.scenario.pretension,
    }
}

fn full_series(ts: &gait::TimeSeries, c: &Coupling, bws: &BwsRun, t_pre: f64) -> FullSeries {
    let n = ts.t.len();
    let mut s = FullSeries::default();
    let b = bws.series.as_ref();
    let tc = b.and_then(|b| (b.t.len() >= 2).then(|| b.t[1] - b.t[0]));
    let x_r_ref = b.and_then(|b| {
        let tc = tc?;
        b.x_r.get((t_pre / tc).round() as usize).copied()
    });
    for k in 0..n {
        let t = t_pre + ts.t[k];
        s.t.push(t);
        s.t_gait.push(ts.t[k]);
        s.phi.push(ts.phi[k]);
        s.omega.push(ts.omega[k]);
        s.q_hip.push(ts.joints[0].q[k]);
        s.q_knee.push(ts.joints[1].q[k]);
        s.q_hip_b.push(c.q_b[0][k]);
        s.q_knee_b.push(c.q_b[1][k]);
        s.stance.push(c.stance[k] as i64);
        s.pelvis.push(c.pelvis[k]);
        s.x_p.push(c.motion.x[k]);
        s.z_p.push(c.motion.z[k]);
        let i = match (b, tc) {
            (Some(b), Some(tc)) => {
                let i = (t / tc).round() as usize;
                (i < b.t.len() && (b.t[i] - t).abs() < 0.5 * tc).then_some(i)
            }
            _ => None,
        };
        let get =
            |f: &dyn Fn(&crate::bws::BwsSeries, usize) -> f64| i.and_then(|i| b.map(|b| f(b, i)));
        s.force_error
            .push(get(&|b, i| b.f_r[i] * b.theta[i].cos() - b.f_d[i]));
        s.x_r.push(get(&|b, i| b.x_r[i]));
        s.plate2_excursion
            .push(get(&|b, i| b.x_r[i]).zip(x_r_ref).map(|(x, r)| x - r));
        s.theta.push(get(&|b, i| b.theta[i]));
    }
    s
}
