//! Stiff integration: the 3-stage Radau IIA method of order 5, after `radau5.f`.
//!
//! [`solve_radau`] integrates y' = f(t, y) for a [`StiffProblem`]: an [`OdeProblem`] that
//! also gives its Jacobian ∂f/∂y. It takes the same [`Options`] and [`Event`]s as the explicit
//! [`super::solve`] and returns the same [`Solution`], so a caller switches integrator by
//! switching the function. The state is a stack-allocated `SVector<f64, N>` and the iteration
//! matrices fixed-size `SMatrix`es: a step allocates nothing beyond the outputs asked for.
//!
//! The method follows `radau5.f` of Hairer and Wanner step for step (Hairer & Wanner II,
//! §IV.8), so its work counters can be checked against the Fortran original:
//!
//! - the collocation method at the Radau points c = ((4 − √6)/10, (4 + √6)/10, 1), L-stable
//!   and of order 5 (stage order 3);
//! - the stage equations solved by simplified Newton iterations with the Jacobian at the
//!   step's start; T⁻¹A⁻¹T = diag(γ, [[α, −β], [β, α]]) splits the 3N×3N system into one real
//!   N×N system, (γ/h)I − J, and one complex one, ((α + iβ)/h)I − J, each factored by LU once
//!   per step size;
//! - the starting values from the previous step's collocation polynomial, the iteration
//!   stopped when the estimated remaining error is below `fnewt`, and abandoned (the step
//!   shrunk) when its contraction rate θ says it will not get there in time;
//! - the embedded error estimate filtered through ((γ/h)I − J)⁻¹ (Hairer & Wanner II,
//!   Eq. IV.8.19–8.20), with one more filtering after a rejection or at the first step;
//! - the step-size controller of Gustafsson (predictive), the Jacobian kept while θ ≤ 0.001,
//!   and the step size (and so the LU) kept while h_new/h lies in [1, 1.2];
//! - radau5's tolerance transform: rtol' = 0.1 rtol^(2/3), atol' = rtol'·atol/rtol;
//! - the collocation polynomial (cubic, continuous over the steps) as dense output and for
//!   locating events.
//!
//! Events are located on the collocation polynomial by Brent's method, exactly as the
//! explicit driver does on its quartic, and [`Output::Times`] reads it too. A run that asks
//! for [`Options::dense_output`] gets a [`DenseSolution`] whose steps hold the cubic in the
//! explicit driver's form (its fifth coefficient zero), so the two integrators' continuous
//! solutions are read, stored and restored the same way.
//!
//! What is not taken from [`Options`]: the PI weight `control.beta` (the predictive
//! controller replaces it) and fixed steps (`adaptive = false` is refused). `first_step`
//! defaults to radau5's 1e-6, not `hinit`. The Newton iteration's parameters are in
//! [`RadauControl`].
//!
//! # References
//!
//! - E. Hairer, G. Wanner, *Solving Ordinary Differential Equations II: Stiff and
//!   Differential-Algebraic Problems*, 2nd ed., Springer, 1996: §IV.5 (Radau IIA), §IV.8
//!   (implementation: the transformation, the simplified Newton iteration, the error
//!   estimate, the step-size control), and the code `radau5.f` of its appendix.
//! - K. Gustafsson, "Control-theoretic techniques for stepsize selection in implicit
//!   Runge–Kutta methods", ACM TOMS 20(4), 496–517, 1994.

use nalgebra::{Complex, Const, DimMin, SMatrix, SVector};

use super::brent::brent;
use super::dense::{DenseParts, DenseSolution};
use super::tableau::{MAX_NONFINITE_RETRIES, UROUND};
use super::{
    start_output, validate_options, validate_run, Event, EventHit, IntegrateError, OdeProblem,
    Options, Output, Solution, Stats, Status,
};
use crate::error::{finite, range_error, ParamError};

/// A system y' = f(t, y) that also gives its Jacobian ∂f/∂y, for [`solve_radau`].
///
/// An exact Jacobian (by hand, or from dual numbers) is best; a wrong one slows the Newton
/// iteration (more iterations, shorter steps) but does not change the solution beyond the
/// tolerance. [`FiniteDifferences`] supplies one by forward differences and [`WithJacobian`]
/// pairs two closures.
pub trait StiffProblem<const N: usize>: OdeProblem<N> {
    /// Write ∂f/∂y at (t, y) into `jac` (row i, column j: ∂fᵢ/∂yⱼ), overwriting every entry.
    fn jacobian(&mut self, t: f64, y: &SVector<f64, N>, jac: &mut SMatrix<f64, N, N>);
}

