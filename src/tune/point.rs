//! One point of a study given as `key=value` assignments — what `rehabtune eval --study FILE
//! --set …` and the Python `Study.evaluate` run: an assignment to a study parameter sets that
//! parameter (within its bounds; an integer parameter rounded as the solvers round it,
//! [`super::space::Parameter::finish`]), any other key read by the study's system sets the
//! study's base configuration.

use std::path::Path;

use super::Study;
use crate::config::{ConfigError, Layers};
use crate::Config;

/// A refused assignment: a usage error (the message names the assignment, the key and what is
/// allowed) or a refused configuration.
#[derive(Debug, thiserror::Error)]
pub enum Refused {
    /// Bad input named by its `--set` assignment.
    #[error("{0}")]
    Usage(String),
    /// The configuration refuses a value.
    #[error(transparent)]
    Config(#[from] ConfigError),
}

/// A study point from assignments.
#[derive(Debug, Clone)]
pub struct Point {
    /// Every study parameter's value, in study order (the start value where none is assigned).
    pub values: Vec<f64>,
    /// The study parameters' values as given, in assignment order.
    pub given: Vec<(String, f64)>,
    /// The assignments to configuration keys that are not study parameters, (key, value as
    /// given), in assignment order.
    pub configured: Vec<(String, String)>,
    /// The study's base with the file and the other assignments applied; `None` when neither
    /// changed it.
    pub base: Option<Layers<Config>>,
}

/// The point of `study` that `--config file` and the `key=value` assignments `sets` make, the
/// changed base built and preflighted.
pub fn assign(study: &Study, file: Option<&Path>, sets: &[String]) -> Result<Point, Refused> {
    let mut values: Vec<f64> = study.space.params.iter().map(|p| p.start_value()).collect();
    let mut given = Vec::new();
    let mut configured = Vec::new();
    let mut base: Option<Layers<Config>> = None;
    if let Some(f) = file {
        base.get_or_insert_with(|| study.base.clone()).file(f)?;
    }
    for s in sets {
        let (k, v) = s
            .split_once('=')
            .ok_or_else(|| Refused::Usage(format!("--set {s}: expected dotted.key=value")))?;
        let k = k.trim();
        match study.space.params.iter().position(|p| p.key == k) {
            Some(i) => {
                let p = &study.space.params[i];
                let x = v
                    .trim()
                    .parse::<f64>()
                    .map_err(|_| Refused::Usage(format!("--set {s}: not a number")))?;
                if !(x >= p.lower && x <= p.upper) {
                    return Err(Refused::Usage(format!(
                        "--set {s}: key `{}` = {x} is outside the study's bounds; \
                         allowed: [{}, {}]",
                        p.key, p.lower, p.upper
                    )));
                }
                // Rounded as the solvers round it (`Parameter::value` finishes every point).
                values[i] = p.finish(x);
                given.push((p.key.clone(), x));
            }
            None => {
                let system = &study.system;
                if !super::system::reads_key(system.keys(), k) {
                    return Err(Refused::Usage(format!(
                        "--set {s}: `{k}` is not read by the {} system (its keys: {})",
                        system.name(),
                        system.keys().join(", ")
                    )));
                }
                base.get_or_insert_with(|| study.base.clone()).set(s)?;
                configured.push((k.to_string(), v.to_string()));
            }
        }
    }
    if let Some(b) = &base {
        let built = b.build()?;
        study.system.preflight(&built).map_err(Refused::Usage)?;
    }
    Ok(Point {
        values,
        given,
        configured,
        base,
    })
}

impl Point {
    /// The `given` object of `eval`'s JSON: every assignment as given, a study parameter as its
    /// number, another configuration key as its value parsed as the command line parses it.
    pub fn given_json(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut given: serde_json::Map<String, serde_json::Value> = self
            .given
            .iter()
            .map(|(k, x)| (k.clone(), serde_json::json!(x)))
            .collect();
        for (k, v) in &self.configured {
            let parsed = crate::config::parse_value(v.trim());
            let v = serde_json::to_value(&parsed).unwrap_or_else(|_| serde_json::json!(v.trim()));
            given.insert(k.clone(), v);
        }
        given
    }

    /// The keys of the configuration assignments, in assignment order.
    pub fn configured_keys(&self) -> Vec<String> {
        self.configured.iter().map(|(k, _)| k.clone()).collect()
    }
}

/// The values `keys` (dotted) had in the configuration that ran, by key (`null` for a key that
/// names no value): `eval`'s `configuration` object.
pub fn ran(config: &Config, keys: &[String]) -> serde_json::Map<String, serde_json::Value> {
    let tree = serde_json::to_value(config).unwrap_or_default();
    keys.iter()
        .map(|k| {
            let v = k
                .split('.')
                .try_fold(&tree, |t, part| t.get(part.trim()))
                .cloned()
                .unwrap_or_default();
            (k.clone(), v)
        })
        .collect()
}
