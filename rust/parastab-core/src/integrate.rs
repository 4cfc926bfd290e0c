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

use crate::error::ParamError;
use crate::interrupt::Interrupt;

// The Dormand–Prince 5(4) tableau (Hairer I, Table II.5.2), named as in `dopri5.f`: nodes
// cᵢ, stage weights aᵢⱼ (the 7th row is also the 5th-order solution, which makes the method
// FSAL), error weights eᵢ = bᵢ − b̂ᵢ, and Shampine's dense-output weights dᵢ.
pub(crate) const C2: f64 = 0.2;
pub(crate) const C3: f64 = 0.3;
pub(crate) const C4: f64 = 0.8;
pub(crate) const C5: f64 = 8.0 / 9.0;
pub(crate) const A21: f64 = 0.2;
pub(crate) const A31: f64 = 3.0 / 40.0;
pub(crate) const A32: f64 = 9.0 / 40.0;
pub(crate) const A41: f64 = 44.0 / 45.0;
pub(crate) const A42: f64 = -56.0 / 15.0;
pub(crate) const A43: f64 = 32.0 / 9.0;
pub(crate) const A51: f64 = 19372.0 / 6561.0;
pub(crate) const A52: f64 = -25360.0 / 2187.0;
pub(crate) const A53: f64 = 64448.0 / 6561.0;
pub(crate) const A54: f64 = -212.0 / 729.0;
pub(crate) const A61: f64 = 9017.0 / 3168.0;
pub(crate) const A62: f64 = -355.0 / 33.0;
pub(crate) const A63: f64 = 46732.0 / 5247.0;
pub(crate) const A64: f64 = 49.0 / 176.0;
pub(crate) const A65: f64 = -5103.0 / 18656.0;
pub(crate) const A71: f64 = 35.0 / 384.0;
pub(crate) const A73: f64 = 500.0 / 1113.0;
pub(crate) const A74: f64 = 125.0 / 192.0;
pub(crate) const A75: f64 = -2187.0 / 6784.0;
pub(crate) const A76: f64 = 11.0 / 84.0;
pub(crate) const E1: f64 = 71.0 / 57600.0;
pub(crate) const E3: f64 = -71.0 / 16695.0;
pub(crate) const E4: f64 = 71.0 / 1920.0;
pub(crate) const E5: f64 = -17253.0 / 339200.0;
pub(crate) const E6: f64 = 22.0 / 525.0;
pub(crate) const E7: f64 = -1.0 / 40.0;
pub(crate) const D1: f64 = -12715105075.0 / 11282082432.0;
pub(crate) const D3: f64 = 87487479700.0 / 32700410799.0;
pub(crate) const D4: f64 = -10690763975.0 / 1880347072.0;
pub(crate) const D5: f64 = 701980252875.0 / 199316789632.0;
pub(crate) const D6: f64 = -1453857185.0 / 822651844.0;
pub(crate) const D7: f64 = 69997945.0 / 29380423.0;

/// Unit roundoff of `dopri5.f` (`UROUND`), used only by the step-size underflow test.
pub(crate) const UROUND: f64 = 2.3e-16;

/// Order of the propagated solution, for `hinit`.
pub(crate) const ORDER: i32 = 5;

/// Consecutive trial steps with non-finite values tolerated, each 1/fac_min shorter, before
/// the solver blames the problem rather than the step: 0.2³⁰ ≈ 1e-21.
pub(crate) const MAX_NONFINITE_RETRIES: u32 = 30;

/// Brent iterations allowed; it needs about 10 for a smooth root to a few ulps.
const MAX_ROOT_ITERATIONS: usize = 200;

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

/// One step's continuous extension: Shampine's quartic in the form of `contd5`.
///
/// With s = (t − t_old)/h and s1 = 1 − s,
/// y(t) ≈ c0 + s (c1 + s1 (c2 + s (c3 + s1 c4))), where c0 = y_old, c1 = y_new − y_old,
/// c2 = h f_old − c1, c3 = c1 − h f_new − c2 and c4 = h Σ dᵢ kᵢ (Hairer I, §II.6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DenseStep<const N: usize> {
    t_old: f64,
    h: f64,
    c: [SVector<f64, N>; 5],
}

