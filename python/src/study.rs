//! A study in process: its search space, evaluations of points (`rehabtune eval --study`),
//! batches of them, and the whole study run into a folder (`rehabtune study`).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rehabtune::cli::study::{run_with, Hooks, StudyArgs};
use rehabtune::tune::eval::Evaluator;
use rehabtune::tune::log::Record;
use rehabtune::tune::point::{assign, Point};
use rehabtune::tune::progress::Progress;
use rehabtune::tune::space::Kind;
use serde_json::{json, Value};

use crate::convert::{error, json_to_py, panic_error, table_to_py};
use crate::work::{lanes, pool, watch, Counts};

type Inner = rehabtune::tune::Study;

/// An interrupt flag for a study run's budget, taken from a process-wide free list (cleared)
/// and put back when dropped.
struct InterruptFlag(&'static AtomicBool);

/// The flags no running study holds.
static FREE_FLAGS: Mutex<Vec<&'static AtomicBool>> = Mutex::new(Vec::new());

impl InterruptFlag {
    fn take() -> Self {
        let free = FREE_FLAGS.lock().unwrap_or_else(|e| e.into_inner()).pop();
        let flag = free.unwrap_or_else(|| Box::leak(Box::new(AtomicBool::new(false))));
        flag.store(false, Ordering::Relaxed);
        InterruptFlag(flag)
    }
}

impl Drop for InterruptFlag {
    fn drop(&mut self) {
        FREE_FLAGS
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(self.0);
    }
}

/// A validated study (the Python `rehabtune.Study` wraps it).
#[pyclass(module = "rehabtune._rehabtune", name = "Study", frozen)]
pub struct Study {
    inner: Arc<Inner>,
}

/// A parameter's value as JSON: an integer parameter's as an integer (as `eval` prints it).
fn value_json(kind: Kind, v: f64) -> Value {
    match kind {
        Kind::Integer => json!(v as i64),
        Kind::Real => json!(v),
    }
}

/// One evaluation as `rehabtune eval --study` prints it.
fn record_json(study: &Inner, r: &Record, point: &Point, threads: usize) -> Value {
    let params = &study.space.params;
    // The configuration keys assigned beside the parameters, as they ran (the study's base is
    // the point's).
    let keys = point.configured_keys();
    let configuration = match keys.is_empty() {
        true => serde_json::Map::new(),
        false => study
            .base
            .build()
            .map(|c| rehabtune::tune::point::ran(&c, &keys))
            .unwrap_or_default(),
    };
    json!({
        "status": r.status,
        "message": r.message,
        "objective": r.objectives[0],
        "objectives": study.objectives.iter().zip(&r.objectives)
            .map(|(o, v)| (o.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "parameters": params.iter().zip(&r.params)
            .map(|(p, v)| (p.key.clone(), value_json(p.kind, *v))).collect::<serde_json::Map<_, _>>(),
        "given": point.given_json(),
        "configuration": configuration,
        "metrics": r.metrics,
        "threads": threads,
        "wall_time": r.wall_time,
    })
}

impl Study {
    /// The study to evaluate `point` with: this one, or a copy with the point's base.
    fn for_point(&self, point: &mut Point) -> anyhow::Result<Arc<Inner>> {
        match point.base.take() {
            None => Ok(self.inner.clone()),
            Some(base) => {
                let mut s = Inner::from_text(&self.inner.path, &self.inner.text)?;
                s.base = base;
                Ok(Arc::new(s))
            }
        }
    }

    /// Assign every point (refused ones raise, naming the point).
    fn assign_all(&self, points: &[Vec<String>]) -> PyResult<Vec<Point>> {
        points
            .iter()
            .enumerate()
            .map(|(i, sets)| {
                assign(&self.inner, None, sets)
                    .map_err(|e| error(anyhow::Error::from(e).context(format!("point {i}"))))
            })
            .collect()
    }
}

#[pymethods]
impl Study {
    /// Validate a study given its TOML `text`; `path` names it in messages and anchors its
    /// relative files. Refused input raises `RefusedError` naming the line or key.
    #[new]
    fn new(text: &str, path: PathBuf) -> PyResult<Self> {
        let inner = Inner::from_text(&path, text).map_err(|e| error(e.into()))?;
        Ok(Study {
            inner: Arc::new(inner),
        })
    }

    /// The study file's text.
    #[getter]
    fn text(&self) -> &str {
        &self.inner.text
    }

    /// The study file's path (as given).
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// The system's name.
    #[getter]
    fn system(&self) -> &'static str {
        self.inner.system.name()
    }

    /// The FNV-1a hash of the text (hex), as the evaluation log's header records it.
    #[getter]
    fn hash(&self) -> &str {
        &self.inner.hash
    }

    /// The search space as `rehabtune eval --space` prints it.
    fn space<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json_to_py(py, &rehabtune::cli::eval::space_json(&self.inner))
    }

    /// Evaluate one point given as `sets` ("key=value"; unassigned parameters at their start),
    /// on `threads` threads: the dict `rehabtune eval --study … --set …` prints.
    #[pyo3(signature = (sets, threads=1, lanes=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        sets: Vec<String>,
        threads: usize,
        lanes: Option<usize>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let mut point = assign(&self.inner, None, &sets).map_err(|e| error(e.into()))?;
        let study = self.for_point(&mut point).map_err(error)?;
        let lanes = self::lanes(lanes)?;
        // One thread: on this thread, the GIL released (no hand-over to a worker and back);
        // more: on the pool of that many threads. The same record either way.
        let pool = if threads == 1 {
            None
        } else {
            Some(pool(Some(threads))?)
        };
        let out = py.detach(|| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                let run = || {
                    let ev = Evaluator::unlogged(&study).with_lanes(lanes);
                    let ev = if pool.is_none() { ev.inline() } else { ev };
                    let r = ev.evaluate(0, &point.values);
                    record_json(&study, &r, &point, threads)
                };
                match &pool {
                    Some(p) => p.install(run),
                    None => run(),
                }
            }))
        });
        json_to_py(py, &out.map_err(panic_error)?)
    }

    /// Evaluate many points (each a list of "key=value"), in SIMD lanes over `threads` worker
    /// threads with the GIL released: one dict per point as [`Study::evaluate`] gives it, in
    /// order, bit for bit the same. `progress(done, total, best)` is called about twice a
    /// second. Ctrl-C stops it within about a second (`KeyboardInterrupt`).
    #[pyo3(signature = (points, threads=None, lanes=None, progress=None))]
    fn evaluate_batch<'py>(
        &self,
        py: Python<'py>,
        points: Vec<Vec<String>>,
        threads: Option<usize>,
        lanes: Option<usize>,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyList>> {
        let mut assigned = self.assign_all(&points)?;
        let studies = assigned
            .iter_mut()
            .map(|p| self.for_point(p))
            .collect::<anyhow::Result<Vec<_>>>()
            .map_err(error)?;
        let pool = pool(threads)?;
        let lanes = self::lanes(lanes)?;
        let threads = pool.current_num_threads();
        let n = assigned.len() as u64;
        let stop = Arc::new(AtomicBool::new(false));
        let done = Arc::new(AtomicU64::new(0));
        let (stop2, done2) = (stop.clone(), done.clone());
        let shared = self.inner.clone();
        let step = (threads * lanes * 4).max(1);
        let job = move || -> Vec<Value> {
            let mut out: Vec<Option<Value>> = vec![None; assigned.len()];
            // The points on the study itself, in batches; those with their own base alone.
            let (own, mine): (Vec<usize>, Vec<usize>) =
                (0..assigned.len()).partition(|&i| Arc::ptr_eq(&studies[i], &shared));
            let ev = Evaluator::unlogged(&shared).with_lanes(lanes);
            for part in own.chunks(step) {
                if stop2.load(Ordering::Relaxed) {
                    return Vec::new();
                }
                let items: Vec<(u64, Vec<f64>)> = part
                    .iter()
                    .map(|&i| (i as u64, assigned[i].values.clone()))
                    .collect();
                let records = pool.install(|| ev.run_batch(&items)).expect("no log");
                for (&i, r) in part.iter().zip(&records) {
                    out[i] = Some(record_json(&shared, r, &assigned[i], threads));
                }
                done2.fetch_add(part.len() as u64, Ordering::Relaxed);
            }
            for i in mine {
                if stop2.load(Ordering::Relaxed) {
                    return Vec::new();
                }
                let study = &studies[i];
                let r = pool.install(|| {
                    Evaluator::unlogged(study)
                        .with_lanes(lanes)
                        .evaluate(i as u64, &assigned[i].values)
                });
                out[i] = Some(record_json(study, &r, &assigned[i], threads));
                done2.fetch_add(1, Ordering::Relaxed);
            }
            out.into_iter().map(|v| v.expect("evaluated")).collect()
        };
        let counts = move || -> Counts { (done.load(Ordering::Relaxed), Some(n), None) };
        let out = watch(
            py,
            job,
            &|| stop.store(true, Ordering::Relaxed),
            progress
                .as_ref()
                .map(|cb| (&counts as &dyn Fn() -> Counts, cb)),
        )?;
        let list = PyList::empty(py);
        for v in &out {
            list.append(json_to_py(py, v)?)?;
        }
        Ok(list)
    }

    /// Run the whole study into the folder `out` as `rehabtune study FILE --out OUT` does
    /// (the same options), the GIL released: a dict with `out`, `stop_reason`, `best` (the
    /// best evaluation's `id`, `status`, `objectives`, `parameters`, `metrics`, or None) and
    /// `evaluations` (the `evaluations.parquet` table as NumPy columns). `progress(done,
    /// total, best)` is called about twice a second. Ctrl-C stops starting new batches: the
    /// log and tables are written with `stop_reason = "interrupted"` (resume continues) and
    /// `KeyboardInterrupt` is raised.
    #[pyo3(signature = (out, threads=None, lanes=None, resume=false, shard=None, polish=None,
                        plots=true, sensitivity=true, progress=None))]
    #[allow(clippy::too_many_arguments)]
    fn run<'py>(
        &self,
        py: Python<'py>,
        out: PathBuf,
        threads: Option<usize>,
        lanes: Option<usize>,
        resume: bool,
        shard: Option<String>,
        polish: Option<u64>,
        plots: bool,
        sensitivity: bool,
        progress: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let study =
            Inner::from_text(&self.inner.path, &self.inner.text).map_err(|e| error(e.into()))?;
        let args = StudyArgs {
            file: self.inner.path.clone(),
            out: Some(out),
            threads,
            lanes,
            resume,
            shard,
            quiet: true,
            no_plots: !plots,
            no_sensitivity: !sensitivity,
            polish,
            dry_run: false,
            // Exact capping as the command line does it: the same points and best.
            no_cap: false,
            // The notebook's progress comes through the hook; no plain lines.
            progress_every: rehabtune::tune::progress::DEFAULT_LINES_EVERY,
        };
        // The budget holds a 'static reference: a flag from the process's free list, back on
        // it when the run ends (as many flags as runs were ever at once, not one per run).
        // (`watch` joins the run before this returns, so the guard outlives every use.)
        let guard = InterruptFlag::take();
        let flag: &'static AtomicBool = guard.0;
        let seen: Arc<Mutex<Option<Progress>>> = Arc::new(Mutex::new(None));
        let seen2 = seen.clone();
        let job = move || {
            let hooks = Hooks {
                progress: Some(Box::new(move |p: Progress| {
                    *seen2.lock().unwrap() = Some(p)
                })),
                interrupt: Some(flag),
                silent: true,
            };
            run_with(args, study, hooks)
        };
        let counts = move || -> Counts {
            match &*seen.lock().unwrap() {
                Some(p) => {
                    let best = p
                        .message()
                        .strip_prefix("best ")
                        .and_then(|b| b.parse().ok());
                    (p.position(), p.total(), best)
                }
                None => (0, None, None),
            }
        };
        let outcome = watch(
            py,
            job,
            &|| flag.store(true, Ordering::Relaxed),
            progress
                .as_ref()
                .map(|cb| (&counts as &dyn Fn() -> Counts, cb)),
        )?
        .map_err(error)?;
        let d = PyDict::new(py);
        d.set_item("out", outcome.out.clone())?;
        d.set_item("stop_reason", json_to_py(py, &json!(outcome.stop))?)?;
        let best = rehabtune::tune::report::best(&outcome.records)
            .map(|r| {
                let none = Point {
                    values: Vec::new(),
                    given: Vec::new(),
                    configured: Vec::new(),
                    base: None,
                };
                let mut v = record_json(&self.inner, r, &none, 0);
                let o = v.as_object_mut().expect("object");
                o.remove("given");
                o.remove("configuration");
                o.remove("threads");
                o.insert("id".into(), json!(r.id));
                o.insert("phase".into(), json!(r.phase));
                v
            })
            .unwrap_or(Value::Null);
        d.set_item("best", json_to_py(py, &best)?)?;
        let table = rehabtune::tune::report::table(&self.inner, &outcome.records);
        d.set_item("evaluations", table_to_py(py, table)?)?;
        Ok(d)
    }
}
