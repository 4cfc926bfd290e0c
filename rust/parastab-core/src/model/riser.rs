//! The rigid riser (docs/theory.md §1.8, §1.9, §1.11): a massless link of length r2 between
//! the hinges, with its own attitude and rates (body 2). It closes the bodies' equations
//! with its velocity constraint (Eq. 8): the constraint's derivative fixes the riser force
//! and the riser's rotation. An elastic riser is its sibling, with a force law instead.

use nalgebra::{Matrix3, RealField, SimdRealField, Vector3};

use super::attitude::Euler;
use super::attitude::{direction_cosines, Attitude};
use super::bodies::Motion;
use super::constants::constants;
use super::layout::{at, Blocks, EULER_RIGID};
use super::{ModelScalar, State, N_STATES};
use crate::params::System;

constants! {
    /// The rigid riser's constants.
    pub(crate) struct RigidRiserConstants {
        /// r2: its length.
        r2,
        /// 1/r2.
        inv_r2,
        /// f0 = C_T1(0) − r1g CT0: its steady tension.
        f0,
    }
}

impl RigidRiserConstants<f64> {
    pub(crate) fn new(system: &System) -> Self {
        let d = &system.params;
        Self {
            r2: d.r2,
            inv_r2: 1.0 / d.r2,
            f0: system.parachute.ct0() - d.r1g * d.ct0,
        }
    }
}

/// The riser's attitude and rates, read from the state.
pub(crate) struct RigidLine<F, T> {
    pub(crate) frame: F,
    pub(crate) p: T,
    pub(crate) q: T,
}

impl<T: SimdRealField + Copy, F: AsRef<Matrix3<T>>> RigidLine<F, T> {
    /// The riser's state at `y`, its attitude carried as `K`.
    #[inline(always)]
    pub(crate) fn read<K: Attitude<T, Frame = F>>(at: &Blocks, y: &[T]) -> Self {
        let r = at.rates[1];
        Self {
            frame: K::frame(&y[at.attitude[1]..]),
            p: y[r],
            q: y[r + 1],
        }
    }

    /// The unit vector along the riser, parachute to payload, in Earth axes: z2.
    #[inline]
    pub(crate) fn axis(&self) -> Vector3<T> {
        self.frame.as_ref().column(2).into_owned()
    }

    /// Close the bodies' equations: φ = f − f0 and the riser's (p2', q2') from the
    /// differentiated constraint (Eq. 9, corrected: docs/theory.md §3.2).
    ///
    /// B²(r2 q2', −r2 p2', −r2(p2²+q2²)) = B³ hinge3 − B¹ hinge1 is three linear equations
    /// in (q2', p2', φ); written in the riser's axes they are triangular, so they are solved
    /// by substitution (the paper's Eqs. 9, 10, 13 take another route; docs/theory.md §1.9).
    #[inline(always)]
    pub(crate) fn close(
        &self,
        k: &RigidRiserConstants<T>,
        b1: &Matrix3<T>,
        b3: &Matrix3<T>,
        parachute: &Motion<T>,
        payload: &Motion<T>,
    ) -> (T, (T, T)) {
        let b2 = self.frame.as_ref();
        let (p2, q2, r2) = (self.p, self.q, k.r2);
        let known = b2.tr_mul(&(b3 * payload.hinge_0 - b1 * parachute.hinge_0));
        let per_f = b2.tr_mul(&(b3 * payload.hinge_f - b1 * parachute.hinge_f));
        let phi = -(known.z + r2 * (p2 * p2 + q2 * q2)) / per_f.z;
        let dq2 = (known.x + per_f.x * phi) * k.inv_r2;
        let dp2 = -(known.y + per_f.y * phi) * k.inv_r2;
        (phi, (dp2, dq2))
    }
}

/// The twelve velocity states the constraint is linear in: u1 v1 w1 u3 v3 w3 p1 q1 p2 q2
/// p3 q3.
const VELOCITIES: [usize; 12] = [
    at::VELOCITY1,
    at::VELOCITY1 + 1,
    at::VELOCITY1 + 2,
    at::VELOCITY3,
    at::VELOCITY3 + 1,
    at::VELOCITY3 + 2,
    at::RATES1,
    at::RATES1 + 1,
    at::RATES2,
    at::RATES2 + 1,
    at::RATES3,
    at::RATES3 + 1,
];

/// B1, B2, B3 from the attitude states of `y`, carried as `K` with the blocks at `at`.
#[inline(always)]
fn frames<T, K, const N: usize>(at: &Blocks, y: &State<T, N>) -> [Matrix3<T>; 3]
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    K: Attitude<T>,
{
    let y = y.as_slice();
    let b = |k: usize| *K::frame(&y[k..]).as_ref();
    let [a1, a2, a3] = at.attitude;
    [b(a1), b(a2), b(a3)]
}

