//! Nonlinear trajectories: the model integrated by DOPRI5, with the built-in events.

use nalgebra::{SVector, Vector3};

use crate::error::{finite, non_negative, positive, range_error, ParamError};
use crate::integrate::{
    solve_with_stats, DenseSolution, DenseStep, Direction, Event, IntegrateError, LaneProblem,
    OdeProblem, Options, Output, Stats, Status,
};
use crate::model::{Dynamics, State, N_STATES};
use crate::params::System;
use crate::runs::{Observe, RunModel, Wolf};

/// A model (Wolf's, [`crate::model::Model`], by default) as an ODE problem for the
/// integrator.
#[derive(Debug, Clone, Copy)]
pub struct Trajectory<D> {
    /// The prepared model.
    pub model: D,
}

impl<D: Dynamics<N>, const N: usize> OdeProblem<N> for Trajectory<D> {
    #[inline]
    fn rhs(&mut self, t: f64, y: &State<f64, N>, dy: &mut State<f64, N>) {
        LaneProblem::rhs(self, t, y, dy);
    }

    fn project(&mut self, t: f64, y: &mut State<f64, N>) {
        LaneProblem::project(self, t, y);
    }

    fn next_break(&self, t: f64) -> f64 {
        self.model.next_break(t)
    }

    const WANTS_STEPS: bool = D::WANTS_STEPS;

    fn accepted(&mut self, step: &DenseStep<N>) {
        self.model.accepted(step);
    }
}

/// As one lane of the driver, observing the riser force (the batches' summaries use it).
impl<D: Dynamics<N>, const N: usize> LaneProblem<f64, N> for Trajectory<D> {
    #[inline]
    fn rhs(&mut self, t: f64, y: &State<f64, N>, dy: &mut State<f64, N>) -> f64 {
        let d = self.model.rhs(t, y);
        *dy = d.dy;
        d.riser_force
    }

    fn project(&mut self, _t: f64, y: &mut State<f64, N>) {
        self.model.project(y);
    }

    fn next_break(&self, _lane: usize, t: f64) -> f64 {
        self.model.next_break(t)
    }

    const WANTS_STEPS: bool = D::WANTS_STEPS;

    fn accepted(&mut self, _lane: usize, step: &DenseStep<N>) {
        self.model.accepted(step);
    }
}

/// A built-in event. Angles are in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EventKind {
    /// |y\[state\]| reaches `limit`.
    Angle {
        /// Index into the state vector.
        state: usize,
        /// The threshold, > 0.
        limit: f64,
    },
    /// Any body's |θj|, or the payload's total angle acos(cos θ3 cos φ3) from the vertical,
    /// reaches `limit`; with an attitude that has no Euler guard ([`Observe::guarded`],
    /// quaternions), any body's angle from the vertical.
    Divergence {
        /// The threshold, in (0, π/2).
        limit: f64,
    },
    /// The riser force f falls through zero: a real riser would go slack.
    RiserSlack,
    /// The payload CG descends to z = `altitude` (units of L): `altitude` below the
    /// origin, where a run from [`crate::model::pitched_state`] starts; 0 is the ground
    /// h = −z = 0 of the wind profiles, for a run started at z = −h0.
    Ground {
        /// The ground's z, ≥ 0, in units of L.
        altitude: f64,
    },
}

/// An event to locate, with its crossing direction and whether it stops the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventSpec {
    /// What to watch.
    pub kind: EventKind,
    /// Which crossings count; the built-ins default to the physical one.
    pub direction: Direction,
    /// Whether the first counted crossing stops the integration.
    pub terminal: bool,
}

/// The Euler guard: |θj| may not reach 90°, where Eq. 3 is singular.
pub const DEFAULT_EULER_GUARD: f64 = 89.0 * std::f64::consts::PI / 180.0;

/// Settings of [`simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// The integrator's options (tolerances, steps, output).
    pub integrator: Options,
    /// |θj| at which the run stops with a clear status rather than meet the singularity.
    pub euler_guard: f64,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            integrator: Options::default(),
            euler_guard: DEFAULT_EULER_GUARD,
        }
    }
}

