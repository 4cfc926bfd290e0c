//! Pure delays (docs/theory.md §5.2): each lagged body's crossflow read at t − τ,
//! ξ_j(t) = χ_j(t − τ_j), by the method of steps.
//!
//! The history after the start is the integrator's own dense output: every accepted step's
//! interpolant ([`crate::integrate::OdeProblem::accepted`]). A delay shorter than a step
//! reads the last interpolant extrapolated, as RETARD does. Before the start the crossflow
//! is the initial state's, held, or the user's history. The solution's derivatives jump at
//! the breaking points t0 + k τ1 + m τ3, which the steps land on exactly
//! ([`crate::integrate::OdeProblem::next_break`]), up to the order where a jump no longer
//! reaches the method's.

use std::cell::RefCell;

use nalgebra::{RealField, Vector3};

use crate::error::{finite, ParamError};
use crate::integrate::{DenseStep, Event};
use crate::model::{
    crossflows, Derivative, Dynamics, Given, Layout, Model, ModelScalar, State, LAYOUT, N_STATES,
};
use crate::params::{LagForm, System};
use crate::runs::{Observe, Wolf};
use crate::simulate::{simulate_prepared, EventSpec, SimOptions, SimResult};

/// Breaking points t0 + k τ1 + m τ3 with 1 ≤ k + m ≤ this: a jump in the (k + m + 1)-th
/// derivative is past DOPRI5's fifth order beyond it.
const BREAK_ORDER: usize = 6;

/// How many of the latest steps a look-up scans before it searches the whole history.
const RECENT_STEPS: usize = 8;

/// The crossflows of both bodies, `[parachute, payload]`.
type Crossflows = [[f64; 2]; 2];

/// What the crossflow was before the start.
#[derive(Debug, Clone, PartialEq)]
enum Before {
    /// The initial state's, held.
    Held(Crossflows),
    /// The user's history, sampled at increasing times: read by linear interpolation
    /// between samples, held before the first.
    Sampled { t: Vec<f64>, chi: Vec<Crossflows> },
}

/// A delayed run's past: its crossflow before the start and its accepted steps since.
#[derive(Debug)]
pub struct History {
    t0: f64,
    tau: [f64; 2],
    before: Before,
    steps: RefCell<Vec<DenseStep<N_STATES>>>,
    breaks: Vec<f64>,
}

impl History {
    /// The history of a run of `system` from `y0` at `t0`: before it, the crossflow of
    /// `past` (times, increasing, all before or at t0, and Wolf's states there) if given,
    /// else `y0`'s, held.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `history` for non-finite or non-increasing samples.
    pub fn new(
        system: &System,
        t0: f64,
        y0: &State<f64>,
        past: Option<(&[f64], &[State<f64>])>,
    ) -> Result<Self, ParamError> {
        let lag = &system.lag;
        let tau = [lag.tau1, lag.tau3];
        let before = match past {
            None => Before::Held(crossflows(system, t0, y0)),
            Some((t, states)) => {
                if t.is_empty() || t.len() != states.len() {
                    return Err(ParamError::Inconsistent(format!(
                        "history has {} times and {} states; it must have as many of each, at \
                         least one",
                        t.len(),
                        states.len()
                    )));
                }
                for (i, (&ti, s)) in t.iter().zip(states).enumerate() {
                    finite(&format!("history time t[{i}]"), ti)?;
                    for (k, v) in s.iter().enumerate() {
                        finite(
                            &format!("history state [{i}][{k}] ({})", LAYOUT.names[k]),
                            *v,
                        )?;
                    }
                }
                // Finite now, so a comparison is a plain order.
                for (i, w) in t.windows(2).enumerate() {
                    if w[1] <= w[0] {
                        return Err(ParamError::Inconsistent(format!(
                            "history times must increase: t[{}] = {:?} follows t[{i}] = {:?}",
                            i + 1,
                            w[1],
                            w[0]
                        )));
                    }
                }
                let chi = t
                    .iter()
                    .zip(states)
                    .map(|(&ti, s)| crossflows(system, ti, s))
                    .collect();
                Before::Sampled { t: t.to_vec(), chi }
            }
        };
        let mut breaks = Vec::new();
        for k in 0..=BREAK_ORDER {
            for m in 0..=BREAK_ORDER - k {
                let (a, b) = (k as f64 * tau[0], m as f64 * tau[1]);
                if k + m > 0 && (k == 0 || tau[0] > 0.0) && (m == 0 || tau[1] > 0.0) {
                    breaks.push(t0 + a + b);
                }
            }
        }
        breaks.sort_by(f64::total_cmp);
        breaks.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * a.abs().max(1.0));
        Ok(Self {
            t0,
            tau,
            before,
            steps: RefCell::new(Vec::new()),
            breaks,
        })
    }

    /// Body `j`'s crossflow at time `s`, from the history in `system`'s air.
    fn crossflow_at(&self, model: &Model<'_>, s: f64, j: usize) -> [f64; 2] {
        if s <= self.t0 {
            return match &self.before {
                Before::Held(chi) => chi[j],
                Before::Sampled { t, chi } => {
                    let i = t.partition_point(|&ti| ti <= s);
                    if i == 0 {
                        chi[0][j]
                    } else if i == t.len() {
                        chi[i - 1][j]
                    } else {
                        let w = (s - t[i - 1]) / (t[i] - t[i - 1]);
                        let (a, b) = (chi[i - 1][j], chi[i][j]);
                        [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
                    }
                }
            };
        }
        match self.past_crossflows(model, s) {
            Some(chi) => chi[j],
            // No step yet: the first ends at t0 + min τ (a breaking point), so s ≤ t0.
            None => match &self.before {
                Before::Held(chi) => chi[j],
                Before::Sampled { chi, .. } => chi[chi.len() - 1][j],
            },
        }
    }

    /// Both bodies' crossflows at `s` > t0 from the accepted steps: the last step that
    /// starts before s, past the last its interpolant extrapolated; None before any step.
    fn past_crossflows(&self, model: &Model<'_>, s: f64) -> Option<Crossflows> {
        let steps = self.steps.borrow();
        let starts_before = |step: &DenseStep<N_STATES>| step.t_span().0 < s;
        // A delay of a few steps reads one of the last: look there first, in memory still
        // warm, and search the whole history only for a long delay.
        let recent = steps.len().saturating_sub(RECENT_STEPS);
        let i = match steps[recent..].iter().rposition(starts_before) {
            Some(k) => recent + k,
            None => steps[..recent].partition_point(starts_before).max(1) - 1,
        };
        steps.get(i).map(|step| model.crossflows(s, &step.eval(s)))
    }

    /// ξ of both bodies at time `t`: each lagged body's crossflow at t − τ.
    fn xi(&self, model: &Model<'_>, t: f64) -> Crossflows {
        let [tau1, tau3] = self.tau;
        if tau1 > 0.0 && tau1.to_bits() == tau3.to_bits() {
            // One past state serves both bodies.
            let s = t - tau1;
            if s > self.t0 {
                if let Some(chi) = self.past_crossflows(model, s) {
                    return chi;
                }
            }
        }
        let mut out = [[0.0; 2]; 2];
        for (j, tau) in self.tau.into_iter().enumerate() {
            if tau > 0.0 {
                out[j] = self.crossflow_at(model, t - tau, j);
            }
        }
        out
    }
}

