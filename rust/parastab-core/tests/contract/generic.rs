//! The run paths are generic over the model: a second model, of another state length, runs
//! through `simulate` (events, dense output, output times), batches and the SIMD lanes with
//! nothing but the public API.
//!
//! The model is Wolf's with one more state at the end, decoupled, that obeys y' = −y
//! (N = 25): [`Decay`] wraps Wolf's own scalar model and its lanes. The shared states must
//! be Wolf's and the extra one the exponential.
//!
//! Bit for bit needs equal steps. With step control they differ in the last bits: the error
//! norm is the RMS over all N components, so a 25th one changes every step size by rounding.
//! So fixed steps check the bits, and controlled steps the agreement to the tolerance.

use nalgebra::{RealField, SVector, Vector3};
use parastab_core::batch::{
    simulate_batch, simulate_batch_model, summarise_model, BatchModel, BatchOptions, RunSummary,
    Sampled,
};
use parastab_core::ensemble::{summarise_lanes, summarise_lanes_model};
use parastab_core::integrate::{Direction, Event, Lane, LaneProblem, Options, Output};
use parastab_core::model::layout::{Block, Layout, EULER_RIGID};
use parastab_core::model::{pitched_state, Derivative, Dynamics, ModelScalar, State, N_STATES};
use parastab_core::params::System;
use parastab_core::runs::{Observe, RunModel, Wolf};
use parastab_core::samples::fig9;
use parastab_core::simulate::{
    simulate, simulate_model, EventKind, EventSpec, Outcome, SimOptions,
};

/// The states of the model with the extra one.
const N: usize = N_STATES + 1;
/// The extra state's index.
const EXTRA: usize = N_STATES;

const NAMES: [&str; N] = {
    let mut names = [""; N];
    let mut i = 0;
    while i < N_STATES {
        names[i] = EULER_RIGID.names[i];
        i += 1;
    }
    names[EXTRA] = "decay";
    names
};

const BLOCKS: [Block; 10] = {
    let extra = Block {
        name: "decay",
        start: EXTRA,
        len: 1,
    };
    let mut blocks = [extra; 10];
    let mut i = 0;
    while i < 9 {
        blocks[i] = EULER_RIGID.blocks[i];
        i += 1;
    }
    blocks
};

/// Wolf's layout with the extra state at the end.
static LAYOUT: Layout = Layout {
    names: &NAMES,
    blocks: &BLOCKS,
    ..EULER_RIGID
};

/// A model of 24 states (scalar or in lanes) with the decaying state appended.
#[derive(Debug, Clone, Copy)]
struct Decay<M>(M);

/// The shared states of `y`.
fn head<T: nalgebra::Scalar>(y: &SVector<T, N>) -> SVector<T, N_STATES> {
    y.fixed_rows::<N_STATES>(0).into_owned()
}

impl<M: Dynamics<N_STATES>> Dynamics<N> for Decay<M> {
    fn layout(&self) -> &'static Layout {
        &LAYOUT
    }

    fn rhs<T>(&self, t: T, y: &State<T, N>) -> Derivative<T, N>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let d = self.0.rhs(t, &head(y));
        let mut dy = SVector::<T, N>::zeros();
        dy.fixed_rows_mut::<N_STATES>(0).copy_from(&d.dy);
        dy[EXTRA] = -y[EXTRA];
        Derivative {
            dy,
            riser_force: d.riser_force,
        }
    }

    fn project(&self, y: &mut State<f64, N>) {
        let mut shared = head(y);
        self.0.project(&mut shared);
        y.fixed_rows_mut::<N_STATES>(0).copy_from(&shared);
    }
}

impl<M: Observe<N_STATES>> Observe<N> for Decay<M> {
    fn pitch(&self, y: &State<f64, N>, body: usize) -> f64 {
        self.0.pitch(&head(y), body)
    }

    fn tilt(&self, y: &State<f64, N>, body: usize) -> f64 {
        self.0.tilt(&head(y), body)
    }

    fn guarded(&self) -> bool {
        self.0.guarded()
    }

    fn payload_position(&self, y: &State<f64, N>) -> Vector3<f64> {
        self.0.payload_position(&head(y))
    }

    fn constraint_residual(&self, y: &State<f64, N>) -> f64 {
        self.0.constraint_residual(&head(y))
    }
}

