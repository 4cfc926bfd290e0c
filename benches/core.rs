//! Criterion benchmarks of the core: the right-hand side and a whole Fig. 9 trajectory.
//!
//! Run with `cargo bench -p parastab-core`. The Python comparisons live in benches/*.py.

// criterion_group! expands to a public function without documentation.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use parastab_core::integrate::{Options, Output};
use parastab_core::model::{self, pitched_state};
use parastab_core::samples::fig9;
use parastab_core::simulate::{simulate, SimOptions};

fn bench_rhs(c: &mut Criterion) {
    let system = fig9();
    let y = pitched_state(5f64.to_radians());
    c.bench_function("rhs/fig9_5deg", |b| {
        let prepared = model::Model::new(&system);
        b.iter(|| prepared.rhs(black_box(&y)))
    });
}

fn bench_trajectory(c: &mut Criterion) {
    let system = fig9();
    let y0 = pitched_state(5f64.to_radians());
    let options = SimOptions {
        integrator: Options {
            rtol: 1e-6,
            atol: 1e-8,
            output: Output::Final,
            ..Options::default()
        },
        ..SimOptions::default()
    };
    c.bench_function("trajectory/fig9_5deg_800", |b| {
        b.iter(|| simulate(black_box(&system), (0.0, 800.0), &y0, &options, &[]).expect("runs"))
    });
}

criterion_group!(benches, bench_rhs, bench_trajectory);
criterion_main!(benches);
