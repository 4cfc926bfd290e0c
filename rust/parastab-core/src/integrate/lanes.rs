//! The scalars the driver steps in lockstep, and one trial step's stages over them.
//!
//! A [`Lane`] is `f64` (one run) or a SIMD vector of f64 (several runs, one per lane). The
//! stage sums, the error norm and the finiteness test are written once over it. With `f64`
//! every operation is the one `dopri5.f` performs, in its order, so the scalar path is
//! bit for bit what a plain scalar integrator gives.

use std::fmt;
use std::ops::{Add, AddAssign, Div, Mul, Sub};

use nalgebra::{SVector, SimdPartialOrd, SimdValue};
use simba::simd::WideF64x4;

use super::tableau::{
    A21, A31, A32, A41, A42, A43, A51, A52, A53, A54, A61, A62, A63, A64, A65, A71, A73, A74, A75,
    A76, C2, C3, C4, C5, E1, E3, E4, E5, E6, E7,
};

/// The most lanes any [`Lane`] has: per-lane bookkeeping is sized by it.
pub const MAX_LANES: usize = 8;

/// A scalar of one or more f64 lanes, each an independent run.
pub trait Lane:
    nalgebra::Scalar
    + Copy
    + fmt::Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + AddAssign
{
    /// How many runs it carries, at most [`MAX_LANES`].
    const LANES: usize;
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lane `lane`'s value.
    fn extract(self, lane: usize) -> f64;
    /// Set lane `lane` to `x`.
    fn set(&mut self, lane: usize, x: f64);
    /// self^e per lane.
    fn powf(self, e: f64) -> Self;
    /// |self| per lane.
    fn abs(self) -> Self;
    /// The larger per lane.
    fn max(self, other: Self) -> Self;
    /// √self per lane.
    fn sqrt(self) -> Self;
    /// Zero where a lane is NaN.
    fn nan_to_zero(self) -> Self;
    /// Per lane, whether every component of `a` and of `b` is finite.
    fn finite<const N: usize>(a: &[Self; N], b: &[Self; N]) -> [bool; MAX_LANES];

    /// Copy the lanes of `from` where `mask` is true into `into`, component by component.
    fn blend<const N: usize>(
        mask: &[bool; MAX_LANES],
        from: &SVector<Self, N>,
        into: &mut SVector<Self, N>,
    );

    /// Lanes from an array, the first [`Lane::LANES`] entries used.
    fn from_lanes(values: &[f64; MAX_LANES]) -> Self {
        let mut x = Self::splat(0.0);
        for (lane, &v) in values.iter().take(Self::LANES).enumerate() {
            x.set(lane, v);
        }
        x
    }
}

impl Lane for f64 {
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn extract(self, _lane: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set(&mut self, _lane: usize, x: f64) {
        *self = x;
    }
    #[inline(always)]
    fn powf(self, e: f64) -> Self {
        f64::powf(self, e)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn nan_to_zero(self) -> Self {
        if self.is_nan() {
            0.0
        } else {
            self
        }
    }
    /// x · 0 is ±0 for finite x and NaN otherwise, so OR-ing the bits of the products, sign
    /// bit aside, gives 0 exactly when all are finite: an integer reduction, which
    /// vectorises.
    #[inline(always)]
    fn finite<const N: usize>(a: &[Self; N], b: &[Self; N]) -> [bool; MAX_LANES] {
        let bits = a
            .iter()
            .chain(b)
            .fold(0u64, |bits, x| bits | (x * 0.0).to_bits());
        [bits & !(1 << 63) == 0; MAX_LANES]
    }
    #[inline(always)]
    fn blend<const N: usize>(
        mask: &[bool; MAX_LANES],
        from: &SVector<Self, N>,
        into: &mut SVector<Self, N>,
    ) {
        if mask[0] {
            *into = *from;
        }
    }
}

/// Four lanes; `wide`'s powers, which differ from libm's by rounding.
impl Lane for WideF64x4 {
    const LANES: usize = 4;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        <WideF64x4 as SimdValue>::splat(x)
    }
    #[inline(always)]
    fn extract(self, lane: usize) -> f64 {
        SimdValue::extract(&self, lane)
    }
    #[inline(always)]
    fn set(&mut self, lane: usize, x: f64) {
        self.replace(lane, x);
    }
    #[inline(always)]
    fn powf(self, e: f64) -> Self {
        WideF64x4(self.0.powf(e))
    }
    #[inline(always)]
    fn from_lanes(values: &[f64; MAX_LANES]) -> Self {
        WideF64x4::from([values[0], values[1], values[2], values[3]])
    }
    #[inline(always)]
    fn abs(self) -> Self {
        WideF64x4(self.0.abs())
    }
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        self.simd_max(other)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        WideF64x4(self.0.sqrt())
    }
    #[inline(always)]
    fn nan_to_zero(self) -> Self {
        self.select(self.simd_eq(self), <WideF64x4 as SimdValue>::splat(0.0))
    }
    #[inline(always)]
    fn finite<const N: usize>(a: &[Self; N], b: &[Self; N]) -> [bool; MAX_LANES] {
        let zero = <WideF64x4 as SimdValue>::splat(0.0);
        // 0·x is NaN exactly where x is not finite.
        let mut probe = zero;
        for i in 0..N {
            probe += a[i] * zero + b[i] * zero;
        }
        let mut out = [false; MAX_LANES];
        for (lane, o) in out.iter_mut().take(4).enumerate() {
            *o = SimdValue::extract(&probe, lane).is_finite();
        }
        out
    }
    #[inline(always)]
    fn blend<const N: usize>(
        mask: &[bool; MAX_LANES],
        from: &SVector<Self, N>,
        into: &mut SVector<Self, N>,
    ) {
        let lanes: [f64; 4] = std::array::from_fn(|l| f64::from(u8::from(mask[l])));
        let mask = WideF64x4::from(lanes).simd_gt(<WideF64x4 as SimdValue>::splat(0.0));
        for i in 0..N {
            into[i] = from[i].select(mask, into[i]);
        }
    }
}

