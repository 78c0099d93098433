//! Robust objectives: a seeded population of simulated patients.
//!
//! A patient is a list of configuration overrides (dotted key → value) layered over the study's
//! base configuration before the parameters. The population is drawn once, before the study, from
//! its own seed, so every evaluation sees the same patients and results are reproducible:
//!
//! - `trajectory = true` (gait): the desired hip and knee trajectories are perturbed smoothly
//!   within the normative mean ± SD of `data/gait_normative.csv`: a random low-order Fourier
//!   series z(φ) clamped to [−1, 1], times `trajectory_sd` · SD(φ), projected onto the desired
//!   trajectory's Fourier order and added to its coefficients;
//! - `[[population.vary]]`: any numeric key drawn uniformly from `range = [a, b]` or as the base
//!   value times a factor from `scale = [a, b]` (human stiffness/damping scale, desired period
//!   range, body mass, patient walking speed, …).
//!
//! - `[[population.case]]`: fixed cases (e.g. BWS scenarios) crossed with the sampled patients.
//!
//! The objective of an evaluation aggregates its patients by `mean`, `worst` (maximum) or `cvar`
//! (the mean of the worst ⌈α·n⌉ patients).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::Deserialize;

use crate::Config;

/// The normative data of the project (CC BY-SA 4.0, attribution in the file header).
pub const NORMATIVE_CSV: &str = include_str!("../../data/gait_normative.csv");

/// The most patients (sampled patients × cases) a population may have: every evaluation runs
/// each of them.
pub const MAX_PATIENTS: u64 = 10_000;

/// The largest `trajectory_sd`, in multiples of the normative SD.
pub const MAX_TRAJECTORY_SD: f64 = 10.0;

/// The most harmonics of the random trajectory perturbation z(φ): below the Nyquist limit of the
/// normative curve's 100 samples per cycle.
pub const MAX_TRAJECTORY_HARMONICS: i64 = 49;

/// How patients are aggregated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Aggregate {
    /// Mean over patients.
    #[default]
    Mean,
    /// The worst (largest) patient.
    Worst,
    /// Conditional value at risk: mean of the worst ⌈α n⌉.
    Cvar,
}

/// One varied key.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vary {
    /// Dotted configuration key.
    pub key: String,
    /// Uniform in [a, b].
    pub range: Option<[f64; 2]>,
    /// Base value times a factor uniform in [a, b].
    pub scale: Option<[f64; 2]>,
    /// Round to an integer.
    #[serde(default)]
    pub integer: bool,
}

/// The `[population]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PopulationSpec {
    /// Number of sampled patients (default 1).
    #[serde(default = "one")]
    pub size: i64,
    /// Fixed cases (`[[population.case]]`, tables of configuration overrides, e.g. the BWS
    /// scenarios `bws.scenario.kind = "walk"` and `"squat"`): every sampled patient is run in
    /// every case, and all of them are aggregated together.
    #[serde(default)]
    pub case: Vec<toml::Table>,
    /// Seed (default: the study's).
    pub seed: Option<u64>,
    /// Aggregation (default mean).
    #[serde(default)]
    pub aggregate: Aggregate,
    /// CVaR level α in (0, 1] (default 0.25).
    pub alpha: Option<f64>,
    /// Perturb the desired gait trajectories within the normative SD.
    #[serde(default)]
    pub trajectory: bool,
    /// Multiple of the SD (default 1).
    pub trajectory_sd: Option<f64>,
    /// Harmonics of the random perturbation z(φ) (default 3).
    pub trajectory_harmonics: Option<i64>,
    /// Varied keys.
    #[serde(default)]
    pub vary: Vec<Vary>,
}

fn one() -> i64 {
    1
}

/// Dotted leaves of a table.
fn leaves(t: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) => leaves(sub, &key, out),
            other => out.push((key, other.clone())),
        }
    }
}

/// A patient: configuration overrides.
pub type Patient = Vec<(String, toml::Value)>;

impl PopulationSpec {
    /// The dotted keys every `[[population.case]]` sets, as (case index, key).
    pub fn case_keys(&self) -> Vec<(usize, String)> {
        let mut out = Vec::new();
        for (k, c) in self.case.iter().enumerate() {
            let mut q = Vec::new();
            leaves(c, "", &mut q);
            out.extend(q.into_iter().map(|(key, _)| (k, key)));
        }
        out
    }

