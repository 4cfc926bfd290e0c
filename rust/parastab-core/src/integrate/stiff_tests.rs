//! Tests of the Radau IIA solver: its constants, its dense output, the standard stiff
//! problems against published solutions and `radau5.f`'s work counters, and agreement with
//! DOPRI5 where both apply.

use nalgebra::{Matrix3, SMatrix, SVector};

use super::*;
use crate::integrate::{solve, Direction};
use crate::interrupt::Interrupt;

type V2 = SVector<f64, 2>;
type V3 = SVector<f64, 3>;

/// The Radau IIA matrix of order 5 (Hairer & Wanner II, Table IV.5.6).
fn radau_a() -> Matrix3<f64> {
    let s = 6f64.sqrt();
    Matrix3::new(
        (88.0 - 7.0 * s) / 360.0,
        (296.0 - 169.0 * s) / 1800.0,
        (-2.0 + 3.0 * s) / 225.0,
        (296.0 + 169.0 * s) / 1800.0,
        (88.0 + 7.0 * s) / 360.0,
        (-2.0 - 3.0 * s) / 225.0,
        (16.0 - s) / 36.0,
        (16.0 + s) / 36.0,
        1.0 / 9.0,
    )
}

fn t_matrix() -> Matrix3<f64> {
    Matrix3::new(T11, T12, T13, T21, T22, T23, T31, 1.0, 0.0)
}

/// radau5's T and TI are inverses, and T⁻¹A⁻¹T is the block diagonal of the eigenvalues
/// γ and α ± iβ of A⁻¹: this checks every constant typed in against A itself. The constants
/// have 20 digits, so the residuals are rounding, a few ulps of the largest entry (≈ 6).
#[test]
fn constants_diagonalise_the_radau_matrix() {
    let t = t_matrix();
    let ti = Matrix3::new(TI11, TI12, TI13, TI21, TI22, TI23, TI31, TI32, TI33);
    assert!((ti * t - Matrix3::identity()).amax() < 1e-14);
    let a_inv = radau_a().try_inverse().expect("A is invertible");
    let (gamma, alpha, beta) = eigenvalues();
    let expected = Matrix3::new(gamma, 0.0, 0.0, 0.0, alpha, -beta, 0.0, beta, alpha);
    let d = ti * a_inv * t;
    assert!((d - expected).amax() < 1e-13, "{d}");
    // The nodes are A's row sums, and the weights its last row (stiffly accurate).
    let a = radau_a();
    for (i, c) in [C1, C2, 1.0].into_iter().enumerate() {
        assert!((a.row(i).sum() - c).abs() < 1e-15);
    }
}

/// The collocation polynomial in the explicit driver's quartic form is the same cubic: the
/// two forms agree across the step to rounding, and both pass through the stage values.
#[test]
fn dense_parts_are_the_collocation_cubic() {
    let y_old = V2::new(0.3, -1.2);
    let (t_old, h) = (2.0, 0.5);
    // Stages of the cubic y_old + Σ a_k (τ)^k, τ = (t − t_old)/h, at the Radau nodes.
    let cubic = |tau: f64| {
        y_old
            + V2::new(0.7, 0.1) * tau
            + V2::new(-0.4, 2.0) * tau.powi(2)
            + V2::new(1.5, -0.3) * tau.powi(3)
    };
    let z = [C1, C2, 1.0].map(|c| cubic(c) - y_old);
    let poly = Collocation::new((t_old, t_old + h), h, y_old + z[2], &z);
    let (start, length, c) = poly.parts();
    let dense = DenseSolution::from_parts(DenseParts {
        t_span: (t_old, t_old + h),
        steps: vec![(start, length, c)],
    })
    .expect("valid parts");
    for k in 0..=20 {
        let tau = k as f64 / 20.0;
        let t = t_old + tau * h;
        let exact = cubic(tau);
        assert!((poly.eval(t) - exact).amax() < 1e-14, "tau {tau}");
        assert!((dense.eval(t).unwrap() - exact).amax() < 1e-14, "tau {tau}");
    }
}

/// Van der Pol in Hairer's scaled form, y1' = y2, y2' = ((1 − y1²) y2 − y1)/ε: ε = 1e-6 is
/// μ = 1000 in the classical form, with time scaled by μ.
#[derive(Debug, Clone, Copy)]
struct VanDerPol {
    eps: f64,
}

