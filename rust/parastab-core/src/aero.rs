//! Aerodynamic coefficient models C_N(α), C_T(α) (model.md §3; Eqs. 15–17, 28, 36).
//!
//! α is the total angle of attack in radians, in [0, π]. The models mirror
//! `parastab.aero` in Python: the same validation and the same interpolation.

use std::f64::consts::PI;

use nalgebra::{convert, RealField, SimdRealField, SimdValue};

use crate::error::{finite, range_error, ParamError};

/// A table whose last angle is this close to π ends at π, where symmetry fixes the ends.
pub const REACHES_PI_TOLERANCE: f64 = 1e-12;

/// A natural or clamped cubic spline through tabulated points.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    x: Vec<f64>,
    y: Vec<f64>,
    /// Second derivatives at the nodes.
    m: Vec<f64>,
}

/// An end condition of a [`CubicSpline`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EndCondition {
    /// The first derivative takes this value.
    Slope(f64),
    /// The second derivative takes this value (0 is the natural spline).
    Curvature(f64),
}

impl CubicSpline {
    /// The interpolating cubic spline with the given end conditions.
    ///
    /// `x` must increase strictly and have at least 3 nodes; callers validate that.
    /// Solves the tridiagonal system for the nodal second derivatives (Thomas algorithm).
    pub fn new(x: &[f64], y: &[f64], start: EndCondition, end: EndCondition) -> Self {
        let n = x.len();
        let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
        let slope: Vec<f64> = (0..n - 1).map(|i| (y[i + 1] - y[i]) / h[i]).collect();
        // Row i: sub[i] m[i-1] + diag[i] m[i] + sup[i] m[i+1] = rhs[i].
        let mut sub = vec![0.0; n];
        let mut diag = vec![0.0; n];
        let mut sup = vec![0.0; n];
        let mut rhs = vec![0.0; n];
        match start {
            EndCondition::Curvature(c) => {
                diag[0] = 1.0;
                rhs[0] = c;
            }
            EndCondition::Slope(d) => {
                diag[0] = 2.0 * h[0];
                sup[0] = h[0];
                rhs[0] = 6.0 * (slope[0] - d);
            }
        }
        for i in 1..n - 1 {
            sub[i] = h[i - 1];
            diag[i] = 2.0 * (h[i - 1] + h[i]);
            sup[i] = h[i];
            rhs[i] = 6.0 * (slope[i] - slope[i - 1]);
        }
        match end {
            EndCondition::Curvature(c) => {
                diag[n - 1] = 1.0;
                rhs[n - 1] = c;
            }
            EndCondition::Slope(d) => {
                sub[n - 1] = h[n - 2];
                diag[n - 1] = 2.0 * h[n - 2];
                rhs[n - 1] = 6.0 * (d - slope[n - 2]);
            }
        }
        for i in 1..n {
            let w = sub[i] / diag[i - 1];
            diag[i] -= w * sup[i - 1];
            rhs[i] -= w * rhs[i - 1];
        }
        let mut m = vec![0.0; n];
        m[n - 1] = rhs[n - 1] / diag[n - 1];
        for i in (0..n - 1).rev() {
            m[i] = (rhs[i] - sup[i] * m[i + 1]) / diag[i];
        }
        Self {
            x: x.to_vec(),
            y: y.to_vec(),
            m,
        }
    }

    /// Index of the interval holding `t`, and `t` measured from its left node.
    fn locate(&self, t: f64) -> (usize, f64) {
        let i = self
            .x
            .partition_point(|&xi| xi <= t)
            .clamp(1, self.x.len() - 1)
            - 1;
        (i, t - self.x[i])
    }

    /// Coefficients (b, c, d) of y_i + b τ + c τ² + d τ³ on interval `i`.
    fn coefficients(&self, i: usize) -> (f64, f64, f64) {
        let h = self.x[i + 1] - self.x[i];
        let b = (self.y[i + 1] - self.y[i]) / h - h * (2.0 * self.m[i] + self.m[i + 1]) / 6.0;
        (b, 0.5 * self.m[i], (self.m[i + 1] - self.m[i]) / (6.0 * h))
    }

