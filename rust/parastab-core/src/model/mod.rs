//! The two-body right-hand side: 21 dimensionless equations of motion plus the trajectory
//! (docs/theory.md §1; Eqs. 1, 3, 8, 12, 16, 17).
//!
//! Wolf's model is one composition of parts, each its own module, so that a sibling can
//! stand in for any of them: the attitude kinematics ([`attitude`], Euler angles), the riser
//! ([`riser`], rigid), the air ([`air`]: still, a uniform wind or a field of winds and
//! gusts, met by each body at its own centre of pressure) and the aerodynamics
//! ([`aerodynamics`], quasi-steady). The state layout is data ([`layout`]).
//!
//! Generic over the scalar: `f64` for integration, dual numbers for exact Jacobians, SIMD
//! lanes for ensembles. Branches are written as lane selects so one source serves all.

use nalgebra::{convert, RealField, SMatrix, SVector, SimdRealField, Vector3};
use num_dual::Dual64;

use crate::params::System;

pub mod aerodynamics;
pub mod air;
pub mod attitude;
mod bodies;
mod constants;
pub(crate) mod lag;
pub mod layout;
pub mod riser;
mod scalar;
pub mod turbulence;

#[cfg(test)]
use aerodynamics::aero_force;
pub use aerodynamics::aero_force_shifted;
pub(crate) use aerodynamics::Aerodynamics;
use air::{Air, AirModel, FieldAir, StillAir, WindConstants};
pub use attitude::direction_cosines;
pub(crate) use attitude::{Attitude, Euler, Quaternion};
use bodies::{BodyState, Motion, ParachuteConstants, PayloadConstants};
use constants::constants;
pub(crate) use lag::Given;
use lag::{FirstOrder, LagConstants, Lagging, QuasiSteady};
use layout::at;
pub use layout::{
    Block, Blocks, Layout, EULER_RIGID, EULER_RIGID_LAGGED, QUAT_RIGID, QUAT_RIGID_LAGGED,
};
use riser::project_velocities;
pub use riser::{constraint_residual, project_onto_constraint};
use riser::{RigidLine, RigidRiserConstants};
pub use scalar::ModelScalar;

/// The layout of the model: Euler angles and a rigid riser.
pub const LAYOUT: Layout = EULER_RIGID;

/// Where the lag states of [`EULER_RIGID_LAGGED`] start.
const EULER_LAGS: [usize; 2] = [at::LAG1, at::LAG3];
/// Where the lag states of [`layout::QUAT_RIGID_LAGGED`] start.
const QUAT_LAGS: [usize; 2] = [layout::qat::LAG1, layout::qat::LAG3];
/// A model without lag states.
const NO_LAGS: [usize; 2] = [usize::MAX; 2];

/// Number of states: 21 of motion and attitude, then the parachute CG position.
pub const N_STATES: usize = at::N_STATES;

/// Number of states with first-order lags ([`EULER_RIGID_LAGGED`]).
pub const N_LAGGED: usize = at::N_LAGGED;

/// Number of states with quaternion attitudes ([`QUAT_RIGID`]).
pub const N_QUAT: usize = layout::qat::N_STATES;

/// Number of states with quaternion attitudes and first-order lags ([`QUAT_RIGID_LAGGED`]).
pub const N_QUAT_LAGGED: usize = layout::qat::N_LAGGED;

/// Number of states that the motion itself depends on in still air or a wind that does not
/// vary in space (the position is then an output); in a wind that does
/// ([`AirModel::varies_in_space`]) it depends on all [`N_STATES`] (see [`jacobian_full`]).
pub const N_DYNAMIC: usize = LAYOUT.n_dynamic;

/// A state vector, ordered as its model's layout: Wolf's model's by default.
pub type State<T, const N: usize = N_STATES> = SVector<T, N>;

/// The state names, in order: body velocities, angular velocities, Euler angles, position.
pub const STATE_NAMES: [&str; N_STATES] = {
    let mut names = [""; N_STATES];
    let mut i = 0;
    while i < N_STATES {
        names[i] = LAYOUT.names[i];
        i += 1;
    }
    names
};

/// Indices of the Euler angles (ψ, θ, φ) of body j = 1, 2, 3 in the state vector.
pub const EULER: [usize; 3] = at::ATTITUDE;

/// A model of the system's motion: its state layout, its right-hand side at any time in any
/// scalar, and the manifold its states keep.
pub trait Dynamics<const N: usize> {
    /// What each state is.
    fn layout(&self) -> &'static Layout;

    /// dy/dt* at time `t` and state `y`, with the outputs the integrator observes (the
    /// riser force).
    fn rhs<T>(&self, t: T, y: &State<T, N>) -> Derivative<T, N>
    where
        T: ModelScalar,
        T::Element: RealField + Copy;

    /// Move `y` back onto the manifold the motion keeps (the riser constraint), after a
    /// step whose error let it drift.
    fn project(&self, y: &mut State<f64, N>);

    /// The first time after `t` that a step must end on exactly: a delay's breaking
    /// points ([`crate::integrate::OdeProblem::next_break`]).
    fn next_break(&self, _t: f64) -> f64 {
        f64::INFINITY
    }

    /// Whether the model reads its own past ([`Self::accepted`]).
    const WANTS_STEPS: bool = false;

    /// An accepted step's interpolant: a delay's history.
    fn accepted(&self, _step: &crate::integrate::DenseStep<N>) {}
}

/// The derivative of the state and the riser force f, the paper's C_T2 c1².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Derivative<T: SimdRealField, const N: usize = N_STATES> {
    /// dy/dt*, ordered as the model's layout.
    pub dy: SVector<T, N>,
    /// The riser force f = F2/(½ ρ C0² A1): tension when positive.
    pub riser_force: T,
}

/// The right-hand side of the dimensionless equations (Eqs. 1, 3, 4c, 12a–i; docs/theory.md
/// §1.7) and the riser force.
///
/// Each body acceleration is affine in f. Substituting them into the differentiated riser
/// constraint (Eq. 8; docs/theory.md §1.8) gives three linear equations in (q2', p2', f). Written in the
/// riser's axes that 3×3 system is triangular, so it is solved by substitution.
///
/// The unknown is φ = f − f0, f0 = C_T1(0) − r1g CT0, and every force is grouped into terms
/// that vanish in steady descent (axial loads shifted by C_T(0), gravity and riser as
/// B33 − 1, BR3 − 1, BS3 − 1), so the reference state gives exactly zero. What is left is
/// the payload's constant imbalance ε = (r1g + r3g) CT0 − (C_T1(0) + rA C_T3(0)), zero for
/// a valid system. The reference implementation groups its terms the same way.
pub fn rhs<T>(system: &System, y: &State<T>) -> Derivative<T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    Model::new(system).rhs(y)
}