/// How a simulation ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached the end of the span.
    Completed,
    /// A user event stopped it.
    Event {
        /// Index into the events passed to [`simulate`].
        index: usize,
    },
    /// A body's pitch reached the Euler guard.
    EulerGuard {
        /// The body, 1 (parachute), 2 (riser) or 3 (payload).
        body: usize,
        /// Its θ at the stop, radians.
        theta: f64,
    },
    /// The integrator failed; the trajectory holds the steps accepted before.
    Failed(IntegrateError),
}

impl Outcome {
    /// solve_ivp's status: 0 completed, 1 stopped by an event (or the guard), −1 failed.
    pub fn status(&self) -> i32 {
        match self {
            Self::Completed => 0,
            Self::Event { .. } | Self::EulerGuard { .. } => 1,
            Self::Failed(_) => -1,
        }
    }

    /// A message for people.
    pub fn message(&self) -> String {
        match self {
            Self::Completed => {
                "The solver successfully reached the end of the integration interval.".into()
            }
            Self::Event { .. } => "A termination event occurred.".into(),
            Self::EulerGuard { body, theta } => format!(
                "Stopped: |theta{body}| reached {:.2} degrees, at the Euler-angle guard; the \
                 attitude equations (Eq. 3) are singular at 90 degrees.",
                theta.abs().to_degrees()
            ),
            Self::Failed(e) => format!("The integration failed: {e}"),
        }
    }
}

/// A simulated trajectory of model `K` (of N states), in solve_ivp's terms.
#[derive(Debug, Clone, PartialEq)]
pub struct SimResult<K = Wolf, const N: usize = N_STATES> {
    /// How it ended.
    pub outcome: Outcome,
    /// Output times.
    pub t: Vec<f64>,
    /// States at those times.
    pub y: Vec<State<f64, N>>,
    /// Riser force f at those times.
    pub riser_force: Vec<f64>,
    /// Largest component of the velocity-constraint residual (Eq. 8) at those times.
    pub constraint_residual: Vec<f64>,
    /// Per event: the times and states of its counted crossings.
    pub events: Vec<Vec<(f64, State<f64, N>)>>,
    /// Work counters.
    pub stats: Stats,
    /// The continuous solution, when asked for.
    pub dense: Option<ContinuousSolution<K, N>>,
}

/// A simulation's continuous solution: the integrator's interpolant, projected onto the
/// riser constraint as the steps and the output times are, so that it agrees with them.
#[derive(Debug, Clone, PartialEq)]
pub struct ContinuousSolution<K = Wolf, const N: usize = N_STATES> {
    dense: DenseSolution<N>,
    system: System,
    kind: K,
}

impl ContinuousSolution {
    /// `dense`, a simulation of `system` by Wolf's model, projected as [`simulate`]
    /// projects it.
    pub fn new(dense: DenseSolution<N_STATES>, system: System) -> Self {
        Self::of(Wolf, dense, system)
    }
}

impl<K: RunModel<N>, const N: usize> ContinuousSolution<K, N> {
    /// `dense`, a simulation of `system` by model `kind`, projected as [`simulate_model`]
    /// projects it.
    pub fn of(kind: K, dense: DenseSolution<N>, system: System) -> Self {
        Self {
            dense,
            system,
            kind,
        }
    }

    /// The interpolant before projection.
    pub fn dense(&self) -> &DenseSolution<N> {
        &self.dense
    }

    /// The state at `t`, or `None` outside [t0, t_end] (see [`DenseSolution::eval`]).
    pub fn eval(&self, t: f64) -> Option<State<f64, N>> {
        let mut y = self.dense.eval(t)?;
        self.kind.prepare(&self.system).project(&mut y);
        Some(y)
    }

    /// The interval [t0, t_end] it covers.
    pub fn t_span(&self) -> (f64, f64) {
        self.dense.t_span()
    }
}

/// The payload CG's position in units of L in Wolf's model: the parachute CG plus r1, r2,
/// r3 along the body axes (Fig. 4); see [`Observe::payload_position`].
pub fn payload_position(system: &System, y: &State<f64>) -> Vector3<f64> {
    Wolf.prepare(system).payload_position(y)
}

