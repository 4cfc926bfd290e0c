//! Time integration: the Dormand–Prince 5(4) pair with Hairer's step-size control, dense
//! output and event location.
//!
//! [`solve`] integrates y' = f(t, y), y(t0) = y0 over [t0, tf] for any problem that
//! implements [`OdeProblem`]. The state is a stack-allocated `SVector<f64, N>`, so a step
//! allocates nothing: only the outputs asked for (step nodes, `t_eval` values, events, the
//! dense solution) are pushed onto vectors.
//!
//! The method follows `dopri5.f` of Hairer and Wanner step for step, so its step counts can be
//! checked against the Fortran original:
//!
//! - the 7-stage, FSAL pair of Dormand & Prince; the 5th-order solution is propagated
//!   (local extrapolation) and the embedded 4th-order one only estimates the error;
//! - the error norm err = √(Σᵢ (eᵢ/scᵢ)² / N) with scᵢ = atolᵢ + rtol·max(|y0ᵢ|, |y1ᵢ|)
//!   (Hairer I, Eq. II.4.11);
//! - the PI ("Lund-stabilised") controller h_new = h / fac,
//!   fac = clamp(err^(0.2 − 0.75β) / err_old^β / safety, 1/fac_max, 1/fac_min), with no
//!   growth in the step after a rejection (Hairer I, §II.4; Hairer & Wanner II, §IV.2);
//! - the initial-step heuristic `hinit` (Hairer I, §II.4, p. 169);
//! - Shampine's 4th-order continuous extension (`contd5`, Hairer I, §II.6) for output at
//!   arbitrary times and for locating events.
//!
//! Events g(t, y) = 0 are located on the continuous extension by Brent's method to a few
//! ulps of t, as `solve_ivp` does; a sign change is looked for only between step nodes, so
//! two roots of one function inside a single step are not seen.
//!
//! # References
//!
//! - J. R. Dormand, P. J. Prince, "A family of embedded Runge–Kutta formulae",
//!   J. Comput. Appl. Math. 6(1), 19–26, 1980.
//! - E. Hairer, S. P. Nørsett, G. Wanner, *Solving Ordinary Differential Equations I:
//!   Nonstiff Problems*, 2nd ed., Springer, 1993: §II.4 (step-size control, `hinit`),
//!   §II.5 (the Dormand–Prince pair, Table 5.2), §II.6 (dense output), and the code
//!   `dopri5.f` of its appendix.
//! - L. F. Shampine, "Some practical Runge–Kutta formulas", Math. Comp. 46, 135–150, 1986.
//! - R. P. Brent, *Algorithms for Minimization without Derivatives*, Prentice-Hall, 1973,
//!   ch. 4 (`zeroin`).

use std::fmt;

use nalgebra::SVector;
use thiserror::Error;

use crate::error::{finite, range_error, ParamError};
use crate::interrupt::Interrupt;

mod brent;
mod dense;
pub(crate) mod driver;
pub(crate) mod lanes;
mod start;
pub mod stiff;
pub(crate) mod tableau;

pub use dense::{DenseParts, DenseSolution, DenseStep};
pub use lanes::{Lane, LaneProblem, MAX_LANES};
pub use stiff::{
    solve_radau, solve_radau_with_stats, FiniteDifferences, RadauControl, RadauStats, StiffProblem,
    WithJacobian,
};

pub(crate) use driver::{drive, RunSpec};

