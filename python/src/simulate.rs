//! Configurations and runs of one system (`rehabtune config`, `simulate`, `eval --system`):
//! the preset, a `--config` file and `--set` assignments layered and checked as the command
//! line does, one run with its metrics and tables, and batches of runs in SIMD lanes.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use rehabtune::cli::study::UsageError;
use rehabtune::config::{Layers, Origin};
use rehabtune::tune::system::{reads_key, system_by_name, System};
use rehabtune::Config;
use serde_json::{json, Value};

use crate::convert::{error, json_to_py, table_to_py};
use crate::work::{lanes, pool, watch};

/// The system called `name`, or the command line's refusal.
fn system(name: &str) -> anyhow::Result<Box<dyn System>> {
    system_by_name(name).ok_or_else(|| {
        UsageError(format!(
            "unknown system `{name}`; expected one of: {}",
            rehabtune::tune::system::system_names().join(", ")
        ))
        .into()
    })
}

/// A preset as the command line reads it: a number if it parses as one.
fn preset_value(p: &str) -> toml::Value {
    p.parse::<i64>()
        .map_or_else(|_| toml::Value::String(p.into()), toml::Value::Integer)
}

/// The configuration `rehabtune eval --system S [--preset P] [--config F] [--set k=v]…` runs:
/// a key the system does not read is refused, then the layers are built and preflighted.
fn build(
    system: &dyn System,
    preset: Option<&str>,
    file: Option<&PathBuf>,
    sets: &[String],
) -> anyhow::Result<Config> {
    for s in sets {
        let Some((key, _)) = s.split_once('=') else {
            continue; // refused by the layers, as a malformed assignment
        };
        let key = key.trim();
        if !reads_key(system.keys(), key) {
            return Err(UsageError(format!(
                "--set {s}: `{key}` is not read by the {} system (its keys: {})",
                system.name(),
                system.keys().join(", ")
            ))
            .into());
        }
    }
    let base = system
        .base(preset.map(preset_value).as_ref())
        .map_err(UsageError)?;
    let origin = Origin::Preset(preset.unwrap_or("defaults").to_string());
    let mut layers = Layers::new(&base, origin);
    if let Some(f) = file {
        layers.file(f)?;
    }
    for s in sets {
        layers.set(s)?;
    }
    let config = layers.build()?;
    system.preflight(&config).map_err(UsageError)?;
    Ok(config)
}

/// The sections of `config` a system reads, as JSON (`full`: every section).
fn sections(system: &dyn System, config: &Config) -> anyhow::Result<Value> {
    let all = serde_json::to_value(config)?;
    let mut out = serde_json::Map::new();
    for (k, v) in all.as_object().into_iter().flatten() {
        if system
            .keys()
            .iter()
            .any(|r| r.split('.').next() == Some(k.as_str()))
        {
            out.insert(k.clone(), v.clone());
        }
    }
    Ok(Value::Object(out))
}

/// The layered configuration tree of `system` (`"gait"`, `"bws"`, `"full"`, `"synthetic"`) with
/// `preset`, `config_file` and the `sets` assignments (`"dotted.key=value"`), as a dict of the
/// sections the system reads. Refused input raises `RefusedError`.
#[pyfunction]
#[pyo3(signature = (system, preset=None, sets=Vec::new(), config_file=None))]
pub fn config<'py>(
    py: Python<'py>,
    system: &str,
    preset: Option<&str>,
    sets: Vec<String>,
    config_file: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let s = self::system(system).map_err(error)?;
    let c = build(&*s, preset, config_file.as_ref(), &sets).map_err(error)?;
    json_to_py(py, &sections(&*s, &c).map_err(error)?)
}

/// The names of the systems.
#[pyfunction]
pub fn system_names() -> Vec<&'static str> {
    rehabtune::tune::system::system_names()
}

