//! The floor of the right-hand side: what its transcendental calls and its arithmetic cost,
//! timed on the machine at hand, so that the benchmarks can report [`Model::rhs`] as a
//! multiple of it.
//!
//! One evaluation of [`Model::rhs`] on `f64` makes these calls (counted in `model/`):
//!
//! - [`RHS_SINCOS`] = 9 joint sine–cosines (`libm::sincos`): ψ, θ, φ of each of 3 bodies
//!   (`Attitude::new`);
//! - [`RHS_ATAN2`] = 2 `libm::atan2` and [`RHS_SQRT`] = 2 square roots: α and s of the two
//!   air loads (`aero_force_shifted`); on `f64` both sides of each lane select are
//!   computed, so these run whatever the branch;
//! - [`RHS_DIV`] = 10 divisions: q/cos θ for 3 bodies, s²/w², (…)/w and (…)/s for 2 air
//!   loads, and the riser force's pivot.
//!
//! [`floor`] makes the same calls on the same arguments and adds up their results. The
//! floor's arithmetic is the rest: [`floor_with_arithmetic`] runs, after the calls, as many
//! more multiplies, adds and divisions ([`RHS_ARITHMETIC`], [`RHS_ARITHMETIC_LANES`]) as
//! make it execute the right-hand side's count of each, as independent chains, so at about
//! the rate the machine issues them. `benches/count_arith.py` counts both under callgrind,
//! inside these timers, and checks that they agree. The timers report the floor with its
//! arithmetic ([`floor_ns`]) and the calls alone ([`calls_ns`]).
//!
//! The count is of the instructions the compiled right-hand side executes, so it includes
//! what a leaner one would not (on `f64`, both sides of each lane select): the floor grows
//! with the rhs's own arithmetic, and the ratio rhs/floor measures how far the rhs is from
//! issuing its own instructions at the machine's rate, not whether it needs them all. Nor
//! is it a strict bound: the calls' latency leaves the arithmetic units idle, and an rhs
//! could in principle hide some arithmetic under it.
//!
//! All are generic over the scalar, like the right-hand side: on [`WideF64x4`] they make
//! the same calls through wide's vectorised functions, four lanes at once, as the SIMD
//! ensembles do ([`rhs_lanes_ns`], [`floor_lanes_ns`], [`calls_lanes_ns`]).
//!
//! The timers here use `std::hint::black_box` on inputs and results, so that nothing is
//! hoisted out of the loop or optimised away.
//!
//! Only with the `bench` feature: the benchmarks need it, the library does not.

use std::hint::black_box;
use std::time::Instant;

use nalgebra::{RealField, SimdValue};
use simba::simd::WideF64x4;

use crate::model::{Model, ModelScalar, State, LAYOUT};
use crate::params::System;

/// Joint sine–cosine calls in one [`Model::rhs`].
pub const RHS_SINCOS: usize = 9;
/// atan2 calls in one [`Model::rhs`].
pub const RHS_ATAN2: usize = 2;
/// Square roots in one [`Model::rhs`].
pub const RHS_SQRT: usize = 2;
/// Divisions in one [`Model::rhs`].
pub const RHS_DIV: usize = 10;

/// Instructions (scalar or SIMD, each counted once) that [`floor_with_arithmetic`] adds to
/// [`floor`]: see the module documentation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arithmetic {
    /// Multiplies.
    pub mul: usize,
    /// Adds and subtracts.
    pub add: usize,
    /// Divisions.
    pub div: usize,
}

/// The padding of [`floor_with_arithmetic`] on `f64`: set so that the floor executes as many
/// multiply, add and divide instructions as [`Model::rhs`], as `benches/count_arith.py`
/// counts them in the x86-64-v3 release build of the extension, inside the timers. At the
/// Fig. 9 state both execute 325, 228 and 12 (libm's included; 439, 330 and 12 at the
/// 3-D state of `benches/run.py`, where the padding is the same).
pub const RHS_ARITHMETIC: Arithmetic = Arithmetic {
    mul: 228,
    add: 118,
    div: 4,
};

/// The padding of [`floor_with_arithmetic`] on [`WideF64x4`] (four lanes per instruction),
/// set as [`RHS_ARITHMETIC`]: both execute 324 multiplies, 204 adds and 16 divisions.
pub const RHS_ARITHMETIC_LANES: Arithmetic = Arithmetic {
    mul: 263,
    add: 142,
    div: 0,
};