/// A first-order system y' = f(t, y) evaluated on [`Lane`]s: lane l of `t` and `y` is the
/// time and state of the run in lane l. An [`super::OdeProblem`] is the one-lane case.
pub trait LaneProblem<S: Lane, const N: usize> {
    /// Write f(t, y) into `dy`, lane by lane, overwriting every component, and return the
    /// quantity the problem lets observers see with it (the model's riser force; zero for a
    /// problem without one). After an accepted step the driver hands observers the one of
    /// f(y_new), so they need not evaluate again.
    fn rhs(&mut self, t: S, y: &SVector<S, N>, dy: &mut SVector<S, N>) -> S;

    /// Move each lane of `y`, a state after an accepted step, back onto the invariant
    /// manifold the problem keeps (see [`super::OdeProblem::project`]).
    fn project(&mut self, _t: S, _y: &mut SVector<S, N>) {}

    /// The first time after `t` that the run in `lane` must end a step on exactly
    /// ([`super::OdeProblem::next_break`]), or infinity.
    fn next_break(&self, _lane: usize, _t: f64) -> f64 {
        f64::INFINITY
    }

    /// Whether [`Self::accepted`] wants the accepted steps' interpolants.
    const WANTS_STEPS: bool = false;

    /// The interpolant of the run in `lane`'s accepted step
    /// ([`super::OdeProblem::accepted`]).
    fn accepted(&mut self, _lane: usize, _step: &super::DenseStep<N>) {}
}

/// An [`super::OdeProblem`] as a one-lane problem with nothing to observe.
pub(crate) struct Plain<P>(pub(crate) P);

impl<P: super::OdeProblem<N>, const N: usize> LaneProblem<f64, N> for Plain<&mut P> {
    #[inline(always)]
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) -> f64 {
        self.0.rhs(t, y, dy);
        0.0
    }
    #[inline(always)]
    fn project(&mut self, t: f64, y: &mut SVector<f64, N>) {
        self.0.project(t, y);
    }

    fn next_break(&self, _lane: usize, t: f64) -> f64 {
        self.0.next_break(t)
    }

    const WANTS_STEPS: bool = P::WANTS_STEPS;

    fn accepted(&mut self, _lane: usize, step: &super::DenseStep<N>) {
        self.0.accepted(step);
    }
}

/// The array of a vector's components.
#[inline(always)]
pub(crate) fn array<S: Lane, const N: usize>(v: &SVector<S, N>) -> &[S; N] {
    &v.data.0[0]
}

/// The array of a vector's components, mutably.
#[inline(always)]
pub(crate) fn array_mut<S: Lane, const N: usize>(v: &mut SVector<S, N>) -> &mut [S; N] {
    &mut v.data.0[0]
}

/// Lane `lane` of `v`.
#[inline]
pub(crate) fn lane_of<S: Lane, const N: usize>(v: &SVector<S, N>, lane: usize) -> SVector<f64, N> {
    SVector::from_fn(|i, _| v[i].extract(lane))
}

/// Set lane `lane` of `v` to `value`.
#[inline]
pub(crate) fn set_lane<S: Lane, const N: usize>(
    v: &mut SVector<S, N>,
    lane: usize,
    value: &SVector<f64, N>,
) {
    for i in 0..N {
        v[i].set(lane, value[i]);
    }
}

/// y + h Σⱼ aⱼ kⱼ, summed left to right as `dopri5.f` does.
#[inline(always)]
pub(crate) fn combine<S: Lane, const N: usize, const M: usize>(
    y: &SVector<S, N>,
    h: S,
    a: [f64; M],
    k: [&SVector<S, N>; M],
) -> SVector<S, N> {
    // On the fixed-size arrays behind the vectors, so the loops unroll and vectorise without
    // bounds checks.
    let k = k.map(array);
    let mut out = *y;
    for (i, o) in array_mut(&mut out).iter_mut().enumerate() {
        let mut sum = S::splat(0.0);
        for j in 0..M {
            sum += S::splat(a[j]) * k[j][i];
        }
        *o += h * sum;
    }
    out
}

