//! The two bodies' dynamics: each body's loads and accelerations (Eqs. 12a–i, 4c), affine
//! in the riser force, and the accelerations of its riser hinge.
//!
//! The riser force is f = f0 + φ, with f0 the steady tension; every acceleration is
//! returned as its value at φ = 0 (suffix `_0`) and per unit φ (suffix `_f`), so that a
//! riser can close the system with its own law for φ (the rigid riser: its constraint).
//! Forces are grouped into terms that vanish in steady descent (axial loads shifted by
//! C_T(0), gravity and riser as B33 − 1, BR3 − 1, BS3 − 1), so the reference state gives
//! exactly zero (docs/theory.md §1.10).

use nalgebra::{Matrix3, RealField, SimdRealField, Vector3};

use super::constants::constants;
use super::ModelScalar;
use crate::params::System;

constants! {
    /// The parachute's constants (body 1).
    pub(crate) struct ParachuteConstants {
        /// r1: CG to riser hinge along z1.
        r1,
        /// 1/(k1 r1): its mass with the apparent mass, inverted.
        inv_mass,
        /// 1/(i1 r1²).
        inv_inertia,
        /// r1g CT0: its weight.
        weight,
        /// C_T1(0).
        ct0,
    }
}

constants! {
    /// The payload's constants (body 3).
    pub(crate) struct PayloadConstants {
        /// r3: CG to riser hinge along −z3.
        r3,
        /// r4: CG to centre of pressure along z3.
        r4,
        /// rA = A3/A1: its aerodynamic loads in units of the parachute's.
        area,
        /// 1/(k3 r3 rA).
        inv_mass,
        /// 1/(i3 r3³ rA).
        inv_inertia,
        /// r3g CT0: its weight.
        weight,
        /// C_T3(0).
        ct0,
        /// ε = (r1g + r3g) CT0 − (C_T1(0) + rA C_T3(0)): zero for a valid system.
        imbalance,
    }
}

impl ParachuteConstants<f64> {
    pub(crate) fn new(system: &System) -> Self {
        let d = &system.params;
        Self {
            r1: d.r1,
            // Reciprocals: multiplications are cheaper than divisions.
            inv_mass: 1.0 / (d.k1 * d.r1),
            inv_inertia: 1.0 / (d.i1 * d.r1 * d.r1),
            weight: d.r1g * d.ct0,
            ct0: system.parachute.ct0(),
        }
    }
}

impl PayloadConstants<f64> {
    pub(crate) fn new(system: &System) -> Self {
        let d = &system.params;
        let ct0 = system.payload.ct0();
        Self {
            r3: d.r3,
            r4: d.r4,
            area: d.r_a,
            inv_mass: 1.0 / (d.k3 * d.r3 * d.r_a),
            inv_inertia: 1.0 / (d.i3 * d.r3.powi(3) * d.r_a),
            weight: d.r3g * d.ct0,
            ct0,
            imbalance: (d.r1g + d.r3g) * d.ct0 - (system.parachute.ct0() + d.r_a * ct0),
        }
    }
}

/// One body's kinematic state: its body-axis velocity (u, v, w) and rates (p, q).
#[derive(Clone, Copy)]
pub(crate) struct BodyState<T: SimdRealField> {
    pub(crate) velocity: Vector3<T>,
    pub(crate) p: T,
    pub(crate) q: T,
}

impl<T: SimdRealField + Copy> BodyState<T> {
    /// The body's velocity from state `v` and its rates from state `r` of `y`.
    #[inline(always)]
    pub(crate) fn read(y: &[T], v: usize, r: usize) -> Self {
        Self {
            velocity: Vector3::new(y[v], y[v + 1], y[v + 2]),
            p: y[r],
            q: y[r + 1],
        }
    }
}

/// One body's accelerations, affine in φ = f − f0, in its own axes.
pub(crate) struct Motion<T: SimdRealField> {
    /// (u', v', w') at φ = 0 and per unit φ.
    pub(crate) acc_0: Vector3<T>,
    pub(crate) acc_f: Vector3<T>,
    /// (p', q') at φ = 0 and per unit φ.
    pub(crate) rates_0: (T, T),
    pub(crate) rates_f: (T, T),
    /// The hinge's acceleration at φ = 0 and per unit φ: d/dt of the hinge velocity
    /// (u ± r q, v ∓ r p, w), the terms of the differentiated riser constraint
    /// (docs/theory.md §1.8).
    pub(crate) hinge_0: Vector3<T>,
    pub(crate) hinge_f: Vector3<T>,
}

impl<T: SimdRealField + Copy> Motion<T> {
    /// d/dt of (u, v, w) and of (p, q) at `phi`.
    #[inline(always)]
    pub(crate) fn at(&self, phi: T) -> (Vector3<T>, (T, T)) {
        (
            self.acc_0 + self.acc_f * phi,
            (
                self.rates_0.0 + self.rates_f.0 * phi,
                self.rates_0.1 + self.rates_f.1 * phi,
            ),
        )
    }
}

