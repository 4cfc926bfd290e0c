//! Winds that vary with altitude or time (docs/theory.md §5.1.3–§5.1.5), each body at its
//! own centre of pressure: the exact Jacobian over all 24 states, lanes against scalar runs
//! with a wind per run, a gust that changes nothing before its onset, a shear that changes
//! the motion; and continuous turbulence (§5.1.6) in the same runs.

use nalgebra::Vector3;
use parastab_core::batch::{summarise, BatchOptions};
use parastab_core::ensemble::summarise_lanes;
use parastab_core::integrate::{solve, Options, Output};
use parastab_core::model::air::{AirModel, GustTrigger, WindSpec};
use parastab_core::model::layout::at;
use parastab_core::model::turbulence::{TurbulenceField, TurbulenceForm, TurbulenceSpec, BAND};
use parastab_core::model::{
    jacobian, jacobian_at, jacobian_full, pitched_state, Model, State, N_DYNAMIC, N_STATES,
};
use parastab_core::samples::fig9;
use parastab_core::simulate::{payload_position, Trajectory};
use parastab_core::System;

fn power_law() -> WindSpec {
    WindSpec::PowerLaw {
        speed_ref: 0.05,
        h_ref: 10.0,
        exponent: 0.3,
        direction: 250.0,
    }
}

fn sounding() -> WindSpec {
    WindSpec::Sounding {
        altitude: vec![0.0, 20.0, 45.0, 60.0, 120.0],
        speed: vec![0.0, 0.15, 0.1, 0.3, 0.25],
        direction: vec![270.0, 260.0, 230.0, 200.0, 210.0],
    }
}

fn gust(trigger: GustTrigger, onset: f64) -> WindSpec {
    WindSpec::CosineGust {
        magnitude: 0.1,
        direction: 90.0,
        onset,
        rise: 2.0,
        hold: 1.0,
        fall: 3.0,
        vertical: 0.02,
        trigger,
    }
}

fn with(parts: &[WindSpec]) -> System {
    fig9().with_air(AirModel::from_parts(parts).unwrap())
}

/// A pitched state at altitude 50 L, every rate nonzero.
fn state() -> State<f64> {
    let mut y = pitched_state(0.3);
    for (k, v) in [
        (1, 0.04),
        (4, -0.02),
        (6, 0.01),
        (7, 0.03),
        (9, -0.02),
        (11, 0.05),
    ] {
        y[k] += v;
    }
    y[at::ATTITUDE[0]] = 0.2;
    y[at::ATTITUDE[2] + 2] = -0.1;
    y[at::POSITION + 2] = -50.0;
    y
}

/// The dual-number Jacobian over all 24 states, against central differences, for each part
/// that varies in space; the position's columns are not zero, and the 21×21 block is
/// [`jacobian_at`]'s.
#[test]
fn the_full_jacobian_matches_central_differences() {
    for parts in [
        vec![power_law()],
        vec![
            WindSpec::Logarithmic {
                w20: 0.1,
                roughness: 0.01,
                direction: 30.0,
                reference_height: 0.5,
            },
            power_law(),
        ],
        vec![sounding()],
        vec![gust(GustTrigger::Altitude, 51.0)],
    ] {
        let s = with(&parts);
        assert!(s.air.varies_in_space());
        let y = state();
        let t = 3.0;
        let jac = jacobian_full(&s, t, &y);
        let model = Model::new(&s);
        let mut position_column = 0.0_f64;
        for j in 0..N_STATES {
            let h = 1e-6 * y[j].abs().max(1.0);
            let (mut up, mut down) = (y, y);
            up[j] += h;
            down[j] -= h;
            let fd = (model.rhs_at(t, &up).dy - model.rhs_at(t, &down).dy) / (up[j] - down[j]);
            for i in 0..N_STATES {
                // Central differences: truncation h² f''' ~ 1e-12, rounding 1e-16·|f|/h
                // ≲ 1e-9 (|f| ≲ 10, h ≥ 1e-6; the altitude's step is 5e-5).
                assert!(
                    (jac[(i, j)] - fd[i]).abs() < 1e-7,
                    "({i}, {j}): {} vs {} for {parts:?}",
                    jac[(i, j)],
                    fd[i]
                );
            }
            if j >= N_DYNAMIC {
                position_column = position_column.max(jac.column(j).amax());
            }
        }
        assert!(position_column > 1e-6, "the altitude feeds back: {parts:?}");
        let block = jacobian_at(&s, t, &y);
        for i in 0..N_DYNAMIC {
            for j in 0..N_DYNAMIC {
                assert_eq!(block[(i, j)].to_bits(), jac[(i, j)].to_bits());
            }
        }
    }
    // Still air: the position's columns are exactly zero, and t = 0 is `jacobian`.
    let calm = fig9();
    let full = jacobian_full(&calm, 0.0, &state());
    assert!(full.columns(N_DYNAMIC, 3).iter().all(|&x| x == 0.0));
    let j21 = jacobian(&calm, &state());
    let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(j21.as_slice()),
        bits(
            full.fixed_view::<N_DYNAMIC, N_DYNAMIC>(0, 0)
                .clone_owned()
                .as_slice()
        )
    );
}