/// B1, B2, B3 from the Euler angles of `y`.
#[inline(always)]
fn attitudes<T, const N: usize>(y: &State<T, N>) -> [Matrix3<T>; 3]
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    // Not `ATTITUDE.map`: its closure is not inlined, which costs 1% of a trajectory.
    let b = |k: usize| direction_cosines(y[k], y[k + 1], y[k + 2]);
    let [a1, a2, a3] = at::ATTITUDE;
    [b(a1), b(a2), b(a3)]
}

/// The velocity-form riser constraint (Eq. 8), dimensionless, in Earth axes:
/// B²(r2 q2, −r2 p2, 0) − [B³(u3 − r3 q3, v3 + r3 p3, w3) − B¹(u1 + r1 q1, v1 − r1 p1, w1)].
///
/// The differentiated constraint keeps it constant only up to integration error.
pub fn constraint_residual(system: &System, y: &State<f64>) -> Vector3<f64> {
    let d = &system.params;
    let [b1, b2, b3] = attitudes(y);
    let (v1, v3) = (at::VELOCITY1, at::VELOCITY3);
    let [(p1, q1), (p2, q2), (p3, q3)] =
        [at::RATES1, at::RATES2, at::RATES3].map(|k| (y[k], y[k + 1]));
    let riser = b2 * Vector3::new(d.r2 * q2, -d.r2 * p2, 0.0);
    let end3 = b3 * Vector3::new(y[v3] - d.r3 * q3, y[v3 + 1] + d.r3 * p3, y[v3 + 2]);
    let end1 = b1 * Vector3::new(y[v1] + d.r1 * q1, y[v1 + 1] - d.r1 * p1, y[v1 + 2]);
    riser - (end3 - end1)
}

/// Move the velocities of `y` the least distance (in the dimensionless states) that zeroes
/// the velocity-constraint residual (Eq. 8).
///
/// The residual is linear in the twelve velocities, R = J v, so the step is
/// Δv = −Jᵀ (J Jᵀ)⁻¹ R. The columns of J are columns of the orthonormal B1, B2, B3, so
/// J Jᵀ ≥ 2 I: the 3×3 solve is always well conditioned. The integrators call it after each
/// accepted step, so the residual stays at rounding level over any span instead of
/// drifting with the integration error.
pub fn project_onto_constraint(system: &System, y: &mut State<f64>) {
    let d = &system.params;
    project_velocities::<f64, Euler, N_STATES>(&EULER_RIGID.at, [d.r1, d.r2, d.r3], y);
}

/// [`project_onto_constraint`] for any scalar (SIMD lanes too), given r1, r2, r3.
pub(crate) fn project_velocities<T, K, const N: usize>(
    at: &Blocks,
    [r1, r2, r3]: [T; 3],
    y: &mut State<T, N>,
) where
    T: ModelScalar,
    T::Element: RealField + Copy,
    K: Attitude<T>,
{
    let [b1, b2, b3] = frames::<T, K, N>(at, y);
    let column = |b: &Matrix3<T>, k: usize, scale: T| b.column(k) * scale;
    let (one, minus) = (T::one(), -T::one());
    // ∂R/∂(u1 v1 w1 u3 v3 w3 p1 q1 p2 q2 p3 q3), from constraint_residual's three terms.
    let columns: [Vector3<T>; 12] = [
        column(&b1, 0, one),
        column(&b1, 1, one),
        column(&b1, 2, one),
        column(&b3, 0, minus),
        column(&b3, 1, minus),
        column(&b3, 2, minus),
        column(&b1, 1, -r1),
        column(&b1, 0, r1),
        column(&b2, 1, -r2),
        column(&b2, 0, r2),
        column(&b3, 1, -r3),
        column(&b3, 0, r3),
    ];
    // R is linear in the velocities: J v, with no second evaluation of the attitudes.
    let mut residual = Vector3::zeros();
    let mut gram = Matrix3::zeros();
    for (&k, c) in VELOCITIES.iter().zip(&columns) {
        residual += c * y[k];
        gram += c * c.transpose();
    }
    // Cramer's rule: det(J Jᵀ) ≥ 8, and lanes need no branches.
    let cofactor = |i: usize, j: usize| {
        let (a, b) = ((i + 1) % 3, (i + 2) % 3);
        let (c, d) = ((j + 1) % 3, (j + 2) % 3);
        gram[(a, c)] * gram[(b, d)] - gram[(a, d)] * gram[(b, c)]
    };
    let adjugate = Matrix3::from_fn(|i, j| cofactor(j, i));
    let det = gram[(0, 0)] * cofactor(0, 0)
        + gram[(0, 1)] * cofactor(0, 1)
        + gram[(0, 2)] * cofactor(0, 2);
    let multiplier = adjugate * residual / det;
    for (&k, c) in VELOCITIES.iter().zip(&columns) {
        y[k] -= c.dot(&multiplier);
    }
}
