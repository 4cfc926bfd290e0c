//! The one place where core errors become Python exceptions.

use parastab_core::ParamError;
use pyo3::PyErr;

// The class lives in pure Python so that the reference implementation raises it too.
pyo3::import_exception!(parastab._errors, ParameterError);
pyo3::import_exception!(parastab._errors, SimulationError);

/// A core error on its way to Python (the orphan rule forbids `From<ParamError> for PyErr`).
pub struct CoreError(pub ParamError);

impl From<CoreError> for PyErr {
    fn from(e: CoreError) -> Self {
        ParameterError::new_err(e.0.to_string())
    }
}

/// A ParameterError with a free-form message.
pub fn parameter_error(message: impl Into<String>) -> PyErr {
    ParameterError::new_err(message.into())
}

/// A ParameterError for a required key that is absent.
pub fn missing(key: &str) -> PyErr {
    parameter_error(format!("{key} is required but was not given"))
}

/// A SimulationError: a computation failed for a reason other than bad input.
pub fn simulation_error(message: impl Into<String>) -> PyErr {
    SimulationError::new_err(message.into())
}
