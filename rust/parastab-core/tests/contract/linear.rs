//! Tests of the linear stability engine (docs/theory.md §2) against the paper's results,
//! independent routes (determinant by LU, Faddeev–LeVerrier, Schur eigenvalues, the matrix
//! exponential) and random systems.

use approx::assert_relative_eq;
use nalgebra::{Complex, SMatrix, Schur};
use parastab_core::linear::*;
use parastab_core::roots::{self, C64};
use parastab_core::{AeroModel, Froude, I1Convention, Ratios, System};
use proptest::prelude::*;

type CMatrix = SMatrix<C64, 7, 7>;

/// The paper's sample (Eqs. 32–33) with C_Nα1 = `cn1`, Fr = 19.7 and the printed i1.
fn sample(cn1: f64) -> SweepPoint {
    SweepPoint {
        ratios: parastab_core::samples::paper_ratios(),
        cn_alpha1: cn1,
        cn_alpha3: 1.0,
    }
}

fn sample_system(cn1: f64) -> System {
    System::new(
        sample(cn1).ratios.dimensionless().unwrap(),
        AeroModel::linear(cn1, 1.0).unwrap(),
        AeroModel::linear(1.0, 0.5).unwrap(),
    )
    .unwrap()
}

/// p(λ) by Horner, coefficients highest first.
fn eval(p: &[f64], z: C64) -> C64 {
    p.iter().fold(C64::new(0.0, 0.0), |acc, &a| acc * z + a)
}

/// Σ |a_k| |λ|^k, the scale of p's rounding error at λ.
fn scale(p: &[f64], z: C64) -> f64 {
    p.iter().fold(0.0, |acc, a| acc * z.norm() + a.abs())
}

/// det(λI − A) by complex LU with partial pivoting.
fn det_lambda_i_minus_a(a: &StateMatrix, z: C64) -> C64 {
    let m: CMatrix = CMatrix::identity() * z - a.map(|x| Complex::new(x, 0.0));
    m.lu().determinant()
}

/// Faddeev–LeVerrier: the coefficients of det(λI − A), highest first, from traces of
/// A·M_k, M_k = A M_{k−1} + c_{n−k+1} I.
///
/// # References
///
/// D. K. Faddeev, V. N. Faddeeva, Computational Methods of Linear Algebra, Freeman, 1963.
fn faddeev_leverrier(a: &StateMatrix) -> [f64; 8] {
    let n = 7;
    let mut c = [0.0; 8];
    c[0] = 1.0;
    let mut m = StateMatrix::zeros();
    for k in 1..=n {
        m = a * m + StateMatrix::identity() * c[k - 1];
        c[k] = -(a * m).trace() / k as f64;
    }
    c
}

/// Eigenvalues of A by nalgebra's real Schur form after balancing, sorted as the roots.
fn schur_eigenvalues(a: &StateMatrix) -> Vec<C64> {
    let mut b = a.clone_owned();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    let e = Schur::try_new(b, f64::EPSILON, 100_000)
        .unwrap()
        .complex_eigenvalues();
    let mut e: Vec<C64> = e.iter().copied().collect();
    e.sort_by(|x, y| y.im.total_cmp(&x.im));
    e
}

fn assert_sorted_conjugate_closed(z: &[C64; 7]) {
    let mut k = 0;
    let mut last_im = f64::INFINITY;
    while k < 7 && z[k].im != 0.0 {
        assert!(z[k].im > 0.0 && z[k].im <= last_im, "{z:?}");
        assert_eq!(
            z[k + 1],
            z[k].conj(),
            "pairs must be exact conjugates: {z:?}"
        );
        last_im = z[k].im;
        k += 2;
    }
    for w in z[k..].windows(2) {
        assert!(w[0].im == 0.0, "{z:?}");
        assert!(w[0].re >= w[1].re, "reals by decreasing real part: {z:?}");
    }
}

/// The printed value `v` with `digits` decimals: half a unit in the last place, plus 0.5%
/// of |v| because Fr = 19.7 is itself a rounded fit (docs/theory.md §3.8).
fn printed_tolerance(v: f64, digits: i32) -> f64 {
    0.5 * 10f64.powi(-digits) + 0.005 * v.abs()
}