/// Wolf's model with pure delays, reading its run's [`History`].
#[derive(Debug, Clone, Copy)]
pub struct DelayedModel<'a> {
    model: Model<'a>,
    history: &'a History,
}

impl<'a> DelayedModel<'a> {
    /// `system`'s model, reading `history`.
    pub fn new(system: &'a System, history: &'a History) -> Self {
        Self {
            model: Model::new(system),
            history,
        }
    }
}

impl Dynamics<N_STATES> for DelayedModel<'_> {
    fn layout(&self) -> &'static Layout {
        &LAYOUT
    }

    #[inline]
    fn rhs<T>(&self, t: T, y: &State<T>) -> Derivative<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        // Per lane, the history at its own time: constants of the scalar.
        let [a, b, c, d] = t.gather(|s| {
            let xi = self.history.xi(&self.model, s);
            [xi[0][0], xi[0][1], xi[1][0], xi[1][1]]
        });
        let lagged = self.history.tau.map(|tau| tau > 0.0);
        self.model.rhs_given(
            t,
            y,
            &Given {
                xi: [[a, b], [c, d]],
                lagged,
            },
        )
    }

    fn project(&self, y: &mut State<f64>) {
        Dynamics::project(&self.model, y);
    }

    fn next_break(&self, t: f64) -> f64 {
        let b = &self.history.breaks;
        b.get(b.partition_point(|&x| x <= t))
            .copied()
            .unwrap_or(f64::INFINITY)
    }

    const WANTS_STEPS: bool = true;

    fn accepted(&self, step: &DenseStep<N_STATES>) {
        self.history.steps.borrow_mut().push(*step);
    }
}

/// The delay changes no observation: each reads the states as Wolf's model does.
impl Observe<N_STATES> for DelayedModel<'_> {
    fn pitch(&self, y: &State<f64>, body: usize) -> f64 {
        self.model.pitch(y, body)
    }

    fn tilt(&self, y: &State<f64>, body: usize) -> f64 {
        self.model.tilt(y, body)
    }

    fn guarded(&self) -> bool {
        self.model.guarded()
    }

    fn payload_position(&self, y: &State<f64>) -> Vector3<f64> {
        self.model.payload_position(y)
    }

    fn constraint_residual(&self, y: &State<f64>) -> f64 {
        self.model.constraint_residual(y)
    }
}

