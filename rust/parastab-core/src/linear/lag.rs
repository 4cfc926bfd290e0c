//! First-order equivalent time lags in the linear analysis (docs/theory.md §5.6).
//!
//! With a first-order lag on body j its lagged crossflow a_j obeys τ_j a_j' = x_j − a_j.
//! About vertical descent only the normal-force terms of Eq. 29 see it: the u1 of the G1
//! term becomes a1 (τ1 a1' = u1 − a1), and the payload's u3 + r4 q3 in its G5, G6 − 1, G9
//! and G10 terms becomes a3 (τ3 a3' = u3 + r4 q3 − a3); G6 − 1 = G5 r4 and G10 = G9 r4, so
//! those terms are −G5 a3 and −G9 a3. Each lagged body adds one state per plane, so the
//! characteristic polynomial has degree 7 + n for n lagged bodies. With no lag at all the
//! quasi-steady [`LinearAnalysis`] applies, bit for bit.

use nalgebra::{DMatrix, DVector};

use super::*;
use crate::params::{Lag, LagForm};

/// The most lag states of the pitch plane (one per body).
pub const MAX_LAG_STATES: usize = 2;

/// The largest degree of the lagged characteristic polynomial, 7 + 2.
pub const MAX_LAG_DEGREE: usize = N_STATES + MAX_LAG_STATES;

/// The lagged characteristic polynomial: monic, highest power first, of degree 7 + n.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LagPolynomial {
    coeffs: [f64; MAX_LAG_DEGREE + 1],
    degree: usize,
}

impl LagPolynomial {
    /// The coefficients, highest power first (degree + 1 of them), monic.
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs[..=self.degree]
    }

    /// The degree, 7 + n.
    pub fn degree(&self) -> usize {
        self.degree
    }
}

/// det(λI − A) of the pitch plane with first-order lags τ1, τ3 ≥ 0 (not both 0), monic,
/// highest power first; `r4` is the payload's centre-of-pressure offset (Eq. 14).
///
/// Eliminating q_j = λθ_j as in [`characteristic_polynomial`] and keeping a_j, the lag
/// equation τ_j(λ + 1/τ_j) a_j = x_j times τ_j is a polynomial row, so each body's block is
/// 3×3 (2×2 without its lag) and the bordered determinant keeps the closed form
/// λ·D1·D3 − D3·N1 − D1·N3 with, for T_j = 1 + τ_j λ, S1 = λ² + G4, S3 = λ² + G11:
///
/// ```text
/// D1 = S1 (λ T1 + G1)
/// N1 = G12 T1 (G4 (λ + G2) − G3 S1) − G4 (G12 + G13 λ)(λ T1 + G1)
/// D3 = λ S3 T3 + G9 r4 λ² − G9 (λ + G7) + G5 S3
/// N3 = −G12 (G8 (S3 T3 + G9 r4 λ) + G11 ((λ + G7) T3 + G5 r4 λ))
///      − (G12 − G14 λ)(−G9 G8 − G11 (λ T3 + G5))
/// ```
///
/// Their determinant is τ1^{n1} τ3^{n3} det(λI − A), so it is divided by its leading
/// coefficient. With T_j = 1 the blocks are those of the quasi-steady polynomial (G6 − 1 =
/// G5 r4, G10 = G9 r4).
pub fn lagged_polynomial(g: &GCoefficients, r4: f64, tau1: f64, tau3: f64) -> LagPolynomial {
    let [g1, g2, g3, g4, g5, _, g7, g8, g9, _, g11, g12, g13, g14, _] = *g;
    // Lowest power first, each array of its exact length (the hot path of lagged sweeps).
    let t1 = [1.0, tau1];
    let t3 = [1.0, tau3];
    let s1 = [g4, 0.0, 1.0];
    let s3 = [g11, 0.0, 1.0];
    // λ T1 + G1 and λ T3 + G5.
    let e1 = [g1, 1.0, tau1];
    let e3 = [g5, 1.0, tau3];
    let d1: [f64; 5] = poly_mul(s1, e1);
    let a1: [f64; 4] = poly_mul(t1, [g4 * g2 - g3 * g4, g4, -g3]);
    let b1: [f64; 4] = poly_mul([g12, g13], e1);
    let n1: [f64; 4] = std::array::from_fn(|k| g12 * a1[k] - g4 * b1[k]);
    let s3t3: [f64; 4] = poly_mul(s3, t3);
    let d3 = [
        g5 * g11 - g9 * g7,
        s3t3[0] - g9,
        s3t3[1] + g9 * r4 + g5,
        s3t3[2],
        s3t3[3],
    ];
    let c3: [f64; 3] = poly_mul([g7, 1.0], t3);
    let mut inner = [
        g8 * s3t3[0] + g11 * c3[0],
        g8 * s3t3[1] + g11 * c3[1],
        g8 * s3t3[2] + g11 * c3[2],
        g8 * s3t3[3],
    ];
    inner[1] += g8 * g9 * r4 + g11 * g5 * r4;
    let right = [-g11 * e3[0] - g9 * g8, -g11 * e3[1], -g11 * e3[2]];
    let outer: [f64; 4] = poly_mul([-g12, g14], right);
    let n3: [f64; 4] = std::array::from_fn(|k| -g12 * inner[k] + outer[k]);
    let d1d3: [f64; 9] = poly_mul(d1, d3);
    let d3n1: [f64; 8] = poly_mul(d3, n1);
    let d1n3: [f64; 8] = poly_mul(d1, n3);
    // λ D1 D3 − D3 N1 − D1 N3, lowest power first.
    let mut p = [0.0; MAX_LAG_DEGREE + 1];
    p[1..].copy_from_slice(&d1d3);
    for k in 0..8 {
        p[k] -= d3n1[k] + d1n3[k];
    }
    let degree = N_STATES + usize::from(tau1 > 0.0) + usize::from(tau3 > 0.0);
    let inv = 1.0 / p[degree];
    let mut coeffs = [0.0; MAX_LAG_DEGREE + 1];
    for k in 1..=degree {
        coeffs[k] = p[degree - k] * inv;
    }
    coeffs[0] = 1.0;
    LagPolynomial { coeffs, degree }
}

