//! Work off the Python thread: rayon pools (one per thread count, kept for the process) and
//! [`watch`], which runs a job on a worker thread with the GIL released while the calling thread
//! checks for Ctrl-C (`Python::check_signals`) and reports progress every fraction of a second.

use std::panic::AssertUnwindSafe;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use pyo3::prelude::*;

use crate::convert::{error, panic_error};

/// How often the calling thread looks for a signal while the work runs.
const POLL: Duration = Duration::from_millis(50);

/// How often a progress callback is called (and at the end).
const REPORT: Duration = Duration::from_millis(500);

/// A rayon pool of `threads` workers (default: all cores), refused as `--threads` is outside
/// 1..=256. Pools are built once per thread count and kept.
/// A forked child (multiprocessing's "fork") has none of its parent's worker threads: the
/// parent's pools are forgotten there (never joined) and new ones built.
pub fn pool(threads: Option<usize>) -> PyResult<Arc<rayon::ThreadPool>> {
    type Pools = (u32, Vec<(Option<usize>, Arc<rayon::ThreadPool>)>);
    static POOLS: Mutex<Pools> = Mutex::new((0, Vec::new()));
    let mut guard = POOLS.lock().unwrap_or_else(|e| e.into_inner());
    let (pid, pools) = &mut *guard;
    if *pid != std::process::id() {
        std::mem::forget(std::mem::take(pools));
        *pid = std::process::id();
    }
    if let Some((_, p)) = pools.iter().find(|(n, _)| *n == threads) {
        return Ok(p.clone());
    }
    let p = Arc::new(rehabtune::cli::study::pool(threads).map_err(error)?);
    pools.push((threads, p.clone()));
    Ok(p)
}

/// `lanes`: 1, 2, 4 or 8 (default the CPU's SIMD width), refused as `--lanes` is.
pub fn lanes(lanes: Option<usize>) -> PyResult<usize> {
    rehabtune::cli::study::parse_lanes(lanes).map_err(|e| error(e.into()))
}

/// Progress as (done, total if known, best first objective so far).
pub type Counts = (u64, Option<u64>, Option<f64>);

/// Run `job` on a worker thread with the GIL released. Every [`POLL`] the calling thread checks
/// for signals: on Ctrl-C (or any exception a signal handler raises) it calls `stop`, waits for
/// the job to wind down (it stops at its next batch) and raises that exception. With
/// `progress`, `callback(done, total, best)` is called every [`REPORT`] while the counts
/// change, and once at the end; an exception it raises stops the job as Ctrl-C does. A panic
/// of the job is raised as `RustPanic`.
pub fn watch<T: Send + 'static>(
    py: Python<'_>,
    job: impl FnOnce() -> T + Send + 'static,
    stop: &dyn Fn(),
    progress: Option<(&dyn Fn() -> Counts, &Bound<'_, PyAny>)>,
) -> PyResult<T> {
    let finished = Arc::new(AtomicBool::new(false));
    let (flag, caller) = (finished.clone(), std::thread::current());
    let handle = std::thread::Builder::new()
        .name("rehabtune".into())
        .spawn(move || {
            let r = std::panic::catch_unwind(AssertUnwindSafe(job));
            flag.store(true, Ordering::Release);
            caller.unpark();
            r
        })
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("no thread: {e}")))?;
    let mut last: Option<Counts> = None;
    let mut reported = Instant::now();
    let mut report = |force: bool| -> PyResult<()> {
        if let Some((counts, callback)) = &progress {
            let now = counts();
            if (force || reported.elapsed() >= REPORT) && last != Some(now) {
                reported = Instant::now();
                last = Some(now);
                callback.call1(now)?;
            }
        }
        Ok(())
    };
    let mut failure: Option<PyErr> = None;
    loop {
        // Woken by the worker when it ends (or spuriously), at the latest after POLL.
        if !finished.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(POLL));
        }
        if finished.load(Ordering::Acquire) {
            break;
        }
        if let Err(e) = py.check_signals().and_then(|()| report(false)) {
            stop();
            failure = Some(e);
            break;
        }
    }
    let joined = py.detach(move || handle.join());
    if let Some(e) = failure {
        return Err(e);
    }
    let out = match joined {
        Ok(Ok(v)) => v,
        Ok(Err(p)) | Err(p) => return Err(panic_error(p)),
    };
    report(true)?;
    Ok(out)
}

/// Panic in Rust on a worker thread (for the tests: a panic must become `RustPanic`).
#[pyfunction]
pub fn panic_for_test(py: Python<'_>) -> PyResult<()> {
    watch(py, || panic!("a test panic"), &|| {}, None)
}