impl OdeProblem<2> for VanDerPol {
    fn rhs(&mut self, _t: f64, y: &V2, dy: &mut V2) {
        dy[0] = y[1];
        dy[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps;
    }
}

impl StiffProblem<2> for VanDerPol {
    fn jacobian(&mut self, _t: f64, y: &V2, j: &mut SMatrix<f64, 2, 2>) {
        *j = SMatrix::<f64, 2, 2>::new(
            0.0,
            1.0,
            (-2.0 * y[0] * y[1] - 1.0) / self.eps,
            (1.0 - y[0] * y[0]) / self.eps,
        );
    }
}

fn van_der_pol(eps: f64) -> VanDerPol {
    VanDerPol { eps }
}

/// radau5's own setting: `dr1_radau5.f`'s tolerances, first step and 8-fold growth limit.
fn radau5_options(rtol: f64, atol: f64) -> Options {
    let mut options = Options::with_tolerances(rtol, atol);
    options.first_step = Some(1e-6);
    options.control.fac_max = 8.0;
    options.max_steps = 1_000_000;
    options
}

/// Hairer's driver `dr1_radau5.f` as the `russell_ode` crate runs it to check its port
/// against radau5.f (test `test_radau5_van_der_pol`, "compare with radau5.f"): ε = 1e-6,
/// y0 = (2, −0.6), t in [0, 2], rtol = atol = 1e-4, h0 = 1e-6. radau5.f gives
/// y(2) = (1.706163410178079, −0.8927971289301175) with fcn = 2248, jac = 162, dec = 253,
/// sol = 668, step = 280, accpt = 242, rejct = 8. This solver takes the same path: it
/// matches every count to one (fcn 2247, dec 252 here) and y(2) to 3e-12. The counts are
/// held to ±3 and y to 1e-9, so that a change in rounding (an FMA, another LU order) may
/// move a step but a change in the algorithm shows.
#[test]
fn van_der_pol_matches_radau5_counts() {
    let mut p = van_der_pol(1e-6);
    let options = radau5_options(1e-4, 1e-4);
    let (sol, stats) = solve_radau_with_stats(
        &mut p,
        (0.0, 2.0),
        V2::new(2.0, -0.6),
        &options,
        &RadauControl::default(),
        &mut [],
        |_: &mut _, _, _| {},
    );
    let sol = sol.expect("integrates");
    eprintln!(
        "van der Pol radau5 setting: {stats:?}, y = {:?}",
        sol.y_final
    );
    let close = |ours: usize, theirs: usize| ours.abs_diff(theirs) <= 3;
    assert!(close(stats.n_steps, 280), "{stats:?}");
    assert!(close(stats.n_accepted, 242), "{stats:?}");
    assert!(close(stats.n_rejected, 8), "{stats:?}");
    assert!(close(stats.nfev, 2248), "{stats:?}");
    assert!(close(stats.njev, 162), "{stats:?}");
    assert!(close(stats.n_lu, 253), "{stats:?}");
    assert!(close(stats.n_newton, 668), "{stats:?}");
    assert!((sol.y_final[0] - 1.706_163_410_178_079).abs() < 1e-9);
    assert!((sol.y_final[1] - -0.892_797_128_930_117_5).abs() < 1e-9);
}

/// The Test Set for IVP Solvers (Mazzia & Magherini, Univ. Bari, problem VDPOL): ε = 1e-6,
/// y0 = (2, 0), y(2) = (1.706167732170483, −0.8928097010247975), computed there with RADAU
/// in extended precision. Each decade of tolerance gains about a decade of accuracy; at
/// rtol = 1e-10 the error is held to 1e-8, from the run's own error (printed) with margin.
#[test]
fn van_der_pol_matches_the_test_set_reference() {
    let reference = V2::new(1.706_167_732_170_483, -0.892_809_701_024_797_5);
    let mut errors = Vec::new();
    for rtol in [1e-6, 1e-8, 1e-10] {
        let mut p = van_der_pol(1e-6);
        let options = radau5_options(rtol, rtol);
        let sol = solve_radau(
            &mut p,
            (0.0, 2.0),
            V2::new(2.0, 0.0),
            &options,
            &RadauControl::default(),
            &mut [],
        )
        .expect("integrates");
        let error = ((sol.y_final - reference).component_div(&reference)).amax();
        eprintln!(
            "VDPOL rtol {rtol:e}: relative error {error:e}, {} steps",
            sol.stats.n_steps
        );
        errors.push(error);
    }
    assert!(errors[2] < 1e-8, "{errors:?}");
    assert!(errors[1] < 1e-6, "{errors:?}");
    assert!(errors[0] < 1e-4, "{errors:?}");
}

/// Robertson's reaction; the second rate is written as the conservation law gives it.
struct Robertson;

impl OdeProblem<3> for Robertson {
    fn rhs(&mut self, _t: f64, y: &V3, dy: &mut V3) {
        dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
        dy[2] = 3e7 * y[1] * y[1];
        dy[1] = -dy[0] - dy[2];
    }
}

impl StiffProblem<3> for Robertson {
    fn jacobian(&mut self, _t: f64, y: &V3, j: &mut SMatrix<f64, 3, 3>) {
        *j = SMatrix::<f64, 3, 3>::new(
            -0.04,
            1e4 * y[2],
            1e4 * y[1],
            0.04,
            -1e4 * y[2] - 6e7 * y[1],
            -1e4 * y[1],
            0.0,
            6e7 * y[1],
            0.0,
        );
    }
}

/// Robertson's reaction (Hairer & Wanner II, Eq. IV.1.4) from y = (1, 0, 0) to t = 1e11,
/// sampled at t = 40 and at the end.
///
/// - t = 40: (0.7158270687193433, 9.185534764557105e-6, 0.2841637457661208), the values
///   SUNDIALS' example `cvRoberts_dns` prints to 7 digits (7.158271e-01, 9.185535e-06,
///   2.841637e-01); the tighter digits are those of a high-accuracy run and are confirmed
///   here only to the solver's own accuracy.
/// - t = 1e11: the Test Set's ROBER reference (Mazzia & Magherini),
///   (0.2083340149701255e-7, 0.8333360770334713e-13, 0.9999999791665050).
///
/// At rtol = 1e-10 the relative errors are held to 1e-7 (y1, y3 at 40) and 1e-5 (y2, and
/// everything at 1e11, where y1 ≈ 2e-8 is near its absolute tolerance's reach); the sum
/// y1 + y2 + y3 = 1 is an invariant of the exact flow and of any Runge–Kutta method (it
/// is linear), so it holds to rounding accumulated over the steps.
#[test]
fn robertson_matches_published_values_to_1e11() {
    let mut p = Robertson;
    let options = Options {
        atol_per_component: Some(vec![1e-16, 1e-20, 1e-16]),
        output: Output::Times(vec![40.0, 1e11]),
        ..radau5_options(1e-10, 1e-16)
    };
    let mut sums = 0.0f64;
    let (sol, stats) = solve_radau_with_stats(
        &mut p,
        (0.0, 1e11),
        V3::new(1.0, 0.0, 0.0),
        &options,
        &RadauControl::default(),
        &mut [],
        |_: &mut _, _, y: &V3| sums = sums.max((y.sum() - 1.0).abs()),
    );
    let sol = sol.expect("integrates");
    eprintln!("Robertson to 1e11: {stats:?}, drift of the sum {sums:e}");
    let at40 = V3::new(
        0.715_827_068_719_343_3,
        9.185_534_764_557_105e-6,
        0.284_163_745_766_120_8,
    );
    let at_end = V3::new(
        0.208_334_014_970_125_5e-7,
        0.833_336_077_033_471_3e-13,
        0.999_999_979_166_505,
    );
    let rel = |y: &V3, r: &V3| y.component_div(r).add_scalar(-1.0).abs();
    let e40 = rel(&sol.y[0], &at40);
    let e_end = rel(&sol.y[1], &at_end);
    eprintln!("relative errors at 40: {e40:?}; at 1e11: {e_end:?}");
    assert!(e40[0] < 1e-7 && e40[2] < 1e-7 && e40[1] < 1e-5, "{e40:?}");
    assert!(e_end.amax() < 1e-5, "{e_end:?}");
    assert!(sums < 1e-13, "{sums:e}");
    // A stiff solver's whole point: a few hundred steps over 11 decades of time.
    assert!(stats.n_steps < 2000, "{stats:?}");
}

/// The oscillator x'' = −x is not stiff: Radau and DOPRI5 agree with cos t (and each other)
/// to their tolerance over five periods, with and without events and dense output.
#[test]
fn a_smooth_problem_agrees_with_dopri5_and_the_exact_solution() {
    let mut p = FiniteDifferences(|_t: f64, y: &V2, dy: &mut V2| {
        dy[0] = y[1];
        dy[1] = -y[0];
    });
    let options = Options {
        dense_output: true,
        ..Options::with_tolerances(1e-10, 1e-12)
    };
    let span = (0.0, 10.0 * std::f64::consts::PI);
    let y0 = V2::new(1.0, 0.0);
    let radau = solve_radau(
        &mut p,
        span,
        y0,
        &options,
        &RadauControl::default(),
        &mut [],
    )
    .expect("radau");
    let dopri = solve(&mut p.0, span, y0, &options, &mut []).expect("dopri");
    let dense = radau.dense.as_ref().expect("dense output");
    for k in 0..=200 {
        let t = span.1 * k as f64 / 200.0;
        let exact = V2::new(t.cos(), -t.sin());
        let ours = dense.eval(t).expect("in span");
        let theirs = dopri.dense.as_ref().unwrap().eval(t).unwrap();
        // rtol 1e-10 over five periods: global errors of a few 1e-9; the dense cubic is
        // of order 3 between the nodes, h⁴|y⁗|/384 ≈ 1e-8 at these steps.
        assert!((ours - exact).amax() < 5e-8, "t {t}: {ours:?}");
        assert!((ours - theirs).amax() < 5e-8, "t {t}");
    }
    assert!((radau.y_final - dopri.y_final).amax() < 1e-8);
    eprintln!(
        "oscillator: radau {} steps {} f, dopri {} steps {} f",
        radau.stats.n_steps, radau.stats.nfev, dopri.stats.n_steps, dopri.stats.nfev
    );

    // A terminal event where x first falls through zero, t = π/2, located on the cubic;
    // the output times read it too.
    let options = Options {
        output: Output::Times(vec![0.5, 1.0, 1.5, 2.0]),
        ..Options::with_tolerances(1e-10, 1e-12)
    };
    let mut events = [Event::new(|_t, y: &V2| y[0])
        .direction(Direction::Falling)
        .terminal()];
    let sol = solve_radau(
        &mut p,
        span,
        y0,
        &options,
        &RadauControl::default(),
        &mut events,
    )
    .expect("radau");
    assert_eq!(sol.status, Status::TerminalEvent { event: 0 });
    assert!((sol.t_final - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert_eq!(sol.t, vec![0.5, 1.0, 1.5]);
    for (t, y) in sol.t.iter().zip(&sol.y) {
        assert!((y[0] - t.cos()).abs() < 1e-8, "t {t}");
    }
}

/// The exact Jacobian and forward differences give the same solution to the tolerance:
/// the Jacobian only steers the Newton iteration.
#[test]
fn finite_differences_reach_the_same_solution() {
    let options = radau5_options(1e-6, 1e-6);
    let span = (0.0, 2.0);
    let y0 = V2::new(2.0, 0.0);
    let mut exact = van_der_pol(1e-6);
    let a = solve_radau(
        &mut exact,
        span,
        y0,
        &options,
        &RadauControl::default(),
        &mut [],
    )
    .unwrap();
    let mut fd = FiniteDifferences(exact);
    let b = solve_radau(
        &mut fd,
        span,
        y0,
        &options,
        &RadauControl::default(),
        &mut [],
    )
    .unwrap();
    assert!(
        (a.y_final - b.y_final).amax() < 1e-4,
        "{:?} {:?}",
        a.y_final,
        b.y_final
    );
}

#[test]
fn bad_input_is_refused_naming_the_parameter() {
    let mut p = van_der_pol(1e-3);
    let y0 = V2::new(2.0, 0.0);
    let run = |p: &mut _, options: &Options, control: &RadauControl| {
        solve_radau(p, (0.0, 1.0), y0, options, control, &mut [])
    };
    let msg = |r: Result<Solution<2>, IntegrateError>| match r {
        Err(IntegrateError::InvalidInput(e)) => e.to_string(),
        other => panic!("{other:?}"),
    };
    let ok = Options::default();
    assert!(msg(run(
        &mut p,
        &Options::fixed_step(0.1),
        &RadauControl::default()
    ))
    .contains("adaptive"));
    let control = RadauControl {
        jacobian_reuse: 1.5,
        ..RadauControl::default()
    };
    assert!(msg(run(&mut p, &ok, &control)).contains("radau.jacobian_reuse"));
    let control = RadauControl {
        max_newton: 0,
        ..RadauControl::default()
    };
    assert!(msg(run(&mut p, &ok, &control)).contains("radau.max_newton"));
    let bad_rtol = Options::with_tolerances(-1.0, 1e-9);
    assert!(msg(run(&mut p, &bad_rtol, &RadauControl::default())).contains("rtol"));
}

#[test]
fn an_interrupt_stops_the_run() {
    let stop = Interrupt::new();
    stop.set();
    let options = Options {
        interrupt: stop,
        ..Options::default()
    };
    let mut p = van_der_pol(1e-3);
    let r = solve_radau(
        &mut p,
        (0.0, 1.0),
        V2::new(2.0, 0.0),
        &options,
        &RadauControl::default(),
        &mut [],
    );
    assert_eq!(r, Err(IntegrateError::Interrupted { t: 0.0 }));
}

/// A right-hand side that is NaN past a point: the solver shortens its steps and reports
/// the failure instead of returning NaN.
#[test]
fn a_non_finite_rhs_is_reported() {
    let mut p = FiniteDifferences(|t: f64, y: &V2, dy: &mut V2| {
        dy[0] = if t > 0.5 { f64::NAN } else { y[1] };
        dy[1] = -y[0];
    });
    let r = solve_radau(
        &mut p,
        (0.0, 1.0),
        V2::new(1.0, 0.0),
        &Options::default(),
        &RadauControl::default(),
        &mut [],
    );
    assert!(
        matches!(
            r,
            Err(IntegrateError::NonFinite { t } | IntegrateError::StepSizeUnderflow { t, .. })
                if (t - 0.5).abs() < 1e-6
        ),
        "{r:?}"
    );
}

/// Two unit masses, the first on a soft spring (ω0 = 1), the second tied to it by a stiff
/// spring–damper (damping ratio 0.1) whose axial frequency is 1000 times the slow mode's:
/// the shape of a taut elastic riser. DOPRI5 is held to |hλ| ≲ 3.3 by the axial mode
/// whatever the tolerance, so it needs ≈ 0.5·1000·ω_slow·t steps; Radau's steps follow
/// the slow mode only. Both reach the matrix exponential's y(100) to the tolerance's scale
/// (rtol 1e-6 over 11 periods: a few 1e-6).
#[test]
fn a_stiff_spring_costs_radau_far_fewer_steps_than_dopri5() {
    type V4 = SVector<f64, 4>;
    type M4 = SMatrix<f64, 4, 4>;
    let ratio = 1000.0;
    let slow = std::f64::consts::FRAC_1_SQRT_2;
    let k = (ratio * slow).powi(2) / 2.0;
    let c = 2.0 * 0.1 * (k / 2.0).sqrt();
    #[rustfmt::skip]
    let a = M4::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        -1.0 - k, k, -c, c,
        k, -k, c, -c,
    );
    let mut p = WithJacobian {
        rhs: move |_t: f64, y: &V4, dy: &mut V4| *dy = a * y,
        jacobian: move |_t: f64, _y: &V4, j: &mut M4| *j = a,
    };
    let y0 = V4::new(1.0, 1.0, 0.0, 0.0);
    let span = (0.0, 100.0);
    let options = Options {
        output: Output::Final,
        max_steps: 1_000_000,
        ..Options::with_tolerances(1e-6, 1e-9)
    };
    let exact = (a * span.1).exp() * y0;
    let radau = solve_radau(
        &mut p,
        span,
        y0,
        &options,
        &RadauControl::default(),
        &mut [],
    )
    .unwrap();
    let dopri = solve(&mut p, span, y0, &options, &mut []).unwrap();
    eprintln!(
        "stiff spring 1000: radau {:?}, error {:e}; dopri {:?}, error {:e}",
        radau.stats,
        (radau.y_final - exact).amax(),
        dopri.stats,
        (dopri.y_final - exact).amax()
    );
    assert!((radau.y_final - exact).amax() < 1e-5);
    assert!((dopri.y_final - exact).amax() < 1e-5);
    assert!(radau.stats.n_steps < 1_000, "{:?}", radau.stats);
    assert!(dopri.stats.n_steps > 20_000, "{:?}", dopri.stats);
}

/// The model's right-hand side is generic over its scalar, so its exact Jacobian comes
/// from N evaluations in dual numbers (as `orbit.rs` does for the monodromy): here for van
/// der Pol, matching the hand-written Jacobian to rounding and so giving the same run.
#[test]
fn a_jacobian_from_dual_numbers_plugs_in() {
    use num_dual::{Dual64, DualNum};

    fn vdp<T: DualNum<f64> + Copy>(eps: f64, y: &SVector<T, 2>) -> SVector<T, 2> {
        SVector::from([y[1], ((T::one() - y[0] * y[0]) * y[1] - y[0]) / eps])
    }
    struct Dual {
        eps: f64,
    }
    impl OdeProblem<2> for Dual {
        fn rhs(&mut self, _t: f64, y: &V2, dy: &mut V2) {
            *dy = vdp(self.eps, y);
        }
    }
    impl StiffProblem<2> for Dual {
        fn jacobian(&mut self, _t: f64, y: &V2, jac: &mut SMatrix<f64, 2, 2>) {
            for j in 0..2 {
                let seeded = SVector::<Dual64, 2>::from_fn(|i, _| {
                    Dual64::new(y[i], if i == j { 1.0 } else { 0.0 })
                });
                jac.set_column(j, &vdp(self.eps, &seeded).map(|d| d.eps));
            }
        }
    }
    let y = V2::new(1.3, -0.7);
    let (mut by_hand, mut by_duals) = (SMatrix::zeros(), SMatrix::zeros());
    van_der_pol(1e-6).jacobian(0.0, &y, &mut by_hand);
    Dual { eps: 1e-6 }.jacobian(0.0, &y, &mut by_duals);
    assert!((by_hand - by_duals).amax() <= 1e-15 * by_hand.amax());

    let options = radau5_options(1e-6, 1e-6);
    let run = |p: &mut dyn FnMut(&Options) -> Solution<2>| p(&options);
    let a = run(&mut |o| {
        solve_radau(
            &mut van_der_pol(1e-6),
            (0.0, 2.0),
            V2::new(2.0, 0.0),
            o,
            &RadauControl::default(),
            &mut [],
        )
        .unwrap()
    });
    let b = run(&mut |o| {
        solve_radau(
            &mut Dual { eps: 1e-6 },
            (0.0, 2.0),
            V2::new(2.0, 0.0),
            o,
            &RadauControl::default(),
            &mut [],
        )
        .unwrap()
    });
    assert_eq!(a.stats.n_steps, b.stats.n_steps);
    assert!((a.y_final - b.y_final).amax() < 1e-10);
}

/// A forcing that switches on at t = 1 (a breaking point the problem names): a step ends on
/// it exactly, the steps respect `max_step`, and the solution matches the exact one,
/// y = 1 − e^{−(t − 1)} after the switch, to the tolerance.
#[test]
fn steps_land_on_breaking_points_and_respect_max_step() {
    struct Switch;
    impl OdeProblem<1> for Switch {
        fn rhs(&mut self, t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>) {
            dy[0] = if t < 1.0 { 0.0 } else { 1.0 } - y[0];
        }
        fn next_break(&self, t: f64) -> f64 {
            if t < 1.0 {
                1.0
            } else {
                f64::INFINITY
            }
        }
    }
    let mut p = FiniteDifferences(Switch);
    let options = Options {
        max_step: 0.4,
        ..Options::with_tolerances(1e-8, 1e-10)
    };
    let sol = solve_radau(
        &mut p,
        (0.0, 3.0),
        SVector::from([0.0]),
        &options,
        &RadauControl::default(),
        &mut [],
    )
    .unwrap();
    assert!(sol.t.contains(&1.0), "{:?}", sol.t);
    assert!(sol.t.windows(2).all(|w| w[1] - w[0] <= 0.4 + 1e-15));
    assert!((sol.y_final[0] - (1.0 - (-2f64).exp())).abs() < 1e-7);
}
