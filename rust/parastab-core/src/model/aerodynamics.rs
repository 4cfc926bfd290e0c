//! Quasi-steady aerodynamics (Eqs. 15–17): each body's force from its air velocity.

use nalgebra::{convert, RealField, Vector3};

use super::ModelScalar;
use crate::aero::AeroModel;

/// Below this (s/w)², α/s comes from its series; the first omitted term is then < 1e-24.
const SERIES_SWITCH: f64 = 1e-8;

/// The aerodynamic force per unit dynamic pressure on a body moving at (u, v, w) through
/// still air, in its own axes (Eqs. 15–17; docs/theory.md §1.6, §1.10), with C_T(0) added to the axial
/// component so that it is exactly zero in steady descent.
///
/// Lateral: −C_N c² (u, v)/s, axial: −C_T c² + C_T(0), written as
/// −[(C_T(α) − C_T(0)) c² + C_T(0)(c² − 1)] with c² − 1 = s² + (w − 1)(w + 1). The ratio
/// C_N/s is evaluated as (C_N(α)/α)(α/s) with a series for α/s near α = 0, so the force is
/// finite and smooth there.
pub fn aero_force_shifted<T>(model: &AeroModel, ct0: f64, u: T, v: T, w: T) -> Vector3<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    aero_force_with(model, convert(ct0), u, v, w)
}

/// The coefficients of one body's aerodynamic model, in the scalar of evaluation.
pub(crate) trait Aerodynamics<T> {
    /// (C_N(α)/α, C_T(α)), given α and α².
    fn coefficients(&self, alpha: T, alpha2: T) -> (T, T);
}

impl<T> Aerodynamics<T> for AeroModel
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    #[inline]
    fn coefficients(&self, alpha: T, alpha2: T) -> (T, T) {
        (
            self.cn_over_alpha_generic(alpha, alpha2),
            self.ct_generic(alpha, alpha2),
        )
    }
}

/// [`aero_force_shifted`] for any [`Aerodynamics`], C_T(0) given in the same scalar.
#[inline(always)]
pub(crate) fn aero_force_with<T, A>(model: &A, ct0: T, u: T, v: T, w: T) -> Vector3<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    A: Aerodynamics<T> + ?Sized,
{
    let s2 = u * u + v * v;
    let c2 = s2 + w * w;
    let (per_speed, ct) = normal_and_tangent(model, s2, w, c2);
    Vector3::new(-per_speed * u, -per_speed * v, axial(ct, ct0, s2, w, c2))
}

/// The force of [`aero_force_with`] with the coefficients at the lagged angle of attack of
/// the lagged crossflow `xi` (docs/theory.md §5.2): the lateral force −C_N(α_ξ) c² ξ/|ξ|,
/// the axial −C_T(α_ξ) c² shifted by C_T(0), with c² the current relative speed squared.
/// With ξ = (u, v)/c it is the quasi-steady force.
#[inline(always)]
pub(crate) fn lagged_force_with<T, A>(model: &A, ct0: T, u: T, v: T, w: T, xi: [T; 2]) -> Vector3<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    A: Aerodynamics<T> + ?Sized,
{
    let one = T::one();
    let s2 = u * u + v * v;
    let c2 = s2 + w * w;
    // sin α_ξ = |ξ| (clamped against rounding); the lagged direction (ξ, ζ) has unit length
    // and points forwards or backwards as the current flow does.
    let m2 = (xi[0] * xi[0] + xi[1] * xi[1]).simd_min(one);
    let zeta = ModelScalar::sqrt(one - m2);
    let zeta = zeta.select(w.simd_ge(T::zero()), -zeta);
    let (per_speed, ct) = normal_and_tangent(model, m2, zeta, c2);
    Vector3::new(
        -per_speed * xi[0],
        -per_speed * xi[1],
        axial(ct, ct0, s2, w, c2),
    )
}

/// The crossflow 2-vector χ = (u, v)/c of a relative velocity (zero at rest), which the
/// lag follows (docs/theory.md §5.2).
#[inline(always)]
pub(crate) fn crossflow<T>(u: T, v: T, w: T) -> [T; 2]
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let c2 = u * u + v * v + w * w;
    let moving = c2.simd_gt(T::zero());
    let inv_c =
        (T::one() / ModelScalar::sqrt(c2.select(moving, T::one()))).select(moving, T::zero());
    [u * inv_c, v * inv_c]
}

/// −[(C_T(α) − C_T(0)) c² + C_T(0)(c² − 1)], with c² − 1 = s² + (w − 1)(w + 1).
#[inline(always)]
fn axial<T>(ct: T, ct0: T, s2: T, w: T, c2: T) -> T
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let one = T::one();
    let dct = ct - ct0;
    -(dct * c2 + ct0 * (s2 + (w - one) * (w + one)))
}

/// (C_N(α) `scale`/s, C_T(α)) for the direction whose lateral part has square `s2` and whose
/// axial part is `w`, α = atan2(s, w). The ratio C_N/s is evaluated as (C_N(α)/α)(α/s) with
/// a series for α/s near α = 0, so it is finite and smooth there; it is zero on the axis.
#[inline(always)]
fn normal_and_tangent<T, A>(model: &A, s2: T, w: T, scale: T) -> (T, T)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    A: Aerodynamics<T> + ?Sized,
{
    let zero = T::zero();
    let one = T::one();
    let w2 = w * w;
    let series = w.simd_gt(zero) & s2.simd_lt(convert::<f64, T>(SERIES_SWITCH) * w2);
    // Where s² underflows (|u| < 1e-154) the direction u/s is taken as undefined and the
    // lateral force as zero; √s² costs a third of hypot.
    let s = ModelScalar::sqrt(s2);
    let lateral = s.simd_gt(zero);
    // atan(x)/x = 1 − x²/3 + x⁴/5 − …, with x = s/w; needs no square root.
    let x2 = s2 / w.select(series, one).simd_powi(2);
    let third: T = convert(1.0 / 3.0);
    let fifth: T = convert(0.2);
    let ratio_series = (one - x2 * (third - x2 * fifth)) / w;
    let alpha_general = ModelScalar::atan2(s, w);
    let pi: T = convert(std::f64::consts::PI);
    let alpha_axis = zero.select(w.simd_ge(zero), pi);
    // On the axis α is a constant, so dual numbers never see the square root's pole.
    let alpha = (s * ratio_series)
        .select(series, alpha_general)
        .select(lateral, alpha_axis);
    let alpha2 = (s2 * ratio_series * ratio_series).select(series, alpha * alpha);
    let (cn_over_alpha, ct) = model.coefficients(alpha, alpha2);
    // Near the axis (C_N/α)(α/s) c² multiplies (u, v); elsewhere C_N c² multiplies the unit
    // direction (u/s, v/s), which stays right as α → π with C_N(π) ≠ 0.
    let s_safe = s.select(lateral, one);
    let per_speed = (cn_over_alpha * ratio_series * scale).select(
        series,
        (cn_over_alpha * alpha * scale / s_safe).select(lateral, zero),
    );
    (per_speed, ct)
}

/// The aerodynamic force per unit dynamic pressure, (−C_N c² u/s, −C_N c² v/s, −C_T c²).
#[cfg(test)]
pub(crate) fn aero_force(model: &AeroModel, u: f64, v: f64, w: f64) -> Vector3<f64> {
    let ct0 = model.ct0();
    let f = aero_force_shifted(model, ct0, u, v, w);
    Vector3::new(f.x, f.y, f.z - ct0)
}
