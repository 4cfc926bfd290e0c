//! PyO3 bindings of `parastab-core`, built as `parastab._core`.
//!
//! This crate converts types, releases the GIL and maps errors. Nothing numerical lives
//! here; the public Python API wraps these functions in `python/parastab`.

use std::collections::HashMap;

use numpy::ndarray::Array3;
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
};
use std::sync::Mutex;

use parastab_core::integrate::{
    DenseParts, DenseSolution, Direction, Event, IntegrateError, Options, Output,
};
use parastab_core::model::{self, Dynamics, Layout, State, N_LAGGED, N_STATES};
use parastab_core::params::LagForm;
use parastab_core::runs::{ModelChoice, RunModel, Wolf};
use parastab_core::simulate::{self as sim, ContinuousSolution, Outcome, SimOptions};
use parastab_core::with_model;
use parastab_core::{Dimensionless, Froude, I1Convention, Physical, Ratios, System};
use pyo3::prelude::*;
use pyo3::types::PyDict;

mod batch;
#[cfg(feature = "bench")]
mod bench;
mod config;
mod convert;
mod error;
mod interrupt;
mod linear;
mod orbit;
#[cfg(feature = "testing")]
mod testing;

use error::{missing, CoreError};

type Params = HashMap<String, f64>;

fn get(params: &Params, key: &str) -> PyResult<f64> {
    params.get(key).copied().ok_or_else(|| missing(key))
}

fn to_dict<'py>(py: Python<'py>, d: &Dimensionless) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for (k, v) in [
        ("k1", d.k1),
        ("i1", d.i1),
        ("k3", d.k3),
        ("i3", d.i3),
        ("r1", d.r1),
        ("r2", d.r2),
        ("r3", d.r3),
        ("r4", d.r4),
        ("rA", d.r_a),
        ("r1g", d.r1g),
        ("r3g", d.r3g),
        ("CT0", d.ct0),
    ] {
        out.set_item(k, v)?;
    }
    Ok(out)
}

/// The dimensionless set from the paper's ratios (Eq. 22).
///
/// `params` holds CT1 CT3 rA Bm Bi r1g rD1 r21 CI1 r4T r3T rD3 CI3 and one of Fr, Fr_ratio.
#[pyfunction]
fn dimensionless_from_ratios<'py>(
    py: Python<'py>,
    params: Params,
    i1_convention: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let froude = match (params.get("Fr"), params.get("Fr_ratio")) {
        (Some(&fr), None) => Froude::Value(fr),
        (None, Some(&ratio)) => Froude::Ratio(ratio),
        _ => {
            return Err(error::parameter_error(
                "give exactly one of Fr and Fr_ratio",
            ))
        }
    };
    let i1_convention = match i1_convention {
        "paper" => I1Convention::Paper,
        "consistent" => I1Convention::Consistent,
        other => {
            return Err(error::parameter_error(format!(
                "i1_convention = {other:?} is out of range; it must be \"paper\" or \"consistent\""
            )))
        }
    };
    let ratios = Ratios {
        ct1: get(&params, "CT1")?,
        ct3: get(&params, "CT3")?,
        r_a: get(&params, "rA")?,
        bm: get(&params, "Bm")?,
        bi: get(&params, "Bi")?,
        r1g: get(&params, "r1g")?,
        rd1: get(&params, "rD1")?,
        r21: get(&params, "r21")?,
        ci1: get(&params, "CI1")?,
        r4t: get(&params, "r4T")?,
        r3t: get(&params, "r3T")?,
        rd3: get(&params, "rD3")?,
        ci3: get(&params, "CI3")?,
        froude,
        i1_convention,
    };
    let d = ratios.dimensionless().map_err(CoreError::from)?;
    to_dict(py, &d)
}

/// The dimensionless set and C0 (m/s) from physical SI inputs (Eq. 14).
#[pyfunction]
fn dimensionless_from_physical<'py>(
    py: Python<'py>,
    params: Params,
) -> PyResult<(Bound<'py, PyDict>, f64)> {
    let physical = Physical {
        m1: get(&params, "m1")?,
        m3: get(&params, "m3")?,
        i1: get(&params, "I1")?,
        i3: get(&params, "I3")?,
        ma: get(&params, "ma")?,
        ia: get(&params, "Ia")?,
        d1: get(&params, "D1")?,
        d3: get(&params, "D3")?,
        l1: get(&params, "L1")?,
        l2: get(&params, "L2")?,
        l3: get(&params, "L3")?,
        l4: get(&params, "L4")?,
        rho: get(&params, "rho")?,
        g: get(&params, "g")?,
        ct1: get(&params, "CT1")?,
        ct3: get(&params, "CT3")?,
    };
    let (d, c0) = physical.dimensionless().map_err(CoreError::from)?;
    Ok((to_dict(py, &d)?, c0))
}

