//! Batches of nonlinear runs, summarised: the engine of Monte Carlo dispersion studies.
//!
//! Each run is integrated on its own, with nothing shared but read-only inputs, so the
//! summaries do not depend on the number of threads. Only the summary is kept, so memory
//! does not grow with the length of the runs.

use rayon::prelude::*;

use crate::ensemble::summarise_lanes_model;
use crate::error::ParamError;
use crate::integrate::{
    drive, validate_times, Direction, Event, IntegrateError, Lane, LaneProblem, Options, Output,
    RunSpec, Solution, Stats, Status,
};
use crate::interrupt::Interrupt;
use crate::linear::{run_on_pool, thread_count, LinearError};
use crate::model::{Dynamics, State, N_STATES};
use crate::params::System;
use crate::runs::{Observe, RunModel, Wolf};
use crate::simulate::{Trajectory, DEFAULT_EULER_GUARD};

/// Runs per parallel task: one, since a run costs milliseconds and runs differ widely.
const RUNS_PER_TASK: usize = 1;

/// Fewest runs per parallel task in SIMD lanes: enough that lanes refill from a queue and
/// seldom idle at its end.
const RUNS_PER_LANE_TASK: usize = 32;

/// The status code of a run that [`BatchOptions::interrupt`] stopped, or kept from
/// starting ([`RunStatus::Interrupted`]).
pub const INTERRUPTED: i32 = -2;

/// How a run of a batch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunStatus {
    /// It reached the end of the span, or the ground ([`BatchOptions::ground`]).
    Completed,
    /// Divergence or the Euler guard stopped it.
    Stopped,
    /// The integration failed.
    Failed,
    /// An interrupt stopped it, or kept it from starting.
    Interrupted,
}

impl RunStatus {
    /// solve_ivp's code: 0 completed, 1 stopped, −1 failed; [`INTERRUPTED`] (−2).
    pub fn code(self) -> i32 {
        match self {
            Self::Completed => 0,
            Self::Stopped => 1,
            Self::Failed => -1,
            Self::Interrupted => INTERRUPTED,
        }
    }
}

/// What one run of a batch reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSummary {
    /// How it ended.
    pub status: RunStatus,
    /// Whether the payload's angle from the vertical (|θ3| in the pitch plane) passed the
    /// divergence threshold.
    pub diverged: bool,
    /// When it did; NaN if it did not.
    pub t_divergence: f64,
    /// Largest |θ1| over the accepted steps, radians.
    pub max_theta1: f64,
    /// Largest |θ3| over the accepted steps, radians.
    pub max_theta3: f64,
    /// θ1, θ2, θ3 at the end of the run, radians.
    pub final_theta: [f64; 3],
    /// Time at the end of the run.
    pub t_final: f64,
    /// Smallest riser force over the accepted steps.
    pub min_riser_force: f64,
    /// Whether the riser force went negative (a real riser would go slack).
    pub slack: bool,
    /// Whether the payload CG reached the ground ([`BatchOptions::ground`]).
    pub landed: bool,
    /// The payload CG at the end of the run (north, east, down), units of L.
    pub final_payload: [f64; 3],
    /// The payload CG's horizontal distance from where it started, units of L.
    pub drift: f64,
    /// The payload's angle from the vertical at the end, acos(cos θ3 cos φ3), radians.
    pub final_tilt3: f64,
    /// The body rates p1, q1, p2, q2, p3, q3 at the end of the run.
    pub final_rates: [f64; 6],
    /// Right-hand-side evaluations.
    pub nfev: usize,
}

impl RunSummary {
    /// The summary of a run that was interrupted after `nfev` evaluations: nothing of it is
    /// kept, so every measure is NaN.
    pub fn interrupted(nfev: usize) -> Self {
        Self {
            status: RunStatus::Interrupted,
            diverged: false,
            t_divergence: f64::NAN,
            max_theta1: f64::NAN,
            max_theta3: f64::NAN,
            final_theta: [f64::NAN; 3],
            t_final: f64::NAN,
            min_riser_force: f64::NAN,
            slack: false,
            landed: false,
            final_payload: [f64::NAN; 3],
            drift: f64::NAN,
            final_tilt3: f64::NAN,
            final_rates: [f64::NAN; 6],
            nfev,
        }
    }
}

