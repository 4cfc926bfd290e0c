//! The dual-number Jacobian against central differences of the right-hand side at states
//! where some operation's derivative used to be NaN though the function is smooth: α = 90°
//! (w = 0, where num-dual's atan2 differentiated atan(s/w)), pure crossflow (v = w = 0),
//! a body at rest in the air (u = v = w = 0, where the force is quadratic in the
//! velocity and its derivative is zero), and a body's air velocity within 1e-154 of its
//! axis (where s² is subnormal and num-dual's square root overflowed).

use parastab_core::model::{jacobian, pitched_state, rhs, State, N_DYNAMIC};
use parastab_core::samples::{fig9, paper_ratios, paper_sample};
use parastab_core::{AeroModel, System};

/// The three aerodynamic models: Eq. 28 (linear), Eq. 36 (cubic) and tables.
fn systems() -> Vec<(&'static str, System)> {
    let deg = |a: f64| a.to_radians();
    let alpha: Vec<f64> = [0.0, 10.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0]
        .map(deg)
        .to_vec();
    let table = |cn: [f64; 8], ct0: f64| {
        let ct: Vec<f64> = alpha.iter().map(|a| ct0 * a.cos()).collect();
        AeroModel::table(&alpha, &cn, &ct).unwrap()
    };
    let tables = System::new(
        paper_ratios().dimensionless().unwrap(),
        table([0.0, 0.2, 0.5, 0.7, 0.6, 0.4, 0.2, 0.0], 1.0),
        table([0.0, 0.15, 0.45, 0.8, 0.9, 0.7, 0.35, 0.0], 0.5),
    )
    .unwrap();
    vec![
        ("linear", paper_sample(1.0)),
        ("cubic", fig9()),
        ("table", tables),
    ]
}

/// A generic off-axis state: every rate nonzero, both bodies pitched.
fn base() -> State<f64> {
    let mut y = pitched_state(0.4);
    for (k, v) in [
        (1, 0.05),
        (4, -0.03),
        (6, 0.02),
        (7, 0.03),
        (8, -0.01),
        (9, 0.02),
    ] {
        y[k] = v;
    }
    for (k, v) in [
        (10, -0.02),
        (11, 0.04),
        (12, 0.1),
        (14, 0.05),
        (17, -0.1),
        (20, 0.07),
    ] {
        y[k] = v;
    }
    y
}

/// The states of the issue and their relatives, named.
fn states() -> Vec<(&'static str, State<f64>)> {
    let b = base();
    let with = |changes: &[(usize, f64)]| {
        let mut y = b;
        for &(k, v) in changes {
            y[k] = v;
        }
        y
    };
    vec![
        ("parachute at 90°: w1 = 0", with(&[(2, 0.0)])),
        // The payload's air velocity is at its centre of pressure: (u3 + r4 q3, v3 − r4 p3, w3).
        ("payload at 90°: w3 = 0", with(&[(5, 0.0)])),
        (
            "both at 90°",
            with(&[(0, -1.0), (2, 0.0), (3, -1.0), (5, 0.0)]),
        ),
        ("parachute in pure crossflow", with(&[(1, 0.0), (2, 0.0)])),
        (
            "payload in pure crossflow",
            with(&[(4, 0.0), (5, 0.0), (10, 0.0)]),
        ),
        (
            "parachute at rest in the air",
            with(&[(0, 0.0), (1, 0.0), (2, 0.0)]),
        ),
        (
            "payload at rest in the air",
            with(&[(3, 0.0), (4, 0.0), (5, 0.0), (10, 0.0), (11, 0.0)]),
        ),
        // Issue 13: near the axis s² = u² + v² is subnormal, where num-dual's √ formed
        // 1/s² = inf (a table's C_T, odd in α on its first interval, then gave NaN).
        (
            "parachute near its axis: v1 = 2e-162",
            with(&[(0, 0.0), (1, 2e-162)]),
        ),
        (
            "parachute near its axis: v1 = 1e-155",
            with(&[(0, 0.0), (1, 1e-155)]),
        ),
        (
            "parachute near its axis: u1 = v1 = 1e-160",
            with(&[(0, 1e-160), (1, 1e-160)]),
        ),
        (
            "payload near its axis: v3 = 1e-155",
            with(&[(3, 0.0), (4, 1e-155), (10, 0.0), (11, 0.0)]),
        ),
        (
            "payload near its axis: u3 = -3e-158",
            with(&[(3, -3e-158), (4, 0.0), (10, 0.0), (11, 0.0)]),
        ),
    ]
}

#[test]
fn jacobian_is_finite_and_matches_central_differences_where_alpha_is_90_degrees() {
    for (model, s) in systems() {
        for (name, y) in states() {
            let f = rhs(&s, &y).dy;
            assert!(f.iter().all(|x| x.is_finite()), "{model}, {name}: rhs");
            let jac = jacobian(&s, &y);
            let nan = jac.iter().filter(|x| !x.is_finite()).count();
            assert_eq!(nan, 0, "{model}, {name}: {nan} entries not finite");
            for j in 0..N_DYNAMIC {
                let h = 1e-6;
                let (mut up, mut down) = (y, y);
                up[j] += h;
                down[j] -= h;
                let fd = (rhs(&s, &up).dy - rhs(&s, &down).dy) / (2.0 * h);
                for i in 0..N_DYNAMIC {
                    // Truncation O(h²), rounding ε/h ≈ 1e-10; at the origin of a body's air
                    // velocity the force is quadratic, so the difference is off by O(h), and
                    // a table's spline knots (C² only) leave O(h) too.
                    let tol = 1e-5 * jac[(i, j)].abs().max(1.0);
                    assert!(
                        (jac[(i, j)] - fd[i]).abs() < tol,
                        "{model}, {name}: d{i}/d{j} = {} by duals, {} by differences",
                        jac[(i, j)],
                        fd[i]
                    );
                }
            }
        }
    }
}