/// The stages of one trial step, kept between steps so that nothing is allocated.
///
/// k1 = f(t, y) is the caller's (FSAL); k2..k7 are the other stages, k7 = f(t + h, y_new).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stages<S: Lane, const N: usize> {
    pub(crate) k2: SVector<S, N>,
    pub(crate) k3: SVector<S, N>,
    pub(crate) k4: SVector<S, N>,
    pub(crate) k5: SVector<S, N>,
    pub(crate) k6: SVector<S, N>,
    pub(crate) k7: SVector<S, N>,
    pub(crate) y_new: SVector<S, N>,
    /// The problem's observed quantity at y_new, from the evaluation of k7.
    pub(crate) observed: S,
}

impl<S: Lane, const N: usize> Default for Stages<S, N> {
    fn default() -> Self {
        let z = SVector::<S, N>::from_element(S::splat(0.0));
        Self {
            k2: z,
            k3: z,
            k4: z,
            k5: z,
            k6: z,
            k7: z,
            y_new: z,
            observed: S::splat(0.0),
        }
    }
}

impl<S: Lane, const N: usize> Stages<S, N> {
    /// Evaluate the six new stages of a step of size `h` from (t, y) with k1 = f(t, y).
    ///
    /// The sums run in the order of `dopri5.f`, so the results (and the step counts) match
    /// the Fortran code bit for bit.
    #[inline]
    pub(crate) fn attempt<P: LaneProblem<S, N>>(
        &mut self,
        problem: &mut P,
        t: S,
        h: S,
        y: &SVector<S, N>,
        k1: &SVector<S, N>,
    ) {
        let c = S::splat;
        let stage = combine(y, h, [A21], [k1]);
        problem.rhs(t + c(C2) * h, &stage, &mut self.k2);
        let stage = combine(y, h, [A31, A32], [k1, &self.k2]);
        problem.rhs(t + c(C3) * h, &stage, &mut self.k3);
        let stage = combine(y, h, [A41, A42, A43], [k1, &self.k2, &self.k3]);
        problem.rhs(t + c(C4) * h, &stage, &mut self.k4);
        let stage = combine(
            y,
            h,
            [A51, A52, A53, A54],
            [k1, &self.k2, &self.k3, &self.k4],
        );
        problem.rhs(t + c(C5) * h, &stage, &mut self.k5);
        let stage = combine(
            y,
            h,
            [A61, A62, A63, A64, A65],
            [k1, &self.k2, &self.k3, &self.k4, &self.k5],
        );
        let t_new = t + h;
        problem.rhs(t_new, &stage, &mut self.k6);
        self.y_new = combine(
            y,
            h,
            [A71, A73, A74, A75, A76],
            [k1, &self.k3, &self.k4, &self.k5, &self.k6],
        );
        self.observed = problem.rhs(t_new, &self.y_new, &mut self.k7);
    }

    /// Hairer's RMS error norm of the embedded estimate (Hairer I, Eq. II.4.11), per lane.
    #[inline]
    pub(crate) fn error_norm(
        &self,
        h: S,
        y: &SVector<S, N>,
        k1: &SVector<S, N>,
        rtol: f64,
        atol: &SVector<f64, N>,
    ) -> S {
        let (k1, k3, k4, k5, k6, k7) = (
            array(k1),
            array(&self.k3),
            array(&self.k4),
            array(&self.k5),
            array(&self.k6),
            array(&self.k7),
        );
        let (y, y_new) = (array(y), array(&self.y_new));
        let c = S::splat;
        // The ratios first, in a loop that vectorises; then their sum in order, as the
        // Fortran adds them. (x/sc)² with 0/0 taken as 0: a component with zero tolerance
        // that is exactly zero and stays so must not poison the norm.
        let mut ratios = [c(0.0); N];
        for (i, r) in ratios.iter_mut().enumerate() {
            let e = (c(E1) * k1[i]
                + c(E3) * k3[i]
                + c(E4) * k4[i]
                + c(E5) * k5[i]
                + c(E6) * k6[i]
                + c(E7) * k7[i])
                * h;
            let sc = c(atol[i]) + c(rtol) * y[i].abs().max(y_new[i].abs());
            let q = e / sc;
            *r = (q * q).nan_to_zero();
        }
        let mut sum = c(0.0);
        for r in ratios {
            sum += r;
        }
        (sum / c(N as f64)).sqrt()
    }

    /// Per lane, whether y_new and k7 are finite.
    #[inline]
    pub(crate) fn finite(&self) -> [bool; MAX_LANES] {
        S::finite(array(&self.y_new), array(&self.k7))
    }
}