impl<S: Lane, P: LaneProblem<S, N_STATES>> LaneProblem<S, N> for Decay<P> {
    fn rhs(&mut self, t: S, y: &SVector<S, N>, dy: &mut SVector<S, N>) -> S {
        let mut shared = SVector::<S, N_STATES>::from_element(S::splat(0.0));
        let force = self.0.rhs(t, &head(y), &mut shared);
        dy.fixed_rows_mut::<N_STATES>(0).copy_from(&shared);
        dy[EXTRA] = S::splat(0.0) - y[EXTRA];
        force
    }

    fn project(&mut self, t: S, y: &mut SVector<S, N>) {
        let mut shared = head(y);
        self.0.project(t, &mut shared);
        y.fixed_rows_mut::<N_STATES>(0).copy_from(&shared);
    }
}

impl<'a, S: Lane, L: BatchModel<'a, S, N_STATES>> BatchModel<'a, S, N> for Decay<L> {
    fn load(&mut self, lane: usize, system: &'a System) {
        self.0.load(lane, system);
    }

    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64, N>) -> f64 {
        self.0.riser_force(lane, t, &head(y))
    }
}

/// Model `K` with the decaying state.
#[derive(Debug, Clone, Copy)]
struct WithDecay<K>(K);

impl<K: RunModel<N_STATES>> RunModel<N> for WithDecay<K> {
    type Scalar<'a> = Decay<K::Scalar<'a>>;
    type Lanes<'a> = Decay<K::Lanes<'a>>;

    fn prepare(self, system: &System) -> Self::Scalar<'_> {
        Decay(self.0.prepare(system))
    }

    fn lanes(self, system: &System) -> Self::Lanes<'_> {
        Decay(self.0.lanes(system))
    }
}

const MODEL: WithDecay<Wolf> = WithDecay(Wolf);

/// `y` with the extra state `e` appended.
fn extended(y: &State<f64>, e: f64) -> State<f64, N> {
    State::<f64, N>::from_fn(|i, _| if i < N_STATES { y[i] } else { e })
}

fn bits<const M: usize>(y: &SVector<f64, M>) -> Vec<u64> {
    y.iter().map(|x| x.to_bits()).collect()
}

/// Every built-in event: an angle, divergence, the riser going slack, and the ground 30 L
/// below the start (a 5° run of Fig. 9 lands near t* = 29).
fn builtins() -> Vec<EventSpec> {
    let spec = |kind, terminal| EventSpec {
        kind,
        direction: Direction::Either,
        terminal,
    };
    vec![
        spec(
            EventKind::Angle {
                state: EULER_RIGID.pitch[2],
                limit: 8f64.to_radians(),
            },
            false,
        ),
        spec(
            EventKind::Divergence {
                limit: 10f64.to_radians(),
            },
            false,
        ),
        spec(EventKind::RiserSlack, false),
        spec(EventKind::Ground { altitude: 30.0 }, true),
    ]
}

/// The extra state's own event: it falls through 1/2 at t = ln 2 (for e(0) = 1).
fn half_life<'a>() -> Vec<Event<'a, N>> {
    vec![Event::new(|_t, y: &State<f64, N>| y[EXTRA] - 0.5)]
}

