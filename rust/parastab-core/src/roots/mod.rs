//! Roots of real polynomials, for the degree-7 characteristic polynomial of Eq. 29.
//!
//! Coefficients are given **highest power first**, as numpy's `roots` takes them:
//! `[a0, a1, …, an]` is a0 zⁿ + a1 zⁿ⁻¹ + … + an.
//!
//! The method is the Aberth–Ehrlich iteration, started from the Newton polygon of the
//! coefficients (each edge of one or two roots by the roots of its own dominant terms, which
//! for the well-separated modes of Eq. 29 are within a few per cent; longer edges by points
//! on the edge's circle), and stopped per root when the residual reaches the rounding level
//! of Horner's rule (a backward-stable criterion). Degree 7 runs a dedicated kernel: Jacobi
//! form, all seven roots side by side in fixed arrays, typically three updates and a
//! check; other degrees use the Gauss–Seidel form on slices. Then:
//!
//! 1. the approximations are made an exactly conjugate-symmetric set (conjugate pairs are
//!    averaged; a root whose imaginary part lies within its inclusion radius is made real);
//! 2. isolated roots are polished by Newton's method with a compensated Horner evaluation;
//! 3. the roots are sorted as the Python reference sorts them ([`sort_roots`]).
//!
//! # The contract
//!
//! Every root returned by [`roots`], [`roots7`] and [`lambda_p_of_polynomial`] has a relative
//! backward error |p(z)|/Σ |a_k| |z|^k of at most [`BACKWARD_ERROR_BOUND`] (2^-40 ≈ 9.1e-13;
//! [`backward_error`] evaluates it), or the call returns [`RootError::NoConvergence`]. The
//! results are checked a posteriori: the degree-7 kernel's squared residual tests decide
//! only while the bounds' squares are normal numbers (coefficients and roots within about
//! 1e±150), and the final roots are evaluated again after symmetrisation and polishing.
//! Whatever fails that goes to the general path, which evaluates in 1/z past the unit
//! circle with scaled complex arithmetic, so nothing overflows however widely the roots
//! are spread (z⁷ − 1e100 z⁴ + 1 has roots of modulus 2e33 and 1e-25); if that fails to
//! converge or to verify, the eigenvalues of the balanced companion matrix, from nalgebra's
//! real Schur form, restart it; and if those do not verify either, the error is returned.
//! A random test over 1e5 monic polynomials with coefficients ±10^[−30, 30] (and zeros)
//! found every one solved within the bound (tests/contract/roots_contract.rs).
//! `companion_eigenvalues` (with the `testing` feature) exposes the Schur route as a check.
//!
//! The degree-7 entry points ([`roots7`], [`lambda_p_of_polynomial`]) work on fixed-size
//! arrays and never touch the heap, except in the (so far unseen) Schur fallback.
//!
//! # References
//!
//! - O. Aberth, "Iteration methods for finding all zeros of a polynomial simultaneously",
//!   Mathematics of Computation 27(122), 339–344, 1973.
//! - L. W. Ehrlich, "A modified Newton method for polynomials", Communications of the ACM
//!   10(2), 107–108, 1967.
//! - D. A. Bini, "Numerical computation of polynomial zeros by means of Aberth's method",
//!   Numerical Algorithms 13, 179–200, 1996 (the Newton-polygon starting points and the
//!   stopping criterion).
//! - S. Graillat, N. Louvet, P. Langlois, "Compensated Horner scheme", 2005, and
//!   S. Graillat, V. Ménissier-Morain, "Compensated Horner scheme in complex floating point
//!   arithmetic", 2008 (the polishing evaluation).

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, Schur};
use thiserror::Error;

mod aberth;
mod degree7;
mod finish;
mod horner;
mod solve;
mod start;

use aberth::*;
use degree7::*;
use finish::*;
use horner::*;
use solve::*;
use start::*;

pub use finish::sort_roots;
pub use horner::{backward_error, evaluate};

/// A complex number in double precision.
pub type C64 = Complex<f64>;

/// |Im λ| ≤ `REAL_TOL`·|λ| always counts as a real root; so does |Im λ| ≤ `REAL_TOL` for
/// |λ| < 1 (as in the Python reference) where Re λ is itself a root within
/// [`BACKWARD_ERROR_BOUND`].
pub const REAL_TOL: f64 = 1e-12;

/// The contract of every entry point: each returned root z of the (monic) polynomial has a
/// relative backward error |p(z)|/Σ |a_k| |z|^k of at most this, 2^-40 ≈ 9.1e-13 (as
/// [`backward_error`] evaluates it), so it is an exact root of a polynomial whose
/// coefficients each differ from p's by at most that relative amount. Where no method
/// meets it, the result is [`RootError::NoConvergence`] instead.
pub const BACKWARD_ERROR_BOUND: f64 = 9.094_947_017_729_282e-13;

/// Aberth sweeps before falling back to the companion matrix.
const MAX_ABERTH_SWEEPS: usize = 100;
/// Aberth sweeps when restarting from the companion eigenvalues.
const MAX_RESTART_SWEEPS: usize = 30;
/// Iteration budget of the Schur fallback, per unit of degree.
const SCHUR_SWEEPS_PER_DEGREE: usize = 200;
/// Newton polishing steps per root (the second usually finds nothing left to correct).
const POLISH_STEPS: usize = 2;
/// The offset angle of the starting circles (the value Bini 1996 suggests).
const START_ANGLE: f64 = 0.7;

/// A polynomial whose roots cannot be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RootError {
    /// A coefficient is NaN or infinite.
    #[error("polynomial coefficient a[{index}] = {value:?} is not finite")]
    NotFinite {
        /// Its index, highest power first.
        index: usize,
        /// The value received.
        value: f64,
    },
    /// The leading coefficient is zero, so the degree is not what the caller said.
    #[error("the leading polynomial coefficient a[0] is 0; it must be nonzero")]
    ZeroLeading,
    /// Neither the Aberth iteration nor the companion-matrix Schur form found roots whose
    /// backward errors are within [`BACKWARD_ERROR_BOUND`].
    #[error(
        "the roots of the degree-{degree} polynomial did not converge (Aberth iteration and \
         companion-matrix Schur form both failed to reach a relative backward error of \
         9.1e-13)"
    )]
    NoConvergence {
        /// The degree of the polynomial.
        degree: usize,
    },
    /// The coefficients are graded so widely that some root lies outside double
    /// precision's range (it overflows, or underflows past the digits the bound needs),
    /// or no power-of-two scaling of the variable brings them within it.
    #[error(
        "the roots of the degree-{degree} polynomial are out of double precision's range: its \
         coefficients are graded so widely that a root overflows or underflows"
    )]
    OutOfRange {
        /// The degree of the polynomial.
        degree: usize,
    },
}