    /// The interval of `t` for any real scalar, by its value; `None` past the last node.
    fn interval<E: RealField + Copy>(&self, t: E) -> Option<usize> {
        let n = self.x.len();
        if t >= convert::<f64, E>(self.x[n - 1]) {
            return None;
        }
        let i = self.x.partition_point(|&xi| convert::<f64, E>(xi) <= t);
        Some(i.clamp(1, n - 1) - 1)
    }

    /// The value at `t`, given `t2` = t², for any real scalar (f64 or dual numbers).
    ///
    /// On the first interval the terms are written in t and t² so that a spline with
    /// zero slope at 0 (C_T) stays smooth in t² there.
    pub fn value_generic<E: RealField + Copy>(&self, t: E, t2: E) -> E {
        let Some(i) = self.interval(t) else {
            return convert(self.y[self.y.len() - 1]);
        };
        let (b, c, d) = self.coefficients(i);
        let tau = t - convert(self.x[i]);
        let tau2 = if i == 0 { t2 } else { tau * tau };
        convert::<f64, E>(self.y[i])
            + tau * convert(b)
            + tau2 * (convert::<f64, E>(c) + tau * convert(d))
    }

    /// value(t)/t for a spline through the origin with zero curvature there (C_N),
    /// given t2 = t²: b + d t² on the first interval, with no division.
    pub fn value_over_t_generic<E: RealField + Copy>(&self, t: E, t2: E) -> E {
        match self.interval(t) {
            Some(0) => {
                let (b, _, d) = self.coefficients(0);
                convert::<f64, E>(b) + t2 * convert(d)
            }
            _ => self.value_generic(t, t2) / t,
        }
    }

    /// The first interval i (from node i to i + 1) on which the spline's coefficients, or a
    /// bound on its size, |y_i| + |b| h + |c| h² + |d| h³, are not finite: knots too close
    /// for the values (a slope (y_{i+1} − y_i)/h that overflows) or values too large.
    fn first_non_finite_interval(&self) -> Option<usize> {
        (0..self.x.len() - 1).find(|&i| {
            let h = self.x[i + 1] - self.x[i];
            let (b, c, d) = self.coefficients(i);
            let size = self.y[i].abs() + b.abs() * h + c.abs() * h * h + d.abs() * h * h * h;
            ![b, c, d, size, self.m[i], self.m[i + 1]]
                .iter()
                .all(|x| x.is_finite())
        })
    }

    /// The spline's value; past the last node the end value is held.
    pub fn value(&self, t: f64) -> f64 {
        if t >= self.x[self.x.len() - 1] {
            return self.y[self.y.len() - 1];
        }
        let (i, tau) = self.locate(t);
        let (b, c, d) = self.coefficients(i);
        self.y[i] + tau * (b + tau * (c + tau * d))
    }

    /// The spline's first derivative at the first node.
    pub fn start_slope(&self) -> f64 {
        self.coefficients(0).0
    }

    /// value(t)/t for a spline through the origin with zero curvature there.
    pub fn value_over_t(&self, t: f64) -> f64 {
        self.value_over_t_generic(t, t * t)
    }
}

/// A model of the normal-force and tangent-force coefficients.
#[derive(Debug, Clone, PartialEq)]
pub enum AeroModel {
    /// C_N = cn_alpha·α, C_T = ct (Eq. 28).
    Linear {
        /// dC_N/dα per radian.
        cn_alpha: f64,
        /// The constant tangent-force coefficient.
        ct: f64,
    },
    /// C_N = a1 α + a3 α³ + …, C_T = b0 + b2 α² + … (Eq. 36 is one).
    Polynomial {
        /// (a1, a3, …).
        cn: Vec<f64>,
        /// (b0, b2, …).
        ct: Vec<f64>,
    },
    /// Cubic splines through tabulated values, with the symmetry end conditions.
    Table {
        /// The nodes, radians, from 0, strictly increasing, at most π.
        alpha: Vec<f64>,
        /// C_N(α); odd about 0 (and π), so C_N'' = 0 at those ends.
        cn: CubicSpline,
        /// C_T(α); even about 0 (and π), so C_T' = 0 at those ends.
        ct: CubicSpline,
    },
}

