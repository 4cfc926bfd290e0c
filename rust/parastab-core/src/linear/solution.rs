//! The general solution (Eq. 35): mode coefficients per state.

use super::*;

/// One mode's contribution to one state, e^{σt}(A cos ωt + B sin ωt) (Eq. 35).
///
/// A real root has ω = 0 and B = 0, and A is its real coefficient.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeTerm {
    /// σ, the real part of the root: the growth (> 0) or decay (< 0) rate.
    pub sigma: f64,
    /// ω, the imaginary part of the +Im root of the pair; 0 for a real root.
    pub omega: f64,
    /// A, the cosine coefficient (the coefficient of a real root).
    pub a: f64,
    /// B, the sine coefficient; 0 for a real root.
    pub b: f64,
}

impl ModeTerm {
    /// The term at time t*.
    pub fn evaluate(&self, t: f64) -> f64 {
        let (s, c) = (self.omega * t).sin_cos();
        (self.sigma * t).exp() * (self.a * c + self.b * s)
    }
}

/// The modal solution x(t*) = Σ_k c_k v_k e^{λ_k t*} of Eq. 29 for one initial state
/// (Eq. 35), with c = V⁻¹ x0 for the eigenvector matrix V.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralSolution {
    /// The 7 roots λ_k, ordered as [`LinearAnalysis::roots`].
    pub roots: [C64; N_STATES],
    /// `amplitudes[(i, k)]` = c_k v_k\[i\], the part of state i carried by root k. It does not
    /// depend on how the eigenvectors are scaled; pairs are exact conjugates.
    pub amplitudes: ComplexMatrix,
    /// The initial state, ordered as [`LINEAR_STATE_NAMES`].
    pub x0: [f64; N_STATES],
}

impl GeneralSolution {
    /// The terms of Eq. 35 for state `state` (an index into [`LINEAR_STATE_NAMES`]), one per pair
    /// and one per real root, in the order of [`GeneralSolution::roots`].
    ///
    /// A pair λ = σ ± iω with amplitude a on its +Im root gives e^{σt}(A cos ωt + B sin ωt),
    /// A = 2 Re a, B = −2 Im a.
    ///
    /// # Errors
    ///
    /// [`LinearError::Param`] if `state` is not in 0..7.
    pub fn terms(&self, state: usize) -> Result<Vec<ModeTerm>, LinearError> {
        check_state(state)?;
        Ok(mode_terms(&self.roots, |k| self.amplitudes[(state, k)]))
    }

    /// The response x(t*) at one time, ordered as [`LINEAR_STATE_NAMES`].
    pub fn evaluate(&self, t: f64) -> [f64; N_STATES] {
        let mut e = [C64::new(0.0, 0.0); N_STATES];
        for (ek, lam) in e.iter_mut().zip(&self.roots) {
            *ek = (lam * t).exp();
        }
        let mut x = [0.0; N_STATES];
        for (i, xi) in x.iter_mut().enumerate() {
            let mut s = C64::new(0.0, 0.0);
            for (k, ek) in e.iter().enumerate() {
                s += self.amplitudes[(i, k)] * ek;
            }
            // The imaginary parts cancel pairwise; what remains is round-off.
            *xi = s.re;
        }
        x
    }

    /// The response at each of `times`.
    pub fn evaluate_many(&self, times: &[f64]) -> Vec<[f64; N_STATES]> {
        times.iter().map(|&t| self.evaluate(t)).collect()
    }
}

pub(super) fn check_state(state: usize) -> Result<(), ParamError> {
    if state < N_STATES {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            name: "state".to_owned(),
            value: state as f64,
            range: "an index 0..6 into (u1, th1, q1, u3, th3, q3, th2)".to_owned(),
        })
    }
}

/// The index of a state name in [`LINEAR_STATE_NAMES`] ("th3" → 4).
#[cfg(any(test, feature = "testing"))]
pub fn state_index(name: &str) -> Option<usize> {
    LINEAR_STATE_NAMES.iter().position(|&s| s == name)
}

pub(super) fn check_x0(x0: &[f64; N_STATES]) -> Result<(), ParamError> {
    for (i, &x) in x0.iter().enumerate() {
        finite(&format!("x0[{i}] ({})", LINEAR_STATE_NAMES[i]), x)?;
    }
    Ok(())
}

/// The Eq. 35 terms of one state from its amplitudes a_k = c_k v_k[state] on `roots`: a
/// pair σ ± iω (its +Im member) gives e^{σt}(A cos ωt + B sin ωt) with A = 2 Re a,
/// B = −2 Im a, a real root σ gives A e^{σt}; the −Im members add nothing more.
pub(super) fn mode_terms(roots: &[C64], amplitude: impl Fn(usize) -> C64) -> Vec<ModeTerm> {
    let mut out = Vec::with_capacity(roots.len());
    for (k, lam) in roots.iter().enumerate() {
        let a = amplitude(k);
        if lam.im > 0.0 {
            out.push(ModeTerm {
                sigma: lam.re,
                omega: lam.im,
                a: 2.0 * a.re,
                b: -2.0 * a.im,
            });
        } else if lam.im == 0.0 {
            out.push(ModeTerm {
                sigma: lam.re,
                omega: 0.0,
                a: a.re,
                b: 0.0,
            });
        }
    }
    out
}