constants! {
    /// The per-system constants of [`rhs`], in the scalar of evaluation (one value, or one
    /// per SIMD lane): each part's own.
    parts pub(crate) struct Constants {
        parachute: ParachuteConstants,
        payload: PayloadConstants,
        riser: RigidRiserConstants,
        wind: WindConstants,
        lag: LagConstants,
    }
}

impl Constants<f64> {
    pub(crate) fn new(system: &System) -> Self {
        Self {
            parachute: ParachuteConstants::new(system),
            payload: PayloadConstants::new(system),
            riser: RigidRiserConstants::new(system),
            wind: WindConstants::new(&system.air),
            lag: LagConstants::new(&system.lag),
        }
    }
}

impl<T: Copy> Constants<T> {
    /// r1, r2, r3: the lengths the riser constraint joins.
    pub(crate) fn constraint_lengths(&self) -> [T; 3] {
        [self.parachute.r1, self.riser.r2, self.payload.r3]
    }
}

/// A system prepared for repeated evaluation: the per-system constants of [`rhs`] computed
/// once. Integrators hold one of these.
#[derive(Debug, Clone, Copy)]
pub struct Model<'a> {
    system: &'a System,
    constants: Constants<f64>,
}

impl<'a> Model<'a> {
    /// Prepare `system`.
    pub fn new(system: &'a System) -> Self {
        Self {
            system,
            constants: Constants::new(system),
        }
    }

    /// The system it evaluates.
    pub fn system(&self) -> &'a System {
        self.system
    }

    /// [`rhs`] at `y` and time 0 (any time, for air that does not change with time).
    pub fn rhs<T>(&self, y: &State<T>) -> Derivative<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.rhs_at(T::zero(), y)
    }

    /// The right-hand side at time `t` and state `y`.
    pub fn rhs_at<T>(&self, t: T, y: &State<T>) -> Derivative<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.evaluate_with::<T, Euler, N_STATES, false>(&EULER_RIGID.at, NO_LAGS, t, y)
    }

    /// The right-hand side in the layout of N states with blocks at `at`, the attitude
    /// carried as `K`, with first-order lags if `LAGGED` (whose states start at `lags`),
    /// quasi-steady otherwise.
    #[inline]
    fn evaluate_with<T, K, const N: usize, const LAGGED: bool>(
        &self,
        at: &Blocks,
        lags: [usize; 2],
        t: T,
        y: &State<T, N>,
    ) -> Derivative<T, N>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
        K: Attitude<T>,
    {
        let k = self.constants.map(&|x| -> T { convert(x) });
        let air = &self.system.air;
        let (parachute, payload) = (&self.system.parachute, &self.system.payload);
        if LAGGED {
            let lag = first_order_at(&k.lag, lags);
            by_air::<T, K, _, _, N>(at, air, &k, parachute, payload, &lag, t, y)
        } else {
            by_air::<T, K, _, _, N>(at, air, &k, parachute, payload, &QuasiSteady, t, y)
        }
    }
}

impl Model<'_> {
    /// The right-hand side with each lagged body's ξ given (a pure delay's, read from the
    /// history; [`crate::delay`]).
    #[inline]
    pub(crate) fn rhs_given<T>(&self, t: T, y: &State<T>, lag: &Given<T>) -> Derivative<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        let k = self.constants.map(&|x| -> T { convert(x) });
        let (parachute, payload) = (&self.system.parachute, &self.system.payload);
        let air = &self.system.air;
        by_air::<T, Euler, _, _, N_STATES>(&LAYOUT.at, air, &k, parachute, payload, lag, t, y)
    }
}

/// The first-order lags of `k`, with their states where [`EULER_RIGID_LAGGED`] has them.
#[inline(always)]
pub(crate) fn first_order<T>(k: &LagConstants<T>) -> FirstOrder<'_, T> {
    FirstOrder {
        k,
        start: [at::LAG1, at::LAG3],
    }
}

/// The first-order lags of `k`, with their states at `start` (the parachute's, the
/// payload's).
#[inline(always)]
pub(crate) fn first_order_at<T>(k: &LagConstants<T>, start: [usize; 2]) -> FirstOrder<'_, T> {
    FirstOrder { k, start }
}

/// [`evaluate`] in the scalar system's air: one arm per kind of air, each compiled for it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn by_air<T, K, A, G, const N: usize>(
    at: &Blocks,
    air: &AirModel,
    k: &Constants<T>,
    parachute: &A,
    payload: &A,
    lag: &G,
    t: T,
    y: &State<T, N>,
) -> Derivative<T, N>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    A: Aerodynamics<T> + ?Sized,
    G: Lagging<T>,
    K: Attitude<T>,
{
    match air {
        AirModel::Still => {
            evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &StillAir, lag, t, y)
        }
        AirModel::Uniform(_) => {
            let air = k.wind.uniform();
            evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
        }
        AirModel::Field(field) => {
            let air = FieldAir(field);
            evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
        }
    }
}

/// Wolf's model with first-order lags on the crossflow (docs/theory.md §5.2), in the layout
/// [`EULER_RIGID_LAGGED`]: a body with τ = 0 is quasi-steady, and its two lag states stay
/// put.
#[derive(Debug, Clone, Copy)]
pub struct LaggedModel<'a>(Model<'a>);

impl<'a> LaggedModel<'a> {
    /// Prepare `system`, with its lags.
    pub fn new(system: &'a System) -> Self {
        Self(Model::new(system))
    }

    /// The system it evaluates.
    pub fn system(&self) -> &'a System {
        self.0.system
    }

    /// Wolf's model of the same system, which reads the first 24 states.
    pub fn quasi_steady(&self) -> &Model<'a> {
        &self.0
    }
}

impl Dynamics<N_LAGGED> for LaggedModel<'_> {
    fn layout(&self) -> &'static Layout {
        &EULER_RIGID_LAGGED
    }

    #[inline]
    fn rhs<T>(&self, t: T, y: &State<T, N_LAGGED>) -> Derivative<T, N_LAGGED>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.0
            .evaluate_with::<T, Euler, N_LAGGED, true>(&LAYOUT.at, EULER_LAGS, t, y)
    }

    fn project(&self, y: &mut State<f64, N_LAGGED>) {
        project(&self.0.constants, y);
    }
}

/// Wolf's model with a unit quaternion per body instead of Euler angles (model.md §8;
/// docs/theory.md §6), in the layout [`QUAT_RIGID`]: the same equations, the direction
/// cosines and their kinematics from the quaternions, so it has no singularity. Its
/// projection divides each quaternion by its norm after every accepted step.
#[derive(Debug, Clone, Copy)]
pub struct QuatModel<'a>(Model<'a>);

impl<'a> QuatModel<'a> {
    /// Prepare `system`.
    pub fn new(system: &'a System) -> Self {
        Self(Model::new(system))
    }

    /// The system it evaluates.
    pub fn system(&self) -> &'a System {
        self.0.system
    }
}