/// A [`StiffProblem`] from two closures: the right-hand side and the Jacobian.
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use parastab_core::integrate::{solve_radau, Options, RadauControl, WithJacobian};
///
/// // y' = −1000 (y − cos t): stiff, and y stays within 1e-3 of cos t.
/// type V = SVector<f64, 1>;
/// let mut p = WithJacobian {
///     rhs: |t: f64, y: &V, dy: &mut V| dy[0] = -1000.0 * (y[0] - t.cos()),
///     jacobian: |_t: f64, _y: &V, j: &mut SMatrix<f64, 1, 1>| j[(0, 0)] = -1000.0,
/// };
/// let options = Options::with_tolerances(1e-6, 1e-9);
/// let sol = solve_radau(&mut p, (0.0, 10.0), V::new(1.0), &options, &RadauControl::default(), &mut [])?;
/// assert!((sol.y_final[0] - 10f64.cos()).abs() < 1e-3);
/// assert!(sol.stats.n_steps < 100);
/// # Ok::<(), parastab_core::integrate::IntegrateError>(())
/// ```
#[derive(Debug, Clone, Copy)]
pub struct WithJacobian<F, J> {
    /// f(t, y) written into its third argument.
    pub rhs: F,
    /// ∂f/∂y(t, y) written into its third argument.
    pub jacobian: J,
}

impl<F, J, const N: usize> OdeProblem<N> for WithJacobian<F, J>
where
    F: FnMut(f64, &SVector<f64, N>, &mut SVector<f64, N>),
{
    #[inline]
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        (self.rhs)(t, y, dy);
    }
}

impl<F, J, const N: usize> StiffProblem<N> for WithJacobian<F, J>
where
    F: FnMut(f64, &SVector<f64, N>, &mut SVector<f64, N>),
    J: FnMut(f64, &SVector<f64, N>, &mut SMatrix<f64, N, N>),
{
    #[inline]
    fn jacobian(&mut self, t: f64, y: &SVector<f64, N>, jac: &mut SMatrix<f64, N, N>) {
        (self.jacobian)(t, y, jac);
    }
}

/// Any [`OdeProblem`] as a [`StiffProblem`], its Jacobian by forward differences with
/// radau5's increments δⱼ = √(u·max(1e-5, |yⱼ|)), u = 1e-16: N + 1 evaluations of f each
/// (not counted in [`RadauStats::nfev`]), and about half the digits of f.
#[derive(Debug, Clone, Copy)]
pub struct FiniteDifferences<P>(pub P);

impl<P: OdeProblem<N>, const N: usize> OdeProblem<N> for FiniteDifferences<P> {
    #[inline]
    fn rhs(&mut self, t: f64, y: &SVector<f64, N>, dy: &mut SVector<f64, N>) {
        self.0.rhs(t, y, dy);
    }
    fn project(&mut self, t: f64, y: &mut SVector<f64, N>) {
        self.0.project(t, y);
    }
    fn next_break(&self, t: f64) -> f64 {
        self.0.next_break(t)
    }
}

impl<P: OdeProblem<N>, const N: usize> StiffProblem<N> for FiniteDifferences<P> {
    fn jacobian(&mut self, t: f64, y: &SVector<f64, N>, jac: &mut SMatrix<f64, N, N>) {
        let mut f0 = SVector::<f64, N>::zeros();
        self.0.rhs(t, y, &mut f0);
        let mut yj = *y;
        let mut fj = SVector::<f64, N>::zeros();
        for j in 0..N {
            let delta = (1e-16 * y[j].abs().max(1e-5)).sqrt();
            yj[j] = y[j] + delta;
            self.0.rhs(t, &yj, &mut fj);
            jac.set_column(j, &((fj - f0) / delta));
            yj[j] = y[j];
        }
    }
}

/// The Newton iteration's parameters of [`solve_radau`]; the defaults are those of
/// `radau5.f`. The step-size limits and safety factor come from [`Options::control`]
/// (`radau5.f` allows a step to grow at most 8-fold, `fac_max = 8`; the default there is 10).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadauControl {
    /// Most Newton iterations per step, >= 1; default 7.
    pub max_newton: usize,
    /// The Jacobian is recomputed after a step whose Newton contraction rate θ exceeded
    /// this, in (0, 1); default 0.001. Larger reuses it more (cheaper Jacobians, slower
    /// Newton iterations).
    pub jacobian_reuse: f64,
    /// The step size, and so the factored matrices, are kept when the controller proposes
    /// h_new/h within (`keep_step.0`, `keep_step.1`), with `keep_step.0` in (0, 1] and
    /// `keep_step.1` >= 1; default (1, 1.2).
    pub keep_step: (f64, f64),
    /// The Newton iteration's stopping tolerance, relative to the (transformed) tolerance,
    /// > 0; `None` (default) gives radau5's max(10u/rtol', min(0.03, √rtol')).
    pub newton_tol: Option<f64>,
    /// Gustafsson's predictive controller (default); false gives the classical one.
    pub predictive: bool,
}