/// Settings shared by every run of a batch.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchOptions {
    /// The time span of every run.
    pub t_span: (f64, f64),
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Most steps per run.
    pub max_steps: usize,
    /// The payload's angle from the vertical (|θ3| in the pitch plane) at which a run
    /// counts as diverged and stops, radians.
    pub divergence: f64,
    /// |θj| at which a run stops before the Euler singularity, radians.
    pub euler_guard: f64,
    /// Integrate four runs at a time in SIMD lanes ([`crate::ensemble`]); otherwise one
    /// at a time with the scalar integrator.
    pub simd: bool,
    /// Stop a run where its payload CG reaches the ground, the altitude h = −z = 0 of
    /// the wind profiles (a run starts at z = −h0 for a release at h0): it has then
    /// landed, and completed.
    pub ground: bool,
    /// Once set, runs in progress stop and no new run starts; they report [`RunStatus::Interrupted`].
    pub interrupt: Interrupt,
}

impl BatchOptions {
    /// Check every setting, naming the first one out of range.
    ///
    /// # Errors
    ///
    /// [`ParamError`] for a non-finite or reversed span, rtol ≤ 0, atol < 0, max_steps = 0,
    /// or thresholds outside (0, π/2).
    pub fn validate(&self) -> Result<(), ParamError> {
        let (t0, tf) = self.t_span;
        for (name, value) in [("t_span[0]", t0), ("t_span[1]", tf)] {
            if !value.is_finite() {
                return Err(ParamError::NotFinite {
                    name: name.to_owned(),
                    value,
                });
            }
        }
        let range = |name: &str, value: f64, ok: bool, range: &str| {
            if ok {
                Ok(())
            } else {
                Err(ParamError::OutOfRange {
                    name: name.to_owned(),
                    value,
                    range: range.to_owned(),
                })
            }
        };
        range("t_span[1]", tf, tf > t0, "> t_span[0]")?;
        range(
            "rtol",
            self.rtol,
            self.rtol > 0.0 && self.rtol.is_finite(),
            "finite and > 0",
        )?;
        range(
            "atol",
            self.atol,
            self.atol >= 0.0 && self.atol.is_finite(),
            "finite and >= 0",
        )?;
        range(
            "max_steps",
            self.max_steps as f64,
            self.max_steps > 0,
            ">= 1",
        )?;
        let quarter = std::f64::consts::FRAC_PI_2;
        range(
            "divergence",
            self.divergence,
            self.divergence > 0.0 && self.divergence < quarter,
            "(0, π/2) radians",
        )?;
        range(
            "euler_guard",
            self.euler_guard,
            self.euler_guard > 0.0 && self.euler_guard < quarter,
            "(0, π/2) radians",
        )
    }
}

impl Default for BatchOptions {
    fn default() -> Self {
        Self {
            t_span: (0.0, 800.0),
            rtol: 1e-6,
            atol: 1e-9,
            max_steps: 100_000,
            divergence: 60f64.to_radians(),
            euler_guard: DEFAULT_EULER_GUARD,
            simd: true,
            ground: false,
            interrupt: Interrupt::default(),
        }
    }
}

/// A model a batch integrates, in the lanes of `S`: the right-hand side, whose observed
/// quantity is the riser force, the system of each lane, and the riser force at a lane's
/// state where no evaluation gave it.
pub trait BatchModel<'a, S: Lane, const N: usize>: LaneProblem<S, N> {
    /// Evaluate `system` in `lane` from now on.
    fn load(&mut self, lane: usize, system: &'a System);
    /// The riser force at time `t` and state `y` of the run in `lane`.
    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64, N>) -> f64;
}

/// The one lane of a scalar batch: model `K` prepared for the system of its run.
struct ScalarLane<'a, K: RunModel<N>, const N: usize> {
    kind: K,
    run: Trajectory<K::Scalar<'a>>,
}