/// Each body sees the wind at its own centre of pressure: the payload's relative velocity
/// uses the field at the parachute CG + r1 z1 + r2 z2 + (r3 + r4) z3.
#[test]
fn the_payload_meets_the_wind_at_its_centre_of_pressure() {
    let s = with(&[power_law()]);
    let y = state();
    let d = &s.params;
    let cg = payload_position(&s, &y);
    let k = at::ATTITUDE[2];
    let z3 = parastab_core::model::direction_cosines(y[k], y[k + 1], y[k + 2])
        .column(2)
        .into_owned();
    let cp = cg + z3 * d.r4;
    let w1 = s
        .air
        .velocity(0.0, &y.fixed_rows::<3>(at::POSITION).into_owned());
    let w3 = s.air.velocity(0.0, &cp);
    assert!((w1 - w3).norm() > 1e-5, "the shear differs across L");
    // The shear's derivative is neither that of the parachute's wind everywhere nor that
    // of the payload's (the reference cross-check, tests/test_wind_runs.py, pins the
    // values to 1e-12).
    let uniform = |w: Vector3<f64>| {
        let sys = fig9().with_air(AirModel::uniform([w.x, w.y, w.z]).unwrap());
        Model::new(&sys).rhs(&y).dy
    };
    let (a1, a3) = (uniform(w1), uniform(w3));
    let shear = Model::new(&s).rhs(&y).dy;
    let gap = |a: &State<f64>| (a - shear).amax();
    assert!(gap(&a1) > 1e-6 && gap(&a3) > 1e-6);
}

/// `y` with each body's velocity over the ground moved by the wind where it meets it, so
/// that its velocity relative to the air is `y`'s.
fn in_wind(system: &System, y: &State<f64>) -> State<f64> {
    let b = |k: usize| parastab_core::model::direction_cosines(y[k], y[k + 1], y[k + 2]);
    let (b1, b3) = (b(at::ATTITUDE[0]), b(at::ATTITUDE[2]));
    let x1 = y.fixed_rows::<3>(at::POSITION).into_owned();
    let cp = payload_position(system, y) + b3.column(2) * system.params.r4;
    let mut out = *y;
    for (block, frame, r) in [(at::VELOCITY1, b1, x1), (at::VELOCITY3, b3, cp)] {
        let shift = frame.tr_mul(&system.air.velocity(0.0, &r));
        for i in 0..3 {
            out[block + i] += shift[i];
        }
    }
    out
}

fn trajectory(system: &System, y0: State<f64>, t_end: f64) -> (Vec<f64>, Vec<State<f64>>) {
    let mut problem = Trajectory {
        model: Model::new(system),
    };
    let options = Options {
        output: Output::Steps,
        ..Options::with_tolerances(1e-9, 1e-12)
    };
    let sol = solve(&mut problem, (0.0, t_end), y0, &options, &mut []).unwrap();
    (sol.t, sol.y)
}

/// Before a time gust's onset the wind is exactly zero: every step that ends by then is
/// calm's, bit for bit (the steps' values and sizes depend on the derivative's values
/// only). After it the motion differs.
#[test]
fn a_gust_changes_nothing_before_its_onset() {
    let onset = 12.0;
    let calm = fig9();
    let gusty = with(&[gust(GustTrigger::Time, onset)]);
    assert!(!gusty.air.varies_in_space());
    let mut y0 = pitched_state(3f64.to_radians());
    y0[at::POSITION + 2] = -80.0;
    let (ta, ya) = trajectory(&calm, y0, 30.0);
    let (tb, yb) = trajectory(&gusty, y0, 30.0);
    let mut before = 0;
    for ((t, a), (u, b)) in ta.iter().zip(&ya).zip(tb.iter().zip(&yb)) {
        if *t > onset {
            break;
        }
        assert_eq!(t.to_bits(), u.to_bits());
        // Values equal (±0 alike: an exactly zero wind subtracted may turn −0 into +0).
        assert!(a == b, "t = {t}");
        before += 1;
    }
    assert!(before > 5, "{before} steps before the onset");
    let (a, b) = (ya.last().unwrap(), yb.last().unwrap());
    assert!((a - b).amax() > 1e-3, "the gust moves the system");
}