impl Dynamics<N_QUAT> for QuatModel<'_> {
    fn layout(&self) -> &'static Layout {
        &QUAT_RIGID
    }

    #[inline]
    fn rhs<T>(&self, t: T, y: &State<T, N_QUAT>) -> Derivative<T, N_QUAT>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.0
            .evaluate_with::<T, Quaternion, N_QUAT, false>(&QUAT_RIGID.at, NO_LAGS, t, y)
    }

    fn project(&self, y: &mut State<f64, N_QUAT>) {
        project_form::<f64, Quaternion, N_QUAT>(&self.0.constants, &QUAT_RIGID.at, y);
    }
}

/// [`QuatModel`] with first-order lags, in the layout [`QUAT_RIGID_LAGGED`], as
/// [`LaggedModel`] is Wolf's with them.
#[derive(Debug, Clone, Copy)]
pub struct QuatLaggedModel<'a>(Model<'a>);

impl<'a> QuatLaggedModel<'a> {
    /// Prepare `system`, with its lags.
    pub fn new(system: &'a System) -> Self {
        Self(Model::new(system))
    }

    /// The system it evaluates.
    pub fn system(&self) -> &'a System {
        self.0.system
    }
}

impl Dynamics<N_QUAT_LAGGED> for QuatLaggedModel<'_> {
    fn layout(&self) -> &'static Layout {
        &QUAT_RIGID_LAGGED
    }

    #[inline]
    fn rhs<T>(&self, t: T, y: &State<T, N_QUAT_LAGGED>) -> Derivative<T, N_QUAT_LAGGED>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.0
            .evaluate_with::<T, Quaternion, N_QUAT_LAGGED, true>(&QUAT_RIGID.at, QUAT_LAGS, t, y)
    }

    fn project(&self, y: &mut State<f64, N_QUAT_LAGGED>) {
        project_form::<f64, Quaternion, N_QUAT_LAGGED>(&self.0.constants, &QUAT_RIGID.at, y);
    }
}

/// The state of the quaternion layout (27 states, or 31 with lags) of the Euler state `y`
/// (24, or 28): each body's Euler angles as its unit quaternion
/// ([`attitude::quaternion_from_euler`]), every other state as it is.
///
/// # Panics
///
/// Unless N = M + 3 and M is [`N_STATES`] or [`N_LAGGED`].
pub fn quaternion_state<const M: usize, const N: usize>(y: &State<f64, M>) -> State<f64, N> {
    assert!(N == M + 3 && (M == N_STATES || M == N_LAGGED), "{M} -> {N}");
    let (e, q) = (&EULER_RIGID.at, &QUAT_RIGID.at);
    let mut out = State::<f64, N>::zeros();
    out.fixed_rows_mut::<12>(0)
        .copy_from(&y.fixed_rows::<12>(0));
    for j in 0..3 {
        let a = e.attitude[j];
        let quat = attitude::quaternion_from_euler(y[a], y[a + 1], y[a + 2]);
        for (i, v) in quat.into_iter().enumerate() {
            out[q.attitude[j] + i] = v;
        }
    }
    for i in e.position..M {
        out[i + 3] = y[i];
    }
    out
}

/// The Euler state (24, or 28 with lags) of the quaternion state `y` (27, or 31): each
/// body's Euler angles derived from its quaternion ([`attitude::euler_from_quaternion`]; θ
/// in [−90°, 90°], ψ and φ in (−180°, 180°]), every other state as it is.
///
/// # Panics
///
/// Unless N = M + 3 and M is [`N_STATES`] or [`N_LAGGED`].
pub fn euler_state<const N: usize, const M: usize>(y: &State<f64, N>) -> State<f64, M> {
    assert!(N == M + 3 && (M == N_STATES || M == N_LAGGED), "{N} -> {M}");
    let (e, q) = (&EULER_RIGID.at, &QUAT_RIGID.at);
    let mut out = State::<f64, M>::zeros();
    out.fixed_rows_mut::<12>(0)
        .copy_from(&y.fixed_rows::<12>(0));
    for j in 0..3 {
        let b = q.attitude[j];
        let (psi, theta, phi) =
            attitude::euler_from_quaternion([y[b], y[b + 1], y[b + 2], y[b + 3]]);
        let a = e.attitude[j];
        (out[a], out[a + 1], out[a + 2]) = (psi, theta, phi);
    }
    for i in e.position..M {
        out[i] = y[i + 3];
    }
    out
}

/// A lagged state with each lag settled on its crossflow, ξ = χ (docs/theory.md §5.2), from
/// Wolf's 24 states `y` at time `t`: where a run starts unless it is given the lag states.
pub fn settled_lags(system: &System, t: f64, y: &State<f64>) -> State<f64, N_LAGGED> {
    let mut full = State::<f64, N_LAGGED>::zeros();
    full.fixed_rows_mut::<N_STATES>(0).copy_from(y);
    let [chi1, chi3] = crossflows(system, t, y);
    (full[at::LAG1], full[at::LAG1 + 1]) = (chi1[0], chi1[1]);
    (full[at::LAG3], full[at::LAG3 + 1]) = (chi3[0], chi3[1]);
    full
}

impl Dynamics<N_STATES> for Model<'_> {
    fn layout(&self) -> &'static Layout {
        &LAYOUT
    }

    #[inline]
    fn rhs<T>(&self, t: T, y: &State<T>) -> Derivative<T>
    where
        T: ModelScalar,
        T::Element: RealField + Copy,
    {
        self.rhs_at(t, y)
    }

    fn project(&self, y: &mut State<f64>) {
        project(&self.constants, y);
    }
}

/// Each attitude onto its manifold, then the velocities onto the riser constraint, in any
/// scalar: the projection hook of every [`Model`] and SIMD ensemble.
pub(crate) fn project<T, const N: usize>(k: &Constants<T>, y: &mut State<T, N>)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
{
    project_form::<T, Euler, N>(k, &LAYOUT.at, y);
}

/// [`project`] for the attitude carried as `K`, with the blocks at `at`.
#[inline]
pub(crate) fn project_form<T, K, const N: usize>(k: &Constants<T>, at: &Blocks, y: &mut State<T, N>)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    K: Attitude<T>,
{
    for s in at.attitude {
        K::project(&mut y.as_mut_slice()[s..s + K::LEN]);
    }
    project_velocities::<T, K, N>(at, k.constraint_lengths(), y);
}

/// Body `j`'s rows of dy/dt* (0: the parachute, 1: the payload) at riser force f0 + φ.
#[inline(always)]
fn write_body<T, K>(
    d: &mut [T],
    motion: &Motion<T>,
    body: &BodyState<T>,
    frame: &K::Frame,
    phi: T,
    at: &Blocks,
    j: usize,
) where
    T: ModelScalar,
    T::Element: RealField + Copy,
    K: Attitude<T>,
{
    let (acc, (dp, dq)) = motion.at(phi);
    let (v, r) = (at.velocity[j], at.rates[2 * j]);
    (d[v], d[v + 1], d[v + 2]) = (acc.x, acc.y, acc.z);
    (d[r], d[r + 1]) = (dp, dq);
    K::rates(frame, body.p, body.q, &mut d[at.attitude[2 * j]..]);
}

