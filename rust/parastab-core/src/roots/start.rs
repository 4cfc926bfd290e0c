//! Starting points from the Newton polygon of the coefficients.

use super::*;

/// The small rotation applied to the closed-form starting points, so that the starting set
/// is not exactly conjugate-symmetric (a symmetric set cannot split a pair into two real
/// roots except through rounding noise).
pub(super) const START_TWIST: C64 = C64::new(0.999_95, 0.01);

/// Starting points for a hull edge of one or two roots: the roots of the edge's own terms,
/// a_{k+m} z^m + … + a_k (m ≤ 2), which dominate p on the edge's circle. They carry the
/// angles as well as the size, so a well-separated problem starts within a few per cent.
/// `c` is highest power first, of degree `n`; returns false for m > 2.
#[inline(always)]
pub(super) fn dominant_roots(c: &[f64], n: usize, k0: usize, m: usize, out: &mut [C64]) -> bool {
    let a = |power: usize| c[n - power];
    match m {
        1 => {
            out[0] = C64::new(-a(k0) / a(k0 + 1), 0.0) * START_TWIST;
            true
        }
        2 => {
            let (qa, qb, qc) = (a(k0 + 2), a(k0 + 1), a(k0));
            let disc = qb * qb - 4.0 * qa * qc;
            if disc < 0.0 {
                let re = -qb / (2.0 * qa);
                let im = (-disc).sqrt() / (2.0 * qa).abs();
                out[0] = C64::new(re, im) * START_TWIST;
                out[1] = C64::new(re, -im) * START_TWIST;
            } else {
                // The stable pair of formulas; q ≠ 0 because qa qc ≠ 0 or qb ≠ 0.
                let q = -0.5 * (qb + disc.sqrt().copysign(qb));
                out[0] = C64::new(q / qa, 0.0) * START_TWIST;
                out[1] = C64::new(qc / q, 0.0) * START_TWIST;
            }
            true
        }
        _ => false,
    }
}

/// The upper convex hull of the points (k, logs\[k\]) with finite logs, by Andrew's monotone
/// chain: its vertices in `hull`, their count returned (both ends must be finite).
#[inline(always)]
pub(super) fn upper_hull(logs: &[f64], hull: &mut [usize]) -> usize {
    let mut h = 0usize;
    for (k, &log) in logs.iter().enumerate() {
        if !log.is_finite() {
            continue;
        }
        while h >= 2 {
            let (k1, k2) = (hull[h - 2], hull[h - 1]);
            // Drop k2 if it lies on or below the chord from k1 to k.
            let cross =
                (k2 - k1) as f64 * (log - logs[k1]) - (k - k1) as f64 * (logs[k2] - logs[k1]);
            if cross >= 0.0 {
                h -= 1;
            } else {
                break;
            }
        }
        hull[h] = k;
        h += 1;
    }
    h
}

/// Starting points from the Newton polygon of the coefficients (Bini 1996).
///
/// The upper convex hull of the points (k, ln|a_k|), with a_k the coefficient of z^k, splits
/// the degree into groups; the group of an edge from k to k + m gets m points on the circle
/// of radius (|a_k|/|a_{k+m}|)^{1/m}, where roots of that size concentrate; edges of one or
/// two roots use [`dominant_roots`] instead. `c` is monic and its constant term nonzero.
/// `hull` and `logs` are scratch of length n + 1.
pub(super) fn initial_guesses(c: &[f64], z: &mut [C64], hull: &mut [usize], logs: &mut [f64]) {
    let n = z.len();
    for k in 0..=n {
        let a = c[n - k].abs();
        logs[k] = if a > 0.0 { a.ln() } else { f64::NEG_INFINITY };
    }
    let h = upper_hull(&logs[..=n], hull);
    let mut next = 0usize;
    for e in 0..h - 1 {
        let (k0, k1) = (hull[e], hull[e + 1]);
        let m = k1 - k0;
        if dominant_roots(c, n, k0, m, &mut z[next..]) {
            next += m;
            continue;
        }
        let radius = ((logs[k0] - logs[k1]) / m as f64).exp();
        let offset = 2.0 * PI * k0 as f64 / n as f64 + START_ANGLE;
        for i in 0..m {
            let (s, co) = (2.0 * PI * i as f64 / m as f64 + offset).sin_cos();
            z[next] = C64::new(radius * co, radius * s);
            next += 1;
        }
    }
}

// ---------------------------------------------------------------------------------------------
