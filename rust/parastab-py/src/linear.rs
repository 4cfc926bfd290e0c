//! Bindings of the linear stability engine: conversion, detaching, error mapping.

use numpy::{Complex64, PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use parastab_core::linear::{
    self, AnyAnalysis, GeneralSolution, LinearError, Mode, ModeTerm, SweepPoint,
    LINEAR_STATE_NAMES, N_STATES,
};
use parastab_core::model::{self, State, N_DYNAMIC, N_LAGGED, N_QUAT, N_QUAT_LAGGED};
use parastab_core::params::{Froude, I1Convention, Lag, LagForm, Ratios};
use parastab_core::roots;
use parastab_core::runs::ModelChoice;
use pyo3::prelude::*;

use crate::error::{self, CoreError};
use crate::CoreSystem;

/// Points per detached chunk of a batch: short enough to answer Ctrl-C within a second.
const SIGNAL_CHUNK: usize = 1 << 16;

fn x0_from(x0: &[f64]) -> PyResult<[f64; N_STATES]> {
    <[f64; N_STATES]>::try_from(x0).map_err(|_| {
        error::parameter_error(format!(
            "x0 has length {}; it must have length {N_STATES} (LINEAR_STATE_NAMES)",
            x0.len()
        ))
    })
}

fn matrix<'py>(
    py: Python<'py>,
    rows: usize,
    cols: usize,
    f: impl Fn(usize, usize) -> f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let data: Vec<Vec<f64>> = (0..rows)
        .map(|i| (0..cols).map(|j| f(i, j)).collect())
        .collect();
    Ok(PyArray2::from_vec2(py, &data)?)
}

/// The linear analysis of one system (Eqs. 26–35), computed in Rust: quasi-steady, or with
/// first-order lags (7 + n states).
#[pyclass(frozen, module = "parastab._core")]
pub struct LinearCore {
    inner: AnyAnalysis,
}

/// Per root: (Re, Im, natural frequency, damping ratio, period, time to half, to double).
type ModeRow = (f64, f64, f64, f64, f64, f64, f64);

fn mode_row(m: &Mode) -> ModeRow {
    (
        m.root.re,
        m.root.im,
        m.natural_frequency,
        m.damping_ratio,
        m.period,
        m.time_to_half,
        m.time_to_double,
    )
}

type Terms = Vec<Vec<(f64, f64, f64, f64)>>;

fn terms_of(
    n: usize,
    terms: impl Fn(usize) -> Result<Vec<ModeTerm>, LinearError>,
) -> PyResult<Terms> {
    (0..n)
        .map(|i| {
            Ok(terms(i)
                .map_err(CoreError::from)?
                .iter()
                .map(|t| (t.sigma, t.omega, t.a, t.b))
                .collect())
        })
        .collect()
}