/// [`rhs`] from prepared constants and aerodynamic models, in any scalar: the one
/// composition of the parts that every [`Model`] and SIMD ensemble runs. The attitude is
/// carried as `K`, with the blocks at `at`.
#[inline]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate<T, K, A, W, G, const N: usize>(
    at: &Blocks,
    k: &Constants<T>,
    parachute: &A,
    payload: &A,
    air: &W,
    lag: &G,
    t: T,
    y: &SVector<T, N>,
) -> Derivative<T, N>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    K: Attitude<T>,
    W: Air<T>,
    A: Aerodynamics<T> + ?Sized,
    G: Lagging<T>,
{
    let y = y.as_slice();
    let read = |v: usize, r: usize| BodyState::read(y, v, r);
    let (body1, body3) = (
        read(at.velocity[0], at.rates[0]),
        read(at.velocity[1], at.rates[2]),
    );
    let (frame1, frame3) = (
        K::frame(&y[at.attitude[0]..]),
        K::frame(&y[at.attitude[2]..]),
    );
    let (b1, b3) = (frame1.as_ref(), frame3.as_ref());
    let riser = RigidLine::read::<K>(at, y);
    let riser_axis = riser.axis();
    let br = b1.tr_mul(&riser_axis); // Eq. 5
    let bs = b3.tr_mul(&riser_axis); // Eq. 7

    let (air1, air3) =
        relative_velocities(at, k, air, t, y, [&body1, &body3], [b1, b3], &riser_axis);

    let f0 = k.riser.f0;
    let fa1 = lag.force(0, parachute, k.parachute.ct0, &air1, y);
    let fa3 = lag.force(1, payload, k.payload.ct0, &air3, y);
    let motion1 = bodies::parachute(&k.parachute, fa1, b1, &br, &body1, f0);
    let motion3 = bodies::payload(&k.payload, fa3, b3, &bs, &body3, f0);
    let (phi, rates2) = riser.close(&k.riser, b1, b3, &motion1, &motion3);

    let mut dy = SVector::<T, N>::zeros();
    let d = dy.as_mut_slice();
    write_body::<T, K>(d, &motion1, &body1, &frame1, phi, at, 0);
    write_body::<T, K>(d, &motion3, &body3, &frame3, phi, at, 1);
    (d[at.rates[1]], d[at.rates[1] + 1]) = rates2;
    K::rates(&riser.frame, riser.p, riser.q, &mut d[at.attitude[1]..]);
    let velocity = b1 * body1.velocity; // Eq. 1: over the ground
    let p = at.position;
    (d[p], d[p + 1], d[p + 2]) = (velocity.x, velocity.y, velocity.z);
    lag.rates([&air1, &air3], y, d);
    Derivative {
        dy,
        riser_force: f0 + phi,
    }
}

/// Each body's velocity relative to the air, in its own axes (Eqs. 16, 17): the
/// parachute's at its CG, the payload's at its centre of pressure, +r4 along z3.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn relative_velocities<T, W>(
    at: &Blocks,
    k: &Constants<T>,
    air: &W,
    t: T,
    y: &[T],
    [body1, body3]: [&BodyState<T>; 2],
    [b1, b3]: [&nalgebra::Matrix3<T>; 2],
    riser_axis: &Vector3<T>,
) -> (Vector3<T>, Vector3<T>)
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    W: Air<T>,
{
    let r4 = k.payload.r4;
    let mut air1 = body1.velocity;
    let (u3, v3, w3) = (body3.velocity.x, body3.velocity.y, body3.velocity.z);
    let mut air3 = Vector3::new(u3 + r4 * body3.q, v3 - r4 * body3.p, w3);
    if !W::STILL {
        // Each body meets the wind at its own centre of pressure (docs/theory.md §5.1):
        // the parachute's force acts at its CG, the payload's at r4 along z3 from its CG,
        // which lies at the parachute CG + r1 z1 + r2 z2 + r3 z3. A wind that does not vary
        // in space needs no position but the parachute's.
        let p = at.position;
        let x1 = Vector3::new(y[p], y[p + 1], y[p + 2]);
        let (wind1, wind3) = if air.varies_in_space() {
            let x3 = x1
                + b1.column(2) * k.parachute.r1
                + riser_axis * k.riser.r2
                + b3.column(2) * (k.payload.r3 + r4);
            air.velocities(t, &x1, &x3)
        } else {
            let wind = air.velocity(t, &x1);
            (wind, wind)
        };
        air1 -= b1.tr_mul(&wind1);
        air3 -= b3.tr_mul(&wind3);
    }
    (air1, air3)
}

/// Each body's crossflow χ = (u, v)/c at its centre of pressure at time `t` and state `y`
/// (docs/theory.md §5.2), in `system`'s air: what a lag follows, and what a delay reads of
/// its history. `[parachute, payload]`.
pub fn crossflows(system: &System, t: f64, y: &State<f64>) -> [[f64; 2]; 2] {
    Model::new(system).crossflows(t, y)
}

impl Model<'_> {
    /// [`crossflows`] with the system's constants prepared.
    pub fn crossflows(&self, t: f64, y: &State<f64>) -> [[f64; 2]; 2] {
        let (k, system) = (&self.constants, self.system);
        let at = &LAYOUT.at;
        let y = y.as_slice();
        let read = |v: usize, r: usize| BodyState::read(y, v, r);
        let bodies = [
            read(at.velocity[0], at.rates[0]),
            read(at.velocity[1], at.rates[2]),
        ];
        let frames = [
            <Euler as Attitude<f64>>::frame(&y[at.attitude[0]..]),
            <Euler as Attitude<f64>>::frame(&y[at.attitude[2]..]),
        ];
        let riser_axis = RigidLine::read::<Euler>(at, y).axis();
        let b = [frames[0].as_ref(), frames[1].as_ref()];
        let bodies = [&bodies[0], &bodies[1]];
        let (air1, air3) = match &system.air {
            AirModel::Still => relative_velocities(at, k, &StillAir, t, y, bodies, b, &riser_axis),
            AirModel::Uniform(_) => {
                let air = k.wind.uniform();
                relative_velocities(at, k, &air, t, y, bodies, b, &riser_axis)
            }
            AirModel::Field(field) => {
                relative_velocities(at, k, &FieldAir(field), t, y, bodies, b, &riser_axis)
            }
        };
        [air1, air3].map(|a| aerodynamics::crossflow(a.x, a.y, a.z))
    }
}

