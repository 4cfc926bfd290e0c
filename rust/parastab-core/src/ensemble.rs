//! SIMD ensembles: four runs of a batch integrated in lockstep, one per lane of an f64x4.
//!
//! Every lane is a DOPRI5 run of its own, with its own step size, error test, controller
//! and events, exactly as in [`crate::integrate`]; only the right-hand side and the stage
//! arithmetic are shared vector instructions. A lane whose run ends takes the next run of
//! the queue, so lanes seldom idle. Nothing crosses lanes, so a run's summary does not
//! depend on its lane or its companions, nor on how a batch is split among threads.
//!
//! The lanes' sine, cosine and atan2 are `wide`'s polynomials rather than libm's, the
//! controller's powers are `wide`'s, and `wide` fuses multiply-adds where the build target
//! has FMA. So a run differs from its scalar twin by rounding, far inside the integration
//! tolerance; a failed run reports the same in both.

use nalgebra::{SimdBool, SimdComplexField, SimdPartialOrd, SimdValue};
use simba::simd::WideF64x4;

use crate::aero::AeroModel;
use crate::batch::{BatchOptions, RunSummary, Sampled};
use crate::integrate::{
    brent, initial_step, DenseStep, Direction, Stages, StepControl, A21, A31, A32, A41, A42, A43,
    A51, A52, A53, A54, A61, A62, A63, A64, A65, A71, A73, A74, A75, A76, E1, E3, E4, E5, E6, E7,
    MAX_NONFINITE_RETRIES, UROUND,
};
use crate::model::{
    evaluate, project_velocities, reference_state, Aerodynamics, Constants, Model, State, EULER,
    N_STATES,
};
use crate::params::System;
use crate::simulate::Trajectory;

/// The lane type: four f64 (AVX2 registers where the build enables them).
pub type Lanes = WideF64x4;

/// Runs integrated together.
pub const LANES: usize = 4;

/// The width of the vector registers the lanes compile to: `wide` puts an f64x4 in one
/// AVX register when the build target has AVX, else in two SSE2 registers.
pub const REGISTER_BITS: u32 = if cfg!(target_feature = "avx") {
    256
} else {
    128
};

const TH1: usize = EULER[0] + 1;
const TH3: usize = EULER[2] + 1;

/// The C_N/α and C_T models of one body, in four lanes.
#[derive(Debug, Clone)]
enum LaneAero<'a> {
    /// Polynomials in α² (a linear model is degree 0), zero-padded to one length: the
    /// padding adds exact zeros, so each lane gets its own model's value.
    Polynomial { cn: Vec<Lanes>, ct: Vec<Lanes> },
    /// Lane by lane through each run's own model, for tables.
    PerLane([&'a AeroModel; LANES]),
}

/// The coefficient lists in α² of a model without tables: (C_N/α, C_T).
fn polynomial(model: &AeroModel) -> Option<(&[f64], &[f64])> {
    match model {
        AeroModel::Linear { cn_alpha, ct } => {
            Some((std::slice::from_ref(cn_alpha), std::slice::from_ref(ct)))
        }
        AeroModel::Polynomial { cn, ct } => Some((cn, ct)),
        AeroModel::Table { .. } => None,
    }
}

impl<'a> LaneAero<'a> {
    fn new(models: [&'a AeroModel; LANES]) -> Self {
        let Some(lists) = models
            .iter()
            .map(|m| polynomial(m))
            .collect::<Option<Vec<_>>>()
        else {
            return Self::PerLane(models);
        };
        let pack = |pick: &dyn Fn(usize) -> &'a [f64]| -> Vec<Lanes> {
            let len = (0..LANES).map(|l| pick(l).len()).max().unwrap_or(0);
            (0..len)
                .map(|k| {
                    Lanes::from(std::array::from_fn::<f64, LANES, _>(|l| {
                        pick(l).get(k).copied().unwrap_or(0.0)
                    }))
                })
                .collect()
        };
        Self::Polynomial {
            cn: pack(&|l| lists[l].0),
            ct: pack(&|l| lists[l].1),
        }
    }
}

fn horner(c: &[Lanes], x: Lanes) -> Lanes {
    c.iter()
        .rev()
        .fold(Lanes::splat(0.0), |acc, &ci| acc * x + ci)
}

impl Aerodynamics<Lanes> for LaneAero<'_> {
    #[inline]
    fn coefficients(&self, alpha: Lanes, alpha2: Lanes) -> (Lanes, Lanes) {
        match self {
            Self::Polynomial { cn, ct } => (horner(cn, alpha2), horner(ct, alpha2)),
            Self::PerLane(models) => {
                let (mut cn, mut ct) = (alpha, alpha);
                for (i, model) in models.iter().enumerate() {
                    let (a, b) = Aerodynamics::<f64>::coefficients(
                        *model,
                        alpha.extract(i),
                        alpha2.extract(i),
                    );
                    cn.replace(i, a);
                    ct.replace(i, b);
                }
                (cn, ct)
            }
        }
    }
}

