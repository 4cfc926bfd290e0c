//! The floor of the right-hand side: what its transcendental calls and divisions alone cost,
//! timed on the machine at hand, so that the benchmarks can report [`Model::rhs`] as a
//! multiple of it.
//!
//! One evaluation of [`Model::rhs`] on `f64` makes these calls (counted in `model.rs`):
//!
//! - [`RHS_SINCOS`] = 9 joint sine–cosines (`libm::sincos`): ψ, θ, φ of each of 3 bodies
//!   (`Attitude::new`);
//! - [`RHS_ATAN2`] = 2 `libm::atan2` and [`RHS_SQRT`] = 2 square roots: α and s of the two
//!   air loads (`aero_force_shifted`); on `f64` both sides of each lane select are
//!   computed, so these run whatever the branch;
//! - [`RHS_DIV`] = 10 divisions: q/cos θ for 3 bodies, s²/w², (…)/w and (…)/s for 2 air
//!   loads, and the riser force's pivot.
//!
//! [`floor`] makes the same calls on the same arguments and adds up their results, so the
//! ratio rhs/floor is what the rest of the right-hand side (about 460 multiplies and adds,
//! the 3×3 products of the direction cosines) costs on top of calls it cannot avoid.
//!
//! Both are generic over the scalar, like the right-hand side: on [`WideF64x4`] they make
//! the same calls through wide's vectorised functions, four lanes at once, as the SIMD
//! ensembles do ([`rhs_lanes_ns`], [`floor_lanes_ns`]).
//!
//! The timers here use `std::hint::black_box` on inputs and results, so that nothing is
//! hoisted out of the loop or optimised away.

use std::hint::black_box;
use std::time::Instant;

use nalgebra::{RealField, SimdValue};
use simba::simd::WideF64x4;

use crate::model::{Model, ModelScalar, State, EULER};
use crate::params::System;

/// Joint sine–cosine calls in one [`Model::rhs`].
pub const RHS_SINCOS: usize = 9;
/// atan2 calls in one [`Model::rhs`].
pub const RHS_ATAN2: usize = 2;
/// Square roots in one [`Model::rhs`].
pub const RHS_SQRT: usize = 2;
/// Divisions in one [`Model::rhs`].
pub const RHS_DIV: usize = 10;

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
}

impl<T> FloorInputs<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    /// The arguments at state `y` of `system`.
    pub fn new(system: &System, y: &State<T>) -> Self {
        let r4: T = nalgebra::convert(system.params.r4);
        let angles = EULER.map(|k| [y[k], y[k + 1], y[k + 2]]);
        Self {
            angles,
            rates: [y[7], y[9], y[11]],
            air: [
                [y[0], y[1], y[2]],
                [y[3] + r4 * y[11], y[4] - r4 * y[10], y[5]],
            ],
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

/// Median ns per call of [`floor`] at the arguments of `system` at `y`.
pub fn floor_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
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

/// As [`floor_ns`] on four SIMD lanes (each at `y`), per lane.
pub fn floor_lanes_ns(system: &System, y: &State<f64>, n: usize, rounds: usize) -> f64 {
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
            // Timings are not asserted, only that the timers return a number.
            for timer in [rhs_ns, floor_ns, rhs_lanes_ns, floor_lanes_ns] {
                assert!(timer(&s, &y, 10, 3).is_finite());
            }
        }
    }
}