impl<K: RunModel<N>, const N: usize> LaneProblem<f64, N> for ScalarLane<'_, K, N> {
    #[inline]
    fn rhs(&mut self, t: f64, y: &State<f64, N>, dy: &mut State<f64, N>) -> f64 {
        LaneProblem::rhs(&mut self.run, t, y, dy)
    }

    fn project(&mut self, t: f64, y: &mut State<f64, N>) {
        LaneProblem::project(&mut self.run, t, y);
    }
}

impl<'a, K: RunModel<N>, const N: usize> BatchModel<'a, f64, N> for ScalarLane<'a, K, N> {
    fn load(&mut self, _lane: usize, system: &'a System) {
        self.run.model = self.kind.prepare(system);
    }

    fn riser_force(&mut self, _lane: usize, t: f64, y: &State<f64, N>) -> f64 {
        self.run.model.rhs(t, y).riser_force
    }
}

/// A run's summary and its states at the requested output times (those it reached).
pub type Sampled<const N: usize = N_STATES> = (RunSummary, Vec<State<f64, N>>);

/// What a run's summary collects as it goes, read through the run's model `D`.
struct Tally<D, const N: usize> {
    index: usize,
    model: D,
    max_theta1: f64,
    max_theta3: f64,
    min_force: f64,
    last: (f64, State<f64, N>),
}

impl<D: Observe<N>, const N: usize> Tally<D, N> {
    fn observe(&mut self, t: f64, y: &State<f64, N>, force: f64) {
        self.max_theta1 = self.max_theta1.max(self.model.pitch(y, 0).abs());
        self.max_theta3 = self.max_theta3.max(self.model.pitch(y, 2).abs());
        self.min_force = self.min_force.min(force);
        self.last = (t, *y);
    }

    /// The summary of the run from `y0`, from its `result`; `sampled` says whether its
    /// outputs are the states at output times (else only the final state, not kept).
    fn summary(
        self,
        y0: &State<f64, N>,
        result: Result<Solution<N>, IntegrateError>,
        stats: Stats,
        sampled: bool,
    ) -> Sampled<N> {
        let nfev = stats.nfev;
        let ground = ground_event(&self.model);
        let (status, t_divergence, landed) = match &result {
            Err(IntegrateError::Interrupted { .. }) => {
                return (RunSummary::interrupted(nfev), Vec::new())
            }
            Ok(sol) => match sol.status {
                Status::Success => (RunStatus::Completed, f64::NAN, false),
                Status::TerminalEvent { event: DIVERGENCE } => {
                    (RunStatus::Stopped, sol.t_final, false)
                }
                Status::TerminalEvent { event } if event == ground => {
                    (RunStatus::Completed, f64::NAN, true)
                }
                Status::TerminalEvent { .. } => (RunStatus::Stopped, f64::NAN, false),
            },
            Err(_) => (RunStatus::Failed, f64::NAN, false),
        };
        let (t_final, y_final) = self.last;
        let m = &self.model;
        let start = m.payload_position(y0);
        let end = m.payload_position(&y_final);
        let rates = m.layout().at.rates;
        let summary = RunSummary {
            status,
            diverged: t_divergence.is_finite(),
            t_divergence,
            max_theta1: self.max_theta1,
            max_theta3: self.max_theta3,
            final_theta: std::array::from_fn(|j| m.pitch(&y_final, j)),
            t_final,
            min_riser_force: self.min_force,
            slack: self.min_force < 0.0,
            landed,
            final_payload: end.into(),
            drift: (end.x - start.x).hypot(end.y - start.y),
            final_tilt3: m.tilt(&y_final, 2),
            final_rates: std::array::from_fn(|k| y_final[rates[k / 2] + k % 2]),
            nfev,
        };
        // A failed run keeps no output times.
        let samples = match result {
            Ok(sol) if sampled => sol.y,
            _ => Vec::new(),
        };
        (summary, samples)
    }
}

/// The index of the divergence event among [`batch_events`].
const DIVERGENCE: usize = 0;

/// The index of the ground event among [`batch_events`], when there is one: after the
/// divergence and the Euler guards, if `model` has them.
fn ground_event<D: Observe<N>, const N: usize>(model: &D) -> usize {
    1 + if model.guarded() { 3 } else { 0 }
}