/// ω × a for ω = (p, q, 0): no roll about the symmetry axis.
#[inline]
fn omega_cross<T: SimdRealField + Copy>(p: T, q: T, a: &Vector3<T>) -> Vector3<T> {
    Vector3::new(q * a.z, -p * a.z, p * a.y - q * a.x)
}

/// The parachute's motion (Eqs. 12a, 12b, 4c for translation, 12c, 12d for rotation), given
/// its frame `b1`, the riser direction in its axes `br` (Eq. 5), its aerodynamic force per
/// unit dynamic pressure `fa1` (shifted by C_T1(0), [`super::aerodynamics`]), and the steady
/// tension `f0`.
#[inline(always)]
pub(crate) fn parachute<T>(
    k: &ParachuteConstants<T>,
    fa1: Vector3<T>,
    b1: &Matrix3<T>,
    br: &Vector3<T>,
    body: &BodyState<T>,
    f0: T,
) -> Motion<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let (r1, inv_m1, inv_j1, w1g, one) = (k.r1, k.inv_mass, k.inv_inertia, k.weight, T::one());
    let (u1, v1, w1) = (body.velocity.x, body.velocity.y, body.velocity.z);
    let (p1, q1) = (body.p, body.q);
    // Eq. 12a (u1'), Eq. 12b (v1'), Eq. 4c (w1'), each over k1 r1, with f = f0 + φ.
    let load1 = Vector3::new(
        fa1.x + w1g * b1[(2, 0)] + f0 * br.x,
        fa1.y + w1g * b1[(2, 1)] + f0 * br.y,
        fa1.z + w1g * (b1[(2, 2)] - one) + f0 * (br.z - one),
    );
    let acc_0 = load1 * inv_m1 + Vector3::new(-q1 * w1, p1 * w1, q1 * u1 - p1 * v1);
    let acc_f = br * inv_m1;
    // Eq. 12c (p1') and Eq. 12d (q1'), over i1 r1².
    let rates_0 = (-f0 * br.y * inv_j1, f0 * br.x * inv_j1);
    let rates_f = (-br.y * inv_j1, br.x * inv_j1);
    let a1 = Vector3::new(u1 + r1 * q1, v1 - r1 * p1, w1);
    let zero = T::zero();
    let hinge_0 =
        acc_0 + Vector3::new(r1 * rates_0.1, -r1 * rates_0.0, zero) + omega_cross(p1, q1, &a1);
    let hinge_f = acc_f + Vector3::new(r1 * rates_f.1, -r1 * rates_f.0, zero);
    Motion {
        acc_0,
        acc_f,
        rates_0,
        rates_f,
        hinge_0,
        hinge_f,
    }
}

/// The payload's motion (Eqs. 12e–g for translation, 12h, 12i for rotation; 12f and 12g
/// corrected, docs/theory.md §3.3, §3.4), given its frame `b3`, the riser direction in its
/// axes `bs` (Eq. 7), its aerodynamic force per unit dynamic pressure `fa3` at its centre
/// of pressure (shifted by C_T3(0), in units of its own area), and the steady tension `f0`.
#[inline(always)]
pub(crate) fn payload<T>(
    k: &PayloadConstants<T>,
    fa3: Vector3<T>,
    b3: &Matrix3<T>,
    bs: &Vector3<T>,
    body: &BodyState<T>,
    f0: T,
) -> Motion<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    let (r3, r4, inv_m3, inv_j3, w3g) = (k.r3, k.r4, k.inv_mass, k.inv_inertia, k.weight);
    let (u3, v3, w3) = (body.velocity.x, body.velocity.y, body.velocity.z);
    let (p3, q3, one) = (body.p, body.q, T::one());
    let fa3 = fa3 * k.area;
    // Eq. 12e (u3'), Eq. 12f (v3'), Eq. 12g (w3'), over k3 r3 rA.
    let load3 = Vector3::new(
        fa3.x + w3g * b3[(2, 0)] - f0 * bs.x,
        fa3.y + w3g * b3[(2, 1)] - f0 * bs.y,
        fa3.z + w3g * (b3[(2, 2)] - one) - f0 * (bs.z - one) + k.imbalance,
    );
    let acc_0 = load3 * inv_m3 + Vector3::new(-q3 * w3, p3 * w3, q3 * u3 - p3 * v3);
    let acc_f = -bs * inv_m3;
    // Eq. 12h (p3') and Eq. 12i (q3'), over i3 r3³ rA.
    let rates_0 = (
        (-r3 * f0 * bs.y - r4 * fa3.y) * inv_j3,
        (r3 * f0 * bs.x + r4 * fa3.x) * inv_j3,
    );
    let rates_f = (-r3 * bs.y * inv_j3, r3 * bs.x * inv_j3);
    let a3 = Vector3::new(u3 - r3 * q3, v3 + r3 * p3, w3);
    let zero = T::zero();
    let hinge_0 =
        acc_0 + Vector3::new(-r3 * rates_0.1, r3 * rates_0.0, zero) + omega_cross(p3, q3, &a3);
    let hinge_f = acc_f + Vector3::new(-r3 * rates_f.1, r3 * rates_f.0, zero);
    Motion {
        acc_0,
        acc_f,
        rates_0,
        rates_f,
        hinge_0,
        hinge_f,
    }
}