// ---------------------------------------------------------------------------------------------
// Public entry points.

/// All roots of a real polynomial of any degree, coefficients highest power first.
///
/// Returns `coeffs.len() − 1` roots, exactly closed under conjugation and sorted by
/// [`sort_roots`]. Trailing zero coefficients give exact zero roots.
///
/// # Errors
///
/// [`RootError::NotFinite`] for a NaN or infinite coefficient, [`RootError::ZeroLeading`]
/// if `coeffs[0]` is 0 (an empty slice also counts), [`RootError::NoConvergence`] if no
/// method finds roots within [`BACKWARD_ERROR_BOUND`] (or a ratio a_k/a_0 overflows).
///
/// # References
///
/// Aberth 1973; Ehrlich 1967; Bini 1996 (see the module documentation).
pub fn roots(coeffs: &[f64]) -> Result<Vec<C64>, RootError> {
    if coeffs.is_empty() {
        return Err(RootError::ZeroLeading);
    }
    let n = coeffs.len() - 1;
    let mut monic = vec![0.0; n + 1];
    let (zeros, scale) = normalise(coeffs, &mut monic)?;
    let m = n - zeros;
    let c = &monic[..=m];
    let mut z = vec![C64::new(0.0, 0.0); n];
    let mut flags = vec![false; m];
    let mut hull = vec![0usize; m + 1];
    let mut logs = vec![0.0; m + 1];
    let mut radius = vec![0.0; m];
    let scratch = Scratch {
        flags: &mut flags,
        hull: &mut hull,
        logs: &mut logs,
        radius: &mut radius,
    };
    // Errors name the degree asked for, zero roots included.
    solve_general(c, &mut z[..m], scratch, true)
        .map_err(|_| RootError::NoConvergence { degree: n })?;
    unscale(c, &mut z[..m], scale, n)?;
    sort_roots(&mut z);
    Ok(z)
}

/// What [`solve7`] leaves besides the raw roots.
struct Solved7 {
    /// The number of nonzero roots m: they are the first m entries, the zeros follow.
    nonzero: usize,
    /// The monic coefficients of the nonzero-root part (the first m + 1), in w = z/2^k.
    monic: [f64; 8],
    /// k of [`normalise`]: the raw roots are those of `monic`, in w.
    scale: i32,
    /// From the fast kernel, the residual terms of the roots' inclusion radii and their
    /// first-order errors ([`aberth7`]).
    residual: Option<([f64; LANES], [f64; LANES])>,
    /// From the fast kernel, [`distance_products7`] of the roots.
    products: Option<[f64; LANES]>,
}

/// Solve the degree-7 `coeffs` into `z` (unsorted, raw).
#[inline(always)]
fn solve7<const RADII: bool>(coeffs: &[f64; 8], z: &mut [C64; 7]) -> Result<Solved7, RootError> {
    let mut monic = [0.0; 8];
    let (zeros, scale) = normalise(coeffs, &mut monic)?;
    let m = 7 - zeros;
    // The kernel's approximate logarithms need a normal constant term.
    if m == 7 && monic[7].abs() >= f64::MIN_POSITIVE {
        let mut xs = [0.0; LANES];
        let mut ys = [0.0; LANES];
        initial_guesses7(&monic, &mut xs, &mut ys);
        let residual = aberth7(&monic, &mut xs, &mut ys);
        // Approximations that coincide exactly no longer repel (the sums skip them), so
        // the iteration can settle with a root missing, as at a triple complex pair;
        // then the general path starts again.
        if let Some(residual) = residual {
            // λp needs only the coincidence test.
            let products = if RADII {
                distance_products7(&xs, &ys)
            } else {
                None
            };
            if products.is_some() || !coinciding7(&xs, &ys) {
                for (i, zi) in z.iter_mut().enumerate() {
                    *zi = C64::new(xs[i], ys[i]);
                }
                return Ok(Solved7 {
                    nonzero: m,
                    monic,
                    scale,
                    residual: Some(residual),
                    products,
                });
            }
        }
    }
    if !RADII {
        // λp takes the general path's verified roots as they are, without symmetry.
        solve_general7(&monic[..=m], &mut z[..m], false)?;
    }
    Ok(Solved7 {
        nonzero: m,
        monic,
        scale,
        residual: None,
        products: None,
    })
}

/// [`solve_general`] on the nonzero-root part of a degree-7 problem, with fixed scratch.
/// Out of line: the degree-7 entry points reach it only when the kernel fails.
#[cold]
#[inline(never)]
fn solve_general7(c: &[f64], z: &mut [C64], symmetric: bool) -> Result<(), RootError> {
    let m = z.len();
    let mut flags = [false; 7];
    let mut hull = [0usize; 8];
    let mut logs = [0.0; 8];
    let mut radius = [0.0; 7];
    let scratch = Scratch {
        flags: &mut flags[..m],
        hull: &mut hull[..=m],
        logs: &mut logs[..=m],
        radius: &mut radius[..m],
    };
    // Errors name the degree asked for (7), zero roots included.
    solve_general(c, z, scratch, symmetric).map_err(|_| RootError::NoConvergence { degree: 7 })
}