/// The names of the lagged linear states: [`LINEAR_STATE_NAMES`], then "a1" if τ1 > 0 and
/// "a3" if τ3 > 0.
pub fn lagged_state_names(lag: &Lag) -> Vec<&'static str> {
    let mut names = LINEAR_STATE_NAMES.to_vec();
    if lag.tau1 > 0.0 {
        names.push("a1");
    }
    if lag.tau3 > 0.0 {
        names.push("a3");
    }
    names
}

/// The (7 + n)×(7 + n) state matrix with first-order lags, ordered as
/// [`lagged_state_names`]:
///
/// ```text
/// u1' = −G1 a1 − G2 θ1 − q1 + G3 θ2            (a1 = u1 without the lag)
/// u3' = −G5 a3 − G7 θ3 − q3 − G8 θ2            (a3 = u3 + r4 q3 without it)
/// q3' = −G9 a3 − G11 θ3 + G11 θ2
/// a1' = (u1 − a1)/τ1,   a3' = (u3 + r4 q3 − a3)/τ3
/// ```
///
/// and the other rows as [`state_matrix`].
pub fn lagged_state_matrix(g: &GCoefficients, r4: f64, lag: &Lag) -> DMatrix<f64> {
    let n = N_STATES + lag.count();
    let base = state_matrix(g);
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..N_STATES {
        for j in 0..N_STATES {
            a[(i, j)] = base[(i, j)];
        }
    }
    let mut next = N_STATES;
    if lag.tau1 > 0.0 {
        let k = next;
        next += 1;
        a[(0, 0)] = 0.0;
        a[(0, k)] = -g[0];
        a[(k, 0)] = 1.0 / lag.tau1;
        a[(k, k)] = -1.0 / lag.tau1;
    }
    if lag.tau3 > 0.0 {
        let k = next;
        a[(3, 3)] = 0.0;
        a[(3, 5)] = -1.0;
        a[(3, k)] = -g[4];
        a[(5, 3)] = 0.0;
        a[(5, 5)] = 0.0;
        a[(5, k)] = -g[8];
        a[(k, 3)] = 1.0 / lag.tau3;
        a[(k, 5)] = r4 / lag.tau3;
        a[(k, k)] = -1.0 / lag.tau3;
    }
    a
}