#[test]
fn eq34_roots_of_the_paper_sample() {
    let a = LinearAnalysis::new(&sample_system(1.0)).unwrap();
    // docs/theory.md §2.7 item 1: −0.00004 ± 1.744i, −0.0134 ± 0.208i, −0.0048 ± 0.0589i, −0.0026.
    let expected = [
        (-0.00004, 5, 1.744, 3),
        (-0.0134, 4, 0.208, 3),
        (-0.0048, 4, 0.0589, 4),
    ];
    for (k, &(re, re_digits, im, im_digits)) in expected.iter().enumerate() {
        let z = a.roots[2 * k];
        assert!(
            (z.re - re).abs() <= printed_tolerance(re, re_digits),
            "{z} vs {re}"
        );
        assert!(
            (z.im - im).abs() <= printed_tolerance(im, im_digits),
            "{z} vs {im}"
        );
    }
    let real = a.roots[6];
    assert!(real.im == 0.0);
    assert!(
        (real.re + 0.0026).abs() <= printed_tolerance(0.0026, 4),
        "{real}"
    );
    assert_sorted_conjugate_closed(&a.roots);
    // Every root has a negative real part: the sample with C_Nα1 = 1 is stable.
    assert!(a.lambda_p() < 0.0);
    assert_relative_eq!(a.lambda_p(), a.roots[0].re);
    assert_relative_eq!(a.axial_root, -a.g[14]);
}

#[test]
fn baseline_is_an_unstable_divergence() {
    // docs/theory.md §2.7 item 3: C_Nα1 = 0.1 gives λp ≈ +0.038, a real root.
    let a = LinearAnalysis::new(&sample_system(0.1)).unwrap();
    let lp = a.lambda_p();
    assert!((lp - 0.038).abs() <= printed_tolerance(0.038, 3), "{lp}");
    let rightmost = a.roots.iter().max_by(|x, y| x.re.total_cmp(&y.re)).unwrap();
    assert!(rightmost.im == 0.0, "a divergence, not an oscillation");
    // The fast path gives the same λp to round-off.
    assert!((sample(0.1).lambda_p().unwrap() - lp).abs() < 1e-15);
}

#[test]
fn trends_of_figs_5_to_8() {
    // docs/theory.md §2.7 item 4, as directions and the quoted values.
    let lp = |f: &dyn Fn(&mut SweepPoint)| {
        let mut p = sample(0.1);
        f(&mut p);
        p.lambda_p().unwrap()
    };
    let base = lp(&|_| {});
    let at_03 = lp(&|p| p.cn_alpha1 = 0.3);
    assert!(
        at_03 < base && (at_03 + 0.00006).abs() <= printed_tolerance(0.00006, 5),
        "{at_03}"
    );
    assert!(lp(&|p| p.ratios.ct1 = 1.2) < base);
    let low = lp(&|p| p.ratios.r1g = 0.01);
    let high = lp(&|p| p.ratios.r1g = 0.1);
    assert!(
        (low + 0.0001).abs() <= printed_tolerance(0.0001, 4),
        "{low}"
    );
    assert!(
        (high - 0.056).abs() <= printed_tolerance(0.056, 3),
        "{high}"
    );
    assert!(lp(&|p| p.ratios.r21 = 6.0) > base);
    assert!(lp(&|p| p.ratios.froude = Froude::Value(25.0)) < base);
}

#[test]
fn eq35_general_solution_of_the_sample() {
    // docs/theory.md §2.7 item 2: all bodies pitched 1°, velocity vertical: θj = 1, u1 = u3 = −1
    // (degrees throughout; the system is linear).
    let a = LinearAnalysis::new(&sample_system(1.0)).unwrap();
    let x0 = [-1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0];
    let s = a.general_solution(&x0).unwrap();
    let th1 = s.terms(state_index("th1").unwrap()).unwrap();
    let th3 = s.terms(state_index("th3").unwrap()).unwrap();
    let want_th1 = [
        (-0.014, 0.000),
        (0.940, 0.042),
        (0.067, 0.065),
        (0.006, 0.0),
    ];
    let want_th3 = [
        (0.000, 0.000),
        (-0.879, -0.166),
        (1.873, 0.539),
        (0.006, 0.0),
    ];
    for (terms, want) in [(&th1, &want_th1), (&th3, &want_th3)] {
        assert_eq!(terms.len(), 4);
        for (t, &(a, b)) in terms.iter().zip(want.iter()) {
            assert!((t.a - a).abs() <= printed_tolerance(a, 3), "{t:?} vs {a}");
            assert!((t.b - b).abs() <= printed_tolerance(b, 3), "{t:?} vs {b}");
        }
        // At t = 0 only the cosine coefficients remain, and they sum to the initial value.
        let sum: f64 = terms.iter().map(|t| t.a).sum();
        assert!((sum - 1.0).abs() < 1e-12, "{sum}");
    }
    assert!(s.terms(7).is_err());
}