fn event_function<'a, D: Observe<N> + Copy + 'a, const N: usize>(
    model: D,
    kind: EventKind,
) -> impl FnMut(f64, &SVector<f64, N>) -> f64 + 'a {
    move |t, y| match kind {
        EventKind::Angle { state, limit } => y[state].abs() - limit,
        EventKind::Divergence { limit } if !model.guarded() => {
            // No Euler angles to watch: each body's angle from the vertical.
            (0..3).map(|j| model.tilt(y, j)).fold(0.0, f64::max) - limit
        }
        EventKind::Divergence { limit } => {
            let total = model.tilt(y, 2);
            (0..3)
                .map(|j| model.pitch(y, j).abs())
                .fold(total, f64::max)
                - limit
        }
        EventKind::RiserSlack => model.rhs(t, y).riser_force,
        EventKind::Ground { altitude } => model.payload_position(y).z - altitude,
    }
}

fn check_event<const N: usize>(spec: &EventSpec) -> Result<(), ParamError> {
    match spec.kind {
        EventKind::Angle { state, limit } => {
            if state >= N {
                return Err(range_error(
                    "state",
                    state as f64,
                    &format!("a state index in [0, {N})"),
                ));
            }
            positive("limit", limit)?;
        }
        EventKind::Divergence { limit } => {
            positive("limit", limit)?;
            if limit >= std::f64::consts::FRAC_PI_2 {
                return Err(range_error("limit", limit, "below pi/2 (90 degrees)"));
            }
        }
        EventKind::RiserSlack => {}
        EventKind::Ground { altitude } => {
            non_negative("altitude", altitude)?;
        }
    }
    Ok(())
}

/// Integrate the model from `y0` over `t_span`, locating `events`.
///
/// The Euler guard is always on: a run whose pitch would reach the singularity stops with
/// [`Outcome::EulerGuard`] instead of producing NaN. A failed integration is reported in
/// the outcome, with the steps accepted until then.
///
/// # Errors
///
/// [`ParamError`] for bad input: a non-finite y0 or one whose pitch is past the guard, or
/// an event out of range. Tolerances and spans are checked by the integrator and reported
/// as [`Outcome::Failed`] with [`IntegrateError::InvalidInput`]; callers that want an error
/// should check `outcome` (the Python binding turns it into ValueError).
pub fn simulate(
    system: &System,
    t_span: (f64, f64),
    y0: &State<f64>,
    options: &SimOptions,
    events: &[EventSpec],
) -> Result<SimResult, ParamError> {
    simulate_with(system, t_span, y0, options, events, Vec::new())
}

/// [`simulate`] with extra event functions of the caller's (for example Python callables),
/// located after the built-in `events`; results list the built-ins first, then these.
///
/// # Errors
///
/// As [`simulate`].
pub fn simulate_with<'a>(
    system: &'a System,
    t_span: (f64, f64),
    y0: &State<f64>,
    options: &SimOptions,
    events: &[EventSpec],
    extra: Vec<Event<'a, N_STATES>>,
) -> Result<SimResult, ParamError> {
    simulate_model(Wolf, system, t_span, y0, options, events, extra)
}

/// [`simulate_with`] for any model `kind`: the events read its [`Observe`] quantities, and
/// the Euler guard is on where its attitude is singular ([`Observe::guarded`]).
///
/// # Errors
///
/// As [`simulate`].
pub fn simulate_model<'a, K: RunModel<N>, const N: usize>(
    kind: K,
    system: &'a System,
    t_span: (f64, f64),
    y0: &State<f64, N>,
    options: &SimOptions,
    events: &[EventSpec],
    extra: Vec<Event<'a, N>>,
) -> Result<SimResult<K, N>, ParamError> {
    // Prepared once: the events and the outputs evaluate the model too.
    simulate_prepared(
        kind,
        kind.prepare(system),
        system,
        t_span,
        y0,
        options,
        events,
        extra,
    )
}

