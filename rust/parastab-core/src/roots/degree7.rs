//! The fast path: structure-of-arrays Aberth in Jacobi form, for degree 7 (the quasi-steady
//! polynomial of Eq. 29) and 8 and 9 (with first-order lags), each monomorphised with its
//! own fixed arrays.

use super::*;

/// The range of a residual bound whose square is a normal number, so that the kernel's
/// squared comparisons |p|² ≤ bound² mean what they say.
pub(super) const SQUARE_SAFE_MIN: f64 = 1e-150;
/// See [`SQUARE_SAFE_MIN`].
pub(super) const SQUARE_SAFE_MAX: f64 = 1e150;

/// Lanes of the degree-7 kernel: 7 roots and one idle lane, so loops vectorise evenly.
pub(super) const LANES: usize = 8;

/// log2 x to within 0.09, from the exponent and mantissa bits (x > 0, normal).
#[inline(always)]
pub(super) fn log2_approx(x: f64) -> f64 {
    let bits = x.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as f64 - 1023.0;
    let mantissa = f64::from_bits((bits & 0x000f_ffff_ffff_ffff) | 0x3ff0_0000_0000_0000);
    exponent + (mantissa - 1.0)
}

/// 2^v to within 6% (the inverse of [`log2_approx`]), for |v| < 1000.
#[inline(always)]
pub(super) fn exp2_approx(v: f64) -> f64 {
    let e = v.floor();
    let f = v - e;
    f64::from_bits(((e + 1023.0) as u64) << 52) * (1.0 + f)
}

/// The largest degree of the fast path.
pub(super) const FAST_MAX_DEGREE: usize = 9;

/// Unit vectors for the fast path's starting points: `unity[m][i]` = e^{2πi·i/m} and
/// `offset[n][k]` = e^{i(2πk/n + 0.7)} for degree n, computed once.
pub(super) struct StartTable {
    unity: [[C64; FAST_MAX_DEGREE]; FAST_MAX_DEGREE + 1],
    offset: [[C64; FAST_MAX_DEGREE + 1]; FAST_MAX_DEGREE + 1],
}

pub(super) fn start_table() -> &'static StartTable {
    static TABLE: std::sync::OnceLock<StartTable> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let mut unity = [[C64::new(0.0, 0.0); FAST_MAX_DEGREE]; FAST_MAX_DEGREE + 1];
        for (m, row) in unity.iter_mut().enumerate().skip(1) {
            for (i, w) in row.iter_mut().enumerate().take(m) {
                let (s, c) = (2.0 * PI * i as f64 / m as f64).sin_cos();
                *w = C64::new(c, s);
            }
        }
        let mut offset = [[C64::new(0.0, 0.0); FAST_MAX_DEGREE + 1]; FAST_MAX_DEGREE + 1];
        for (n, row) in offset.iter_mut().enumerate().skip(1) {
            for (k, w) in row.iter_mut().enumerate() {
                let (s, c) = (2.0 * PI * k as f64 / n as f64 + START_ANGLE).sin_cos();
                *w = C64::new(c, s);
            }
        }
        StartTable { unity, offset }
    })
}

/// The Newton-polygon starting points of [`initial_guesses`] for a monic degree-7 `c` with
/// nonzero constant term, with approximate logarithms and a table of angles (only the
/// circles' sizes matter, to within a few per cent).
#[inline(always)]
pub(super) fn initial_guesses7(c: &[f64; 8], xs: &mut [f64; LANES], ys: &mut [f64; LANES]) {
    initial_guesses_fast(c, xs, ys);
}