/// Check a lag.
pub(super) fn check_lag(lag: &Lag) -> Result<(), LinearError> {
    Ok(lag.validate()?)
}

/// λp with first-order lags from G1..G15 and r4: the largest real part of the 7 + n roots
/// ([`lambda_p_of_g`] when there is no lag).
///
/// # Errors
///
/// [`LinearError::Param`] for a bad G or lag (or a delay); [`LinearError::Roots`] if the
/// root finder fails.
#[inline]
pub fn lagged_lambda_p_of_g(g: &GCoefficients, r4: f64, lag: &Lag) -> Result<f64, LinearError> {
    check_lag(lag)?;
    if lag.is_none() {
        return lambda_p_of_g(g);
    }
    if lag.form == LagForm::Delay {
        return Ok(delay_roots(g, r4, lag)?.lambda_p);
    }
    check_g(g)?;
    finite("r4", r4)?;
    let p = lagged_polynomial(g, r4, lag.tau1, lag.tau3);
    // Started from the quasi-steady roots' polygon and the lags' own roots near −1/τ.
    let mut seeds = [0.0; MAX_LAG_STATES];
    let mut k = 0;
    for tau in [lag.tau1, lag.tau3] {
        if tau > 0.0 {
            seeds[k] = -1.0 / tau;
            k += 1;
        }
    }
    Ok(roots::lambda_p_near(
        p.coefficients(),
        &characteristic_polynomial(g),
        &seeds[..k],
    )?)
}

/// The 7 + n roots with first-order lags, sorted as [`crate::roots::sort_roots`].
///
/// # Errors
///
/// As [`lagged_lambda_p_of_g`].
pub fn lagged_roots_of_g(g: &GCoefficients, r4: f64, lag: &Lag) -> Result<Vec<C64>, LinearError> {
    check_lag(lag)?;
    if lag.is_none() {
        return Ok(roots_of_g(g)?.to_vec());
    }
    if lag.form == LagForm::Delay {
        return Err(ParamError::Inconsistent(
            "a delay has infinitely many roots; use delay_roots for those nearest the \
             imaginary axis"
                .to_owned(),
        )
        .into());
    }
    check_g(g)?;
    finite("r4", r4)?;
    Ok(roots::roots(
        lagged_polynomial(g, r4, lag.tau1, lag.tau3).coefficients(),
    )?)
}

impl SweepPoint {
    /// λp at the point with the lags `lag` ([`SweepPoint::lambda_p`] when there is none).
    ///
    /// # Errors
    ///
    /// As [`SweepPoint::lambda_p`], and for a bad lag.
    #[inline]
    pub fn lagged_lambda_p(&self, lag: &Lag) -> Result<f64, LinearError> {
        if lag.is_none() && lag.form == LagForm::FirstOrder {
            return self.lambda_p();
        }
        check_lag(lag)?;
        let d = self.ratios.dimensionless()?;
        let aero = self.aero();
        finite("cn_alpha1", aero.cn_alpha1)?;
        finite("cn_alpha3", aero.cn_alpha3)?;
        let g = g_from_parts(&d, &aero);
        lagged_lambda_p_of_g(&g, d.r4, lag)
    }
}

/// The linear analysis of steady vertical descent with first-order lags (τ1 or τ3 > 0): the
/// lagged counterpart of [`LinearAnalysis`], with 7 + n states.
#[derive(Debug, Clone, PartialEq)]
pub struct LaggedAnalysis {
    /// G1..G15 (Eq. 31), as without the lag.
    pub g: GCoefficients,
    /// r4, which the payload's lagged crossflow u3 + r4 q3 needs.
    pub r4: f64,
    /// The lags.
    pub lag: Lag,
    /// The 8 + n coefficients of det(λI − A), highest power first, monic.
    pub polynomial: Vec<f64>,
    /// The 7 + n roots, sorted as [`LinearAnalysis::roots`].
    pub roots: Vec<C64>,
    /// The (7 + n)×(7 + n) A, ordered as [`lagged_state_names`].
    pub state_matrix: DMatrix<f64>,
    /// −G15: the axial set has no normal force, so no lag.
    pub axial_root: f64,
    eigenvectors: DMatrix<C64>,
}

