//! Errors cross the FFI once: every core error becomes a `ValueError` (bad
//! input) or `fmwr.SimulationDiverged` (a run that blew up).

use fmwr_core::Error;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

pyo3::create_exception!(_fmwr, SimulationDiverged, PyRuntimeError, "A simulation whose state, torques or weights became non-finite or exceeded 1e6; the message says when.");

/// Core error → Python exception.
pub fn to_py(e: Error) -> PyErr {
    match e {
        Error::Diverged { .. } => SimulationDiverged::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// A `ValueError` with this message.
pub fn value_error(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