/// Four systems prepared for evaluation in lanes.
#[derive(Debug, Clone)]
struct LaneModel<'a> {
    systems: [&'a System; LANES],
    constants: Constants<Lanes>,
    parachute: LaneAero<'a>,
    payload: LaneAero<'a>,
}

impl<'a> LaneModel<'a> {
    fn new(system: &'a System) -> Self {
        let systems = [system; LANES];
        Self {
            systems,
            constants: Constants::new(system).map(Lanes::splat),
            parachute: LaneAero::new(systems.map(|s| &s.parachute)),
            payload: LaneAero::new(systems.map(|s| &s.payload)),
        }
    }

    /// Put `system` in lane `lane`.
    fn set(&mut self, lane: usize, system: &'a System) {
        if std::ptr::eq(self.systems[lane], system) {
            return;
        }
        self.systems[lane] = system;
        self.constants
            .update(&Constants::new(system), |w, x| w.replace(lane, x));
        self.parachute = LaneAero::new(self.systems.map(|s| &s.parachute));
        self.payload = LaneAero::new(self.systems.map(|s| &s.payload));
    }

    /// f(y) and the riser force, lane by lane.
    #[inline]
    fn rhs(&self, y: &State<Lanes>) -> (State<Lanes>, Lanes) {
        let d = evaluate(&self.constants, &self.parachute, &self.payload, y);
        (d.dy, d.riser_force)
    }
}

/// One trial step's stages in lanes; `force` is the riser force at y_new (from k7).
struct LaneStages {
    k: [State<Lanes>; 6],
    y_new: State<Lanes>,
    force: Lanes,
}

/// y + h Σ aⱼ kⱼ, lane by lane.
#[inline]
fn combine<const M: usize>(
    y: &State<Lanes>,
    h: Lanes,
    a: [f64; M],
    k: [&State<Lanes>; M],
) -> State<Lanes> {
    let mut out = *y;
    for i in 0..N_STATES {
        let mut sum = Lanes::splat(0.0);
        for j in 0..M {
            sum += Lanes::splat(a[j]) * k[j][i];
        }
        out[i] += h * sum;
    }
    out
}

/// The stages of a trial step into `s`, reused from step to step.
fn attempt(
    model: &LaneModel<'_>,
    y: &State<Lanes>,
    k1: &State<Lanes>,
    h: Lanes,
    s: &mut LaneStages,
) {
    let [k2, k3, k4, k5, k6, k7] = &mut s.k;
    (*k2, _) = model.rhs(&combine(y, h, [A21], [k1]));
    (*k3, _) = model.rhs(&combine(y, h, [A31, A32], [k1, k2]));
    (*k4, _) = model.rhs(&combine(y, h, [A41, A42, A43], [k1, k2, k3]));
    (*k5, _) = model.rhs(&combine(y, h, [A51, A52, A53, A54], [k1, k2, k3, k4]));
    let stage = combine(y, h, [A61, A62, A63, A64, A65], [k1, k2, k3, k4, k5]);
    (*k6, _) = model.rhs(&stage);
    s.y_new = combine(y, h, [A71, A73, A74, A75, A76], [k1, k3, k4, k5, k6]);
    (*k7, s.force) = model.rhs(&s.y_new);
}