/// The exact Jacobian of the first 21 derivatives with respect to the first 21 states
/// (the position does not feed back in still air or a uniform wind), at any state and
/// time 0: [`jacobian_at`] at t = 0.
///
/// Forward-mode dual numbers through the same generic [`rhs`]: one pass per column, exact
/// to rounding, and valid about any state, not only steady descent: at α = 90° (w = 0),
/// in pure crossflow (v = w = 0) and at a body's rest in the air (u = v = w = 0, where the
/// force is quadratic in the velocity and its derivative is zero) alike. The one state
/// where the right-hand side itself is not differentiable is a body's air velocity
/// straight backwards (u = v = 0, w < 0, α = π) with C_N(π) ≠ 0, as for the linear and
/// polynomial models: the lateral force's direction is undefined there (the rhs takes it
/// as zero) and the Jacobian gives the derivative with the lateral force held at zero.
pub fn jacobian(system: &System, y: &State<f64>) -> SMatrix<f64, N_DYNAMIC, N_DYNAMIC> {
    jacobian_at(system, 0.0, y)
}

/// [`jacobian`] at time `t` (a gust's time matters): the derivatives of the first 21 rows
/// with respect to the first 21 states. In a wind that varies in space the motion depends
/// on the position too; [`jacobian_full`] has those columns.
pub fn jacobian_at(system: &System, t: f64, y: &State<f64>) -> SMatrix<f64, N_DYNAMIC, N_DYNAMIC> {
    dual_jacobian(system, t, y)
}

/// The exact Jacobian of all 24 derivatives with respect to all 24 states at time `t`: what
/// the motion needs in a wind that varies in space ([`AirModel::varies_in_space`]), where
/// each body's wind depends on where it is. The position's columns are zero otherwise, and
/// its rows (Eq. 1) depend on the parachute's velocity and attitude only.
pub fn jacobian_full(system: &System, t: f64, y: &State<f64>) -> SMatrix<f64, N_STATES, N_STATES> {
    dual_jacobian(system, t, y)
}

/// The top-left N×N block of the Jacobian, one dual-number pass per column.
fn dual_jacobian<const N: usize>(system: &System, t: f64, y: &State<f64>) -> SMatrix<f64, N, N> {
    dual_jacobian_of(&Model::new(system), t, y)
}

/// The exact Jacobian of all 28 derivatives of the model with first-order lags
/// ([`LaggedModel`], docs/theory.md §5.2) with respect to all 28 states at time `t`.
pub fn lagged_jacobian(
    system: &System,
    t: f64,
    y: &State<f64, N_LAGGED>,
) -> SMatrix<f64, N_LAGGED, N_LAGGED> {
    dual_jacobian_of(&LaggedModel::new(system), t, y)
}

/// The exact Jacobian of all N derivatives of `model` with respect to all N states at time
/// `t` and state `y`: for a [`QuatModel`] or [`QuatLaggedModel`], the Jacobian in the
/// quaternions' own coordinates (the tangent space's projection is the caller's).
pub fn jacobian_of<D: Dynamics<N>, const N: usize>(
    model: &D,
    t: f64,
    y: &State<f64, N>,
) -> SMatrix<f64, N, N> {
    dual_jacobian_of(model, t, y)
}

/// The top-left M×M block of the Jacobian of `model`, one dual-number pass per column.
fn dual_jacobian_of<D: Dynamics<N>, const N: usize, const M: usize>(
    model: &D,
    t: f64,
    y: &State<f64, N>,
) -> SMatrix<f64, M, M> {
    let mut jac = SMatrix::<f64, M, M>::zeros();
    for j in 0..M {
        let seeded = State::<Dual64, N>::from_fn(|i, _| {
            let x = Dual64::from(y[i]);
            if i == j {
                x.derivative()
            } else {
                x
            }
        });
        let d = model.rhs(Dual64::from(t), &seeded);
        for i in 0..M {
            jac[(i, j)] = d.dy[i].eps;
        }
    }
    jac
}

/// The exact derivative of all 24 derivatives with respect to the wind each body meets, at
/// time `t` and state `y`, shape (24, 6): columns 0–2 are the wind at the parachute's CG,
/// 3–5 the wind at the payload's centre of pressure, each (x, y, z) in Earth axes (north,
/// east, down), in units of C0 (docs/theory.md §5.1.10).
///
/// The wind enters the model only through each body's velocity relative to the air,
/// V_rel,j = V_j − B_jᵀ W_j (§5.1), so one dual-number pass per column, with the column's
/// component seeded as an offset added to the air's own velocity at that body, gives
/// ∂f/∂W_j exactly, about any state and in any air. The position rows are zero: the states
/// are velocities over the ground.
pub fn wind_jacobian(system: &System, t: f64, y: &State<f64>) -> SMatrix<f64, N_STATES, 6> {
    wind_jacobian_with::<N_STATES, false>(system, t, y)
}

/// [`wind_jacobian`] of the model with first-order lags ([`LaggedModel`]): (28, 6).
pub fn lagged_wind_jacobian(
    system: &System,
    t: f64,
    y: &State<f64, N_LAGGED>,
) -> SMatrix<f64, N_LAGGED, 6> {
    wind_jacobian_with::<N_LAGGED, true>(system, t, y)
}

fn wind_jacobian_with<const N: usize, const LAGGED: bool>(
    system: &System,
    t: f64,
    y: &State<f64, N>,
) -> SMatrix<f64, N, 6> {
    let model = Model::new(system);
    let k = model.constants.map(&|x| -> Dual64 { convert(x) });
    let (parachute, payload) = (&system.parachute, &system.payload);
    let (t, y) = (Dual64::from(t), y.map(Dual64::from));
    let mut out = SMatrix::<f64, N, 6>::zeros();
    for c in 0..6 {
        let mut offset = [Vector3::<Dual64>::zeros(); 2];
        offset[c / 3][c % 3] = Dual64::from(0.0).derivative();
        let d = if LAGGED {
            offset_air(
                system,
                &k,
                parachute,
                payload,
                &first_order(&k.lag),
                offset,
                t,
                &y,
            )
        } else {
            offset_air(system, &k, parachute, payload, &QuasiSteady, offset, t, &y)
        };
        for i in 0..N {
            out[(i, c)] = d.dy[i].eps;
        }
    }
    out
}

/// [`evaluate`] in the system's air with `offset` added to each body's wind.
#[allow(clippy::too_many_arguments)]
fn offset_air<G: Lagging<Dual64>, const N: usize>(
    system: &System,
    k: &Constants<Dual64>,
    parachute: &crate::aero::AeroModel,
    payload: &crate::aero::AeroModel,
    lag: &G,
    offset: [Vector3<Dual64>; 2],
    t: Dual64,
    y: &State<Dual64, N>,
) -> Derivative<Dual64, N> {
    let at = &LAYOUT.at;
    match &system.air {
        AirModel::Still => {
            let air = OffsetAir(&StillAir, offset);
            evaluate::<_, Euler, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
        }
        AirModel::Uniform(_) => {
            let air = OffsetAir(&k.wind.uniform(), offset);
            evaluate::<_, Euler, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
        }
        AirModel::Field(field) => {
            let air = OffsetAir(&FieldAir(field), offset);
            evaluate::<_, Euler, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
        }
    }
}

