//! The system trait: the whole of what the tuning engine knows about a model.
//!
//! A [`System`] builds its base configuration from an optional preset (a \[G\] condition, a \[B\]
//! scenario: [`super::preset`]) and runs one configuration to named metrics. Metrics are a JSON object with at least
//! `status` (`"ok"` or `"diverged"`) and otherwise any numbers, arrays of numbers or nested
//! objects of numbers; objectives address them by name (`saturation.winch` for nested keys).
//!
//! The [`Synthetic`] system is a test system with a known optimum, a diverging region and a tiny
//! RK4 "simulation", so the engine is testable without the models.

use anyhow::Result;
use serde_json::{json, Value};

use super::schema::{self, Schema};
use crate::core::cap::{mark_capped, CapCheck, CappedAt};
use crate::Config;

/// Named metrics of one run, as the system's `metrics.json` object.
pub type Metrics = Value;

/// A model the engine can tune.
pub trait System: Send + Sync {
    /// The system's name in study files (`gait`, `bws`, `synthetic`).
    fn name(&self) -> &'static str;

    /// The base configuration of `preset` (`None`: the defaults). An unknown preset is an error
    /// message naming what is allowed.
    fn base(&self, preset: Option<&toml::Value>) -> std::result::Result<Config, String>;

    /// Run one validated configuration. `Err` is a failed run (recorded as `failed`); a run that
    /// diverges returns metrics with `status = "diverged"`.
    fn run(&self, config: &Config) -> Result<Metrics>;

    /// Run a batch of validated configurations, up to `lanes` of them at a time in lockstep
    /// where the model has a batch simulator (`crate::core::lanes`); result `i` is bit for bit
    /// [`System::run`] of `configs[i]`. The default runs them one by one.
    fn run_batch(&self, configs: &[&Config], lanes: usize) -> Vec<Result<Metrics>> {
        let _ = lanes;
        configs.iter().map(|c| self.run(c)).collect()
    }

    /// [`System::run_batch`] with a cap rule per configuration (`caps[i]` for `configs[i]`;
    /// missing: none, [`crate::core::cap`]): a run whose rule fires stops there and returns
    /// its metrics so far marked `status = "capped"` (with `capped_at` and `duration`, s);
    /// every other result is bit for bit its uncapped run. The default ignores the rules (a
    /// model without a running bound is never capped).
    fn run_batch_capped(
        &self,
        configs: &[&Config],
        lanes: usize,
        caps: &[Option<&CapCheck<'_>>],
    ) -> Vec<Result<Metrics>> {
        let _ = caps;
        self.run_batch(configs, lanes)
    }

    /// The simulated seconds of a full run of `config`, where the model knows them (what a
    /// capped evaluation's runs would have taken).
    fn duration(&self, _config: &Config) -> Option<f64> {
        None
    }

    /// The names and shapes of the metrics [`System::run`] produces (tested against them).
    fn schema(&self) -> Schema;

    /// The configuration keys the system reads: dotted prefixes (`gait.`) or whole keys. A study
    /// parameter on any other key would have no effect and is refused.
    fn keys(&self) -> &'static [&'static str];

    /// Checks of a valid configuration that need more than its values: reading a CSV motion and
    /// bounding the run's length, the memory its recorded series take. `Err` is bad input.
    fn preflight(&self, _config: &Config) -> std::result::Result<(), String> {
        Ok(())
    }

    /// An upper bound on the length of the per-cycle array `metric` in a run of `config`, with
    /// the values it follows from, where the configuration decides it: a term whose `from`
    /// exceeds it has an empty range in every evaluation and is refused before the study.
    fn series_bound(&self, _config: &Config, _metric: &str) -> Option<(usize, String)> {
        None
    }
}

/// The desired-period windows of a gait run (rrmse_*, window_start): window k covers
/// [(k−1)·T_d, k·T_d) of the run, so there are at most ⌈duration / T_d⌉.
fn gait_windows(config: &Config, metric: &str) -> Option<(usize, String)> {
    let g = &config.gait;
    matches!(metric, "rrmse_hip" | "rrmse_knee" | "window_start").then(|| {
        (
            (g.duration / g.desired_period).ceil() as usize,
            format!(
                "gait.duration = {} s / gait.desired_period = {} s",
                g.duration, g.desired_period
            ),
        )
    })
}

/// Does `key` belong to a system reading `keys`?
pub fn reads_key(keys: &[&str], key: &str) -> bool {
    keys.iter().any(|k| {
        if let Some(prefix) = k.strip_suffix('.') {
            key == prefix || key.starts_with(k)
        } else {
            key == *k
        }
    })
}