fn coefficients(name: &str, values: &[f64]) -> Result<Vec<f64>, ParamError> {
    if values.is_empty() {
        return Err(ParamError::Inconsistent(format!(
            "{name} must be a non-empty sequence of coefficients"
        )));
    }
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| finite(&format!("{name}[{i}]"), v))
        .collect()
}

impl AeroModel {
    /// A validated linear model.
    ///
    /// C_N = cn_alpha·α must stay finite up to α = π, so |cn_alpha| ≤ f64::MAX/π.
    pub fn linear(cn_alpha: f64, ct: f64) -> Result<Self, ParamError> {
        let cn_alpha = finite("cn_alpha", cn_alpha)?;
        if !(cn_alpha * PI).is_finite() {
            return Err(range_error(
                "cn_alpha",
                cn_alpha,
                "at most f64::MAX/pi in size, so that C_N(pi) is finite",
            ));
        }
        Ok(Self::Linear {
            cn_alpha,
            ct: finite("ct", ct)?,
        })
    }

    /// A validated odd/even power series: finite coefficients whose series stays finite
    /// for α in [0, π] (Σ |a_k| π^(2k+1) and Σ |b_k| π^(2k) are finite).
    pub fn polynomial(cn: &[f64], ct: &[f64]) -> Result<Self, ParamError> {
        let cn = coefficients("cn", cn)?;
        let ct = coefficients("ct", ct)?;
        for (name, c, first_power) in [("cn", &cn, 1), ("ct", &ct, 0)] {
            let mut bound = 0.0;
            for (k, a) in c.iter().enumerate() {
                bound += a.abs() * PI.powi(first_power + 2 * k as i32);
                if !bound.is_finite() {
                    return Err(range_error(
                        &format!("{name}[{k}]"),
                        *a,
                        &format!("small enough that the {name} series is finite up to alpha = pi"),
                    ));
                }
            }
        }
        Ok(Self::Polynomial { cn, ct })
    }

    /// A validated table: at least 3 nodes from α = 0, strictly increasing, at most π,
    /// with C_N(0) = 0.
    pub fn table(alpha: &[f64], cn: &[f64], ct: &[f64]) -> Result<Self, ParamError> {
        let alpha = coefficients("alpha", alpha)?;
        let cn = coefficients("cn", cn)?;
        let ct = coefficients("ct", ct)?;
        let n = alpha.len();
        if n < 3 {
            return Err(ParamError::Inconsistent(format!(
                "alpha has {n} nodes; a Table needs at least 3"
            )));
        }
        if cn.len() != n || ct.len() != n {
            return Err(ParamError::Inconsistent(format!(
                "alpha, cn and ct must have the same length, got {n}, {} and {}",
                cn.len(),
                ct.len()
            )));
        }
        if alpha[0] != 0.0 {
            return Err(range_error(
                "alpha[0]",
                alpha[0],
                "0: the table must start at 0",
            ));
        }
        for i in 1..n {
            if alpha[i] <= alpha[i - 1] {
                return Err(range_error(
                    &format!("alpha[{i}]"),
                    alpha[i],
                    &format!(
                        "> alpha[{}] = {}: angles must increase strictly",
                        i - 1,
                        alpha[i - 1]
                    ),
                ));
            }
        }
        if alpha[n - 1] > PI {
            return Err(range_error(
                &format!("alpha[{}]", n - 1),
                alpha[n - 1],
                "in [0, pi] radians",
            ));
        }
        if cn[0] != 0.0 {
            return Err(range_error(
                "cn[0]",
                cn[0],
                "0: an axisymmetric body has no normal force at zero incidence",
            ));
        }
        // Within rounding of π, as degrees converted to radians give it.
        let reaches_pi = alpha[n - 1] >= PI - REACHES_PI_TOLERANCE;
        let end_cn = EndCondition::Curvature(0.0);
        let end_ct = if reaches_pi {
            EndCondition::Slope(0.0)
        } else {
            EndCondition::Curvature(0.0)
        };
        let cn_spline = CubicSpline::new(&alpha, &cn, EndCondition::Curvature(0.0), end_cn);
        let ct_spline = CubicSpline::new(&alpha, &ct, EndCondition::Slope(0.0), end_ct);
        // Knots so close that a slope overflows (alpha = [0, 1e-300, 1]) or values so large
        // that the spline does: its slope at 0, C_N'(0), would be NaN or infinite.
        for (name, spline) in [("cn", &cn_spline), ("ct", &ct_spline)] {
            if let Some(i) = spline.first_non_finite_interval() {
                return Err(range_error(
                    &format!("alpha[{}]", i + 1),
                    alpha[i + 1],
                    &format!(
                        "far enough from alpha[{i}] = {:?} for the {name} values there \
                         ({:?}, {:?}): the spline through them has a non-finite slope or \
                         size on that interval",
                        alpha[i],
                        spline.y[i],
                        spline.y[i + 1]
                    ),
                ));
            }
        }
        Ok(Self::Table {
            cn: cn_spline,
            ct: ct_spline,
            alpha,
        })
    }