    /// Problems, as (field, message).
    pub fn check(&self) -> Vec<(String, String)> {
        let mut e = Vec::new();
        if let Some(sd) = self.trajectory_sd {
            if !(sd > 0.0 && sd <= MAX_TRAJECTORY_SD) {
                e.push((
                    "trajectory_sd".into(),
                    format!("trajectory_sd = {sd}; allowed: (0, {MAX_TRAJECTORY_SD}] (multiples of the normative SD)"),
                ));
            }
        }
        if let Some(h) = self.trajectory_harmonics {
            if !(0..=MAX_TRAJECTORY_HARMONICS).contains(&h) {
                e.push((
                    "trajectory_harmonics".into(),
                    format!("trajectory_harmonics = {h}; allowed: an integer in [0, {MAX_TRAJECTORY_HARMONICS}] (the normative curve has 100 samples a cycle)"),
                ));
            }
        }
        if self.size < 1 || self.size as u64 > MAX_PATIENTS {
            e.push((
                "size".into(),
                format!(
                    "size = {}; allowed: an integer in [1, {MAX_PATIENTS}]",
                    self.size
                ),
            ));
        }
        if let Some(a) = self.alpha {
            if !(a > 0.0 && a <= 1.0) {
                e.push(("alpha".into(), format!("alpha = {a}; allowed: (0, 1]")));
            }
        }
        for (i, v) in self.vary.iter().enumerate() {
            let r = match (v.range, v.scale) {
                (Some(r), None) | (None, Some(r)) => r,
                _ => {
                    e.push((
                        format!("vary[{i}]"),
                        "give exactly one of `range` and `scale`".into(),
                    ));
                    continue;
                }
            };
            if r[0] > r[1] || !r.iter().all(|x| x.is_finite()) {
                e.push((
                    format!("vary[{i}]"),
                    format!("need finite a <= b, got {r:?}"),
                ));
            }
        }
        e
    }

    /// Draw the patients for a base configuration.
    pub fn sample(&self, base: &Config, study_seed: u64) -> Result<Vec<Patient>, String> {
        let mut rng =
            Xoshiro256PlusPlus::seed_from_u64(self.seed.unwrap_or(study_seed) ^ 0x9e37_79b9);
        let sd_curves = if self.trajectory {
            Some(normative_sd()?)
        } else {
            None
        };
        let base_tree = toml::Table::try_from(base).map_err(|e| e.to_string())?;
        let mut out = Vec::new();
        for _ in 0..self.size {
            let mut p: Patient = Vec::new();
            if let Some((hip_sd, knee_sd)) = &sd_curves {
                let sd_scale = self.trajectory_sd.unwrap_or(1.0);
                let h = self.trajectory_harmonics.unwrap_or(3).max(0) as usize;
                for (joint, sd, f) in [
                    ("hip", hip_sd, &base.gait.desired.fourier.hip),
                    ("knee", knee_sd, &base.gait.desired.fourier.knee),
                ] {
                    let order = f.a.len().max(f.b.len());
                    let delta = smooth_perturbation(&mut rng, sd, sd_scale, h);
                    let (a0, a, b) = project(&delta, order);
                    let key = format!("gait.desired.fourier.{joint}");
                    let arr = |base: &[f64], d: &[f64]| {
                        toml::Value::Array(
                            (0..order)
                                .map(|k| {
                                    toml::Value::Float(base.get(k).copied().unwrap_or(0.0) + d[k])
                                })
                                .collect(),
                        )
                    };
                    p.push((format!("{key}.a0"), toml::Value::Float(f.a0 + a0)));
                    p.push((format!("{key}.a"), arr(&f.a, &a)));
                    p.push((format!("{key}.b"), arr(&f.b, &b)));
                }
            }
            for v in &self.vary {
                let (r, scaled) = match (v.range, v.scale) {
                    (Some(r), _) => (r, false),
                    (None, Some(s)) => (s, true),
                    _ => unreachable!("checked"),
                };
                let u: f64 = rng.random();
                let mut x = r[0] + u * (r[1] - r[0]);
                if scaled {
                    let b = lookup_number(&base_tree, &v.key)
                        .ok_or_else(|| format!("population: `{}` is not a numeric key", v.key))?;
                    x *= b;
                }
                let val = if v.integer {
                    toml::Value::Integer(x.round() as i64)
                } else {
                    toml::Value::Float(x)
                };
                p.push((v.key.clone(), val));
            }
            out.push(p);
        }
        if self.case.is_empty() {
            return Ok(out);
        }
        let mut with_cases = Vec::new();
        for p in &out {
            for c in &self.case {
                let mut q = Vec::new();
                leaves(c, "", &mut q);
                q.extend(p.iter().cloned());
                with_cases.push(q);
            }
        }
        Ok(with_cases)
    }

    /// Aggregate per-patient values (all finite).
    pub fn aggregate(&self, values: &[f64]) -> f64 {
        aggregate(self.aggregate, self.alpha.unwrap_or(0.25), values)
    }
}

/// Aggregate per-patient values by `how`.
pub fn aggregate(how: Aggregate, alpha: f64, values: &[f64]) -> f64 {
    match how {
        Aggregate::Mean => values.iter().sum::<f64>() / values.len() as f64,
        Aggregate::Worst => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        Aggregate::Cvar => {
            let mut v = values.to_vec();
            v.sort_by(|a, b| b.total_cmp(a));
            let k = ((alpha * v.len() as f64).ceil() as usize).clamp(1, v.len());
            v[..k].iter().sum::<f64>() / k as f64
        }
    }
}