/// The system registered under `name`, if any.
pub fn system_by_name(name: &str) -> Option<Box<dyn System>> {
    match name {
        "synthetic" => Some(Box::new(Synthetic)),
        _ => adapters::by_name(name),
    }
}

/// Names of every registered system.
pub fn system_names() -> Vec<&'static str> {
    let mut v = vec!["synthetic"];
    v.extend(adapters::NAMES);
    v
}

/// Adapters of the real models.
mod adapters {
    use super::{mark_capped, schema, CapCheck, CappedAt, Metrics, Schema, System};
    use crate::tune::preset::{BwsPreset, GaitPreset};
    use crate::Config;

    pub const NAMES: &[&str] = &["gait", "bws", "full"];

    pub fn by_name(name: &str) -> Option<Box<dyn System>> {
        match name {
            "gait" => Some(Box::new(Gait)),
            "bws" => Some(Box::new(Bws)),
            "full" => Some(Box::new(Full)),
            _ => None,
        }
    }

    /// The full system: the adapted gait drives the body-weight support; preset = the gait's
    /// condition 1, 2 or 3 (the BWS follows the gait, every other setting is a `bws.*` or
    /// `full.*` key). Metrics: `{status, gait: {…}, bws: {…}, coupling: {…}}`, addressed as
    /// `gait.rrmse_hip`, `bws.force_error_max`, ….
    #[derive(Debug, Clone, Copy)]
    pub struct Full;

    impl System for Full {
        fn name(&self) -> &'static str {
            "full"
        }

        fn base(&self, preset: Option<&toml::Value>) -> Result<Config, String> {
            Gait.base(preset)
        }

        fn run(&self, config: &Config) -> anyhow::Result<Metrics> {
            Ok(crate::full::simulate(config, false)?.metrics_json())
        }

        /// [`crate::full::simulate_batch`]: the gaits with one time step in lockstep, then the
        /// BWS runs on their coupled motions (one lane each) sharing the BWS lockstep key,
        /// `lanes` at a time, each lane for its own duration.
        fn run_batch(&self, configs: &[&Config], lanes: usize) -> Vec<anyhow::Result<Metrics>> {
            self.run_batch_capped(configs, lanes, &[])
        }

        /// [`crate::full::simulate_batch_capped`]: checked every 0.1 s of the BWS's simulated
        /// time, on the finished gait's metrics and the BWS's so far. A capped run stopped at
        /// BWS time `at` of `of` is at `gait.duration + at` of `gait.duration + of`.
        fn run_batch_capped(
            &self,
            configs: &[&Config],
            lanes: usize,
            caps: &[Option<&CapCheck<'_>>],
        ) -> Vec<anyhow::Result<Metrics>> {
            crate::full::simulate_batch_capped(configs, lanes, caps)
                .into_iter()
                .zip(configs)
                .map(|(r, c)| {
                    r.map(|run| {
                        let mut m = run.metrics_json();
                        if let Some(at) = run.bws.capped {
                            let gait = c.gait.duration;
                            let at = CappedAt {
                                at: gait + at.at,
                                of: gait + at.of,
                            };
                            mark_capped(&mut m, at);
                            // The bound of the record is the rule's: the gait's terms exact.
                            m[crate::core::cap::FINAL] =
                                serde_json::json!(crate::full::FINAL_SECTIONS);
                        }
                        m
                    })
                })
                .collect()
        }

        fn schema(&self) -> Schema {
            schema::full()
        }

        fn keys(&self) -> &'static [&'static str] {
            &["gait.", "bws.", "full."]
        }

        fn series_bound(&self, config: &Config, metric: &str) -> Option<(usize, String)> {
            super::gait_windows(config, metric.strip_prefix("gait.")?)
        }

        /// The gait's run and the BWS's run on its motion (pretension, then the gait's
        /// duration): simulated seconds of both models.
        fn duration(&self, config: &Config) -> Option<f64> {
            Some(2.0 * config.gait.duration + config.bws.scenario.pretension)
        }