/// [`crate::simulate::simulate_with`] for a system with pure delays (`lag.form` Delay): the
/// method of steps from `y0` at t0, with the crossflow before t0 that of `past` if given
/// ([`History::new`]), else `y0`'s.
///
/// # Errors
///
/// As [`crate::simulate::simulate`], and [`ParamError`] for a system whose lag is not a
/// delay or for a bad history.
pub fn simulate_delayed<'a>(
    system: &'a System,
    history: &'a History,
    t_span: (f64, f64),
    y0: &State<f64>,
    options: &SimOptions,
    events: &[EventSpec],
    extra: Vec<Event<'a, N_STATES>>,
) -> Result<SimResult, ParamError> {
    if system.lag.form != LagForm::Delay || system.lag.is_none() {
        return Err(ParamError::Inconsistent(
            "simulate_delayed takes a system with lag = \"delay\" and tau1 or tau3 > 0".into(),
        ));
    }
    if history.t0.to_bits() != t_span.0.to_bits() {
        return Err(ParamError::Inconsistent(format!(
            "the history starts its run at t0 = {:?}, not at t_span's {:?}",
            history.t0, t_span.0
        )));
    }
    let model = DelayedModel::new(system, history);
    simulate_prepared(Wolf, model, system, t_span, y0, options, events, extra)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::integrate::{Options, Output};
    use crate::model::{pitched_state, settled_lags};
    use crate::params::Lag;
    use crate::runs::FirstOrderLag;
    use crate::simulate::simulate_model;

    fn with(tau: f64, form: LagForm) -> System {
        crate::samples::fig9()
            .with_lag(Lag::new(tau, tau, form).unwrap())
            .unwrap()
    }

    fn options() -> SimOptions {
        SimOptions {
            integrator: Options {
                rtol: 1e-10,
                atol: 1e-12,
                output: Output::Times(vec![5.0, 10.0, 20.0]),
                ..Options::default()
            },
            ..SimOptions::default()
        }
    }

    /// Max |y| difference of a delayed run and a first-order lagged one of the same τ.
    fn delay_against_first_order(tau: f64) -> (f64, f64) {
        let y0 = pitched_state(5f64.to_radians());
        let delayed = with(tau, LagForm::Delay);
        let history = History::new(&delayed, 0.0, &y0, None).unwrap();
        let a = simulate_delayed(
            &delayed,
            &history,
            (0.0, 20.0),
            &y0,
            &options(),
            &[],
            vec![],
        )
        .unwrap();
        let lagged = with(tau, LagForm::FirstOrder);
        let y0_lagged = settled_lags(&lagged, 0.0, &y0);
        let b = simulate_model(
            FirstOrderLag,
            &lagged,
            (0.0, 20.0),
            &y0_lagged,
            &options(),
            &[],
            vec![],
        )
        .unwrap();
        let quasi =
            crate::simulate::simulate(&crate::samples::fig9(), (0.0, 20.0), &y0, &options(), &[])
                .unwrap();
        let mut against_lag: f64 = 0.0;
        let mut against_quasi: f64 = 0.0;
        for ((ya, yb), yq) in a.y.iter().zip(&b.y).zip(&quasi.y) {
            against_lag = against_lag.max((ya - yb.fixed_rows::<N_STATES>(0)).amax());
            against_quasi = against_quasi.max((ya - yq).amax());
        }
        (against_lag, against_quasi)
    }

    #[test]
    fn a_short_delay_is_a_first_order_lag_to_first_order() {
        // e^{−τλ} and 1/(1 + τλ) agree to O(τ²), so the runs differ by O(τ²) while each
        // differs from the quasi-steady run by O(τ) (docs/theory.md §5.6's linear
        // statement, here for the nonlinear runs).
        let (lag_a, quasi_a) = delay_against_first_order(0.04);
        let (lag_b, quasi_b) = delay_against_first_order(0.02);
        assert!((3.5..4.5).contains(&(lag_a / lag_b)), "{lag_a} {lag_b}");
        assert!(
            (1.8..2.2).contains(&(quasi_a / quasi_b)),
            "{quasi_a} {quasi_b}"
        );
        assert!(lag_a < 0.05 * quasi_a);
    }

    #[test]
    fn the_steps_land_on_the_breaking_points_and_the_history_holds_before_them() {
        let s = crate::samples::fig9()
            .with_lag(Lag::new(0.7, 0.3, LagForm::Delay).unwrap())
            .unwrap();
        let y0 = pitched_state(5f64.to_radians());
        let history = History::new(&s, 0.0, &y0, None).unwrap();
        let opts = SimOptions {
            integrator: Options {
                output: Output::Steps,
                ..Options::default()
            },
            ..SimOptions::default()
        };
        let r = simulate_delayed(&s, &history, (0.0, 10.0), &y0, &opts, &[], vec![]).unwrap();
        for b in [0.3, 0.6, 0.7, 1.0, 1.3, 1.4, 2.1] {
            assert!(
                r.t.iter().any(|&t| (t - b).abs() < 1e-12),
                "{b}: {:?}",
                &r.t[..12]
            );
        }
        // Before t0 + τ3 both read the start's crossflow, held.
        let chi0 = crossflows(&s, 0.0, &y0);
        assert_eq!(history.xi(&Model::new(&s), 0.25), chi0);
        // A breaking point of order 7 is past the method's order: not stepped onto.
        assert!(history.breaks.iter().all(|&b| b <= 6.0 * 0.7 + 1e-12));
    }
}