/// [`simulate_model`] of a model already prepared, `prepared`; `kind` projects the dense
/// output.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_prepared<'a, K: RunModel<N>, D: Observe<N> + Copy + 'a, const N: usize>(
    kind: K,
    prepared: D,
    system: &'a System,
    t_span: (f64, f64),
    y0: &State<f64, N>,
    options: &SimOptions,
    events: &[EventSpec],
    extra: Vec<Event<'a, N>>,
) -> Result<SimResult<K, N>, ParamError> {
    let layout = prepared.layout();
    for (i, v) in y0.iter().enumerate() {
        finite(&format!("y0[{i}] ({})", layout.names[i]), *v)?;
    }
    let guard = positive("euler_guard", options.euler_guard)?;
    if guard >= std::f64::consts::FRAC_PI_2 {
        return Err(range_error("euler_guard", guard, "below pi/2 (90 degrees)"));
    }
    let guarded = if prepared.guarded() { 0..3 } else { 0..0 };
    for j in guarded.clone() {
        let theta = prepared.pitch(y0, j);
        if theta.abs() >= guard {
            let k = layout.pitch[j];
            return Err(range_error(
                &format!("y0[{k}] ({})", layout.names[k]),
                theta,
                "smaller in magnitude than the Euler guard (89 degrees by default)",
            ));
        }
    }
    events.iter().try_for_each(check_event::<N>)?;

    let mut integrator_events: Vec<Event<'_, N>> = events
        .iter()
        .map(|spec| {
            let e = Event::new(event_function(prepared, spec.kind)).direction(spec.direction);
            if spec.terminal {
                e.terminal()
            } else {
                e
            }
        })
        .collect();
    integrator_events.extend(extra);
    let n_user = integrator_events.len();
    for j in guarded {
        integrator_events.push(
            Event::new(move |_t, y: &State<f64, N>| prepared.pitch(y, j).abs() - guard)
                .direction(Direction::Rising)
                .terminal(),
        );
    }

    let keep_steps = matches!(options.integrator.output, Output::Steps);
    let mut steps: Vec<(f64, State<f64, N>)> = Vec::new();
    let mut problem = Trajectory { model: prepared };
    let (result, stats) = solve_with_stats(
        &mut problem,
        t_span,
        *y0,
        &options.integrator,
        &mut integrator_events,
        |_: &mut Trajectory<D>, t: f64, y: &State<f64, N>| {
            if keep_steps {
                steps.push((t, *y));
            }
        },
    );
    let (outcome, t, y, hits, stats, dense) = match result {
        Ok(sol) => {
            let outcome = match sol.status {
                Status::Success => Outcome::Completed,
                Status::TerminalEvent { event } if event < n_user => {
                    Outcome::Event { index: event }
                }
                Status::TerminalEvent { event } => Outcome::EulerGuard {
                    body: event - n_user + 1,
                    theta: prepared.pitch(&sol.y_final, event - n_user),
                },
            };
            let hits = sol.events;
            let dense = sol
                .dense
                .map(|dense| ContinuousSolution::of(kind, dense, system.clone()));
            (outcome, sol.t, sol.y, hits, sol.stats, dense)
        }
        Err(e) => {
            let (t, y) = steps.into_iter().unzip();
            (
                Outcome::Failed(e),
                t,
                y,
                vec![Vec::new(); n_user],
                stats,
                None,
            )
        }
    };
    // An interrupted run is not reported, so it returns at once without the outputs.
    let (riser_force, constraint_residual) =
        if matches!(outcome, Outcome::Failed(IntegrateError::Interrupted { .. })) {
            (Vec::new(), Vec::new())
        } else {
            (
                t.iter()
                    .zip(&y)
                    .map(|(&t, s)| prepared.rhs(t, s).riser_force)
                    .collect(),
                y.iter().map(|s| prepared.constraint_residual(s)).collect(),
            )
        };
    let events = hits
        .into_iter()
        .take(n_user)
        .map(|list| list.into_iter().map(|h| (h.t, h.y)).collect())
        .collect();
    Ok(SimResult {
        outcome,
        t,
        y,
        riser_force,
        constraint_residual,
        events,
        stats,
        dense,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model;

    fn cubic() -> System {
        crate::samples::fig9()
    }

    #[test]
    fn ten_degrees_diverges_and_stops_at_the_guard() {
        let s = cubic();
        let y0 = model::pitched_state(10f64.to_radians());
        let r = simulate(&s, (0.0, 200.0), &y0, &SimOptions::default(), &[]).unwrap();
        // docs/theory.md §2.7 item 6: payload pitch passes 85° before t* ≈ 25.
        assert!(
            matches!(r.outcome, Outcome::EulerGuard { body: 3, .. }),
            "{:?}",
            r.outcome
        );
        assert!(*r.t.last().unwrap() < 25.0);
        assert_eq!(r.outcome.status(), 1);
    }

    #[test]
    fn ground_event_at_release_altitude() {
        let s = cubic();
        let spec = EventSpec {
            kind: EventKind::Ground { altitude: 50.0 },
            direction: Direction::Rising,
            terminal: true,
        };
        let y0 = model::reference_state();
        let r = simulate(&s, (0.0, 100.0), &y0, &SimOptions::default(), &[spec]).unwrap();
        // Steady descent at speed 1 from z = 0; the payload CG starts 1 L below the parachute.
        assert_eq!(r.outcome, Outcome::Event { index: 0 });
        assert!(
            (r.events[0][0].0 - 49.0).abs() < 1e-9,
            "{:?}",
            r.events[0][0].0
        );
    }

    /// A 3-D state off the constraint: every angle and rate non-zero.
    fn tumbling() -> State<f64> {
        let mut y = model::pitched_state(0.3);
        for (k, v) in y.iter_mut().enumerate().take(21) {
            *v += 0.01 * (k as f64 + 1.0).sin();
        }
        y
    }

    #[test]
    fn projection_zeroes_the_residual_with_the_least_move() {
        let s = cubic();
        let mut on = tumbling();
        assert!(model::constraint_residual(&s, &on).amax() > 1e-3);
        model::project_onto_constraint(&s, &mut on);
        // Rounding: a few ulps of the velocities, which are O(1).
        let r = model::constraint_residual(&s, &on).amax();
        assert!(r < 1e-15, "{r:e}");
        // From a point `off` near `on`: the move is no longer than the way back to `on`,
        // which is one feasible point, and a second projection does not move it.
        let mut off = on;
        for k in 0..12 {
            off[k] += 1e-6 * (k as f64).cos();
        }
        let mut back = off;
        model::project_onto_constraint(&s, &mut back);
        assert!(model::constraint_residual(&s, &back).amax() < 1e-15);
        assert!((back - off).norm() <= (on - off).norm());
        let mut again = back;
        model::project_onto_constraint(&s, &mut again);
        assert!((again - back).amax() < 1e-15);
        assert!(
            back.rows(12, 12) == off.rows(12, 12),
            "angles and position stay"
        );
    }

    #[test]
    fn the_constraint_holds_to_rounding_over_a_long_span() {
        // Unprojected, the residual grew with the span: 3.6e-10 at t* = 800 (issue 13).
        let s = cubic();
        let options = SimOptions {
            integrator: Options::with_tolerances(1e-10, 1e-9),
            ..SimOptions::default()
        };
        let y0 = model::pitched_state(5f64.to_radians());
        let r = simulate(&s, (0.0, 800.0), &y0, &options, &[]).unwrap();
        let worst = r.constraint_residual.iter().fold(0.0_f64, |a, &b| a.max(b));
        assert!(worst < 1e-14, "{worst:e}");
    }

    #[test]
    fn a_failed_run_reports_its_work() {
        let s = cubic();
        let y0 = model::pitched_state(5f64.to_radians());
        let mut options = SimOptions::default();
        options.integrator.max_steps = 10;
        let r = simulate(&s, (0.0, 800.0), &y0, &options, &[]).unwrap();
        assert_eq!(r.outcome.status(), -1);
        // t0, the initial step size and six per attempted step.
        assert_eq!(r.stats.nfev, 2 + 6 * r.stats.n_steps, "{:?}", r.stats);
        assert_eq!(r.stats.n_steps, 10);
        assert_eq!(r.stats.n_accepted + r.stats.n_rejected, 10);
        assert_eq!(r.t.len(), r.stats.n_accepted + 1);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let s = cubic();
        let mut y0 = model::reference_state();
        y0[3] = f64::NAN;
        let e = simulate(&s, (0.0, 1.0), &y0, &SimOptions::default(), &[]).unwrap_err();
        assert!(e.to_string().contains("y0[3] (u3)"), "{e}");
        let y0 = model::pitched_state(1.56);
        let e = simulate(&s, (0.0, 1.0), &y0, &SimOptions::default(), &[]).unwrap_err();
        assert!(e.to_string().contains("th1"), "{e}");
    }
}
