//! Pure delays in the linear analysis (docs/theory.md §5.6): a_j(t) = χ_j(t − τ_j).
//!
//! Eq. 29's determinant is bilinear in the factors s1 on G1 and s3 on the payload's
//! normal-force terms (G5, G6 − 1, G9, G10): det = A + B s1 + C s3 + D s1 s3, with A..D
//! polynomials of degree ≤ 7 (A monic, the others of degree ≤ 6). A first-order lag has
//! s_j = 1/(1 + τ_j λ); a delay has s_j = e^{−τ_j λ}, so the characteristic function
//!
//! F(λ) = A(λ) + B(λ) e^{−τ1 λ} + C(λ) e^{−τ3 λ} + D(λ) e^{−(τ1 + τ3) λ}
//!
//! is a quasi-polynomial of retarded type with infinitely many roots, finitely many to the
//! right of any vertical line. The roots nearest the imaginary axis are found by Newton's
//! method on F from the roots of the first-order and the Padé(2,2) polynomials, and λp is
//! certified by the argument principle: the number of zeros of F in a box that holds every
//! zero with Re λ ≥ c, for c just left of λp, must equal the number found there.

use super::*;
use crate::params::Lag;

/// The four polynomials of F, lowest power first.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Parts {
    p: [[f64; 8]; 4],
}

impl Parts {
    /// A..D in closed form: §5.6's blocks divided by T_j, with s_j = 1/T_j, are
    /// D_j = D_ja + s_j D_jb and N_j = N_ja + s_j N_jb, each b part proportional to its
    /// body's normal-force slope. Expanding λ D1 D3 − D3 N1 − D1 N3 gives each of A..D
    /// directly, so a small slope gives a small B or C (a difference of the quasi-steady
    /// polynomials would leave rounding of the whole in it, which e^{−τλ} then magnifies).
    fn new(g: &GCoefficients, r4: f64) -> Self {
        let [g1, g2, g3, g4, g5, _, g7, g8, g9, _, g11, g12, g13, g14, _] = *g;
        let d1a = [0.0, g4, 0.0, 1.0];
        let d1b = [g1 * g4, 0.0, g1, 0.0];
        let n1a = [g12 * g4 * (g2 - g3), 0.0, -g12 * g3 - g4 * g13];
        let n1b = [-g4 * g1 * g12, -g4 * g1 * g13, 0.0];
        let d3a = [0.0, g11, 0.0, 1.0];
        let d3b = [g5 * g11 - g9 * g7, -g9, g9 * r4 + g5, 0.0];
        let h = g9 * g8 + g11 * g5;
        let n3a = [-g12 * g11 * (g8 + g7), 0.0, -g12 * g8 - g11 * g14];
        let n3b = [g12 * h, -h * (g12 * r4 + g14), 0.0];
        let part = |d1: &[f64; 4], n1: &[f64; 3], d3: &[f64; 4], n3: &[f64; 3]| {
            let d13: [f64; 7] = poly_mul(*d1, *d3);
            let d3n1: [f64; 6] = poly_mul(*d3, *n1);
            let d1n3: [f64; 6] = poly_mul(*d1, *n3);
            let mut p = [0.0; 8];
            p[1..].copy_from_slice(&d13);
            for k in 0..6 {
                p[k] -= d3n1[k] + d1n3[k];
            }
            p
        };
        Self {
            p: [
                part(&d1a, &n1a, &d3a, &n3a),
                part(&d1b, &n1b, &d3a, &n3a),
                part(&d1a, &n1a, &d3b, &n3b),
                part(&d1b, &n1b, &d3b, &n3b),
            ],
        }
    }

    /// F(λ), F'(λ) and the size Σ_parts Σ_k |coefficient| |λ|^k |e| of F's terms.
    fn eval(&self, z: C64, tau1: f64, tau3: f64) -> (C64, C64, f64) {
        let taus = [0.0, tau1, tau3, tau1 + tau3];
        let (mut f, mut df, mut size) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0), 0.0);
        let r = z.norm();
        for (q, &tau) in self.p.iter().zip(&taus) {
            let (mut v, mut dv, mut s) = (C64::new(0.0, 0.0), C64::new(0.0, 0.0), 0.0);
            for &a in q.iter().rev() {
                dv = dv * z + v;
                v = v * z + a;
                s = s * r + a.abs();
            }
            let e = (-z * tau).exp();
            f += v * e;
            df += (dv - v * tau) * e;
            size += s * e.norm();
        }
        (f, df, size)
    }
}