/// A first-order system y' = f(t, y) of `N` states.
///
/// Closures `FnMut(f64, &SVector<f64, N>, &mut SVector<f64, N>)` implement it, so a quick
/// problem needs no type of its own.
///
/// The solver also evaluates f at trial points of rejected steps, which the solution may
/// never reach. A right-hand side that cannot be evaluated there (a square root of a negative
/// number, say) should write a non-finite value: the solver then retries with a shorter step
/// and reports [`IntegrateError::NonFinite`] only if that does not help.
pub trait OdeProblem<const N: usize> {
    /// Write f(t, y) into `dy`, overwriting every component.
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>);

    /// Move `y`, the state after an accepted step, back onto an invariant manifold the
    /// problem keeps (a constraint the integration error lets drift). The default does
    /// nothing. The move must be far below the error tolerance: the next step starts from
    /// the projected state but reuses f at the unprojected one (FSAL).
    fn project(&mut self, _t: f64, _y: &mut SVector<f64, N>) {}

    /// The first time after `t` that a step must end on exactly, or infinity: a delay
    /// problem's breaking points, where the solution's derivatives jump (t0 + kτ for a
    /// history that does not continue the solution smoothly).
    fn next_break(&self, _t: f64) -> f64 {
        f64::INFINITY
    }

    /// Whether the problem wants every accepted step's interpolant ([`Self::accepted`]).
    const WANTS_STEPS: bool = false;

    /// The interpolant of an accepted step, before the next step is tried: a delay
    /// problem's history, taken from the dense output.
    fn accepted(&mut self, _step: &DenseStep<N>) {}
}

impl<F, const N: usize> OdeProblem<N> for F
where
    F: FnMut(f64, &SVector<f64, N>, &mut SVector<f64, N>),
{
    #[inline]
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self(t, y, dy);
    }
}

/// Parameters of Hairer's step-size controller; the defaults are those of `dopri5.f`.
///
/// After a step of size h with error norm err, the next is h / fac with
/// fac = clamp(err^(0.2 − 0.75 β) / err_old^β / safety, 1/fac_max, 1/fac_min), where err_old
/// is the norm of the previous accepted step (at least 1e-4). A rejected step is retried with
/// h / min(1/fac_min, err^(0.2 − 0.75 β) / safety), and the step after a rejection may not
/// grow.
///
/// # References
///
/// Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4 (Eq. 4.13) and `dopri5.f`; the PI form
/// after Gustafsson, Lundh & Söderlind (1988), Hairer & Wanner, *Solving ODEs II*, §IV.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepControl {
    /// Safety factor, in (1e-4, 1); default 0.9.
    pub safety: f64,
    /// Smallest ratio h_new/h, in (0, 1]; default 0.2.
    pub fac_min: f64,
    /// Largest ratio h_new/h, at least 1; default 10.
    pub fac_max: f64,
    /// Weight β of the previous error (the PI term), in [0, 0.2]; default 0.04, 0 gives the
    /// classical controller.
    pub beta: f64,
}

impl Default for StepControl {
    fn default() -> Self {
        Self {
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 10.0,
            beta: 0.04,
        }
    }
}

/// Which states [`Solution::t`] and [`Solution::y`] hold.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Output {
    /// The initial state and the state after every accepted step (ending at the terminal
    /// event, if one stops the integration).
    #[default]
    Steps,
    /// The states at these times, strictly increasing within [t0, tf], from the dense output
    /// (`t_eval`). Times after a terminal event are left out.
    Times(Vec<f64>),
    /// Only the final state; the cheapest, for ensembles.
    Final,
}

/// Options of [`solve`]. `Options::default()` gives rtol = 1e-6, atol = 1e-9, an automatic
/// first step, no step limit and at most 100 000 steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// Relative tolerance, finite and > 0.
    pub rtol: f64,
    /// Absolute tolerance for every component, finite and >= 0.
    pub atol: f64,
    /// Absolute tolerance per component; when given it replaces `atol` and must have `N`
    /// finite entries >= 0.
    pub atol_per_component: Option<Vec<f64>>,
    /// First step; `None` lets Hairer's `hinit` choose it. Required when `adaptive` is false.
    pub first_step: Option<f64>,
    /// Largest step, > 0 (may be infinite).
    pub max_step: f64,
    /// Largest number of attempted steps (accepted and rejected), >= 1.
    pub max_steps: usize,
    /// Whether to control the step size. When false the solver takes equal steps: the
    /// largest h <= `first_step` that divides [t0, tf] into a whole number of steps, and
    /// accepts each whatever its error (for order tests).
    pub adaptive: bool,
    /// Parameters of the step-size controller.
    pub control: StepControl,
    /// Which states to return in [`Solution::t`] and [`Solution::y`].
    pub output: Output,
    /// Whether to keep every step's interpolant, returned as [`Solution::dense`].
    pub dense_output: bool,
    /// Checked before every step: once set, the integration stops with
    /// [`IntegrateError::Interrupted`].
    pub interrupt: Interrupt,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            atol_per_component: None,
            first_step: None,
            max_step: f64::INFINITY,
            max_steps: 100_000,
            adaptive: true,
            control: StepControl::default(),
            output: Output::Steps,
            dense_output: false,
            interrupt: Interrupt::default(),
        }
    }
}