#[pymethods]
impl LinearCore {
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let g = match &self.inner {
            AnyAnalysis::QuasiSteady(a) => &a.g,
            AnyAnalysis::Lagged(a) => &a.g,
        };
        PyArray1::from_slice(py, g)
    }

    #[getter]
    fn polynomial<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => PyArray1::from_slice(py, &a.polynomial),
            AnyAnalysis::Lagged(a) => PyArray1::from_slice(py, &a.polynomial),
        }
    }

    #[getter]
    fn roots<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<Complex64>> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => PyArray1::from_slice(py, &a.roots),
            AnyAnalysis::Lagged(a) => PyArray1::from_slice(py, &a.roots),
        }
    }

    /// The names of the states, in the order of the state matrix.
    #[getter]
    fn state_names(&self) -> Vec<&'static str> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(_) => LINEAR_STATE_NAMES.to_vec(),
            AnyAnalysis::Lagged(a) => a.state_names(),
        }
    }

    #[getter]
    fn state_matrix<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => {
                let a = &a.state_matrix;
                matrix(py, N_STATES, N_STATES, |i, j| a[(i, j)])
            }
            AnyAnalysis::Lagged(a) => {
                let a = &a.state_matrix;
                matrix(py, a.nrows(), a.ncols(), |i, j| a[(i, j)])
            }
        }
    }

    #[getter]
    fn axial_root(&self) -> f64 {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => a.axial_root,
            AnyAnalysis::Lagged(a) => a.axial_root,
        }
    }

    #[getter]
    fn lambda_p(&self) -> f64 {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => a.lambda_p(),
            AnyAnalysis::Lagged(a) => a.lambda_p(),
        }
    }

    /// Per root: (Re, Im, natural frequency, damping ratio, period, time to half, to double).
    fn modes(&self) -> Vec<ModeRow> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => a.modes().iter().map(mode_row).collect(),
            AnyAnalysis::Lagged(a) => a.modes().iter().map(mode_row).collect(),
        }
    }

    /// The general solution for x0: (amplitudes (n, n) complex, terms per state, the full
    /// initial state).
    #[allow(clippy::type_complexity)]
    fn general_solution<'py>(
        &self,
        py: Python<'py>,
        x0: Vec<f64>,
    ) -> PyResult<(Bound<'py, PyArray2<Complex64>>, Terms, Vec<f64>)> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => {
                let solution: GeneralSolution = a
                    .general_solution(&x0_from(&x0)?)
                    .map_err(CoreError::from)?;
                let amp = &solution.amplitudes;
                let rows: Vec<Vec<Complex64>> = (0..N_STATES)
                    .map(|i| (0..N_STATES).map(|k| amp[(i, k)]).collect())
                    .collect();
                let terms = terms_of(N_STATES, |i| solution.terms(i))?;
                Ok((PyArray2::from_vec2(py, &rows)?, terms, x0))
            }
            AnyAnalysis::Lagged(a) => {
                let solution = a.general_solution(&x0).map_err(CoreError::from)?;
                let n = solution.roots.len();
                let amp = &solution.amplitudes;
                let rows: Vec<Vec<Complex64>> = (0..n)
                    .map(|i| (0..n).map(|k| amp[(i, k)]).collect())
                    .collect();
                let terms = terms_of(n, |i| solution.terms(i))?;
                Ok((PyArray2::from_vec2(py, &rows)?, terms, solution.x0))
            }
        }
    }

    /// The modal solution for x0 evaluated at times t: shape (n, len(t)).
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        x0: Vec<f64>,
        t: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => {
                let solution = a
                    .general_solution(&x0_from(&x0)?)
                    .map_err(CoreError::from)?;
                let x = py.detach(|| solution.evaluate_many(&t));
                matrix(py, N_STATES, t.len(), |i, j| x[j][i])
            }
            AnyAnalysis::Lagged(a) => {
                let solution = a.general_solution(&x0).map_err(CoreError::from)?;
                let x = py.detach(|| solution.evaluate_many(&t));
                matrix(py, solution.roots.len(), t.len(), |i, j| x[j][i])
            }
        }
    }

    /// The response by the matrix exponential at times t: shape (n, len(t)).
    fn response<'py>(
        &self,
        py: Python<'py>,
        t: Vec<f64>,
        x0: Vec<f64>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        match &self.inner {
            AnyAnalysis::QuasiSteady(a) => {
                let x0 = x0_from(&x0)?;
                let x = py.detach(|| a.response(&t, &x0)).map_err(CoreError::from)?;
                matrix(py, N_STATES, t.len(), |i, j| x[j][i])
            }
            AnyAnalysis::Lagged(a) => {
                let x = py.detach(|| a.response(&t, &x0)).map_err(CoreError::from)?;
                matrix(py, a.n_states(), t.len(), |i, j| x[j][i])
            }
        }
    }
}

/// The linear analysis of `system`, with its lags if it has any.
#[pyfunction]
pub fn linear_analysis(system: &CoreSystem) -> PyResult<LinearCore> {
    let inner = AnyAnalysis::new(&system.inner).map_err(CoreError::from)?;
    Ok(LinearCore { inner })
}