/// The roots of a delayed linear analysis and the certificate of λp.
#[derive(Debug, Clone, PartialEq)]
pub struct DelayRoots {
    /// The roots found, nearest the imaginary axis: conjugate-closed, by decreasing real
    /// part (a pair's +Im root first).
    pub roots: Vec<C64>,
    /// λp, the largest real part among all roots of F.
    pub lambda_p: f64,
    /// The certificate's box: Re λ in [c, r], |Im λ| ≤ r, holding every zero with Re ≥ c.
    pub box_re: (f64, f64),
    /// The box's half-height (r).
    pub box_im: f64,
    /// The number of zeros of F in the box by the argument principle; it equals the
    /// number of `roots` with Re > c.
    pub zeros_in_box: usize,
}

/// Newton's method on F from `z`; the root if it converges to a backward error of 1e-12.
fn newton(parts: &Parts, mut z: C64, tau1: f64, tau3: f64) -> Option<C64> {
    for _ in 0..60 {
        let (f, df, _) = parts.eval(z, tau1, tau3);
        let step = f / df;
        if !(step.re.is_finite() && step.im.is_finite()) {
            return None;
        }
        z -= step;
        if step.norm() <= 1e-14 * z.norm().max(1e-300) {
            break;
        }
    }
    let (f, _, size) = parts.eval(z, tau1, tau3);
    (f.norm() <= 1e-12 * size && z.re.is_finite() && z.im.is_finite()).then_some(z)
}

/// Padé(2,2) of e^{−τλ}: numerator and denominator, lowest power first.
fn pade(tau: f64) -> ([f64; 3], [f64; 3]) {
    ([12.0, -6.0 * tau, tau * tau], [12.0, 6.0 * tau, tau * tau])
}

