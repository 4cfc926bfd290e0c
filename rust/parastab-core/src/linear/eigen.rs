//! Eigenvectors of the state matrix.

use nalgebra::{DMatrix, DVector};

use super::*;

/// A unit eigenvector of `a` for the (approximate) eigenvalue `lambda`, by inverse iteration
/// with a complex LU factorisation of A − λI, its phase fixed so that the largest component
/// is real and positive. Any size: the 7 states of Eq. 29 and the 7 + n of the lags.
///
/// # References
///
/// G. H. Golub, C. F. Van Loan, Matrix Computations, 4th ed., 2013, §7.6 (inverse
/// iteration).
fn eigenvector(a: &DMatrix<f64>, lambda: C64) -> DVector<C64> {
    let n = a.nrows();
    let ac: DMatrix<C64> = a.map(|x| C64::new(x, 0.0));
    let scale = a.norm().max(f64::MIN_POSITIVE);
    let mut shift = lambda;
    // A start vector unlikely to be orthogonal to any eigenvector.
    let start = DVector::<C64>::from_fn(n, |i, _| C64::new(1.0 + 0.1 * i as f64, 0.05));
    let mut best = start.normalize();
    for attempt in 0..6 {
        let lu = (&ac - DMatrix::<C64>::identity(n, n) * shift).lu();
        let mut x = start.clone();
        let mut ok = true;
        for _ in 0..3 {
            if !lu.solve_mut(&mut x) || !x.iter().all(|v| v.re.is_finite() && v.im.is_finite()) {
                ok = false;
                break;
            }
            let norm = x.norm();
            if norm.is_nan() || norm <= 0.0 {
                ok = false;
                break;
            }
            x /= C64::new(norm, 0.0);
        }
        if ok {
            best = x;
            break;
        }
        // A pivot vanished: λ is an eigenvalue to working precision. Move off it.
        shift = lambda + C64::new(1.0, 1.0) * (scale * f64::EPSILON * 4f64.powi(attempt));
    }
    // Fix the phase.
    let (mut imax, mut vmax) = (0, 0.0);
    for (i, v) in best.iter().enumerate() {
        if v.norm_sqr() > vmax {
            vmax = v.norm_sqr();
            imax = i;
        }
    }
    let phase = best[imax].conj() / best[imax].norm();
    best * phase
}

/// The eigenvector matrix of `a` for sorted, conjugate-closed `roots`: the −Im member of a
/// pair gets the conjugate vector, and a real root a real vector. Any size.
pub(super) fn eigenvectors_of(a: &DMatrix<f64>, roots: &[C64]) -> DMatrix<C64> {
    let n = roots.len();
    let mut v = DMatrix::<C64>::zeros(n, n);
    let mut k = 0;
    while k < n {
        let lam = roots[k];
        let mut x = eigenvector(a, lam);
        if lam.im == 0.0 {
            for xi in x.iter_mut() {
                xi.im = 0.0;
            }
            let norm = x.norm();
            if norm > 0.0 {
                x /= C64::new(norm, 0.0);
            }
            v.set_column(k, &x);
            k += 1;
        } else {
            v.set_column(k, &x);
            if k + 1 < n {
                v.set_column(k + 1, &x.map(|z| z.conj()));
            }
            k += 2;
        }
    }
    v
}

/// [`eigenvectors_of`] the 7×7 state matrix of Eq. 29.
pub(super) fn eigenvectors(a: &StateMatrix, roots: &[C64; N_STATES]) -> ComplexMatrix {
    let v = eigenvectors_of(
        &DMatrix::from_column_slice(N_STATES, N_STATES, a.as_slice()),
        roots,
    );
    ComplexMatrix::from_column_slice(v.as_slice())
}