impl Options {
    /// The default options with these tolerances.
    pub fn with_tolerances(rtol: f64, atol: f64) -> Self {
        Self {
            rtol,
            atol,
            ..Self::default()
        }
    }

    /// Options for equal steps of at most `h`, with no error control (see
    /// [`Options::adaptive`]). `max_steps` still applies.
    pub fn fixed_step(h: f64) -> Self {
        Self {
            first_step: Some(h),
            adaptive: false,
            ..Self::default()
        }
    }
}

/// Which zero crossings of an event function count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Direction {
    /// g goes from negative to zero or positive (solve_ivp's direction = +1).
    Rising,
    /// g goes from positive to zero or negative (direction = −1).
    Falling,
    /// Either way (direction = 0).
    #[default]
    Either,
}

impl Direction {
    /// The direction of solve_ivp's convention: > 0 rising, < 0 falling, 0 either.
    pub fn from_sign(sign: i32) -> Self {
        match sign {
            s if s > 0 => Self::Rising,
            s if s < 0 => Self::Falling,
            _ => Self::Either,
        }
    }

    /// Whether g going from `g_old` at a step's start to `g_new` at its end is a crossing.
    ///
    /// A root must lie in (t_old, t_new]: a zero at the step's start was the previous step's
    /// (or is the initial state, which never counts).
    pub(crate) fn crosses(self, g_old: f64, g_new: f64) -> bool {
        let rising = g_old < 0.0 && g_new >= 0.0;
        let falling = g_old > 0.0 && g_new <= 0.0;
        match self {
            Self::Rising => rising,
            Self::Falling => falling,
            Self::Either => rising || falling,
        }
    }
}

/// A boxed event function g(t, y).
pub type EventFunction<'a, const N: usize> = Box<dyn FnMut(f64, &SVector<f64, N>) -> f64 + 'a>;

/// An event function g(t, y) whose zeros [`solve`] locates and reports.
///
/// A NaN from g never counts as a crossing.
pub struct Event<'a, const N: usize> {
    /// The function g(t, y).
    pub function: EventFunction<'a, N>,
    /// Which crossings count.
    pub direction: Direction,
    /// `None`: only record the crossings. `Some(k)`, k >= 1: stop the integration at the
    /// k-th crossing.
    pub terminal: Option<usize>,
}

impl<'a, const N: usize> Event<'a, N> {
    /// A non-terminal event counting crossings in either direction.
    pub fn new(function: impl FnMut(f64, &SVector<f64, N>) -> f64 + 'a) -> Self {
        Self {
            function: Box::new(function),
            direction: Direction::Either,
            terminal: None,
        }
    }

    /// The same event, counting only crossings in `direction`.
    pub fn direction(mut self, direction: Direction) -> Self {
        self.direction = direction;
        self
    }

    /// The same event, stopping the integration at its first crossing.
    pub fn terminal(self) -> Self {
        self.terminal_after(1)
    }

    /// The same event, stopping the integration at its `count`-th crossing (count >= 1).
    pub fn terminal_after(mut self, count: usize) -> Self {
        self.terminal = Some(count);
        self
    }
}

impl<const N: usize> fmt::Debug for Event<'_, N> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Event")
            .field("direction", &self.direction)
            .field("terminal", &self.terminal)
            .finish_non_exhaustive()
    }
}