/// A validated system, held by the Python `System` so each call skips the conversion.
#[pyclass(frozen, module = "parastab._core")]
pub(crate) struct CoreSystem {
    pub(crate) inner: System,
}

#[pymethods]
impl CoreSystem {
    #[new]
    #[pyo3(signature = (dimensionless, aero_parachute, aero_payload, check_equilibrium = true))]
    fn new(
        dimensionless: &Bound<'_, PyAny>,
        aero_parachute: &Bound<'_, PyDict>,
        aero_payload: &Bound<'_, PyDict>,
        check_equilibrium: bool,
    ) -> PyResult<Self> {
        let build = if check_equilibrium {
            System::new
        } else {
            System::without_equilibrium
        };
        let inner = build(
            convert::dimensionless(dimensionless)?,
            convert::aero_model(aero_parachute)?,
            convert::aero_model(aero_payload)?,
        )
        .map_err(CoreError::from)?;
        Ok(Self { inner })
    }

    /// Quantities the core derives: Fr, Fr_m, the reference riser force f0 and each
    /// body's C_Nα and C_T at α = 0.
    fn derived<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.inner;
        let out = PyDict::new(py);
        out.set_item("Fr", s.params.froude())?;
        out.set_item("Fr_m", s.params.froude_min())?;
        out.set_item("f0", s.reference_riser_force())?;
        out.set_item("CNa1", s.parachute.cn_alpha0())?;
        out.set_item("CT1", s.parachute.ct0())?;
        out.set_item("CNa3", s.payload.cn_alpha0())?;
        out.set_item("CT3", s.payload.ct0())?;
        Ok(out)
    }

    /// The same system in the air of `wind`, a list of parts' dicts (`_core_spec()` of
    /// `parastab.wind`, in the core's units); an empty list is still air.
    fn with_wind(&self, wind: Vec<Bound<'_, PyDict>>) -> PyResult<Self> {
        let air = convert::wind(&wind)?;
        Ok(Self {
            inner: self.inner.clone().with_air(air),
        })
    }

    /// The same system with first-order lags or delays of `tau1`, `tau3` (in t*); `lag`
    /// is "first_order" or "delay".
    fn with_lag(&self, tau1: f64, tau3: f64, lag: &str) -> PyResult<Self> {
        let lag =
            parastab_core::Lag::new(tau1, tau3, linear::lag_form(lag)?).map_err(CoreError::from)?;
        Ok(Self {
            inner: self.inner.clone().with_lag(lag).map_err(CoreError::from)?,
        })
    }

    /// The same system with its nonlinear runs carrying the attitudes as `attitude`:
    /// "euler" or "quaternion".
    fn with_attitude(&self, attitude: &str) -> PyResult<Self> {
        let form = parastab_core::AttitudeForm::parse(attitude).map_err(CoreError::from)?;
        Ok(Self {
            inner: self.inner.clone().with_attitude(form),
        })
    }

    /// How its nonlinear runs carry the attitudes: "euler" or "quaternion".
    #[getter]
    fn attitude(&self) -> &'static str {
        match self.inner.attitude {
            parastab_core::AttitudeForm::Euler => "euler",
            parastab_core::AttitudeForm::Quaternion => "quaternion",
        }
    }

    /// Whether its air is not still.
    #[getter]
    fn windy(&self) -> bool {
        self.inner.air != parastab_core::model::air::AirModel::Still
    }

    /// Whether its air's velocity depends on the position, so that the motion depends on
    /// all 24 states.
    #[getter]
    fn wind_varies_in_space(&self) -> bool {
        self.inner.air.varies_in_space()
    }

    /// Its air's velocity (Earth axes, over C0) at time `t` and position `r` (in L).
    fn wind_velocity(&self, t: f64, r: [f64; 3]) -> [f64; 3] {
        let w = self.inner.air.velocity(t, &r.into());
        [w.x, w.y, w.z]
    }
}