/// The terminal events of a run of `model`: divergence of the payload's tilt, the Euler guard on θ1..θ3
/// where the attitude is singular, then the ground if asked for.
fn batch_events<'a, D: Observe<N> + Copy + 'a, const N: usize>(
    options: &BatchOptions,
    model: D,
) -> Vec<Event<'a, N>> {
    let (divergence, guard) = (options.divergence, options.euler_guard);
    let mut events = vec![
        // The payload's angle from the vertical, so a tumble in any plane counts.
        Event::new(move |_t, y: &State<f64, N>| model.tilt(y, 2) - divergence)
            .direction(Direction::Rising)
            .terminal(),
    ];
    if model.guarded() {
        for j in 0..3 {
            events.push(
                Event::new(move |_t, y: &State<f64, N>| model.pitch(y, j).abs() - guard)
                    .direction(Direction::Rising)
                    .terminal(),
            );
        }
    }
    debug_assert_eq!(events.len(), ground_event(&model));
    if options.ground {
        // z = −h of the payload CG rises through 0.
        events.push(
            Event::new(move |_t, y: &State<f64, N>| model.payload_position(y).z)
                .direction(Direction::Rising)
                .terminal(),
        );
    }
    events
}

/// Summaries of `runs` in order, integrated by model `kind` in the lanes of `model`, with
/// each run's states at `t_eval` up to where it stops. `options` and `t_eval` must be valid.
pub(crate) fn run_batch<'a, K, S, M, const N: usize>(
    kind: K,
    model: &mut M,
    runs: &[(&'a System, State<f64, N>)],
    options: &BatchOptions,
    t_eval: &[f64],
) -> Vec<Sampled<N>>
where
    K: RunModel<N>,
    S: Lane,
    M: BatchModel<'a, S, N>,
{
    let integrator = Options {
        rtol: options.rtol,
        atol: options.atol,
        max_steps: options.max_steps,
        interrupt: options.interrupt.clone(),
        output: if t_eval.is_empty() {
            Output::Final
        } else {
            Output::Times(t_eval.to_vec())
        },
        ..Options::default()
    };
    let mut out: Vec<Option<Sampled<N>>> = vec![None; runs.len()];
    let mut queue = 0;
    if !options.interrupt.is_set() {
        drive::<S, M, Tally<K::Scalar<'a>, N>, _, N>(
            model,
            &integrator,
            |model, lane| {
                let (system, y0) = runs.get(queue)?;
                model.load(lane, system);
                // The run's own model, in f64, for its events and summary.
                let scalar = kind.prepare(system);
                let tally = Tally {
                    index: queue,
                    model: scalar,
                    max_theta1: 0.0,
                    max_theta3: 0.0,
                    min_force: f64::INFINITY,
                    last: (options.t_span.0, *y0),
                };
                queue += 1;
                Some(RunSpec {
                    tag: tally,
                    t_span: options.t_span,
                    y0: *y0,
                    events: batch_events(options, scalar),
                })
            },
            |model, lane, tally, t, y, observed| {
                // The force of the evaluation at y_new stands for the projected state too:
                // the projection moves it by rounding (~1e-16), and a fresh evaluation per
                // step would cost a sixth of the step.
                let force = observed.unwrap_or_else(|| model.riser_force(lane, t, y));
                tally.observe(t, y, force);
            },
            |_, tally, result, stats| {
                let index = tally.index;
                let y0 = &runs[index].1;
                out[index] = Some(tally.summary(y0, result, stats, !t_eval.is_empty()));
            },
        );
    }
    // Runs an interrupt kept from starting.
    out.into_iter()
        .map(|s| s.unwrap_or_else(|| (RunSummary::interrupted(0), Vec::new())))
        .collect()
}

/// Integrate one run and summarise it.
pub fn summarise(system: &System, y0: &State<f64>, options: &BatchOptions) -> RunSummary {
    summarise_sampled(system, y0, options, &[]).0
}

/// [`summarise`], keeping the states at `t_eval` (increasing, within the span) up to where
/// the run stops.
pub fn summarise_sampled(
    system: &System,
    y0: &State<f64>,
    options: &BatchOptions,
    t_eval: &[f64],
) -> Sampled {
    summarise_model(Wolf, system, y0, options, t_eval)
}