impl LaggedAnalysis {
    /// The analysis of a system with lags (`system.lag`, which must not be none).
    ///
    /// # Errors
    ///
    /// As [`LinearAnalysis::new`]; [`LinearError::Param`] for no lag or a delay.
    pub fn new(system: &System) -> Result<Self, LinearError> {
        let g = checked_g(system)?;
        Self::from_parts(g, system.params.r4, system.lag)
    }

    /// The analysis from G1..G15, r4 and the lags.
    ///
    /// # Errors
    ///
    /// As [`LaggedAnalysis::new`].
    pub fn from_parts(g: GCoefficients, r4: f64, lag: Lag) -> Result<Self, LinearError> {
        check_lag(&lag)?;
        if lag.is_none() || lag.form == LagForm::Delay {
            return Err(ParamError::Inconsistent(format!(
                "LaggedAnalysis takes first-order lags (tau1 = {:?}, tau3 = {:?}, {:?}); use \
                 LinearAnalysis without a lag and delay_roots for a delay",
                lag.tau1, lag.tau3, lag.form
            ))
            .into());
        }
        let roots = lagged_roots_of_g(&g, r4, &lag)?;
        let polynomial = lagged_polynomial(&g, r4, lag.tau1, lag.tau3)
            .coefficients()
            .to_vec();
        let a = lagged_state_matrix(&g, r4, &lag);
        let eigenvectors = eigenvectors_of(&a, &roots);
        Ok(Self {
            g,
            r4,
            lag,
            polynomial,
            roots,
            state_matrix: a,
            axial_root: -g[14],
            eigenvectors,
        })
    }

    /// The number of states, 7 + n.
    pub fn n_states(&self) -> usize {
        self.roots.len()
    }