impl<const N: usize> DenseStep<N> {
    pub(crate) fn new(
        t_old: f64,
        h: f64,
        y_old: &SVector<f64, N>,
        k1: &SVector<f64, N>,
        s: &Stages<N>,
    ) -> Self {
        let (y_old, y_new, k1) = (array(y_old), array(&s.y_new), array(k1));
        let (k3, k4, k5, k6, k7) = (
            array(&s.k3),
            array(&s.k4),
            array(&s.k5),
            array(&s.k6),
            array(&s.k7),
        );
        let mut c = [SVector::<f64, N>::zeros(); 5];
        let [c0, c1, c2, c3, c4] = &mut c;
        let (c0, c1, c2, c3, c4) = (
            array_mut(c0),
            array_mut(c1),
            array_mut(c2),
            array_mut(c3),
            array_mut(c4),
        );
        for i in 0..N {
            let ydiff = y_new[i] - y_old[i];
            let bspl = h * k1[i] - ydiff;
            c0[i] = y_old[i];
            c1[i] = ydiff;
            c2[i] = bspl;
            c3[i] = -h * k7[i] + ydiff - bspl;
            c4[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
        Self { t_old, h, c }
    }

    #[inline]
    pub(crate) fn eval(&self, t: f64) -> SVector<f64, N> {
        let s = (t - self.t_old) / self.h;
        let s1 = 1.0 - s;
        let [c0, c1, c2, c3, c4] = self.c.each_ref().map(array);
        let mut y = SVector::<f64, N>::zeros();
        for (i, yi) in array_mut(&mut y).iter_mut().enumerate() {
            *yi = c0[i] + s * (c1[i] + s1 * (c2[i] + s * (c3[i] + s1 * c4[i])));
        }
        y
    }
}

/// The continuous solution over [t0, t_end]: every accepted step's interpolant.
///
/// It is 4th-order accurate between step nodes and reproduces the nodes themselves.
///
/// # References
///
/// Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6; Shampine (1986).
#[derive(Debug, Clone, PartialEq)]
pub struct DenseSolution<const N: usize> {
    steps: Vec<DenseStep<N>>,
    t_start: f64,
    t_end: f64,
}

impl<const N: usize> DenseSolution<N> {
    /// The state at `t`, or `None` if `t` is outside [t0, t_end] (or NaN).
    pub fn eval(&self, t: f64) -> Option<SVector<f64, N>> {
        if t.is_nan() || t < self.t_start || t > self.t_end {
            return None;
        }
        // The last step that starts at or before t; a node belongs to the step it starts,
        // where s = 0 reproduces it exactly.
        let i = self
            .steps
            .partition_point(|s| s.t_old <= t)
            .checked_sub(1)?;
        Some(self.steps[i].eval(t))
    }

    /// The interval [t0, t_end] it covers; t_end is the terminal event's time if one stopped
    /// the integration.
    pub fn t_span(&self) -> (f64, f64) {
        (self.t_start, self.t_end)
    }

    /// The number of steps it holds.
    pub fn len(&self) -> usize {
        self.steps.len()
    }

    /// Whether it holds no step.
    pub fn is_empty(&self) -> bool {
        self.steps.is_empty()
    }

    /// The step nodes: t0, then the end of every step (the last clipped to t_end).
    pub fn nodes(&self) -> impl Iterator<Item = f64> + '_ {
        std::iter::once(self.t_start)
            .chain(self.steps.iter().map(|s| (s.t_old + s.h).min(self.t_end)))
    }

    /// Everything it holds, as plain numbers to store: (t0, t_end) and per step its start,
    /// its length and the five coefficient vectors of its quartic.
    pub fn to_parts(&self) -> DenseParts<N> {
        DenseParts {
            t_span: (self.t_start, self.t_end),
            steps: self.steps.iter().map(|s| (s.t_old, s.h, s.c)).collect(),
        }
    }

    /// The solution [`DenseSolution::to_parts`] took apart, bit for bit.
    ///
    /// # Errors
    ///
    /// [`ParamError`] unless every number is finite, t0 ≤ t_end, every step is longer than
    /// zero and the steps start in increasing order from t0.
    pub fn from_parts(parts: DenseParts<N>) -> Result<Self, ParamError> {
        let (t_start, t_end) = parts.t_span;
        let bad = |name: &str, value: f64, range: &str| {
            Err(ParamError::OutOfRange {
                name: name.to_owned(),
                value,
                range: range.to_owned(),
            })
        };
        if !(t_start.is_finite() && t_end.is_finite() && t_start <= t_end) {
            return bad("t_end", t_end, "finite and >= t0");
        }
        let mut previous = f64::NEG_INFINITY;
        for (i, (t_old, h, c)) in parts.steps.iter().enumerate() {
            if !(t_old.is_finite() && *t_old > previous && *t_old >= t_start) {
                return bad(
                    &format!("steps[{i}].t_old"),
                    *t_old,
                    "finite and increasing",
                );
            }
            if !(h.is_finite() && *h > 0.0) {
                return bad(&format!("steps[{i}].h"), *h, "finite and > 0");
            }
            if let Some(x) = c.iter().flat_map(|v| v.iter()).find(|x| !x.is_finite()) {
                return bad(&format!("steps[{i}].c"), *x, "finite");
            }
            previous = *t_old;
        }
        Ok(Self {
            steps: parts
                .steps
                .into_iter()
                .map(|(t_old, h, c)| DenseStep { t_old, h, c })
                .collect(),
            t_start,
            t_end,
        })
    }
}

/// A [`DenseSolution`] as plain numbers, from [`DenseSolution::to_parts`].
#[derive(Debug, Clone, PartialEq)]
pub struct DenseParts<const N: usize> {
    /// (t0, t_end).
    pub t_span: (f64, f64),
    /// Per step: its start, its length and its quartic's coefficients c0..c4.
    pub steps: Vec<(f64, f64, [SVector<f64, N>; 5])>,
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
    mut observer: O,
) -> Result<Solution<N>, IntegrateError>
where
    P: OdeProblem<N>,
    O: FnMut(&mut P, f64, &SVector<f64, N>),
{
    let atol = validate(t_span, &y0, options, events)?;
    let (t0, tf) = t_span;
    let rtol = options.rtol;
    let StepControl {
        safety,
        fac_min,
        fac_max,
        beta,
    } = options.control;
    let expo1 = 0.2 - beta * 0.75;
    let hmax = options.max_step.min(tf - t0);
    let t_eval: &[f64] = match &options.output {
        Output::Times(times) => times,
        _ => &[],
    };

    let mut stats = Stats::default();
    let mut t = t0;
    let mut y = y0;
    let mut k1 = SVector::<f64, N>::zeros();
    problem.rhs(t, &y, &mut k1);
    stats.nfev += 1;
    if !all_finite(&k1) {
        return Err(IntegrateError::NonFinite { t });
    }

    // Equal steps: node i is t0 + i·h, the last exactly tf.
    let fixed = (!options.adaptive).then(|| {
        let span = tf - t0;
        let ratio = span / options.first_step.unwrap_or(span);
        let n = if (ratio - ratio.round()).abs() <= 1e-9 * ratio {
            ratio.round()
        } else {
            ratio.ceil()
        }
        .max(1.0);
        (span / n, n)
    });
    let mut h = match (fixed, options.first_step) {
        (Some((h, _)), _) => h,
        (None, Some(h)) => h.min(hmax),
        (None, None) => {
            stats.nfev += 1;
            initial_step(problem, t, &y, &k1, hmax, rtol, &atol)
        }
    };

    // Outputs.
    let mut out_t = Vec::new();
    let mut out_y = Vec::new();
    match options.output {
        Output::Steps => {
            out_t.push(t0);
            out_y.push(y0);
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
        out_y.push(y0);
        next_eval += 1;
    }
    let mut dense_steps = Vec::new();
    observer(problem, t, &y);

    // Events.
    let mut g_old: Vec<f64> = events.iter_mut().map(|e| (e.function)(t0, &y0)).collect();
    let mut counts = vec![0usize; events.len()];
    let mut hits: Vec<Vec<EventHit<N>>> = vec![Vec::new(); events.len()];
    let mut found: Vec<(f64, usize)> = Vec::with_capacity(events.len());

    let mut stages = Stages::<N>::default();
    let mut facold: f64 = 1e-4;
    let mut reject = false;
    let mut nonfinite_streak = 0u32;

    // The failure to report when the integration cannot go on: blame non-finite values if
    // they caused the last rejection.
    let fail = |t: f64, nonfinite: bool, other: IntegrateError| {
        if nonfinite {
            IntegrateError::NonFinite { t }
        } else {
            other
        }
    };

    loop {
        if options.interrupt.is_set() {
            return Err(IntegrateError::Interrupted { t });
        }
        if stats.n_steps >= options.max_steps {
            return Err(fail(
                t,
                nonfinite_streak > 0,
                IntegrateError::MaxStepsReached {
                    t,
                    steps: stats.n_steps,
                },
            ));
        }
        let mut last = false;
        let t_new = if let Some((h_fixed, n)) = fixed {
            let i = stats.n_accepted as f64 + 1.0;
            if i >= n {
                last = true;
                h = tf - t;
                tf
            } else {
                let t_next = t0 + i * h_fixed;
                h = t_next - t;
                t_next
            }
        } else {
            if h.is_nan() || 0.1 * h.abs() <= t.abs() * UROUND {
                return Err(fail(
                    t,
                    nonfinite_streak > 0,
                    IntegrateError::StepSizeUnderflow { t, h },
                ));
            }
            // Stretch the step to tf rather than leave a sliver (dopri5.f's 1.01).
            if t + 1.01 * h - tf > 0.0 {
                h = tf - t;
                last = true;
                tf
            } else {
                t + h
            }
        };

        stats.n_steps += 1;
        stages.attempt(problem, t, h, &y, &k1);
        stats.nfev += 6;

        if !(all_finite(&stages.y_new) && all_finite(&stages.k7)) {
            stats.n_rejected += 1;
            nonfinite_streak += 1;
            if fixed.is_some() || nonfinite_streak > MAX_NONFINITE_RETRIES {
                return Err(IntegrateError::NonFinite { t });
            }
            h *= fac_min;
            reject = true;
            continue;
        }
        nonfinite_streak = 0;

        let mut h_new = h;
        if fixed.is_none() {
            let err = stages.error_norm(h, &y, &k1, rtol, &atol);
            let fac11 = err.powf(expo1);
            if err <= 1.0 {
                // Lund stabilisation: the previous error damps the change.
                let fac = (fac11 / facold.powf(beta) / safety).clamp(1.0 / fac_max, 1.0 / fac_min);
                h_new = h / fac;
                facold = err.max(1e-4);
            } else {
                h /= (1.0 / fac_min).min(fac11 / safety);
                reject = true;
                stats.n_rejected += 1;
                continue;
            }
        }

        // The step is accepted.
        stats.n_accepted += 1;
        let t_old = t;
        let need_dense =
            options.dense_output || t_eval.get(next_eval).is_some_and(|&te| te <= t_new);
        let mut dense = need_dense.then(|| DenseStep::new(t_old, h, &y, &k1, &stages));

        // Locate the zeros of the event functions in (t_old, t_new].
        found.clear();
        for (i, event) in events.iter_mut().enumerate() {
            let g_new = (event.function)(t_new, &stages.y_new);
            if event.direction.crosses(g_old[i], g_new) {
                let step = dense.get_or_insert_with(|| DenseStep::new(t_old, h, &y, &k1, &stages));
                let t_root = if g_new == 0.0 {
                    t_new
                } else {
                    let g = &mut event.function;
                    brent(|s| g(s, &step.eval(s)), t_old, g_old[i], t_new, g_new)
                };
                found.push((t_root, i));
            }
            g_old[i] = g_new;
        }
        let mut terminal = None;
        if !found.is_empty() {
            found.sort_by(|a, b| a.0.total_cmp(&b.0));
            let step = dense.as_ref();
            for &(t_root, i) in &found {
                let y_root = match step {
                    Some(step) if t_root < t_new => step.eval(t_root),
                    _ => stages.y_new,
                };
                hits[i].push(EventHit {
                    t: t_root,
                    y: y_root,
                });
                counts[i] += 1;
                if events[i].terminal.is_some_and(|k| counts[i] >= k) {
                    terminal = Some((i, t_root, y_root));
                    break;
                }
            }
        }

        let (t_end, mut y_end) = match terminal {
            Some((_, t_root, y_root)) => (t_root, y_root),
            None => (t_new, stages.y_new),
        };
        problem.project(t_end, &mut y_end);
        while next_eval < t_eval.len() && t_eval[next_eval] <= t_end {
            let te = t_eval[next_eval];
            let ye = match &dense {
                Some(step) if te < t_new => {
                    let mut ye = step.eval(te);
                    problem.project(te, &mut ye);
                    ye
                }
                _ => y_end,
            };
            out_t.push(te);
            out_y.push(ye);
            next_eval += 1;
        }
        if matches!(options.output, Output::Steps) {
            out_t.push(t_end);
            out_y.push(y_end);
        }
        if options.dense_output {
            if let Some(step) = dense {
                dense_steps.push(step);
            }
        }

        // FSAL: the last stage is f at the new node.
        t = t_end;
        y = y_end;
        k1 = stages.k7;
        observer(problem, t, &y);

        if terminal.is_some() || last {
            if matches!(options.output, Output::Final) {
                out_t.push(t);
                out_y.push(y);
            }
            return Ok(Solution {
                status: match terminal {
                    Some((event, _, _)) => Status::TerminalEvent { event },
                    None => Status::Success,
                },
                t: out_t,
                y: out_y,
                t_final: t,
                y_final: y,
                events: hits,
                stats,
                h_next: h_new,
                dense: options.dense_output.then_some(DenseSolution {
                    steps: dense_steps,
                    t_start: t0,
                    t_end: t,
                }),
            });
        }

        if fixed.is_none() {
            h_new = h_new.min(hmax);
            if reject {
                h_new = h_new.min(h);
            }
            reject = false;
            h = h_new;
        }
    }
}

/// The stages of one trial step, kept between steps so that nothing is allocated.
///
/// k1 = f(t, y) is the caller's (FSAL); k2..k7 are the other stages, k7 = f(t + h, y_new).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stages<const N: usize> {
    pub(crate) k2: SVector<f64, N>,
    pub(crate) k3: SVector<f64, N>,
    pub(crate) k4: SVector<f64, N>,
    pub(crate) k5: SVector<f64, N>,
    pub(crate) k6: SVector<f64, N>,
    pub(crate) k7: SVector<f64, N>,
    pub(crate) y_new: SVector<f64, N>,
}

impl<const N: usize> Default for Stages<N> {
    fn default() -> Self {
        let z = SVector::<f64, N>::zeros();
        Self {
            k2: z,
            k3: z,
            k4: z,
            k5: z,
            k6: z,
            k7: z,
            y_new: z,
        }
    }
}

impl<const N: usize> Stages<N> {
    /// Evaluate the six new stages of a step of size `h` from (t, y) with k1 = f(t, y).
    ///
    /// The sums run in the order of `dopri5.f`, so the results (and the step counts) match
    /// the Fortran code bit for bit.
    #[inline]
    fn attempt<P: OdeProblem<N>>(
        &mut self,
        problem: &mut P,
        t: f64,
        h: f64,
        y: &SVector<f64, N>,
        k1: &SVector<f64, N>,
    ) {
        let stage = combine(y, h, [A21], [k1]);
        problem.rhs(t + C2 * h, &stage, &mut self.k2);
        let stage = combine(y, h, [A31, A32], [k1, &self.k2]);
        problem.rhs(t + C3 * h, &stage, &mut self.k3);
        let stage = combine(y, h, [A41, A42, A43], [k1, &self.k2, &self.k3]);
        problem.rhs(t + C4 * h, &stage, &mut self.k4);
        let stage = combine(
            y,
            h,
            [A51, A52, A53, A54],
            [k1, &self.k2, &self.k3, &self.k4],
        );
        problem.rhs(t + C5 * h, &stage, &mut self.k5);
        let stage = combine(
            y,
            h,
            [A61, A62, A63, A64, A65],
            [k1, &self.k2, &self.k3, &self.k4, &self.k5],
        );
        let t_new = t + h;
        problem.rhs(t_new, &stage, &mut self.k6);
        self.y_new = combine(
            y,
            h,
            [A71, A73, A74, A75, A76],
            [k1, &self.k3, &self.k4, &self.k5, &self.k6],
        );
        problem.rhs(t_new, &self.y_new, &mut self.k7);
    }