        fn preflight(&self, config: &Config) -> Result<(), String> {
            crate::gait::desired_trajectories(&config.gait.desired).map_err(|e| e.to_string())?;
            // The coupling always records the gait's time series.
            crate::core::memory::fits(
                &format!(
                    "the full system's recorded gait series (gait.duration = {} s, gait.dt = {} s)",
                    config.gait.duration, config.gait.dt
                ),
                crate::gait::recorded_bytes(&config.gait),
            )
        }
    }

    /// The active body-weight support \[B\]; preset = scenario `step`, `squat` or `walk`
    /// (position control and every profile setting are `bws.*` keys). Metrics: its
    /// `metrics.json` (`force_error_max`, `force_error_rms`, `rope_angle_max_deg`,
    /// `plate2_min`, `plate2_max`, `rise_time`, `settle_time`, `estops`, `saturation`, …).
    #[derive(Debug, Clone, Copy)]
    pub struct Bws;

    impl System for Bws {
        fn name(&self) -> &'static str {
            "bws"
        }

        fn base(&self, preset: Option<&toml::Value>) -> Result<Config, String> {
            let mut c = Config::default();
            if let Some(p) = preset {
                BwsPreset::from_toml(p)?.apply(&mut c);
            }
            Ok(c)
        }

        fn run(&self, config: &Config) -> anyhow::Result<Metrics> {
            Ok(crate::bws::simulate(&config.bws, false)?.to_json())
        }

        /// [`crate::bws::simulate_batch`]: the configurations sharing the plant step, control
        /// rate and laws' shape run `lanes` at a time in lockstep, each lane its own scenario
        /// and duration (those of one scenario kept together).
        fn run_batch(&self, configs: &[&Config], lanes: usize) -> Vec<anyhow::Result<Metrics>> {
            self.run_batch_capped(configs, lanes, &[])
        }

        /// [`crate::bws::simulate_batch_capped`]: checked every 0.1 s of simulated time.
        fn run_batch_capped(
            &self,
            configs: &[&Config],
            lanes: usize,
            caps: &[Option<&CapCheck<'_>>],
        ) -> Vec<anyhow::Result<Metrics>> {
            let bws: Vec<&crate::bws::BwsConfig> = configs.iter().map(|c| &c.bws).collect();
            crate::bws::simulate_batch_capped(&bws, lanes, caps)
                .into_iter()
                .map(|r| Ok(r?.to_json()))
                .collect()
        }

        fn schema(&self) -> Schema {
            schema::bws()
        }

        fn keys(&self) -> &'static [&'static str] {
            &["bws."]
        }

        fn duration(&self, config: &Config) -> Option<f64> {
            Some(
                crate::bws::scenario::Scenario::new(&config.bws)
                    .ok()?
                    .duration,
            )
        }

        fn preflight(&self, config: &Config) -> Result<(), String> {
            crate::bws::scenario::Scenario::new(&config.bws)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }
    }

    /// The gait-trajectory adaptation system \[G\]; preset = condition 1, 2 or 3. Metrics: its
    /// `metrics.json` (`rrmse_hip`, `rrmse_knee`, `period`, `settle_cycle_*`, …).
    #[derive(Debug, Clone, Copy)]
    pub struct Gait;

    impl System for Gait {
        fn name(&self) -> &'static str {
            "gait"
        }

        fn base(&self, preset: Option<&toml::Value>) -> Result<Config, String> {
            let mut c = Config::default();
            if let Some(p) = preset {
                GaitPreset::from_toml(p)?.apply(&mut c);
            }
            Ok(c)
        }

        fn run(&self, config: &Config) -> anyhow::Result<Metrics> {
            Ok(crate::gait::simulate(&config.gait, false)?.metrics_json())
        }

        /// [`crate::gait::simulate_batch`]: configurations with one time step (`gait.dt`) run
        /// `lanes` at a time in lockstep, each lane for its own duration.
        fn run_batch(&self, configs: &[&Config], lanes: usize) -> Vec<anyhow::Result<Metrics>> {
            self.run_batch_capped(configs, lanes, &[])
        }

        /// [`crate::gait::simulate_batch_capped`]: checked at each reference cycle's end.
        fn run_batch_capped(
            &self,
            configs: &[&Config],
            lanes: usize,
            caps: &[Option<&CapCheck<'_>>],
        ) -> Vec<anyhow::Result<Metrics>> {
            let gait: Vec<&crate::gait::GaitConfig> = configs.iter().map(|c| &c.gait).collect();
            crate::gait::simulate_batch_capped(&gait, lanes, caps)
                .into_iter()
                .map(|r| r.map(|run| run.metrics_json()))
                .collect()
        }

        fn duration(&self, config: &Config) -> Option<f64> {
            Some(config.gait.duration)
        }

        fn preflight(&self, config: &Config) -> Result<(), String> {
            // Reads (and fits) a desired-trajectory CSV, if the configuration names one.
            crate::gait::desired_trajectories(&config.gait.desired)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }

        fn schema(&self) -> Schema {
            schema::gait()
        }

        fn keys(&self) -> &'static [&'static str] {
            &["gait."]
        }

        fn series_bound(&self, config: &Config, metric: &str) -> Option<(usize, String)> {
            super::gait_windows(config, metric)
        }
    }
}