fn lookup_number(tree: &toml::Table, key: &str) -> Option<f64> {
    let mut parts = key.split('.').peekable();
    let mut t = tree;
    while let Some(p) = parts.next() {
        let v = t.get(p)?;
        if parts.peek().is_none() {
            return v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
        }
        t = v.as_table()?;
    }
    None
}

/// Hip and knee SD at 1 % steps (the 101st sample, = the 1st, dropped).
pub fn normative_sd() -> Result<(Vec<f64>, Vec<f64>), String> {
    let mut hip = Vec::new();
    let mut knee = Vec::new();
    for line in NORMATIVE_CSV.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("gait_cycle_pct") {
            continue;
        }
        let f: Vec<f64> = line
            .split(',')
            .map(|x| x.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|e| format!("gait_normative.csv: {e}"))?;
        if f.len() < 5 {
            return Err("gait_normative.csv: expected 5 columns".into());
        }
        hip.push(f[2]);
        knee.push(f[4]);
    }
    if hip.len() < 10 {
        return Err("gait_normative.csv: too few rows".into());
    }
    if hip.len() == 101 {
        hip.pop();
        knee.pop();
    }
    Ok((hip, knee))
}

fn smooth_perturbation(rng: &mut Xoshiro256PlusPlus, sd: &[f64], scale: f64, h: usize) -> Vec<f64> {
    // z(φ) = c0 + Σ_k (c_k cos kφ + s_k sin kφ), coefficients uniform with total variance ≈ 1.
    let n = 2 * h + 1;
    let amp = (3.0 / n as f64).sqrt();
    let mut c = Vec::with_capacity(n);
    for _ in 0..n {
        let u: f64 = rng.random();
        c.push(amp * (2.0 * u - 1.0));
    }
    let m = sd.len();
    (0..m)
        .map(|j| {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
            let mut z = c[0];
            for k in 1..=h {
                z += c[2 * k - 1] * (k as f64 * phi).cos() + c[2 * k] * (k as f64 * phi).sin();
            }
            z.clamp(-1.0, 1.0) * scale * sd[j]
        })
        .collect()
}

/// Fourier coefficients (a0, a_k, b_k; k = 1..=order) of equally spaced periodic samples.
fn project(x: &[f64], order: usize) -> (f64, Vec<f64>, Vec<f64>) {
    let m = x.len() as f64;
    let a0 = x.iter().sum::<f64>() / m;
    let mut a = Vec::new();
    let mut b = Vec::new();
    for k in 1..=order {
        let (mut ca, mut cb) = (0.0, 0.0);
        for (j, v) in x.iter().enumerate() {
            let phi = 2.0 * std::f64::consts::PI * j as f64 / m;
            ca += v * (k as f64 * phi).cos();
            cb += v * (k as f64 * phi).sin();
        }
        a.push(2.0 * ca / m);
        b.push(2.0 * cb / m);
    }
    (a0, a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cvar_worst_mean() {
        let v = [1.0, 4.0, 2.0, 3.0];
        assert_eq!(aggregate(Aggregate::Mean, 0.25, &v), 2.5);
        assert_eq!(aggregate(Aggregate::Worst, 0.25, &v), 4.0);
        assert_eq!(aggregate(Aggregate::Cvar, 0.5, &v), 3.5);
    }

    #[test]
    fn patients_are_reproducible_and_within_sd() {
        let spec = PopulationSpec {
            size: 5,
            case: Vec::new(),
            seed: Some(3),
            aggregate: Aggregate::Mean,
            alpha: None,
            trajectory: true,
            trajectory_sd: None,
            trajectory_harmonics: None,
            vary: vec![Vary {
                key: "gait.human.hip.stiffness".into(),
                range: None,
                scale: Some([0.8, 1.2]),
                integer: false,
            }],
        };
        let base = Config::default();
        let a = spec.sample(&base, 1).unwrap();
        assert_eq!(a, spec.sample(&base, 1).unwrap());
        assert_eq!(a.len(), 5);
        let (hip_sd, _) = normative_sd().unwrap();
        let max_sd = hip_sd.iter().copied().fold(0.0, f64::max);
        for p in &a {
            let a0 = p[0].1.as_float().unwrap();
            assert!((a0 - base.gait.desired.fourier.hip.a0).abs() <= max_sd);
            let k = p.last().unwrap().1.as_float().unwrap();
            let k0 = base.gait.human.hip.stiffness;
            assert!(k >= 0.8 * k0 - 1e-9 && k <= 1.2 * k0 + 1e-9);
        }
    }
}