/// The air of `.0` with `.1[0]` added to the parachute's wind and `.1[1]` to the payload's:
/// the seed of [`wind_jacobian`].
struct OffsetAir<'a, W, T: Copy>(&'a W, [Vector3<T>; 2]);

impl<T, W> Air<T> for OffsetAir<'_, W, T>
where
    T: ModelScalar,
    T::Element: RealField + Copy,
    W: Air<T>,
{
    const STILL: bool = false;

    /// Each body has its own offset, so the model must ask for each body's wind.
    fn varies_in_space(&self) -> bool {
        true
    }

    fn velocity(&self, t: T, r: &Vector3<T>) -> Vector3<T> {
        self.0.velocity(t, r) + self.1[0]
    }

    fn velocities(&self, t: T, a: &Vector3<T>, b: &Vector3<T>) -> (Vector3<T>, Vector3<T>) {
        let (wa, wb) = if self.0.varies_in_space() {
            self.0.velocities(t, a, b)
        } else {
            let w = self.0.velocity(t, a);
            (w, w)
        };
        (wa + self.1[0], wb + self.1[1])
    }
}

/// The riser force f alone.
pub fn riser_force(system: &System, y: &State<f64>) -> f64 {
    rhs(system, y).riser_force
}

/// Steady vertical descent: w1 = w3 = 1, all else 0 (Eq. 26).
pub fn reference_state() -> State<f64> {
    let mut y = State::zeros();
    y[at::VELOCITY1 + 2] = 1.0;
    y[at::VELOCITY3 + 2] = 1.0;
    y
}