/// A synthetic test system on top of three existing configuration keys, so that the real
/// configuration validation applies:
///
/// - x = `gait.waveform.gains.hip.k_s`, y = `gait.waveform.gains.knee.k_s` (both in (0, 1]),
///   n = `gait.period.n_win` (integer ≥ 1);
/// - f(x, y, n) = (x − 0.3)² + 2 (y − 0.6)² + 0.01 (n − 4)², minimum 0 at (0.3, 0.6, 4);
/// - where x > 0.9 and y > 0.9 the tiny "simulation" (RK4 of q̇ = λ q over 20 s) is unstable
///   (λ = 40 /s) and the run diverges; elsewhere λ = −1 /s;
/// - n ≥ 100 makes it panic (a stand-in for a model bug: the evaluation fails, the study goes on).
///
/// Metrics: `f`, `err` (five "cycles", err_k = f (1 + 1/k)), `q_final`, `status`, `diverged_at`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Synthetic;

impl Synthetic {
    /// The analytic objective.
    pub fn f(x: f64, y: f64, n: f64) -> f64 {
        (x - 0.3).powi(2) + 2.0 * (y - 0.6).powi(2) + 0.01 * (n - 4.0).powi(2)
    }
}

impl System for Synthetic {
    fn name(&self) -> &'static str {
        "synthetic"
    }

    fn base(&self, preset: Option<&toml::Value>) -> std::result::Result<Config, String> {
        match preset {
            None => Ok(Config::default()),
            Some(p) => Err(format!("the synthetic system has no presets (got {p})")),
        }
    }

    fn run(&self, config: &Config) -> Result<Metrics> {
        self.run_capped(config, None)
    }

    /// The "simulation" reveals `err` cycle by cycle (every 4 s of its 20 s), each cycle a
    /// check of the cap rule.
    fn run_batch_capped(
        &self,
        configs: &[&Config],
        _lanes: usize,
        caps: &[Option<&CapCheck<'_>>],
    ) -> Vec<Result<Metrics>> {
        configs
            .iter()
            .enumerate()
            .map(|(i, c)| self.run_capped(c, caps.get(i).copied().flatten()))
            .collect()
    }

    fn schema(&self) -> Schema {
        schema::synthetic()
    }

    fn keys(&self) -> &'static [&'static str] {
        &[
            "gait.waveform.gains.hip.k_s",
            "gait.waveform.gains.knee.k_s",
            "gait.period.n_win",
        ]
    }
}

impl Synthetic {
    /// One run, stopped after the cycle at which `cap` fires.
    fn run_capped(&self, config: &Config, cap: Option<&CapCheck<'_>>) -> Result<Metrics> {
        let x = config.gait.waveform.gains.hip.k_s;
        let y = config.gait.waveform.gains.knee.k_s;
        let n = config.gait.period.n_win as f64;
        assert!(
            n < 100.0,
            "synthetic system: n_win = {n} is in the panicking region"
        );
        let lambda = if x > 0.9 && y > 0.9 { 40.0 } else { -1.0 };
        let dt = 0.01;
        let mut q = crate::core::State::<1>::new(1.0);
        let mut diverged_at = None;
        for i in 0..2000 {
            let q1 = crate::core::rk4_step(|_, q| q * lambda, i as f64 * dt, &q, dt);
            if !q1[0].is_finite() {
                diverged_at = Some((i + 1) as f64 * dt);
                break;
            }
            q = q1;
        }
        if let Some(t) = diverged_at {
            return Ok(json!({"status": "diverged", "diverged_at": t}));
        }
        let f = Self::f(x, y, n);
        let err: Vec<f64> = (1..=5).map(|k| f * (1.0 + 1.0 / k as f64)).collect();
        if let Some(cap) = cap {
            for k in 1..5 {
                let mut m = json!({"status": "ok", "diverged_at": null, "err": err[..k]});
                if cap(&m) {
                    let at = CappedAt {
                        at: 4.0 * k as f64,
                        of: 20.0,
                    };
                    mark_capped(&mut m, at);
                    return Ok(m);
                }
            }
        }
        Ok(json!({
            "status": "ok",
            "diverged_at": null,
            "f": f,
            "err": err,
            "q_final": q[0],
        }))
    }
}