pub(crate) fn state_from(y: &PyReadonlyArray1<'_, f64>) -> PyResult<State<f64>> {
    state_of(y, &model::LAYOUT)
}

/// `y` as a state of `layout`, checked: its length and every value finite.
pub(crate) fn state_of<const N: usize>(
    y: &PyReadonlyArray1<'_, f64>,
    layout: &Layout,
) -> PyResult<State<f64, N>> {
    let y = y.as_slice()?;
    if y.len() != N {
        let names = if N == N_STATES {
            "parastab.STATE_NAMES"
        } else {
            "the system's state_names, with its lag states"
        };
        return Err(error::parameter_error(format!(
            "y has length {}; it must have length {N} ({names})",
            y.len()
        )));
    }
    if let Some(i) = y.iter().position(|v| !v.is_finite()) {
        return Err(error::parameter_error(format!(
            "y[{i}] ({}) = {:?} is not finite; every state must be a finite real number",
            layout.names[i], y[i]
        )));
    }
    Ok(State::from_column_slice(y))
}

/// Wolf's 24 states of `y`: those states, or a state of `system`'s model (with lags, 28
/// states).
fn wolfs_state_from(system: &CoreSystem, y: &PyReadonlyArray1<'_, f64>) -> PyResult<State<f64>> {
    if y.len()? != N_STATES && lagged(system)? {
        let y: State<f64, N_LAGGED> = state_of(y, &model::EULER_RIGID_LAGGED)?;
        Ok(y.fixed_rows::<N_STATES>(0).into_owned())
    } else {
        state_from(y)
    }
}

/// Whether `system` runs on the model with first-order lags.
fn lagged(system: &CoreSystem) -> PyResult<bool> {
    Ok(model_choice(system)? == ModelChoice::FirstOrderLag)
}

/// The state layout as a dict: names, blocks (name → (start, length)), angles (indices),
/// n_dynamic (the motion depends on the states before it) and pitch (each body's θ).
fn layout<'py>(py: Python<'py>, l: &Layout) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("names", l.names.to_vec())?;
    let blocks = PyDict::new(py);
    for b in l.blocks {
        blocks.set_item(b.name, (b.start, b.len))?;
    }
    out.set_item("blocks", blocks)?;
    out.set_item("angles", l.angles.to_vec())?;
    out.set_item("n_dynamic", l.n_dynamic)?;
    out.set_item("pitch", l.pitch.to_vec())?;
    Ok(out)
}

/// The right-hand side at time `t` and state `y` (ordered as the system's state names: 24,
/// or 28 with first-order lags) and the riser force: (dy, f).
#[pyfunction]
#[pyo3(signature = (system, y, t = 0.0))]
fn rhs<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
    t: f64,
) -> PyResult<(Bound<'py, PyArray1<f64>>, f64)> {
    finite_time(t)?;
    with_model!(model_choice(system)?, kind => {
        let m = kind.prepare(&system.inner);
        let d = Dynamics::rhs(&m, t, &state_of(&y, m.layout())?);
        Ok((PyArray1::from_slice(py, d.dy.as_slice()), d.riser_force))
    })
}

/// `t` if it is finite.
fn finite_time(t: f64) -> PyResult<f64> {
    if t.is_finite() {
        Ok(t)
    } else {
        Err(error::parameter_error(format!(
            "t = {t:?} is not finite; it must be a finite real number"
        )))
    }
}

/// The state of a lagged `system` at Wolf's 24 states `y` and time `t`, each lag settled on
/// its crossflow (docs/theory.md §5.2): 28 states.
#[pyfunction]
#[pyo3(signature = (system, y, t = 0.0))]
fn settled_lags<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
    t: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = state_from(&y)?;
    let full = model::settled_lags(&system.inner, finite_time(t)?, &state);
    Ok(PyArray1::from_slice(py, full.as_slice()))
}