    /// Hairer's RMS error norm of the embedded estimate (Hairer I, Eq. II.4.11).
    #[inline]
    fn error_norm(
        &self,
        h: f64,
        y: &SVector<f64, N>,
        k1: &SVector<f64, N>,
        rtol: f64,
        atol: &SVector<f64, N>,
    ) -> f64 {
        let (k1, k3, k4, k5, k6, k7) = (
            array(k1),
            array(&self.k3),
            array(&self.k4),
            array(&self.k5),
            array(&self.k6),
            array(&self.k7),
        );
        let (y, y_new, atol) = (array(y), array(&self.y_new), array(atol));
        // The ratios first, in a loop that vectorises; then their sum in order, as the
        // Fortran adds them.
        let mut ratios = [0.0; N];
        for (i, r) in ratios.iter_mut().enumerate() {
            let e =
                (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]) * h;
            let sc = atol[i] + rtol * y[i].abs().max(y_new[i].abs());
            *r = scaled_square(e, sc);
        }
        let sum: f64 = ratios.iter().sum();
        (sum / N as f64).sqrt()
    }
}

/// y + h Σⱼ aⱼ kⱼ, summed left to right as `dopri5.f` does.
#[inline(always)]
fn combine<const N: usize, const M: usize>(
    y: &SVector<f64, N>,
    h: f64,
    a: [f64; M],
    k: [&SVector<f64, N>; M],
) -> SVector<f64, N> {
    // On the fixed-size arrays behind the vectors, so the loops unroll and vectorise without
    // bounds checks.
    let k = k.map(array);
    let mut out = *y;
    for (i, o) in array_mut(&mut out).iter_mut().enumerate() {
        let mut sum = 0.0;
        for j in 0..M {
            sum += a[j] * k[j][i];
        }
        *o += h * sum;
    }
    out
}

