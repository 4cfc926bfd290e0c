//! The linear analysis of one system.

use super::*;

/// Linear stability of the steady vertical descent of one system (model.md §5).
#[derive(Debug, Clone, PartialEq)]
pub struct LinearAnalysis {
    /// G1..G15 (Eq. 31); `g[0]` is G1.
    pub g: GCoefficients,
    /// The 8 coefficients of the characteristic polynomial of Eq. 29, highest power first,
    /// monic, from the closed-form determinant expansion.
    pub polynomial: Polynomial,
    /// The 7 roots of the polynomial: conjugate pairs first and adjacent, by decreasing |Im|
    /// with the +Im root first; then real roots by decreasing real part.
    pub roots: [C64; N_STATES],
    /// The 7×7 A of x' = A x, ordered as [`LINEAR_STATE_NAMES`].
    pub state_matrix: StateMatrix,
    /// −G15, the single root of the axial equations (Eq. 30).
    pub axial_root: f64,
    /// Unit eigenvectors of `state_matrix`, one column per root, in the order of `roots`.
    eigenvectors: ComplexMatrix,
}

impl LinearAnalysis {
    /// The analysis of a system.
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] if the system's parameters or G's are invalid;
    /// [`LinearError::Roots`] if the root finder fails.
    pub fn new(system: &System) -> Result<Self, LinearError> {
        Self::from_g(checked_g(system)?)
    }

    /// The analysis from G1..G15 directly.
    ///
    /// # Errors
    ///
    /// As [`LinearAnalysis::new`].
    pub fn from_g(g: GCoefficients) -> Result<Self, LinearError> {
        check_g(&g)?;
        let polynomial = characteristic_polynomial(&g);
        let roots = roots::roots7(&polynomial)?;
        let a = state_matrix(&g);
        let eigenvectors = eigenvectors(&a, &roots);
        Ok(Self {
            g,
            polynomial,
            roots,
            state_matrix: a,
            axial_root: -g[14],
            eigenvectors,
        })
    }

    /// λp, the largest real part among the 7 roots: > 0 means unstable.
    pub fn lambda_p(&self) -> f64 {
        self.roots
            .iter()
            .fold(f64::NEG_INFINITY, |m, z| m.max(z.re))
    }

    /// The characteristics of each root, in the order of [`LinearAnalysis::roots`].
    pub fn modes(&self) -> [Mode; N_STATES] {
        self.roots.map(Mode::new)
    }

    /// Unit eigenvectors of the state matrix, one column per root (phase: largest component
    /// real and positive; conjugate pairs exactly conjugate).
    pub fn eigenvectors(&self) -> &ComplexMatrix {
        &self.eigenvectors
    }

    /// The 2-norm condition number of the eigenvector matrix; infinite if it is singular.
    pub fn eigenvector_condition(&self) -> f64 {
        match self
            .eigenvectors
            .try_svd(false, false, f64::EPSILON, 10_000)
        {
            Some(svd) => {
                let s = svd.singular_values;
                let (max, min) = (s.max(), s.min());
                if min > 0.0 {
                    max / min
                } else {
                    f64::INFINITY
                }
            }
            None => f64::INFINITY,
        }
    }

    /// The modal solution of Eq. 35 from the initial state `x0`, ordered as [`LINEAR_STATE_NAMES`].
    ///
    /// The system is linear, so any consistent units (e.g. degrees for every angle and u)
    /// carry through.
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] if `x0` is not finite; [`LinearError::Defective`] if the
    /// eigenvector condition number exceeds [`MAX_EIGENVECTOR_CONDITION`].
    pub fn general_solution(&self, x0: &[f64; N_STATES]) -> Result<GeneralSolution, LinearError> {
        check_x0(x0)?;
        let condition = self.eigenvector_condition();
        if condition.is_nan() || condition > MAX_EIGENVECTOR_CONDITION {
            return Err(LinearError::Defective {
                condition,
                max: MAX_EIGENVECTOR_CONDITION,
            });
        }
        let mut c = SVector::<C64, N_STATES>::from_fn(|i, _| C64::new(x0[i], 0.0));
        if !self.eigenvectors.lu().solve_mut(&mut c) {
            return Err(LinearError::Defective {
                condition: f64::INFINITY,
                max: MAX_EIGENVECTOR_CONDITION,
            });
        }
        // x0 is real and V conjugate-structured, so c is too, up to round-off; make it exact.
        let mut k = 0;
        while k < N_STATES {
            if self.roots[k].im == 0.0 {
                c[k].im = 0.0;
                k += 1;
            } else {
                if k + 1 < N_STATES {
                    c[k + 1] = c[k].conj();
                }
                k += 2;
            }
        }
        let amplitudes = ComplexMatrix::from_fn(|i, k| self.eigenvectors[(i, k)] * c[k]);
        Ok(GeneralSolution {
            roots: self.roots,
            amplitudes,
            x0: *x0,
        })
    }

    /// The linear time response x(t*) = exp(A t*) x0 at each of `times`, by nalgebra's
    /// Padé matrix exponential. Independent of the eigenvectors, so it also serves
    /// (nearly) defective systems and cross-checks [`GeneralSolution::evaluate`].
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] if `x0` or a time is not finite, or a time has
    /// |t*|·‖A‖₁ > [`MAX_RESPONSE_SCALE`].
    ///
    /// # References
    ///
    /// A. H. Al-Mohy, N. J. Higham, "A new scaling and squaring algorithm for the matrix
    /// exponential", SIAM J. Matrix Anal. Appl. 31(3), 970–989, 2009 (nalgebra's method).
    pub fn response(
        &self,
        times: &[f64],
        x0: &[f64; N_STATES],
    ) -> Result<Vec<[f64; N_STATES]>, LinearError> {
        check_x0(x0)?;
        check_response_times(times, self.state_matrix.column_iter().map(|c| c.lp_norm(1)))?;
        let x = SVector::<f64, N_STATES>::from_column_slice(x0);
        Ok(times
            .iter()
            .map(|&t| {
                let y = (self.state_matrix * t).exp() * x;
                let mut out = [0.0; N_STATES];
                out.copy_from_slice(y.as_slice());
                out
            })
            .collect())
    }
}

/// Check that every time of a response is finite, with |t*|·‖A‖₁ ≤ [`MAX_RESPONSE_SCALE`]
/// (‖A‖₁ the largest of `column_norms1`, the state matrix's columns' 1-norms), where the
/// matrix exponential stays accurate.
pub(super) fn check_response_times(
    times: &[f64],
    column_norms1: impl Iterator<Item = f64>,
) -> Result<(), LinearError> {
    let norm1 = column_norms1.fold(0.0, f64::max);
    for (i, &t) in times.iter().enumerate() {
        finite(&format!("t[{i}]"), t)?;
        if t.abs() * norm1 > MAX_RESPONSE_SCALE {
            return Err(ParamError::OutOfRange {
                name: format!("t[{i}]"),
                value: t,
                range: format!(
                    "at most {:.3e} in magnitude (|t|·‖A‖₁ ≤ {MAX_RESPONSE_SCALE:.0e})",
                    MAX_RESPONSE_SCALE / norm1
                ),
            }
            .into());
        }
    }
    Ok(())
}

/// The linear analysis of `system` about steady vertical descent; the same as
/// [`LinearAnalysis::new`], named as in the Python reference.
///
/// # Errors
///
/// As [`LinearAnalysis::new`].
pub fn linear_analysis(system: &System) -> Result<LinearAnalysis, LinearError> {
    LinearAnalysis::new(system)
}
