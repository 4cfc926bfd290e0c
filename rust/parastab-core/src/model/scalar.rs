//! The scalars the model runs on: f64, dual numbers, SIMD lanes.

use nalgebra::{RealField, SimdComplexField, SimdRealField};
use num_dual::Dual64;
use simba::simd::WideF64x4;

/// The scalar types the model runs on: real lanes with a joint sine and cosine.
///
/// f64 uses libm's `sincos`, which shares one argument reduction and costs half of
/// `sin` and `cos` apart (the Euler angles make it the largest cost of [`super::rhs`]), and
/// libm's `atan2`, about twice as fast as the system library's here.
pub trait ModelScalar: SimdRealField + Copy + super::turbulence::TurbulenceScalar
where
    Self::Element: RealField + Copy,
{
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x), in [−π, π].
    fn atan2(self, x: Self) -> Self;
    /// √self.
    #[inline]
    fn sqrt(self) -> Self {
        self.simd_sqrt()
    }
    /// The natural logarithm (of a positive value).
    fn ln(self) -> Self;
    /// self^p, for self > 0.
    fn powf(self, p: f64) -> Self;
    /// (ln a, ln b): the wind at the two bodies, a hook for a scalar that computes both
    /// at once (each scalar here computes them one by one: `wide`'s f64x2 was slower than
    /// the system library's two).
    #[inline]
    fn ln2(a: Self, b: Self) -> (Self, Self) {
        (a.ln(), b.ln())
    }
    /// (a^p, b^p), as [`ModelScalar::ln2`].
    #[inline]
    fn powf2(a: Self, b: Self, p: f64) -> (Self, Self) {
        (a.powf(p), b.powf(p))
    }
    /// For each lane, `f` of its value (the real part of a dual number), as constants of the
    /// scalar (no derivative): a table's look-up of the interval that holds the value, which
    /// differs from lane to lane.
    fn gather<const M: usize>(self, f: impl Fn(f64) -> [f64; M]) -> [Self; M];
}

impl ModelScalar for f64 {
    #[inline]
    fn sin_cos(self) -> (f64, f64) {
        libm::sincos(self)
    }
    #[inline]
    fn atan2(self, x: f64) -> f64 {
        libm::atan2(self, x)
    }
    /// The system library's: faster than libm's here (the wind profiles' cost).
    #[inline]
    fn ln(self) -> f64 {
        f64::ln(self)
    }
    /// exp(p ln x) by the system library: cheaper than its pow, to the last bits.
    #[inline]
    fn powf(self, p: f64) -> f64 {
        (p * f64::ln(self)).exp()
    }
    #[inline]
    fn gather<const M: usize>(self, f: impl Fn(f64) -> [f64; M]) -> [f64; M] {
        f(self)
    }
}

/// Dual numbers: simba's sine and cosine, and atan2 differentiated directly.
impl ModelScalar for Dual64 {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        SimdComplexField::simd_sin_cos(self)
    }
    /// d atan2(y, x) = (x dy − y dx)/(x² + y²). num-dual differentiates atan(y/x) instead,
    /// which is NaN at x = 0 (α = 90°, w = 0) where atan2 is smooth; like atan2's own
    /// derivative this is undefined only at the origin.
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let (y, x) = (self, x);
        let r2 = x.re * x.re + y.re * y.re;
        Dual64::new(y.re.atan2(x.re), (x.re * y.eps - y.re * x.eps) / r2)
    }
    /// d√x = dx/(2√x). num-dual forms 1/x, which overflows for a subnormal x (s² near the
    /// axis, |u|, |v| < 1e-154), so the derivative came out infinite or NaN there.
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual64::new(r, self.eps / (2.0 * r))
    }
    /// d ln x = dx/x.
    #[inline]
    fn ln(self) -> Self {
        Dual64::new(ModelScalar::ln(self.re), self.eps / self.re)
    }
    /// d x^p = p x^(p−1) dx, written p x^p/x so that p = 0 gives 0 (x > 0).
    #[inline]
    fn powf(self, p: f64) -> Self {
        let v = ModelScalar::powf(self.re, p);
        Dual64::new(v, p * v / self.re * self.eps)
    }
    #[inline]
    fn gather<const M: usize>(self, f: impl Fn(f64) -> [f64; M]) -> [Self; M] {
        f(self.re).map(Dual64::from)
    }
}

/// Lanes use `wide`'s vectorised sine, cosine and atan2 (simba's atan2 goes lane by lane
/// through the system library).
impl ModelScalar for WideF64x4 {
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.0.sin_cos();
        (Self(s), Self(c))
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        Self(self.0.atan2(x.0))
    }
    #[inline]
    fn ln(self) -> Self {
        Self(self.0.ln())
    }
    #[inline]
    fn powf(self, p: f64) -> Self {
        Self(self.0.powf(p))
    }
    /// Lane by lane: each lane's interval is its own.
    #[inline]
    fn gather<const M: usize>(self, f: impl Fn(f64) -> [f64; M]) -> [Self; M] {
        let lanes = self.0.to_array().map(f);
        std::array::from_fn(|m| Self(wide::f64x4::from(lanes.map(|l| l[m]))))
    }
}