/// The 7 roots of a real degree-7 polynomial, coefficients highest power first; as
/// [`roots`], without heap allocation.
///
/// # Errors
///
/// As [`roots`].
///
/// # References
///
/// Aberth 1973; Ehrlich 1967; Bini 1996 (see the module documentation).
pub fn roots7(coeffs: &[f64; 8]) -> Result<[C64; 7], RootError> {
    let mut z = [C64::new(0.0, 0.0); 7];
    let Solved7 {
        nonzero: m,
        monic,
        scale,
        residual,
        products,
    } = solve7::<true>(coeffs, &mut z)?;
    let (c, nonzero) = (&monic[..=m], &mut z[..m]);
    let mut radius = [0.0; LANES];
    let kernel = match (residual, products) {
        // The kernel's last sweep already evaluated p and S at these roots.
        (Some((r, _)), Some(d2)) => {
            for i in 0..LANES {
                let ri = 7.0 * r[i] / d2[i].sqrt();
                radius[i] = if ri.is_finite() { ri } else { f64::INFINITY };
            }
            true
        }
        (Some((r, _)), None) => {
            inclusion_radii(nonzero, |i| r[i], &mut radius[..7]);
            true
        }
        _ => false,
    };
    let verified = kernel && {
        if radius[..7].iter().any(|r| !r.is_finite()) {
            robust_radii(c, nonzero, &mut radius[..7]);
        }
        let mut flags = [false; 7];
        symmetrize(c, nonzero, &radius[..7], &mut flags);
        polish(c, nonzero);
        verified7(&monic, nonzero)
    };
    if !verified {
        solve_general7(c, nonzero, true)?;
    }
    unscale(c, nonzero, scale, 7)?;
    // The zero roots, if any, take their place among the real ones.
    sort_closed(&mut z);
    Ok(z)
}

/// The largest real part among the roots of a real degree-7 polynomial (λp of the
/// characteristic polynomial of Eq. 29), coefficients highest power first.
///
/// The fast path: the Aberth iteration alone, without symmetrisation, polishing or
/// sorting, whenever the roots' first-order errors ρ = (|p| + ε S)/|p'| settle λp to
/// within [`LAMBDA_P_TOLERANCE`] of itself: every root that may be the rightmost
/// (Re z + ρ ≥ max Re z − ρ) has ρ ≤ 1e-10 |λp|. Otherwise (λp near 0 against the
/// roots' size, or ill-conditioned rightmost roots, as at r3T = 3e12 where the unpolished
/// real part of a root of modulus 1.3e6 came out +1.5e-5 for −3.2e-17) those roots take
/// Newton steps with the compensated Horner scheme, as [`roots7`] polishes them; and if
/// that does not settle λp either (clusters), it is the largest real part of
/// `roots7(coeffs)`. Either way it agrees with `roots7` to about 1e-10 of |λp|.
///
/// # Errors
///
/// As [`roots`].
pub fn lambda_p_of_polynomial(coeffs: &[f64; 8]) -> Result<f64, RootError> {
    let mut z = [C64::new(0.0, 0.0); 7];
    let Solved7 {
        nonzero: m,
        monic,
        scale,
        residual,
        ..
    } = solve7::<false>(coeffs, &mut z)?;
    let c = &monic[..=m];
    // In w = z/2^k: the test is relative, so the scale does not matter. Zero roots
    // (the entries past m) are exact.
    let mut radius = [0.0; 7];
    match residual {
        Some((_, error)) => radius.copy_from_slice(&error[..7]),
        None => {
            // The general path (rare): the rigorous inclusion radius.
            for i in 0..m {
                radius[i] = evaluate_scaled(c, z[i]).newton_radius;
            }
        }
    }
    if !settles_lambda_p(&z, &radius) && !refine_rightmost(c, &mut z[..m], &mut radius[..m], 7) {
        return polished_lambda_p(coeffs);
    }
    unscale(c, &mut z[..m], scale, 7)?;
    // Any zero roots (trailing entries) count too.
    Ok(z.iter().fold(f64::NEG_INFINITY, |m, w| m.max(w.re)))
}

/// The largest real part among the roots of a real polynomial of any degree, coefficients
/// highest power first: [`lambda_p_of_polynomial`] for degree 7, the same fast path
/// monomorphised for degrees 8 and 9 (within [`LAMBDA_P_TOLERANCE`] of |λp|, as there),
/// otherwise the largest real part of [`roots`].
///
/// # Errors
///
/// As [`roots`].
pub fn lambda_p_of_coefficients(coeffs: &[f64]) -> Result<f64, RootError> {
    if let Ok(c) = <&[f64; 8]>::try_from(coeffs) {
        return lambda_p_of_polynomial(c);
    }
    if let Ok(c) = <&[f64; 9]>::try_from(coeffs) {
        return lambda_p_fast::<9, 8>(c);
    }
    if let Ok(c) = <&[f64; 10]>::try_from(coeffs) {
        return lambda_p_fast::<10, 12>(c);
    }
    general_lambda_p(coeffs)
}

/// How closely [`lambda_p_of_polynomial`]'s fast path must settle λp, relative to |λp|.
pub const LAMBDA_P_TOLERANCE: f64 = 1e-10;

/// Whether the roots `z` with error bounds `radius` settle λp = max Re z to within
/// [`LAMBDA_P_TOLERANCE`]: every root that may be the rightmost (Re z + ρ ≥ max(Re z − ρ))
/// has ρ ≤ the tolerance times |λp|.
#[inline(always)]
fn settles_lambda_p(z: &[C64], radius: &[f64]) -> bool {
    let n = z.len();
    let lp = z.iter().fold(f64::NEG_INFINITY, |a, w| a.max(w.re));
    let lower = (0..n).fold(f64::NEG_INFINITY, |a, i| a.max(z[i].re - radius[i]));
    (0..n).all(|i| z[i].re + radius[i] < lower || radius[i] <= LAMBDA_P_TOLERANCE * lp.abs())
}

