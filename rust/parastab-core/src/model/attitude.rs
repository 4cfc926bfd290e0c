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

/// A unit quaternion (w, x, y, z) per body, body to Earth axes: no singularity, so runs go
/// through any attitude. The Euler angles of Eq. 2 are derived from it
/// ([`euler_from_quaternion`]). Its kinematics q' = ½ q ⊗ (0, p, q, 0) keep |q| = 1 only up to
/// integration error, so [`Attitude::project`] divides q by |q| after each accepted step.
pub struct Quaternion;

impl Quaternion {
    /// (sin, cos) of the half angle from the vertical, up to the common factor |q|:
    /// (√(x² + y²), √(w² + z²)), since B33 = (w² + z² − x² − y²)/|q|².
    #[inline]
    fn half_tilt(block: &[f64]) -> (f64, f64) {
        let [w, x, y, z] = [block[0], block[1], block[2], block[3]];
        (x.hypot(y), w.hypot(z))
    }
}

impl Watch for Quaternion {
    const GUARDED: bool = false;

    /// The derived pitch θ = asin(−B31), in [−π/2, π/2], by atan2 so that it is accurate
    /// near ±90° too.
    #[inline]
    fn pitch(block: &[f64]) -> f64 {
        let b = quaternion_cosines(block[0], block[1], block[2], block[3]);
        (-b[(2, 0)]).atan2(b[(2, 1)].hypot(b[(2, 2)]))
    }

    /// 2 atan2(√(x² + y²), √(w² + z²)): acos(B33) without acos's loss of accuracy near 0
    /// and π.
    #[inline]
    fn tilt(block: &[f64]) -> f64 {
        let (s, c) = Self::half_tilt(block);
        2.0 * s.atan2(c)
    }
}

impl<T> Attitude<T> for Quaternion
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    const LEN: usize = 4;
    type Frame = QuaternionFrame<T>;

    #[inline(always)]
    fn frame(block: &[T]) -> QuaternionFrame<T> {
        let (w, x, y, z) = (block[0], block[1], block[2], block[3]);
        QuaternionFrame {
            b: quaternion_cosines(w, x, y, z),
            q: [w, x, y, z],
        }
    }

    /// q' = ½ q ⊗ (0, p, q, 0): the body rates with no roll about the symmetry axis.
    #[inline(always)]
    fn rates(frame: &QuaternionFrame<T>, p: T, q: T, out: &mut [T]) {
        let half: T = nalgebra::convert(0.5);
        let [w, x, y, z] = frame.q;
        let (hp, hq) = (half * p, half * q);
        out[0] = -(x * hp + y * hq);
        out[1] = w * hp - z * hq;
        out[2] = w * hq + z * hp;
        out[3] = x * hq - y * hp;
    }

    /// q / |q|: back onto the unit sphere, which the exact flow keeps.
    #[inline]
    fn project(block: &mut [T]) {
        let n2 =
            block[0] * block[0] + block[1] * block[1] + block[2] * block[2] + block[3] * block[3];
        let inv = T::one() / ModelScalar::sqrt(n2);
        for v in &mut block[..4] {
            *v *= inv;
        }
    }
}

/// One body's quaternion frame: B and the quaternion its rates read.
pub(crate) struct QuaternionFrame<T: SimdRealField> {
    b: Matrix3<T>,
    q: [T; 4],
}

impl<T: SimdRealField> AsRef<Matrix3<T>> for QuaternionFrame<T> {
    #[inline(always)]
    fn as_ref(&self) -> &Matrix3<T> {
        &self.b
    }
}

/// Direction cosines B (body to Earth axes) of the quaternion (w, x, y, z), divided by
/// |q|²: the rotation of q/|q|, so B is orthogonal for any q ≠ 0 (the riser's projection and
/// the Jacobian off the unit sphere rely on it).
pub fn quaternion_cosines<T>(w: T, x: T, y: T, z: T) -> Matrix3<T>
where
    T: SimdRealField + Copy,
{
    let s = (T::one() + T::one()) / (w * w + x * x + y * y + z * z);
    let (xx, yy, zz) = (x * x * s, y * y * s, z * z * s);
    let (xy, xz, yz) = (x * y * s, x * z * s, y * z * s);
    let (wx, wy, wz) = (w * x * s, w * y * s, w * z * s);
    let one = T::one();
    Matrix3::new(
        one - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        one - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        one - (xx + yy),
    )
}

/// The unit quaternion (w, x, y, z) of the Euler angles ψ, θ, φ (Eq. 2): q_z(ψ) ⊗ q_y(θ) ⊗
/// q_x(φ), with w ≥ 0 for |θ| ≤ 90°, |ψ|, |φ| ≤ 180°.
pub fn quaternion_from_euler(psi: f64, theta: f64, phi: f64) -> [f64; 4] {
    let (sp, cp) = (0.5 * psi).sin_cos();
    let (st, ct) = (0.5 * theta).sin_cos();
    let (sf, cf) = (0.5 * phi).sin_cos();
    [
        cp * ct * cf + sp * st * sf,
        cp * ct * sf - sp * st * cf,
        cp * st * cf + sp * ct * sf,
        sp * ct * cf - cp * st * sf,
    ]
}

/// The Euler angles (ψ, θ, φ) of the quaternion (w, x, y, z), any norm: θ in [−90°, 90°],
/// ψ and φ in (−180°, 180°] (at θ = ±90° only ψ ∓ φ is defined; φ is taken as 0 there).
pub fn euler_from_quaternion(q: [f64; 4]) -> (f64, f64, f64) {
    let b = quaternion_cosines(q[0], q[1], q[2], q[3]);
    let theta = (-b[(2, 0)]).atan2(b[(2, 1)].hypot(b[(2, 2)]));
    if b[(2, 1)].hypot(b[(2, 2)]) < 1e-300 {
        // Gimbal lock: B12 = sinφ sinθ cosψ − cosφ sinψ with φ = 0.
        return ((-b[(0, 1)]).atan2(b[(1, 1)]), theta, 0.0);
    }
    let phi = b[(2, 1)].atan2(b[(2, 2)]);
    let psi = b[(1, 0)].atan2(b[(0, 0)]);
    (psi, theta, phi)
}