/// How far x(0) = V c may miss x0 after solving V c = x0 by LU: backward stability gives
/// ‖V c − x0‖ ≲ n ε ‖V‖ ‖c‖ ≤ n ε cond(V) ‖x0‖ (unit columns, so ‖V‖ ≤ √n), plus the same
/// again for recombining and for making c exactly conjugate-structured; 4n² covers the
/// constants and pivot growth.
fn modal_tolerance(cond: f64, x0: &[f64; 7]) -> f64 {
    let norm = x0.iter().map(|x| x * x).sum::<f64>().sqrt();
    4.0 * 49.0 * f64::EPSILON * cond * norm
}

#[test]
fn general_solution_reproduces_x0_and_the_matrix_exponential() {
    for cn1 in [1.0, 0.1] {
        let a = LinearAnalysis::new(&sample_system(cn1)).unwrap();
        let x0 = [0.3, -1.0, 0.2, 0.5, 0.7, -0.1, 0.25];
        let s = a.general_solution(&x0).unwrap();
        let cond = a.eigenvector_condition();
        let tol = modal_tolerance(cond, &x0);
        let at0 = s.evaluate(0.0);
        for (x, y) in at0.iter().zip(&x0) {
            assert!((x - y).abs() <= tol, "{x} vs {y} (cond {cond})");
        }
        // Against exp(A t) x0: the modal sum and the Padé exponential agree to a few
        // ε·cond(V)·e^{λp t} per unit of ‖A‖t.
        let times = [0.0, 1.0, 10.0, 100.0, 400.0];
        let by_expm = a.response(&times, &x0).unwrap();
        for (t, y) in times.iter().zip(&by_expm) {
            let x = s.evaluate(*t);
            let size = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
            let tol = 1e-12 * cond * (1.0 + a.state_matrix.norm() * t) * size;
            for (xi, yi) in x.iter().zip(y) {
                assert!((xi - yi).abs() <= tol, "t = {t}: {xi} vs {yi} (tol {tol})");
            }
        }
        assert_eq!(s.evaluate_many(&times).len(), times.len());
    }
}

#[test]
fn eigenvectors_satisfy_the_eigen_equation() {
    let a = LinearAnalysis::new(&sample_system(0.1)).unwrap();
    let ac = a.state_matrix.map(|x| Complex::new(x, 0.0));
    let v = a.eigenvectors();
    for (k, lam) in a.roots.iter().enumerate() {
        let col = v.column(k);
        let residual = (ac * col - col * *lam).norm();
        // Inverse iteration at a backward-stable eigenvalue: residual ~ ε‖A‖.
        assert!(
            residual <= 1e-13 * a.state_matrix.norm(),
            "root {k}: {residual}"
        );
        assert_relative_eq!(col.norm(), 1.0, epsilon = 1e-14);
        if lam.im > 0.0 {
            assert_eq!(v.column(k + 1).into_owned(), col.map(|z| z.conj()));
        }
    }
}

#[test]
fn modes_of_the_sample() {
    let a = LinearAnalysis::new(&sample_system(1.0)).unwrap();
    let modes = a.modes();
    let fast = modes[0];
    assert_relative_eq!(fast.natural_frequency, a.roots[0].norm());
    assert_relative_eq!(fast.period, 2.0 * std::f64::consts::PI / a.roots[0].im);
    assert_relative_eq!(fast.damping_ratio, -a.roots[0].re / a.roots[0].norm());
    assert_relative_eq!(fast.time_to_half, std::f64::consts::LN_2 / -a.roots[0].re);
    assert!(fast.time_to_double.is_infinite() && fast.is_oscillatory());
    let real = modes[6];
    assert!(real.period.is_infinite() && !real.is_oscillatory());
    // −0.0026: the amplitude halves in about ln 2 / 0.0026 ≈ 270 units of t*.
    assert!(
        (real.time_to_half - 270.6).abs() < 0.5,
        "{}",
        real.time_to_half
    );
    let unstable = LinearAnalysis::new(&sample_system(0.1)).unwrap().modes();
    let div = unstable.iter().find(|m| m.root.re > 0.0).unwrap();
    assert!(div.time_to_half.is_infinite() && div.time_to_double.is_finite());
    // A root at the origin: −1 by convention (it was NaN), for either sign of zero.
    for root in [C64::new(0.0, 0.0), C64::new(-0.0, 0.0), C64::new(0.0, -0.0)] {
        let m = Mode::new(root);
        assert_eq!(m.damping_ratio.to_bits(), (-1.0f64).to_bits(), "{root}");
        assert!(m.period.is_infinite() && m.time_to_half.is_infinite());
    }
}