/// A power-law shear changes the relative motion, not only the drift: the payload's swing
/// differs from calm's by far more than the tolerance.
#[test]
fn a_shear_changes_the_motion() {
    let calm = fig9();
    let shear = with(&[power_law()]);
    let mut y0 = pitched_state(3f64.to_radians());
    y0[at::POSITION + 2] = -60.0;
    let (_, ya) = trajectory(&calm, y0, 40.0);
    let (_, yb) = trajectory(&shear, in_wind(&shear, &y0), 40.0);
    let th3 = at::ATTITUDE[2] + 1;
    let (a, b) = (ya.last().unwrap(), yb.last().unwrap());
    assert!((a[th3] - b[th3]).abs() > 1e-3, "{} vs {}", a[th3], b[th3]);
}

/// Four lanes with a different wind each (still, uniform, a shear, a gust, a sounding)
/// agree with their scalar runs to the rounding the lanes' polynomials leave, and a run
/// does not depend on its companions.
#[test]
fn lanes_with_a_wind_per_run_agree_with_the_scalar_runs() {
    let systems = [
        fig9(),
        fig9().with_air(AirModel::uniform([0.1, -0.05, 0.0]).unwrap()),
        with(&[power_law()]),
        with(&[gust(GustTrigger::Time, 5.0), power_law()]),
        with(&[sounding(), gust(GustTrigger::Altitude, 45.0)]),
        with(&[power_law()]),
    ];
    let mut y0 = pitched_state(4f64.to_radians());
    y0[at::POSITION + 2] = -50.0;
    let runs: Vec<(&System, State<f64>)> = systems.iter().map(|s| (s, in_wind(s, &y0))).collect();
    let options = BatchOptions {
        t_span: (0.0, 40.0),
        rtol: 1e-10,
        atol: 1e-13,
        ..BatchOptions::default()
    };
    let lanes = summarise_lanes(&runs, &options, &[]);
    for ((system, y0), (lane, _)) in runs.iter().zip(&lanes) {
        let scalar = summarise(system, y0, &options);
        assert_eq!(lane.status, scalar.status);
        // wide's sin, cos, atan2, ln and exp differ from libm's by ulps; at rtol 1e-10
        // over t* = 40 the runs agree to ~1e-9.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * (1.0 + b.abs());
        assert!(
            close(lane.max_theta3, scalar.max_theta3),
            "{lane:?}\n{scalar:?}"
        );
        for k in 0..3 {
            assert!(close(lane.final_theta[k], scalar.final_theta[k]));
        }
        assert!(close(lane.min_riser_force, scalar.min_riser_force));
    }
    // Shared (the same field in every lane) and per lane give the same run, to rounding.
    let shared: Vec<(&System, State<f64>)> = vec![runs[2]; 4];
    let together = summarise_lanes(&shared, &options, &[]);
    let (a, b) = (together[0].0, lanes[2].0);
    assert!((a.max_theta3 - b.max_theta3).abs() < 1e-9);
    // A run alone gives the bits it gives among others.
    let alone = summarise_lanes(&runs[3..4], &options, &[]);
    assert_eq!(
        alone[0].0.max_theta3.to_bits(),
        lanes[3].0.max_theta3.to_bits()
    );
}

/// A field whose parts are all uniform is today's uniform wind, exactly.
#[test]
fn uniform_parts_are_the_uniform_path() {
    let spec = WindSpec::Uniform {
        speed: 0.3,
        direction: 120.0,
        vertical: 0.05,
    };
    let air = AirModel::from_parts(&[spec]).unwrap();
    let AirModel::Uniform(w) = air else {
        panic!("{air:?}")
    };
    let d = 120f64.to_radians();
    let expected = [-0.3 * d.cos(), -0.3 * d.sin(), -0.05];
    assert_eq!(w.map(f64::to_bits), expected.map(f64::to_bits));
}

// --- continuous turbulence (docs/theory.md §5.1.6) ----------------------------------------

/// One foot in L for a 3.9 m system.
const FOOT_L: f64 = 0.3048 / 3.9;

fn dryden(seed: u64, w20: f64) -> WindSpec {
    WindSpec::Turbulence {
        form: TurbulenceForm::Dryden,
        seed,
        lines: 128,
        w20,
        foot: FOOT_L,
        sigma: None,
        scale_length: None,
        direction: Some(200.0),
    }
}