/// The arguments of the calls [`Model::rhs`] makes at one state, in its scalar: `f64`, or
/// [`WideF64x4`] for four SIMD lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloorInputs<T = f64> {
    /// (ψ, θ, φ) of each body.
    pub angles: [[T; 3]; 3],
    /// q of each body, divided by cos θ in the Euler rates.
    pub rates: [T; 3],
    /// The air velocity (u, v, w) of the parachute and of the payload's centre of pressure.
    pub air: [[T; 3]; 2],
    /// The operands of [`arithmetic`], six 1s and a 0: fields, so that behind `black_box`
    /// the compiler can neither fold the operations nor merge the chains.
    pub identities: ([WideF64x4; CHAINS], WideF64x4),
}

impl<T> FloorInputs<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    /// The arguments at state `y` of `system`.
    pub fn new(system: &System, y: &State<T>) -> Self {
        let r4: T = nalgebra::convert(system.params.r4);
        let at = &LAYOUT.at;
        let angles = at.attitude.map(|k| [y[k], y[k + 1], y[k + 2]]);
        let [v1, v3] = at.velocity;
        let (p3, q3) = (y[at.rates[2]], y[at.rates[2] + 1]);
        Self {
            angles,
            rates: at.rates.map(|k| y[k + 1]),
            air: [
                [y[v1], y[v1 + 1], y[v1 + 2]],
                [y[v3] + r4 * q3, y[v3 + 1] - r4 * p3, y[v3 + 2]],
            ],
            identities: ([WideF64x4::splat(1.0); CHAINS], WideF64x4::splat(0.0)),
        }
    }
}

/// The calls of one right-hand side at `x`, with their results summed so none is dead;
/// made through the same [`ModelScalar`] functions as [`Model::rhs`] in the same scalar.
#[inline]
pub fn floor<T>(x: &FloorInputs<T>) -> T
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let mut acc = T::zero();
    for (angles, &q) in x.angles.iter().zip(&x.rates) {
        let (sp, cp) = ModelScalar::sin_cos(angles[0]);
        let (st, ct) = ModelScalar::sin_cos(angles[1]);
        let (sf, cf) = ModelScalar::sin_cos(angles[2]);
        acc += sp + cp + st + sf + cf + q / ct;
    }
    for &[u, v, w] in &x.air {
        let s2 = u * u + v * v;
        let s = s2.simd_sqrt();
        let alpha = ModelScalar::atan2(s, w);
        let s_safe = s.select(s.simd_gt(T::zero()), T::one());
        acc += alpha / s_safe + s2 / (w * w) + alpha / w;
    }
    // The riser force's pivot: one more division, by a value of the same size.
    acc / (T::one() + x.air[1][2])
}

/// Independent chains of each kind in [`arithmetic`]: with two units of each kind and
/// three cycles of latency (Zen), six keep them busy. (With four, as on Intel, the
/// multiplies' last rounds run at their latency: a few per cent of the floor.)
pub const CHAINS: usize = 6;

/// `ops` as independent instructions, [`CHAINS`] chains of each kind, each chain k starting
/// from `ones[k]` (1, so that the compiler cannot merge the chains): the products and
/// quotients multiply or divide by 1, the sums add `zero` (0), so the values stay put.
/// Returns the sum of the chains.
///
/// The chains are four-lane SIMD values whatever the scalar of the right-hand side: on
/// `f64` the compiler packs independent scalar chains into SIMD instructions, which would
/// make the count of instructions a quarter of `ops`. Per instruction, Zen 2 and later and
/// Intel's big cores since Haswell issue four-lane multiplies and adds at the rate of
/// scalar ones; Zen 1 and Intel's E-cores split them, and Intel before Ice Lake divides
/// four lanes at about half the scalar rate, so there the floor comes out high.
#[inline]
pub fn arithmetic(ops: &Arithmetic, ones: &[WideF64x4; CHAINS], zero: WideF64x4) -> WideF64x4 {
    let (mut products, mut sums, mut quotients) = (*ones, *ones, *ones);
    let one = ones[0];
    // The divisions first, as their latency is the longest; then whole rounds of products
    // and sums side by side, so the chains stay in registers and both kinds
    // of unit are busy; then the rest.
    for k in 0..ops.div {
        quotients[k % CHAINS] /= one;
    }
    let (mul_rounds, add_rounds) = (ops.mul / CHAINS, ops.add / CHAINS);
    for round in 0..mul_rounds.max(add_rounds) {
        if round < mul_rounds {
            for product in &mut products {
                *product *= one;
            }
        }
        if round < add_rounds {
            for sum in &mut sums {
                *sum += zero;
            }
        }
    }
    for product in &mut products[..ops.mul % CHAINS] {
        *product *= one;
    }
    for sum in &mut sums[..ops.add % CHAINS] {
        *sum += zero;
    }
    // A tree of sums, so that the result adds little latency of its own.
    let [a, b, c, d, e, f] = std::array::from_fn(|k| products[k] + sums[k] + quotients[k]);
    ((a + b) + (c + d)) + (e + f)
}

