//! The one DOPRI5 driver: step control, FSAL, dense output, events and outputs, for every
//! run in every lane.
//!
//! Runs go through the lanes of a [`Lane`] scalar: one run at a time for `f64`, several in
//! lockstep for a SIMD vector. Each lane is a run of its own, with its own step size, error
//! test, controller, events and outputs, exactly as `dopri5.f` runs one; only the
//! right-hand side and the stage arithmetic are shared vector instructions. A lane whose run
//! ends takes the next run, so lanes seldom idle. Nothing crosses lanes, so a run's result
//! does not depend on its lane or its companions.

use nalgebra::SVector;

use super::brent::brent;
use super::dense::{DenseSolution, DenseStep};
use super::lanes::{lane_of, set_lane, Lane, LaneProblem, Stages, MAX_LANES};
use super::start::initial_step;
use super::tableau::{MAX_NONFINITE_RETRIES, UROUND};
use super::{
    start_output, validate_options, validate_run, Event, EventHit, IntegrateError, Options, Output,
    Solution, Stats, Status, StepControl,
};

/// A run for [`drive`] to integrate: its span, initial state and events, and `tag`, the
/// caller's own data that comes back with the result.
pub(crate) struct RunSpec<T, E, const N: usize> {
    pub(crate) tag: T,
    pub(crate) t_span: (f64, f64),
    pub(crate) y0: SVector<f64, N>,
    pub(crate) events: E,
}

/// One lane's run in progress.
struct Run<T, E, const N: usize> {
    tag: T,
    events: E,
    t0: f64,
    tf: f64,
    hmax: f64,
    /// Equal steps: (h, number of steps).
    fixed: Option<(f64, f64)>,
    t: f64,
    h: f64,
    facold: f64,
    reject: bool,
    nonfinite_streak: u32,
    stats: Stats,
    out_t: Vec<f64>,
    out_y: Vec<SVector<f64, N>>,
    next_eval: usize,
    dense_steps: Vec<DenseStep<N>>,
    g_old: Vec<f64>,
    counts: Vec<usize>,
    hits: Vec<Vec<EventHit<N>>>,
    /// This step's end and whether it is the last.
    t_new: f64,
    last: bool,
    /// The state and derivative an idle lane repeats once the run is over: finite.
    idle: (SVector<f64, N>, SVector<f64, N>),
}

impl<T, E, const N: usize> Run<T, E, N> {
    /// The failure to report when the integration cannot go on: blame non-finite values if
    /// they caused the last rejection.
    fn fail(&self, other: IntegrateError) -> IntegrateError {
        if self.nonfinite_streak > 0 {
            IntegrateError::NonFinite { t: self.t }
        } else {
            other
        }
    }
}

/// f(t, y) of one lane: the state in every lane, so the lane's own problem answers.
fn eval_lane<S: Lane, P: LaneProblem<S, N>, const N: usize>(
    problem: &mut P,
    lane: usize,
    t: f64,
    y: &SVector<f64, N>,
) -> (SVector<f64, N>, f64) {
    let ys = SVector::<S, N>::from_fn(|i, _| S::splat(y[i]));
    let mut dy = SVector::<S, N>::from_element(S::splat(0.0));
    let observed = problem.rhs(S::splat(t), &ys, &mut dy);
    (lane_of(&dy, lane), observed.extract(lane))
}

/// `y` of one lane projected by the problem (see [`LaneProblem::project`]).
fn project_lane<S: Lane, P: LaneProblem<S, N>, const N: usize>(
    problem: &mut P,
    lane: usize,
    t: f64,
    y: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut ys = SVector::<S, N>::from_fn(|i, _| S::splat(y[i]));
    problem.project(S::splat(t), &mut ys);
    lane_of(&ys, lane)
}