impl Default for RadauControl {
    fn default() -> Self {
        Self {
            max_newton: 7,
            jacobian_reuse: 0.001,
            keep_step: (1.0, 1.2),
            newton_tol: None,
            predictive: true,
        }
    }
}

impl RadauControl {
    fn validate(&self) -> Result<(), ParamError> {
        if self.max_newton == 0 {
            return Err(range_error("radau.max_newton", 0.0, ">= 1"));
        }
        let theta = finite("radau.jacobian_reuse", self.jacobian_reuse)?;
        if theta <= 0.0 || theta >= 1.0 {
            return Err(range_error("radau.jacobian_reuse", theta, "in (0, 1)"));
        }
        let (q1, q2) = self.keep_step;
        if finite("radau.keep_step.0", q1)? <= 0.0 || q1 > 1.0 {
            return Err(range_error("radau.keep_step.0", q1, "in (0, 1]"));
        }
        if finite("radau.keep_step.1", q2)? < 1.0 {
            return Err(range_error("radau.keep_step.1", q2, ">= 1"));
        }
        if let Some(tol) = self.newton_tol {
            if finite("radau.newton_tol", tol)? <= 0.0 {
                return Err(range_error("radau.newton_tol", tol, "> 0"));
            }
        }
        Ok(())
    }
}

/// The work of a [`solve_radau`] run, counted as `radau5.f` counts it (IWORK(14..20)).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct RadauStats {
    /// Right-hand-side evaluations (not those of a [`FiniteDifferences`] Jacobian).
    pub nfev: usize,
    /// Jacobian evaluations.
    pub njev: usize,
    /// Factorisations: each is one real and one complex N×N LU.
    pub n_lu: usize,
    /// Newton iterations, each one real and one complex forward/back substitution.
    pub n_newton: usize,
    /// Attempted steps: accepted, rejected by the error test, or abandoned (Newton too slow
    /// or diverging, a singular or non-finite iteration).
    pub n_steps: usize,
    /// Accepted steps.
    pub n_accepted: usize,
    /// Steps rejected by the error test after the first accepted one (radau5's `NREJCT`,
    /// which leaves out the rejections of the first step and the abandoned steps).
    pub n_rejected: usize,
}

impl RadauStats {
    /// The counters in the explicit solver's form: every attempt that was not accepted is a
    /// rejection there.
    pub fn as_stats(&self) -> Stats {
        Stats {
            nfev: self.nfev,
            n_steps: self.n_steps,
            n_accepted: self.n_accepted,
            n_rejected: self.n_steps - self.n_accepted,
        }
    }
}

// The constants of radau5.f: nodes, error weights and the transformation T (T⁻¹ is TI),
// the latter the doubles nearest radau5.f's 20-digit values.
const SQ6: f64 = 2.449_489_742_783_178;
const C1: f64 = (4.0 - SQ6) / 10.0;
const C2: f64 = (4.0 + SQ6) / 10.0;
const C1M1: f64 = C1 - 1.0;
const C2M1: f64 = C2 - 1.0;
const C1MC2: f64 = C1 - C2;
const DD1: f64 = -(13.0 + 7.0 * SQ6) / 3.0;
const DD2: f64 = (-13.0 + 7.0 * SQ6) / 3.0;
const DD3: f64 = -1.0 / 3.0;
const T11: f64 = 0.09123239487089295;
const T12: f64 = -0.1412552950209542;
const T13: f64 = -0.030029194105147424;
const T21: f64 = 0.241717932707107;
const T22: f64 = 0.20412935229379994;
const T23: f64 = 0.3829421127572619;
const T31: f64 = 0.966048182615093;
const TI11: f64 = 4.325579890063155;
const TI12: f64 = 0.33919925181580984;
const TI13: f64 = 0.5417705399358749;
const TI21: f64 = -4.178718591551905;
const TI22: f64 = -0.32768282076106237;
const TI23: f64 = 0.47662355450055044;
const TI31: f64 = -0.5028726349457868;
const TI32: f64 = 2.571926949855605;
const TI33: f64 = -0.5960392048282249;

/// The eigenvalues of A⁻¹: the real γ = 1/u1 and the pair α ± iβ (radau5's U1, ALPH, BETA
/// after their normalisation).
fn eigenvalues() -> (f64, f64, f64) {
    let c81 = 81f64.cbrt();
    let c9 = 9f64.cbrt();
    let u1 = (6.0 + c81 - c9) / 30.0;
    let alph = (12.0 - c81 + c9) / 60.0;
    let beta = (c81 + c9) * 3f64.sqrt() / 60.0;
    let cno = alph * alph + beta * beta;
    (1.0 / u1, alph / cno, beta / cno)
}

