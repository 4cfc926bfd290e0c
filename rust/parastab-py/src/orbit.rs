//! Periodic orbits' building block: the flow over a span and its monodromy matrix.

use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use parastab_core::integrate::Options;
use parastab_core::model::N_DYNAMIC;
use parastab_core::orbit;
use pyo3::prelude::*;

use crate::error::CoreError;
use crate::{interrupt, CoreSystem};

/// (y(span), Φ, nfev): the state after `span` from `y0` (its position left as in y0) and
/// ∂y(span)/∂y0 over the first n_dynamic states, from the variational equations.
#[pyfunction]
#[pyo3(signature = (system, y0, span, rtol, atol, max_steps))]
#[allow(clippy::type_complexity)]
pub fn monodromy<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y0: PyReadonlyArray1<'py, f64>,
    span: f64,
    rtol: f64,
    atol: f64,
    max_steps: usize,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>, usize)> {
    let y0 = crate::state_from(&y0)?;
    let inner = &system.inner;
    if !inner.lag.is_none() {
        // The flow and its variational equations are Wolf's quasi-steady 21 states.
        return Err(crate::error::parameter_error(format!(
            "tau1 = {:?}, tau3 = {:?}: the monodromy is of the quasi-steady model only; it \
             must be tau1 = tau3 = 0",
            inner.lag.tau1, inner.lag.tau3
        )));
    }
    let (y, phi, stats) = interrupt::run_or_raise(py, |stop| {
        let options = Options {
            rtol,
            atol,
            max_steps,
            interrupt: stop.clone(),
            ..Options::default()
        };
        orbit::monodromy(inner, &y0, span, &options)
    })?
    .map_err(CoreError)?;
    let rows: Vec<f64> = (0..N_DYNAMIC)
        .flat_map(|i| (0..N_DYNAMIC).map(move |j| phi[(i, j)]))
        .collect();
    let phi = PyArray1::from_vec(py, rows).reshape([N_DYNAMIC, N_DYNAMIC])?;
    Ok((PyArray1::from_slice(py, y.as_slice()), phi, stats.nfev))
}