/// All three bodies pitched by `theta` radians with the velocity still vertical:
/// u = −sin θ, w = cos θ for both bodies (docs/theory.md §2.7 item 6).
pub fn pitched_state(theta: f64) -> State<f64> {
    let mut y = State::zeros();
    let (s, c) = theta.sin_cos();
    for v in [at::VELOCITY1, at::VELOCITY3] {
        y[v] = -s;
        y[v + 2] = c;
    }
    for k in EULER {
        y[k + 1] = theta;
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::AeroModel;
    use simba::simd::WideF64x4;

    fn cubic() -> System {
        crate::samples::fig9()
    }

    #[test]
    fn reference_state_is_an_exact_equilibrium() {
        let s = cubic();
        let d = rhs(&s, &reference_state());
        assert!(d.dy.iter().take(N_DYNAMIC).all(|&x| x == 0.0), "{:?}", d.dy);
        assert!((d.riser_force - s.reference_riser_force()).abs() < 1e-15);
        assert!((d.dy[23] - 1.0).abs() < 1e-15, "the system descends at C0");
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let s = cubic();
        let mut y = pitched_state(0.2);
        y[7] = 0.03;
        y[10] = -0.02;
        y[1] = 0.05;
        let jac = jacobian(&s, &y);
        for j in 0..N_DYNAMIC {
            let h = 1e-6;
            let (mut up, mut down) = (y, y);
            up[j] += h;
            down[j] -= h;
            let fd = (rhs(&s, &up).dy - rhs(&s, &down).dy) / (2.0 * h);
            for i in 0..N_DYNAMIC {
                // Central differences: truncation O(h^2) ~ 1e-12, rounding 1e-16/h = 1e-10.
                assert!((jac[(i, j)] - fd[i]).abs() < 1e-8, "({i}, {j})");
            }
        }
        assert!(jacobian(&s, &reference_state())
            .iter()
            .all(|x| x.is_finite()));
    }

    #[test]
    fn wind_jacobian_matches_central_differences_in_a_uniform_wind() {
        // A uniform wind moves both bodies' winds: the sum of a component's two columns.
        let mut y = pitched_state(0.2);
        (y[1], y[7], y[10]) = (0.05, 0.03, -0.02);
        let base = [0.02, -0.01, 0.005];
        let s = cubic().with_air(AirModel::uniform(base).unwrap());
        let jac = wind_jacobian(&s, 0.0, &y);
        for k in 0..3 {
            let h = 1e-6;
            let at = |d: f64| {
                let mut w = base;
                w[k] += d;
                rhs(&cubic().with_air(AirModel::uniform(w).unwrap()), &y).dy
            };
            let fd = (at(h) - at(-h)) / (2.0 * h);
            for i in 0..N_STATES {
                // As in the Jacobian's test: truncation ~1e-12, rounding ~1e-10.
                let exact = jac[(i, k)] + jac[(i, k + 3)];
                assert!((exact - fd[i]).abs() < 1e-8, "({i}, {k})");
            }
        }
        // The position rows are velocities over the ground: no wind in them.
        assert!((N_DYNAMIC..N_STATES).all(|i| (0..6).all(|c| jac[(i, c)] == 0.0)));
    }

    #[test]
    fn simd_lanes_match_scalar_evaluations() {
        use nalgebra::SimdValue;
        let s = cubic();
        let lanes: [State<f64>; 4] = [
            pitched_state(0.1),
            reference_state(),
            State::from_fn(|i, _| {
                0.1 * (i as f64).sin() + if i == 2 || i == 5 { 0.9 } else { 0.0 }
            }),
            State::from_fn(|i, _| {
                if i == 2 || i == 5 {
                    -0.7
                } else {
                    0.05 * (i as f64).cos()
                }
            }),
        ];
        let packed = State::<WideF64x4>::from_fn(|i, _| {
            WideF64x4::from([lanes[0][i], lanes[1][i], lanes[2][i], lanes[3][i]])
        });
        let d = rhs(&s, &packed);
        for (k, y) in lanes.iter().enumerate() {
            let scalar = rhs(&s, y);
            let scale = scalar.dy.amax().max(1.0);
            for i in 0..N_STATES {
                // wide's sin, cos and atan2 differ from libm's by a few ulps.
                let lane = d.dy[i].extract(k);
                assert!(
                    (lane - scalar.dy[i]).abs() < 1e-13 * scale,
                    "lane {k}, state {i}"
                );
            }
            assert!((d.riser_force.extract(k) - scalar.riser_force).abs() < 1e-13);
        }
    }

    /// A system with both bodies lagged, for the lag's tests.
    fn lagged(tau1: f64, tau3: f64) -> System {
        let lag = crate::params::Lag::new(tau1, tau3, crate::params::LagForm::FirstOrder);
        cubic().with_lag(lag.unwrap()).unwrap()
    }

    /// States away from any symmetry, with lag states settled or not.
    fn general_state() -> State<f64> {
        let mut y = pitched_state(0.4);
        for (k, v) in y.iter_mut().enumerate() {
            *v += 0.03 * (k as f64 + 0.5).cos();
        }
        y
    }

    #[test]
    fn settled_lags_give_the_quasi_steady_derivative() {
        // With ξ = χ the lagged force is the quasi-steady one (docs/theory.md §5.2), by
        // another formula (asin through atan2 of the unit direction): to rounding.
        for (tau1, tau3) in [(0.6, 0.3), (0.074, 0.0), (0.0, 2.0)] {
            let s = lagged(tau1, tau3);
            let y = general_state();
            let full = settled_lags(&s, 0.0, &y);
            assert_eq!(full.fixed_rows::<N_STATES>(0), y);
            let d = LaggedModel::new(&s).rhs(0.0, &full);
            let quasi = rhs(&s, &y);
            let scale = quasi.dy.amax();
            for i in 0..N_STATES {
                assert!(
                    (d.dy[i] - quasi.dy[i]).abs() < 1e-14 * scale,
                    "({tau1}, {tau3}) {i}"
                );
            }
            assert!((d.riser_force - quasi.riser_force).abs() < 1e-14);
            // Settled, a lag does not move: exactly, as χ is computed the same way twice.
            assert!(
                d.dy.rows(N_STATES, 4).iter().all(|&x| x == 0.0),
                "{:?}",
                d.dy
            );
        }
    }

    #[test]
    fn an_unlagged_body_in_the_lagged_model_is_quasi_steady_bit_for_bit() {
        // τ3 = 0: the payload's rows are those of Wolf's model whatever its lag states
        // hold, and those states stay put.
        let s = lagged(0.5, 0.0);
        let y = general_state();
        let mut full = settled_lags(&s, 0.0, &y);
        full[layout::at::LAG3] = 0.3;
        let mut only_parachute = full;
        only_parachute[layout::at::LAG3] = -0.2;
        let (a, b) = (
            LaggedModel::new(&s).rhs(0.0, &full),
            LaggedModel::new(&s).rhs(0.0, &only_parachute),
        );
        assert_eq!(a.dy, b.dy);
        assert!(a
            .dy
            .fixed_rows::<2>(layout::at::LAG3)
            .iter()
            .all(|&x| x == 0.0));
    }

    #[test]
    fn steady_descent_with_settled_lags_is_an_exact_equilibrium() {
        let s = lagged(0.6, 0.3);
        let full = settled_lags(&s, 0.0, &reference_state());
        let d = LaggedModel::new(&s).rhs(0.0, &full);
        assert!(d
            .dy
            .iter()
            .enumerate()
            .all(|(i, &x)| (N_DYNAMIC..N_STATES).contains(&i) || x == 0.0));
    }

    #[test]
    fn lagged_jacobian_matches_central_differences() {
        let s = lagged(0.6, 0.3);
        let mut y = settled_lags(&s, 0.0, &general_state());
        // Lags away from their crossflow, so the lag rows and the force's ξ columns show.
        y[layout::at::LAG1] += 0.02;
        y[layout::at::LAG3 + 1] -= 0.01;
        let m = LaggedModel::new(&s);
        let jac = lagged_jacobian(&s, 0.0, &y);
        for j in 0..N_LAGGED {
            let h = 1e-6;
            let (mut up, mut down) = (y, y);
            up[j] += h;
            down[j] -= h;
            let fd = (m.rhs(0.0, &up).dy - m.rhs(0.0, &down).dy) / (2.0 * h);
            for i in 0..N_LAGGED {
                // As the quasi-steady test: truncation ~1e-12, rounding ~1e-10.
                assert!((jac[(i, j)] - fd[i]).abs() < 1e-8, "({i}, {j})");
            }
        }
    }

    #[test]
    fn lagged_lanes_match_scalar_evaluations() {
        use crate::batch::BatchModel;
        use crate::ensemble::LaneLaggedModel;
        use crate::integrate::LaneProblem;
        use nalgebra::SimdValue;
        // Four systems, lagged or not per lane, so the lanes' select is exercised.
        let systems = [
            lagged(0.6, 0.3),
            lagged(0.0, 0.3),
            cubic(),
            lagged(0.074, 0.0),
        ];
        let states: [State<f64, N_LAGGED>; 4] = std::array::from_fn(|l| {
            let mut y = settled_lags(&lagged(1.0, 1.0), 0.0, &general_state());
            y[layout::at::LAG1] += 0.01 * l as f64;
            y[layout::at::LAG3 + 1] -= 0.02 * l as f64;
            y[3] += 0.05 * l as f64;
            y
        });
        let mut lanes = LaneLaggedModel::new(&systems[0]);
        for (l, s) in systems.iter().enumerate() {
            lanes.load(l, s);
        }
        let packed = State::<WideF64x4, N_LAGGED>::from_fn(|i, _| {
            WideF64x4::from(std::array::from_fn::<f64, 4, _>(|l| states[l][i]))
        });
        let mut dy = State::<WideF64x4, N_LAGGED>::zeros();
        lanes.rhs(WideF64x4::splat(0.0), &packed, &mut dy);
        for (l, (s, y)) in systems.iter().zip(&states).enumerate() {
            let scalar = LaggedModel::new(s).rhs(0.0, y);
            let scale = scalar.dy.amax().max(1.0);
            for i in 0..N_LAGGED {
                // wide's sin, cos and atan2 differ from libm's by a few ulps.
                assert!(
                    (dy[i].extract(l) - scalar.dy[i]).abs() < 1e-13 * scale,
                    "lane {l}, state {i}"
                );
            }
        }
    }

    /// Euler states at attitudes away from the singularity: ψ anywhere, θ and φ within
    /// ±55° (so the angle from the vertical, acos(cos θ cos φ), stays below 80°), the
    /// velocities and rates of a moderate disturbance. A fixed LCG, so the test is
    /// repeatable.
    fn random_euler_states(n: usize) -> Vec<State<f64>> {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move |lo: f64, hi: f64| {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
        };
        let limit = 55f64.to_radians();
        (0..n)
            .map(|_| {
                let mut y = State::<f64>::from_fn(|_, _| uniform(-0.3, 0.3));
                y[2] += 0.9;
                y[5] += 0.9;
                for a in EULER {
                    (y[a], y[a + 1], y[a + 2]) = (
                        uniform(-3.1, 3.1),
                        uniform(-limit, limit),
                        uniform(-limit, limit),
                    );
                }
                y
            })
            .collect()
    }

    #[test]
    fn the_quaternion_rhs_is_the_euler_rhs_through_the_kinematics() {
        // The same equations with B from the quaternion: every row but the attitude's agrees
        // to rounding, and the quaternion's rates are d/dt of the Euler angles' quaternion
        // along the Euler rates (central differences, h = 1e-5: truncation ~2e-11, rounding
        // ~1e-11).
        let systems = [
            cubic(),
            cubic().with_air(AirModel::uniform([0.05, -0.02, 0.01]).unwrap()),
        ];
        for s in &systems {
            let qm = QuatModel::new(s);
            for y in random_euler_states(200) {
                let tilt = (y[EULER[2] + 1].cos() * y[EULER[2] + 2].cos()).acos();
                assert!(tilt < 80f64.to_radians());
                let yq: State<f64, N_QUAT> = quaternion_state(&y);
                let (de, dq) = (rhs(s, &y), qm.rhs(0.0, &yq));
                let scale = de.dy.amax().max(1.0);
                for i in 0..12 {
                    assert!((de.dy[i] - dq.dy[i]).abs() < 1e-13 * scale, "row {i}");
                }
                for i in 0..3 {
                    let (pe, pq) = (LAYOUT.at.position + i, QUAT_RIGID.at.position + i);
                    assert!((de.dy[pe] - dq.dy[pq]).abs() < 1e-13 * scale, "x{i}");
                }
                assert!((de.riser_force - dq.riser_force).abs() < 1e-13 * scale);
                for (j, (&a, &b)) in EULER.iter().zip(&QUAT_RIGID.at.attitude).enumerate() {
                    let h = 1e-5;
                    let at = |sign: f64| {
                        let e = |k: usize| y[a + k] + sign * h * de.dy[a + k];
                        attitude::quaternion_from_euler(e(0), e(1), e(2))
                    };
                    let (up, down) = (at(1.0), at(-1.0));
                    for k in 0..4 {
                        let fd = (up[k] - down[k]) / (2.0 * h);
                        assert!((dq.dy[b + k] - fd).abs() < 1e-9, "body {j}, q{k}");
                    }
                }
            }
        }
    }

    #[test]
    fn quaternion_and_euler_states_map_back_and_forth() {
        for y in random_euler_states(100) {
            let yq: State<f64, N_QUAT> = quaternion_state(&y);
            for b in QUAT_RIGID.at.attitude {
                let norm = yq.rows(b, 4).norm();
                assert!((norm - 1.0).abs() < 1e-15);
            }
            let back: State<f64> = euler_state(&yq);
            // The angles' round trip through sines, cosines and atan2: a few ulps of π.
            assert!((back - y).amax() < 1e-14, "{}", (back - y).amax());
            let b = direction_cosines(y[EULER[1]], y[EULER[1] + 1], y[EULER[1] + 2]);
            let [w, x, yy, z] = [16, 17, 18, 19].map(|k| yq[k]);
            assert!((attitude::quaternion_cosines(w, x, yy, z) - b).amax() < 1e-15);
        }
    }

    #[test]
    fn the_quaternion_projection_restores_the_norm_and_the_constraint() {
        let s = cubic();
        let qm = QuatModel::new(&s);
        let mut y: State<f64, N_QUAT> = quaternion_state(&random_euler_states(1)[0]);
        for k in QUAT_RIGID.at.attitude {
            y[k] *= 1.0 + 1e-6;
        }
        qm.project(&mut y);
        for b in QUAT_RIGID.at.attitude {
            assert!((y.rows(b, 4).norm() - 1.0).abs() < 1e-15);
        }
        let back: State<f64> = euler_state(&y);
        assert!(constraint_residual(&s, &back).amax() < 1e-14);
    }

    #[test]
    fn lagged_quaternion_rhs_matches_the_lagged_euler_rhs() {
        let s = lagged(0.6, 0.3);
        for y in random_euler_states(20) {
            let mut full = settled_lags(&s, 0.0, &y);
            full[layout::at::LAG1] += 0.02;
            let yq: State<f64, N_QUAT_LAGGED> = quaternion_state(&full);
            let (de, dq) = (
                LaggedModel::new(&s).rhs(0.0, &full),
                QuatLaggedModel::new(&s).rhs(0.0, &yq),
            );
            let scale = de.dy.amax().max(1.0);
            for i in 0..12 {
                assert!((de.dy[i] - dq.dy[i]).abs() < 1e-13 * scale, "row {i}");
            }
            for i in 0..4 {
                let (e, q) = (layout::at::LAG1 + i, layout::qat::LAG1 + i);
                assert!((de.dy[e] - dq.dy[q]).abs() < 1e-13 * scale, "lag {i}");
            }
        }
    }

    #[test]
    fn quaternion_lanes_match_scalar_evaluations() {
        use crate::batch::BatchModel;
        use crate::ensemble::LaneQuatModel;
        use crate::integrate::LaneProblem;
        use nalgebra::SimdValue;
        let systems = [
            cubic(),
            cubic().with_air(AirModel::uniform([0.05, -0.02, 0.01]).unwrap()),
            cubic(),
            cubic(),
        ];
        let states: Vec<State<f64, N_QUAT>> = random_euler_states(4)
            .iter()
            .map(quaternion_state)
            .collect();
        let mut lanes = LaneQuatModel::new(&systems[0]);
        for (l, s) in systems.iter().enumerate() {
            lanes.load(l, s);
        }
        let packed = State::<WideF64x4, N_QUAT>::from_fn(|i, _| {
            WideF64x4::from(std::array::from_fn::<f64, 4, _>(|l| states[l][i]))
        });
        let mut dy = State::<WideF64x4, N_QUAT>::zeros();
        lanes.rhs(WideF64x4::splat(0.0), &packed, &mut dy);
        for (l, (s, y)) in systems.iter().zip(&states).enumerate() {
            let scalar = QuatModel::new(s).rhs(0.0, y);
            let scale = scalar.dy.amax().max(1.0);
            for i in 0..N_QUAT {
                // wide's atan2 and sqrt differ from libm's by a few ulps.
                assert!(
                    (dy[i].extract(l) - scalar.dy[i]).abs() < 1e-13 * scale,
                    "lane {l}, state {i}"
                );
            }
        }
    }

    #[test]
    fn pitched_state_satisfies_the_constraint() {
        let s = cubic();
        let r = constraint_residual(&s, &pitched_state(0.3));
        assert!(r.norm() < 1e-15, "{r}");
    }

    #[test]
    fn series_and_general_branches_meet() {
        let m = AeroModel::polynomial(&[1.0, 2.5], &[1.0, -0.8]).unwrap();
        // Either side of the switch at (s/w)² = 1e-8; the series' truncation is ~1e-25.
        let lo = aero_force(&m, 0.99999e-4, 0.0, 1.0);
        let hi = aero_force(&m, 1.00001e-4, 0.0, 1.0);
        assert!(((lo.x / 0.99999e-4) - (hi.x / 1.00001e-4)).abs() < 1e-9);
        let tumbling = aero_force(&m, 0.0, 0.0, -1.0);
        assert!(tumbling.iter().all(|x| x.is_finite()));
    }
}