/// The roots of `system`'s delayed characteristic function nearest the imaginary axis:
/// (G, roots, λp, (c, r) the certificate box's real extent, its half-height, the zeros in
/// it by the argument principle).
#[pyfunction]
#[allow(clippy::type_complexity)]
pub fn delay_analysis<'py>(
    py: Python<'py>,
    system: &CoreSystem,
) -> PyResult<(
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<Complex64>>,
    f64,
    (f64, f64),
    f64,
    usize,
)> {
    let (g, d) = py
        .detach(|| linear::delay_analysis(&system.inner))
        .map_err(CoreError::from)?;
    Ok((
        PyArray1::from_slice(py, &g),
        PyArray1::from_slice(py, &d.roots),
        d.lambda_p,
        d.box_re,
        d.box_im,
        d.zeros_in_box,
    ))
}

/// The lag form named `name`.
pub(crate) fn lag_form(name: &str) -> PyResult<LagForm> {
    match name {
        "first_order" => Ok(LagForm::FirstOrder),
        "delay" => Ok(LagForm::Delay),
        other => Err(error::parameter_error(format!(
            "lag = {other:?} is out of range; it must be \"first_order\" or \"delay\""
        ))),
    }
}

/// The exact Jacobian of the right-hand side at time `t` and state `y`: over the first 21
/// states (21, 21), or over all 24 with `full` (the position feeds back in a wind that
/// varies in space). With first-order lags `y` has 28 states and the Jacobian is over all
/// of them (28, 28), whatever `full`. With quaternion attitudes, over all the quaternion
/// model's states (27, 27; or 31, 31 with lags), whatever `full`.
#[pyfunction]
#[pyo3(signature = (system, y, t = 0.0, full = false))]
pub fn jacobian<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
    t: f64,
    full: bool,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let t = crate::finite_time(t)?;
    match crate::model_choice(system)? {
        ModelChoice::Quaternion => {
            let state: State<f64, N_QUAT> = crate::state_of(&y, &model::QUAT_RIGID)?;
            let m = model::QuatModel::new(&system.inner);
            let j = py.detach(|| model::jacobian_of(&m, t, &state));
            return matrix(py, N_QUAT, N_QUAT, |r, c| j[(r, c)]);
        }
        ModelChoice::QuaternionLag => {
            let state: State<f64, N_QUAT_LAGGED> = crate::state_of(&y, &model::QUAT_RIGID_LAGGED)?;
            let m = model::QuatLaggedModel::new(&system.inner);
            let j = py.detach(|| model::jacobian_of(&m, t, &state));
            return matrix(py, N_QUAT_LAGGED, N_QUAT_LAGGED, |r, c| j[(r, c)]);
        }
        _ => {}
    }
    if crate::model_choice(system)? == ModelChoice::FirstOrderLag {
        let state: State<f64, N_LAGGED> = crate::state_of(&y, &model::EULER_RIGID_LAGGED)?;
        let j = py.detach(|| model::lagged_jacobian(&system.inner, t, &state));
        return matrix(py, N_LAGGED, N_LAGGED, |r, c| j[(r, c)]);
    }
    let state: State<f64> = crate::state_from(&y)?;
    if full {
        let j = py.detach(|| model::jacobian_full(&system.inner, t, &state));
        matrix(py, model::N_STATES, model::N_STATES, |r, c| j[(r, c)])
    } else {
        let j = py.detach(|| model::jacobian_at(&system.inner, t, &state));
        matrix(py, N_DYNAMIC, N_DYNAMIC, |r, c| j[(r, c)])
    }
}

const SYMBOLS: [&str; 17] = [
    "CNa1", "CT1", "rA", "Bm", "Bi", "r1g", "rD1", "r21", "CI1", "CNa3", "CT3", "r4T", "r3T",
    "rD3", "CI3", "tau1", "tau3",
];

/// The columns of τ1 and τ3 (in t*) among the sweep's columns.
const TAU_COLUMNS: [usize; 2] = [15, 16];

/// The sweep's columns, read in place: each of the batch's length, or 1 for a constant.
/// Points are built on the fly in the worker threads, so no array of points is stored.
struct Columns<'a> {
    cols: Vec<&'a [f64]>,
    n: usize,
    froude_is_ratio: bool,
    convention: I1Convention,
}