/// Integrate runs with DOPRI5 until `next` has no more, [`Lane::LANES`] at a time.
///
/// - `next(problem, lane)` gives the run to start in `lane` (and sets the problem's lane to
///   it), or `None` when there are no more.
/// - `observer(problem, lane, tag, t, y, observed)` sees each run at t0, after every
///   accepted step, and at the terminal event if one stops it; `observed` is the problem's
///   observed quantity at y where an evaluation there gave it (at t0, and at y_new before
///   its projection), `None` at an event's state.
/// - `finish(problem, tag, result, stats)` gets each run's outcome as it ends; `stats`
///   counts the work also when the run failed.
///
/// Once `options.interrupt` is set, the runs in progress finish with
/// [`IntegrateError::Interrupted`] and no new run starts.
pub(crate) fn drive<'e, S, P, T, E, const N: usize>(
    problem: &mut P,
    options: &Options,
    mut next: impl FnMut(&mut P, usize) -> Option<RunSpec<T, E, N>>,
    mut observer: impl FnMut(&mut P, usize, &mut T, f64, &SVector<f64, N>, Option<f64>),
    mut finish: impl FnMut(&mut P, T, Result<Solution<N>, IntegrateError>, Stats),
) where
    S: Lane,
    P: LaneProblem<S, N>,
    E: AsMut<[Event<'e, N>]>,
{
    let StepControl {
        safety,
        fac_min,
        fac_max,
        beta,
    } = options.control;
    let expo1 = 0.2 - beta * 0.75;
    let rtol = options.rtol;
    let t_eval: &[f64] = match &options.output {
        Output::Times(times) => times,
        _ => &[],
    };

    let zeros = SVector::<S, N>::from_element(S::splat(0.0));
    let (mut y, mut k1) = (zeros, zeros);
    let mut stages = Stages::<S, N>::default();
    let mut lanes: Vec<Option<Run<T, E, N>>> = (0..S::LANES).map(|_| None).collect();
    let mut found: Vec<(f64, usize)> = Vec::new();
    let mut more = true;
    // Checked once: every run shares `options`, and a run that starts has this tolerance.
    let checked = validate_options::<N>(options);

    // End the run in `lane`: report it and leave the lane idle.
    macro_rules! end {
        ($lane:expr, $run:expr, $result:expr) => {{
            let run: Run<T, E, N> = $run;
            set_lane(&mut y, $lane, &run.idle.0);
            set_lane(&mut k1, $lane, &run.idle.1);
            finish(problem, run.tag, $result, run.stats);
        }};
    }

    let mut first = true;
    loop {
        // Fill idle lanes with new runs; once interrupted, none starts (the first fill
        // starts as solve always did, and reports the interrupt at its first step).
        let refill = first || !options.interrupt.is_set();
        first = false;
        for (lane, slot) in lanes.iter_mut().enumerate() {
            while refill && more && slot.is_none() {
                let Some(spec) = next(problem, lane) else {
                    more = false;
                    break;
                };
                let started = match &checked {
                    Ok(atol) => start(problem, lane, spec, options, atol, t_eval, &mut observer),
                    Err(e) => Err((spec.tag, e.clone().into(), Stats::default())),
                };
                match started {
                    Ok((run, f0)) => {
                        set_lane(&mut y, lane, &run.idle.0);
                        set_lane(&mut k1, lane, &f0);
                        *slot = Some(run);
                    }
                    Err((tag, error, stats)) => finish(problem, tag, Err(error), stats),
                }
            }
        }
        if lanes.iter().all(Option::is_none) {
            return;
        }
        if options.interrupt.is_set() {
            for (lane, slot) in lanes.iter_mut().enumerate() {
                if let Some(run) = slot.take() {
                    let t = run.t;
                    end!(lane, run, Err(IntegrateError::Interrupted { t }));
                }
            }
            return;
        }

        // Each lane's step.
        let mut h = [0.0; MAX_LANES];
        let mut t = [0.0; MAX_LANES];
        for lane in 0..S::LANES {
            let Some(run) = lanes[lane].as_mut() else {
                continue;
            };
            if run.stats.n_steps >= options.max_steps {
                let error = run.fail(IntegrateError::MaxStepsReached {
                    t: run.t,
                    steps: run.stats.n_steps,
                });
                let run = lanes[lane].take().expect("the lane has a run");
                end!(lane, run, Err(error));
                continue;
            }
            run.last = false;
            run.t_new = if let Some((h_fixed, n)) = run.fixed {
                let i = run.stats.n_accepted as f64 + 1.0;
                if i >= n {
                    run.last = true;
                    run.h = run.tf - run.t;
                    run.tf
                } else {
                    let t_next = run.t0 + i * h_fixed;
                    run.h = t_next - run.t;
                    t_next
                }
            } else {
                if run.h.is_nan() || 0.1 * run.h.abs() <= run.t.abs() * UROUND {
                    let error = run.fail(IntegrateError::StepSizeUnderflow { t: run.t, h: run.h });
                    let run = lanes[lane].take().expect("the lane has a run");
                    end!(lane, run, Err(error));
                    continue;
                }
                // Stretch the step to tf, or to a breaking point before it, rather than
                // leave a sliver (dopri5.f's 1.01).
                let stop = problem.next_break(lane, run.t);
                if stop < run.tf && run.t + 1.01 * run.h - stop > 0.0 {
                    run.h = stop - run.t;
                    stop
                } else if run.t + 1.01 * run.h - run.tf > 0.0 {
                    run.h = run.tf - run.t;
                    run.last = true;
                    run.tf
                } else {
                    run.t + run.h
                }
            };
            h[lane] = run.h;
            t[lane] = run.t;
        }
        if lanes.iter().all(Option::is_none) {
            continue;
        }

        let hv = S::from_lanes(&h);
        stages.attempt(problem, S::from_lanes(&t), hv, &y, &k1);
        let finite = stages.finite();
        // The error norm and the controller's powers, in lanes: err^(0.2 − 0.75β) and
        // err_old^β. Only the lanes of runs that control their step use them.
        let atol = checked
            .as_ref()
            .expect("a run has started, so the options were valid");
        let err = stages.error_norm(hv, &y, &k1, rtol, atol);
        let mut facold = [1.0; MAX_LANES];
        for (lane, slot) in lanes.iter().enumerate() {
            if let Some(run) = slot {
                facold[lane] = run.facold;
            }
        }
        let fac11 = err.powf(expo1);
        let damping = S::from_lanes(&facold).powf(beta);

        let mut h_new = [0.0; MAX_LANES];
        let mut accepted = [false; MAX_LANES];
        for lane in 0..S::LANES {
            let Some(run) = lanes[lane].as_mut() else {
                continue;
            };
            run.stats.n_steps += 1;
            run.stats.nfev += 6;
            if !finite[lane] {
                run.stats.n_rejected += 1;
                run.nonfinite_streak += 1;
                if run.fixed.is_some() || run.nonfinite_streak > MAX_NONFINITE_RETRIES {
                    let error = IntegrateError::NonFinite { t: run.t };
                    let run = lanes[lane].take().expect("the lane has a run");
                    end!(lane, run, Err(error));
                } else {
                    run.h *= fac_min;
                    run.reject = true;
                }
                continue;
            }
            run.nonfinite_streak = 0;
            h_new[lane] = run.h;
            if run.fixed.is_none() {
                let err = err.extract(lane);
                let fac11 = fac11.extract(lane);
                if err <= 1.0 {
                    // Lund stabilisation: the previous error damps the change.
                    let fac = (fac11 / damping.extract(lane) / safety)
                        .clamp(1.0 / fac_max, 1.0 / fac_min);
                    h_new[lane] = run.h / fac;
                    run.facold = err.max(1e-4);
                } else {
                    run.h /= (1.0 / fac_min).min(fac11 / safety);
                    run.reject = true;
                    run.stats.n_rejected += 1;
                    continue;
                }
            }
            accepted[lane] = true;
        }
        if !accepted.iter().any(|&a| a) {
            continue;
        }

        // The accepted states, back on the problem's manifold; events and dense output use
        // the unprojected step, as its interpolant is built from it.
        let mut projected = stages.y_new;
        let mut t_new = [0.0; MAX_LANES];
        for (lane, slot) in lanes.iter().enumerate() {
            if let Some(run) = slot {
                t_new[lane] = run.t_new;
            }
        }
        problem.project(S::from_lanes(&t_new), &mut projected);

        // Lanes whose run goes on from this step's end.
        let mut moving = [false; MAX_LANES];
        for lane in 0..S::LANES {
            if !accepted[lane] {
                continue;
            }
            let run = lanes[lane].as_mut().expect("an accepted lane has a run");
            run.stats.n_accepted += 1;
            let (t_old, h, t_new) = (run.t, run.h, run.t_new);
            let y_new = lane_of(&stages.y_new, lane);
            let dense_step = || DenseStep::new(t_old, h, &y, &k1, &stages, lane);
            let need_dense =
                options.dense_output || t_eval.get(run.next_eval).is_some_and(|&te| te <= t_new);
            let mut dense = need_dense.then(dense_step);
            if P::WANTS_STEPS {
                problem.accepted(lane, dense.get_or_insert_with(dense_step));
            }

            // Locate the zeros of the event functions in (t_old, t_new].
            found.clear();
            for (i, event) in run.events.as_mut().iter_mut().enumerate() {
                let g_new = (event.function)(t_new, &y_new);
                if event.direction.crosses(run.g_old[i], g_new) {
                    let step = dense.get_or_insert_with(dense_step);
                    let t_root = if g_new == 0.0 {
                        t_new
                    } else {
                        let g = &mut event.function;
                        brent(|s| g(s, &step.eval(s)), t_old, run.g_old[i], t_new, g_new)
                    };
                    found.push((t_root, i));
                }
                run.g_old[i] = g_new;
            }
            let mut terminal = None;
            if !found.is_empty() {
                found.sort_by(|a, b| a.0.total_cmp(&b.0));
                let events = run.events.as_mut();
                for &(t_root, i) in &found {
                    let y_root = match &dense {
                        Some(step) if t_root < t_new => step.eval(t_root),
                        _ => y_new,
                    };
                    run.hits[i].push(EventHit {
                        t: t_root,
                        y: y_root,
                    });
                    run.counts[i] += 1;
                    if events[i].terminal.is_some_and(|k| run.counts[i] >= k) {
                        terminal = Some((i, t_root, y_root));
                        break;
                    }
                }
            }

            let (t_end, y_end) = match terminal {
                Some((_, t_root, y_root)) => (
                    t_root,
                    project_lane::<S, P, N>(problem, lane, t_root, &y_root),
                ),
                None => (t_new, lane_of(&projected, lane)),
            };
            while run.next_eval < t_eval.len() && t_eval[run.next_eval] <= t_end {
                let te = t_eval[run.next_eval];
                let ye = match &dense {
                    Some(step) if te < t_new => {
                        project_lane::<S, P, N>(problem, lane, te, &step.eval(te))
                    }
                    _ => y_end,
                };
                run.out_t.push(te);
                run.out_y.push(ye);
                run.next_eval += 1;
            }
            if matches!(options.output, Output::Steps) {
                run.out_t.push(t_end);
                run.out_y.push(y_end);
            }
            if options.dense_output {
                if let Some(step) = dense {
                    run.dense_steps.push(step);
                }
            }

            run.t = t_end;
            let observed = terminal.is_none().then(|| stages.observed.extract(lane));
            observer(problem, lane, &mut run.tag, t_end, &y_end, observed);

            if terminal.is_some() || run.last {
                let mut run = lanes[lane].take().expect("the lane has a run");
                if matches!(options.output, Output::Final) {
                    run.out_t.push(t_end);
                    run.out_y.push(y_end);
                }
                let solution = Solution {
                    status: match terminal {
                        Some((event, _, _)) => Status::TerminalEvent { event },
                        None => Status::Success,
                    },
                    t: std::mem::take(&mut run.out_t),
                    y: std::mem::take(&mut run.out_y),
                    t_final: t_end,
                    y_final: y_end,
                    events: std::mem::take(&mut run.hits),
                    stats: run.stats,
                    h_next: h_new[lane],
                    dense: options.dense_output.then(|| {
                        DenseSolution::new(std::mem::take(&mut run.dense_steps), run.t0, t_end)
                    }),
                };
                end!(lane, run, Ok(solution));
                continue;
            }
            moving[lane] = true;

            if run.fixed.is_none() {
                let mut h_next = h_new[lane].min(run.hmax);
                if run.reject {
                    h_next = h_next.min(run.h);
                }
                run.reject = false;
                run.h = h_next;
            }
        }
        // FSAL: the runs that go on start from the projected y_new, with k1 = k7 = f there
        // (before the projection, which moves it by rounding).
        S::blend(&moving, &projected, &mut y);
        S::blend(&moving, &stages.k7, &mut k1);
    }
}

/// A run's start in `lane`: check it, f(y0), the first step, the first outputs and
/// observation. `Err` holds what to report for a run that cannot start.
#[allow(clippy::type_complexity)]
fn start<'e, S, P, T, E, const N: usize>(
    problem: &mut P,
    lane: usize,
    spec: RunSpec<T, E, N>,
    options: &Options,
    atol: &SVector<f64, N>,
    t_eval: &[f64],
    observer: &mut impl FnMut(&mut P, usize, &mut T, f64, &SVector<f64, N>, Option<f64>),
) -> Result<(Run<T, E, N>, SVector<f64, N>), (T, IntegrateError, Stats)>
where
    S: Lane,
    P: LaneProblem<S, N>,
    E: AsMut<[Event<'e, N>]>,
{
    let RunSpec {
        mut tag,
        t_span,
        y0,
        mut events,
    } = spec;
    let mut stats = Stats::default();
    if let Err(e) = validate_run(t_span, &y0, options, events.as_mut()) {
        return Err((tag, e.into(), stats));
    }
    let (t0, tf) = t_span;
    let hmax = options.max_step.min(tf - t0);
    let (f0, observed) = eval_lane(problem, lane, t0, &y0);
    stats.nfev += 1;
    if !f0.iter().all(|x| x.is_finite()) {
        return Err((tag, IntegrateError::NonFinite { t: t0 }, stats));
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
    let h = match (fixed, options.first_step) {
        (Some((h, _)), _) => h,
        (None, Some(h)) => h.min(hmax),
        (None, None) => {
            stats.nfev += 1;
            let f = |t: f64, y: &SVector<f64, N>| eval_lane::<S, P, N>(problem, lane, t, y).0;
            initial_step(f, t0, &y0, &f0, hmax, options.rtol, atol)
        }
    };

    let (out_t, out_y, next_eval) = start_output(&options.output, t_eval, t0, &y0);
    observer(problem, lane, &mut tag, t0, &y0, Some(observed));
    let g_old: Vec<f64> = events
        .as_mut()
        .iter_mut()
        .map(|e| (e.function)(t0, &y0))
        .collect();
    let n_events = g_old.len();
    let run = Run {
        tag,
        events,
        t0,
        tf,
        hmax,
        fixed,
        t: t0,
        h,
        facold: 1e-4,
        reject: false,
        nonfinite_streak: 0,
        stats,
        out_t,
        out_y,
        next_eval,
        dense_steps: Vec::new(),
        g_old,
        counts: vec![0; n_events],
        hits: vec![Vec::new(); n_events],
        t_new: t0,
        last: false,
        idle: (y0, f0),
    };
    Ok((run, f0))
}