    /// The state names, [`lagged_state_names`].
    pub fn state_names(&self) -> Vec<&'static str> {
        lagged_state_names(&self.lag)
    }

    /// λp, the largest real part of the 7 + n roots.
    pub fn lambda_p(&self) -> f64 {
        self.roots
            .iter()
            .fold(f64::NEG_INFINITY, |m, z| m.max(z.re))
    }

    /// Each root's characteristics, in the order of the roots.
    pub fn modes(&self) -> Vec<Mode> {
        self.roots.iter().map(|&z| Mode::new(z)).collect()
    }

    /// Unit eigenvectors, one column per root.
    pub fn eigenvectors(&self) -> &DMatrix<C64> {
        &self.eigenvectors
    }

    /// The 2-norm condition number of the eigenvector matrix.
    pub fn eigenvector_condition(&self) -> f64 {
        let s = self.eigenvectors.singular_values();
        let (max, min) = (s.max(), s.min());
        if min > 0.0 {
            max / min
        } else {
            f64::INFINITY
        }
    }

    /// The full initial state: `x0` of length 7 + n as it is, or of length 7 with each lag
    /// state equal to its input (a1 = u1, a3 = u3 + r4 q3: no history before t* = 0).
    fn full_state(&self, x0: &[f64]) -> Result<Vec<f64>, LinearError> {
        let n = self.n_states();
        let names = self.state_names();
        if x0.len() != N_STATES && x0.len() != n {
            return Err(ParamError::OutOfRange {
                name: "len(x0)".to_owned(),
                value: x0.len() as f64,
                range: format!("{N_STATES} or {n} (the states {names:?})"),
            }
            .into());
        }
        for (i, &x) in x0.iter().enumerate() {
            finite(&format!("x0[{i}] ({})", names[i]), x)?;
        }
        let mut x = x0.to_vec();
        if x.len() == N_STATES {
            if self.lag.tau1 > 0.0 {
                x.push(x0[0]);
            }
            if self.lag.tau3 > 0.0 {
                x.push(x0[3] + self.r4 * x0[5]);
            }
        }
        Ok(x)
    }

    /// The modal solution from `x0` (length 7, the lag states settled, or 7 + n), as
    /// [`LinearAnalysis::general_solution`].
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] for a bad `x0`; [`LinearError::Defective`] as there.
    pub fn general_solution(&self, x0: &[f64]) -> Result<LaggedSolution, LinearError> {
        let x = self.full_state(x0)?;
        let n = self.n_states();
        let condition = self.eigenvector_condition();
        if condition.is_nan() || condition > MAX_EIGENVECTOR_CONDITION {
            return Err(LinearError::Defective {
                condition,
                max: MAX_EIGENVECTOR_CONDITION,
            });
        }
        let mut c = DVector::<C64>::from_fn(n, |i, _| C64::new(x[i], 0.0));
        if !self.eigenvectors.clone().lu().solve_mut(&mut c) {
            return Err(LinearError::Defective {
                condition: f64::INFINITY,
                max: MAX_EIGENVECTOR_CONDITION,
            });
        }
        let mut k = 0;
        while k < n {
            if self.roots[k].im == 0.0 {
                c[k].im = 0.0;
                k += 1;
            } else {
                if k + 1 < n {
                    c[k + 1] = c[k].conj();
                }
                k += 2;
            }
        }
        let amplitudes = DMatrix::from_fn(n, n, |i, k| self.eigenvectors[(i, k)] * c[k]);
        Ok(LaggedSolution {
            roots: self.roots.clone(),
            amplitudes,
            x0: x,
        })
    }

    /// The response exp(A t*) x0 at each of `times` (`x0` as in
    /// [`LaggedAnalysis::general_solution`]), each of length 7 + n.
    ///
    /// # Errors
    ///
    /// As [`LinearAnalysis::response`].
    pub fn response(&self, times: &[f64], x0: &[f64]) -> Result<Vec<Vec<f64>>, LinearError> {
        let x = DVector::from_vec(self.full_state(x0)?);
        check_response_times(times, self.state_matrix.column_iter().map(|c| c.lp_norm(1)))?;
        Ok(times
            .iter()
            .map(|&t| ((&self.state_matrix * t).exp() * &x).as_slice().to_vec())
            .collect())
    }
}

/// The modal solution with lags, as [`GeneralSolution`] with 7 + n states.
#[derive(Debug, Clone, PartialEq)]
pub struct LaggedSolution {
    /// The 7 + n roots.
    pub roots: Vec<C64>,
    /// `amplitudes[(i, k)]` = c_k v_k\[i\].
    pub amplitudes: DMatrix<C64>,
    /// The full initial state, 7 + n values.
    pub x0: Vec<f64>,
}

impl LaggedSolution {
    /// The Eq. 35 terms of state `state` (an index into the 7 + n states).
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] if `state` is out of range.
    pub fn terms(&self, state: usize) -> Result<Vec<ModeTerm>, LinearError> {
        let n = self.roots.len();
        if state >= n {
            return Err(ParamError::OutOfRange {
                name: "state".to_owned(),
                value: state as f64,
                range: format!("an index 0..{}", n - 1),
            }
            .into());
        }
        Ok(mode_terms(&self.roots, |k| self.amplitudes[(state, k)]))
    }

    /// The response at time t*, 7 + n values.
    pub fn evaluate(&self, t: f64) -> Vec<f64> {
        let e: Vec<C64> = self.roots.iter().map(|lam| (lam * t).exp()).collect();
        (0..self.roots.len())
            .map(|i| {
                e.iter()
                    .enumerate()
                    .fold(C64::new(0.0, 0.0), |s, (k, ek)| {
                        s + self.amplitudes[(i, k)] * ek
                    })
                    .re
            })
            .collect()
    }

    /// The response at each of `times`.
    pub fn evaluate_many(&self, times: &[f64]) -> Vec<Vec<f64>> {
        times.iter().map(|&t| self.evaluate(t)).collect()
    }
}