/// One located zero of an event function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Time of the zero.
    pub t: f64,
    /// State at that time, from the dense output.
    pub y: SVector<f64, N>,
}

/// How a successful integration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// It reached tf.
    Success,
    /// A terminal event stopped it.
    TerminalEvent {
        /// Index of the event in the slice passed to [`solve`].
        event: usize,
    },
}

/// Work counters, as `dopri5.f` reports them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Stats {
    /// Right-hand-side evaluations, including the one at t0 and the one of `hinit`.
    pub nfev: usize,
    /// Attempted steps: `n_accepted + n_rejected`.
    pub n_steps: usize,
    /// Accepted steps.
    pub n_accepted: usize,
    /// Rejected steps, by the error test or for non-finite values. (`dopri5.f` does not count
    /// rejections before the first accepted step; this does.)
    pub n_rejected: usize,
}

/// What [`solve`] returns on success.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<const N: usize> {
    /// How the integration ended.
    pub status: Status,
    /// Output times, as chosen by [`Options::output`].
    pub t: Vec<f64>,
    /// States at [`Solution::t`].
    pub y: Vec<SVector<f64, N>>,
    /// Time at which the integration ended: tf, or the terminal event's time.
    pub t_final: f64,
    /// State at `t_final`.
    pub y_final: SVector<f64, N>,
    /// The located zeros, one list per event in the order given.
    pub events: Vec<Vec<EventHit<N>>>,
    /// Work counters.
    pub stats: Stats,
    /// The step the controller proposes next, for continuing the integration.
    pub h_next: f64,
    /// The continuous solution, if [`Options::dense_output`] asked for it.
    pub dense: Option<DenseSolution<N>>,
}

/// Why [`solve`] failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum IntegrateError {
    /// An input is out of range; nothing was integrated.
    #[error("invalid integrator input: {0}")]
    InvalidInput(#[from] ParamError),
    /// The step size fell below the resolution of t (0.1 |h| <= |t| · 2.3e-16): the solution
    /// is probably singular near t, or the problem too stiff for an explicit method.
    #[error(
        "step size underflow at t = {t:e}: h = {h:e} is below the resolution of t; the \
         solution may be singular there"
    )]
    StepSizeUnderflow {
        /// Time reached.
        t: f64,
        /// The step size that was too small.
        h: f64,
    },
    /// [`Options::max_steps`] steps were not enough: the problem may be stiff, or the
    /// tolerances too tight for the span.
    #[error(
        "maximum number of steps reached at t = {t:e} after {steps} steps; the problem may be \
         stiff, or the tolerances too tight"
    )]
    MaxStepsReached {
        /// Time reached.
        t: f64,
        /// Steps attempted.
        steps: usize,
    },
    /// The state or its derivative became NaN or infinite, and shorter steps did not help.
    #[error("the state or its derivative is not finite at t = {t:e}")]
    NonFinite {
        /// Time reached (the start of the step that failed).
        t: f64,
    },
    /// [`Options::interrupt`] was set.
    #[error("interrupted at t = {t:e}")]
    Interrupted {
        /// Time reached.
        t: f64,
    },
}