fn von_karman_fixed(seed: u64) -> WindSpec {
    WindSpec::Turbulence {
        form: TurbulenceForm::VonKarman,
        seed,
        lines: 64,
        w20: 0.0,
        foot: FOOT_L,
        sigma: Some([0.03, 0.025, 0.02]),
        scale_length: Some([30.0, 30.0, 12.0]),
        direction: None,
    }
}

/// The same field as a stand-alone [`TurbulenceField`] built eagerly over the altitudes,
/// to compare the run's (lazily built) table and the definition's direct sum.
fn standalone(spec: &WindSpec) -> TurbulenceField {
    let WindSpec::Turbulence {
        form,
        seed,
        lines,
        w20,
        foot,
        sigma,
        scale_length,
        direction,
    } = spec.clone()
    else {
        unreachable!()
    };
    TurbulenceField::new(&TurbulenceSpec {
        form,
        seed,
        lines,
        band: BAND,
        w20,
        foot,
        sigma,
        scale_length,
        direction,
        range: (-5.0, 200.0),
    })
    .unwrap()
}

/// The wind a system's air gives at altitude h equals a stand-alone field's table bit for
/// bit (the table does not depend on its range or on the order its chunks are built), and
/// the definition's direct sum to the table's accuracy: the degree-7 Hermite bound is
/// 4.1e-7 σ (src/model/turbulence.rs), 5e-7 σ is asserted.
#[test]
fn the_run_sees_the_defined_field() {
    for spec in [dryden(5, 0.3), von_karman_fixed(u64::MAX - 4)] {
        let air = AirModel::from_parts(std::slice::from_ref(&spec)).unwrap();
        assert!(air.varies_in_space());
        let field = standalone(&spec);
        for k in 0..2000 {
            // Descending and climbing back: chunks are reached in no particular order.
            let x = (0.5 + f64::from(k) * 0.618_033_988_749_894_9).fract();
            let h = -2.0 + 150.0 * x;
            let w = air.velocity(7.0, &Vector3::new(1.0, -2.0, -h));
            let table = field.velocity(h);
            let (direct, _) = field.components(h);
            let sigma = field.sigma(h).into_iter().fold(0.0, f64::max);
            let exact = field.direct(h).0;
            for i in 0..3 {
                assert_eq!(w[i].to_bits(), table[i].to_bits(), "h = {h}");
                assert!((direct[i] - exact[i]).abs() <= 5e-7 * sigma, "h = {h}");
            }
        }
    }
}

