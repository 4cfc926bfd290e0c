//! `n` right-hand sides, or `n` of their floors, in a loop: the program that
//! `benches/count_arith.py` runs under callgrind to count the arithmetic instructions one
//! right-hand side executes beyond its floor's (`calls`: the calls alone; `floor`: the
//! calls and the arithmetic counted before).
//!
//! `cargo run --release -p parastab-core --example rhs_calls -- <rhs|calls|floor> <scalar|lanes> <planar|3d> <n>`

use std::hint::black_box;
use std::process::ExitCode;

use parastab_core::floor::{
    floor, floor_with_arithmetic, lanes, FloorInputs, RHS_ARITHMETIC, RHS_ARITHMETIC_LANES,
};
use parastab_core::model::{pitched_state, Model};
use parastab_core::samples::fig9;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: Option<usize> = args.get(3).and_then(|s| s.parse().ok());
    let (Some(what), Some(kind), Some(state), Some(n)) =
        (args.first(), args.get(1), args.get(2), n)
    else {
        eprintln!("usage: rhs_calls <rhs|calls|floor> <scalar|lanes> <planar|3d> <n>");
        return ExitCode::FAILURE;
    };
    let system = fig9();
    let model = Model::new(&system);
    // The states of benches/run.py: all bodies pitched 5° (planar), then every angle and
    // rate moved off zero (its three_d_state).
    let mut y = pitched_state(5f64.to_radians());
    if state == "3d" {
        for (k, v) in [(1, 0.02), (4, -0.01), (6, 0.01), (8, 0.02), (10, -0.01)] {
            y[k] = v;
        }
        for (k, v) in [
            (12, 0.1),
            (14, 0.05),
            (15, -0.1),
            (17, 0.08),
            (18, 0.2),
            (20, -0.07),
        ] {
            y[k] = v;
        }
    }
    let y4 = lanes(&y);
    let (x, x4) = (
        FloorInputs::new(&system, &y),
        FloorInputs::new(&system, &y4),
    );
    for _ in 0..n {
        match (what.as_str(), kind.as_str()) {
            ("rhs", "scalar") => drop(black_box(model.rhs(black_box(&y)))),
            ("rhs", "lanes") => drop(black_box(model.rhs(black_box(&y4)))),
            ("calls", "scalar") => drop(black_box(floor(black_box(&x)))),
            ("calls", "lanes") => drop(black_box(floor(black_box(&x4)))),
            ("floor", "scalar") => drop(black_box(floor_with_arithmetic(
                black_box(&x),
                &RHS_ARITHMETIC,
            ))),
            ("floor", "lanes") => drop(black_box(floor_with_arithmetic(
                black_box(&x4),
                &RHS_ARITHMETIC_LANES,
            ))),
            _ => {
                eprintln!("unknown case {what} {kind}");
                return ExitCode::FAILURE;
            }
        }
    }
    ExitCode::SUCCESS
}