/// One run's metrics and tables, before they become Python objects.
struct Run {
    metrics: Value,
    tables: Vec<(&'static str, rehabtune::output::Table)>,
}

/// Run one configuration of `system`, recording its time series if `record`.
fn run_one(system: &dyn System, c: &Config, record: bool) -> anyhow::Result<Run> {
    use rehabtune::cli;
    let mut tables = Vec::new();
    let metrics = match system.name() {
        "gait" => {
            if record {
                rehabtune::core::memory::fits(
                    "recording the gait run",
                    rehabtune::gait::recorded_bytes(&c.gait),
                )
                .map_err(UsageError)?;
            }
            let run = rehabtune::gait::simulate(&c.gait, record)?;
            if let Some(t) = cli::gait::timeseries_table(&run) {
                tables.push(("timeseries", t));
            }
            tables.push(("cycles", cli::gait::cycles_table(&run)));
            run.metrics_json()
        }
        "bws" => {
            if record {
                let scenario = rehabtune::bws::scenario::Scenario::new(&c.bws)?;
                rehabtune::core::memory::fits(
                    "recording the BWS run",
                    rehabtune::bws::recorded_bytes(&c.bws, scenario.duration),
                )
                .map_err(UsageError)?;
            }
            let run = rehabtune::bws::simulate(&c.bws, record)?;
            if record {
                tables.push(("timeseries", cli::bws::series_table(&run)));
            }
            run.to_json()
        }
        "full" => {
            let run = rehabtune::full::simulate(c, record)?;
            if let Some(s) = &run.series {
                tables.push(("timeseries", cli::full::series_table(s)));
            }
            if let Some(t) = cli::gait::timeseries_table(&run.gait) {
                tables.push(("gait_timeseries", t));
            }
            tables.push(("gait_cycles", cli::gait::cycles_table(&run.gait)));
            if record {
                tables.push(("bws_timeseries", cli::bws::series_table(&run.bws)));
            }
            run.metrics_json()
        }
        _ => system.run(c)?,
    };
    Ok(Run { metrics, tables })
}

/// One run of `system` (`rehabtune simulate`): `(metrics, tables)`, the metrics as the run's
/// `metrics.json` (a dict of floats, lists and nested dicts; times in s, forces in N, angles in
/// rad unless the name ends in `_deg`), the tables as dicts of NumPy columns: gait
/// `timeseries` (with `record`) and `cycles`; bws `timeseries`; full `timeseries`,
/// `gait_timeseries`, `gait_cycles` and `bws_timeseries`. The GIL is released while it runs.
#[pyfunction]
#[pyo3(signature = (system, preset=None, sets=Vec::new(), config_file=None, record=true))]
pub fn simulate<'py>(
    py: Python<'py>,
    system: &str,
    preset: Option<&str>,
    sets: Vec<String>,
    config_file: Option<PathBuf>,
    record: bool,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    let s = self::system(system).map_err(error)?;
    let c = build(&*s, preset, config_file.as_ref(), &sets).map_err(error)?;
    let run = watch(py, move || run_one(&*s, &c, record), &|| {}, None)?.map_err(error)?;
    let tables = PyDict::new(py);
    for (name, t) in run.tables {
        tables.set_item(name, table_to_py(py, t)?)?;
    }
    Ok((json_to_py(py, &run.metrics)?, tables))
}

/// Metrics of a run that did not finish: `{"status": "failed", "message": …}`.
fn failed(message: String) -> Value {
    json!({"status": "failed", "message": message})
}

/// Run `configs` of one system `lanes` at a time in lockstep ([`System::run_batch`]), the
/// chunks in parallel on the current pool; a chunk that panics is run again one by one.
fn run_lanes(system: &dyn System, configs: &[Config], lanes: usize) -> Vec<Value> {
    let catch = |f: &dyn Fn() -> Vec<anyhow::Result<Value>>| {
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(f))
    };
    let text = |r: anyhow::Result<Value>| r.unwrap_or_else(|e| failed(format!("{e:#}")));
    configs
        .par_chunks(lanes)
        .flat_map_iter(|chunk| {
            let refs: Vec<&Config> = chunk.iter().collect();
            match catch(&|| system.run_batch(&refs, lanes)) {
                Ok(runs) => runs.into_iter().map(text).collect::<Vec<_>>(),
                Err(_) => refs
                    .iter()
                    .map(|c| match catch(&|| vec![system.run(c)]) {
                        Ok(mut r) => text(r.remove(0)),
                        Err(_) => failed("the model panicked".into()),
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Run many configurations of one system (each a list of `sets` over the same preset and
/// file) in SIMD lanes over `threads` worker threads, the GIL released: their metrics, in
/// order (a run that failed: `{"status": "failed", "message": …}`). Bit for bit the metrics of
/// one run each. Ctrl-C stops it within about a second (`KeyboardInterrupt`).
#[pyfunction]
#[pyo3(signature = (system, points, preset=None, config_file=None, threads=None, lanes=None))]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    system: &str,
    points: Vec<Vec<String>>,
    preset: Option<&str>,
    config_file: Option<PathBuf>,
    threads: Option<usize>,
    lanes: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let s: Arc<dyn System> = Arc::from(self::system(system).map_err(error)?);
    let configs = points
        .iter()
        .enumerate()
        .map(|(i, sets)| {
            build(&*s, preset, config_file.as_ref(), sets)
                .map_err(|e| error(e.context(format!("configuration {i}"))))
        })
        .collect::<PyResult<Vec<Config>>>()?;
    let pool = pool(threads)?;
    let lanes = self::lanes(lanes)?;
    let stop = Arc::new(AtomicBool::new(false));
    let stop2 = stop.clone();
    let step = (pool.current_num_threads() * lanes * 4).max(1);
    let out = watch(
        py,
        move || {
            let mut out = Vec::with_capacity(configs.len());
            for part in configs.chunks(step) {
                if stop2.load(Ordering::Relaxed) {
                    break;
                }
                out.extend(pool.install(|| run_lanes(&*s, part, lanes)));
            }
            out
        },
        &|| stop.store(true, Ordering::Relaxed),
        None,
    )?;
    let list = PyList::empty(py);
    for m in &out {
        list.append(json_to_py(py, m)?)?;
    }
    Ok(list)
}
