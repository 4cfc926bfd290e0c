//! Attitude kinematics: how a body's orientation is carried in the state, its direction
//! cosines, and the rates of those states from the body rates (p, q; no roll about the
//! symmetry axis, as Wolf assumes).
//!
//! `Attitude` is the seam: Euler angles (`Euler`, Eqs. 2, 3) are today's form; a
//! quaternion form is its sibling, with a normalisation in `Attitude::project`.

use nalgebra::{Matrix3, RealField, SimdRealField};

use super::ModelScalar;

/// A way to carry one body's attitude in the state, in the scalar `T`.
pub(crate) trait Attitude<T: SimdRealField> {
    /// The number of states per body.
    const LEN: usize;

    /// The body's frame at its attitude states `block` (the first [`Attitude::LEN`]
    /// entries): B, body to Earth axes, and whatever the rates reuse.
    type Frame: AsRef<Matrix3<T>>;

    /// The frame of the attitude states `block`.
    fn frame(block: &[T]) -> Self::Frame;

    /// d/dt of the attitude states, written to `out`, for body rates (p, q, 0).
    fn rates(frame: &Self::Frame, p: T, q: T, out: &mut [T]);

    /// Move `block` back onto the manifold its states keep, after a step (a quaternion's
    /// unit norm); Euler angles keep none.
    #[inline]
    fn project(_block: &mut [T]) {}
}

/// What the runs watch of one body's attitude, from its attitude states `block`: the
/// angles the divergence and guard events and the summaries read, whatever the form.
pub trait Watch {
    /// Whether the form is singular at a pitch of ±90°, so that runs stop at the Euler
    /// guard before it.
    const GUARDED: bool;

    /// The body's pitch θ, radians.
    fn pitch(block: &[f64]) -> f64;

    /// The body's angle from the vertical, acos of its axis' downward component, in
    /// [0, π].
    fn tilt(block: &[f64]) -> f64;
}

/// Euler angles ψ, θ, φ (Eqs. 2, 3): singular at θ = ±90°, which the integrator guards.
pub struct Euler;

impl Watch for Euler {
    const GUARDED: bool = true;

    #[inline(always)]
    fn pitch(block: &[f64]) -> f64 {
        block[1]
    }

    /// acos(B33) = acos(cos θ cos φ).
    #[inline]
    fn tilt(block: &[f64]) -> f64 {
        (block[1].cos() * block[2].cos()).clamp(-1.0, 1.0).acos()
    }
}

impl<T> Attitude<T> for Euler
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    const LEN: usize = 3;
    type Frame = EulerFrame<T>;

    #[inline(always)]
    fn frame(block: &[T]) -> EulerFrame<T> {
        EulerFrame::new(block[0], block[1], block[2])
    }

    /// (ψ', θ', φ') from Eq. 3 with R = 0 (no roll about the symmetry axis).
    #[inline(always)]
    fn rates(frame: &EulerFrame<T>, p: T, q: T, out: &mut [T]) {
        let q_over_ct = q / frame.ct;
        out[0] = q_over_ct * frame.sf;
        out[1] = q * frame.cf;
        out[2] = p + q_over_ct * frame.sf * frame.st;
    }
}

/// Direction cosines B (body to Earth axes) from Euler angles ψ, θ, φ (Eq. 2, corrected).
pub fn direction_cosines<T>(psi: T, theta: T, phi: T) -> Matrix3<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    EulerFrame::new(psi, theta, phi).b
}

/// One body's Euler frame: B and the sines and cosines that the Euler rates reuse.
pub(crate) struct EulerFrame<T: SimdRealField> {
    b: Matrix3<T>,
    st: T,
    ct: T,
    sf: T,
    cf: T,
}

impl<T: SimdRealField> AsRef<Matrix3<T>> for EulerFrame<T> {
    #[inline(always)]
    fn as_ref(&self) -> &Matrix3<T> {
        &self.b
    }
}

impl<T> EulerFrame<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    fn new(psi: T, theta: T, phi: T) -> Self {
        let (sp, cp) = ModelScalar::sin_cos(psi);
        let (st, ct) = ModelScalar::sin_cos(theta);
        let (sf, cf) = ModelScalar::sin_cos(phi);
        let b = cosines(sp, cp, st, ct, sf, cf);
        Self { b, st, ct, sf, cf }
    }
}

fn cosines<T: SimdRealField + Copy>(sp: T, cp: T, st: T, ct: T, sf: T, cf: T) -> Matrix3<T> {
    Matrix3::new(
        ct * cp,
        sf * st * cp - cf * sp,
        cf * st * cp + sf * sp,
        ct * sp,
        sf * st * sp + cf * cp,
        cf * st * sp - sf * cp,
        -st,
        sf * ct,
        cf * ct,
    )
}
