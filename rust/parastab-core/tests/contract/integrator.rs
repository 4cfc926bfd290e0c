//! Tests of the DOPRI5 integrator on the sample problems with known answers.

use std::f64::consts::PI;

use nalgebra::SVector;
use parastab_core::integrate::{
    solve, solve_with_observer, Direction, Event, IntegrateError, Options, Output, Status,
};
use parastab_core::samples::{Arenstorf, ExponentialDecay, HarmonicOscillator};
use proptest::prelude::*;

type V2 = SVector<f64, 2>;
type V4 = SVector<f64, 4>;

fn max_abs<const N: usize>(v: &SVector<f64, N>) -> f64 {
    v.amax()
}

/// Least-squares slope of log(err) against log(h).
fn fitted_slope(h: &[f64], err: &[f64]) -> f64 {
    let x: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let y: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

/// Fixed steps on the oscillator over [0, 10]: the global error falls as h⁵. The errors run
/// from 9e-7 (h = 0.2) to 7e-13 (h = 0.0125), above roundoff (~1e-14 after 800 steps), so
/// the fit (measured 5.05) sees truncation only; 0.2 allows for the h⁶ term at the coarse
/// end.
#[test]
fn fixed_step_order_is_five() {
    let mut p = HarmonicOscillator { omega: 1.0 };
    let y0 = V2::new(1.0, 0.0);
    let hs = [0.2, 0.1, 0.05, 0.025, 0.0125];
    let mut errs = Vec::new();
    for &h in &hs {
        let opts = Options {
            output: Output::Final,
            ..Options::fixed_step(h)
        };
        let sol = solve(&mut p, (0.0, 10.0), y0, &opts, &mut []).unwrap();
        assert!((sol.t_final - 10.0).abs() < 1e-15);
        assert_eq!(sol.stats.n_accepted, (10.0 / h).round() as usize);
        errs.push(max_abs(&(sol.y_final - p.exact(10.0, &y0))));
    }
    let slope = fitted_slope(&hs, &errs);
    println!("fixed-step errors {errs:?}, fitted order {slope:.4}");
    assert!((slope - 5.0).abs() < 0.2, "fitted order {slope}");
}

/// Same on y' = −y over [0, 2]: errors 3e-8..8e-13 for h = 0.2..0.025, fitted 5.14 (the
/// h⁶ term still shows at h = 0.2).
#[test]
fn fixed_step_order_is_five_on_decay() {
    let mut p = ExponentialDecay { rate: 1.0 };
    let y0 = SVector::<f64, 1>::new(1.0);
    let hs = [0.2, 0.1, 0.05, 0.025];
    let mut errs = Vec::new();
    for &h in &hs {
        let sol = solve(&mut p, (0.0, 2.0), y0, &Options::fixed_step(h), &mut []).unwrap();
        errs.push((sol.y_final[0] - p.exact(2.0, 1.0)[0]).abs());
    }
    let slope = fitted_slope(&hs, &errs);
    println!("decay fixed-step errors {errs:?}, fitted order {slope:.4}");
    assert!((slope - 5.0).abs() < 0.2, "fitted order {slope}");
}

/// The Fortran `dopri5.f` on Arenstorf with h0 = 1e-4, rtol = atol = 1e-7: the step counts
/// (exactly) and the end state that russell's `test_dopri5_arenstorf_debug.rs` pins from the
/// Fortran run. The end states differ by 2e-14 in position and 1.3e-11 in velocity: the
/// right-hand side's rounding (its operations are ordered differently from the Fortran's)
/// amplified by the orbit's sensitivity over 217 steps; 1e-10 bounds it (russell allows
/// 1e-11 and 1e-9).
#[test]
fn arenstorf_matches_dopri5_fortran() {
    let opts = Options {
        first_step: Some(1e-4),
        output: Output::Final,
        ..Options::with_tolerances(1e-7, 1e-7)
    };
    let sol = solve(
        &mut Arenstorf,
        (0.0, Arenstorf::PERIOD),
        Arenstorf::initial_state(),
        &opts,
        &mut [],
    )
    .unwrap();
    let fortran = V4::new(
        9.940021704030663E-01,
        9.040891036151961E-06,
        1.459758305600828E-03,
        -2.001245515834718E+00,
    );
    println!("{:?} {:?}", sol.stats, sol.y_final);
    assert_eq!(sol.stats.n_steps, 238);
    assert_eq!(sol.stats.n_accepted, 217);
    assert_eq!(sol.stats.n_rejected, 21);
    assert_eq!(sol.stats.nfev, 1 + 6 * 238);
    assert!(max_abs(&(sol.y_final - fortran)) < 1e-10);
}

/// The orbit is periodic: the distance from the start after one period falls with every
/// decade of tolerance from 1e-4 to 1e-10 (measured: 3.2e-1, 1.1e-1, 4.0e-2, 1.4e-3, 7.4e-5,
/// 1.9e-5, 2.4e-6), by at least 1e4 overall, and at rtol = atol = 1e-10 the orbit closes to
/// better than 1e-5. The orbit passes close to the Moon, which amplifies local errors, so
/// the error is several thousand times the tolerance.
#[test]
fn arenstorf_error_falls_with_tolerance() {
    let y0 = Arenstorf::initial_state();
    let mut previous = f64::INFINITY;
    let mut errors = Vec::new();
    for k in 4..=10 {
        let tol = 10f64.powi(-k);
        let opts = Options {
            output: Output::Final,
            ..Options::with_tolerances(tol, tol)
        };
        let sol = solve(&mut Arenstorf, (0.0, Arenstorf::PERIOD), y0, &opts, &mut []).unwrap();
        let err = max_abs(&(sol.y_final - y0));
        println!(
            "tol 1e-{k:<2}: error {err:.3e}, nfev {}, steps {}/{}",
            sol.stats.nfev, sol.stats.n_accepted, sol.stats.n_rejected
        );
        assert!(err < previous, "tol 1e-{k}: {err} vs {previous}");
        errors.push(err);
        previous = err;
    }
    assert!(errors[0] / previous > 1e4, "{errors:?}");
    assert!(previous < 1e-5, "{previous}");
}

/// The interpolant reproduces the step nodes (to roundoff: s = 0 is exact, s = 1 sums two
/// terms), and stops at t_end.
#[test]
fn dense_output_reproduces_nodes() {
    let opts = Options {
        dense_output: true,
        ..Options::with_tolerances(1e-8, 1e-8)
    };
    let y0 = Arenstorf::initial_state();
    let sol = solve(&mut Arenstorf, (0.0, Arenstorf::PERIOD), y0, &opts, &mut []).unwrap();
    let dense = sol.dense.as_ref().unwrap();
    assert_eq!(dense.len(), sol.stats.n_accepted);
    assert_eq!(sol.t.len(), dense.len() + 1);
    let nodes: Vec<f64> = dense.nodes().collect();
    for ((t, y), node) in sol.t.iter().zip(&sol.y).zip(&nodes) {
        assert!((t - node).abs() <= 4.0 * f64::EPSILON * t.abs());
        let d = dense.eval(*t).unwrap();
        assert!(max_abs(&(d - y)) <= 4.0 * f64::EPSILON * max_abs(y).max(1.0));
    }
    assert!(dense.eval(-1e-12).is_none());
    assert!(dense.eval(Arenstorf::PERIOD * (1.0 + 1e-12)).is_none());
    assert!(dense.eval(f64::NAN).is_none());
}

/// One step of size h from the exact state: the interpolant's error at s = 0.3 is O(h⁵),
/// i.e. the continuous extension is of order 4, while the node itself is O(h⁶). Errors run
/// from 2.5e-6 (h = 0.4) to 8.3e-11 (h = 0.05), fitted slope 4.95; 0.3 of slack covers the
/// h⁶ terms.
#[test]
fn dense_output_is_fourth_order() {
    let mut p = HarmonicOscillator { omega: 1.0 };
    let y0 = V2::new(1.0, 0.5);
    let hs = [0.4, 0.2, 0.1, 0.05];
    let mut errs = Vec::new();
    for &h in &hs {
        let opts = Options {
            dense_output: true,
            output: Output::Times(vec![0.3 * h]),
            ..Options::fixed_step(h)
        };
        let sol = solve(&mut p, (0.0, h), y0, &opts, &mut []).unwrap();
        assert_eq!(sol.stats.n_accepted, 1);
        let exact = p.exact(0.3 * h, &y0);
        errs.push(max_abs(&(sol.y[0] - exact)));
        let d = sol.dense.as_ref().unwrap().eval(0.3 * h).unwrap();
        assert!(max_abs(&(d - sol.y[0])) <= 1e-16);
    }
    let slope = fitted_slope(&hs, &errs);
    println!("interpolant local errors {errs:?}, slope {slope:.3}");
    assert!((slope - 5.0).abs() < 0.3, "local slope {slope}");
}

/// Between the nodes of an adaptive run the dense solution stays within the tolerance's
/// order of the exact one: with rtol = atol = 1e-10 the global error over [0, 20] is
/// ~1e-9, and the interpolant adds less than that.
#[test]
fn dense_solution_is_accurate_everywhere() {
    let mut p = HarmonicOscillator { omega: 2.0 };
    let y0 = V2::new(0.3, -1.0);
    let opts = Options {
        dense_output: true,
        output: Output::Final,
        ..Options::with_tolerances(1e-10, 1e-10)
    };
    let sol = solve(&mut p, (0.0, 20.0), y0, &opts, &mut []).unwrap();
    let dense = sol.dense.unwrap();
    let worst = (0..=2000)
        .map(|i| {
            let t = 20.0 * f64::from(i) / 2000.0;
            max_abs(&(dense.eval(t).unwrap() - p.exact(t, &y0)))
        })
        .fold(0.0, f64::max);
    println!("dense-solution worst error {worst:.3e}");
    assert!(worst < 1e-8, "{worst}");
}

/// `t_eval` outputs land exactly on the requested times and match the analytic solution to
/// the tolerance's order: ~5e-11 here for rtol = atol = 1e-11 on [0, 10].
#[test]
fn t_eval_matches_analytic() {
    let times: Vec<f64> = (0..=100).map(|i| 0.1 * f64::from(i)).collect();
    let mut osc = HarmonicOscillator { omega: 1.5 };
    let y0 = V2::new(1.0, 0.0);
    let opts = Options {
        output: Output::Times(times.clone()),
        ..Options::with_tolerances(1e-11, 1e-11)
    };
    let sol = solve(&mut osc, (0.0, 10.0), y0, &opts, &mut []).unwrap();
    // Exactly the requested times, not times within roundoff of them.
    assert_eq!(sol.t, times);
    let worst = sol
        .t
        .iter()
        .zip(&sol.y)
        .map(|(t, y)| max_abs(&(y - osc.exact(*t, &y0))))
        .fold(0.0, f64::max);
    println!("oscillator t_eval worst error {worst:.3e}");
    assert!(worst < 1e-9, "{worst}");
    assert!(max_abs(&(sol.y[0] - y0)) <= 0.0);
    assert!(max_abs(&(sol.y[100] - sol.y_final)) <= 0.0);

    let mut decay = ExponentialDecay { rate: 0.7 };
    let y0 = SVector::<f64, 1>::new(2.0);
    let opts = Options {
        output: Output::Times(vec![0.05, 1.0, 2.5, 5.0]),
        ..Options::with_tolerances(1e-10, 1e-12)
    };
    let sol = solve(&mut decay, (0.0, 5.0), y0, &opts, &mut []).unwrap();
    for (t, y) in sol.t.iter().zip(&sol.y) {
        let exact = decay.exact(*t, 2.0)[0];
        assert!((y[0] - exact).abs() < 1e-9 * exact.abs(), "t = {t}");
    }
}

/// x = cos t crosses zero at π/2 + kπ: falling at π/2 and 5π/2, rising at 3π/2. With
/// rtol = atol = 1e-12 the state is good to ~1e-11, so the event times are too; 1e-10
/// leaves a margin. Only the requested direction is reported.
#[test]
fn events_fire_at_zero_crossings_in_direction() {
    let mut p = HarmonicOscillator { omega: 1.0 };
    let y0 = V2::new(1.0, 0.0);
    let opts = Options {
        output: Output::Final,
        ..Options::with_tolerances(1e-12, 1e-12)
    };
    let mut events = [
        Event::new(|_t, y: &V2| y[0]),
        Event::new(|_t, y: &V2| y[0]).direction(Direction::Rising),
        Event::new(|_t, y: &V2| y[0]).direction(Direction::Falling),
        // A time event: fires once at t = 3.
        Event::new(|t, _y: &V2| t - 3.0),
    ];
    let sol = solve(&mut p, (0.0, 10.0), y0, &opts, &mut events).unwrap();
    assert_eq!(sol.status, Status::Success);
    let times = |i: usize| -> Vec<f64> { sol.events[i].iter().map(|e| e.t).collect() };
    let check = |got: Vec<f64>, want: &[f64]| {
        assert_eq!(got.len(), want.len(), "{got:?} vs {want:?}");
        for (g, w) in got.iter().zip(want) {
            assert!((g - w).abs() < 1e-10, "{g} vs {w}: {:.2e}", (g - w).abs());
        }
    };
    let all = [PI / 2.0, 1.5 * PI, 2.5 * PI];
    let worst = sol.events[0]
        .iter()
        .zip(&all)
        .map(|(e, w)| (e.t - w).abs())
        .fold(0.0, f64::max);
    println!("event time worst error {worst:.3e}");
    check(times(0), &all);
    check(times(1), &[1.5 * PI]);
    check(times(2), &[PI / 2.0, 2.5 * PI]);
    check(times(3), &[3.0]);
    // The time event is exact to ulps: g is linear in t and does not see the state.
    assert!((sol.events[3][0].t - 3.0).abs() < 4.0 * f64::EPSILON * 3.0);
    for hit in &sol.events[0] {
        assert!(hit.y[0].abs() < 1e-10);
        assert!(max_abs(&(hit.y - p.exact(hit.t, &y0))) < 1e-10);
    }
}

/// A terminal event stops the integration at the event: the final state is the event's,
/// the step output ends there and so does the dense solution.
#[test]
fn terminal_event_stops() {
    let mut p = HarmonicOscillator { omega: 1.0 };
    let y0 = V2::new(1.0, 0.0);
    let times: Vec<f64> = (0..=20).map(|i| 0.5 * f64::from(i)).collect();
    let opts = Options {
        dense_output: true,
        output: Output::Times(times),
        ..Options::with_tolerances(1e-12, 1e-12)
    };
    let mut events = [
        Event::new(|_t, y: &V2| y[1]).direction(Direction::Rising),
        Event::new(|_t, y: &V2| y[0])
            .direction(Direction::Rising)
            .terminal(),
    ];
    let sol = solve(&mut p, (0.0, 10.0), y0, &opts, &mut events).unwrap();
    assert_eq!(sol.status, Status::TerminalEvent { event: 1 });
    assert!((sol.t_final - 1.5 * PI).abs() < 1e-10);
    assert!(max_abs(&(sol.y_final - V2::new(0.0, 1.0))) < 1e-10);
    // v = −sin t rises through 0 at π only, before the stop.
    assert_eq!(sol.events[0].len(), 1);
    assert!((sol.events[0][0].t - PI).abs() < 1e-10);
    // t_eval stops at the last time before the event, 4.5 < 3π/2 ≈ 4.71.
    assert_eq!(sol.t.len(), 10);
    assert!((sol.t.last().unwrap() - 4.5).abs() < 1e-15);
    let dense = sol.dense.unwrap();
    assert!((dense.t_span().1 - sol.t_final).abs() <= 0.0);
    assert!(dense.eval(sol.t_final + 1e-9).is_none());

    // Terminal after the second crossing, with step output: the last point is the event.
    let mut events = [Event::new(|_t, y: &V2| y[0]).terminal_after(2)];
    let sol = solve(&mut p, (0.0, 10.0), y0, &Options::default(), &mut events).unwrap();
    assert_eq!(sol.status, Status::TerminalEvent { event: 0 });
    assert_eq!(sol.events[0].len(), 2);
    assert!((sol.t_final - 1.5 * PI).abs() < 1e-6);
    assert!((sol.t.last().unwrap() - sol.t_final).abs() <= 0.0);
}

/// The observer sees t0, every accepted node and nothing else, and can read the problem.
#[test]
fn observer_sees_every_accepted_step() {
    let mut p = HarmonicOscillator { omega: 1.0 };
    let y0 = V2::new(1.0, 0.0);
    let mut seen = Vec::new();
    let sol = solve_with_observer(
        &mut p,
        (0.0, 5.0),
        y0,
        &Options::default(),
        &mut [],
        |p: &mut HarmonicOscillator, t, y: &V2| {
            seen.push((t, 0.5 * (y[1] * y[1] + p.omega * y[0] * y[0])))
        },
    )
    .unwrap();
    assert_eq!(seen.len(), sol.t.len());
    for ((t, energy), ts) in seen.iter().zip(&sol.t) {
        assert!((t - ts).abs() <= 0.0);
        assert!((energy - 0.5).abs() < 1e-5);
    }
}

/// Counters are consistent: every attempt costs six evaluations, plus f(t0) and `hinit`.
#[test]
fn statistics_are_consistent() {
    let sol = solve(
        &mut Arenstorf,
        (0.0, Arenstorf::PERIOD),
        Arenstorf::initial_state(),
        &Options::default(),
        &mut [],
    )
    .unwrap();
    let s = sol.stats;
    assert_eq!(s.n_steps, s.n_accepted + s.n_rejected);
    assert_eq!(s.nfev, 2 + 6 * s.n_steps);
    assert!(s.n_rejected > 0);
    assert_eq!(sol.t.len(), s.n_accepted + 1);
    assert!(sol.h_next > 0.0);
}

/// `max_step` bounds every step.
#[test]
fn max_step_is_respected() {
    let opts = Options {
        max_step: 0.01,
        ..Options::default()
    };
    let mut p = ExponentialDecay { rate: 1.0 };
    let sol = solve(
        &mut p,
        (0.0, 1.0),
        SVector::<f64, 1>::new(1.0),
        &opts,
        &mut [],
    )
    .unwrap();
    assert!(sol
        .t
        .windows(2)
        .all(|w| w[1] - w[0] <= 0.01 * (1.0 + 1e-12)));
    assert!(sol.stats.n_accepted >= 100);
}

/// A per-component atol is accepted and used: a zero atol on a component that stays zero
/// does not poison the norm (0/0 counts as 0).
#[test]
fn per_component_atol() {
    let mut p = |_t: f64, y: &V2, dy: &mut V2| {
        dy[0] = -y[0];
        dy[1] = 0.0;
    };
    let opts = Options {
        atol_per_component: Some(vec![1e-10, 0.0]),
        ..Options::with_tolerances(1e-8, 1.0)
    };
    let sol = solve(&mut p, (0.0, 3.0), V2::new(1.0, 0.0), &opts, &mut []).unwrap();
    assert!((sol.y_final[0] - (-3.0f64).exp()).abs() < 1e-7);
    assert!(sol.y_final[1].abs() <= 0.0);
}

fn assert_invalid<const N: usize>(
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    opts: &Options,
    events: &mut [Event<'_, N>],
) {
    let mut p = |_t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>| *dy = -y;
    match solve(&mut p, t_span, y0, opts, events) {
        Err(IntegrateError::InvalidInput(e)) => println!("rejected: {e}"),
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

/// Every out-of-range input returns `InvalidInput`, with a message naming it.
#[test]
fn bad_inputs_are_rejected() {
    let y0 = V2::new(1.0, 0.0);
    let ok = Options::default();
    let span = (0.0, 1.0);
    assert_invalid(
        span,
        y0,
        &ok,
        &mut [Event::new(|_t, _y: &V2| 1.0).terminal_after(0)],
    );
    for t_span in [
        (1.0, 0.0),
        (1.0, 1.0),
        (f64::NAN, 1.0),
        (0.0, f64::INFINITY),
    ] {
        assert_invalid(t_span, y0, &ok, &mut []);
    }
    assert_invalid(span, V2::new(f64::NAN, 0.0), &ok, &mut []);
    assert_invalid(span, V2::new(0.0, f64::NEG_INFINITY), &ok, &mut []);
    assert_invalid(span, SVector::<f64, 0>::zeros(), &ok, &mut []);
    let bad = [
        Options {
            rtol: 0.0,
            ..ok.clone()
        },
        Options {
            rtol: -1e-6,
            ..ok.clone()
        },
        Options {
            rtol: f64::NAN,
            ..ok.clone()
        },
        Options {
            rtol: f64::INFINITY,
            ..ok.clone()
        },
        Options {
            atol: -1.0,
            ..ok.clone()
        },
        Options {
            atol: f64::NAN,
            ..ok.clone()
        },
        Options {
            atol_per_component: Some(vec![1e-9]),
            ..ok.clone()
        },
        Options {
            atol_per_component: Some(vec![1e-9, -1.0]),
            ..ok.clone()
        },
        Options {
            atol_per_component: Some(vec![1e-9, f64::NAN]),
            ..ok.clone()
        },
        Options {
            first_step: Some(0.0),
            ..ok.clone()
        },
        Options {
            first_step: Some(-0.1),
            ..ok.clone()
        },
        Options {
            first_step: Some(f64::NAN),
            ..ok.clone()
        },
        Options {
            first_step: Some(f64::INFINITY),
            ..ok.clone()
        },
        Options {
            adaptive: false,
            ..ok.clone()
        },
        Options {
            max_step: 0.0,
            ..ok.clone()
        },
        Options {
            max_step: -1.0,
            ..ok.clone()
        },
        Options {
            max_step: f64::NAN,
            ..ok.clone()
        },
        Options {
            max_steps: 0,
            ..ok.clone()
        },
        Options {
            output: Output::Times(vec![0.5, 0.2]),
            ..ok.clone()
        },
        Options {
            output: Output::Times(vec![0.5, 0.5]),
            ..ok.clone()
        },
        Options {
            output: Output::Times(vec![-0.1, 0.5]),
            ..ok.clone()
        },
        Options {
            output: Output::Times(vec![0.5, 1.5]),
            ..ok.clone()
        },
        Options {
            output: Output::Times(vec![f64::NAN]),
            ..ok.clone()
        },
    ];
    for opts in &bad {
        assert_invalid(span, y0, opts, &mut []);
    }
    let controls = [
        (0, 1.0),
        (0, 0.0),
        (1, 0.0),
        (1, 1.5),
        (2, 0.5),
        (3, -0.1),
        (3, 0.3),
        (3, f64::NAN),
    ];
    for (field, value) in controls {
        let mut control = ok.control;
        match field {
            0 => control.safety = value,
            1 => control.fac_min = value,
            2 => control.fac_max = value,
            _ => control.beta = value,
        }
        assert_invalid(
            span,
            y0,
            &Options {
                control,
                ..ok.clone()
            },
            &mut [],
        );
    }
}

/// A right-hand side that is NaN from the start, or from t = 1 on, gives `NonFinite`: at
/// t0 at once; near t = 1 after shorter and shorter steps fail to get past it.
#[test]
fn nan_rhs_returns_non_finite() {
    let mut at_start = |_t: f64, _y: &V2, dy: &mut V2| *dy = V2::repeat(f64::NAN);
    let err = solve(
        &mut at_start,
        (0.0, 2.0),
        V2::zeros(),
        &Options::default(),
        &mut [],
    );
    assert_eq!(err.unwrap_err(), IntegrateError::NonFinite { t: 0.0 });

    let mut later = |t: f64, y: &V2, dy: &mut V2| {
        *dy = if t > 1.0 { V2::repeat(f64::NAN) } else { -y };
    };
    let err = solve(
        &mut later,
        (0.0, 2.0),
        V2::repeat(1.0),
        &Options::default(),
        &mut [],
    );
    match err {
        Err(e @ IntegrateError::NonFinite { t }) => {
            println!("{e}");
            assert!((t - 1.0).abs() < 1e-6, "{t}");
        }
        other => panic!("expected NonFinite, got {other:?}"),
    }

    // A state-dependent NaN that shorter steps avoid is no failure: √y for y → 0⁺ along
    // y' = −√y, y(0) = 1, whose solution (1 − t/2)² reaches 0 at t = 2; stop before.
    let mut sqrt = |_t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>| dy[0] = -y[0].sqrt();
    let sol = solve(
        &mut sqrt,
        (0.0, 1.9),
        SVector::<f64, 1>::new(1.0),
        &Options::default(),
        &mut [],
    )
    .unwrap();
    assert!((sol.y_final[0] - 0.05f64.powi(2)).abs() < 1e-7);

    // Fixed steps cannot shorten: NonFinite at once.
    let err = solve(
        &mut later,
        (0.0, 2.0),
        V2::repeat(1.0),
        &Options::fixed_step(0.3),
        &mut [],
    );
    assert!(
        matches!(err, Err(IntegrateError::NonFinite { .. })),
        "{err:?}"
    );
}

/// y' = y², y(0) = 1 blows up at t = 1: the steps shrink to the resolution of t there.
#[test]
fn singular_problem_underflows() {
    let mut p = |_t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>| dy[0] = y[0] * y[0];
    let err = solve(
        &mut p,
        (0.0, 2.0),
        SVector::<f64, 1>::new(1.0),
        &Options::default(),
        &mut [],
    );
    match err {
        Err(e @ IntegrateError::StepSizeUnderflow { t, h }) => {
            println!("{e}");
            assert!((t - 1.0).abs() < 1e-6 && h < 1e-12, "{t} {h}");
        }
        other => panic!("expected StepSizeUnderflow, got {other:?}"),
    }
}

/// A stiff problem y' = −1e6 (y − cos t) needs ~3e6 explicit steps over [0, 10]:
/// `max_steps` stops it with MaxStepsReached.
#[test]
fn stiff_problem_hits_max_steps() {
    let mut p =
        |t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>| dy[0] = -1e6 * (y[0] - t.cos());
    let opts = Options {
        max_steps: 5000,
        output: Output::Final,
        ..Options::default()
    };
    let err = solve(
        &mut p,
        (0.0, 10.0),
        SVector::<f64, 1>::new(0.0),
        &opts,
        &mut [],
    );
    match err {
        Err(e @ IntegrateError::MaxStepsReached { t, steps }) => {
            println!("{e}");
            assert_eq!(steps, 5000);
            assert!(t > 0.0 && t < 0.1, "{t}");
        }
        other => panic!("expected MaxStepsReached, got {other:?}"),
    }
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(0.0),
        -1e3..1e3f64,
        -1e-3..1e-3f64,
    ]
}

proptest! {
    // 256 cases by default; CI raises PROPTEST_CASES. Shrunk failures are printed, not saved
    // (an integration test has no lib.rs beside it for proptest's regression files).
    #![proptest_config(ProptestConfig {
        failure_persistence: None,
        ..ProptestConfig::default()
    })]

    /// Arbitrary (often absurd) inputs return Ok or Err, never panic.
    #[test]
    fn never_panics(
        t0 in any_f64(), tf in any_f64(), y in any_f64(), rtol in any_f64(), atol in any_f64(),
        first in proptest::option::of(any_f64()), max_step in any_f64(),
        te in proptest::collection::vec(any_f64(), 0..4), adaptive in any::<bool>(),
    ) {
        let opts = Options {
            rtol, atol, first_step: first, max_step, adaptive, max_steps: 2000,
            output: Output::Times(te), ..Options::default()
        };
        let mut p = ExponentialDecay { rate: 1.0 };
        let mut events = [Event::new(|_t, y: &SVector<f64, 1>| y[0] - 0.5)];
        let _ = solve(&mut p, (t0, tf), SVector::<f64, 1>::new(y), &opts, &mut events);
    }

    /// On exponential decay the global error stays within a small multiple of the tolerance
    /// (DOPRI5 with local extrapolation is usually below it; 10 is the margin), and t_eval
    /// values equal the dense solution's.
    #[test]
    fn decay_error_tracks_tolerance(
        rate in 0.1..5.0f64, y0 in -10.0..10.0f64, k in 4..11i32,
    ) {
        prop_assume!(y0.abs() > 1e-3);
        let rtol = 10f64.powi(-k);
        let atol = rtol * 1e-3;
        let times = vec![0.25, 0.5, 1.0, 2.0];
        let opts = Options {
            output: Output::Times(times.clone()),
            dense_output: true,
            ..Options::with_tolerances(rtol, atol)
        };
        let mut p = ExponentialDecay { rate };
        let sol = solve(&mut p, (0.0, 2.0), SVector::<f64, 1>::new(y0), &opts, &mut []).unwrap();
        let dense = sol.dense.as_ref().unwrap();
        for (t, y) in sol.t.iter().zip(&sol.y) {
            let exact = p.exact(*t, y0)[0];
            prop_assert!((y[0] - exact).abs() <= 10.0 * (rtol * exact.abs() + atol),
                "t {} err {:e}", t, (y[0] - exact).abs());
            prop_assert!((dense.eval(*t).unwrap()[0] - y[0]).abs() <= 1e-15 * y[0].abs());
        }
    }
}
