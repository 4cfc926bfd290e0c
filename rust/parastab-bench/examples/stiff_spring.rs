//! Radau IIA against DOPRI5 on a stiff linear spring over a slow mode: the shape of an
//! elastic riser (a stiff axial spring between two bodies that swing slowly).
//!
//! Two unit masses: the first on a soft spring (ω0 = 1) to the ground, the second tied to
//! it by a stiff spring–damper, so the slow mode (both swinging together, ω ≈ 0.707) and
//! the axial mode (ω ≈ ratio × 0.707, damping ratio ζ) are `ratio` apart. Both start
//! displaced by 1 at rest: the slow mode, with the small axial transient the soft spring's
//! pull on the first mass excites. t in [0, 100] (11 slow periods), rtol = 1e-6,
//! atol = 1e-9; the error is against the matrix exponential.
//!
//! `cargo run --release -p parastab-bench --example stiff_spring` prints the table;
//! `... -- radau RATIO ZETA` or `... -- dopri RATIO ZETA` runs one case (for callgrind).
//! Times are the best of several runs on a shared machine: indicative only.

use std::time::Instant;

use nalgebra::{SMatrix, SVector};
use parastab_core::integrate::{
    solve, solve_radau, Options, Output, RadauControl, Solution, StiffProblem, WithJacobian,
};

type V = SVector<f64, 4>;
type M = SMatrix<f64, 4, 4>;

/// y = (x1, x2, v1, v2)' = A y.
fn system(ratio: f64, zeta: f64) -> M {
    let slow = std::f64::consts::FRAC_1_SQRT_2;
    let k = (ratio * slow).powi(2) / 2.0;
    let c = 2.0 * zeta * (k / 2.0).sqrt();
    M::new(
        0.0,
        0.0,
        1.0,
        0.0, //
        0.0,
        0.0,
        0.0,
        1.0, //
        -1.0 - k,
        k,
        -c,
        c, //
        k,
        -k,
        c,
        -c,
    )
}

fn problem(a: M) -> impl StiffProblem<4> + Copy {
    WithJacobian {
        rhs: move |_t: f64, y: &V, dy: &mut V| *dy = a * y,
        jacobian: move |_t: f64, _y: &V, j: &mut M| *j = a,
    }
}

const SPAN: (f64, f64) = (0.0, 100.0);

fn y0() -> V {
    V::new(1.0, 1.0, 0.0, 0.0)
}

fn options() -> Options {
    Options {
        output: Output::Final,
        max_steps: 10_000_000,
        ..Options::with_tolerances(1e-6, 1e-9)
    }
}

fn run(method: &str, a: M) -> Solution<4> {
    let mut p = problem(a);
    match method {
        "radau" => solve_radau(
            &mut p,
            SPAN,
            y0(),
            &options(),
            &RadauControl::default(),
            &mut [],
        ),
        _ => solve(&mut p, SPAN, y0(), &options(), &mut []),
    }
    .expect("integrates")
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [method, ratio, zeta] = args.as_slice() {
        let a = system(ratio.parse().unwrap(), zeta.parse().unwrap());
        let sol = run(method, a);
        println!("{method} {ratio} {zeta}: {:?}", sol.stats);
        return;
    }
    println!("ratio  zeta  method  steps   nfev     error      time/run");
    for zeta in [0.1, 0.0] {
        for ratio in [10.0, 30.0, 100.0, 300.0, 1000.0] {
            let a = system(ratio, zeta);
            let exact = (a * SPAN.1).exp() * y0();
            for method in ["dopri", "radau"] {
                let mut best = f64::INFINITY;
                let mut sol = run(method, a);
                let reps = 5;
                for _ in 0..reps {
                    let start = Instant::now();
                    sol = run(method, a);
                    best = best.min(start.elapsed().as_secs_f64());
                }
                let error = (sol.y_final - exact).amax();
                println!(
                    "{ratio:6} {zeta:4} {method:6} {:7} {:8} {error:10.2e} {:9.1} us",
                    sol.stats.n_steps,
                    sol.stats.nfev,
                    best * 1e6
                );
            }
        }
    }
}