/// The exact derivative of the right-hand side with respect to the wind at each body, at
/// time `t` and state `y`: shape (24, 6), or (28, 6) with first-order lags; columns (x, y, z)
/// of the wind at the parachute's CG, then at the payload's centre of pressure
/// (`model::wind_jacobian`).
#[pyfunction]
#[pyo3(signature = (system, y, t = 0.0))]
fn wind_jacobian<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
    t: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    finite_time(t)?;
    let out = |n: usize, j: &dyn Fn(usize, usize) -> f64| {
        numpy::ndarray::Array2::from_shape_fn((n, 6), |(r, c)| j(r, c)).into_pyarray(py)
    };
    if lagged(system)? {
        let state: State<f64, N_LAGGED> = state_of(&y, &model::EULER_RIGID_LAGGED)?;
        let j = py.detach(|| model::lagged_wind_jacobian(&system.inner, t, &state));
        return Ok(out(N_LAGGED, &|r, c| j[(r, c)]));
    }
    let state = state_from(&y)?;
    let j = py.detach(|| model::wind_jacobian(&system.inner, t, &state));
    Ok(out(N_STATES, &|r, c| j[(r, c)]))
}

/// The velocity-form riser constraint's residual (Eq. 8) at state `y`, in Earth axes.
#[pyfunction]
fn constraint_residual<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = wolfs_state_from(system, &y)?;
    let r = model::constraint_residual(&system.inner, &state);
    Ok(PyArray1::from_slice(py, r.as_slice()))
}

/// The payload CG's position (x, y, z) at state `y`, Earth axes, units of L.
#[pyfunction]
fn payload_position<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    y: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let state = wolfs_state_from(system, &y)?;
    let r = sim::payload_position(&system.inner, &state);
    Ok(PyArray1::from_slice(py, r.as_slice()))
}

/// A simulation's continuous solution, whatever its model and state length.
trait Continuous: Send + Sync {
    /// The span it covers.
    fn t_span(&self) -> (f64, f64);
    /// The number of states.
    fn len(&self) -> usize;
    /// The state at `t` into `out` (of [`Continuous::len`]); false outside the span.
    fn eval_into(&self, t: f64, out: &mut [f64]) -> bool;
    /// Its parts: the steps' starts and lengths, and their quartics' coefficients (k, 5, N).
    fn parts(&self) -> (f64, f64, Vec<f64>, Vec<f64>, Array3<f64>);
}

impl<K: RunModel<N>, const N: usize> Continuous for ContinuousSolution<K, N> {
    fn t_span(&self) -> (f64, f64) {
        ContinuousSolution::t_span(self)
    }

    fn len(&self) -> usize {
        N
    }

    fn eval_into(&self, t: f64, out: &mut [f64]) -> bool {
        self.eval(t)
            .map(|y| out.copy_from_slice(y.as_slice()))
            .is_some()
    }

    fn parts(&self) -> (f64, f64, Vec<f64>, Vec<f64>, Array3<f64>) {
        let parts = self.dense().to_parts();
        let (t0, t_end) = parts.t_span;
        let starts = parts.steps.iter().map(|s| s.0).collect::<Vec<_>>();
        let lengths = parts.steps.iter().map(|s| s.1).collect::<Vec<_>>();
        let mut c = Array3::<f64>::zeros((parts.steps.len(), 5, N));
        for (i, (_, _, coefficients)) in parts.steps.iter().enumerate() {
            for (j, v) in coefficients.iter().enumerate() {
                for k in 0..N {
                    c[(i, j, k)] = v[k];
                }
            }
        }
        (t0, t_end, starts, lengths, c)
    }
}

/// The continuous solution of a simulation (`res.sol`): call it at times in its span.
#[pyclass(frozen, module = "parastab._core")]
struct DenseOutput {
    inner: Box<dyn Continuous>,
}

/// The model a run of `system` integrates: Wolf's, or Wolf's with first-order lags.
pub(crate) fn model_choice(system: &CoreSystem) -> PyResult<ModelChoice> {
    Ok(ModelChoice::of(&system.inner).map_err(CoreError::from)?)
}