/// [`initial_guesses7`] for a monic `c` of degree M − 1 ≤ [`FAST_MAX_DEGREE`] in L ≥ M − 1
/// lanes; the idle lanes are 0.
#[inline(always)]
pub(super) fn initial_guesses_fast<const M: usize, const L: usize>(
    c: &[f64; M],
    xs: &mut [f64; L],
    ys: &mut [f64; L],
) {
    let n = M - 1;
    let table = start_table();
    let mut logs = [0.0; M];
    for k in 0..M {
        let a = c[n - k].abs();
        // Zero (or subnormal) coefficients are off the hull.
        logs[k] = if a >= f64::MIN_POSITIVE {
            log2_approx(a)
        } else {
            f64::NEG_INFINITY
        };
    }
    let mut hull = [0usize; M];
    let h = upper_hull(&logs, &mut hull);
    let mut next = 0usize;
    for e in 0..h - 1 {
        let (k0, k1) = (hull[e], hull[e + 1]);
        let m = k1 - k0;
        let mut local = [C64::new(0.0, 0.0); 2];
        if dominant_roots(c, n, k0, m, &mut local) {
            for w in &local[..m] {
                xs[next] = w.re;
                ys[next] = w.im;
                next += 1;
            }
            continue;
        }
        let radius = exp2_approx(((logs[k0] - logs[k1]) / m as f64).clamp(-1000.0, 1000.0));
        let offset = table.offset[n][k0] * radius;
        for w in &table.unity[m][..m] {
            let z = offset * w;
            xs[next] = z.re;
            ys[next] = z.im;
            next += 1;
        }
    }
    for i in n..L {
        xs[i] = 0.0;
        ys[i] = 0.0;
    }
}

/// Aberth–Ehrlich sweeps in Jacobi form for a monic degree-7 `c`, the roots held as
/// separate real and imaginary arrays so that Horner's rule runs across all roots at once.
///
/// Each sweep evaluates p, p' and S(|z|) at every root, freezes the roots whose residual
/// has reached 4nε S(|z|) (as [`aberth`]), and moves the others by
/// p/(p' − p Σ_{j≠i} 1/(z_i − z_j)) computed from the previous sweep's roots. The sums
/// take each root z_j against all lanes at once, so every reciprocal is formed twice (once
/// per sign) but the loop runs in SIMD registers, which is the faster trade.
///
/// On convergence returns, from the last sweep, the terms of each root's inclusion radius,
/// |p(z_i)| + 4nε S(|z_i|), and its first-order error (|p(z_i)| + ε S(|z_i|))/|p'(z_i)|.
#[inline(always)]
pub(super) fn aberth7(
    c: &[f64; 8],
    xs: &mut [f64; LANES],
    ys: &mut [f64; LANES],
) -> Option<([f64; LANES], [f64; LANES])> {
    aberth_fast(c, xs, ys)
}