#[test]
fn lambda_p_agrees_with_the_analysis_where_the_rightmost_roots_are_ill_conditioned() {
    // Issue 13: at r3T = 3e12 the pair −3.2e-17 ± 1.3e6 i is the rightmost; the fast path's
    // unpolished Aberth roots put it at +1.5e-5 (unstable), roots7 at −3.2e-17, as a
    // 80-digit solution of the same polynomial does. The fast path's own error bound
    // (first-order errors from its last sweep) now refines such roots.
    let mut point = sample(0.1);
    point.ratios.r3t = 3e12;
    let lin = LinearAnalysis::from_g(point.g_coefficients().unwrap()).unwrap();
    let lp = point.lambda_p().unwrap();
    let want = -3.154_994_727_916_536_5e-17;
    assert!((lp - want).abs() < 1e-10 * want.abs(), "{lp}");
    assert!((lin.lambda_p() - want).abs() < 1e-14 * want.abs());
    // Where the rightmost roots are well conditioned the fast path stands, within 1e-10.
    for cn1 in [0.05, 0.1, 0.3, 0.5, 1.0, 1.5] {
        let p = sample(cn1);
        let want = LinearAnalysis::from_g(p.g_coefficients().unwrap())
            .unwrap()
            .lambda_p();
        let got = p.lambda_p().unwrap();
        assert!(
            (got - want).abs() <= 1e-10 * want.abs(),
            "{cn1}: {got} vs {want}"
        );
    }
}

/// The polynomial against det(λI − A) by LU, at points away from the roots.
fn check_polynomial_against_determinant(g: &GCoefficients) {
    let a = state_matrix(g);
    let p = characteristic_polynomial(g);
    assert_eq!(p[0].to_bits(), 1f64.to_bits(), "monic");
    let points = [
        C64::new(0.3, 0.7),
        C64::new(-1.0, 0.1),
        C64::new(2.5, 0.0),
        C64::new(0.0, 0.05),
        C64::new(-0.01, 3.0),
        C64::new(10.0, -4.0),
    ];
    for z in points {
        let det = det_lambda_i_minus_a(&a, z);
        let pz = eval(&p, z);
        // Both are evaluated to about ε × (their scale): Horner's error is bounded by
        // 14ε S(|λ|), LU's by a modest multiple of ε‖λI − A‖^7; 1e-12 covers both.
        let tol = 1e-12 * scale(&p, z).max(det.norm());
        assert!((pz - det).norm() <= tol, "λ = {z}: p = {pz}, det = {det}");
    }
    // Faddeev–LeVerrier: its coefficient k accumulates rounding of size ε‖A‖^k.
    let fl = faddeev_leverrier(&a);
    let norm = a.norm().max(1.0);
    for k in 0..8 {
        let tol = 1e-12 * norm.powi(k as i32);
        assert!((fl[k] - p[k]).abs() <= tol, "c{k}: {} vs {}", fl[k], p[k]);
    }
}

/// The Aberth roots against the Schur eigenvalues of A, with the backward error: each root
/// must lie within `rel`·|λ| + `rel_radius`·ρ of an eigenvalue, ρ the spectral radius.
fn check_roots_against_schur(g: &GCoefficients, rel: f64, rel_radius: f64) {
    let z = roots_of_g(g).unwrap();
    assert_sorted_conjugate_closed(&z);
    let p = characteristic_polynomial(g);
    for w in &z {
        let be = roots::backward_error(&p, *w);
        // The stopping level is 4nε = 28ε ≈ 6.2e-15; pairing and polishing keep it there.
        assert!(be <= 28.0 * f64::EPSILON, "backward error {be} at {w}");
    }
    let e = schur_eigenvalues(&state_matrix(g));
    let radius = z.iter().fold(0.0_f64, |m, w| m.max(w.norm()));
    for x in &z {
        let d = e
            .iter()
            .map(|y| (x - y).norm())
            .fold(f64::INFINITY, f64::min);
        let tol = rel * x.norm() + rel_radius * radius;
        assert!(
            d <= tol,
            "Aberth vs Schur at {x}: {d} > {tol} ({z:?} vs {e:?})"
        );
    }
    let lp = lambda_p_of_g(g).unwrap();
    let lp_full = z.iter().fold(f64::NEG_INFINITY, |m, w| m.max(w.re));
    // The fast path skips pairing and polishing only: the same iterates, to ~1e-13 ρ.
    assert!(
        (lp - lp_full).abs() <= 1e-11 * radius,
        "fast λp {lp} vs {lp_full}"
    );
}