#[pymethods]
impl DenseOutput {
    /// The states at `t` (a 1-D array of times), shape (24, len(t)).
    fn __call__<'py>(&self, py: Python<'py>, t: Vec<f64>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (t0, t1) = self.inner.t_span();
        let n = self.inner.len();
        let mut rows = vec![vec![0.0; t.len()]; n];
        let mut y = vec![0.0; n];
        for (j, &tj) in t.iter().enumerate() {
            if !self.inner.eval_into(tj, &mut y) {
                return Err(error::parameter_error(format!(
                    "t = {tj:?} is out of range; it must lie in [{t0:?}, {t1:?}]"
                )));
            }
            for (i, row) in rows.iter_mut().enumerate() {
                row[j] = y[i];
            }
        }
        Ok(PyArray2::from_vec2(py, &rows)?)
    }

    /// (t0, t_end), the span it covers.
    #[getter]
    fn t_span(&self) -> (f64, f64) {
        self.inner.t_span()
    }

    /// Everything it holds, to pickle: (t0, t_end, the steps' starts (k,), their lengths
    /// (k,), their quartics' coefficients (k, 5, 24)).
    #[allow(clippy::type_complexity)]
    fn to_parts<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(
        f64,
        f64,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray1<f64>>,
        Bound<'py, PyArray3<f64>>,
    )> {
        let (t0, t_end, starts, lengths, c) = self.inner.parts();
        Ok((
            t0,
            t_end,
            PyArray1::from_vec(py, starts),
            PyArray1::from_vec(py, lengths),
            c.into_pyarray(py),
        ))
    }

    /// The dense output of a simulation of `system` that `to_parts` took apart.
    #[staticmethod]
    fn from_parts(
        system: &CoreSystem,
        t0: f64,
        t_end: f64,
        starts: PyReadonlyArray1<'_, f64>,
        lengths: PyReadonlyArray1<'_, f64>,
        coefficients: PyReadonlyArray3<'_, f64>,
    ) -> PyResult<Self> {
        let (starts, lengths, c) = (
            starts.as_array(),
            lengths.as_array(),
            coefficients.as_array(),
        );
        let k = starts.len();
        let inner: Box<dyn Continuous> = with_model!(model_choice(system)?, kind => {
            let n = kind.prepare(&system.inner).layout().len();
            if lengths.len() != k || c.shape() != [k, 5, n] {
                return Err(error::parameter_error(format!(
                    "the parts do not fit: {k} starts, {} lengths and coefficients of shape \
                     {:?}; they must be (k,), (k,) and (k, 5, {n})",
                    lengths.len(),
                    c.shape()
                )));
            }
            let steps = (0..k)
                .map(|i| {
                    let quartic = std::array::from_fn(|j| State::from_fn(|s, _| c[(i, j, s)]));
                    (starts[i], lengths[i], quartic)
                })
                .collect();
            let dense = DenseSolution::from_parts(DenseParts {
                t_span: (t0, t_end),
                steps,
            })
            .map_err(CoreError::from)?;
            Box::new(ContinuousSolution::of(kind, dense, system.inner.clone()))
        });
        Ok(Self { inner })
    }
}

/// Integrate the model; returns solve_ivp's fields as a dict (see `parastab.simulate`).
#[pyfunction]
#[pyo3(signature = (system, t0, tf, y0, rtol, atol, t_eval, dense_output, events, callables, max_step, first_step, max_steps, euler_guard, history = None))]
fn simulate<'py>(
    py: Python<'py>,
    system: &CoreSystem,
    t0: f64,
    tf: f64,
    y0: PyReadonlyArray1<'py, f64>,
    rtol: f64,
    atol: f64,
    t_eval: Option<Vec<f64>>,
    dense_output: bool,
    events: Vec<Bound<'py, PyAny>>,
    callables: Vec<(Py<PyAny>, bool, i32)>,
    max_step: f64,
    first_step: Option<f64>,
    max_steps: usize,
    euler_guard: f64,
    history: Option<(Vec<f64>, PyReadonlyArray2<'py, f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let options = SimOptions {
        integrator: Options {
            rtol,
            atol,
            first_step,
            max_step,
            max_steps,
            output: t_eval.map_or(Output::Steps, Output::Times),
            dense_output,
            ..Options::default()
        },
        euler_guard,
    };
    let lag = &system.inner.lag;
    if lag.form == LagForm::Delay && !lag.is_none() {
        // Pure delays: Wolf's states by the method of steps (parastab_core::delay).
        let past: Option<(Vec<f64>, Vec<State<f64>>)> = match &history {
            None => None,
            Some((times, states)) => {
                let a = states.as_array();
                if a.shape()[1] != N_STATES {
                    return Err(error::parameter_error(format!(
                        "history states have shape {:?}; they must be (len(times), {N_STATES})",
                        a.shape()
                    )));
                }
                let rows = (0..a.shape()[0]).map(|i| State::from_fn(|k, _| a[(i, k)]));
                Some((times.clone(), rows.collect()))
            }
        };
        let run = ByDelay(past);
        return simulate_by(
            py,
            Wolf,
            system,
            (t0, tf),
            y0,
            &events,
            &callables,
            options,
            run,
        );
    }
    if history.is_some() {
        return Err(error::parameter_error(
            "history is for a pure delay (lag = \"delay\" with tau1 or tau3 > 0); this system \
             has none",
        ));
    }
    with_model!(model_choice(system)?, kind => {
        let run = ByModel(kind);
        simulate_by(py, kind, system, (t0, tf), y0, &events, &callables, options, run)
    })
}

