//! The equivalent time lag (Ericsson and Reding; docs/theory.md §5.2): each body's
//! aerodynamic coefficients at the angle of attack of its lagged crossflow ξ, which follows
//! the crossflow χ = (u, v)/c through τ ξ' = χ − ξ.
//!
//! A part of the model like the air: [`QuasiSteady`] is Wolf's aerodynamics, at no cost;
//! [`FirstOrder`] reads each body's two lag states and writes their derivatives.

use nalgebra::{RealField, SimdBool, Vector3};

use super::aerodynamics::{aero_force_with, crossflow, lagged_force_with, Aerodynamics};
use super::constants::constants;
use super::ModelScalar;
use crate::params::Lag;

constants! {
    /// The lags' constants.
    pub(crate) struct LagConstants {
        /// 1/τ1, or 0 where the parachute has no lag (its lag states then stay put).
        inv_tau1,
        /// 1/τ3, as `inv_tau1`.
        inv_tau3,
        /// 1 where the parachute is lagged (τ1 > 0), 0 where it is quasi-steady.
        lagged1,
        /// 1 where the payload is lagged, as `lagged1`.
        lagged3,
    }
}

impl LagConstants<f64> {
    pub(crate) fn new(lag: &Lag) -> Self {
        let inv = |tau: f64| if tau > 0.0 { 1.0 / tau } else { 0.0 };
        let flag = |tau: f64| if tau > 0.0 { 1.0 } else { 0.0 };
        Self {
            inv_tau1: inv(lag.tau1),
            inv_tau3: inv(lag.tau3),
            lagged1: flag(lag.tau1),
            lagged3: flag(lag.tau3),
        }
    }
}

/// How a model's aerodynamics see the flow. Bodies are numbered 0 (parachute) and 1
/// (payload); `rel` is a body's velocity relative to the air at its centre of pressure, in
/// its own axes.
pub(crate) trait Lagging<T> {
    /// Body `j`'s force per unit dynamic pressure, shifted by `ct0`
    /// ([`super::aerodynamics`]).
    fn force<A: Aerodynamics<T> + ?Sized>(
        &self,
        j: usize,
        aero: &A,
        ct0: T,
        rel: &Vector3<T>,
        y: &[T],
    ) -> Vector3<T>;

    /// The derivatives of the lag states, written into `d`.
    fn rates(&self, rel: [&Vector3<T>; 2], y: &[T], d: &mut [T]);
}

/// Quasi-steady aerodynamics: the coefficients at the current angle of attack.
pub(crate) struct QuasiSteady;

impl<T> Lagging<T> for QuasiSteady
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    #[inline(always)]
    fn force<A: Aerodynamics<T> + ?Sized>(
        &self,
        _j: usize,
        aero: &A,
        ct0: T,
        rel: &Vector3<T>,
        _y: &[T],
    ) -> Vector3<T> {
        aero_force_with(aero, ct0, rel.x, rel.y, rel.z)
    }

    #[inline(always)]
    fn rates(&self, _rel: [&Vector3<T>; 2], _y: &[T], _d: &mut [T]) {}
}

/// First-order lags: body j's lagged crossflow ξ is the two states from `start[j]`.
pub(crate) struct FirstOrder<'k, T> {
    pub(crate) k: &'k LagConstants<T>,
    pub(crate) start: [usize; 2],
}

impl<T> Lagging<T> for FirstOrder<'_, T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    #[inline(always)]
    fn force<A: Aerodynamics<T> + ?Sized>(
        &self,
        j: usize,
        aero: &A,
        ct0: T,
        rel: &Vector3<T>,
        y: &[T],
    ) -> Vector3<T> {
        let flag = if j == 0 {
            self.k.lagged1
        } else {
            self.k.lagged3
        };
        let lagged = flag.simd_gt(T::zero());
        let steady = || aero_force_with(aero, ct0, rel.x, rel.y, rel.z);
        if lagged.none() {
            // τ = 0 in every lane: the quasi-steady path, bit for bit.
            return steady();
        }
        let s = self.start[j];
        let f = lagged_force_with(aero, ct0, rel.x, rel.y, rel.z, [y[s], y[s + 1]]);
        if lagged.all() {
            return f;
        }
        let q = steady();
        Vector3::new(
            f.x.select(lagged, q.x),
            f.y.select(lagged, q.y),
            f.z.select(lagged, q.z),
        )
    }

    #[inline(always)]
    fn rates(&self, rel: [&Vector3<T>; 2], y: &[T], d: &mut [T]) {
        for (j, inv_tau) in [self.k.inv_tau1, self.k.inv_tau3].into_iter().enumerate() {
            let chi = crossflow(rel[j].x, rel[j].y, rel[j].z);
            let s = self.start[j];
            d[s] = (chi[0] - y[s]) * inv_tau;
            d[s + 1] = (chi[1] - y[s + 1]) * inv_tau;
        }
    }
}