/// One accepted step's collocation polynomial, in radau5's Newton form about the step's
/// end: with s = (t − t_new)/h ∈ [−1, 0],
/// y(t) = y_new + s (q1 + (s − c2 + 1)(q2 + (s − c1 + 1) q3)).
#[derive(Debug, Clone, Copy)]
struct Collocation<const N: usize> {
    t_old: f64,
    t_new: f64,
    h: f64,
    y_new: SVector<f64, N>,
    q: [SVector<f64, N>; 3],
}

impl<const N: usize> Collocation<N> {
    /// The polynomial through y_old + z at t_old + c h (z3 = y_new − y_old).
    fn new(
        (t_old, t_new): (f64, f64),
        h: f64,
        y_new: SVector<f64, N>,
        z: &[SVector<f64, N>; 3],
    ) -> Self {
        let q1 = (z[1] - z[2]) / C2M1;
        let ak = (z[0] - z[1]) / C1MC2;
        let acont3 = (ak - z[0] / C1) / C2;
        let q2 = (ak - q1) / C1M1;
        let q3 = q2 - acont3;
        Self {
            t_old,
            t_new,
            h,
            y_new,
            q: [q1, q2, q3],
        }
    }

    /// Its increment over y_new at s (s = 0 at the step's end).
    #[inline]
    fn increment(&self, s: f64) -> SVector<f64, N> {
        let [q1, q2, q3] = &self.q;
        (q1 + (q2 + q3 * (s - C1M1)) * (s - C2M1)) * s
    }

    fn eval(&self, t: f64) -> SVector<f64, N> {
        self.y_new + self.increment((t - self.t_new) / self.h)
    }

    /// The same cubic in the explicit driver's form c0 + σ(c1 + σ₁(c2 + σ(c3 + σ₁c4))),
    /// σ = (t − t_old)/h, σ₁ = 1 − σ: c0 = y_old, c1 = y_new − y_old, c2 = h y'(t_old) − c1,
    /// c3 = c1 − c2 − h y'(t_new), c4 = 0 (the form's derivatives at its ends).
    fn parts(&self) -> (f64, f64, [SVector<f64, N>; 5]) {
        let [q1, q2, q3] = &self.q;
        let (a, b) = (C2M1, C1M1);
        // dp/ds of the Newton form at s = 0 and s = −1.
        let d_end = q1 - q2 * a + q3 * (a * b);
        let d_start = q1 + q2 * (-2.0 - a) + q3 * ((1.0 + a) * (1.0 + b) + 2.0 + a + b);
        let y_old = self.y_new + self.increment(-1.0);
        let c1 = self.y_new - y_old;
        let c2 = d_start - c1;
        let c3 = c1 - c2 - d_end;
        // On [t_old, t_new] as stepped: h and t_new − t_old differ by rounding only.
        (
            self.t_old,
            self.t_new - self.t_old,
            [y_old, c1, c2, c3, SVector::zeros()],
        )
    }
}

/// The two factored iteration matrices of a step size.
struct Factors<const N: usize>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    real: nalgebra::LU<f64, Const<N>, Const<N>>,
    complex: nalgebra::LU<Complex<f64>, Const<N>, Const<N>>,
}

impl<const N: usize> Factors<N>
where
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    /// (γ/h)I − J and ((α + iβ)/h)I − J, or `None` if either is singular or not finite.
    fn new(jac: &SMatrix<f64, N, N>, fac1: f64, alphn: f64, betan: f64) -> Option<Self> {
        let e1 = SMatrix::<f64, N, N>::from_diagonal_element(fac1) - jac;
        let e2 = SMatrix::<Complex<f64>, N, N>::from_fn(|i, j| {
            let d = if i == j {
                Complex::new(alphn, betan)
            } else {
                Complex::new(0.0, 0.0)
            };
            d - Complex::new(jac[(i, j)], 0.0)
        });
        let real = e1.lu();
        let complex = e2.lu();
        let usable = real.is_invertible()
            && complex.is_invertible()
            && real.u().iter().all(|x| x.is_finite())
            && complex
                .u()
                .iter()
                .all(|x| x.re.is_finite() && x.im.is_finite());
        usable.then_some(Self { real, complex })
    }
}

/// rms of v/scal over the components (radau5's norm).
fn rms<const N: usize>(v: &SVector<f64, N>, scal: &SVector<f64, N>) -> f64 {
    (v.component_div(scal).norm_squared() / N as f64).sqrt()
}

/// What to do before the next attempt (radau5's labels 10, 20 and 30).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Next {
    Jacobian,
    Factor,
    Step,
}

