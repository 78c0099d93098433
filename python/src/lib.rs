//! `rehabtune._rehabtune`: the extension module of the Python package `rehabtune` (the
//! pure-Python part, `rehabtune/`, wraps it with dict and DataFrame-friendly types).
//!
//! Everything runs the library's own code paths: configurations are layered as the command
//! line layers them (`crate::config::Layers`), a study point is assigned as `rehabtune eval
//! --study … --set …` assigns it ([`rehabtune::tune::point::assign`]), evaluated by the study's
//! [`rehabtune::tune::eval::Evaluator`], and a whole study runs through
//! [`rehabtune::cli::study::run_with`], so results are bit for bit the command line's. Long work
//! runs on worker threads with the GIL released while the calling thread watches for Ctrl-C
//! (`work`).

use pyo3::prelude::*;

mod convert;
mod simulate;
mod study;
mod work;

pyo3::create_exception!(
    _rehabtune,
    RefusedError,
    pyo3::exceptions::PyValueError,
    "Bad input refused before anything runs: an unknown or unread key, a value outside its \
     allowed range, an unreadable study. The message is the command line's (exit status 2)."
);

pyo3::create_exception!(
    _rehabtune,
    RustPanic,
    pyo3::exceptions::PyRuntimeError,
    "The Rust code panicked (a bug): the work was abandoned, the interpreter goes on."
);

/// The extension module.
#[pymodule]
fn _rehabtune(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("RefusedError", py.get_type::<RefusedError>())?;
    m.add("RustPanic", py.get_type::<RustPanic>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("lane_width", rehabtune::core::lane_width())?;
    m.add_function(wrap_pyfunction!(simulate::config, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::system_names, m)?)?;
    m.add_function(wrap_pyfunction!(work::panic_for_test, m)?)?;
    m.add_class::<study::Study>()?;
    Ok(())
}