#[test]
fn polynomial_matches_determinant_and_faddeev_leverrier() {
    for cn1 in [1.0, 0.1, 0.0, 2.0] {
        check_polynomial_against_determinant(&sample(cn1).g_coefficients().unwrap());
    }
}

#[test]
fn roots_match_schur_eigenvalues() {
    // The sample's roots are simple and separated: both methods are backward stable and
    // the eigenvalues well conditioned (cond(V) < 300), so they agree to ≪ 1e-10 of each
    // root's own size.
    for cn1 in [1.0, 0.1, 0.3] {
        check_roots_against_schur(&sample(cn1).g_coefficients().unwrap(), 1e-10, 0.0);
    }
}

#[test]
fn a_sweep_through_a_double_root() {
    // Between C_Nα1 = 0.1 (three real roots) and 0.3 (one), two real roots meet and
    // become a pair: the sweep crosses a double root. λp must stay continuous and agree
    // with the Schur eigenvalues to the √ε accuracy a double root allows.
    let n = 4001;
    let points: Vec<SweepPoint> = (0..n)
        .map(|i| sample(0.1 + 0.2 * i as f64 / (n - 1) as f64))
        .collect();
    let lp = lambda_p_batch(&points, Some(2))
        .unwrap()
        .into_result()
        .unwrap();
    let all = roots_batch(&points, Some(2))
        .unwrap()
        .into_result()
        .unwrap();
    let mut reals_seen = std::collections::BTreeSet::new();
    for (i, z) in all.iter().enumerate() {
        assert_sorted_conjugate_closed(z);
        reals_seen.insert(z.iter().filter(|w| w.im == 0.0).count());
        let e = schur_eigenvalues(&state_matrix(&points[i].g_coefficients().unwrap()));
        let schur_lp = e.iter().fold(f64::NEG_INFINITY, |m, w| m.max(w.re));
        assert!(
            (lp[i] - schur_lp).abs() <= 1e-7,
            "point {i}: {} vs {schur_lp}",
            lp[i]
        );
    }
    assert!(
        reals_seen.contains(&1) && reals_seen.contains(&3),
        "{reals_seen:?}"
    );
    for w in lp.windows(2) {
        // Near the double root λp moves like √ΔC_Nα1; Δ = 5e-5 gives steps ≪ 1e-2.
        assert!((w[1] - w[0]).abs() < 1e-2);
    }
}

#[test]
fn batches_do_not_depend_on_the_thread_count() {
    let mut points: Vec<SweepPoint> = (0..3000)
        .map(|i| {
            let mut p = sample(0.05 + 1e-3 * i as f64);
            p.ratios.r1g = 0.01 + 0.1 * ((i * 37) % 100) as f64 / 100.0;
            p
        })
        .collect();
    points[1234].ratios.r21 = -1.0;
    let one = lambda_p_batch(&points, Some(1)).unwrap();
    for threads in [Some(2), Some(3), None] {
        let other = lambda_p_batch(&points, threads).unwrap();
        assert_eq!(one.values.len(), other.values.len());
        for (a, b) in one.values.iter().zip(&other.values) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
        assert_eq!(one.errors, other.errors);
    }
    // The bad point is reported alone, and by index; its value is NaN.
    assert_eq!(one.errors.len(), 1);
    assert_eq!(one.errors[0].0, 1234);
    assert!(one.values[1234].is_nan());
    assert!(one.errors[0].1.to_string().contains("r21 = -1.0"));
    assert!(!one.is_ok());
    let e = one.into_result().unwrap_err().to_string();
    assert!(e.starts_with("point 1234: r21 = -1.0"), "{e}");
    let e = lambda_p_batch(&points, Some(0)).unwrap_err().to_string();
    assert!(e.contains("n_threads"), "{e}");
    // Small batches check n_threads too, though they run on the calling thread.
    assert!(lambda_p_batch(&points[..3], Some(0)).is_err());
    // The G-level batch and the closure form agree with the ratio-level one.
    let gs: Vec<GCoefficients> = points[..600]
        .iter()
        .map(|p| p.g_coefficients().unwrap())
        .collect();
    let by_g = lambda_p_batch_g(&gs, Some(2))
        .unwrap()
        .into_result()
        .unwrap();
    let by_p = lambda_p_batch(&points[..600], Some(2))
        .unwrap()
        .into_result()
        .unwrap();
    let by_map =
        collect_points(map_points(600, Some(2), |i| points[i].lambda_p()).unwrap()).unwrap();
    for ((a, b), c) in by_g.iter().zip(&by_p).zip(&by_map) {
        assert_eq!(a.to_bits(), b.to_bits());
        assert_eq!(a.to_bits(), c.to_bits());
    }
    let e = collect_points(map_points(600, Some(2), |i| points[i + 1000].lambda_p()).unwrap());
    assert!(e.unwrap_err().to_string().starts_with("point 234: "));
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let a = LinearAnalysis::new(&sample_system(1.0)).unwrap();
    let e = a
        .general_solution(&[0.0, f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0])
        .unwrap_err();
    assert!(e.to_string().contains("x0[1] (th1) = NaN"), "{e}");
    let e = a.response(&[0.0, f64::INFINITY], &[0.0; 7]).unwrap_err();
    assert!(e.to_string().contains("t[1] = inf"), "{e}");
    let mut s = sample_system(1.0);
    s.params.r2 = 0.0;
    let e = LinearAnalysis::new(&s).unwrap_err().to_string();
    assert!(e.contains("r2 = 0.0"), "{e}");
    assert!(lambda_p(&s).is_err());
}