/// Fixed steps: the shared states, riser force, residual, events and dense output are
/// Wolf's bit for bit; the extra state is e^−t to the method's error (h⁵ ~ 1e-10).
#[test]
fn simulate_gives_wolfs_bits_and_the_exponential_with_equal_steps() {
    let s = fig9();
    let times: Vec<f64> = (0..=80).map(|i| 0.5 * f64::from(i)).collect();
    for (pitch, output) in [
        (5.0, Output::Steps),
        (5.0, Output::Times(times)),
        (10.0, Output::Steps),
    ] {
        let options = SimOptions {
            integrator: Options {
                output,
                dense_output: true,
                ..Options::fixed_step(0.01)
            },
            ..SimOptions::default()
        };
        let y0 = pitched_state(f64::to_radians(pitch));
        let events = builtins();
        let wolf = simulate(&s, (0.0, 40.0), &y0, &options, &events).unwrap();
        let ours = simulate_model(
            MODEL,
            &s,
            (0.0, 40.0),
            &extended(&y0, 1.0),
            &options,
            &events,
            half_life(),
        )
        .unwrap();
        assert_eq!(wolf.outcome, ours.outcome);
        assert_eq!(wolf.t, ours.t);
        assert_eq!(bits_of(&wolf.riser_force), bits_of(&ours.riser_force));
        assert_eq!(
            bits_of(&wolf.constraint_residual),
            bits_of(&ours.constraint_residual)
        );
        for ((t, a), b) in wolf.t.iter().zip(&wolf.y).zip(&ours.y) {
            assert_eq!(bits(a), bits(&head(b)), "t = {t}");
            assert!((b[EXTRA] - (-t).exp()).abs() < 1e-9, "t = {t}");
        }
        for (a, b) in wolf.events.iter().zip(&ours.events) {
            assert_eq!(a.len(), b.len());
            for ((ta, ya), (tb, yb)) in a.iter().zip(b) {
                assert_eq!(ta.to_bits(), tb.to_bits());
                assert_eq!(bits(ya), bits(&head(yb)));
            }
        }
        let half = &ours.events[events.len()];
        assert_eq!(half.len(), 1);
        assert!((half[0].0 - 2f64.ln()).abs() < 1e-9, "{}", half[0].0);
        let (da, db) = (wolf.dense.unwrap(), ours.dense.unwrap());
        assert_eq!(da.t_span(), db.t_span());
        let end = da.t_span().1;
        for k in 0..=50 {
            let t = end * f64::from(k) / 50.0;
            let (a, b) = (da.eval(t).unwrap(), db.eval(t).unwrap());
            assert_eq!(bits(&a), bits(&head(&b)), "t = {t}");
            assert!((b[EXTRA] - (-t).exp()).abs() < 1e-9, "t = {t}");
        }
        match wolf.outcome {
            // 10° diverges to the guard; 5° holds and lands.
            Outcome::EulerGuard { body: 3, .. } => assert!(pitch > 7.0),
            Outcome::Event { index: 3 } => assert!(pitch < 7.0),
            ref other => panic!("{other:?}"),
        }
    }
}