/// Integrate y' = f(t, y), y(t0) = y0 over `t_span` = (t0, tf), t0 < tf, with Radau IIA of
/// order 5 (`radau5.f`): for stiff problems. See the module documentation for the method.
///
/// Takes the same [`Options`] and events as [`super::solve`] and returns the same
/// [`Solution`], whose `stats` are [`RadauStats::as_stats`].
///
/// # Examples
///
/// Robertson's chemical kinetics (Hairer & Wanner II, §IV.1, Eq. 1.4), stiff with rate
/// constants spread over nine decades; the three concentrations sum to 1 throughout:
///
/// ```
/// use nalgebra::{SMatrix, SVector};
/// use parastab_core::integrate::{solve_radau, Options, RadauControl, WithJacobian};
///
/// type V = SVector<f64, 3>;
/// let mut robertson = WithJacobian {
///     rhs: |_t: f64, y: &V, dy: &mut V| {
///         dy[0] = -0.04 * y[0] + 1e4 * y[1] * y[2];
///         dy[2] = 3e7 * y[1] * y[1];
///         dy[1] = -dy[0] - dy[2];
///     },
///     jacobian: |_t: f64, y: &V, j: &mut SMatrix<f64, 3, 3>| {
///         *j = SMatrix::<f64, 3, 3>::new(
///             -0.04, 1e4 * y[2], 1e4 * y[1],
///             0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1],
///             0.0, 6e7 * y[1], 0.0,
///         );
///     },
/// };
/// let options = Options {
///     atol_per_component: Some(vec![1e-8, 1e-14, 1e-8]),
///     ..Options::with_tolerances(1e-8, 1e-8)
/// };
/// let y0 = V::new(1.0, 0.0, 0.0);
/// let sol = solve_radau(&mut robertson, (0.0, 40.0), y0, &options, &RadauControl::default(), &mut [])?;
/// // The reference value y1(40) = 0.7158270687193433 (Hairer & Wanner II, §IV.10).
/// assert!((sol.y_final[0] - 0.715_827_068_719_343_3).abs() < 1e-6);
/// assert!((sol.y_final.sum() - 1.0).abs() < 1e-12);
/// # Ok::<(), parastab_core::integrate::IntegrateError>(())
/// ```
///
/// # Errors
///
/// [`IntegrateError::InvalidInput`] for an input out of range (also for
/// `options.adaptive = false` and for a problem with [`OdeProblem::WANTS_STEPS`]), otherwise
/// the reason the integration could not reach tf. A non-finite Jacobian at an accepted
/// state is [`IntegrateError::NonFinite`]; an iteration matrix that stays singular as the
/// step halves ends in [`IntegrateError::StepSizeUnderflow`]. Nothing panics on bad input.
pub fn solve_radau<P, const N: usize>(
    problem: &mut P,
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    control: &RadauControl,
    events: &mut [Event<'_, N>],
) -> Result<Solution<N>, IntegrateError>
where
    P: StiffProblem<N>,
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    solve_radau_with_stats(
        problem,
        t_span,
        y0,
        options,
        control,
        events,
        |_: &mut P, _, _| {},
    )
    .0
}