/// Many threads reaching the same unbuilt chunks at once see the same values: each chunk
/// is built once, whoever gets there first.
#[test]
fn threads_share_the_table() {
    let air = AirModel::from_parts(&[dryden(9, 0.3)]).unwrap();
    let heights: Vec<f64> = (0..500).map(|k| 0.3 * f64::from(k)).collect();
    let results: Vec<Vec<u64>> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                scope.spawn(|| {
                    heights
                        .iter()
                        .flat_map(|&h| {
                            let w = air.velocity(0.0, &Vector3::new(0.0, 0.0, -h));
                            [w.x.to_bits(), w.y.to_bits(), w.z.to_bits()]
                        })
                        .collect()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert!(results.windows(2).all(|p| p[0] == p[1]));
    // A clone of the system shares its table: the same values.
    let clone = with(&[dryden(9, 0.3)]).clone();
    let w = clone.air.velocity(0.0, &Vector3::new(0.0, 0.0, -12.3));
    assert_eq!(
        w.x.to_bits(),
        air.velocity(0.0, &Vector3::new(0.0, 0.0, -12.3))
            .x
            .to_bits()
    );
}

/// The dual-number Jacobian over all 24 states differentiates the table's polynomial, as
/// the right-hand side evaluates it: central differences agree (the scale lengths are
/// 12–40 L here, so f''' is small; the tolerance is the other parts' test's).
#[test]
fn the_jacobian_with_turbulence_matches_central_differences() {
    for parts in [vec![dryden(5, 0.3)], vec![von_karman_fixed(3), power_law()]] {
        let s = with(&parts);
        let y = state();
        let t = 3.0;
        let jac = jacobian_full(&s, t, &y);
        let model = Model::new(&s);
        for j in 0..N_STATES {
            let h = 1e-6 * y[j].abs().max(1.0);
            let (mut up, mut down) = (y, y);
            up[j] += h;
            down[j] -= h;
            let fd = (model.rhs_at(t, &up).dy - model.rhs_at(t, &down).dy) / (up[j] - down[j]);
            for i in 0..N_STATES {
                assert!(
                    (jac[(i, j)] - fd[i]).abs() < 1e-7,
                    "({i}, {j}): {} vs {}",
                    jac[(i, j)],
                    fd[i]
                );
            }
        }
        let altitude = jac.column(at::POSITION + 2).amax();
        assert!(altitude > 1e-6, "the altitude feeds back: {altitude}");
    }
}

/// Zero intensity (W20 = 0 with the handbook's σ, or σ = 0) is still air, bit for bit: the
/// field is 0·ξ = ±0.
#[test]
fn zero_turbulence_is_still_air() {
    let mut y0 = pitched_state(3f64.to_radians());
    y0[at::POSITION + 2] = -60.0;
    let (ta, ya) = trajectory(&fig9(), y0, 30.0);
    let zero_sigma = WindSpec::Turbulence {
        form: TurbulenceForm::VonKarman,
        seed: 1,
        lines: 128,
        w20: 0.3,
        foot: FOOT_L,
        sigma: Some([0.0; 3]),
        scale_length: None,
        direction: None,
    };
    for spec in [dryden(5, 0.0), zero_sigma] {
        let (tb, yb) = trajectory(&with(&[spec]), y0, 30.0);
        assert_eq!(ta.len(), tb.len());
        for ((t, a), (u, b)) in ta.iter().zip(&ya).zip(tb.iter().zip(&yb)) {
            assert_eq!(t.to_bits(), u.to_bits());
            assert!(a == b, "t = {t}");
        }
    }
}

/// The same seed gives the same run bit for bit (a new table, the same field); another
/// seed another run.
#[test]
fn a_seed_repeats_its_run() {
    let mut y0 = pitched_state(3f64.to_radians());
    y0[at::POSITION + 2] = -60.0;
    let (ta, ya) = trajectory(&with(&[dryden(5, 0.3)]), y0, 30.0);
    let (tb, yb) = trajectory(&with(&[dryden(5, 0.3)]), y0, 30.0);
    let (_, yc) = trajectory(&with(&[dryden(6, 0.3)]), y0, 30.0);
    assert_eq!(ta, tb);
    assert!(ya == yb);
    let th3 = at::ATTITUDE[2] + 1;
    assert!((ya.last().unwrap()[th3] - yc.last().unwrap()[th3]).abs() > 1e-3);
}

/// Lanes with light turbulence (a seed per run, one shared, with a mean wind) agree with
/// their scalar runs to the lanes' rounding, and a run does not depend on its companions.
#[test]
fn lanes_with_turbulence_agree_with_the_scalar_runs() {
    let systems = [
        fig9(),
        with(&[dryden(5, 0.1)]),
        with(&[dryden(6, 0.1)]),
        with(&[power_law(), von_karman_fixed(3)]),
        with(&[dryden(5, 0.1)]),
    ];
    let mut y0 = pitched_state(4f64.to_radians());
    y0[at::POSITION + 2] = -50.0;
    let runs: Vec<(&System, State<f64>)> = systems.iter().map(|s| (s, in_wind(s, &y0))).collect();
    let options = BatchOptions {
        t_span: (0.0, 30.0),
        rtol: 1e-10,
        atol: 1e-13,
        ..BatchOptions::default()
    };
    let lanes = summarise_lanes(&runs, &options, &[]);
    for ((system, y0), (lane, _)) in runs.iter().zip(&lanes) {
        let scalar = summarise(system, y0, &options);
        assert_eq!(lane.status, scalar.status);
        // Runs that end normally (a run driven into slack is chaotic: lanes and scalar
        // then part ways, as any two roundings would).
        assert!(!scalar.slack && !scalar.diverged, "{scalar:?}");
        // As the other winds' test: ~1e-9 at rtol 1e-10 over t* = 40.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * (1.0 + b.abs());
        assert!(
            close(lane.max_theta3, scalar.max_theta3),
            "{lane:?}\n{scalar:?}"
        );
        for k in 0..3 {
            assert!(
                close(lane.final_theta[k], scalar.final_theta[k]),
                "{k}: {lane:?}\n{scalar:?}"
            );
        }
    }
    // Alone, or four of a kind, a run gives the bits it gives among others.
    for i in [1, 3] {
        let alone = summarise_lanes(&runs[i..=i], &options, &[]);
        assert_eq!(
            alone[0].0.max_theta3.to_bits(),
            lanes[i].0.max_theta3.to_bits()
        );
        let four = summarise_lanes(&vec![runs[i]; 4], &options, &[]);
        assert!(four
            .iter()
            .all(|(s, _)| s.final_theta[2].to_bits() == lanes[i].0.final_theta[2].to_bits()));
    }
    assert_eq!(
        lanes[4].0.final_theta[2].to_bits(),
        lanes[1].0.final_theta[2].to_bits()
    );
}