/// Newton steps with the compensated Horner scheme ([`compensated_horner`]) on the roots
/// of the monic `c` that may be the rightmost, at most [`POLISH_LANES`] of them (a root
/// below the axis as its conjugate); their errors become the compensated residual's.
/// Whether that settles λp ([`settles_lambda_p`], the zero roots past `z` included).
#[cold]
#[inline(never)]
fn refine_rightmost(c: &[f64], z: &mut [C64], radius: &mut [f64], degree: usize) -> bool {
    const N: usize = POLISH_LANES;
    let m = z.len();
    if m == 0 {
        return true;
    }
    let lower = (0..m).fold(f64::NEG_INFINITY, |a, i| a.max(z[i].re - radius[i]));
    let mut lanes = [usize::MAX; N];
    let mut k = 0;
    for i in 0..m {
        if z[i].re + radius[i] >= lower || !radius[i].is_finite() {
            if k == N {
                return false;
            }
            lanes[k] = i;
            k += 1;
        }
    }
    let (mut x, mut y) = ([0.0; N], [0.0; N]);
    for l in 0..N {
        let w = z[lanes[l].min(m - 1)];
        (x[l], y[l]) = (w.re, w.im.abs());
    }
    // One step: the kernel's roots are within ρ, so Newton's quadratic convergence leaves
    // the compensated residual's error, which the evaluation after it bounds.
    {
        let [pr, pi, dr, di] = compensated_horner(c, &x, &y);
        for l in 0..N {
            let step = div_safe(C64::new(pr[l], pi[l]), C64::new(dr[l], di[l]));
            if step.re.is_finite() && step.im.is_finite() {
                x[l] -= step.re;
                y[l] -= step.im;
            }
        }
    }
    let [pr, pi, dr, di] = compensated_horner(c, &x, &y);
    // The compensated residual is within ε|p| + γ²S of p, γ = (4n + 2)ε (Graillat and
    // Ménissier-Morain 2008); an ulp of Re z bounds the rounding of the root itself.
    let gamma = (4 * m + 2) as f64 * f64::EPSILON;
    for l in 0..k {
        let i = lanes[l];
        let r = x[l].hypot(y[l]);
        let size = c.iter().fold(0.0, |s, a| s * r + a.abs());
        let p = pr[l].hypot(pi[l]) * (1.0 + f64::EPSILON) + gamma * gamma * size;
        z[i] = C64::new(x[l], y[l]);
        radius[i] = p / dr[l].hypot(di[l]) + f64::EPSILON * x[l].abs();
    }
    let mut all = [C64::new(0.0, 0.0); FAST_MAX_DEGREE];
    let mut rad = [0.0; FAST_MAX_DEGREE];
    all[..m].copy_from_slice(z);
    rad[..m].copy_from_slice(radius);
    settles_lambda_p(&all[..degree], &rad[..degree])
}

/// λp of a real polynomial of degree 8 or 9 (coefficients highest power first, M of them,
/// one more than the degree) in L lanes: the fast path of [`lambda_p_of_polynomial`] for the lagged
/// polynomials (docs/theory.md §5.6), the same kernel monomorphised for the degree. Where
/// the kernel does not converge, or its roots do not settle λp after the compensated
/// Newton step, it is the largest real part of [`roots`].
#[inline(always)]
fn lambda_p_fast<const M: usize, const L: usize>(coeffs: &[f64; M]) -> Result<f64, RootError> {
    lambda_p_seeded::<M, L>(coeffs, None)
}

/// [`lambda_p_fast`], started, when `near` is given, from the Newton-polygon points of the
/// degree-7 polynomial `near.0` and the real points `near.1` (one per degree past 7) instead
/// of the polygon of `coeffs` itself.
#[inline(always)]
fn lambda_p_seeded<const M: usize, const L: usize>(
    coeffs: &[f64; M],
    near: Option<(&[f64; 8], &[f64])>,
) -> Result<f64, RootError> {
    let n = M - 1;
    let mut monic = [0.0; M];
    let (zeros, scale) = normalise(coeffs, &mut monic)?;
    let mut z = [C64::new(0.0, 0.0); L];
    let mut radius = [0.0; L];
    // The kernel's approximate logarithms need a normal constant term (so no zero roots).
    if zeros == 0 && monic[n].abs() >= f64::MIN_POSITIVE {
        let mut xs = [0.0; L];
        let mut ys = [0.0; L];
        if !near.is_some_and(|(q, seeds)| seed_guesses(q, seeds, scale, &mut xs, &mut ys)) {
            initial_guesses_fast(&monic, &mut xs, &mut ys);
        }
        if let Some((_, error)) = aberth_fast(&monic, &mut xs, &mut ys) {
            if !coinciding_fast(n, &xs, &ys) {
                for i in 0..n {
                    z[i] = C64::new(xs[i], ys[i]);
                    radius[i] = error[i];
                }
                let c = &monic[..];
                let settled = settles_lambda_p(&z[..n], &radius[..n])
                    || refine_rightmost(c, &mut z[..n], &mut radius[..n], n);
                if settled {
                    unscale(c, &mut z[..n], scale, n)?;
                    return Ok(z[..n].iter().fold(f64::NEG_INFINITY, |m, w| m.max(w.re)));
                }
            }
        }
    }
    general_lambda_p(coeffs)
}

/// Starting points in w = z/2^`scale`: those of [`initial_guesses7`] for the degree-7 `q`,
/// then the real `seeds`, each a little off the axis (a real start of a real polynomial
/// stays real under the iteration, and a seed may have to pair up). False, leaving the
/// arrays as they are, if `q` does not suit the kernel (zero roots, a scaled form).
#[inline(always)]
fn seed_guesses<const L: usize>(
    q: &[f64; 8],
    seeds: &[f64],
    scale: i32,
    xs: &mut [f64; L],
    ys: &mut [f64; L],
) -> bool {
    let mut monic = [0.0; 8];
    match normalise(q, &mut monic) {
        Ok((0, 0)) if monic[7].abs() >= f64::MIN_POSITIVE && seeds.len() + 7 <= L => {}
        _ => return false,
    }
    let (mut x7, mut y7) = ([0.0; LANES], [0.0; LANES]);
    initial_guesses7(&monic, &mut x7, &mut y7);
    let unit = libm::scalbn(1.0, -scale);
    for i in 0..7 {
        xs[i] = x7[i] * unit;
        ys[i] = y7[i] * unit;
    }
    for (k, &s) in seeds.iter().enumerate() {
        if !s.is_finite() {
            return false;
        }
        // Apart from each other, in case two seeds are equal.
        let w = s * unit * (1.0 + 0.01 * k as f64);
        xs[7 + k] = w;
        ys[7 + k] = 0.01 * w.abs();
    }
    for i in 7 + seeds.len()..L {
        xs[i] = 0.0;
        ys[i] = 0.0;
    }
    true
}