/// The array of a vector's components.
#[inline(always)]
fn array<const N: usize>(v: &SVector<f64, N>) -> &[f64; N] {
    &v.data.0[0]
}

/// The array of a vector's components, mutably.
#[inline(always)]
fn array_mut<const N: usize>(v: &mut SVector<f64, N>) -> &mut [f64; N] {
    &mut v.data.0[0]
}

/// (x/sc)², with 0/0 taken as 0: a component with zero tolerance that is exactly zero and
/// stays so must not poison the norm.
#[inline(always)]
fn scaled_square(x: f64, sc: f64) -> f64 {
    let q = x / sc;
    if q.is_nan() {
        0.0
    } else {
        q * q
    }
}

/// Whether every component is finite.
///
/// x · 0 is ±0 for finite x and NaN otherwise, so OR-ing the bits of the products, sign bit
/// aside, gives 0 exactly when all are finite: an integer reduction, which vectorises.
#[inline(always)]
fn all_finite<const N: usize>(v: &SVector<f64, N>) -> bool {
    let bits = array(v)
        .iter()
        .fold(0u64, |bits, x| bits | (x * 0.0).to_bits());
    bits & !(1 << 63) == 0
}

/// Hairer's initial step (`hinit` of `dopri5.f`; Hairer I, §II.4, p. 169).
///
/// An explicit Euler step of h0 = 0.01 ‖y0‖/‖f0‖ estimates the second derivative; then
/// h = min(100 h0, (0.01 / max(‖f0‖, ‖y''‖))^(1/5), hmax). The norms are weighted by
/// atol + rtol |y0| and, as in the Fortran, not divided by N. Costs one evaluation.
pub(crate) fn initial_step<P: OdeProblem<N>, const N: usize>(
    problem: &mut P,
    t: f64,
    y: &SVector<f64, N>,
    f0: &SVector<f64, N>,
    hmax: f64,
    rtol: f64,
    atol: &SVector<f64, N>,
) -> f64 {
    let sc = SVector::<f64, N>::from_fn(|i, _| atol[i] + rtol * y[i].abs());
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..N {
        dnf += scaled_square(f0[i], sc[i]);
        dny += scaled_square(y[i], sc[i]);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    if h.is_nan() || h <= 0.0 || h.is_infinite() {
        h = 1e-6;
    }
    h = h.min(hmax);

    let y1 = combine(y, h, [1.0], [f0]);
    let mut f1 = SVector::<f64, N>::zeros();
    problem.rhs(t + h, &y1, &mut f1);
    let mut der2 = 0.0;
    for i in 0..N {
        der2 += scaled_square(f1[i] - f0[i], sc[i]);
    }
    let der2 = der2.sqrt() / h;
    // A NaN f1 (f not finite at the Euler point) adds nothing to der2, so h rests on ‖f0‖;
    // the first step's own finiteness check then deals with it.
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / f64::from(ORDER))
    };
    let h = (100.0 * h).min(h1).min(hmax);
    if h > 0.0 && h.is_finite() {
        h
    } else {
        1e-6_f64.min(hmax)
    }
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

