//! Criterion benchmarks of the core, from the smallest piece to a batch of trajectories:
//! the right-hand side and its floor, one DOPRI5 step, a whole trajectory, the degree-7
//! roots, λp (G's, polynomial, roots), a batch of trajectories, and the turbulence table
//! (its build for a run and one evaluation).
//!
//! Run with `cargo bench -p parastab-bench` (one group: `cargo bench -p parastab-bench -- roots`).
//! The floor and the samples are behind the crate's `bench` and `testing` features, which
//! its dev-dependency on itself turns on for its benches and tests.
//! The comparisons with the peers (scipy, numba, diffrax, numpy) are in `benches/run.py`.

// criterion_group! expands to a public function without documentation.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use nalgebra::SimdValue;
use parastab_core::batch::{simulate_batch, BatchOptions};
use parastab_core::floor::{
    floor, floor_with_arithmetic, FloorInputs, RHS_ARITHMETIC, RHS_ARITHMETIC_LANES,
};
use parastab_core::integrate::{solve, Options, Output};
use parastab_core::linear::{characteristic_polynomial, lambda_p_batch, Polynomial, SweepPoint};
use parastab_core::model::turbulence::{TurbulenceField, TurbulenceForm, TurbulenceSpec, FOOT};
use parastab_core::model::{pitched_state, Model, State};
use parastab_core::roots::{lambda_p_of_polynomial, roots7};
use parastab_core::samples::{fig9, paper_ratios};
use parastab_core::simulate::{simulate, SimOptions, Trajectory};
use simba::simd::WideF64x4;

/// The Fig. 9 case: the Eq. 36 system pitched 5°, t* 0–800, rtol 1e-6 (as benches/run.py).
const T_SPAN: (f64, f64) = (0.0, 800.0);
const RTOL: f64 = 1e-6;
const ATOL: f64 = 1e-8;

/// Points in the λp and roots benches: enough to average over the sweep's spread.
const SWEEP_POINTS: usize = 1024;

/// Runs in the batch bench.
const BATCH_RUNS: usize = 16;

fn fig9_state() -> State<f64> {
    pitched_state(5f64.to_radians())
}

/// A state off the pitch plane: every angle and rate non-zero, so no sincos gets the
/// fast path of a zero argument (in the planar Fig. 9 run ψ and φ stay exactly 0).
fn three_d_state() -> State<f64> {
    let mut y = fig9_state();
    for (k, v) in [
        (1, 0.02),
        (4, -0.01),
        (6, 0.01),
        (8, 0.02),
        (10, -0.01),
        (12, 0.1),
        (14, 0.05),
        (15, -0.1),
        (17, 0.08),
        (18, 0.2),
        (20, -0.07),
    ] {
        y[k] = v;
    }
    y
}

fn integrator() -> Options {
    Options {
        rtol: RTOL,
        atol: ATOL,
        output: Output::Final,
        ..Options::default()
    }
}

/// Sweep points spread over the ranges of benches/run.py's λp sweep by an additive
/// (golden-ratio) recurrence: deterministic, and no random-number crate needed.
fn sweep_points(n: usize) -> Vec<SweepPoint> {
    let frac = |i: usize, a: f64| (0.5 + i as f64 * a).fract();
    (0..n)
        .map(|i| {
            let mut ratios = paper_ratios();
            ratios.r1g = 0.01 + 0.19 * frac(i, 0.618_033_988_749_895);
            ratios.r21 = 1.0 + 9.0 * frac(i, 0.414_213_562_373_095);
            ratios.froude =
                parastab_core::Froude::Value(8.0 + 52.0 * frac(i, 0.732_050_807_568_877));
            SweepPoint {
                ratios,
                cn_alpha1: 0.05 + 1.45 * frac(i, 0.236_067_977_499_790),
                cn_alpha3: 1.0,
            }
        })
        .collect()
}

fn polynomials(points: &[SweepPoint]) -> Vec<Polynomial> {
    points
        .iter()
        .map(|p| characteristic_polynomial(&p.g_coefficients().expect("valid point")))
        .collect()
}

/// Four different states, one per SIMD lane.
fn lane_states() -> State<WideF64x4> {
    let lanes = [
        fig9_state(),
        three_d_state(),
        pitched_state(0.02),
        pitched_state(0.15),
    ];
    State::<WideF64x4>::from_fn(|i, _| {
        WideF64x4::from([lanes[0][i], lanes[1][i], lanes[2][i], lanes[3][i]])
    })
}