fn mul_low(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn add_low(a: &mut Vec<f64>, b: &[f64]) {
    if a.len() < b.len() {
        a.resize(b.len(), 0.0);
    }
    for (x, y) in a.iter_mut().zip(b) {
        *x += y;
    }
}

/// The Padé(2,2) polynomial A N1' N3' + B M1 N3' + C N1' M3 + D M1 M3 (M_j/N_j' the
/// approximant's numerator and denominator, 1 where τ_j = 0), highest power first.
fn pade_polynomial(parts: &Parts, tau1: f64, tau3: f64) -> Vec<f64> {
    let one = [1.0];
    let (m1, n1) = pade(tau1);
    let (m3, n3) = pade(tau3);
    let (m1, n1): (&[f64], &[f64]) = if tau1 > 0.0 { (&m1, &n1) } else { (&one, &one) };
    let (m3, n3): (&[f64], &[f64]) = if tau3 > 0.0 { (&m3, &n3) } else { (&one, &one) };
    let [a, b, c, d] = &parts.p;
    let mut p = mul_low(&mul_low(a, n1), n3);
    add_low(&mut p, &mul_low(&mul_low(b, m1), n3));
    add_low(&mut p, &mul_low(&mul_low(c, n1), m3));
    add_low(&mut p, &mul_low(&mul_low(d, m1), m3));
    while p.len() > 1 && p[p.len() - 1] == 0.0 {
        p.pop();
    }
    p.reverse();
    p
}

/// The winding number of F around the rectangle [x0, x1] × [−y, y], following arg F along
/// the edges. A step is at most π/8 over |F'/F| at its start (the rate at which arg F turns
/// there) and a quarter of the distance to the nearest of the roots `known`; each of its
/// halves must turn arg F by less than π/4, or it is halved, so that no full turn hides
/// between two samples. An error, saying where, if F vanishes on the contour (to rounding)
/// or the steps cannot resolve it.
#[allow(clippy::too_many_arguments)]
fn winding(
    parts: &Parts,
    tau1: f64,
    tau3: f64,
    x0: f64,
    x1: f64,
    y: f64,
    known: &[C64],
) -> Result<f64, String> {
    use std::f64::consts::{FRAC_PI_4, FRAC_PI_8};
    let corners = [
        C64::new(x0, -y),
        C64::new(x1, -y),
        C64::new(x1, y),
        C64::new(x0, y),
        C64::new(x0, -y),
    ];
    let value = |z: C64| {
        let (f, df, size) = parts.eval(z, tau1, tau3);
        if f.norm() > 1e-13 * size {
            Ok((f, (df / f).norm()))
        } else {
            Err(format!(
                "F vanishes on the certificate's contour, at {z:.6e}"
            ))
        }
    };
    let mut total = 0.0;
    let mut evaluations = 0usize;
    for edge in corners.windows(2) {
        let (a, b) = (edge[0], edge[1]);
        let length = (b - a).norm();
        let at = |t: f64| a + (b - a) * t;
        let (mut prev, mut rate) = value(a)?;
        let mut t = 0.0f64;
        while t < 1.0 {
            let here = at(t);
            let near = known
                .iter()
                .map(|w| (w - here).norm())
                .fold(f64::INFINITY, f64::min);
            let mut step = (1.0f64 / 256.0)
                .min(FRAC_PI_8 / (rate * length).max(1e-300))
                .min(0.25 * near / length)
                .min(1.0 - t);
            loop {
                evaluations += 2;
                if evaluations > 20_000_000 || step < 1e-15 {
                    return Err(format!(
                        "the certificate's contour cannot be followed near {here:.6e}"
                    ));
                }
                let (mid, _) = value(at(t + 0.5 * step))?;
                let (next, next_rate) = value(at(t + step))?;
                let (first, second) = ((mid / prev).arg(), (next / mid).arg());
                if first.abs() > FRAC_PI_4 || second.abs() > FRAC_PI_4 {
                    step /= 2.0;
                    continue;
                }
                total += first + second;
                (prev, rate) = (next, next_rate);
                t += step;
                break;
            }
        }
    }
    Ok(total / (2.0 * PI))
}

fn conjugate_closed(found: &mut Vec<C64>) {
    for z in found.iter_mut() {
        if z.im.abs() <= 1e-12 * z.norm().max(1e-300) {
            z.im = 0.0;
        }
    }
    let mut out: Vec<C64> = Vec::new();
    for &z in found.iter() {
        let z = if z.im < 0.0 { z.conj() } else { z };
        if out
            .iter()
            .all(|w| (w - z).norm() > 1e-8 * z.norm().max(1e-12))
        {
            out.push(z);
        }
    }
    let mut all = Vec::with_capacity(2 * out.len());
    for z in out {
        all.push(z);
        if z.im != 0.0 {
            all.push(z.conj());
        }
    }
    all.sort_by(|a, b| {
        b.re.total_cmp(&a.re)
            .then_with(|| a.im.abs().total_cmp(&b.im.abs()))
            .then_with(|| b.im.total_cmp(&a.im))
    });
    *found = all;
}

/// The roots of a system's delayed characteristic function nearest the imaginary axis, with
/// its lags `system.lag` (any form is taken as a delay), as [`delay_roots`].
///
/// # Errors
///
/// As [`delay_roots`], and for an invalid system.
pub fn delay_analysis(system: &System) -> Result<(GCoefficients, DelayRoots), LinearError> {
    let g = checked_g(system)?;
    let d = delay_roots(&g, system.params.r4, &system.lag)?;
    Ok((g, d))
}

/// The roots of the delayed characteristic function nearest the imaginary axis, and λp
/// with its argument-principle certificate (module docs).
///
/// # Errors
///
/// [`LinearError::Param`] for a bad G, r4 or lag; [`LinearError::DelayUncertified`] if the
/// count in the box disagrees with the roots found (a root was missed) or cannot be made.
pub fn delay_roots(g: &GCoefficients, r4: f64, lag: &Lag) -> Result<DelayRoots, LinearError> {
    lag.validate()?;
    check_g(g)?;
    finite("r4", r4)?;
    let (tau1, tau3) = (lag.tau1, lag.tau3);
    let parts = Parts::new(g, r4);
    let mut seeds: Vec<C64> = roots::roots(&pade_polynomial(&parts, tau1, tau3))?;
    if !lag.is_none() {
        seeds.extend(lagged_roots_of_g(
            g,
            r4,
            &Lag {
                form: crate::params::LagForm::FirstOrder,
                ..*lag
            },
        )?);
    }
    let mut found: Vec<C64> = seeds
        .iter()
        .filter_map(|&z| newton(&parts, z, tau1, tau3))
        .collect();
    conjugate_closed(&mut found);
    let uncertified = |why: String| LinearError::DelayUncertified(why);
    let Some(first) = found.first().copied() else {
        return Err(uncertified("Newton's method found no root".to_owned()));
    };
    let lambda_p = first.re;
    // The box's left edge: halfway to the next real part, at most 10% of the scale below.
    let scale = found.iter().map(|z| z.norm()).fold(1e-3, f64::max);
    let next = found
        .iter()
        .map(|z| z.re)
        .find(|&re| re < lambda_p - 1e-9 * scale)
        .unwrap_or(lambda_p - 0.2 * scale);
    let c = lambda_p - (0.5 * (lambda_p - next)).min(0.1 * scale.max(lambda_p.abs()));
    // Every zero with Re λ ≥ c has |λ| < R: there |e^{−τλ}| ≤ e^{−cτ}, A is monic of degree
    // 7 and B, C, D have degree ≤ 6, so |F| ≥ |λ|⁷ − Σ_k w_k |λ|^k > 0 past R = max(1, Σ w_k).
    let taus = [0.0, tau1, tau3, tau1 + tau3];
    let mut bound = 0.0;
    for (q, &tau) in parts.p.iter().zip(&taus) {
        let w = (-c * tau).exp();
        bound += q[..7].iter().map(|a| a.abs()).sum::<f64>() * w;
    }
    let r = 1.01 * bound.max(1.0) + c.abs();
    let inside = found.iter().filter(|z| z.re > c).count();
    let count = winding(&parts, tau1, tau3, c, r, r, &found).map_err(uncertified)?;
    let zeros = count.round();
    if (count - zeros).abs() > 0.05 || zeros < 0.0 || zeros as usize != inside {
        return Err(uncertified(format!(
            "the argument principle counts {count:.3} zeros with Re > {c:.6e}, but {inside} \
             were found"
        )));
    }
    Ok(DelayRoots {
        roots: found,
        lambda_p,
        box_re: (c, r),
        box_im: r,
        zeros_in_box: zeros as usize,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::LagForm;

    fn sample_g(cn1: f64) -> (GCoefficients, f64) {
        let d = crate::samples::paper_ratios().dimensionless().unwrap();
        let aero = LinearAero {
            cn_alpha1: cn1,
            ct1: 1.0,
            cn_alpha3: 1.0,
            ct3: 0.5,
        };
        (g_from_parts(&d, &aero), d.r4)
    }

    #[test]
    fn parts_rebuild_the_first_order_polynomial() {
        // With s_j = 1/(1 + τ_j λ), F times (1 + τ1 λ)(1 + τ3 λ) is the lagged polynomial.
        let (g, r4) = sample_g(1.0);
        let parts = Parts::new(&g, r4);
        let (t1, t3) = (0.6, 0.3);
        let p = lagged_polynomial(&g, r4, t1, t3);
        for z in [C64::new(0.3, 0.9), C64::new(-0.2, 1.7)] {
            let s1 = 1.0 / (1.0 + z * t1);
            let s3 = 1.0 / (1.0 + z * t3);
            let [a, b, c, d] = &parts.p;
            let ev = |q: &[f64; 8]| q.iter().rev().fold(C64::new(0.0, 0.0), |v, &x| v * z + x);
            let f = ev(a) + ev(b) * s1 + ev(c) * s3 + ev(d) * s1 * s3;
            // det(λI − A) of the lagged system is (λ + 1/τ1)(λ + 1/τ3) times F.
            let want = crate::roots::evaluate(p.coefficients(), z);
            let got = f * (z + 1.0 / t1) * (z + 1.0 / t3);
            assert!(
                (got - want).norm() < 1e-12 * want.norm().max(1.0),
                "{got} {want}"
            );
        }
    }

    #[test]
    fn the_winding_number_counts_clustered_and_distant_roots() {
        // λ (λ² − 3.6e-14)(λ² + 1611)(λ² + 0.64)-like: three roots within 1e-7 of 0,
        // pairs at ±40i and ±0.8i, all in the box; a coarse walk aliased two full turns.
        let mut p = Parts { p: [[0.0; 8]; 4] };
        p.p[0] = [0.0, -3.55e-14, 0.0, 1034.96, 0.0, 1611.35, 0.0, 1.0];
        let w = winding(&p, 0.001, 0.0, -4.0, 2700.0, 2700.0, &[]).unwrap();
        assert!((w - 7.0).abs() < 1e-6, "{w}");
        // A box right of the imaginary axis holds none of them.
        let w = winding(&p, 0.001, 0.0, 1.0, 2700.0, 2700.0, &[]).unwrap();
        assert!(w.abs() < 1e-6, "{w}");
    }

    #[test]
    fn the_sample_with_a_delay_is_certified() {
        for cn1 in [0.1, 1.0] {
            let (g, r4) = sample_g(cn1);
            for (t1, t3) in [(0.074, 0.0), (0.6, 0.0), (0.0, 0.3), (0.6, 0.3)] {
                let lag = Lag::new(t1, t3, LagForm::Delay).unwrap();
                let d = delay_roots(&g, r4, &lag).unwrap();
                assert!(d.zeros_in_box >= 1);
                assert_eq!(d.lambda_p.to_bits(), d.roots[0].re.to_bits());
            }
        }
    }
}