/// How [`simulate_by`] integrates: by a model's run path, or by the method of steps.
trait Runner<K, const N: usize>: Send {
    fn run<'a>(
        self,
        system: &'a System,
        t_span: (f64, f64),
        y0: &State<f64, N>,
        options: &SimOptions,
        specs: &[sim::EventSpec],
        extra: Vec<Event<'a, N>>,
    ) -> Result<sim::SimResult<K, N>, parastab_core::ParamError>;
}

/// A model's own run path ([`sim::simulate_model`]).
struct ByModel<K>(K);

impl<K: RunModel<N>, const N: usize> Runner<K, N> for ByModel<K> {
    fn run<'a>(
        self,
        system: &'a System,
        t_span: (f64, f64),
        y0: &State<f64, N>,
        options: &SimOptions,
        specs: &[sim::EventSpec],
        extra: Vec<Event<'a, N>>,
    ) -> Result<sim::SimResult<K, N>, parastab_core::ParamError> {
        sim::simulate_model(self.0, system, t_span, y0, options, specs, extra)
    }
}

/// Pure delays by the method of steps, with the history before t0 sampled if given.
struct ByDelay(Option<(Vec<f64>, Vec<State<f64>>)>);

impl Runner<Wolf, N_STATES> for ByDelay {
    fn run<'a>(
        self,
        system: &'a System,
        t_span: (f64, f64),
        y0: &State<f64>,
        options: &SimOptions,
        specs: &[sim::EventSpec],
        extra: Vec<Event<'a, N_STATES>>,
    ) -> Result<sim::SimResult, parastab_core::ParamError> {
        let past = self.0.as_ref().map(|(t, y)| (t.as_slice(), y.as_slice()));
        let history = parastab_core::delay::History::new(system, t_span.0, y0, past)?;
        parastab_core::delay::simulate_delayed(system, &history, t_span, y0, options, specs, extra)
    }
}