#[test]
fn ratio_batches_with_fixed_models() {
    let chute = AeroModel::linear(1.0, 1.0).unwrap();
    // Eq. 36's payload: only its slope and C_T(0) enter the linear analysis.
    let payload = AeroModel::polynomial(&[1.0, 2.0], &[0.5, -0.4]).unwrap();
    let mut ratios: Vec<Ratios> = (0..10)
        .map(|i| {
            let mut r = sample(1.0).ratios;
            r.r21 = 3.0 + 0.5 * i as f64;
            r
        })
        .collect();
    ratios[4].ct3 = 0.6;
    let got = lambda_p_batch_ratios(&ratios, &chute, &payload, Some(2)).unwrap();
    assert_eq!(got.errors.len(), 1);
    let (index, e) = &got.errors[0];
    assert_eq!(*index, 4);
    let e = e.to_string();
    assert!(e.contains("ct3 = 0.6") && e.contains("C_T(0) = 0.5"), "{e}");
    for (i, (r, lp)) in ratios.iter().zip(&got.values).enumerate() {
        if i == 4 {
            assert!(lp.is_nan());
            continue;
        }
        let want = SweepPoint {
            ratios: *r,
            cn_alpha1: 1.0,
            cn_alpha3: 1.0,
        }
        .lambda_p()
        .unwrap();
        assert_eq!(lp.to_bits(), want.to_bits());
    }
}

#[test]
fn response_rejects_times_beyond_the_exponential() {
    let a = LinearAnalysis::new(&sample_system(1.0)).unwrap();
    let e = a.response(&[1.0, 1e12], &[0.0; 7]).unwrap_err().to_string();
    assert!(e.contains("t[1] = 1000000000000.0 is out of range"), "{e}");
    // The paper's longest run, t* = 800, is fine.
    let x = a
        .response(&[800.0], &[-1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0])
        .unwrap();
    assert!(x[0].iter().all(|v| v.is_finite() && v.abs() < 1.0));
}

/// Random valid sweep points over wide but physical ranges.
fn any_point() -> impl Strategy<Value = SweepPoint> {
    (
        (
            0.3..2.0f64,
            0.1..1.0f64,
            0.05..2.0f64,
            0.0..1.0f64,
            0.0..1.0f64,
            0.005..0.3f64,
        ),
        (
            0.1..2.0f64,
            0.5..10.0f64,
            0.05..0.5f64,
            -0.5..0.5f64,
            0.2..1.0f64,
            0.1..1.0f64,
        ),
        (
            0.02..0.3f64,
            2.0..60.0f64,
            0.0..2.0f64,
            0.0..2.0f64,
            any::<bool>(),
        ),
    )
        .prop_map(
            |(
                (ct1, ct3, r_a, bm, bi, r1g),
                (rd1, r21, ci1, r4t, r3t, rd3),
                (ci3, fr, cn1, cn3, paper),
            )| {
                SweepPoint {
                    ratios: Ratios {
                        ct1,
                        ct3,
                        r_a,
                        bm,
                        bi,
                        r1g,
                        rd1,
                        r21,
                        ci1,
                        r4t,
                        r3t,
                        rd3,
                        ci3,
                        froude: Froude::Value(fr),
                        i1_convention: if paper {
                            I1Convention::Paper
                        } else {
                            I1Convention::Consistent
                        },
                    },
                    cn_alpha1: cn1,
                    cn_alpha3: cn3,
                }
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(256)
    ))]

    #[test]
    fn random_systems(p in any_point()) {
        let g = p.g_coefficients().unwrap();
        check_polynomial_against_determinant(&g);
        // Random systems can have clusters of small roots, whose error is relative to the
        // spectral radius ρ rather than to their own size (ε‖A‖κ): 1e-10 ρ. A scan of 2e5
        // random points found at most 9e-12 ρ.
        check_roots_against_schur(&g, 0.0, 1e-10);
        let a = LinearAnalysis::from_g(g).unwrap();
        let x0 = [1.0, -0.5, 0.25, 0.1, 0.3, -0.2, 0.4];
        match a.general_solution(&x0) {
            Ok(s) => {
                let tol = modal_tolerance(a.eigenvector_condition(), &x0);
                for (x, y) in s.evaluate(0.0).iter().zip(&x0) {
                    prop_assert!((x - y).abs() <= tol, "{} vs {}", x, y);
                }
            }
            Err(LinearError::Defective { condition, .. }) => {
                prop_assert!(condition > MAX_EIGENVECTOR_CONDITION);
            }
            Err(e) => prop_assert!(false, "{}", e),
        }
    }
}