/// λp of a real polynomial `coeffs` (highest power first) of degree 7 + `seeds.len()` ≤ 9
/// whose roots lie near those of the degree-7 `near` and near the real points `seeds`: the
/// lagged characteristic polynomial, near the quasi-steady one and −1/τ_j
/// (docs/theory.md §5.6). The Aberth iteration of [`lambda_p_of_coefficients`] started
/// there rather than from the Newton polygon of `coeffs`, whose circles merge a lag's root
/// with a mode of similar size; the same checks and fallbacks, so the same contract.
///
/// # Errors
///
/// As [`roots`].
pub fn lambda_p_near(coeffs: &[f64], near: &[f64; 8], seeds: &[f64]) -> Result<f64, RootError> {
    if let (Ok(c), 1) = (<&[f64; 9]>::try_from(coeffs), seeds.len()) {
        return lambda_p_seeded::<9, 8>(c, Some((near, seeds)));
    }
    if let (Ok(c), 2) = (<&[f64; 10]>::try_from(coeffs), seeds.len()) {
        return lambda_p_seeded::<10, 12>(c, Some((near, seeds)));
    }
    lambda_p_of_coefficients(coeffs)
}

/// λp from [`roots`]: the last resort of [`lambda_p_fast`], out of line.
#[cold]
#[inline(never)]
fn general_lambda_p(coeffs: &[f64]) -> Result<f64, RootError> {
    Ok(roots(coeffs)?
        .iter()
        .fold(f64::NEG_INFINITY, |a, w| a.max(w.re)))
}

/// λp from [`roots7`]: the fast path's last resort, out of line.
#[cold]
#[inline(never)]
fn polished_lambda_p(coeffs: &[f64; 8]) -> Result<f64, RootError> {
    Ok(roots7(coeffs)?
        .iter()
        .fold(f64::NEG_INFINITY, |a, w| a.max(w.re)))
}