/// [`simulate`] by model `kind`, monomorphised for its state length.
#[allow(clippy::too_many_arguments)]
fn simulate_by<'py, K: RunModel<N>, R, const N: usize>(
    py: Python<'py>,
    _kind: K,
    system: &CoreSystem,
    (t0, tf): (f64, f64),
    y0: PyReadonlyArray1<'py, f64>,
    events: &[Bound<'py, PyAny>],
    callables: &[(Py<PyAny>, bool, i32)],
    options: SimOptions,
    run: R,
) -> PyResult<Bound<'py, PyDict>>
where
    R: Runner<K, N>,
{
    let y0 = {
        let y = y0.as_slice()?;
        if y.len() != N {
            return Err(error::parameter_error(format!(
                "y0 has length {}; it must have length {N} (parastab.STATE_NAMES)",
                y.len()
            )));
        }
        State::<f64, N>::from_column_slice(y)
    };
    let specs = events
        .iter()
        .map(convert::event)
        .collect::<PyResult<Vec<_>>>()?;
    let inner = &system.inner;
    // A Python event function runs with the GIL retaken; its first error stops the
    // integration (through the interrupt) and is raised once it returns.
    let failure: Mutex<Option<PyErr>> = Mutex::new(None);
    let result = interrupt::run_or_raise(py, |stop| {
        let extra = callables
            .iter()
            .map(|(function, terminal, direction)| {
                let failure = &failure;
                let event = Event::new(move |t: f64, y: &State<f64, N>| -> f64 {
                    Python::attach(|py| {
                        let Ok(mut first) = failure.lock() else {
                            return f64::NAN;
                        };
                        if first.is_some() {
                            return f64::NAN;
                        }
                        let state = PyArray1::from_slice(py, y.as_slice());
                        match function.call1(py, (t, state)).and_then(|v| v.extract(py)) {
                            Ok(value) => value,
                            Err(e) => {
                                *first = Some(e);
                                stop.set();
                                f64::NAN
                            }
                        }
                    })
                })
                .direction(Direction::from_sign(*direction));
                if *terminal {
                    event.terminal()
                } else {
                    event
                }
            })
            .collect();
        let mut options = options.clone();
        options.integrator.interrupt = stop.clone();
        run.run(inner, (t0, tf), &y0, &options, &specs, extra)
    })?;
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let result = result.map_err(CoreError::from)?;
    if let Outcome::Failed(IntegrateError::InvalidInput(e)) = result.outcome {
        return Err(CoreError::from(e).into());
    }
    let out = PyDict::new(py);
    out.set_item("status", result.outcome.status())?;
    out.set_item("message", result.outcome.message())?;
    out.set_item("t", PyArray1::from_slice(py, &result.t))?;
    let rows: Vec<Vec<f64>> = (0..N)
        .map(|i| result.y.iter().map(|y| y[i]).collect())
        .collect();
    out.set_item("y", PyArray2::from_vec2(py, &rows)?)?;
    out.set_item("riser_force", PyArray1::from_slice(py, &result.riser_force))?;
    out.set_item(
        "constraint_residual",
        PyArray1::from_slice(py, &result.constraint_residual),
    )?;
    let t_events: Vec<Bound<'py, PyArray1<f64>>> = result
        .events
        .iter()
        .map(|list| PyArray1::from_vec(py, list.iter().map(|(t, _)| *t).collect()))
        .collect();
    let y_events = result
        .events
        .iter()
        .map(|list| {
            let rows: Vec<Vec<f64>> = list.iter().map(|(_, y)| y.as_slice().to_vec()).collect();
            if rows.is_empty() {
                Ok(PyArray2::zeros(py, [0, N], false))
            } else {
                PyArray2::from_vec2(py, &rows)
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    out.set_item("t_events", t_events)?;
    out.set_item("y_events", y_events)?;
    out.set_item("nfev", result.stats.nfev)?;
    out.set_item("naccept", result.stats.n_accepted)?;
    out.set_item("nreject", result.stats.n_rejected)?;
    match result.dense {
        Some(inner) => out.set_item(
            "sol",
            DenseOutput {
                inner: Box::new(inner),
            },
        )?,
        None => out.set_item("sol", py.None())?,
    }
    Ok(out)
}

/// The compiled core of parastab. Use the public API in `parastab` instead.
#[pymodule(gil_used = false)]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(dimensionless_from_ratios, m)?)?;
    m.add_function(wrap_pyfunction!(dimensionless_from_physical, m)?)?;
    m.add_class::<CoreSystem>()?;
    m.add("LAYOUT", layout(m.py(), &model::LAYOUT)?)?;
    m.add("LAGGED_LAYOUT", layout(m.py(), &model::EULER_RIGID_LAGGED)?)?;
    m.add("QUAT_LAYOUT", layout(m.py(), &model::QUAT_RIGID)?)?;
    m.add(
        "QUAT_LAGGED_LAYOUT",
        layout(m.py(), &model::QUAT_RIGID_LAGGED)?,
    )?;
    m.add_function(wrap_pyfunction!(settled_lags, m)?)?;
    m.add_function(wrap_pyfunction!(rhs, m)?)?;
    m.add_class::<DenseOutput>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_class::<linear::LinearCore>()?;
    m.add_function(wrap_pyfunction!(batch::simulate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(linear::linear_analysis, m)?)?;
    m.add_function(wrap_pyfunction!(linear::delay_analysis, m)?)?;
    m.add_function(wrap_pyfunction!(linear::jacobian, m)?)?;
    m.add_function(wrap_pyfunction!(orbit::monodromy, m)?)?;
    m.add_function(wrap_pyfunction!(config::build_config, m)?)?;
    m.add_function(wrap_pyfunction!(linear::lambda_p_batch, m)?)?;
    m.add_function(wrap_pyfunction!(linear::roots_batch, m)?)?;
    m.add_function(wrap_pyfunction!(linear::polynomial_roots, m)?)?;
    m.add("SWEEP_SYMBOLS", linear::sweep_symbols())?;
    m.add_function(wrap_pyfunction!(constraint_residual, m)?)?;
    m.add_function(wrap_pyfunction!(payload_position, m)?)?;
    m.add_function(wrap_pyfunction!(wind_jacobian, m)?)?;
    #[cfg(feature = "bench")]
    bench::register(m)?;
    #[cfg(feature = "testing")]
    testing::register(m)?;
    Ok(())
}
