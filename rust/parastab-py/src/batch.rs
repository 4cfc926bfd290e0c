//! Bindings of the batch of nonlinear runs: conversion, detaching, Ctrl-C, error mapping.

use numpy::ndarray::{Array3, Axis};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods,
};
use parastab_core::batch::{self, BatchOptions, RunSummary};
use parastab_core::model::State;
use parastab_core::runs::{ModelChoice, RunModel};
use parastab_core::with_model;
use parastab_core::System;
use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error;
use crate::error::CoreError;
use crate::interrupt;
use crate::{model_choice, CoreSystem};
use parastab_core::linear::LinearError;
use parastab_core::ParamError;
use std::collections::HashMap;

/// Runs per call into the core: all of them without output times; with them, about
/// 16 MiB of states (`n_states` each) in flight, but at least four runs per lane on every
/// thread. In turbulence, at most [`TURBULENT_RUNS`] per thread.
fn runs_per_chunk(n_times: usize, n_states: usize, threads: usize, turbulent: bool) -> usize {
    let tables = if turbulent {
        TURBULENT_RUNS * threads
    } else {
        usize::MAX
    };
    if n_times == 0 {
        return tables;
    }
    let bytes_per_run = n_times * n_states * std::mem::size_of::<f64>();
    ((16 << 20) / bytes_per_run).max(16 * threads).min(tables)
}

/// Turbulent runs per thread in one call into the core. Each run with a seed of its own
/// builds a table along its path (~0.2 MB for 800 L): the calls' runs take tables of their
/// own, freed after the call (`AirModel::with_own_tables`), so that no table stays with the
/// caller's systems, and a scalar batch holds at most this many per thread. (SIMD lanes
/// make tables of their own per lane and free each as its last lane moves on.) Its lanes
/// idle at the end of each call only while their last runs finish, under 1% of a call
/// this long.
const TURBULENT_RUNS: usize = 256;

/// Summaries of runs i = 0..n of `systems[i]` from `y0[i]` (shape (n, 24)), as a dict of
/// arrays (see `parastab.simulate_batch`).
#[pyfunction]
#[pyo3(signature = (systems, y0, t0, tf, rtol, atol, max_steps, divergence, euler_guard, n_threads, simd = true, t_eval = None, ground = false))]
pub fn simulate_batch<'py>(
    py: Python<'py>,
    systems: Vec<PyRef<'py, CoreSystem>>,
    y0: PyReadonlyArray2<'py, f64>,
    t0: f64,
    tf: f64,
    rtol: f64,
    atol: f64,
    max_steps: usize,
    divergence: f64,
    euler_guard: f64,
    n_threads: Option<usize>,
    simd: bool,
    t_eval: Option<PyReadonlyArray1<'py, f64>>,
    ground: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let t_eval: Vec<f64> = match &t_eval {
        Some(times) => times.as_array().to_vec(),
        None => Vec::new(),
    };
    let options = BatchOptions {
        t_span: (t0, tf),
        rtol,
        atol,
        max_steps,
        divergence,
        euler_guard,
        simd,
        ground,
        interrupt: Default::default(),
    };
    // One model for the whole batch: with first-order lags if any system has them (a
    // system without is then quasi-steady in it: its lag states stay put).
    // Quaternion attitudes if any system has them (the Python layer gives every run the
    // same form).
    let (mut lagged, mut quaternion) = (false, false);
    for s in &systems {
        let choice = model_choice(s)?;
        lagged |= matches!(
            choice,
            ModelChoice::FirstOrderLag | ModelChoice::QuaternionLag
        );
        quaternion |= matches!(choice, ModelChoice::Quaternion | ModelChoice::QuaternionLag);
    }
    let choice = match (quaternion, lagged) {
        (false, false) => ModelChoice::Wolf,
        (false, true) => ModelChoice::FirstOrderLag,
        (true, false) => ModelChoice::Quaternion,
        (true, true) => ModelChoice::QuaternionLag,
    };
    let (summaries, samples, interrupted) = with_model!(choice, kind => {
        run_batch(py, kind, &systems, &y0, &options, &t_eval, n_threads)?
    });
    let out = PyDict::new(py);
    let column = |f: &dyn Fn(&RunSummary) -> f64| summaries.iter().map(f).collect::<Vec<f64>>();
    out.set_item(
        "status",
        PyArray1::from_vec(py, summaries.iter().map(|s| s.status.code()).collect()),
    )?;
    out.set_item(
        "diverged",
        PyArray1::from_vec(py, summaries.iter().map(|s| s.diverged).collect()),
    )?;
    out.set_item(
        "t_divergence",
        PyArray1::from_vec(py, column(&|s| s.t_divergence)),
    )?;
    out.set_item(
        "max_theta1",
        PyArray1::from_vec(py, column(&|s| s.max_theta1)),
    )?;
    out.set_item(
        "max_theta3",
        PyArray1::from_vec(py, column(&|s| s.max_theta3)),
    )?;
    let rows = |f: &dyn Fn(&RunSummary) -> Vec<f64>, width: usize| {
        let rows: Vec<Vec<f64>> = summaries.iter().map(f).collect();
        if rows.is_empty() {
            Ok(PyArray2::zeros(py, [0, width], false))
        } else {
            PyArray2::from_vec2(py, &rows)
        }
    };
    out.set_item("final_theta", rows(&|s| s.final_theta.to_vec(), 3)?)?;
    out.set_item("final_payload", rows(&|s| s.final_payload.to_vec(), 3)?)?;
    out.set_item("final_rates", rows(&|s| s.final_rates.to_vec(), 6)?)?;
    out.set_item(
        "landed",
        PyArray1::from_vec(py, summaries.iter().map(|s| s.landed).collect()),
    )?;
    out.set_item("drift", PyArray1::from_vec(py, column(&|s| s.drift)))?;
    out.set_item(
        "final_tilt3",
        PyArray1::from_vec(py, column(&|s| s.final_tilt3)),
    )?;
    out.set_item("t_final", PyArray1::from_vec(py, column(&|s| s.t_final)))?;
    out.set_item(
        "min_riser_force",
        PyArray1::from_vec(py, column(&|s| s.min_riser_force)),
    )?;
    out.set_item(
        "slack",
        PyArray1::from_vec(py, summaries.iter().map(|s| s.slack).collect()),
    )?;
    if !t_eval.is_empty() {
        out.set_item("y", samples.into_pyarray(py))?;
    }
    out.set_item(
        "nfev",
        PyArray1::from_vec(py, summaries.iter().map(|s| s.nfev as u64).collect()),
    )?;
    out.set_item("interrupted", interrupted)?;
    Ok(out)
}