/// Hairer's RMS error norm per lane, summed in the scalar integrator's order; and whether
/// y_new and k7 are finite, per lane.
fn error_norm(
    s: &LaneStages,
    y: &State<Lanes>,
    k1: &State<Lanes>,
    h: Lanes,
    rtol: f64,
    atol: f64,
) -> (Lanes, [bool; LANES]) {
    let [_, k3, k4, k5, k6, k7] = &s.k;
    let zero = Lanes::splat(0.0);
    let (mut sum, mut probe) = (zero, zero);
    for i in 0..N_STATES {
        let e = (Lanes::splat(E1) * k1[i]
            + Lanes::splat(E3) * k3[i]
            + Lanes::splat(E4) * k4[i]
            + Lanes::splat(E5) * k5[i]
            + Lanes::splat(E6) * k6[i]
            + Lanes::splat(E7) * k7[i])
            * h;
        let sc = Lanes::splat(atol)
            + Lanes::splat(rtol) * y[i].simd_abs().simd_max(s.y_new[i].simd_abs());
        let q = e / sc;
        // A NaN ratio counts as 0, as in the scalar norm.
        sum += (q * q).select(q.simd_eq(q), zero);
        // 0·x is NaN exactly where x is not finite.
        probe += s.y_new[i] * zero + k7[i] * zero;
    }
    let norm = (sum / Lanes::splat(N_STATES as f64)).simd_sqrt();
    (norm, std::array::from_fn(|l| probe.extract(l).is_finite()))
}

fn lane_of(y: &State<Lanes>, lane: usize) -> State<f64> {
    State::from_fn(|i, _| y[i].extract(lane))
}

fn set_lane(y: &mut State<Lanes>, lane: usize, value: &State<f64>) {
    for i in 0..N_STATES {
        y[i].replace(lane, value[i]);
    }
}

/// The event functions of a batch run: divergence of θ3, then the Euler guard on θ1..θ3.
fn events(y: &State<f64>, options: &BatchOptions) -> [f64; 4] {
    let g = |k: usize| y[k].abs() - options.euler_guard;
    [
        y[TH3].abs() - options.divergence,
        g(EULER[0] + 1),
        g(EULER[1] + 1),
        g(EULER[2] + 1),
    ]
}

/// One run in a lane: its controller state and what its summary collects.
#[derive(Debug, Clone)]
struct Run<'a> {
    index: usize,
    model: Model<'a>,
    t: f64,
    h: f64,
    facold: f64,
    reject: bool,
    nonfinite_streak: u32,
    n_steps: usize,
    nfev: usize,
    g_old: [f64; 4],
    max_theta1: f64,
    max_theta3: f64,
    min_force: f64,
    /// The states at the output times passed so far.
    samples: Vec<State<f64>>,
}

impl<'a> Run<'a> {
    /// Start run `index`: f(y0), the initial step, the first observation. `Err` holds the
    /// summary of a run that cannot start.
    fn start(
        index: usize,
        system: &'a System,
        y0: &State<f64>,
        options: &BatchOptions,
        t_eval: &[f64],
    ) -> Result<(Self, State<f64>), Sampled> {
        let model = Model::new(system);
        let mut run = Self {
            index,
            model,
            t: options.t_span.0,
            h: 0.0,
            facold: 1e-4,
            reject: false,
            nonfinite_streak: 0,
            n_steps: 0,
            nfev: 0,
            g_old: events(y0, options),
            max_theta1: 0.0,
            max_theta3: 0.0,
            min_force: f64::INFINITY,
            samples: Vec::new(),
        };
        // As in the scalar integrator: a non-finite y0 is rejected before any evaluation,
        // a non-finite f(y0) after one, and neither is observed.
        if !y0.iter().all(|x| x.is_finite()) {
            return Err(run.failed(y0));
        }
        let d = model.rhs(y0);
        run.nfev = 1;
        if !d.dy.iter().all(|x| x.is_finite()) {
            return Err(run.failed(y0));
        }
        run.observe(y0, d.riser_force);
        let at_start = t_eval.iter().take_while(|&&te| te <= run.t).count();
        run.samples = Vec::with_capacity(t_eval.len());
        run.samples.resize(at_start, *y0);
        let (t0, tf) = options.t_span;
        let atol = State::from_element(options.atol);
        let mut problem = Trajectory { model };
        run.h = initial_step(&mut problem, t0, y0, &d.dy, tf - t0, options.rtol, &atol);
        run.nfev += 1;
        Ok((run, d.dy))
    }