// --- first-order lags (docs/theory.md §5.6) ----------------------------------------------

use nalgebra::DMatrix;
use parastab_core::{Lag, LagForm};

fn lag(tau1: f64, tau3: f64) -> Lag {
    Lag::new(tau1, tau3, LagForm::FirstOrder).unwrap()
}

/// det(λI − A) for a dynamic A, by complex LU.
fn det_dyn(a: &DMatrix<f64>, z: C64) -> C64 {
    let n = a.nrows();
    (DMatrix::<C64>::identity(n, n) * z - a.map(|x| Complex::new(x, 0.0))).determinant()
}

/// The eigenvalues of a dynamic A by the real Schur form after balancing.
fn schur_dyn(a: &DMatrix<f64>) -> Vec<C64> {
    let mut b = a.clone();
    nalgebra::linalg::balancing::balance_parlett_reinsch(&mut b);
    let e = Schur::try_new(b, f64::EPSILON, 100_000)
        .unwrap()
        .complex_eigenvalues();
    e.iter().copied().collect()
}

/// The lagged polynomial is det(λI − A) of the lagged state matrix, and its roots are A's
/// eigenvalues, within `rel` of the spectral radius.
fn check_lagged(g: &GCoefficients, r4: f64, l: &Lag, rel: f64) {
    let p = lagged_polynomial(g, r4, l.tau1, l.tau3);
    assert_eq!(p.degree(), 7 + l.count());
    let a = lagged_state_matrix(g, r4, l);
    for z in [
        C64::new(0.2, 0.7),
        C64::new(-0.9, 0.05),
        C64::new(1.5, -2.5),
    ] {
        let (got, want) = (eval(p.coefficients(), z), det_dyn(&a, z));
        // Rounding of the closed form and of LU, against the size of the terms.
        assert!(
            (got - want).norm() <= 1e-12 * scale(p.coefficients(), z),
            "{l:?} at {z}: {got} vs {want}"
        );
    }
    let roots = lagged_roots_of_g(g, r4, l).unwrap();
    let eig = schur_dyn(&a);
    let rho = eig.iter().map(|z| z.norm()).fold(1.0, f64::max);
    for z in &roots {
        let nearest = eig
            .iter()
            .map(|w| (w - z).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(
            nearest <= rel * rho,
            "{l:?}: root {z} vs Schur, {nearest:e}"
        );
    }
    let lp = lagged_lambda_p_of_g(g, r4, l).unwrap();
    let lp_roots = roots.iter().map(|z| z.re).fold(f64::NEG_INFINITY, f64::max);
    // The fast path settles λp to LAMBDA_P_TOLERANCE of itself.
    assert!(
        (lp - lp_roots).abs() <= 2.0 * roots::LAMBDA_P_TOLERANCE * lp.abs() + 1e-15 * rho,
        "{l:?}: {lp} vs {lp_roots}"
    );
}

#[test]
fn lagged_polynomial_roots_and_lambda_p_of_the_sample() {
    for cn1 in [0.1, 1.0] {
        let s = sample_system(cn1);
        let g = g_coefficients(&s);
        for (t1, t3) in [
            (0.074, 0.0),
            (0.6, 0.0),
            (0.0, 0.3),
            (0.6, 0.3),
            (40.0, 1e-3),
        ] {
            check_lagged(&g, s.params.r4, &lag(t1, t3), 1e-10);
            let a = LaggedAnalysis::new(&s.clone().with_lag(lag(t1, t3)).unwrap()).unwrap();
            assert_eq!(a.roots.len(), 7 + lag(t1, t3).count());
            assert_eq!(a.polynomial.len(), 8 + lag(t1, t3).count());
            // Eigenvectors: A v = λ v to rounding.
            for (k, z) in a.roots.iter().enumerate() {
                let v = a.eigenvectors().column(k);
                let av = a.state_matrix.map(|x| Complex::new(x, 0.0)) * v;
                assert!((av - v * *z).norm() < 1e-10, "{z}");
            }
        }
    }
}

#[test]
fn lags_to_zero_give_the_quasi_steady_roots() {
    for cn1 in [0.1, 1.0] {
        let s = sample_system(cn1);
        let g = g_coefficients(&s);
        let quasi = roots_of_g(&g).unwrap();
        let lp0 = lambda_p_of_g(&g).unwrap();
        for (t1, t3) in [(1e-12, 0.0), (0.0, 1e-12), (1e-12, 1e-12)] {
            let l = lag(t1, t3);
            let roots = lagged_roots_of_g(&g, s.params.r4, &l).unwrap();
            // The n extra roots near −1/τ; the others within O(τ) of the quasi-steady ones.
            let extra = roots.iter().filter(|z| z.re < -1e6).count();
            assert_eq!(extra, l.count());
            for z in roots.iter().filter(|z| z.re < -1e6) {
                assert!((z.re * 1e-12 + 1.0).abs() < 1e-6 && z.im == 0.0, "{z}");
            }
            for z in &quasi {
                let d = roots
                    .iter()
                    .map(|w| (w - z).norm())
                    .fold(f64::INFINITY, f64::min);
                assert!(d < 1e-10, "{z}: {d:e}");
            }
            let lp = lagged_lambda_p_of_g(&g, s.params.r4, &l).unwrap();
            assert!((lp - lp0).abs() < 1e-10, "{lp} vs {lp0}");
        }
        // τ = 0 exactly is the quasi-steady path, bit for bit.
        let none = lagged_lambda_p_of_g(&g, s.params.r4, &Lag::NONE).unwrap();
        assert_eq!(none.to_bits(), lp0.to_bits());
        let any = AnyAnalysis::new(&s).unwrap();
        assert!(matches!(any, AnyAnalysis::QuasiSteady(ref a) if a.roots == quasi));
    }
}

#[test]
fn bad_lags_are_errors_naming_them() {
    for (t1, t3, name) in [
        (-1.0, 0.0, "tau1 = -1.0"),
        (f64::NAN, 0.0, "tau1 = NaN"),
        (0.0, f64::INFINITY, "tau3 = inf"),
        (0.0, -1e-300, "tau3 = -1e-300"),
    ] {
        let e = Lag::new(t1, t3, LagForm::FirstOrder)
            .unwrap_err()
            .to_string();
        assert!(e.contains(name), "{e}");
        let bad = Lag {
            tau1: t1,
            tau3: t3,
            form: LagForm::FirstOrder,
        };
        let e = sample(1.0).lagged_lambda_p(&bad).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
    // A delay has no finite polynomial: AnyAnalysis refuses it, its λp is delay_roots'.
    let delay = Lag::new(0.1, 0.0, LagForm::Delay).unwrap();
    let s = sample_system(1.0).with_lag(delay).unwrap();
    assert!(AnyAnalysis::new(&s).is_err());
    let lp = sample(1.0).lagged_lambda_p(&delay).unwrap();
    let (g, d) = delay_analysis(&s).unwrap();
    assert_eq!(lp.to_bits(), d.lambda_p.to_bits());
    assert!(g
        .iter()
        .zip(&g_coefficients(&s))
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    let inside = d.roots.iter().filter(|z| z.re > d.box_re.0).count();
    assert_eq!(d.zeros_in_box, inside);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(128)
    ))]

    #[test]
    fn random_lagged_systems(
        p in any_point(),
        t1 in prop_oneof![Just(0.0), 1e-3..50.0f64],
        t3 in prop_oneof![Just(0.0), 1e-3..50.0f64],
    ) {
        // At least one lag (no lag at all is random_systems' case).
        let t1 = if t1 == 0.0 && t3 == 0.0 { 1.0 } else { t1 };
        let g = p.g_coefficients().unwrap();
        let r4 = p.ratios.dimensionless().unwrap().r4;
        // As for the quasi-steady roots (random_systems): clusters of small roots are
        // known to ε‖A‖κ, within 1e-10 of the spectral radius.
        check_lagged(&g, r4, &lag(t1, t3), 1e-9);
        let lp = p.lagged_lambda_p(&lag(t1, t3)).unwrap();
        prop_assert_eq!(lp.to_bits(), lagged_lambda_p_of_g(&g, r4, &lag(t1, t3)).unwrap().to_bits());
    }
}