/// The runs of [`simulate_batch`] by model `kind`, monomorphised for its state length: their
/// summaries, their states at `t_eval` as (run, state, time), and whether Ctrl-C stopped them.
fn run_batch<K: RunModel<N>, const N: usize>(
    py: Python<'_>,
    kind: K,
    systems: &[PyRef<'_, CoreSystem>],
    y0: &PyReadonlyArray2<'_, f64>,
    options: &BatchOptions,
    t_eval: &[f64],
    n_threads: Option<usize>,
) -> PyResult<(Vec<RunSummary>, Array3<f64>, bool)> {
    let shape = y0.shape().to_vec();
    if shape[1] != N || shape[0] != systems.len() {
        return Err(error::parameter_error(format!(
            "y0 has shape ({}, {}); it must be (len(systems), {N}) = ({}, {N})",
            shape[0],
            shape[1],
            systems.len()
        )));
    }
    let y0 = y0.as_array();
    let owned: Vec<System> = systems.iter().map(|s| s.inner.clone()).collect();
    let states: Vec<State<f64, N>> = (0..owned.len())
        .map(|i| State::from_fn(|k, _| y0[(i, k)]))
        .collect();
    batch::validate(options, t_eval).map_err(CoreError::from)?;
    let runs: Vec<(&System, State<f64, N>)> = owned.iter().zip(states).collect();
    batch::validate_starts_model(kind, &runs, options).map_err(CoreError::from)?;
    let threads =
        n_threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let turbulent = owned.iter().any(|s| s.air.has_turbulence());
    let per_chunk = runs_per_chunk(t_eval.len(), N, threads, turbulent).min(runs.len().max(1));
    let (result, raised) = interrupt::run(py, |stop| {
        let options = BatchOptions {
            interrupt: stop.clone(),
            ..options.clone()
        };
        // (run, state, time), as the Python result lays it out, NaN past where a run
        // stopped. Its zeroed pages are mapped only when written, and the core's states
        // come a chunk at a time, so the peak stays near one copy of the output.
        let mut samples = Array3::<f64>::zeros((runs.len(), N, t_eval.len()));
        let mut summaries: Vec<RunSummary> = Vec::with_capacity(runs.len());
        for (c, chunk) in runs.chunks(per_chunk).enumerate() {
            // Each chunk's runs in turbulence take tables of their own, dropped with it.
            let own: Vec<System> = if turbulent {
                let mut made = HashMap::new();
                chunk
                    .iter()
                    .map(|(s, _)| {
                        let air = s.air.with_own_tables(&mut made)?;
                        Ok((*s).clone().with_air(air))
                    })
                    .collect::<Result<_, ParamError>>()
                    .map_err(LinearError::from)?
            } else {
                Vec::new()
            };
            let own_runs: Vec<(&System, State<f64, N>)>;
            let chunk = if turbulent {
                own_runs = own.iter().zip(chunk.iter().map(|r| r.1)).collect();
                &own_runs[..]
            } else {
                chunk
            };
            let sampled = batch::simulate_batch_model(kind, chunk, &options, t_eval, n_threads)?;
            for (i, (summary, states)) in sampled.into_iter().enumerate() {
                summaries.push(summary);
                if t_eval.is_empty() {
                    continue;
                }
                let mut run = samples.index_axis_mut(Axis(0), c * per_chunk + i);
                run.fill(f64::NAN);
                for (j, state) in states.iter().enumerate() {
                    for k in 0..N {
                        run[(k, j)] = state[k];
                    }
                }
            }
        }
        Ok::<_, LinearError>((summaries, samples))
    });
    let interrupted = match raised {
        Some(e) if !e.is_instance_of::<PyKeyboardInterrupt>(py) => return Err(e),
        raised => raised.is_some(),
    };
    let (summaries, samples) = result.map_err(CoreError::from)?;
    Ok((summaries, samples, interrupted))
}