/// [`solve_radau`], calling `observer(problem, t, y)` at t0, after every accepted step and
/// at the terminal event if one stops the integration (as [`super::solve_with_observer`]),
/// and returning the work counters also when the integration fails.
pub fn solve_radau_with_stats<P, O, const N: usize>(
    problem: &mut P,
    t_span: (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    control: &RadauControl,
    events: &mut [Event<'_, N>],
    mut observer: O,
) -> (Result<Solution<N>, IntegrateError>, RadauStats)
where
    P: StiffProblem<N>,
    O: FnMut(&mut P, f64, &SVector<f64, N>),
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let mut stats = RadauStats::default();
    let checked = validate_options::<N>(options)
        .and_then(|atol| {
            validate_run(t_span, &y0, options, events)?;
            control.validate()?;
            if !options.adaptive {
                return Err(ParamError::Inconsistent(
                    "the Radau solver always controls its step; adaptive = false is for \
                     DOPRI5 only"
                        .to_owned(),
                ));
            }
            if P::WANTS_STEPS {
                return Err(ParamError::Inconsistent(
                    "the Radau solver does not pass its steps to the problem (WANTS_STEPS); \
                     use the explicit solver for a delay problem"
                        .to_owned(),
                ));
            }
            Ok(atol)
        })
        .map_err(IntegrateError::from);
    let atol = match checked {
        Ok(atol) => atol,
        Err(e) => return (Err(e), stats),
    };
    let result = radau(
        problem,
        t_span,
        y0,
        options,
        control,
        events,
        &mut observer,
        &atol,
        &mut stats,
    );
    (
        result.map(|mut s| {
            s.stats = stats.as_stats();
            s
        }),
        stats,
    )
}

/// The integration proper, on checked input.
fn radau<P, O, const N: usize>(
    problem: &mut P,
    (t0, tf): (f64, f64),
    y0: SVector<f64, N>,
    options: &Options,
    control: &RadauControl,
    events: &mut [Event<'_, N>],
    observer: &mut O,
    atol: &SVector<f64, N>,
    stats: &mut RadauStats,
) -> Result<Solution<N>, IntegrateError>
where
    P: StiffProblem<N>,
    O: FnMut(&mut P, f64, &SVector<f64, N>),
    Const<N>: DimMin<Const<N>, Output = Const<N>>,
{
    let zero = SVector::<f64, N>::zeros();
    let (gamma, alph, beta) = eigenvalues();
    let nit = control.max_newton;
    let thet = control.jacobian_reuse;
    let (quot1, quot2) = control.keep_step;
    let safe = options.control.safety;
    let (facr, facl) = (1.0 / options.control.fac_max, 1.0 / options.control.fac_min);
    let cfac = safe * (1 + 2 * nit) as f64;
    // radau5's transformed tolerances: the error estimate is of lower order than the
    // method, so the user's tolerance is mapped onto the one that gives about its accuracy.
    let rtol = 0.1 * options.rtol.powf(2.0 / 3.0);
    let atol = atol * (rtol / options.rtol);
    let fnewt = control
        .newton_tol
        .unwrap_or_else(|| (10.0 * UROUND / rtol).max(0.03f64.min(rtol.sqrt())));
    let scale = |y: &SVector<f64, N>| atol + y.abs() * rtol;
    let t_eval: &[f64] = match &options.output {
        Output::Times(times) => times,
        _ => &[],
    };
    let hmax = options.max_step.min(tf - t0);

    let mut t = t0;
    let mut y = y0;
    let mut f0 = zero;
    problem.rhs(t0, &y0, &mut f0);
    stats.nfev += 1;
    if !f0.iter().all(|x| x.is_finite()) {
        return Err(IntegrateError::NonFinite { t: t0 });
    }

    let (mut out_t, mut out_y, mut next_eval) = start_output(&options.output, t_eval, t0, &y0);
    observer(problem, t0, &y0);
    let mut g_old: Vec<f64> = events.iter_mut().map(|e| (e.function)(t0, &y0)).collect();
    let mut counts = vec![0usize; events.len()];
    let mut hits: Vec<Vec<EventHit<N>>> = vec![Vec::new(); events.len()];
    let mut found: Vec<(f64, usize)> = Vec::new();
    let mut dense_steps = Vec::new();

    // The step's end where it must land exactly (tf or a breaking point), if it does.
    let fit = |problem: &P, t: f64, h: f64, slack: f64| -> (f64, Option<f64>) {
        let stop = problem.next_break(t).min(tf);
        if t + h * slack >= stop {
            (stop - t, Some(stop))
        } else {
            (h, None)
        }
    };
    let (mut h, mut target) = fit(
        problem,
        t0,
        options.first_step.unwrap_or(1e-6).min(hmax),
        1.0001,
    );
    let mut h_old = h;
    let mut h_opt = h;
    let mut scal = scale(&y);
    let mut jac = SMatrix::<f64, N, N>::zeros();
    let mut factors: Option<Factors<N>> = None;
    let mut caljac = false;
    let mut first = true;
    let mut reject = false;
    let mut faccon = 1.0f64;
    let mut theta;
    let mut h_acc = 0.0f64;
    let mut err_acc = 0.0f64;
    let mut previous: Option<Collocation<N>> = None;
    let mut nonfinite_streak = 0u32;
    let mut next = Next::Jacobian;

    loop {
        if options.interrupt.is_set() {
            return Err(IntegrateError::Interrupted { t });
        }
        if next == Next::Jacobian {
            problem.jacobian(t, &y, &mut jac);
            stats.njev += 1;
            caljac = true;
            if !jac.iter().all(|x| x.is_finite()) {
                return Err(IntegrateError::NonFinite { t });
            }
        }
        // An abandoned step (radau5's label 78, and a too slow Newton iteration): shrink
        // it by `factor` and refactor, with a fresh Jacobian unless this one is.
        let abandon = |h: &mut f64, factor: f64, target: &mut Option<f64>, reject: &mut bool| {
            *h *= factor;
            *target = None;
            *reject = true;
            if caljac {
                Next::Factor
            } else {
                Next::Jacobian
            }
        };
        if next != Next::Step {
            factors = Factors::new(&jac, gamma / h, alph / h, beta / h);
            stats.n_lu += 1;
        }
        if stats.n_steps >= options.max_steps {
            return Err(IntegrateError::MaxStepsReached {
                t,
                steps: stats.n_steps,
            });
        }
        stats.n_steps += 1;
        if h.is_nan() || 0.1 * h.abs() <= t.abs() * UROUND {
            if nonfinite_streak > 0 {
                return Err(IntegrateError::NonFinite { t });
            }
            return Err(IntegrateError::StepSizeUnderflow { t, h });
        }
        let Some(lu) = factors.as_ref() else {
            next = abandon(&mut h, 0.5, &mut target, &mut reject);
            continue;
        };
        let (fac1, alphn, betan) = (gamma / h, alph / h, beta / h);
        let t_new = target.unwrap_or(t + h);

        // Starting values: the previous step's collocation polynomial extrapolated.
        let mut z = [zero; 3];
        let mut w = [zero; 3];
        if let (false, Some(prev)) = (first, &previous) {
            let c3q = h / h_old;
            for (zi, c) in z.iter_mut().zip([C1, C2, 1.0]) {
                *zi = prev.increment(c * c3q);
            }
            w = transform_inverse(&z);
        }

        // The simplified Newton iteration on the transformed stages w = T⁻¹z.
        faccon = faccon.max(UROUND).powf(0.8);
        theta = thet;
        let mut newt = 0;
        let mut dynold = 0.0f64;
        let mut thqold = 0.0f64;
        let mut finite_stages = true;
        let mut shrink = 0.5;
        let converged = loop {
            if newt >= nit {
                break false;
            }
            let mut fz = [zero; 3];
            for (i, c) in [C1, C2, 1.0].into_iter().enumerate() {
                problem.rhs(t + c * h, &(y + z[i]), &mut fz[i]);
            }
            stats.nfev += 3;
            if !fz.iter().all(|v| v.iter().all(|x| x.is_finite())) {
                finite_stages = false;
                break false;
            }
            let a = transform_inverse(&fz);
            let mut dz1 = a[0] - w[0] * fac1;
            let dz2 = a[1] - w[1] * alphn + w[2] * betan;
            let dz3 = a[2] - w[2] * alphn - w[1] * betan;
            lu.real.solve_mut(&mut dz1);
            let mut dzc = SVector::<Complex<f64>, N>::from_fn(|i, _| Complex::new(dz2[i], dz3[i]));
            lu.complex.solve_mut(&mut dzc);
            let dz = [dz1, dzc.map(|c| c.re), dzc.map(|c| c.im)];
            stats.n_newton += 1;
            newt += 1;
            let dyno = ((dz
                .iter()
                .map(|d| d.component_div(&scal).norm_squared())
                .sum::<f64>())
                / (3 * N) as f64)
                .sqrt();
            if !dyno.is_finite() {
                finite_stages = false;
                break false;
            }
            if newt > 1 && newt < nit {
                let thq = dyno / dynold;
                theta = if newt == 2 {
                    thq
                } else {
                    (thq * thqold).sqrt()
                };
                thqold = thq;
                if theta < 0.99 {
                    faccon = theta / (1.0 - theta);
                    let dyth = faccon * dyno * theta.powi((nit - 1 - newt) as i32) / fnewt;
                    if dyth >= 1.0 {
                        // It would not converge within max_newton: a shorter step now.
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        shrink = 0.8 * qnewt.powf(-1.0 / (4.0 + (nit - 1 - newt) as f64));
                        break false;
                    }
                } else {
                    break false;
                }
            }
            dynold = dyno.max(UROUND);
            for (wi, di) in w.iter_mut().zip(&dz) {
                *wi += di;
            }
            z = transform(&w);
            if faccon * dyno <= fnewt {
                break true;
            }
        };
        if !converged {
            if finite_stages {
                nonfinite_streak = 0;
            } else {
                nonfinite_streak += 1;
                if nonfinite_streak > MAX_NONFINITE_RETRIES {
                    return Err(IntegrateError::NonFinite { t });
                }
            }
            next = abandon(&mut h, shrink, &mut target, &mut reject);
            continue;
        }

        // The error estimate (radau5's ESTRAD).
        let f2 = z[0] * (DD1 / h) + z[1] * (DD2 / h) + z[2] * (DD3 / h);
        let mut e = f2 + f0;
        lu.real.solve_mut(&mut e);
        let mut err = rms(&e, &scal).max(1e-10);
        if err >= 1.0 && (first || reject) {
            let mut f1 = zero;
            problem.rhs(t, &(y + e), &mut f1);
            stats.nfev += 1;
            e = f1 + f2;
            lu.real.solve_mut(&mut e);
            err = rms(&e, &scal).max(1e-10);
        }
        if !err.is_finite() {
            nonfinite_streak += 1;
            if nonfinite_streak > MAX_NONFINITE_RETRIES {
                return Err(IntegrateError::NonFinite { t });
            }
            next = abandon(&mut h, shrink, &mut target, &mut reject);
            continue;
        }
        nonfinite_streak = 0;

        let fac = safe.min(cfac / (newt + 2 * nit) as f64);
        let mut quot = (err.powf(0.25) / fac).clamp(facr, facl);
        let mut h_new = h / quot;
        if err >= 1.0 {
            reject = true;
            target = None;
            if first {
                h *= 0.1;
            } else {
                h = h_new;
            }
            if stats.n_accepted >= 1 {
                stats.n_rejected += 1;
            }
            next = if caljac { Next::Factor } else { Next::Jacobian };
            continue;
        }

        // Accepted.
        first = false;
        stats.n_accepted += 1;
        if control.predictive {
            if stats.n_accepted > 1 {
                let facgus =
                    ((h_acc / h) * (err * err / err_acc).powf(0.25) / safe).clamp(facr, facl);
                quot = quot.max(facgus);
                h_new = h / quot;
            }
            h_acc = h;
            err_acc = err.max(1e-2);
        }
        let t_old = t;
        let y_new = y + z[2];
        let poly = Collocation::new((t_old, t_new), h, y_new, &z);
        h_old = h;
        previous = Some(poly);
        let last = target == Some(tf);

        // Events in (t_old, t_new], on the collocation polynomial.
        found.clear();
        for (i, event) in events.iter_mut().enumerate() {
            let g_new = (event.function)(t_new, &y_new);
            if event.direction.crosses(g_old[i], g_new) {
                let t_root = if g_new == 0.0 {
                    t_new
                } else {
                    let g = &mut event.function;
                    brent(|s| g(s, &poly.eval(s)), t_old, g_old[i], t_new, g_new)
                };
                found.push((t_root, i));
            }
            g_old[i] = g_new;
        }
        let mut terminal = None;
        if !found.is_empty() {
            found.sort_by(|a, b| a.0.total_cmp(&b.0));
            for &(t_root, i) in &found {
                let y_root = if t_root < t_new {
                    poly.eval(t_root)
                } else {
                    y_new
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
        let (t_end, y_end) = match terminal {
            Some((_, t_root, mut y_root)) => {
                problem.project(t_root, &mut y_root);
                (t_root, y_root)
            }
            None => {
                let mut projected = y_new;
                problem.project(t_new, &mut projected);
                (t_new, projected)
            }
        };
        while next_eval < t_eval.len() && t_eval[next_eval] <= t_end {
            let te = t_eval[next_eval];
            let ye = if te < t_new {
                let mut ye = poly.eval(te);
                problem.project(te, &mut ye);
                ye
            } else {
                y_end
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
            dense_steps.push(poly.parts());
        }
        t = t_end;
        y = y_end;
        scal = scale(&y);
        observer(problem, t, &y);
        caljac = false;

        h_new = h_new.min(hmax);
        if terminal.is_some() || last {
            if matches!(options.output, Output::Final) {
                out_t.push(t_end);
                out_y.push(y_end);
            }
            let dense = if options.dense_output {
                let parts = DenseParts {
                    t_span: (t0, t_end),
                    steps: dense_steps,
                };
                Some(DenseSolution::from_parts(parts)?)
            } else {
                None
            };
            return Ok(Solution {
                status: match terminal {
                    Some((event, _, _)) => Status::TerminalEvent { event },
                    None => Status::Success,
                },
                t: out_t,
                y: out_y,
                t_final: t_end,
                y_final: y_end,
                events: hits,
                stats: stats.as_stats(),
                h_next: if last { h_opt } else { h_new },
                dense,
            });
        }

        problem.rhs(t, &y, &mut f0);
        stats.nfev += 1;
        if !f0.iter().all(|x| x.is_finite()) {
            return Err(IntegrateError::NonFinite { t });
        }
        h_opt = h.min(h_new);
        if reject {
            h_new = h_new.min(h);
        }
        reject = false;
        let (h_fit, landing) = fit(problem, t, h_new, 1.0 / quot1);
        let keep = theta <= thet;
        if landing.is_some() {
            h = h_fit;
            target = landing;
            next = if keep { Next::Factor } else { Next::Jacobian };
        } else {
            target = None;
            let qt = h_new / h;
            next = if keep && (quot1..=quot2).contains(&qt) {
                Next::Step
            } else {
                h = h_new;
                if keep {
                    Next::Factor
                } else {
                    Next::Jacobian
                }
            };
        }
    }
}

/// z = T w, per component (T's third row is (T31, 1, 0)).
#[inline]
fn transform<const N: usize>(w: &[SVector<f64, N>; 3]) -> [SVector<f64, N>; 3] {
    [
        w[0] * T11 + w[1] * T12 + w[2] * T13,
        w[0] * T21 + w[1] * T22 + w[2] * T23,
        w[0] * T31 + w[1],
    ]
}

/// w = T⁻¹ z, per component.
#[inline]
fn transform_inverse<const N: usize>(z: &[SVector<f64, N>; 3]) -> [SVector<f64, N>; 3] {
    [
        z[0] * TI11 + z[1] * TI12 + z[2] * TI13,
        z[0] * TI21 + z[1] * TI22 + z[2] * TI23,
        z[0] * TI31 + z[1] * TI32 + z[2] * TI33,
    ]
}

#[cfg(test)]
#[path = "stiff_tests.rs"]
mod tests;