/// [`summarise_sampled`] for any model `kind`, with the scalar integrator.
pub fn summarise_model<K: RunModel<N>, const N: usize>(
    kind: K,
    system: &System,
    y0: &State<f64, N>,
    options: &BatchOptions,
    t_eval: &[f64],
) -> Sampled<N> {
    let mut model = ScalarLane {
        kind,
        run: Trajectory {
            model: kind.prepare(system),
        },
    };
    run_batch(kind, &mut model, &[(system, *y0)], options, t_eval)
        .pop()
        .expect("one run, one summary")
}

/// Summaries of `runs` (system, initial state), in order, on a local pool of `n_threads`
/// threads (`None`: all cores). The results do not depend on the thread count.
///
/// # Errors
///
/// [`LinearError::Param`] for invalid `options` or `n_threads = Some(0)`,
/// [`LinearError::ThreadPool`] if the pool cannot be built. A run that fails reports
/// status −1 instead.
pub fn simulate_batch(
    runs: &[(&System, State<f64>)],
    options: &BatchOptions,
    n_threads: Option<usize>,
) -> Result<Vec<RunSummary>, LinearError> {
    let out = simulate_batch_sampled(runs, options, &[], n_threads)?;
    Ok(out.into_iter().map(|(summary, _)| summary).collect())
}

/// Check a batch's settings and output times.
///
/// # Errors
///
/// [`ParamError`] naming the first setting out of range.
pub fn validate(options: &BatchOptions, t_eval: &[f64]) -> Result<(), ParamError> {
    options.validate()?;
    validate_times(t_eval, options.t_span.0, options.t_span.1)
}

/// Check that with [`BatchOptions::ground`] every run's payload CG starts above the ground.
///
/// # Errors
///
/// [`ParamError`] naming the first run that starts at or below it.
pub fn validate_starts(
    runs: &[(&System, State<f64>)],
    options: &BatchOptions,
) -> Result<(), ParamError> {
    validate_starts_model(Wolf, runs, options)
}

/// [`validate_starts`] for any model `kind`.
///
/// # Errors
///
/// As [`validate_starts`].
pub fn validate_starts_model<K: RunModel<N>, const N: usize>(
    kind: K,
    runs: &[(&System, State<f64, N>)],
    options: &BatchOptions,
) -> Result<(), ParamError> {
    if !options.ground {
        return Ok(());
    }
    match runs
        .iter()
        .map(|(system, y0)| -kind.prepare(system).payload_position(y0).z)
        .enumerate()
        .find(|(_, h)| h.is_nan() || *h <= 0.0)
    {
        Some((i, h)) => Err(ParamError::OutOfRange {
            name: format!("the payload CG's starting altitude of run {i}"),
            value: h,
            range: "> 0 with the ground on (start at z = -h0 for a release at h0)".to_owned(),
        }),
        None => Ok(()),
    }
}

/// [`simulate_batch`], keeping each run's states at `t_eval` up to where it stops.
///
/// # Errors
///
/// As [`simulate_batch`], and [`LinearError::Param`] if `t_eval` is not finite, strictly
/// increasing and within the span.
pub fn simulate_batch_sampled(
    runs: &[(&System, State<f64>)],
    options: &BatchOptions,
    t_eval: &[f64],
    n_threads: Option<usize>,
) -> Result<Vec<Sampled>, LinearError> {
    simulate_batch_model(Wolf, runs, options, t_eval, n_threads)
}