/// Integrate y' = f(t, y), y(t0) = y0 over `t_span` = (t0, tf), t0 < tf, with DOPRI5.
///
/// `events` lists the event functions to locate (pass `&mut []` for none). See the module
/// documentation for the method.
///
/// # Examples
///
/// The oscillator x'' = −x from x = 1, stopped where x first falls through zero (t = π/2):
///
/// ```
/// use nalgebra::SVector;
/// use parastab_core::integrate::{solve, Direction, Event, Options, Status};
///
/// type V = SVector<f64, 2>;
/// let mut oscillator = |_t: f64, y: &V, dy: &mut V| {
///     dy[0] = y[1];
///     dy[1] = -y[0];
/// };
/// let options = Options::with_tolerances(1e-10, 1e-12);
/// let mut events = [Event::new(|_t, y: &V| y[0])
///     .direction(Direction::Falling)
///     .terminal()];
/// let sol = solve(&mut oscillator, (0.0, 10.0), V::new(1.0, 0.0), &options, &mut events)?;
/// assert_eq!(sol.status, Status::TerminalEvent { event: 0 });
/// assert!((sol.t_final - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
/// # Ok::<(), parastab_core::integrate::IntegrateError>(())
/// ```
///
/// # Errors
///
/// [`IntegrateError::InvalidInput`] for an input out of range, otherwise the reason the
/// integration could not reach tf. Nothing panics on bad input.
///
/// # References
///
/// Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.4–II.6; Dormand & Prince (1980).
pub fn solve<P, const N: usize>(
    problem: &mut P,
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    events: &mut [Event<'_, N>],
) -> Result<Solution<N>, IntegrateError>
where
    P: OdeProblem<N>,
{
    solve_with_observer(problem, t_span, y0, options, events, |_: &mut P, _, _| {})
}

/// [`solve`], calling `observer(problem, t, y)` at t0, after every accepted step, and at the
/// terminal event if one stops the integration.
///
/// The observer sees the problem too, so it can compute extra outputs (forces, constraint
/// residuals) or running statistics at each step without storing the trajectory.
///
/// # Errors
///
/// As [`solve`].
pub fn solve_with_observer<P, O, const N: usize>(
    problem: &mut P,
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    events: &mut [Event<'_, N>],
    observer: O,
) -> Result<Solution<N>, IntegrateError>
where
    P: OdeProblem<N>,
    O: FnMut(&mut P, f64, &SVector<f64, N>),
{
    solve_with_stats(problem, t_span, y0, options, events, observer).0
}

/// [`solve_with_observer`], with the work counters also when the integration fails.
pub fn solve_with_stats<P, O, const N: usize>(
    problem: &mut P,
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    events: &mut [Event<'_, N>],
    mut observer: O,
) -> (Result<Solution<N>, IntegrateError>, Stats)
where
    P: OdeProblem<N>,
    O: FnMut(&mut P, f64, &SVector<f64, N>),
{
    let mut spec = Some(RunSpec {
        tag: (),
        t_span,
        y0,
        events,
    });
    let mut outcome = None;
    drive::<f64, _, (), _, N>(
        &mut lanes::Plain(problem),
        options,
        |_, _| spec.take(),
        |p, _, _, t, y, _| observer(p.0, t, y),
        |_, _, result, stats| outcome = Some((result, stats)),
    );
    outcome.expect("the run is reported")
}

/// Check output times: finite, strictly increasing, within [t0, tf].
pub(crate) fn validate_times(times: &[f64], t0: f64, tf: f64) -> Result<(), ParamError> {
    let mut previous = f64::NEG_INFINITY;
    for (i, &te) in times.iter().enumerate() {
        let name = || format!("t_eval[{i}]");
        if !te.is_finite() {
            return Err(ParamError::NotFinite {
                name: name(),
                value: te,
            });
        }
        let range = if te < t0 || te > tf {
            format!("within t_span = [{t0:?}, {tf:?}]")
        } else if te <= previous {
            format!(
                "> t_eval[{}] = {previous:?}; times must increase strictly",
                i - 1
            )
        } else {
            previous = te;
            continue;
        };
        return Err(ParamError::OutOfRange {
            name: name(),
            value: te,
            range,
        });
    }
    Ok(())
}

/// Check the options that every run of a [`drive`] shares, once; return the per-component
/// absolute tolerance.
pub(crate) fn validate_options<const N: usize>(
    options: &Options,
) -> Result<SVector<f64, N>, ParamError> {
    if N == 0 {
        return Err(ParamError::Inconsistent(
            "the system has no states; y0 must have at least one".to_owned(),
        ));
    }
    if finite("rtol", options.rtol)? <= 0.0 {
        return Err(range_error("rtol", options.rtol, "> 0"));
    }
    let atol = match &options.atol_per_component {
        None => {
            if finite("atol", options.atol)? < 0.0 {
                return Err(range_error("atol", options.atol, ">= 0"));
            }
            SVector::<f64, N>::repeat(options.atol)
        }
        Some(v) => {
            if v.len() != N {
                return Err(ParamError::Inconsistent(format!(
                    "atol_per_component has {} entries; the system has {N} states",
                    v.len()
                )));
            }
            for (i, &a) in v.iter().enumerate() {
                let name = format!("atol_per_component[{i}]");
                if finite(&name, a)? < 0.0 {
                    return Err(range_error(&name, a, ">= 0"));
                }
            }
            SVector::<f64, N>::from_fn(|i, _| v[i])
        }
    };
    if let Some(h) = options.first_step {
        if finite("first_step", h)? <= 0.0 {
            return Err(range_error("first_step", h, "> 0"));
        }
    } else if !options.adaptive {
        return Err(ParamError::Inconsistent(
            "fixed steps (adaptive = false) need first_step".to_owned(),
        ));
    }
    if options.max_step.is_nan() || options.max_step <= 0.0 {
        return Err(range_error("max_step", options.max_step, "> 0"));
    }
    if options.max_steps == 0 {
        return Err(range_error("max_steps", 0.0, ">= 1"));
    }
    let c = &options.control;
    if finite("control.safety", c.safety)? <= 1e-4 || c.safety >= 1.0 {
        return Err(range_error("control.safety", c.safety, "in (1e-4, 1)"));
    }
    if finite("control.fac_min", c.fac_min)? <= 0.0 || c.fac_min > 1.0 {
        return Err(range_error("control.fac_min", c.fac_min, "in (0, 1]"));
    }
    if finite("control.fac_max", c.fac_max)? < 1.0 {
        return Err(range_error("control.fac_max", c.fac_max, ">= 1"));
    }
    if finite("control.beta", c.beta)? < 0.0 || c.beta > 0.2 {
        return Err(range_error("control.beta", c.beta, "in [0, 0.2]"));
    }
    Ok(atol)
}

/// Check what is a run's own: its span, its initial state, its events, and the output
/// times against its span.
pub(crate) fn validate_run<const N: usize>(
    (t0, tf): (f64, f64),
    y0: &SVector<f64, N>,
    options: &Options,
    events: &[Event<'_, N>],
) -> Result<(), ParamError> {
    finite("t_span[0]", t0)?;
    finite("t_span[1]", tf)?;
    if tf <= t0 {
        return Err(range_error(
            "t_span[1]",
            tf,
            &format!("> t_span[0] = {t0:?}"),
        ));
    }
    for (i, &v) in y0.iter().enumerate() {
        finite(&format!("y0[{i}]"), v)?;
    }
    if let Output::Times(times) = &options.output {
        validate_times(times, t0, tf)?;
    }
    for (i, event) in events.iter().enumerate() {
        if event.terminal == Some(0) {
            return Err(range_error(
                &format!("events[{i}].terminal"),
                0.0,
                ">= 1 (None for a non-terminal event)",
            ));
        }
    }
    Ok(())
}

/// A run's outputs at its start `t0`: the start itself for [`Output::Steps`], room for the
/// times for [`Output::Times`], and every output time at or before `t0` taken at `y0`
/// (an event or step loop then starts from the next one, whose index it returns too).
pub(crate) fn start_output<const N: usize>(
    output: &Output,
    t_eval: &[f64],
    t0: f64,
    y0: &SVector<f64, N>,
) -> (Vec<f64>, Vec<SVector<f64, N>>, usize) {
    let (mut out_t, mut out_y) = (Vec::new(), Vec::new());
    match output {
        Output::Steps => {
            out_t.push(t0);
            out_y.push(*y0);
        }
        Output::Times(_) => {
            out_t.reserve_exact(t_eval.len());
            out_y.reserve_exact(t_eval.len());
        }
        Output::Final => {}
    }
    let mut next_eval = 0;
    while next_eval < t_eval.len() && t_eval[next_eval] <= t0 {
        out_t.push(t0);
        out_y.push(*y0);
        next_eval += 1;
    }
    (out_t, out_y, next_eval)
}

#[cfg(test)]
mod tests {
    use super::brent::brent;
    use super::start::initial_step;
    use super::tableau::*;
    use super::*;

    fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
        f64::finite(&v.data.0[0], &v.data.0[0])[0]
    }

    /// y'(t) = −y(t − τ), y = 1 for t ≤ 0: the method of steps through the hooks, its
    /// history the dense output and its breaking points kτ stepped onto.
    struct Retarded {
        tau: f64,
        steps: Vec<DenseStep<1>>,
        breaks_seen: Vec<f64>,
    }

    impl Retarded {
        fn past(&self, s: f64) -> f64 {
            if s <= 0.0 {
                return 1.0;
            }
            let i = self.steps.partition_point(|st| st.t_span().0 < s).max(1) - 1;
            self.steps[i].eval(s)[0]
        }
    }

    impl OdeProblem<1> for Retarded {
        fn rhs(&mut self, t: f64, _y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>) {
            dy[0] = -self.past(t - self.tau);
        }
        fn next_break(&self, t: f64) -> f64 {
            let k = (t / self.tau + 1e-9).floor() + 1.0;
            if k <= 6.0 {
                k * self.tau
            } else {
                f64::INFINITY
            }
        }
        const WANTS_STEPS: bool = true;
        fn accepted(&mut self, step: &DenseStep<1>) {
            let (_, end) = step.t_span();
            if ((end / self.tau).round() * self.tau - end).abs() < 1e-12 {
                self.breaks_seen.push(end);
            }
            self.steps.push(*step);
        }
    }

    /// The exact solution: Σ_{j=0}^{⌊t/τ⌋+1} (−1)^j (t − (j − 1)τ)^j / j!.
    fn retarded_exact(tau: f64, t: f64) -> f64 {
        let mut sum = 0.0;
        let mut factorial = 1.0;
        for j in 0..=((t / tau).floor() as usize + 1) {
            if j > 0 {
                factorial *= j as f64;
            }
            let x = t - (j as f64 - 1.0) * tau;
            if x > 0.0 || j == 0 {
                sum += (-1.0f64).powi(j as i32) * x.powi(j as i32) / factorial;
            }
        }
        sum
    }

    #[test]
    fn a_delay_by_the_method_of_steps_matches_its_exact_solution() {
        // τ = 1: every step shorter than the delay; τ = 0.3: past the breaking points
        // the steps outgrow it and read the last interpolant extrapolated.
        for tau in [1.0, 0.3] {
            let mut p = Retarded {
                tau,
                steps: Vec::new(),
                breaks_seen: Vec::new(),
            };
            let options = Options {
                rtol: 1e-10,
                atol: 1e-12,
                output: Output::Times(vec![0.5, 1.5, 2.5, 4.0]),
                ..Options::default()
            };
            let sol = solve(&mut p, (0.0, 4.0), SVector::from([1.0]), &options, &mut []).unwrap();
            for (t, y) in sol.t.iter().zip(&sol.y) {
                let exact = retarded_exact(tau, *t);
                // The tolerance's 1e-10, a few times over for the extrapolated history.
                assert!(
                    (y[0] - exact).abs() < 1e-8,
                    "tau {tau}: t {t}: {} vs {exact}",
                    y[0]
                );
            }
            let expected: Vec<f64> = (1..=6)
                .map(|k| k as f64 * tau)
                .filter(|&b| b <= 4.0)
                .collect();
            assert_eq!(
                p.breaks_seen.len(),
                expected.len(),
                "tau {tau}: {:?}",
                p.breaks_seen
            );
            for (seen, b) in p.breaks_seen.iter().zip(&expected) {
                assert!((seen - b).abs() < 1e-12);
            }
        }
    }

    /// The tableau's consistency: row sums equal the nodes, the weights sum to 1, the error
    /// weights to 0. Rounding of the rational constants bounds the residual at a few ulps.
    #[test]
    fn tableau_is_consistent() {
        let rows = [
            (C2, A21),
            (C3, A31 + A32),
            (C4, A41 + A42 + A43),
            (C5, A51 + A52 + A53 + A54),
            (1.0, A61 + A62 + A63 + A64 + A65),
            (1.0, A71 + A73 + A74 + A75 + A76),
        ];
        for (c, sum) in rows {
            assert!((c - sum).abs() < 1e-14, "{c} vs {sum}");
        }
        assert!((E1 + E3 + E4 + E5 + E6 + E7).abs() < 1e-16);
        // The dense weights integrate the constant: Σ dᵢ = 0, so c4 vanishes for y' = const.
        assert!((D1 + D3 + D4 + D5 + D6 + D7).abs() < 1e-14);
    }

    /// Brent's method finds cos's zero at π/2 to a few ulps (the bound of its stopping
    /// test), in few evaluations.
    #[test]
    fn brent_locates_a_root_to_ulps() {
        let mut calls = 0;
        let root = brent(
            |x: f64| {
                calls += 1;
                x.cos()
            },
            1.0,
            1f64.cos(),
            2.0,
            2f64.cos(),
        );
        assert!((root - std::f64::consts::FRAC_PI_2).abs() < 8.0 * f64::EPSILON);
        assert!(calls < 15, "{calls} evaluations");
        // A root at an end, and a very flat function, still terminate.
        let at_end = brent(|x| x - 2.0, 1.0, -1.0, 2.0, 0.0);
        assert!((at_end - 2.0).abs() < 1e-15);
        let flat = brent(
            |x: f64| (x - 1.5).powi(9),
            1.0,
            -(0.5f64.powi(9)),
            2.0,
            0.5f64.powi(9),
        );
        assert!((flat - 1.5).abs() < 1e-1);
    }

    #[test]
    fn all_finite_sees_every_kind_of_non_finite() {
        let ok = SVector::<f64, 3>::new(-1.0, 0.0, f64::MAX);
        assert!(all_finite(&ok));
        assert!(all_finite(&SVector::<f64, 2>::new(
            -0.0,
            -f64::MIN_POSITIVE
        )));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -f64::NAN] {
            let mut v = ok;
            v[1] = bad;
            assert!(!all_finite(&v), "{bad}");
        }
    }

    #[test]
    fn direction_counts_half_open_crossings() {
        assert!(Direction::Rising.crosses(-1.0, 0.0));
        assert!(Direction::Rising.crosses(-1.0, 1.0));
        assert!(!Direction::Rising.crosses(0.0, 1.0));
        assert!(!Direction::Rising.crosses(1.0, -1.0));
        assert!(Direction::Falling.crosses(1.0, -1.0));
        assert!(!Direction::Falling.crosses(-1.0, 1.0));
        assert!(Direction::Either.crosses(1.0, -1.0));
        assert!(Direction::Either.crosses(-1.0, 1.0));
        assert!(!Direction::Either.crosses(f64::NAN, 1.0));
        assert_eq!(Direction::from_sign(-3), Direction::Falling);
        assert_eq!(Direction::from_sign(0), Direction::Either);
        assert_eq!(Direction::from_sign(2), Direction::Rising);
    }

    /// `hinit` on y' = −y from y = 1 with rtol = atol = 1e-6: ‖f0‖ = ‖y0‖, so h0 = 0.01; the
    /// Euler step gives ‖y''‖ ≈ ‖y0‖ ≈ 5e5, so h = (0.01 / 5e5)^(1/5) ≈ 0.0289, hand-computed.
    #[test]
    fn initial_step_matches_hairer() {
        let p = |_t: f64, y: &SVector<f64, 1>| -y;
        let y = SVector::<f64, 1>::new(1.0);
        let f0 = SVector::<f64, 1>::new(-1.0);
        let atol = SVector::<f64, 1>::new(1e-6);
        let h = initial_step(p, 0.0, &y, &f0, f64::INFINITY, 1e-6, &atol);
        let der = 1.0 / 2e-6;
        let expected = (0.01f64 / der).powf(0.2);
        assert!((h - expected).abs() < 1e-12 * expected, "{h} vs {expected}");
    }
}