/// [`floor`] and then `ops` ([`arithmetic`]): the right-hand side's calls and arithmetic.
#[inline]
pub fn floor_with_arithmetic<T>(x: &FloorInputs<T>, ops: &Arithmetic) -> (T, WideF64x4)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let (ones, zero) = &x.identities;
    (floor(x), arithmetic(ops, ones, *zero))
}

/// `y` in each of four SIMD lanes.
pub fn lanes(y: &State<f64>) -> State<WideF64x4> {
    y.map(WideF64x4::splat)
}

/// Median over `rounds` rounds of the time per call of `f`, in nanoseconds, each round
/// timing `n` calls (`n`, `rounds` ≥ 1).
pub fn median_ns_per_call(n: usize, rounds: usize, mut f: impl FnMut()) -> f64 {
    let (n, rounds) = (n.max(1), rounds.max(1));
    let mut times: Vec<f64> = (0..rounds)
        .map(|_| {
            let start = Instant::now();
            for _ in 0..n {
                f();
            }
            start.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[rounds / 2]
}

/// Median ns per call of [`Model::rhs`] for `system` at `y`.
pub fn rhs_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let model = Model::new(system);
    median_ns_per_call(n, rounds, || {
        black_box(model.rhs(black_box(y)));
    })
}

/// Median ns per call of [`floor_with_arithmetic`] (the calls and [`RHS_ARITHMETIC`]) at
/// the arguments of `system` at `y`.
pub fn floor_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let inputs = FloorInputs::new(system, y);
    median_ns_per_call(n, rounds, || {
        black_box(floor_with_arithmetic(black_box(&inputs), &RHS_ARITHMETIC));
    })
}

/// Median ns per call of [`floor`] alone (the calls) at the arguments of `system` at `y`.
pub fn calls_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let inputs = FloorInputs::new(system, y);
    median_ns_per_call(n, rounds, || {
        black_box(floor(black_box(&inputs)));
    })
}

/// As [`rhs_ns`] on four SIMD lanes (each at `y`), per lane.
pub fn rhs_lanes_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let model = Model::new(system);
    let y = lanes(y);
    let per_call = median_ns_per_call(n, rounds, || {
        black_box(model.rhs(black_box(&y)));
    });
    per_call / WideF64x4::LANES as f64
}

/// As [`floor_ns`] on four SIMD lanes (each at `y`, with [`RHS_ARITHMETIC_LANES`]), per lane.
pub fn floor_lanes_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let inputs = FloorInputs::new(system, &lanes(y));
    let per_call = median_ns_per_call(n, rounds, || {
        black_box(floor_with_arithmetic(
            black_box(&inputs),
            &RHS_ARITHMETIC_LANES,
        ));
    });
    per_call / WideF64x4::LANES as f64
}

/// As [`calls_ns`] on four SIMD lanes (each at `y`), per lane.
pub fn calls_lanes_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
    let inputs = FloorInputs::new(system, &lanes(y));
    let per_call = median_ns_per_call(n, rounds, || {
        black_box(floor(black_box(&inputs)));
    });
    per_call / WideF64x4::LANES as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pitched_state;
    use crate::samples::fig9;

    #[test]
    fn floor_is_finite_and_the_timers_run() {
        let s = fig9();
        for y in [pitched_state(0.0), pitched_state(0.1)] {
            let one = floor(&FloorInputs::new(&s, &y));
            assert!(one.is_finite());
            // The lanes make the same calls: wide's functions agree with libm to a few ulps.
            let four = floor(&FloorInputs::new(&s, &lanes(&y)));
            for lane in four.0.to_array() {
                assert!(
                    (lane - one).abs() <= 1e-13 * one.abs().max(1.0),
                    "{lane} vs {one}"
                );
            }
            // The arithmetic leaves its 3 × CHAINS chains (each kind's) at 1.
            let x = FloorInputs::new(&s, &y);
            let (calls, arithmetic) = floor_with_arithmetic(&x, &RHS_ARITHMETIC);
            assert!((calls - one).abs() <= 1e-15 * one.abs(), "{calls} vs {one}");
            assert!(arithmetic
                .0
                .to_array()
                .iter()
                .all(|&a| (a - 3.0 * CHAINS as f64).abs() < 1e-12));
            // Timings are not asserted, only that the timers return a number.
            let timers = [
                rhs_ns,
                floor_ns,
                calls_ns,
                rhs_lanes_ns,
                floor_lanes_ns,
                calls_lanes_ns,
            ];
            for timer in timers {
                assert!(timer(&s, &y, 10, 3).is_finite());
            }
        }
    }
}