    /// C_N(α).
    pub fn cn(&self, alpha: f64) -> f64 {
        match self {
            Self::Table { cn, .. } => cn.value(alpha),
            _ => alpha * self.cn_over_alpha(alpha),
        }
    }

    /// C_N(α)/α, exact and finite at α = 0.
    pub fn cn_over_alpha(&self, alpha: f64) -> f64 {
        match self {
            Self::Linear { cn_alpha, .. } => *cn_alpha,
            Self::Polynomial { cn, .. } => horner(cn, alpha * alpha),
            Self::Table { cn, .. } => cn.value_over_t(alpha),
        }
    }

    /// C_T(α).
    pub fn ct(&self, alpha: f64) -> f64 {
        match self {
            Self::Linear { ct, .. } => *ct,
            Self::Polynomial { ct, .. } => horner(ct, alpha * alpha),
            Self::Table { ct, .. } => ct.value(alpha),
        }
    }

    /// C_N(α)/α for any scalar, given α and α² (the series in α² stays exact for duals).
    pub fn cn_over_alpha_generic<T>(&self, alpha: T, alpha2: T) -> T
    where
        T: SimdRealField + Copy,
        T::Element: RealField + Copy,
    {
        match self {
            Self::Linear { cn_alpha, .. } => convert(*cn_alpha),
            Self::Polynomial { cn, .. } => horner_generic(cn, alpha2),
            Self::Table { cn, .. } => {
                per_lane(alpha, alpha2, |a, a2| cn.value_over_t_generic(a, a2))
            }
        }
    }

    /// C_T(α) for any scalar, given α and α².
    pub fn ct_generic<T>(&self, alpha: T, alpha2: T) -> T
    where
        T: SimdRealField + Copy,
        T::Element: RealField + Copy,
    {
        match self {
            Self::Linear { ct, .. } => convert(*ct),
            Self::Polynomial { ct, .. } => horner_generic(ct, alpha2),
            Self::Table { ct, .. } => per_lane(alpha, alpha2, |a, a2| ct.value_generic(a, a2)),
        }
    }

    /// dC_N/dα at α = 0, the slope in the linear analysis.
    pub fn cn_alpha0(&self) -> f64 {
        match self {
            Self::Linear { cn_alpha, .. } => *cn_alpha,
            Self::Polynomial { cn, .. } => cn[0],
            Self::Table { cn, .. } => cn.start_slope(),
        }
    }

    /// C_T at α = 0, the value in the linear analysis and the equilibrium.
    pub fn ct0(&self) -> f64 {
        self.ct(0.0)
    }
}

/// c0 + c1 x + c2 x² + … by Horner's rule, for any scalar.
fn horner_generic<T: SimdRealField + Copy>(c: &[f64], x: T) -> T {
    c.iter()
        .rev()
        .fold(T::zero(), |acc, &ci| acc * x + convert(ci))
}