/// [`simulate_batch_sampled`] for any model `kind`.
///
/// # Errors
///
/// As [`simulate_batch_sampled`].
pub fn simulate_batch_model<K: RunModel<N>, const N: usize>(
    kind: K,
    runs: &[(&System, State<f64, N>)],
    options: &BatchOptions,
    t_eval: &[f64],
    n_threads: Option<usize>,
) -> Result<Vec<Sampled<N>>, LinearError> {
    validate(options, t_eval)?;
    validate_starts_model(kind, runs, options)?;
    let threads = thread_count(n_threads)?;
    let threads = threads.min(runs.len().max(1));
    // One thread runs here, without rayon: parallel iterators outside a pool of our own
    // would run on the global pool, on every core.
    let lanes =
        |chunk: &[(&System, State<f64, N>)]| summarise_lanes_model(kind, chunk, options, t_eval);
    let scalar = |(system, y0): &(&System, State<f64, N>)| {
        summarise_model(kind, system, y0, options, t_eval)
    };
    // Each lane task ends with lanes idling on its last runs, so tasks are as long as an
    // even share allows: two per thread. Results do not depend on the split.
    let per_task = RUNS_PER_LANE_TASK.max(runs.len().div_ceil(2 * threads));
    run_on_pool(threads, || match (threads, options.simd) {
        (1, true) => lanes(runs),
        (1, false) => runs.iter().map(scalar).collect(),
        (_, true) => runs.par_chunks(per_task).flat_map_iter(lanes).collect(),
        (_, false) => runs
            .par_iter()
            .with_min_len(RUNS_PER_TASK)
            .map(scalar)
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::pitched_state;
    use crate::simulate::payload_position;

    use crate::samples::fig9;

    #[test]
    fn five_degrees_holds_and_ten_diverges() {
        let s = fig9();
        let runs = [
            (&s, pitched_state(5f64.to_radians())),
            (&s, pitched_state(10f64.to_radians())),
        ];
        let out = simulate_batch(&runs, &BatchOptions::default(), Some(2)).unwrap();
        // docs/theory.md §2.7 item 6: 5° peaks near 12°; 10° diverges before t* ≈ 25.
        assert_eq!(out[0].status, RunStatus::Completed);
        assert!(!out[0].diverged && (11.0..13.0).contains(&out[0].max_theta3.to_degrees()));
        assert!(out[1].diverged && out[1].t_divergence < 25.0);
        assert!((out[1].final_theta[2].abs().to_degrees() - 60.0).abs() < 1e-6);
        let serial = simulate_batch(&runs, &BatchOptions::default(), Some(1)).unwrap();
        // Bit for bit (NaN included): the runs share nothing.
        crate::bits::assert_bits_eq!(out, serial, "independent of thread count");
    }

    #[test]
    fn the_ground_stops_a_run_where_the_payload_lands() {
        use crate::simulate::{simulate, EventKind, EventSpec, SimOptions};
        let s = fig9();
        let y0 = pitched_state(5f64.to_radians());
        let mut released = y0;
        released[crate::model::LAYOUT.at.position + 2] -= 60.0;
        let options = BatchOptions {
            t_span: (0.0, 200.0),
            rtol: 1e-10,
            atol: 1e-12,
            ground: true,
            ..BatchOptions::default()
        };
        let scalar = BatchOptions {
            simd: false,
            ..options.clone()
        };
        let runs = [(&s, released), (&s, released)];
        let lanes = simulate_batch(&runs, &options, Some(1)).unwrap();
        let one = simulate_batch(&runs[..1], &scalar, Some(1)).unwrap();
        // Still air is the same at every height, so landing from 60 L up is the simulate
        // ground event 60 L below a start at z = 0, to the event tolerance.
        let spec = EventSpec {
            kind: EventKind::Ground { altitude: 60.0 },
            direction: Direction::Rising,
            terminal: true,
        };
        let mut sim = SimOptions::default();
        sim.integrator.rtol = 1e-10;
        sim.integrator.atol = 1e-12;
        let reference = simulate(&s, (0.0, 200.0), &y0, &sim, &[spec]).unwrap();
        let t_ground = reference.events[0][0].0;
        for out in [&lanes[0], &lanes[1], &one[0]] {
            assert_eq!(out.status, RunStatus::Completed);
            assert!(out.landed && !out.diverged);
            assert!(
                (out.t_final - t_ground).abs() < 1e-9,
                "{} {t_ground}",
                out.t_final
            );
            assert!(out.final_payload[2].abs() < 1e-9);
            let start = payload_position(&s, &released);
            let drift = (out.final_payload[0] - start.x).hypot(out.final_payload[1] - start.y);
            assert_eq!(out.drift.to_bits(), drift.to_bits());
        }
        // A run that starts on the ground is refused, naming it.
        let grounded = [(&s, y0)];
        let err = simulate_batch(&grounded, &options, Some(1)).unwrap_err();
        assert!(err.to_string().contains("run 0"), "{err}");
    }
}