/// The eigenvalues of the balanced companion matrix, by nalgebra's real Schur form: an
/// independent route to the roots, for checks. Unsorted; coefficients highest power first.
///
/// # Errors
///
/// As [`roots`].
#[cfg(any(test, feature = "testing"))]
pub fn companion_eigenvalues(coeffs: &[f64]) -> Result<Vec<C64>, RootError> {
    if coeffs.is_empty() {
        return Err(RootError::ZeroLeading);
    }
    let n = coeffs.len() - 1;
    let mut monic = vec![0.0; n + 1];
    let (zeros, scale) = normalise(coeffs, &mut monic)?;
    let m = n - zeros;
    let mut z = vec![C64::new(0.0, 0.0); n];
    if m > 0 && !companion_schur(&monic[..=m], &mut z[..m]) {
        return Err(RootError::NoConvergence { degree: n });
    }
    for w in &mut z[..m] {
        *w = C64::new(libm::scalbn(w.re, scale), libm::scalbn(w.im, scale));
    }
    Ok(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sweeps the Aberth iteration takes from the Newton-polygon start (monic input).
    pub(super) fn sweeps(c: &[f64]) -> Option<usize> {
        let n = c.len() - 1;
        let mut z = vec![C64::new(0.0, 0.0); n];
        initial_guesses(c, &mut z, &mut vec![0; n + 1], &mut vec![0.0; n + 1]);
        aberth_sweeps(c, &mut z, &mut vec![false; n], MAX_ABERTH_SWEEPS)
    }

    #[test]
    fn the_iteration_converges_without_the_fallback() {
        // Every test polynomial of these tests, including the multiple roots: the Schur
        // fallback must stay a fallback.
        let cases: Vec<Vec<f64>> = vec![
            from_roots(&[-0.5, 2.0, -3.0], &[(-0.1, 1.5), (0.3, 0.2)]),
            from_roots(&[1.0, 1.0, -2.0, 0.5, 0.5], &[(0.0, 1.0)]),
            from_roots(&[-3.0, 1.0, -0.25], &[(-0.1, 1.0), (-0.1, 1.0)]),
            from_roots(&[0.7, 0.7, 0.7, -1.0, 0.1], &[(0.2, 0.9)]),
            from_roots(&[1.0 + 1e-4, 1.0 - 1e-4, -2.0, 4.0, -0.6], &[(0.3, 1e-4)]),
            from_roots(&[1.0 + 1e-9, 1.0 - 1e-9, -2.0, 3.0, -0.1, 0.5, 0.25], &[]),
            from_roots(
                &[-0.0026, 150.0, -40.0],
                &[(-4e-5, 1.744), (-0.0134, 0.208)],
            ),
        ];
        for c in cases {
            let n = sweeps(&c);
            assert!(n.is_some_and(|n| n <= 40), "{n:?} sweeps for {c:?}");
            let c7: [f64; 8] = c.try_into().unwrap();
            let (mut xs, mut ys) = ([0.0; LANES], [0.0; LANES]);
            initial_guesses7(&c7, &mut xs, &mut ys);
            assert!(aberth7(&c7, &mut xs, &mut ys).is_some(), "kernel on {c7:?}");
        }
    }

    /// Coefficients (highest first) of Π (z − r) for real roots and pairs a ± bi.
    fn from_roots(real: &[f64], pairs: &[(f64, f64)]) -> Vec<f64> {
        let mut c = vec![1.0];
        let mul = |c: &mut Vec<f64>, f: &[f64]| {
            let mut out = vec![0.0; c.len() + f.len() - 1];
            for (i, a) in c.iter().enumerate() {
                for (j, b) in f.iter().enumerate() {
                    out[i + j] += a * b;
                }
            }
            *c = out;
        };
        for &r in real {
            mul(&mut c, &[1.0, -r]);
        }
        for &(a, b) in pairs {
            mul(&mut c, &[1.0, -2.0 * a, a * a + b * b]);
        }
        c
    }

    /// For degree 7: the fast kernel (roots7) agrees with the general path to within `tol`.
    fn check7(c: &[f64], z: &[C64], tol: f64) {
        if c.len() != 8 {
            return;
        }
        let c7: [f64; 8] = c.try_into().unwrap();
        let z7 = roots7(&c7).unwrap();
        assert_conjugate_closed(&z7);
        assert!(max_error(&z7, z) < tol, "{z7:?} vs {z:?}");
        let lp = lambda_p_of_polynomial(&c7).unwrap();
        let want = z.iter().map(|w| w.re).fold(f64::NEG_INFINITY, f64::max);
        assert!((lp - want).abs() < tol, "{lp} vs {want}");
    }

    fn assert_conjugate_closed(z: &[C64]) {
        let mut i = 0;
        while i < z.len() {
            if z[i].im == 0.0 {
                i += 1;
                continue;
            }
            assert!(z[i].im > 0.0, "{z:?}");
            assert_eq!(z[i + 1], z[i].conj(), "{z:?}");
            i += 2;
        }
    }

    /// Distance from each expected root to the nearest computed one.
    fn max_error(z: &[C64], expected: &[C64]) -> f64 {
        expected
            .iter()
            .map(|e| z.iter().map(|w| abs(*w - *e)).fold(f64::INFINITY, f64::min))
            .fold(0.0, f64::max)
    }

    /// The expected error of an m-fold root r of p = (z − r)^m q: a residual at the stopping
    /// level δp = 4nε S(|r|) moves it by about (δp/|q(r)|)^{1/m}; twice that is the bound.
    /// `others` lists the roots of q.
    fn multiple_root_tol(c: &[f64], r: C64, m: i32, others: &[C64]) -> f64 {
        let n = c.len() - 1;
        let s = c.iter().fold(0.0, |s, a| s * abs(r) + a.abs());
        let q: f64 = others.iter().map(|w| abs(r - *w)).product();
        2.0 * (residual_tolerance(n) * s / q).powf(1.0 / f64::from(m))
    }

    #[test]
    fn simple_roots_are_accurate_sorted_and_conjugate() {
        let c = from_roots(&[-0.5, 2.0, -3.0], &[(-0.1, 1.5), (0.3, 0.2)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
        let expected = [
            C64::new(-0.1, 1.5),
            C64::new(-0.1, -1.5),
            C64::new(0.3, 0.2),
            C64::new(0.3, -0.2),
            C64::new(2.0, 0.0),
            C64::new(-0.5, 0.0),
            C64::new(-3.0, 0.0),
        ];
        // Well-separated simple roots of modulus ≲ 3, polished with the compensated
        // scheme: a few ulps (the coefficients themselves carry ~1e-16 relative error).
        for (w, e) in z.iter().zip(&expected) {
            assert!(abs(*w - *e) < 1e-14, "{w} vs {e}");
        }
        check7(&c, &z, 1e-14);
        let c7: [f64; 8] = c.try_into().unwrap();
        assert!((lambda_p_of_polynomial(&c7).unwrap() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn polishing_reaches_the_exact_roots_of_exact_coefficients() {
        // Π (z − k), k = 1..7: integer coefficients, exact in f64, and roots conditioned
        // badly enough (up to ~1e4) that a backward-stable root alone is off by ~1e-12.
        let c = from_roots(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0], &[]);
        assert!(c.iter().all(|a| a.fract() == 0.0));
        let c7: [f64; 8] = c.clone().try_into().unwrap();
        let z = roots7(&c7).unwrap();
        for (w, k) in z.iter().zip((1..=7).rev()) {
            // The compensated residual is exact to about u² here, so Newton lands within
            // an ulp or two of the integer.
            assert!(
                abs(*w - C64::new(k as f64, 0.0)) <= 4.0 * f64::EPSILON * k as f64,
                "{w}"
            );
        }
        // Without the polish (the λp fast path) the largest root is measurably worse.
        let raw = lambda_p_of_polynomial(&c7).unwrap();
        assert!((raw - 7.0).abs() > 16.0 * f64::EPSILON * 7.0, "{raw}");
    }

    #[test]
    fn a_triple_complex_pair_keeps_all_its_roots() {
        // About (z + 0.39947)(z² + 0.4785)³: two kernel lanes used to settle on the same
        // real root, one approximation of the triple pair went missing, and symmetrisation
        // made it a spurious real root with backward error 1.
        let c = [
            1.0,
            0.3994742647157299,
            1.4354933605776936,
            0.5734426547210862,
            0.6868803960875468,
            0.274391041174722,
            0.1095569164549611,
            0.04376516864536823,
        ];
        let z = roots7(&c).unwrap();
        assert_conjugate_closed(&z);
        assert_eq!(z.iter().filter(|w| w.im == 0.0).count(), 1, "{z:?}");
        for w in &z {
            assert!(
                backward_error(&c, *w) < 1e-13,
                "{w}: {}",
                backward_error(&c, *w)
            );
        }
        // A triple root is found to about ε^(1/3) of its size.
        for w in &z[..6] {
            assert!((abs(*w) - 0.4785_f64.sqrt()).abs() < 1e-4, "{w}");
        }
    }

    #[test]
    fn extreme_coefficients_give_finite_roots_or_an_error() {
        // Found by randomised reviews: the first two made nalgebra's balancing loop forever
        // (an infinite monic coefficient, squared norms that overflowed); the third
        // returned infinite roots.
        let cases = [
            // Here a_1/a_0 overflows: nalgebra's balancing of the infinite entry hung.
            [
                2.578828171056816e-146,
                2.3616596644256833e104,
                9.011255539253459e-32,
                -3.346624586358535e58,
                1.699904697307038e-252,
                -1.1281238428904668e-88,
                -1.4668478418313726e238,
                3.165939426077914e103,
            ],
            [
                -2.282629581342782e-137,
                1.5208250618004949e26,
                -1.3803877256177769e-74,
                4.561979534581169e74,
                5.899710898370539e108,
                -9.179180362173325e46,
                -3.93214026268408e-53,
                1.214549159302288e124,
            ],
            [
                -5.349151389261472e-10,
                3.7332811264982564e-42,
                -1.2287633108557608e98,
                1.9008021878106203e-19,
                -5.795931031005081e-149,
                -7.567644910969177e-72,
                -5.873132720580461e-84,
                2.9576071480260266e84,
            ],
        ];
        let (send, receive) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for c in cases {
                send.send((roots7(&c), roots(&c), lambda_p_of_polynomial(&c)))
                    .unwrap();
            }
        });
        for _ in cases {
            let (z7, z, lp) = receive
                .recv_timeout(std::time::Duration::from_secs(60))
                .expect("the roots returned");
            for w in z7.iter().flatten().chain(z.iter().flatten()) {
                assert!(w.re.is_finite() && w.im.is_finite(), "{w}");
            }
            assert!(lp.map_or(true, f64::is_finite));
        }
    }

    #[test]
    fn a_tiny_complex_pair_is_not_taken_for_real() {
        // Issue 13: |Im| ≤ 1e-12 counted as real below |z| = 1 whatever the root's size, so
        // the pair ±1e-13 i of this graded polynomial (coefficients 3e-39 .. 1.6e4 after the
        // scale) came back as two real roots with backward error 1.
        let mut c = from_roots(&[-1e-3, -2e-3, -5e-3, -1e-2, -2e-2], &[(0.0, 1e-13)]);
        for a in &mut c {
            *a *= 16_248.0;
        }
        let c7: [f64; 8] = c.clone().try_into().unwrap();
        for z in [roots7(&c7).unwrap().to_vec(), roots(&c).unwrap()] {
            assert_conjugate_closed(&z);
            assert_eq!(z.iter().filter(|w| w.im != 0.0).count(), 2, "{z:?}");
            assert!((z[0] - C64::new(0.0, 1e-13)).norm() < 1e-27, "{z:?}");
            for w in &z {
                assert!(backward_error(&c, *w) <= BACKWARD_ERROR_BOUND, "{w}");
            }
        }
    }

    #[test]
    fn roots_past_the_squares_range_go_to_the_scaled_path() {
        // z⁷ − 1e100 z⁴ + 1: the kernel's |p|² overflowed at the large roots (1e233 there),
        // so its stopping test passed at the starting points; the scaled path finds them.
        let c = [1.0, 0.0, 0.0, -1e100, 0.0, 0.0, 0.0, 1.0];
        let (mut xs, mut ys) = ([0.0; LANES], [0.0; LANES]);
        initial_guesses7(&c, &mut xs, &mut ys);
        assert!(aberth7(&c, &mut xs, &mut ys).is_none());
        let z = roots7(&c).unwrap();
        assert!(verified(&c, &z));
        assert_eq!(z.iter().filter(|w| w.im != 0.0).count(), 4, "{z:?}");
        // The general path alone, without symmetry, also verifies.
        let mut raw = [C64::new(0.0, 0.0); 7];
        solve_general7(&c, &mut raw, false).unwrap();
        assert!(verified(&c, &raw));
    }

    #[test]
    fn double_and_triple_roots() {
        let one = C64::new(1.0, 0.0);
        let half = C64::new(0.5, 0.0);
        let (i, mi) = (C64::new(0.0, 1.0), C64::new(0.0, -1.0));
        let m2 = C64::new(-2.0, 0.0);
        // (z − 1)²(z − 0.5)²(z + 2)(z² + 1): two real double roots.
        let c = from_roots(&[1.0, 1.0, -2.0, 0.5, 0.5], &[(0.0, 1.0)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
        let tol1 = multiple_root_tol(&c, one, 2, &[half, half, m2, i, mi]);
        let tol2 = multiple_root_tol(&c, half, 2, &[one, one, m2, i, mi]);
        assert!(max_error(&z, &[one]) < tol1, "{tol1} {z:?}");
        assert!(max_error(&z, &[half]) < tol2, "{tol2} {z:?}");
        assert!(max_error(&z, &[m2, i]) < 1e-12);
        check7(&c, &z, tol1.max(tol2));
        // A double complex pair: (z² + 0.2z + 1.01)² (z + 3)(z − 1)(z + 0.25).
        let c = from_roots(&[-3.0, 1.0, -0.25], &[(-0.1, 1.0), (-0.1, 1.0)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
        let (p, pc) = (C64::new(-0.1, 1.0), C64::new(-0.1, -1.0));
        let others = [pc, pc, C64::new(-3.0, 0.0), one, C64::new(-0.25, 0.0)];
        let tol = multiple_root_tol(&c, p, 2, &others);
        assert!(max_error(&z, &[p, pc]) < tol, "{tol} {z:?}");
        check7(&c, &z, tol);
        // A triple root, (z − 0.7)³ (z + 1)(z² − 0.4z + 0.85)(z): ε^(1/3)-sized errors.
        let c = from_roots(&[0.7, 0.7, 0.7, -1.0, 0.0], &[(0.2, 0.9)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
        let r = C64::new(0.7, 0.0);
        let others = [
            C64::new(-1.0, 0.0),
            C64::new(0.0, 0.0),
            C64::new(0.2, 0.9),
            C64::new(0.2, -0.9),
        ];
        let tol = multiple_root_tol(&c, r, 3, &others);
        assert!(max_error(&z, &[r]) < tol, "{tol} {z:?}");
        assert!(z.iter().any(|w| w.norm() < 1e-300), "the exact zero root");
        check7(&c, &z, tol);
    }

    #[test]
    fn near_double_roots_split_correctly() {
        // Real roots 1 ± 1e-4 and a pair 0.3 ± 1e-4 i: close, but resolvable in double
        // precision, so they must come out real and complex respectively.
        let c = from_roots(&[1.0 + 1e-4, 1.0 - 1e-4, -2.0, 4.0, -0.6], &[(0.3, 1e-4)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
        let reals = z.iter().filter(|w| w.im == 0.0).count();
        assert_eq!(reals, 5, "{z:?}");
        // A root at distance d from its neighbour has error ≈ ε S / (|p'|) with |p'| ∝ d:
        // about 1e-12 here; 1e-10 leaves room for the scale of S.
        let e = max_error(
            &z,
            &[
                C64::new(1.0 + 1e-4, 0.0),
                C64::new(1.0 - 1e-4, 0.0),
                C64::new(0.3, 1e-4),
            ],
        );
        assert!(e < 1e-10, "{e} {z:?}");
        check7(&c, &z, 1e-10);
        // A sweep passing through a double root at 1: two reals 1 ± 1e-9, the double root,
        // and a pair 1 ± 1e-9 i. Separations below √ε are not resolvable: only the cluster
        // is determined, and the set must stay conjugate-closed and λp exact.
        let others: Vec<C64> = [-2.0, 3.0, -0.1, 0.5, 0.25]
            .iter()
            .map(|&x| C64::new(x, 0.0))
            .collect();
        for d in [1e-9, -1e-9, 0.0] {
            let (real, pairs) = if d < 0.0 {
                (vec![-2.0, 3.0, -0.1, 0.5, 0.25], vec![(1.0, -d)])
            } else {
                (vec![1.0 + d, 1.0 - d, -2.0, 3.0, -0.1, 0.5, 0.25], vec![])
            };
            let c = from_roots(&real, &pairs);
            let z = roots(&c).unwrap();
            assert_eq!(z.len(), 7);
            assert_conjugate_closed(&z);
            let tol = multiple_root_tol(&c, C64::new(1.0, 0.0), 2, &others);
            assert!(max_error(&z, &[C64::new(1.0, 0.0)]) < tol, "{tol} {z:?}");
            check7(&c, &z, tol);
            let c7: [f64; 8] = c.try_into().unwrap();
            // The rightmost root, 3, is simple and well separated.
            assert!((lambda_p_of_polynomial(&c7).unwrap() - 3.0).abs() < 1e-13);
        }
    }

    #[test]
    fn sorting_keeps_conjugates_adjacent() {
        let (a, b) = (C64::new(-0.1, 1.0), C64::new(0.2, 0.5));
        let mut z = [a, b.conj(), a, C64::new(1.0, 0.0), a.conj(), b, a.conj()];
        sort_roots(&mut z);
        let want = [a, a.conj(), a, a.conj(), b, b.conj(), C64::new(1.0, 0.0)];
        assert_eq!(z, want);
        // A double complex pair through the whole pipeline.
        let c = from_roots(&[2.0, -1.0, 0.5], &[(0.3, 0.7), (0.3, 0.7)]);
        let z = roots(&c).unwrap();
        assert_conjugate_closed(&z);
    }

    #[test]
    fn sorting_a_closed_set_agrees_with_the_general_sort() {
        // Ties in |Im| and in Re, a double pair, a double real root, zeros; and sets that
        // are not closed, which go to the general sort.
        let (a, b, d) = (C64::new(-0.1, 1.0), C64::new(0.2, 1.0), C64::new(0.2, 0.5));
        let r = |x: f64| C64::new(x, 0.0);
        let sets: [Vec<C64>; 7] = [
            vec![a, b.conj(), r(1.0), a.conj(), b, d, d.conj()],
            vec![r(0.0), a, r(-2.0), a.conj(), r(-2.0), a, a.conj()],
            vec![r(3.0), r(-1.0), r(0.0), r(0.0), r(5.0), r(-7.0), r(2.5)],
            vec![d.conj(), d],
            vec![a, b, r(1.0), a.conj(), b.conj(), d, d],
            vec![a, r(1.0), C64::new(-0.1, -0.9)],
            // Not closed bit for bit: −0 against +0.
            vec![r(-2.0), r(1.0), C64::new(-0.0, 1.0), C64::new(0.0, -1.0)],
        ];
        for set in sets {
            let (mut fast, mut general) = (set.clone(), set.clone());
            sort_closed(&mut fast);
            sort_roots(&mut general);
            assert_eq!(fast, general, "{set:?}");
        }
    }

    #[test]
    fn distance_products_give_the_radii_or_step_aside() {
        let mut xs = [0.5, -1.0, 2.0, 0.1, 0.1, -3.0, 7.0, 0.0];
        let mut ys = [0.0, 0.0, 0.0, 0.4, -0.4, 1.0, 0.0, 0.0];
        let z: Vec<C64> = (0..7).map(|i| C64::new(xs[i], ys[i])).collect();
        let d2 = distance_products7(&xs, &ys).unwrap();
        for i in 0..7 {
            let direct: f64 = (0..7)
                .filter(|&j| j != i)
                .map(|j| abs(z[i] - z[j]))
                .product();
            assert!((d2[i].sqrt() / direct - 1.0).abs() < 1e-14, "root {i}");
        }
        // Coinciding roots give a zero product, spread roots an overflow: both step aside
        // to the exact test and the scalar radii.
        let (x3, y3) = (xs[3], ys[3]);
        (xs[3], ys[3]) = (xs[0], ys[0]);
        assert!(distance_products7(&xs, &ys).is_none());
        assert!(coinciding7(&xs, &ys));
        (xs[3], ys[3]) = (x3, y3);
        xs[6] = 1e60;
        assert!(distance_products7(&xs, &ys).is_none());
        assert!(!coinciding7(&xs, &ys));
        // A partial product through the subnormals (1e-320) that comes back normal.
        let xs = [0.0, 1e-160, 1e3, 2e3, 3e3, 4e3, 5e3, 0.0];
        assert!(distance_products7(&xs, &[0.0; LANES]).is_none());
    }

    #[test]
    fn zero_roots_and_low_degrees() {
        let z = roots(&[2.0, -4.0, 0.0, 0.0]).unwrap();
        assert_eq!(
            z,
            vec![C64::new(2.0, 0.0), C64::new(0.0, 0.0), C64::new(0.0, 0.0)]
        );
        assert_eq!(roots(&[3.0]).unwrap(), vec![]);
        assert_eq!(roots(&[2.0, 1.0]).unwrap(), vec![C64::new(-0.5, 0.0)]);
        let z = roots(&[1.0, 0.0, 1.0]).unwrap();
        assert_eq!(z, vec![C64::new(0.0, 1.0), C64::new(0.0, -1.0)]);
        let c7 = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert!(lambda_p_of_polynomial(&c7).unwrap().abs() < 1e-300);
    }

    #[test]
    fn bad_coefficients_are_errors() {
        assert_eq!(roots(&[]), Err(RootError::ZeroLeading));
        assert_eq!(roots(&[0.0, 1.0]), Err(RootError::ZeroLeading));
        let e = roots7(&[1.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]).unwrap_err();
        assert!(e.to_string().contains("a[1] = NaN"), "{e}");
    }

    #[test]
    fn agrees_with_the_companion_matrix_and_is_backward_stable() {
        // Wide-spread moduli, like the characteristic polynomial (1e-3 .. 1e2).
        let c = from_roots(
            &[-0.0026, 150.0, -40.0],
            &[(-4e-5, 1.744), (-0.0134, 0.208)],
        );
        let z = roots(&c).unwrap();
        let mut e = companion_eigenvalues(&c).unwrap();
        let mut radius = [0.0; 7];
        inclusion_radii(&e, horner_residual(&c, &e), &mut radius);
        symmetrize(&c, &mut e, &radius, &mut [false; 7]);
        sort_roots(&mut e);
        for (a, b) in z.iter().zip(&e) {
            // Both are backward stable; the rightmost roots are well conditioned.
            assert!(abs(*a - *b) <= 1e-10 * abs(*b).max(1e-2), "{a} vs {b}");
        }
        for w in &z {
            assert!(backward_error(&c, *w) < 1e-14, "{w}");
        }
    }
}