/// [`aberth7`] for a monic `c` of degree n = M − 1 in L ≥ n lanes (the idle lanes done).
#[inline(always)]
pub(super) fn aberth_fast<const M: usize, const L: usize>(
    c: &[f64; M],
    xs: &mut [f64; L],
    ys: &mut [f64; L],
) -> Option<([f64; L], [f64; L])> {
    let n = M - 1;
    let tol = residual_tolerance(n);
    let mut done = [false; L];
    for d in done.iter_mut().skip(n) {
        *d = true;
    }
    for _ in 0..MAX_ABERTH_SWEEPS {
        let mut pr = [1.0; L];
        let mut pi = [0.0; L];
        let mut dr = [0.0; L];
        let mut di = [0.0; L];
        let mut s = [1.0; L];
        let mut r = [0.0; L];
        for i in 0..L {
            r[i] = (xs[i] * xs[i] + ys[i] * ys[i]).sqrt();
        }
        for &a in &c[1..] {
            let aa = a.abs();
            for i in 0..L {
                let (x, y) = (xs[i], ys[i]);
                let ndr = dr[i] * x - di[i] * y + pr[i];
                let ndi = dr[i] * y + di[i] * x + pi[i];
                let npr = pr[i] * x - pi[i] * y + a;
                let npi = pr[i] * y + pi[i] * x;
                dr[i] = ndr;
                di[i] = ndi;
                pr[i] = npr;
                pi[i] = npi;
                s[i] = s[i] * r[i] + aa;
            }
        }
        let mut all = true;
        for i in 0..L {
            let bound = tol * s[i];
            done[i] |= pr[i] * pr[i] + pi[i] * pi[i] <= bound * bound;
            all &= done[i];
        }
        if all {
            // The squares decide only while bound² is a normal number: past that (roots or
            // coefficients beyond about 1e±150, where inf ≤ inf passed at the starting
            // points) the general path, which scales, takes over.
            let safe = s[..n]
                .iter()
                .all(|&s| (SQUARE_SAFE_MIN..=SQUARE_SAFE_MAX).contains(&(tol * s)));
            if !safe {
                return None;
            }
            return Some((
                std::array::from_fn(|i| (pr[i] * pr[i] + pi[i] * pi[i]).sqrt() + tol * s[i]),
                std::array::from_fn(|i| {
                    let p = (pr[i] * pr[i] + pi[i] * pi[i]).sqrt();
                    (p + f64::EPSILON * s[i]) / (dr[i] * dr[i] + di[i] * di[i]).sqrt()
                }),
            ));
        }
        // Σ_{j≠i} 1/(z_i − z_j); the j = i term has d² = 0 and is skipped.
        let mut sr = [0.0; L];
        let mut si = [0.0; L];
        for j in 0..n {
            for i in 0..L {
                let dx = xs[i] - xs[j];
                let dy = ys[i] - ys[j];
                let d2 = dx * dx + dy * dy;
                let q = if d2 > 0.0 { 1.0 / d2 } else { 0.0 };
                sr[i] += dx * q;
                si[i] -= dy * q;
            }
        }
        for i in 0..L {
            // step = p / (p' − p·Σ); frozen roots keep their place.
            let qr = dr[i] - (pr[i] * sr[i] - pi[i] * si[i]);
            let qi = di[i] - (pr[i] * si[i] + pi[i] * sr[i]);
            let inv = 1.0 / (qr * qr + qi * qi);
            let x = xs[i] - (pr[i] * qr + pi[i] * qi) * inv;
            let y = ys[i] - (pi[i] * qr - pr[i] * qi) * inv;
            // If p' − pΣ vanished, nudge off the bad point.
            let ok = x.is_finite() && y.is_finite();
            let nudge = 1e-3 * (1.0 + r[i]);
            let (x, y) = if ok {
                (x, y)
            } else {
                (xs[i] + nudge, ys[i] + nudge)
            };
            xs[i] = if done[i] { xs[i] } else { x };
            ys[i] = if done[i] { ys[i] } else { y };
        }
    }
    None
}

/// Whether two of the kernel's seven roots coincide exactly (squared distance 0), tested
/// lane-wise so that it runs in SIMD registers.
#[inline(always)]
pub(super) fn coinciding7(xs: &[f64; LANES], ys: &[f64; LANES]) -> bool {
    coinciding_fast(7, xs, ys)
}

/// [`coinciding7`] for the first `n` of L lanes.
#[inline(always)]
pub(super) fn coinciding_fast<const L: usize>(n: usize, xs: &[f64; L], ys: &[f64; L]) -> bool {
    // Each root is at distance 0 from itself; a second 0 is a coincidence.
    let mut zeros = [0.0; L];
    for j in 0..n {
        for i in 0..L {
            let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
            zeros[i] += if dx * dx + dy * dy == 0.0 { 1.0 } else { 0.0 };
        }
    }
    zeros[..n].iter().any(|&k| k > 1.0)
}

/// Π_{j≠i} |z_i − z_j|² for each of the kernel's seven roots, lane-wise, if every product
/// and partial product is a normal number: then no two roots coincide, and the products
/// give the inclusion radii with one square root each. `None` if one underflows or
/// overflows.
#[inline(always)]
pub(super) fn distance_products7(xs: &[f64; LANES], ys: &[f64; LANES]) -> Option<[f64; LANES]> {
    let mut prod = [1.0; LANES];
    // Every partial product must stay normal too: one that passed through the subnormals
    // has lost precision.
    let mut normal = [true; LANES];
    for j in 0..7 {
        for i in 0..LANES {
            let (dx, dy) = (xs[i] - xs[j], ys[i] - ys[j]);
            prod[i] *= if i == j { 1.0 } else { dx * dx + dy * dy };
            normal[i] &= (f64::MIN_POSITIVE..=f64::MAX).contains(&prod[i]);
        }
    }
    normal[..7].iter().all(|&ok| ok).then_some(prod)
}