fn bench_rhs(c: &mut Criterion) {
    let system = fig9();
    let model = Model::new(&system);
    let mut group = c.benchmark_group("rhs");
    for (name, y) in [("fig9_5deg", fig9_state()), ("fig9_3d", three_d_state())] {
        group.bench_function(name, |b| b.iter(|| model.rhs(black_box(&y))));
    }
    // The same source on four SIMD lanes; per lane, for comparison with the scalar line.
    let packed = lane_states();
    group.throughput(Throughput::Elements(WideF64x4::LANES as u64));
    group.bench_function("wide_f64x4", |b| b.iter(|| model.rhs(black_box(&packed))));
    group.finish();
}

/// The floor of one rhs (see `floor.rs`): its sincos, atan2, sqrt calls and divisions, then
/// as many multiplies, adds and divisions as the rhs executes besides; `calls_*`, the calls
/// alone.
fn bench_floor(c: &mut Criterion) {
    let system = fig9();
    let mut group = c.benchmark_group("floor");
    for (name, y) in [("fig9_5deg", fig9_state()), ("fig9_3d", three_d_state())] {
        let inputs = FloorInputs::new(&system, &y);
        group.bench_function(name, |b| {
            b.iter(|| floor_with_arithmetic(black_box(&inputs), &RHS_ARITHMETIC))
        });
        group.bench_function(format!("calls_{name}"), |b| {
            b.iter(|| floor(black_box(&inputs)))
        });
    }
    // The same on four SIMD lanes, per lane, against `rhs/wide_f64x4`.
    let packed = FloorInputs::new(&system, &lane_states());
    group.throughput(Throughput::Elements(WideF64x4::LANES as u64));
    group.bench_function("wide_f64x4", |b| {
        b.iter(|| floor_with_arithmetic(black_box(&packed), &RHS_ARITHMETIC_LANES))
    });
    group.bench_function("calls_wide_f64x4", |b| b.iter(|| floor(black_box(&packed))));
    group.finish();
}

/// One adaptive DOPRI5 step in context: the Fig. 9 trajectory's time over its step count
/// (6 rhs evaluations, the error norm and the controller per step; the setup amortised).
fn bench_step(c: &mut Criterion) {
    let system = fig9();
    let y0 = fig9_state();
    let options = integrator();
    let run = || {
        let mut problem = Trajectory {
            model: Model::new(&system),
        };
        solve(&mut problem, T_SPAN, y0, &options, &mut []).expect("runs")
    };
    let steps = run().stats.n_steps as u32;
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    group.bench_function("dopri5_fig9", |b| {
        b.iter_custom(|iters| {
            let start = Instant::now();
            for _ in 0..iters {
                black_box(run());
            }
            start.elapsed() / steps
        })
    });
    group.finish();
}

fn bench_trajectory(c: &mut Criterion) {
    let system = fig9();
    let y0 = fig9_state();
    let options = SimOptions {
        integrator: integrator(),
        ..SimOptions::default()
    };
    let mut group = c.benchmark_group("trajectory");
    group.sample_size(20);
    group.bench_function("fig9_5deg_800", |b| {
        b.iter(|| simulate(black_box(&system), T_SPAN, &y0, &options, &[]).expect("runs"))
    });
    group.finish();
}

fn bench_roots(c: &mut Criterion) {
    let polys = polynomials(&sweep_points(SWEEP_POINTS));
    let mut group = c.benchmark_group("roots");
    group.throughput(Throughput::Elements(polys.len() as u64));
    group.bench_function("roots7_sweep", |b| {
        b.iter(|| {
            for p in &polys {
                black_box(roots7(black_box(p)).expect("converges"));
            }
        })
    });
    // The fast path of λp: the largest real part only.
    group.bench_function("lambda_p_of_polynomial_sweep", |b| {
        b.iter(|| {
            for p in &polys {
                black_box(lambda_p_of_polynomial(black_box(p)).expect("converges"));
            }
        })
    });
    group.finish();
}

