//! The root finder's contract over random degree-7 polynomials with widely graded
//! coefficients: either every root is finite with a relative backward error within
//! [`roots::BACKWARD_ERROR_BOUND`], or the call is [`RootError::NoConvergence`] (or
//! [`RootError::OutOfRange`], for roots beyond double precision's range).
//!
//! The default case count is small for CI; `PROPTEST_CASES=100000 cargo test --release -p
//! parastab-core --test roots_contract -- --nocapture` runs a long fuzz and prints the
//! counts by outcome.

use std::sync::atomic::{AtomicUsize, Ordering};

use parastab_core::roots::{
    self, backward_error, lambda_p_of_polynomial, roots7, RootError, BACKWARD_ERROR_BOUND, C64,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// One coefficient: zero one time in six, else ±10^x with x uniform in [−30, 30].
fn coefficient() -> impl Strategy<Value = f64> {
    (0..6u8, -30.0..30.0f64, any::<bool>()).prop_map(|(zero, x, negative)| {
        if zero == 0 {
            0.0
        } else {
            let a = 10f64.powf(x);
            if negative {
                -a
            } else {
                a
            }
        }
    })
}

/// A monic degree-7 polynomial, highest power first.
fn monic7() -> impl Strategy<Value = [f64; 8]> {
    proptest::array::uniform7(coefficient()).prop_map(|tail| {
        let mut c = [1.0; 8];
        c[1..].copy_from_slice(&tail);
        c
    })
}

/// Checks the contract on `c`; Ok(true) if the roots were returned, Ok(false) for the
/// documented error.
fn check(c: &[f64; 8]) -> Result<bool, TestCaseError> {
    let lp = lambda_p_of_polynomial(c);
    match roots7(c) {
        Ok(z) => {
            for w in &z {
                prop_assert!(w.re.is_finite() && w.im.is_finite(), "{:?}: {}", c, w);
                let be = backward_error(c, *w);
                prop_assert!(be <= BACKWARD_ERROR_BOUND, "{:?}: {} has {}", c, w, be);
            }
            // Exactly conjugate-closed: each +Im root is followed by its conjugate.
            let mut i = 0;
            while i < 7 {
                if z[i].im != 0.0 {
                    prop_assert!(z[i].im > 0.0 && z[i + 1] == z[i].conj(), "{:?}", z);
                    i += 1;
                }
                i += 1;
            }
            // The general-degree entry point keeps the same contract.
            for w in roots::roots(c).map_err(|e| TestCaseError::fail(format!("{c:?}: {e}")))? {
                prop_assert!(
                    backward_error(c, w) <= BACKWARD_ERROR_BOUND,
                    "{:?}: {}",
                    c,
                    w
                );
            }
            if let Ok(lp) = lp {
                prop_assert!(lp.is_finite(), "{:?}", c);
            }
            Ok(true)
        }
        Err(RootError::NoConvergence { degree: 7 } | RootError::OutOfRange { degree: 7 }) => {
            Ok(false)
        }
        Err(e) => Err(TestCaseError::fail(format!("{c:?}: undocumented {e}"))),
    }
}

#[test]
fn roots_meet_the_backward_error_bound_or_fail_cleanly() {
    let (solved, failed) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let mut runner = TestRunner::new(Config {
        // PROPTEST_CASES overrides this default.
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(256),
        failure_persistence: None,
        ..Config::default()
    });
    runner
        .run(&monic7(), |c| {
            let counter = if check(&c)? { &solved } else { &failed };
            counter.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    println!(
        "roots contract: {} solved within the bound, {} NoConvergence",
        solved.into_inner(),
        failed.into_inner()
    );
}

/// |z − w| / |w| for the computed root nearest each expected one.
fn worst_relative_error(z: &[C64], want: &[C64]) -> f64 {
    want.iter()
        .map(|w| {
            z.iter()
                .map(|v| (v - w).norm() / w.norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

#[test]
fn coefficients_whose_monic_form_leaves_the_normal_range() {
    // Issue 13: 2z⁷ + 5e-324 gave seven zero roots, the monic constant 2^-1075 rounding to
    // 0. Its roots are 2^(-1075/7) e^(iπ(2j+1)/7), of modulus 6.7e-47; the variable is now
    // scaled by a power of two before normalising.
    let c = [2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 5e-324];
    let modulus = 2f64.powf(-1075.0 / 7.0);
    let want: Vec<C64> = (0..7)
        .map(|j| C64::from_polar(modulus, std::f64::consts::PI * f64::from(2 * j + 1) / 7.0))
        .collect();
    let z = roots7(&c).unwrap();
    assert!(worst_relative_error(&z, &want) < 1e-14, "{z:?}");
    assert!(worst_relative_error(&roots::roots(&c).unwrap(), &want) < 1e-14);
    let lp = lambda_p_of_polynomial(&c).unwrap();
    let want_lp = modulus * (std::f64::consts::PI / 7.0).cos();
    assert!((lp - want_lp).abs() < 1e-14 * modulus, "{lp} vs {want_lp}");
    // Π (z − k 2^K), k = 1..7, in exact coefficients: at K = −150 the constant is subnormal
    // (5040·2^-1050); at K = 150 with a0 = 2^-1000, a7/a0 overflowed (an error before).
    for (k_exp, lead) in [(-150, 1.0), (-150, 3.0), (150, 2f64.powi(-1000))] {
        let mut c = [0.0; 8];
        c[0] = lead;
        for k in 1..=7 {
            // Multiply by (z − k 2^K), highest power first.
            let r = f64::from(k) * 2f64.powi(k_exp);
            for j in (1..=k as usize).rev() {
                c[j] -= r * c[j - 1];
            }
        }
        let want: Vec<C64> = (1..=7)
            .map(|k| C64::new(f64::from(k) * 2f64.powi(k_exp), 0.0))
            .collect();
        let z = roots7(&c).unwrap_or_else(|e| panic!("{c:?}: {e}"));
        // Π (z − k) has roots conditioned up to ~1e4: a backward-stable root is off by ~1e-12.
        assert!(worst_relative_error(&z, &want) < 1e-11, "{c:?}: {z:?}");
        assert!(worst_relative_error(&roots::roots(&c).unwrap(), &want) < 1e-11);
        let lp = lambda_p_of_polynomial(&c).unwrap();
        assert!((lp / want[6].re - 1.0).abs() < 1e-11, "{lp}");
    }
    // Roots beyond double precision's range are an error, not zeros or infinities:
    // z² + 1.7e308 z + 5e-324 has a root near −2.9e-632.
    let c = [1.0, 1.7e308, 5e-324, 0.0, 0.0, 0.0, 0.0, 0.0];
    assert!(roots::roots(&c[..3]).is_err());
}

#[test]
fn the_issue_13_polynomials() {
    // z⁷ − 1e100 z⁴ + 1: roots ∛1e100 (one real, one pair) and ⁴√1e-100 (±1e-25, ±1e-25 i).
    // The kernel's squared residuals overflowed at the large roots and the pair ±1e-25 i
    // was taken for real: three wrong real roots and two spurious ones came back.
    let c = [1.0, 0.0, 0.0, -1e100, 0.0, 0.0, 0.0, 1.0];
    let z = roots7(&c).unwrap();
    let big = 1e100f64.cbrt();
    let want = [
        C64::from_polar(big, 2.0 * std::f64::consts::PI / 3.0),
        C64::from_polar(big, -2.0 * std::f64::consts::PI / 3.0),
        C64::new(0.0, 1e-25),
        C64::new(0.0, -1e-25),
        C64::new(big, 0.0),
        C64::new(1e-25, 0.0),
        C64::new(-1e-25, 0.0),
    ];
    for (w, e) in z.iter().zip(&want) {
        assert!((w - e).norm() <= 1e-14 * e.norm(), "{w} vs {e}");
        assert!(backward_error(&c, *w) <= BACKWARD_ERROR_BOUND);
    }
    assert!((lambda_p_of_polynomial(&c).unwrap() / big - 1.0).abs() < 1e-14);
    // The fuzz's first find against the old code: a root near −3.3e29 off by 5e-5
    // relative (|p|² overflowed there too); and the zero root of this one.
    let c = [1.0, 3.296887329738993e29, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
    for w in roots7(&c).unwrap() {
        assert!(backward_error(&c, w) <= BACKWARD_ERROR_BOUND, "{w}");
    }
}

/// A monic polynomial of degree 8 or 9 from known roots: real ones and conjugate pairs of
/// moduli 10^[−3, 2], so the roots are distinct and the polynomial moderately graded.
fn known_roots() -> impl Strategy<Value = (Vec<f64>, Vec<C64>)> {
    (
        8..=9usize,
        0..=4usize,
        proptest::collection::vec((-3.0..2.0f64, 0.0..std::f64::consts::PI, any::<bool>()), 9),
    )
        .prop_map(|(degree, pairs, draws)| {
            let mut z = Vec::new();
            for &(e, angle, sign) in &draws {
                if z.len() + 2 <= degree && z.len() < 2 * pairs {
                    let w = C64::from_polar(10f64.powf(e), angle.max(0.05));
                    z.push(w);
                    z.push(w.conj());
                } else if z.len() < degree {
                    let r = 10f64.powf(e);
                    z.push(C64::new(if sign { r } else { -r }, 0.0));
                }
            }
            // Expand Π (λ − z), highest power first.
            let mut c = vec![C64::new(1.0, 0.0)];
            for w in &z {
                let mut next = vec![C64::new(0.0, 0.0); c.len() + 1];
                for (k, a) in c.iter().enumerate() {
                    next[k] += a;
                    next[k + 1] -= a * w;
                }
                c = next;
            }
            (c.iter().map(|a| a.re).collect(), z)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
    ))]

    /// The λp fast path for degrees 8 and 9 (the lagged polynomials) agrees with the roots of
    /// the general path, from its own starting points and from seeds however poor.
    #[test]
    fn lambda_p_of_degrees_8_and_9((c, z) in known_roots(), seed in -50.0..-0.01f64) {
        let rho = z.iter().map(|w| w.norm()).fold(1.0, f64::max);
        let all = roots::roots(&c).unwrap();
        for w in &all {
            prop_assert!(backward_error(&c, *w) <= BACKWARD_ERROR_BOUND);
        }
        let want = all.iter().map(|w| w.re).fold(f64::NEG_INFINITY, f64::max);
        let fast = roots::lambda_p_of_coefficients(&c).unwrap();
        // Both within their error bounds of the rightmost root: 1e-10 of |λp| (the fast
        // path's tolerance) plus the general path's backward error times the scale.
        let tol = 2e-10 * want.abs() + 1e-11 * rho;
        prop_assert!((fast - want).abs() <= tol, "{:?}: {} vs {}", c, fast, want);
        // Seeded from an unrelated degree-7 polynomial and equal real seeds: still right.
        let near = [1.0, 0.3, 2.0, 0.1, 0.5, 0.02, 0.01, 1e-4];
        let seeds = vec![seed; c.len() - 8];
        let seeded = roots::lambda_p_near(&c, &near, &seeds).unwrap();
        prop_assert!((seeded - want).abs() <= tol, "{:?}: seeded {} vs {}", c, seeded, want);
    }
}