impl<'a> Columns<'a> {
    fn new(
        columns: &'a [PyReadonlyArray1<'_, f64>],
        froude_is_ratio: bool,
        convention: I1Convention,
    ) -> PyResult<Self> {
        let cols = columns
            .iter()
            .map(|c| c.as_slice())
            .collect::<Result<Vec<_>, _>>()?;
        if cols.len() != SYMBOLS.len() + 1 {
            return Err(error::parameter_error(format!(
                "expected {} columns (the paper symbols and Fr), got {}",
                SYMBOLS.len() + 1,
                cols.len()
            )));
        }
        let n = cols.iter().map(|c| c.len()).max().unwrap_or(0);
        if cols.iter().any(|c| c.len() != n && c.len() != 1) {
            return Err(error::parameter_error(
                "every column must have the batch's length or length 1",
            ));
        }
        Ok(Self {
            cols,
            n,
            froude_is_ratio,
            convention,
        })
    }

    /// Whether every point's τ1 and τ3 are 0: the quasi-steady sweep, exactly.
    fn without_lag(&self) -> bool {
        TAU_COLUMNS
            .iter()
            .all(|&k| self.cols[k].iter().all(|&t| t == 0.0))
    }

    /// The lags at point `i`, unchecked (the point's λp checks them).
    fn lag(&self, i: usize, form: LagForm) -> Lag {
        let v = |k: usize| {
            let c = self.cols[k];
            if c.len() == 1 {
                c[0]
            } else {
                c[i]
            }
        };
        Lag {
            tau1: v(TAU_COLUMNS[0]),
            tau3: v(TAU_COLUMNS[1]),
            form,
        }
    }

    fn point(&self, i: usize) -> SweepPoint {
        let v = |k: usize| {
            let c = self.cols[k];
            if c.len() == 1 {
                c[0]
            } else {
                c[i]
            }
        };
        let fr = v(17);
        SweepPoint {
            ratios: Ratios {
                ct1: v(1),
                ct3: v(10),
                r_a: v(2),
                bm: v(3),
                bi: v(4),
                r1g: v(5),
                rd1: v(6),
                r21: v(7),
                ci1: v(8),
                r4t: v(11),
                r3t: v(12),
                rd3: v(13),
                ci3: v(14),
                froude: if self.froude_is_ratio {
                    Froude::Ratio(fr)
                } else {
                    Froude::Value(fr)
                },
                i1_convention: self.convention,
            },
            cn_alpha1: v(0),
            cn_alpha3: v(9),
        }
    }
}

fn convention(name: &str) -> PyResult<I1Convention> {
    match name {
        "paper" => Ok(I1Convention::Paper),
        "consistent" => Ok(I1Convention::Consistent),
        other => Err(error::parameter_error(format!(
            "i1_convention = {other:?} is out of range; it must be \"paper\" or \"consistent\""
        ))),
    }
}

/// `f(i)` into `out[i]` for every i, in parallel, in chunks with a check for Ctrl-C between
/// them; the first point that fails, if any, by index.
fn chunked_into<T: Send, E: Send>(
    py: Python<'_>,
    out: &mut [T],
    n_threads: Option<usize>,
    f: impl Fn(usize) -> Result<T, E> + Sync,
) -> PyResult<Option<(usize, E)>> {
    for start in (0..out.len()).step_by(SIGNAL_CHUNK) {
        py.check_signals()?;
        let end = (start + SIGNAL_CHUNK).min(out.len());
        let chunk = &mut out[start..end];
        let errors = py
            .detach(|| linear::batch_into(chunk, n_threads, |k| f(start + k)))
            .map_err(CoreError::from)?;
        if let Some((i, e)) = errors.into_iter().next() {
            return Ok(Some((start + i, e)));
        }
    }
    Ok(None)
}

/// The error of sweep point `index`.
fn at_point(index: usize, e: LinearError) -> PyErr {
    CoreError::from(LinearError::AtPoint {
        index,
        source: Box::new(e),
    })
    .into()
}

