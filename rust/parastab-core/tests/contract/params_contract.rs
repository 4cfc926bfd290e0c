//! The construction contract over extreme inputs: a system is either rejected with a
//! documented [`ParamError`], or everything it derives is finite: Fr, Fr_m, f0, the C_N
//! slopes, the G coefficients of the linear analysis, and the right-hand side and riser
//! force at the reference state and at `params::disturbed_state`. Other moderate states
//! are only counted: a system whose scales span hundreds of orders of magnitude may still
//! overflow somewhere.
//!
//! Inputs are drawn log-uniformly across their whole accepted ranges (down to subnormals
//! and up to 1e308). The default case count is small for CI; `PROPTEST_CASES=100000 cargo
//! test --release -p parastab-core --test params_contract -- --nocapture` runs a long fuzz
//! and prints the counts by outcome.

use std::sync::atomic::{AtomicUsize, Ordering};

use parastab_core::linear::g_coefficients;
use parastab_core::model::{pitched_state, reference_state, rhs, State};
use parastab_core::{
    AeroModel, Dimensionless, Froude, I1Convention, ParamError, Physical, Ratios, System,
};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

/// 10^x: nine times in ten x is within 1.5 of `centre` (a plausible value), else uniform
/// in [lo, hi] (x < −308 reaches the subnormals), so that most cases have one or two
/// extreme inputs among plausible ones.
fn log_uniform(centre: f64, lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![9 => centre - 1.5..centre + 1.5, 1 => lo..hi].prop_map(|x| 10f64.powf(x))
}

/// ±[`log_uniform`], or 0 one time in eight; positive three times in four.
fn signed(centre: f64, lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (0..8u8, log_uniform(centre, lo, hi)).prop_map(|(k, x)| match k {
        0 => 0.0,
        1 | 2 => -x,
        _ => x,
    })
}

/// A value in (0, 1): 10^x or 1 − 10^x, x in [−320, 0].
fn fraction() -> impl Strategy<Value = f64> {
    let x = prop_oneof![9 => -2.0..-0.01f64, 1 => -320.0..0.0f64];
    (x, any::<bool>()).prop_map(|(x, near_one)| {
        let t = 10f64.powf(x);
        if near_one {
            1.0 - t
        } else {
            t
        }
    })
}

/// Linear aerodynamics: (C_Nα1, C_T1, C_Nα3, C_T3).
fn aero() -> impl Strategy<Value = [f64; 4]> {
    [
        signed(0.0, -320.0, 308.5),
        signed(0.0, -320.0, 308.5),
        signed(0.0, -320.0, 308.5),
        signed(0.0, -320.0, 308.5),
    ]
}

fn models(a: [f64; 4]) -> Result<(AeroModel, AeroModel), ParamError> {
    Ok((
        AeroModel::linear(a[0], a[1])?,
        AeroModel::linear(a[2], a[3])?,
    ))
}

/// A dimensionless set (r1 + r2 + r3 = 1 by construction, CT0 in equilibrium).
fn dimensionless() -> impl Strategy<Value = Result<System, ParamError>> {
    let sizes = [
        log_uniform(2.3, -325.0, 308.5),
        log_uniform(1.2, -325.0, 308.5),
        log_uniform(3.7, -325.0, 308.5),
        log_uniform(3.3, -325.0, 308.5),
    ];
    let lengths = [
        log_uniform(0.0, -325.0, 308.0),
        log_uniform(0.0, -325.0, 308.0),
        log_uniform(0.0, -325.0, 308.0),
    ];
    (
        sizes,
        lengths,
        signed(-1.0, -325.0, 308.5),
        log_uniform(0.0, -325.0, 308.5),
        fraction(),
        aero(),
    )
        .prop_map(|([k1, i1, k3, i3], l, r4, r_a, r1g, a)| {
            let total = l[0] + l[1] + l[2];
            let (chute, payload) = models(a)?;
            let ct0 = a[1] + r_a * a[3];
            let d = Dimensionless {
                k1,
                i1,
                k3,
                i3,
                r1: l[0] / total,
                r2: l[1] / total,
                r3: l[2] / total,
                r4,
                r_a,
                r1g,
                r3g: 1.0 - r1g,
                ct0,
            };
            System::new(d, chute, payload)
        })
}