/// λp from the paper's ratios: Eq. 22, the G's (Eq. 31), the polynomial, its roots.
fn bench_lambda_p(c: &mut Criterion) {
    let points = sweep_points(SWEEP_POINTS);
    let mut group = c.benchmark_group("lambda_p");
    group.throughput(Throughput::Elements(points.len() as u64));
    group.bench_function("sweep_point", |b| {
        b.iter(|| {
            for p in &points {
                black_box(black_box(p).lambda_p().expect("valid point"));
            }
        })
    });
    // Its parts (formerly the ignored `timing` test of tests/contract/linear.rs): the G's alone,
    // the polynomial alone, and all seven sorted roots from the ratios.
    group.bench_function("g_coefficients", |b| {
        b.iter(|| {
            for p in &points {
                black_box(black_box(p).g_coefficients().expect("valid point"));
            }
        })
    });
    let gs: Vec<_> = points
        .iter()
        .map(|p| p.g_coefficients().expect("valid point"))
        .collect();
    group.bench_function("characteristic_polynomial", |b| {
        b.iter(|| {
            for g in &gs {
                black_box(characteristic_polynomial(black_box(g)));
            }
        })
    });
    group.bench_function("roots_from_ratios", |b| {
        b.iter(|| {
            for p in &points {
                black_box(black_box(p).roots().expect("valid point"));
            }
        })
    });
    // The parallel batch on one and two threads (wall time: on a shared machine the
    // second thread's gain depends on the load).
    for threads in [1, 2] {
        group.bench_function(format!("batch_{threads}_threads"), |b| {
            b.iter(|| lambda_p_batch(black_box(&points), Some(threads)).expect("pool"))
        });
    }
    group.finish();
}

/// A batch of Fig. 9 runs, pitched 1°–8°, on one thread (the thread count does not change
/// the work; benches/run.py times all cores).
fn bench_batch(c: &mut Criterion) {
    let system = fig9();
    let runs: Vec<_> = (0..BATCH_RUNS)
        .map(|i| {
            (
                &system,
                pitched_state((1.0 + 7.0 * i as f64 / BATCH_RUNS as f64).to_radians()),
            )
        })
        .collect();
    let options = BatchOptions {
        t_span: T_SPAN,
        rtol: RTOL,
        atol: ATOL,
        simd: false,
        ..BatchOptions::default()
    };
    let lanes = BatchOptions {
        simd: true,
        ..options.clone()
    };
    let mut group = c.benchmark_group("batch");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(runs.len() as u64));
    group.bench_function("fig9_16runs_scalar", |b| {
        b.iter_batched(
            || runs.clone(),
            |runs| simulate_batch(&runs, &options, Some(1)).expect("pool"),
            BatchSize::SmallInput,
        )
    });
    // The same runs, four at a time in SIMD lanes, on one thread.
    group.bench_function("fig9_16runs_simd", |b| {
        b.iter_batched(
            || runs.clone(),
            |runs| simulate_batch(&runs, &lanes, Some(1)).expect("pool"),
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

/// The turbulence table of a typical physical case: moderate MIL-HDBK-1797 turbulence
/// (W20 = 50 ft/s) in SI, for a 1000 m release of a 3.9 m system (the range the bodies can
/// reach, with a few metres' margin: −1 m to 1005 m). `build_*`: the whole table for one
/// run, a new seed each time as in a Monte Carlo; `eval_*`: one body's velocity, per
/// altitude, along a descent (1 m apart, the way a run meets them) and in a scattered order.
fn bench_turbulence(c: &mut Criterion) {
    let spec = |form, seed| TurbulenceSpec {
        direction: Some(270.0),
        ..TurbulenceSpec::handbook(form, seed, 50.0 * FOOT, FOOT, (-1.0, 1005.0))
    };
    let mut group = c.benchmark_group("turbulence");
    for (name, form) in [
        ("build_dryden_1000m", TurbulenceForm::Dryden),
        ("build_von_karman_1000m", TurbulenceForm::VonKarman),
    ] {
        let mut seed = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                seed += 1;
                TurbulenceField::new(black_box(&spec(form, seed))).expect("valid")
            })
        });
    }
    let field = TurbulenceField::new(&spec(TurbulenceForm::Dryden, 1)).expect("valid");
    let descent: Vec<f64> = (0..1000).map(|i| 1000.0 - f64::from(i)).collect();
    let scattered: Vec<f64> = (0..1000)
        .map(|i| 1000.0 * (0.5 + f64::from(i) * 0.618_033_988_749_895).fract())
        .collect();
    group.throughput(Throughput::Elements(descent.len() as u64));
    for (name, hs) in [("eval_descent", &descent), ("eval_scattered", &scattered)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                for &h in hs {
                    black_box(field.velocity(black_box(h)));
                }
            })
        });
    }
    group.bench_function("eval_descent_with_slope", |b| {
        b.iter(|| {
            for &h in &descent {
                black_box(field.velocity_and_slope(black_box(h)));
            }
        })
    });
    group.throughput(Throughput::Elements(1));
    group.bench_function("direct_sum", |b| {
        b.iter(|| black_box(field.direct(black_box(123.4))))
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_rhs,
    bench_floor,
    bench_step,
    bench_trajectory,
    bench_roots,
    bench_lambda_p,
    bench_batch,
    bench_turbulence
);
criterion_main!(benches);