fn bits_of(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

/// Controlled steps: Wolf's run and the exponential, each to the tolerance.
#[test]
fn simulate_gives_wolfs_run_and_the_exponential_to_the_tolerance() {
    let s = fig9();
    let times: Vec<f64> = (0..=80).map(|i| 0.5 * f64::from(i)).collect();
    let options = SimOptions {
        integrator: Options {
            output: Output::Times(times.clone()),
            dense_output: true,
            ..Options::with_tolerances(1e-10, 1e-13)
        },
        ..SimOptions::default()
    };
    let y0 = pitched_state(5f64.to_radians());
    let events = builtins();
    let wolf = simulate(&s, (0.0, 40.0), &y0, &options, &events).unwrap();
    let ours = simulate_model(
        MODEL,
        &s,
        (0.0, 40.0),
        &extended(&y0, 1.0),
        &options,
        &events,
        half_life(),
    )
    .unwrap();
    assert_eq!(wolf.outcome, ours.outcome);
    assert_eq!(wolf.t, ours.t);
    for ((t, a), b) in wolf.t.iter().zip(&wolf.y).zip(&ours.y) {
        assert!((a - head(b)).amax() < 1e-8, "t = {t}");
        assert!((b[EXTRA] - (-t).exp()).abs() < 1e-9, "t = {t}");
    }
    for (a, b) in wolf.events.iter().zip(&ours.events) {
        assert_eq!(a.len(), b.len());
        for ((ta, _), (tb, _)) in a.iter().zip(b) {
            assert!((ta - tb).abs() < 1e-8);
        }
    }
    assert!((ours.events[events.len()][0].0 - 2f64.ln()).abs() < 1e-9);
}

/// A summary's measures at one time (an event's or the span's end), to compare to the
/// tolerance.
fn measures(s: &RunSummary) -> Vec<f64> {
    let mut out = vec![s.t_divergence, s.t_final, s.drift, s.final_tilt3];
    out.extend(s.final_theta);
    out.extend(s.final_payload);
    out.extend(s.final_rates);
    out
}

fn assert_close(wolf: &RunSummary, ours: &RunSummary) {
    assert_eq!(
        (wolf.status, wolf.diverged, wolf.landed, wolf.slack),
        (ours.status, ours.diverged, ours.landed, ours.slack)
    );
    let close = |a: f64, b: f64, tol: f64| {
        (a.is_nan() && b.is_nan()) || (a - b).abs() <= tol * (1.0 + a.abs())
    };
    for (a, b) in measures(wolf).into_iter().zip(measures(ours)) {
        assert!(close(a, b, 1e-7), "{wolf:?}\n{ours:?}");
    }
    // Extremes over the step nodes, which differ: to the steps' sampling of the peak.
    for (a, b) in [
        (wolf.max_theta1, ours.max_theta1),
        (wolf.max_theta3, ours.max_theta3),
        (wolf.min_riser_force, ours.min_riser_force),
    ] {
        assert!(close(a, b, 1e-4), "{wolf:?}\n{ours:?}");
    }
}

/// Batches, one run at a time and in SIMD lanes, with the divergence, guard and ground
/// events: Wolf's summaries and samples, and the exponential, to the tolerance; and the
/// batch entry gives each path's own summaries whatever the thread count.
#[test]
fn batches_in_scalar_and_lanes_give_wolfs_summaries_and_the_exponential() {
    let s = fig9();
    let options = BatchOptions {
        t_span: (0.0, 60.0),
        rtol: 1e-10,
        atol: 1e-13,
        ..BatchOptions::default()
    };
    let landing = BatchOptions {
        ground: true,
        ..options.clone()
    };
    let times: Vec<f64> = (0..=120).map(|i| 0.5 * f64::from(i)).collect();
    // 5° holds, 10° diverges; released 40 L up, both land (or diverge first).
    let mut runs24 = Vec::new();
    for pitch in [1.0, 5.0, 10.0, 3.0, 7.5] {
        let y = pitched_state(f64::to_radians(pitch));
        let mut released = y;
        released[EULER_RIGID.at.position + 2] -= 40.0;
        runs24.push((y, released));
    }
    for (opts, pick) in [(&options, 0), (&landing, 1)] {
        let runs: Vec<(&System, State<f64>)> = runs24
            .iter()
            .map(|r| (&s, if pick == 0 { r.0 } else { r.1 }))
            .collect();
        let runs25: Vec<(&System, State<f64, N>)> =
            runs.iter().map(|(s, y)| (*s, extended(y, 1.0))).collect();
        let lanes24 = summarise_lanes(&runs, opts, &times);
        let lanes25 = summarise_lanes_model(MODEL, &runs25, opts, &times);
        let scalar25: Vec<Sampled<N>> = runs25
            .iter()
            .map(|(s, y)| summarise_model(MODEL, s, y, opts, &times))
            .collect();
        let wolf = simulate_batch(
            &runs,
            &BatchOptions {
                simd: false,
                ..opts.clone()
            },
            Some(1),
        )
        .unwrap();
        let mut statuses = Vec::new();
        for (k, w) in wolf.iter().enumerate() {
            for (ours, reference) in [(&scalar25[k], None), (&lanes25[k], Some(&lanes24[k]))] {
                assert_close(w, &ours.0);
                // The lanes' samples: the shared states are the 24-state lanes', the extra
                // one the exponential.
                if let Some((_, samples24)) = reference {
                    assert_eq!(samples24.len(), ours.1.len());
                    for (a, b) in samples24.iter().zip(&ours.1) {
                        assert!((a - head(b)).amax() < 1e-7);
                    }
                }
                for (t, y) in times.iter().zip(&ours.1) {
                    assert!((y[EXTRA] - (-t).exp()).abs() < 1e-9, "t = {t}");
                }
            }
            statuses.push((w.status, w.diverged, w.landed));
        }
        if pick == 1 {
            assert!(statuses.iter().any(|s| s.2), "some land: {statuses:?}");
        }
        assert!(statuses.iter().any(|s| s.1), "some diverge: {statuses:?}");
        // The batch entry, in both paths, on one thread and on two.
        for simd in [false, true] {
            let o = BatchOptions {
                simd,
                ..opts.clone()
            };
            let one = simulate_batch_model(MODEL, &runs25, &o, &times, Some(1)).unwrap();
            let two = simulate_batch_model(MODEL, &runs25, &o, &times, Some(2)).unwrap();
            let own = if simd { &lanes25 } else { &scalar25 };
            for ((a, b), c) in one.iter().zip(&two).zip(own) {
                assert_eq!(format!("{:?}", a.0), format!("{:?}", c.0));
                assert_eq!(format!("{:?}", b.0), format!("{:?}", c.0));
                assert_eq!(a.1, c.1);
            }
        }
    }
}