    fn observe(&mut self, y: &State<f64>, force: f64) {
        self.max_theta1 = self.max_theta1.max(y[TH1].abs());
        self.max_theta3 = self.max_theta3.max(y[TH3].abs());
        self.min_force = self.min_force.min(force);
    }

    fn summary(&mut self, status: i32, t_divergence: f64, y: &State<f64>) -> Sampled {
        let summary = RunSummary {
            status,
            diverged: t_divergence.is_finite(),
            t_divergence,
            max_theta1: self.max_theta1,
            max_theta3: self.max_theta3,
            final_theta: EULER.map(|k| y[k + 1]),
            t_final: self.t,
            min_riser_force: self.min_force,
            slack: self.min_force < 0.0,
            nfev: self.nfev,
        };
        (summary, std::mem::take(&mut self.samples))
    }

    /// A failed run keeps no output times, as in the scalar path.
    fn failed(&mut self, y: &State<f64>) -> Sampled {
        self.samples.clear();
        self.summary(-1, f64::NAN, y)
    }
}

/// What one lane's trial step decided.
enum Outcome {
    Continue,
    Finished(Sampled),
}

/// Summaries of `runs`, in order, four at a time in SIMD lanes, with each run's states at
/// `t_eval` up to where it stops. `options` and `t_eval` must be valid.
pub fn summarise_lanes(
    runs: &[(&System, State<f64>)],
    options: &BatchOptions,
    t_eval: &[f64],
) -> Vec<Sampled> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let StepControl {
        safety,
        fac_min,
        fac_max,
        beta,
    } = StepControl::default();
    let expo1 = 0.2 - beta * 0.75;
    let (rtol, atol) = (options.rtol, options.atol);
    let (t0, tf) = options.t_span;
    let hmax = tf - t0;

    let mut out: Vec<Option<Sampled>> = vec![None; runs.len()];
    let mut lanes: [Option<Run<'_>>; LANES] = Default::default();
    let mut model = LaneModel::new(first.0);
    let idle = reference_state();
    let mut y = State::<Lanes>::from_fn(|i, _| Lanes::splat(idle[i]));
    let mut k1 = State::<Lanes>::from_element(Lanes::splat(0.0));
    let mut queue = 0;
    let zeros = State::<Lanes>::from_element(Lanes::splat(0.0));
    let mut stages = LaneStages {
        k: [zeros; 6],
        y_new: zeros,
        force: Lanes::splat(0.0),
    };

    loop {
        if options.interrupt.is_set() {
            for run in lanes.iter_mut().filter_map(Option::take) {
                out[run.index] = Some((RunSummary::interrupted(run.nfev), Vec::new()));
            }
            for slot in &mut out[queue..] {
                *slot = Some((RunSummary::interrupted(0), Vec::new()));
            }
            break;
        }
        for (lane, slot) in lanes.iter_mut().enumerate() {
            while slot.is_none() && queue < runs.len() {
                let (system, y0) = &runs[queue];
                match Run::start(queue, system, y0, options, t_eval) {
                    Ok((run, f0)) => {
                        model.set(lane, system);
                        set_lane(&mut y, lane, y0);
                        set_lane(&mut k1, lane, &f0);
                        *slot = Some(run);
                    }
                    Err(summary) => out[queue] = Some(summary),
                }
                queue += 1;
            }
            if slot.is_none() {
                // An idle lane repeats steady descent with h = 0: finite, and unused.
                set_lane(&mut y, lane, &idle);
                set_lane(&mut k1, lane, &State::zeros());
            }
        }
        if lanes.iter().all(Option::is_none) {
            break;
        }

        // Each lane's step: stretched to tf rather than leave a sliver (dopri5.f's 1.01).
        let mut h = [0.0; LANES];
        let mut last = [false; LANES];
        for (lane, slot) in lanes.iter_mut().enumerate() {
            let Some(run) = slot else { continue };
            let stop = run.n_steps >= options.max_steps
                || run.h.is_nan()
                || 0.1 * run.h.abs() <= run.t.abs() * UROUND;
            if stop {
                out[run.index] = Some(run.failed(&lane_of(&y, lane)));
                *slot = None;
                continue;
            }
            if run.t + 1.01 * run.h - tf > 0.0 {
                run.h = tf - run.t;
                last[lane] = true;
            }
            h[lane] = run.h;
        }
        let hv = Lanes::from(h);
        attempt(&model, &y, &k1, hv, &mut stages);
        let (err, finite) = error_norm(&stages, &y, &k1, hv, rtol, atol);
        // The controller's powers, in lanes: err^(0.2 − 0.75β) and err_old^β.
        let facold = Lanes::from(std::array::from_fn(|l| {
            lanes[l].as_ref().map_or(1.0, |run| run.facold)
        }));
        let fac11_lanes = WideF64x4(err.0.powf(expo1));
        let damping = WideF64x4(facold.0.powf(beta));
        let err: [f64; LANES] = std::array::from_fn(|l| err.extract(l));

        let mut accepted = [false; LANES];
        for (lane, slot) in lanes.iter_mut().enumerate() {
            let Some(run) = slot else { continue };
            run.n_steps += 1;
            run.nfev += 6;
            if !finite[lane] {
                run.nonfinite_streak += 1;
                if run.nonfinite_streak > MAX_NONFINITE_RETRIES {
                    out[run.index] = Some(run.failed(&lane_of(&y, lane)));
                    *slot = None;
                } else {
                    run.h *= fac_min;
                    run.reject = true;
                }
                continue;
            }
            run.nonfinite_streak = 0;
            let fac11 = fac11_lanes.extract(lane);
            if err[lane] > 1.0 {
                run.h /= (1.0 / fac_min).min(fac11 / safety);
                run.reject = true;
                continue;
            }
            // Lund stabilisation: the previous error damps the change.
            let fac = (fac11 / damping.extract(lane) / safety).clamp(1.0 / fac_max, 1.0 / fac_min);
            let mut h_new = run.h / fac;
            run.facold = err[lane].max(1e-4);
            let outcome = accept(run, lane, &y, &k1, &stages, last[lane], options, t_eval);
            h_new = h_new.min(hmax);
            if run.reject {
                h_new = h_new.min(run.h);
            }
            run.reject = false;
            run.h = h_new;
            accepted[lane] = true;
            if let Outcome::Finished(summary) = outcome {
                out[run.index] = Some(summary);
                *slot = None;
            }
        }
        // Accepted lanes move to y_new, projected onto the riser constraint as in the
        // scalar integrator, with k1 = k7 (FSAL).
        let mask = Lanes::from(accepted.map(f64::from)).simd_gt(Lanes::splat(0.0));
        if mask.any() {
            project_velocities(model.constants.constraint_lengths(), &mut stages.y_new);
            for i in 0..N_STATES {
                y[i] = stages.y_new[i].select(mask, y[i]);
                k1[i] = stages.k[5][i].select(mask, k1[i]);
            }
        }
    }
    out.into_iter()
        .map(|s| s.expect("every run is summarised"))
        .collect()
}