/// Apply a scalar function lane by lane: tables look up an interval per lane.
fn per_lane<T, F>(a: T, a2: T, f: F) -> T
where
    T: SimdValue + Copy,
    F: Fn(T::Element, T::Element) -> T::Element,
{
    let mut out = a;
    for i in 0..T::LANES {
        out.replace(i, f(a.extract(i), a2.extract(i)));
    }
    out
}

/// c0 + c1 x + c2 x² + … by Horner's rule.
fn horner(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spline_reproduces_a_cubic_with_matching_end_conditions() {
        // y = t³ - 2t has y'' = 6t: zero at 0, so the natural start is exact; clamp the end slope.
        let x = [0.0, 0.3, 0.7, 1.2, 2.0];
        let y: Vec<f64> = x.iter().map(|t| t * t * t - 2.0 * t).collect();
        let s = CubicSpline::new(
            &x,
            &y,
            EndCondition::Curvature(0.0),
            EndCondition::Slope(10.0),
        );
        for t in [0.0, 0.1, 0.5, 0.95, 1.7, 1.99] {
            let exact = t * t * t - 2.0 * t;
            assert!((s.value(t) - exact).abs() < 1e-12, "t = {t}");
        }
        assert!((s.start_slope() + 2.0).abs() < 1e-12);
        assert!((s.value_over_t(0.05) - (0.05f64.powi(2) - 2.0)).abs() < 1e-12);
        assert!((s.value(5.0) - y[4]).abs() < 1e-15, "held past the end");
    }

    #[test]
    fn table_validation_names_the_parameter() {
        let e = AeroModel::table(&[0.0, 0.5, 0.4], &[0.0, 1.0, 1.0], &[1.0, 1.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("alpha[2] = 0.4"), "{e}");
        let e = AeroModel::table(&[0.0, 0.5, 4.0], &[0.0, 1.0, 1.0], &[1.0, 1.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("alpha[2] = 4.0"), "{e}");
        let e = AeroModel::table(&[0.0, 0.5, 1.0], &[0.1, 1.0, 1.0], &[1.0, 1.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("cn[0] = 0.1"), "{e}");
        let e = AeroModel::linear(f64::NAN, 1.0).unwrap_err();
        assert!(e.to_string().contains("cn_alpha = NaN"), "{e}");
    }

    #[test]
    fn tables_and_series_that_cannot_be_evaluated_are_rejected() {
        // Issue 13: knots 1e-300 apart gave cn_alpha0 = NaN.
        let e = AeroModel::table(&[0.0, 1e-300, 1.0], &[0.0, 0.5, 1.0], &[1.0, 1.0, 0.5])
            .unwrap_err()
            .to_string();
        assert!(e.contains("alpha[1] = 1e-300") && e.contains("cn"), "{e}");
        // Values so large that the spline overflows between the knots.
        let e = AeroModel::table(&[0.0, 1.0, 2.0], &[0.0, 1e308, -1e308], &[1.0, 1.0, 1.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("alpha["), "{e}");
        let e = AeroModel::linear(1e308, 1.0).unwrap_err().to_string();
        assert!(e.contains("cn_alpha = 1e308"), "{e}");
        let e = AeroModel::polynomial(&[1.0, 1e307], &[1.0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("cn[1] = 1e307"), "{e}");
        // Close knots with modest values are still fine.
        let m = AeroModel::table(&[0.0, 1e-6, 1.0], &[0.0, 1e-6, 0.8], &[1.0, 1.0, 0.5]).unwrap();
        assert!(m.cn_alpha0().is_finite());
    }

    #[test]
    fn polynomial_is_odd_and_even() {
        let m = AeroModel::polynomial(&[1.0, 2.5], &[1.0, -0.8]).unwrap();
        let a = 0.3_f64;
        assert!((m.cn(a) - (a + 2.5 * a.powi(3))).abs() < 1e-15);
        assert!((m.ct(a) - (1.0 - 0.8 * a * a)).abs() < 1e-15);
        assert!((m.cn_over_alpha(0.0) - 1.0).abs() < 1e-15);
    }
}
