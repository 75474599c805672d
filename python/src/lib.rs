//! `hiirl._hiirl`: hiirl's learning core for Python (PyO3), numpy arrays in and out.
//!
//! The pure-Python package `hiirl` (python/hiirl/__init__.py) re-exports everything here and
//! adds what needs no Rust (`from_minigrid`). Every entry point checks its arguments' shapes
//! and ranges before the core sees them (the core asserts its invariants), and runs the core
//! under [`guard`], so that a panic becomes a Python `RuntimeError`, never an abort.

mod arrays;
mod passes;
mod run;
mod worlds;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Run `f`, turning a panic inside the core into a `RuntimeError` (the last guard: the
/// arguments were checked before, so a panic here is a bug worth reporting).
pub(crate) fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|p| {
        let msg = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into());
        Err(PyRuntimeError::new_err(format!(
            "hiirl's core panicked (a bug: please report it): {msg}"
        )))
    })
}

/// A `ValueError` carrying `e`'s sentence.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// The native module: classes `Mdp` and `World`, the passes and the loop.
#[pymodule]
fn _hiirl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("N_ACTIONS", hiirl::world::N_ACTIONS)?;
    m.add_class::<worlds::PyMdp>()?;
    m.add_class::<worlds::PyWorld>()?;
    m.add_function(wrap_pyfunction!(worlds::load_world, m)?)?;
    m.add_function(wrap_pyfunction!(worlds::parse_world, m)?)?;
    m.add_function(wrap_pyfunction!(passes::soft_value_iteration, m)?)?;
    m.add_function(wrap_pyfunction!(passes::state_visitation, m)?)?;
    m.add_function(wrap_pyfunction!(passes::maxent_irl, m)?)?;
    m.add_function(wrap_pyfunction!(passes::shortest_path, m)?)?;
    m.add_function(wrap_pyfunction!(run::replay, m)?)?;
    m.add_function(wrap_pyfunction!(run::teach, m)?)?;
    Ok(())
}