/// Book an accepted step of `run` in `lane`: events, observation, the end of the run.
fn accept(
    run: &mut Run<'_>,
    lane: usize,
    y: &State<Lanes>,
    k1: &State<Lanes>,
    stages: &LaneStages,
    last: bool,
    options: &BatchOptions,
    t_eval: &[f64],
) -> Outcome {
    let (t_old, h) = (run.t, run.h);
    // The last step ends at tf exactly; t_old + (tf − t_old) can miss it by an ulp.
    let t_new = if last { options.t_span.1 } else { t_old + h };
    let y_new = lane_of(&stages.y_new, lane);
    let g_new = events(&y_new, options);
    let mut hit: Option<(f64, usize)> = None;
    // This lane's continuous extension, built only when an event or output time needs it.
    let dense_step = || {
        let [k2, k3, k4, k5, k6, k7] = stages.k.each_ref().map(|k| lane_of(k, lane));
        let scalar = Stages {
            k2,
            k3,
            k4,
            k5,
            k6,
            k7,
            y_new,
        };
        DenseStep::new(t_old, h, &lane_of(y, lane), &lane_of(k1, lane), &scalar)
    };
    let mut dense: Option<DenseStep<N_STATES>> = None;
    for (e, &g) in g_new.iter().enumerate() {
        if !Direction::Rising.crosses(run.g_old[e], g) {
            continue;
        }
        let t_root = if g == 0.0 {
            t_new
        } else {
            let step = dense.get_or_insert_with(dense_step);
            brent(
                |s| events(&step.eval(s), options)[e],
                t_old,
                run.g_old[e],
                t_new,
                g,
            )
        };
        // The earliest zero ends the run; ties go to the first event, as in the scalar path.
        if hit.is_none_or(|(t, _)| t_root < t) {
            hit = Some((t_root, e));
        }
    }
    run.g_old = g_new;
    let t_end = hit.map_or(t_new, |(t_root, _)| t_root);
    while let Some(&te) = t_eval.get(run.samples.len()).filter(|&&te| te <= t_end) {
        let ye = if te < t_new {
            dense.get_or_insert_with(dense_step).eval(te)
        } else {
            y_new
        };
        run.samples.push(ye);
    }
    match hit {
        Some((t_root, e)) => {
            let y_root = match &dense {
                Some(step) if t_root < t_new => step.eval(t_root),
                _ => y_new,
            };
            run.t = t_root;
            let force = run.model.rhs(&y_root).riser_force;
            run.observe(&y_root, force);
            let t_divergence = if e == 0 { t_root } else { f64::NAN };
            Outcome::Finished(run.summary(1, t_divergence, &y_root))
        }
        None => {
            run.t = t_new;
            run.observe(&y_new, stages.force.extract(lane));
            if last {
                Outcome::Finished(run.summary(0, f64::NAN, &y_new))
            } else {
                Outcome::Continue
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::summarise;
    use crate::model::pitched_state;
    use crate::samples::{fig9, paper_sample};

    /// Fig. 9 systems with C_Nα1 spread around Eq. 36's, a tabulated twin, a linear one.
    fn systems() -> Vec<System> {
        let base = fig9();
        let mut out: Vec<System> = [0.6, 0.8, 1.0, 1.3]
            .iter()
            .map(|&a| {
                let parachute = AeroModel::polynomial(&[a, 2.5], &[1.0, -0.8]).unwrap();
                System::new(base.params, parachute, base.payload.clone()).unwrap()
            })
            .collect();
        let alpha: Vec<f64> = (0..=18)
            .map(|i| f64::from(i) * 10f64.to_radians())
            .collect();
        let cn: Vec<f64> = alpha.iter().map(|&a| base.parachute.cn(a)).collect();
        let ct: Vec<f64> = alpha.iter().map(|&a| base.parachute.ct(a)).collect();
        let table = AeroModel::table(&alpha, &cn, &ct).unwrap();
        out.push(System::new(base.params, table, base.payload.clone()).unwrap());
        out.push(paper_sample(1.0));
        out
    }

    fn runs(systems: &[System]) -> Vec<(&System, State<f64>)> {
        let pitches = [1.0, 5.0, 10.0, 3.0, 7.5, 12.0, 0.5];
        let mut runs = Vec::new();
        for (i, s) in systems.iter().enumerate() {
            for (j, &p) in pitches.iter().enumerate() {
                if (i + j) % 2 == 0 {
                    runs.push((s, pitched_state(f64::to_radians(p))));
                }
            }
        }
        runs
    }

    fn summaries(runs: &[(&System, State<f64>)], options: &BatchOptions) -> Vec<RunSummary> {
        summarise_lanes(runs, options, &[])
            .into_iter()
            .map(|(s, _)| s)
            .collect()
    }

    fn options(rtol: f64) -> BatchOptions {
        BatchOptions {
            t_span: (0.0, 200.0),
            rtol,
            atol: rtol * 1e-3,
            ..BatchOptions::default()
        }
    }

    #[test]
    fn lanes_agree_with_the_scalar_integrator() {
        let systems = systems();
        let runs = runs(&systems);
        let opts = options(1e-10);
        let lanes = summaries(&runs, &opts);
        assert_eq!(lanes.len(), runs.len());
        let mut diverged = 0;
        for ((system, y0), simd) in runs.iter().zip(&lanes) {
            let scalar = summarise(system, y0, &opts);
            assert_eq!(simd.status, scalar.status);
            assert_eq!(simd.diverged, scalar.diverged);
            diverged += usize::from(simd.diverged);
            // The two differ only by the rounding of wide's and libm's sin, cos and atan2
            // (1e-13 in f); at rtol 1e-10 over t* = 200 the runs agree to ~1e-8.
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-7 * (1.0 + b.abs());
            assert!(
                close(simd.max_theta1, scalar.max_theta1),
                "{simd:?}\n{scalar:?}"
            );
            assert!(
                close(simd.max_theta3, scalar.max_theta3),
                "{simd:?}\n{scalar:?}"
            );
            assert!(close(simd.min_riser_force, scalar.min_riser_force));
            assert!(close(simd.t_final, scalar.t_final));
            for k in 0..3 {
                assert!(close(simd.final_theta[k], scalar.final_theta[k]));
            }
            if scalar.diverged {
                assert!(close(simd.t_divergence, scalar.t_divergence));
            }
            // The same ODE at the same tolerance: step counts within a few percent.
            let ratio = simd.nfev as f64 / scalar.nfev as f64;
            assert!(
                (0.97..1.03).contains(&ratio),
                "nfev {} vs {}",
                simd.nfev,
                scalar.nfev
            );
        }
        assert!(
            diverged > 0 && diverged < runs.len(),
            "both outcomes are exercised"
        );
    }

    #[test]
    fn a_run_does_not_depend_on_its_lane_or_companions() {
        let systems = systems();
        let runs = runs(&systems);
        let opts = options(1e-6);
        let together = summarise_lanes(&runs, &opts, &[]);
        let alone: Vec<Sampled> = runs
            .iter()
            .flat_map(|run| summarise_lanes(std::slice::from_ref(run), &opts, &[]))
            .collect();
        let mut reversed: Vec<_> = runs.clone();
        reversed.reverse();
        let mut backwards = summarise_lanes(&reversed, &opts, &[]);
        backwards.reverse();
        // Bit for bit, NaN included.
        crate::bits::assert_bits_eq!(together, alone);
        crate::bits::assert_bits_eq!(together, backwards);
    }

    #[test]
    fn a_run_that_cannot_start_fails_alone() {
        let s = fig9();
        let mut bad = pitched_state(0.1);
        bad[3] = f64::NAN;
        let runs = [
            (&s, pitched_state(0.05)),
            (&s, bad),
            (&s, pitched_state(0.05)),
        ];
        let out = summaries(&runs, &options(1e-6));
        assert_eq!([out[0].status, out[1].status, out[2].status], [0, -1, 0]);
        crate::bits::assert_bits_eq!(out[0], out[2]);
    }

    #[test]
    fn max_steps_fails_the_run() {
        let s = fig9();
        let opts = BatchOptions {
            max_steps: 5,
            ..options(1e-6)
        };
        let out = summaries(&[(&s, pitched_state(0.1))], &opts);
        assert_eq!(out[0].status, -1);
        assert!(out[0].t_final < 200.0);
    }
}

#[cfg(test)]
mod sampled {
    use super::*;
    use crate::batch::summarise_sampled;
    use crate::model::pitched_state;
    use crate::samples::fig9;

    #[test]
    fn output_times_match_the_scalar_integrator_up_to_the_stop() {
        let s = fig9();
        let opts = BatchOptions {
            t_span: (0.0, 60.0),
            rtol: 1e-10,
            atol: 1e-13,
            ..BatchOptions::default()
        };
        let t_eval: Vec<f64> = (0..=120).map(|i| 0.5 * f64::from(i)).collect();
        // 5° runs to the end; 10° diverges near t* = 24 and stops there.
        let runs = [(&s, pitched_state(0.0873)), (&s, pitched_state(0.1745))];
        let lanes = summarise_lanes(&runs, &opts, &t_eval);
        for ((system, y0), (summary, samples)) in runs.iter().zip(&lanes) {
            let (scalar, expected) = summarise_sampled(system, y0, &opts, &t_eval);
            assert_eq!(samples.len(), expected.len());
            let reached = t_eval.iter().filter(|&&t| t <= scalar.t_final).count();
            assert_eq!(samples.len(), reached);
            assert_eq!(samples[0], *y0, "t_eval[0] = t0 gives the initial state");
            for (a, b) in samples.iter().zip(&expected) {
                // Rounding apart (see lanes_agree_with_the_scalar_integrator); the dense
                // output is 4th order, so both sit ~1e-9 from the truth at rtol 1e-10.
                assert!((a - b).amax() < 1e-7, "{}", (a - b).amax());
            }
            assert_eq!(summary.status, scalar.status);
        }
        assert!(lanes[1].0.diverged && lanes[1].1.len() < t_eval.len());
        assert_eq!(lanes[0].1.len(), t_eval.len());
    }
}

#[cfg(test)]
mod parity {
    use super::*;
    use crate::batch::summarise_sampled;
    use crate::model::pitched_state;
    use crate::samples::fig9;

    #[test]
    fn the_last_output_time_is_tf_for_any_span() {
        // t_old + (tf − t_old) misses tf by an ulp for about half of negative starts.
        let s = fig9();
        for k in 0..40 {
            let t0 = -2.0 - 0.137 * f64::from(k);
            let tf = 0.01 + 0.0071 * f64::from(k);
            let opts = BatchOptions {
                t_span: (t0, tf),
                ..BatchOptions::default()
            };
            let t_eval = [t0, 0.5 * (t0 + tf), tf];
            let (summary, samples) = summarise_lanes(&[(&s, pitched_state(0.01))], &opts, &t_eval)
                .pop()
                .unwrap();
            assert_eq!(summary.status, 0);
            assert_eq!(summary.t_final.to_bits(), tf.to_bits(), "span ({t0}, {tf})");
            assert_eq!(samples.len(), 3, "span ({t0}, {tf})");
        }
    }

    #[test]
    fn failed_runs_report_alike_in_both_paths() {
        let s = fig9();
        let mut nan_position = pitched_state(0.2);
        nan_position[21] = f64::NAN; // x: feeds nothing, so only the check catches it
        let short = BatchOptions {
            t_span: (0.0, 50.0),
            max_steps: 30,
            ..BatchOptions::default()
        };
        let t_eval: Vec<f64> = (0..=50).map(f64::from).collect();
        for (y0, opts) in [
            (nan_position, BatchOptions::default()),
            (pitched_state(0.2), short),
        ] {
            let (lane, lane_samples) = summarise_lanes(&[(&s, y0)], &opts, &t_eval).pop().unwrap();
            let (scalar, scalar_samples) = summarise_sampled(&s, &y0, &opts, &t_eval);
            assert_eq!(lane.status, -1);
            assert_eq!(scalar.status, -1);
            assert_eq!(lane.nfev, scalar.nfev);
            assert!(lane_samples.is_empty() && scalar_samples.is_empty());
            // Rounding apart, as in lanes_agree_with_the_scalar_integrator.
            for (a, b) in [
                (lane.max_theta1, scalar.max_theta1),
                (lane.max_theta3, scalar.max_theta3),
                (lane.t_final, scalar.t_final),
            ] {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "{lane:?}\n{scalar:?}"
                );
            }
            assert_eq!(
                lane.min_riser_force.is_finite(),
                scalar.min_riser_force.is_finite()
            );
        }
    }
}