/// A zero of `f` in [a, b], where f(a) = fa and f(b) = fb have opposite signs, by Brent's
/// method (`zeroin`), to within about 4 ulps of the larger end.
///
/// # References
///
/// Brent (1973), ch. 4; G. E. Forsythe, M. A. Malcolm, C. B. Moler, *Computer Methods for
/// Mathematical Computations*, Prentice-Hall, 1977, `zeroin`.
pub(crate) fn brent(mut f: impl FnMut(f64) -> f64, a: f64, fa: f64, b: f64, fb: f64) -> f64 {
    let xtol = 4.0 * f64::EPSILON * a.abs().max(b.abs());
    let (mut a, mut fa, mut b, mut fb) = (a, fa, b, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    // Whether c is a copy of a: then only two distinct points are known and the step is a
    // secant rather than inverse quadratic interpolation.
    let mut c_is_a = true;
    for _ in 0..MAX_ROOT_ITERATIONS {
        if fc.abs() < fb.abs() {
            // Keep b the best estimate.
            (a, b, c) = (b, c, b);
            (fa, fb, fc) = (fb, fc, fb);
            c_is_a = true;
        }
        let tol = 2.0 * f64::EPSILON * b.abs() + 0.5 * xtol;
        let m = 0.5 * (c - b);
        if m.abs() <= tol || fb == 0.0 {
            return b;
        }
        if e.abs() >= tol && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if c_is_a {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tol { d } else { tol.copysign(m) };
        fb = f(b);
        c_is_a = false;
        if (fb > 0.0) == (fc > 0.0) {
            // The root is between a and b now.
            c = a;
            fc = fa;
            d = b - a;
            e = d;
            c_is_a = true;
        }
    }
    b
}

/// Check the inputs of [`solve`]; return the per-component absolute tolerance.
fn validate<const N: usize>(
    (t0, tf): (f64, f64),
    y0: &SVector<f64, N>,
    options: &Options,
    events: &[Event<'_, N>],
) -> Result<SVector<f64, N>, ParamError> {
    let not_finite = |name: &str, value: f64| ParamError::NotFinite {
        name: name.to_owned(),
        value,
    };
    let out_of_range = |name: &str, value: f64, range: &str| ParamError::OutOfRange {
        name: name.to_owned(),
        value,
        range: range.to_owned(),
    };
    let finite = |name: &str, value: f64| {
        if value.is_finite() {
            Ok(value)
        } else {
            Err(not_finite(name, value))
        }
    };

    if N == 0 {
        return Err(ParamError::Inconsistent(
            "the system has no states; y0 must have at least one".to_owned(),
        ));
    }
    finite("t_span[0]", t0)?;
    finite("t_span[1]", tf)?;
    if tf <= t0 {
        return Err(out_of_range(
            "t_span[1]",
            tf,
            &format!("> t_span[0] = {t0:?}"),
        ));
    }
    for (i, &v) in y0.iter().enumerate() {
        finite(&format!("y0[{i}]"), v)?;
    }
    if finite("rtol", options.rtol)? <= 0.0 {
        return Err(out_of_range("rtol", options.rtol, "> 0"));
    }
    let atol = match &options.atol_per_component {
        None => {
            if finite("atol", options.atol)? < 0.0 {
                return Err(out_of_range("atol", options.atol, ">= 0"));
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
                    return Err(out_of_range(&name, a, ">= 0"));
                }
            }
            SVector::<f64, N>::from_fn(|i, _| v[i])
        }
    };
    if let Some(h) = options.first_step {
        if finite("first_step", h)? <= 0.0 {
            return Err(out_of_range("first_step", h, "> 0"));
        }
    } else if !options.adaptive {
        return Err(ParamError::Inconsistent(
            "fixed steps (adaptive = false) need first_step".to_owned(),
        ));
    }
    if options.max_step.is_nan() || options.max_step <= 0.0 {
        return Err(out_of_range("max_step", options.max_step, "> 0"));
    }
    if options.max_steps == 0 {
        return Err(out_of_range("max_steps", 0.0, ">= 1"));
    }
    let c = &options.control;
    if finite("control.safety", c.safety)? <= 1e-4 || c.safety >= 1.0 {
        return Err(out_of_range("control.safety", c.safety, "in (1e-4, 1)"));
    }
    if finite("control.fac_min", c.fac_min)? <= 0.0 || c.fac_min > 1.0 {
        return Err(out_of_range("control.fac_min", c.fac_min, "in (0, 1]"));
    }
    if finite("control.fac_max", c.fac_max)? < 1.0 {
        return Err(out_of_range("control.fac_max", c.fac_max, ">= 1"));
    }
    if finite("control.beta", c.beta)? < 0.0 || c.beta > 0.2 {
        return Err(out_of_range("control.beta", c.beta, "in [0, 0.2]"));
    }
    if let Output::Times(times) = &options.output {
        validate_times(times, t0, tf)?;
    }
    for (i, event) in events.iter().enumerate() {
        if event.terminal == Some(0) {
            return Err(out_of_range(
                &format!("events[{i}].terminal"),
                0.0,
                ">= 1 (None for a non-terminal event)",
            ));
        }
    }
    Ok(atol)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let mut p = |_t: f64, y: &SVector<f64, 1>, dy: &mut SVector<f64, 1>| dy[0] = -y[0];
        let y = SVector::<f64, 1>::new(1.0);
        let f0 = SVector::<f64, 1>::new(-1.0);
        let atol = SVector::<f64, 1>::new(1e-6);
        let h = initial_step(&mut p, 0.0, &y, &f0, f64::INFINITY, 1e-6, &atol);
        let der = 1.0 / 2e-6;
        let expected = (0.01f64 / der).powf(0.2);
        assert!((h - expected).abs() < 1e-12 * expected, "{h} vs {expected}");
    }
}