/// Either analysis: the quasi-steady one (no lag) or the lagged one.
#[derive(Debug, Clone, PartialEq)]
pub enum AnyAnalysis {
    /// No lag: [`LinearAnalysis`], exactly as without lags.
    QuasiSteady(Box<LinearAnalysis>),
    /// First-order lags.
    Lagged(Box<LaggedAnalysis>),
}

impl AnyAnalysis {
    /// The analysis of `system`, with its first-order lags if it has any.
    ///
    /// # Errors
    ///
    /// As [`LinearAnalysis::new`] and [`LaggedAnalysis::new`]; [`LinearError::Param`] for
    /// a delay (see [`delay_roots`]).
    pub fn new(system: &System) -> Result<Self, LinearError> {
        check_lag(&system.lag)?;
        if system.lag.is_none() {
            Ok(Self::QuasiSteady(Box::new(LinearAnalysis::new(system)?)))
        } else if system.lag.form == LagForm::Delay {
            Err(ParamError::Inconsistent(format!(
                "lag = \"delay\" (tau1 = {:?}, tau3 = {:?}): a delay has no finite \
                 polynomial, state matrix or modal solution; delay_analysis gives its roots \
                 nearest the imaginary axis and λp",
                system.lag.tau1, system.lag.tau3
            ))
            .into())
        } else {
            Ok(Self::Lagged(Box::new(LaggedAnalysis::new(system)?)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_g() -> (GCoefficients, f64) {
        let d = crate::samples::paper_ratios().dimensionless().unwrap();
        let aero = LinearAero {
            cn_alpha1: 1.0,
            ct1: 1.0,
            cn_alpha3: 1.0,
            ct3: 0.5,
        };
        (g_from_parts(&d, &aero), d.r4)
    }

    /// det(zI − A) by LU, for the polynomial check.
    fn det(a: &DMatrix<f64>, z: C64) -> C64 {
        let n = a.nrows();
        let m = DMatrix::<C64>::identity(n, n) * z - a.map(|x| C64::new(x, 0.0));
        m.determinant()
    }

    #[test]
    fn polynomial_is_the_determinant_of_the_state_matrix() {
        let (g, r4) = sample_g();
        for (t1, t3) in [(0.3, 0.0), (0.0, 0.7), (0.074, 0.3), (2.0, 5.0)] {
            let lag = Lag::new(t1, t3, LagForm::FirstOrder).unwrap();
            let p = lagged_polynomial(&g, r4, t1, t3);
            assert_eq!(p.degree(), 7 + lag.count());
            let a = lagged_state_matrix(&g, r4, &lag);
            for z in [
                C64::new(0.3, 0.9),
                C64::new(-1.1, 0.2),
                C64::new(0.05, -2.0),
            ] {
                let want = det(&a, z);
                let got = roots::evaluate(p.coefficients(), z);
                let scale: f64 = p
                    .coefficients()
                    .iter()
                    .rev()
                    .enumerate()
                    .map(|(k, c)| c.abs() * z.norm().powi(k as i32))
                    .sum();
                assert!(
                    (got - want).norm() < 1e-13 * scale,
                    "{t1} {t3}: {got} {want}"
                );
            }
        }
    }

    #[test]
    fn with_unit_lag_factors_the_blocks_reduce_to_the_quasi_steady_polynomial() {
        // τ → 0 in the closed form itself: the degree drops and the coefficients agree.
        let (g, r4) = sample_g();
        let p = lagged_polynomial(&g, r4, 1e-14, 0.0);
        let q = characteristic_polynomial(&g);
        // p = (λ + 1/τ)-scaled: p/τ-lead; compare p's roots to q's instead.
        let rp = roots::roots(p.coefficients()).unwrap();
        let rq = roots::roots7(&q).unwrap();
        for z in rq {
            let nearest = rp
                .iter()
                .map(|w| (w - z).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(nearest < 1e-11, "{z}: {nearest}");
        }
    }
}