/// The paper's convenient ratios, each across its accepted range.
fn ratios() -> impl Strategy<Value = Result<System, ParamError>> {
    let wide = || log_uniform(0.0, -325.0, 308.5);
    (
        [wide(), wide(), wide(), wide(), wide(), wide(), wide()],
        [signed(-0.5, -325.0, 308.5), signed(-0.5, -325.0, 308.5)],
        fraction(),
        (
            log_uniform(1.0, -325.0, 308.5),
            any::<bool>(),
            any::<bool>(),
        ),
        aero(),
    )
        .prop_map(
            |([r_a, rd1, r21, ci1, r3t, rd3, ci3], [bm, r4t], r1g, (fr, ratio, paper), a)| {
                let (chute, payload) = models(a)?;
                let r = Ratios {
                    ct1: a[1],
                    ct3: a[3],
                    r_a,
                    bm: bm.abs(),
                    bi: bm.abs() * 0.4,
                    r1g,
                    rd1,
                    r21,
                    ci1,
                    r4t,
                    r3t,
                    rd3,
                    ci3,
                    froude: if ratio {
                        Froude::Ratio(fr)
                    } else {
                        Froude::Value(fr)
                    },
                    i1_convention: if paper {
                        I1Convention::Paper
                    } else {
                        I1Convention::Consistent
                    },
                };
                System::new(r.dimensionless()?, chute, payload)
            },
        )
}

/// Physical inputs in SI units.
fn physical() -> impl Strategy<Value = Result<System, ParamError>> {
    let wide = || log_uniform(0.0, -325.0, 308.5);
    (
        [wide(), wide(), wide(), wide(), wide(), wide(), wide()],
        [wide(), wide(), wide(), wide(), wide()],
        signed(-1.0, -325.0, 308.5),
        aero(),
    )
        .prop_map(
            |([m1, m3, i1, i3, ma, ia, d1], [d3, l1, l2, l3, rho], l4, a)| {
                let (chute, payload) = models(a)?;
                let p = Physical {
                    m1,
                    m3,
                    i1,
                    i3,
                    ma,
                    ia,
                    d1,
                    d3,
                    l1,
                    l2,
                    l3,
                    l4,
                    rho,
                    g: 9.81,
                    ct1: a[1],
                    ct3: a[3],
                };
                System::new(p.dimensionless()?.0, chute, payload)
            },
        )
}

/// Other moderate states, beyond the contract (reported, not asserted): pitches of 5° and
/// 45°, and one off the pitch plane. A system whose scales span hundreds of orders of
/// magnitude can be finite at the two checked states and overflow at another.
fn other_states() -> Vec<State<f64>> {
    let mut y = pitched_state(0.3);
    for (k, v) in [
        (1, 0.02),
        (4, -0.01),
        (6, 0.01),
        (8, 0.02),
        (10, -0.01),
        (12, 0.1),
    ] {
        y[k] = v;
    }
    vec![
        pitched_state(5f64.to_radians()),
        pitched_state(45f64.to_radians()),
        y,
    ]
}

