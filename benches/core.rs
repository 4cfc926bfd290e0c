//! Criterion benchmarks of the core: the right-hand side and a whole Fig. 9 trajectory.
//!
//! Run with `cargo bench -p parastab-core`. The Python comparisons live in benches/*.py.

// criterion_group! expands to a public function without documentation.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use parastab_core::integrate::{Options, Output};
use parastab_core::model::{self, pitched_state};
use parastab_core::params::{Froude, I1Convention, Ratios};
use parastab_core::simulate::{simulate, SimOptions};
use parastab_core::{AeroModel, System};

/// Wolf's sample with the Eq. 36 coefficients (Fig. 9).
fn fig9() -> System {
    let ratios = Ratios {
        ct1: 1.0,
        ct3: 0.5,
        r_a: 1.0,
        bm: 0.5,
        bi: 0.2,
        r1g: 0.05,
        rd1: 0.5,
        r21: 5.0,
        ci1: 0.17,
        r4t: 0.4,
        r3t: 0.5,
        rd3: 0.33,
        ci3: 0.1,
        froude: Froude::Value(19.7),
        i1_convention: I1Convention::Paper,
    };
    System::new(
        ratios.dimensionless().expect("valid sample"),
        AeroModel::polynomial(&[1.0, 2.5], &[1.0, -0.8]).expect("valid"),
        AeroModel::polynomial(&[1.0, 2.0], &[0.5, -0.4]).expect("valid"),
    )
    .expect("valid sample")
}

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
