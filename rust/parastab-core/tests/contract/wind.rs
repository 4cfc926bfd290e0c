//! A uniform steady wind, the first sibling of still air: Galilean invariance.

use nalgebra::Vector3;
use parastab_core::integrate::{solve, Options, Output};
use parastab_core::model::air::AirModel;
use parastab_core::model::layout::at;
use parastab_core::model::{direction_cosines, pitched_state, Model, State};
use parastab_core::samples::fig9;
use parastab_core::simulate::Trajectory;

/// The Earth-axes wind as body-axis velocity components of body j (its Euler angles in y).
fn in_body(y: &State<f64>, j: usize, wind: &Vector3<f64>) -> Vector3<f64> {
    let k = at::ATTITUDE[j];
    direction_cosines(y[k], y[k + 1], y[k + 2]).tr_mul(wind)
}

/// In a uniform wind W the motion relative to the air is the calm motion, and the position
/// drifts by W t: start the windy run with each body's velocity shifted by Bᵀ W, then
/// compare. Both runs are integrated to rtol 1e-12, so each is within ~1e-11 of its exact
/// solution, for which the invariance is exact; 1e-10 bounds their difference.
#[test]
fn a_uniform_wind_only_drifts_the_motion() {
    let calm = fig9();
    let wind = Vector3::new(0.3, -0.2, 0.05);
    let windy = calm
        .clone()
        .with_air(AirModel::uniform([wind.x, wind.y, wind.z]).unwrap());
    let y0 = pitched_state(8f64.to_radians());
    let mut y0w = y0;
    for (block, j) in [(at::VELOCITY1, 0), (at::VELOCITY3, 2)] {
        let shift = in_body(&y0, j, &wind);
        for i in 0..3 {
            y0w[block + i] += shift[i];
        }
    }
    let times: Vec<f64> = (0..=60).map(|i| 0.5 * f64::from(i)).collect();
    let options = Options {
        output: Output::Times(times.clone()),
        ..Options::with_tolerances(1e-12, 1e-14)
    };
    let run = |system, y0| {
        let mut problem = Trajectory {
            model: Model::new(system),
        };
        solve(&mut problem, (0.0, 30.0), y0, &options, &mut []).unwrap()
    };
    let (a, b) = (run(&calm, y0), run(&windy, y0w));
    let mut moved = 0.0_f64;
    for ((t, ya), yb) in times.iter().zip(&a.y).zip(&b.y) {
        // The same attitudes and rates.
        for k in at::RATES1..at::POSITION {
            assert!((ya[k] - yb[k]).abs() < 1e-10, "state {k} at t = {t}");
        }
        // The same velocities relative to the air.
        for (block, j) in [(at::VELOCITY1, 0), (at::VELOCITY3, 2)] {
            let shift = in_body(yb, j, &wind);
            for i in 0..3 {
                let relative = yb[block + i] - shift[i];
                assert!(
                    (relative - ya[block + i]).abs() < 1e-10,
                    "state {} at t = {t}",
                    block + i
                );
            }
        }
        // The position drifts by exactly W t.
        for i in 0..3 {
            let drift = yb[at::POSITION + i] - ya[at::POSITION + i];
            assert!(
                (drift - wind[i] * t).abs() < 1e-10,
                "position {i} at t = {t}"
            );
        }
        moved = moved.max((ya[at::ATTITUDE[2] + 1]).abs());
    }
    // The runs move: the payload swings through more than the start's 8°.
    assert!(moved.to_degrees() > 8.0, "{}", moved.to_degrees());
}

/// Still air is the zero wind: the same bits.
#[test]
fn a_zero_wind_is_still_air() {
    let calm = fig9();
    assert_eq!(AirModel::uniform([0.0; 3]).unwrap(), AirModel::Still);
    let windy = calm.clone().with_air(AirModel::Uniform([0.0; 3]));
    let y = pitched_state(0.3);
    let (a, b) = (Model::new(&calm).rhs(&y), Model::new(&windy).rhs(&y));
    for i in 0..at::N_STATES {
        assert_eq!(a.dy[i].to_bits(), b.dy[i].to_bits(), "state {i}");
    }
    assert!(AirModel::uniform([f64::NAN, 0.0, 0.0]).is_err());
}