/// Checks the contract; Ok(true) if accepted, Ok(false) if rejected.
fn check(
    built: Result<System, ParamError>,
    derived: &AtomicUsize,
    elsewhere: &AtomicUsize,
) -> Result<bool, TestCaseError> {
    let s = match built {
        Ok(s) => s,
        Err(e) => {
            // Documented: every ParamError names what it rejects.
            let text = e.to_string();
            prop_assert!(text.contains(" = "), "{}", text);
            if text.contains("derived value") {
                derived.fetch_add(1, Ordering::Relaxed);
            }
            return Ok(false);
        }
    };
    let d = &s.params;
    for (name, x) in [
        ("Fr", d.froude()),
        ("Fr_m", d.froude_min()),
        ("f0", s.reference_riser_force()),
        ("CNa1", s.parachute.cn_alpha0()),
        ("CNa3", s.payload.cn_alpha0()),
    ] {
        prop_assert!(x.is_finite(), "{} = {} for {:?}", name, x, s);
    }
    for (k, g) in g_coefficients(&s).iter().enumerate() {
        prop_assert!(g.is_finite(), "G{} = {} for {:?}", k + 1, g, s);
    }
    let checked = [reference_state(), parastab_core::params::disturbed_state()];
    for (i, y) in checked.iter().enumerate() {
        let out = rhs(&s, y);
        prop_assert!(
            out.riser_force.is_finite(),
            "riser force at state {} of {:?}",
            i,
            s
        );
        prop_assert!(
            out.dy.iter().all(|x| x.is_finite()),
            "rhs at state {} of {:?}: {:?}",
            i,
            s,
            out.dy
        );
    }
    let finite = |y: &State<f64>| {
        let out = rhs(&s, y);
        out.riser_force.is_finite() && out.dy.iter().all(|x| x.is_finite())
    };
    if !other_states().iter().all(finite) {
        elsewhere.fetch_add(1, Ordering::Relaxed);
    }
    Ok(true)
}

fn run(name: &str, strategy: impl Strategy<Value = Result<System, ParamError>>) {
    let (accepted, rejected, derived, elsewhere) = (
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
        AtomicUsize::new(0),
    );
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
        .run(&strategy, |built| {
            let counter = if check(built, &derived, &elsewhere)? {
                &accepted
            } else {
                &rejected
            };
            counter.fetch_add(1, Ordering::Relaxed);
            Ok(())
        })
        .unwrap();
    println!(
        "{name}: {} accepted and finite ({} of them not finite at some other moderate \
         state), {} rejected ({} of them for a derived value)",
        accepted.into_inner(),
        elsewhere.into_inner(),
        rejected.into_inner(),
        derived.into_inner()
    );
}

#[test]
fn dimensionless_sets_are_finite_or_rejected() {
    run("dimensionless", dimensionless());
}

#[test]
fn ratio_sets_are_finite_or_rejected() {
    run("ratios", ratios());
}

#[test]
fn physical_sets_are_finite_or_rejected() {
    run("physical", physical());
}

#[test]
fn the_issue_13_systems_are_rejected_naming_the_derived_value() {
    let base = parastab_core::samples::paper_sample(0.1);
    let d = base.params;
    let (chute, payload) = (base.parachute.clone(), base.payload.clone());
    let build = |d: Dimensionless| System::new(d, chute.clone(), payload.clone());
    let with_ra = |r_a: f64| Dimensionless {
        r_a,
        ct0: 1.0 + r_a * 0.5,
        ..d
    };
    let cases = [
        // Fr = √(k3 r3 rA/(r3g CT0)) was infinite.
        (build(with_ra(1e308)), "k3*r3*rA"),
        (build(Dimensionless { k1: 1e-308, ..d }), "k1*r1"),
        (build(Dimensionless { i3: 1e-308, ..d }), "i3*r3^3*rA"),
    ];
    for (built, name) in cases {
        let e = built.unwrap_err().to_string();
        assert!(e.contains(&format!("derived value {name} ")), "{e}");
    }
    // From the ratios: rD1 = 5e-324 makes i1 subnormal; r21 = 1e-308 makes r2 so.
    let ratios = parastab_core::samples::paper_ratios();
    for (r, name) in [
        (
            Ratios {
                rd1: 5e-324,
                ..ratios
            },
            "i1*r1^2",
        ),
        (
            Ratios {
                r21: 1e-308,
                ..ratios
            },
            "r2",
        ),
    ] {
        let e = r.dimensionless().unwrap_err().to_string();
        assert!(e.contains(&format!("derived value {name} ")), "{e}");
    }
}