/// λp at every point of a sweep. `columns` are the 15 paper symbols and τ1, τ3 in the order
/// of `SWEEP_SYMBOLS`, then Fr (or Fr/Fr_m when `froude_is_ratio`), flattened: each of the
/// batch's length, or of length 1 for a constant. `lag` is the lags' form.
#[pyfunction]
#[pyo3(signature = (columns, froude_is_ratio, i1_convention, n_threads, lag = "first_order"))]
pub fn lambda_p_batch<'py>(
    py: Python<'py>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    froude_is_ratio: bool,
    i1_convention: &str,
    n_threads: Option<usize>,
    lag: &str,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let columns = Columns::new(&columns, froude_is_ratio, convention(i1_convention)?)?;
    let form = lag_form(lag)?;
    let array = PyArray1::<f64>::zeros(py, columns.n, false);
    let mut values = array.readwrite();
    let failed = if columns.without_lag() {
        // The quasi-steady sweep, untouched.
        chunked_into(py, values.as_slice_mut()?, n_threads, |i| {
            columns.point(i).lambda_p()
        })?
    } else {
        chunked_into(py, values.as_slice_mut()?, n_threads, |i| {
            columns.point(i).lagged_lambda_p(&columns.lag(i, form))
        })?
    };
    match failed {
        Some((i, e)) => Err(at_point(i, e)),
        None => Ok(array),
    }
}

/// The 7 sorted roots at every point of a sweep, shape (n, 7); arguments as `lambda_p_batch`.
#[pyfunction]
#[pyo3(signature = (columns, froude_is_ratio, i1_convention, n_threads))]
pub fn roots_batch<'py>(
    py: Python<'py>,
    columns: Vec<PyReadonlyArray1<'py, f64>>,
    froude_is_ratio: bool,
    i1_convention: &str,
    n_threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
    let columns = Columns::new(&columns, froude_is_ratio, convention(i1_convention)?)?;
    if !columns.without_lag() {
        return Err(error::parameter_error(
            "tau1 and tau3 must be 0 in roots_batch: a lagged point has 7 + n roots; use \
             linear_analysis for the roots with a lag, or lambda_p for λp",
        ));
    }
    let array = PyArray2::<Complex64>::zeros(py, (columns.n, N_STATES), false);
    let mut values = array.readwrite();
    let (rows, _) = values.as_slice_mut()?.as_chunks_mut::<N_STATES>();
    let failed = chunked_into(py, rows, n_threads, |i| columns.point(i).roots())?;
    match failed {
        Some((i, e)) => Err(at_point(i, e)),
        None => Ok(array),
    }
}

/// The 7 sorted roots of each row of `coefficients`, shape (n, 8), highest power first.
#[pyfunction]
#[pyo3(signature = (coefficients, n_threads))]
pub fn polynomial_roots<'py>(
    py: Python<'py>,
    coefficients: PyReadonlyArray2<'py, f64>,
    n_threads: Option<usize>,
) -> PyResult<Bound<'py, PyArray2<Complex64>>> {
    let a = coefficients.as_array();
    if a.ncols() != 8 {
        return Err(error::parameter_error(format!(
            "coefficients has {} columns; a degree-7 polynomial has 8",
            a.ncols()
        )));
    }
    let a = a.as_standard_layout();
    let (polys, _) = a.as_slice().unwrap_or_default().as_chunks::<8>();
    let array = PyArray2::<Complex64>::zeros(py, (polys.len(), N_STATES), false);
    let mut values = array.readwrite();
    let (rows, _) = values.as_slice_mut()?.as_chunks_mut::<N_STATES>();
    let failed = chunked_into(py, rows, n_threads, |i| roots::roots7(&polys[i]))?;
    match failed {
        Some((i, e)) => Err(error::parameter_error(format!("coefficients[{i}]: {e}"))),
        None => Ok(array),
    }
}

/// The order of the sweep columns.
pub fn sweep_symbols() -> Vec<&'static str> {
    SYMBOLS.to_vec()
}
