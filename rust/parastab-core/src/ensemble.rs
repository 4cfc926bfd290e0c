//! SIMD ensembles: four runs of a batch integrated in lockstep, one per lane of an f64x4.
//!
//! The model in lanes for the one integrator driver ([`crate::integrate`]), which runs
//! every lane as a DOPRI5 run of its own; only the right-hand side and the stage arithmetic
//! are shared vector instructions. Nothing crosses lanes, so a run's summary does not
//! depend on its lane or its companions, nor on how a batch is split among threads.
//!
//! The lanes' sine, cosine and atan2 are `wide`'s polynomials rather than libm's, the
//! controller's powers are `wide`'s, and `wide` fuses multiply-adds where the build target
//! has FMA. So a run differs from its scalar twin by rounding, far inside the integration
//! tolerance; a failed run reports the same in both.

use std::collections::HashMap;
use std::sync::Arc;

use nalgebra::SimdValue;
use simba::simd::WideF64x4;

use crate::aero::AeroModel;
use crate::batch::{run_batch, BatchModel, BatchOptions, Sampled};
use crate::integrate::{drive, Event, IntegrateError, LaneProblem, Options, RunSpec, Solution};
use nalgebra::Vector3;

use crate::model::air::{Air, AirModel, FieldAir, StillAir};
use crate::model::lag::{Lagging, QuasiSteady};
use crate::model::layout::{qat, Blocks};
use crate::model::turbulence::TurbulenceField;
use crate::model::{
    self as model, evaluate, Aerodynamics, Attitude, Constants, Dynamics, Euler, LaggedModel,
    Model, QuatLaggedModel, QuatModel, Quaternion, State, LAYOUT, N_LAGGED, N_QUAT, N_QUAT_LAGGED,
    N_STATES, QUAT_RIGID,
};
use crate::params::System;
use crate::runs::{RunModel, Wolf};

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

/// The air of four lanes.
#[derive(Debug, Clone)]
enum LaneAir {
    /// Every lane's air is still, so the wind terms are left out.
    Still,
    /// Each lane's uniform wind (or still air), from the lanes' constants.
    Uniform,
    /// At least one lane's air is a field: each distinct air of the lanes is evaluated in
    /// lanes and each lane takes its own's ([`LaneFields`]): which lanes share an air, and
    /// whether every air goes lane by lane.
    Fields {
        first: [usize; LANES],
        by_lane: bool,
    },
}

impl LaneAir {
    fn new(airs: [&AirModel; LANES]) -> Self {
        if airs.iter().all(|a| **a == AirModel::Still) {
            Self::Still
        } else if airs.iter().all(|a| !matches!(a, AirModel::Field(_))) {
            Self::Uniform
        } else {
            let first = std::array::from_fn(|l| {
                (0..l)
                    .find(|&j| std::ptr::eq(airs[j], airs[l]) || airs[j] == airs[l])
                    .unwrap_or(l)
            });
            // Fields of uniform parts and turbulence only are evaluated lane by lane in f64
            // in lanes too (the same operations), so each lane can take its own directly.
            let by_lane = airs.iter().all(|a| match a {
                AirModel::Field(f) => f.lane_by_lane(),
                _ => true,
            });
            Self::Fields { first, by_lane }
        }
    }
}

/// The lanes' airs, at least one a field. Each distinct air is evaluated in lanes, at every
/// lane's time and position, and the lanes that have it take their own values: lane l's
/// wind is what its own air gives in lanes whatever its companions (the lanes' ln, exp and
/// cos are `wide`'s, lane by lane), so a run does not depend on its companions. One air in
/// every lane costs one evaluation.
#[derive(Debug, Clone)]
struct LaneFields<'a> {
    airs: [&'a AirModel; LANES],
    /// The first lane whose air equals lane l's.
    first: [usize; LANES],
    /// Whether every air's lanes are its f64 values (still, uniform, or fields of uniform
    /// parts and turbulence): distinct airs then cost one f64 evaluation per lane.
    by_lane: bool,
}

impl LaneFields<'_> {
    /// An air's velocity in lanes; a field's turbulence only in the lanes `wanted` (those
    /// that take this air's values: the others' are discarded).
    #[inline]
    fn one(air: &AirModel, t: Lanes, r: &Vector3<Lanes>, wanted: [bool; LANES]) -> Vector3<Lanes> {
        match air {
            AirModel::Still => Vector3::zeros(),
            AirModel::Uniform(w) => {
                Vector3::new(Lanes::splat(w[0]), Lanes::splat(w[1]), Lanes::splat(w[2]))
            }
            AirModel::Field(f) if wanted == [true; LANES] => FieldAir(f).velocity(t, r),
            AirModel::Field(f) => f.velocity_lanes(t, r, wanted),
        }
    }
}

impl Air<Lanes> for LaneFields<'_> {
    const STILL: bool = false;

    #[inline]
    fn varies_in_space(&self) -> bool {
        self.airs.iter().any(|a| a.varies_in_space())
    }

    #[inline]
    fn velocity(&self, t: Lanes, r: &Vector3<Lanes>) -> Vector3<Lanes> {
        if self.first == [0; LANES] {
            return Self::one(self.airs[0], t, r, [true; LANES]);
        }
        if self.by_lane {
            let (t, x, y, z) = (
                t.0.to_array(),
                r.x.0.to_array(),
                r.y.0.to_array(),
                r.z.0.to_array(),
            );
            let v: [Vector3<f64>; LANES] = std::array::from_fn(|l| {
                self.airs[l].velocity(t[l], &Vector3::new(x[l], y[l], z[l]))
            });
            return Vector3::from_fn(|k, _| Lanes::from(v.map(|w| w[k])));
        }
        // Merged through plain arrays: a lane's replace and extract each go through one.
        let mut w = [[0.0; LANES]; 3];
        for i in 0..LANES {
            if self.first[i] != i {
                continue;
            }
            let v = Self::one(self.airs[i], t, r, self.first.map(|f| f == i));
            let v = [v.x.0.to_array(), v.y.0.to_array(), v.z.0.to_array()];
            for l in (i..LANES).filter(|&l| self.first[l] == i) {
                for k in 0..3 {
                    w[k][l] = v[k][l];
                }
            }
        }
        Vector3::from(w.map(Lanes::from))
    }

    /// The two bodies' winds together where each lane's air is its f64 values: its
    /// turbulence then looks up both bodies' intervals at once
    /// ([`crate::model::turbulence::TurbulenceField::velocity2`]).
    #[inline]
    fn velocities(
        &self,
        t: Lanes,
        a: &Vector3<Lanes>,
        b: &Vector3<Lanes>,
    ) -> (Vector3<Lanes>, Vector3<Lanes>) {
        if self.first == [0; LANES] {
            if let AirModel::Field(f) = self.airs[0] {
                return FieldAir(f).velocities(t, a, b);
            }
        }
        if !self.by_lane {
            return (self.velocity(t, a), self.velocity(t, b));
        }
        let t = t.0.to_array();
        let (ax, ay, az) = (a.x.0.to_array(), a.y.0.to_array(), a.z.0.to_array());
        let (bx, by, bz) = (b.x.0.to_array(), b.y.0.to_array(), b.z.0.to_array());
        let v: [(Vector3<f64>, Vector3<f64>); LANES] = std::array::from_fn(|l| {
            let (a, b) = (
                Vector3::new(ax[l], ay[l], az[l]),
                Vector3::new(bx[l], by[l], bz[l]),
            );
            self.airs[l].velocities(t[l], &a, &b)
        });
        (
            Vector3::from_fn(|k, _| Lanes::from(v.map(|w| w.0[k]))),
            Vector3::from_fn(|k, _| Lanes::from(v.map(|w| w.1[k]))),
        )
    }
}

/// Four systems prepared for evaluation in lanes: Wolf's model ([`Wolf`]) in SIMD lanes.
#[derive(Debug, Clone)]
pub struct LaneModel<'a> {
    systems: [&'a System; LANES],
    constants: Constants<Lanes>,
    parachute: LaneAero<'a>,
    payload: LaneAero<'a>,
    air: LaneAir,
    airs: OwnAirs,
}

impl<'a> LaneModel<'a> {
    pub(crate) fn new(system: &'a System) -> Self {
        let systems = [system; LANES];
        let airs = OwnAirs::new(&system.air);
        Self {
            systems,
            constants: Constants::new(system).map(&Lanes::splat),
            parachute: LaneAero::new(systems.map(|s| &s.parachute)),
            payload: LaneAero::new(systems.map(|s| &s.payload)),
            air: LaneAir::new(airs.airs.each_ref()),
            airs,
        }
    }
}

/// Each lane's air, with turbulence tables of the lanes' own: built as the lane's run
/// reaches their altitudes, shared by lanes whose runs share a field, and freed as soon as
/// no lane runs in it any more. The next run's table then takes the memory just freed,
/// warm, where tables kept for a whole batch (about 0.2 MB per run with a seed of its own)
/// would take fresh pages to fault in. The values are those of the system's own field bit
/// for bit: a table's values do not depend on which of its chunks are built.
#[derive(Debug, Clone)]
struct OwnAirs {
    airs: [AirModel; LANES],
    /// The own field of each system field the lanes run in, by the system field's address.
    made: HashMap<*const TurbulenceField, Arc<TurbulenceField>>,
}

impl OwnAirs {
    fn new(air: &AirModel) -> Self {
        let mut made = HashMap::new();
        let own = Self::own(air, &mut made);
        Self {
            airs: std::array::from_fn(|_| own.clone()),
            made,
        }
    }

    /// `air` with tables of the lanes' own (itself if it has no turbulence; also if the
    /// own tables cannot be made, which they can, since `air` was valid when made).
    fn own(
        air: &AirModel,
        made: &mut HashMap<*const TurbulenceField, Arc<TurbulenceField>>,
    ) -> AirModel {
        if air.has_turbulence() {
            air.with_own_tables(made).unwrap_or_else(|_| air.clone())
        } else {
            air.clone()
        }
    }

    /// Lane `lane` runs in `air` from now on; the tables no lane runs in are freed.
    fn load(&mut self, lane: usize, air: &AirModel) {
        self.airs[lane] = Self::own(air, &mut self.made);
        self.made.retain(|_, own| Arc::strong_count(own) > 1);
    }
}

impl LaneModel<'_> {
    /// The right-hand side in the layout of N states, with first-order lags if `LAGGED`,
    /// as [`Model`]'s.
    #[inline]
    fn evaluate_with<const N: usize, const LAGGED: bool>(
        &self,
        t: Lanes,
        y: &State<Lanes, N>,
    ) -> model::Derivative<Lanes, N> {
        self.evaluate_form::<Euler, N, LAGGED>(
            &LAYOUT.at,
            [model::layout::at::LAG1, model::layout::at::LAG3],
            t,
            y,
        )
    }

    /// [`Self::evaluate_with`] with the attitude carried as `K`, the blocks at `at` and
    /// the lag states (if `LAGGED`) at `lags`.
    #[inline]
    fn evaluate_form<K: Attitude<Lanes>, const N: usize, const LAGGED: bool>(
        &self,
        at: &Blocks,
        lags: [usize; 2],
        t: Lanes,
        y: &State<Lanes, N>,
    ) -> model::Derivative<Lanes, N> {
        let k = &self.constants;
        if LAGGED {
            self.by_air::<K, _, N>(at, &model::first_order_at(&k.lag, lags), t, y)
        } else {
            self.by_air::<K, _, N>(at, &QuasiSteady, t, y)
        }
    }

    #[inline(always)]
    fn by_air<K: Attitude<Lanes>, G: Lagging<Lanes>, const N: usize>(
        &self,
        at: &Blocks,
        lag: &G,
        t: Lanes,
        y: &State<Lanes, N>,
    ) -> model::Derivative<Lanes, N> {
        let (k, parachute, payload) = (&self.constants, &self.parachute, &self.payload);
        match &self.air {
            LaneAir::Still => {
                evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &StillAir, lag, t, y)
            }
            LaneAir::Uniform => {
                let air = k.wind.uniform();
                evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
            }
            &LaneAir::Fields { first, by_lane } => {
                let air = LaneFields {
                    airs: self.airs.airs.each_ref(),
                    first,
                    by_lane,
                };
                evaluate::<_, K, _, _, _, N>(at, k, parachute, payload, &air, lag, t, y)
            }
        }
    }
}

impl LaneProblem<Lanes, N_STATES> for LaneModel<'_> {
    #[inline]
    fn rhs(&mut self, t: Lanes, y: &State<Lanes>, dy: &mut State<Lanes>) -> Lanes {
        let d = self.evaluate_with::<N_STATES, false>(t, y);
        *dy = d.dy;
        d.riser_force
    }

    /// Onto the riser constraint, as the scalar model does.
    fn project(&mut self, _t: Lanes, y: &mut State<Lanes>) {
        model::project(&self.constants, y);
    }
}

impl<'a> BatchModel<'a, Lanes, N_STATES> for LaneModel<'a> {
    fn load(&mut self, lane: usize, system: &'a System) {
        if std::ptr::eq(self.systems[lane], system) {
            return;
        }
        self.systems[lane] = system;
        self.constants
            .update(&Constants::new(system), &mut |w, x| w.replace(lane, x));
        self.parachute = LaneAero::new(self.systems.map(|s| &s.parachute));
        self.payload = LaneAero::new(self.systems.map(|s| &s.payload));
        self.airs.load(lane, &system.air);
        self.air = LaneAir::new(self.airs.airs.each_ref());
    }

    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64>) -> f64 {
        Model::new(self.systems[lane]).rhs_at(t, y).riser_force
    }
}

/// Four systems prepared for evaluation in lanes with first-order lags ([`LaggedModel`] in
/// SIMD lanes).
#[derive(Debug, Clone)]
pub struct LaneLaggedModel<'a>(LaneModel<'a>);

impl<'a> LaneLaggedModel<'a> {
    pub(crate) fn new(system: &'a System) -> Self {
        Self(LaneModel::new(system))
    }
}

impl LaneProblem<Lanes, N_LAGGED> for LaneLaggedModel<'_> {
    #[inline]
    fn rhs(
        &mut self,
        t: Lanes,
        y: &State<Lanes, N_LAGGED>,
        dy: &mut State<Lanes, N_LAGGED>,
    ) -> Lanes {
        let d = self.0.evaluate_with::<N_LAGGED, true>(t, y);
        *dy = d.dy;
        d.riser_force
    }

    fn project(&mut self, _t: Lanes, y: &mut State<Lanes, N_LAGGED>) {
        model::project(&self.0.constants, y);
    }
}

impl<'a> BatchModel<'a, Lanes, N_LAGGED> for LaneLaggedModel<'a> {
    fn load(&mut self, lane: usize, system: &'a System) {
        BatchModel::<'a, Lanes, N_STATES>::load(&mut self.0, lane, system);
    }

    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64, N_LAGGED>) -> f64 {
        LaggedModel::new(self.0.systems[lane]).rhs(t, y).riser_force
    }
}

/// Four systems prepared for evaluation in lanes with quaternion attitudes
/// ([`QuatModel`] in SIMD lanes).
#[derive(Debug, Clone)]
pub struct LaneQuatModel<'a>(LaneModel<'a>);

impl<'a> LaneQuatModel<'a> {
    pub(crate) fn new(system: &'a System) -> Self {
        Self(LaneModel::new(system))
    }
}

impl LaneProblem<Lanes, N_QUAT> for LaneQuatModel<'_> {
    #[inline]
    fn rhs(&mut self, t: Lanes, y: &State<Lanes, N_QUAT>, dy: &mut State<Lanes, N_QUAT>) -> Lanes {
        let at = &QUAT_RIGID.at;
        let d = self
            .0
            .evaluate_form::<Quaternion, N_QUAT, false>(at, [usize::MAX; 2], t, y);
        *dy = d.dy;
        d.riser_force
    }

    /// Each quaternion onto the unit sphere, then onto the riser constraint.
    fn project(&mut self, _t: Lanes, y: &mut State<Lanes, N_QUAT>) {
        model::project_form::<Lanes, Quaternion, N_QUAT>(&self.0.constants, &QUAT_RIGID.at, y);
    }
}

impl<'a> BatchModel<'a, Lanes, N_QUAT> for LaneQuatModel<'a> {
    fn load(&mut self, lane: usize, system: &'a System) {
        BatchModel::<'a, Lanes, N_STATES>::load(&mut self.0, lane, system);
    }

    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64, N_QUAT>) -> f64 {
        QuatModel::new(self.0.systems[lane]).rhs(t, y).riser_force
    }
}

/// Four systems prepared for evaluation in lanes with quaternion attitudes and first-order
/// lags ([`QuatLaggedModel`] in SIMD lanes).
#[derive(Debug, Clone)]
pub struct LaneQuatLaggedModel<'a>(LaneModel<'a>);

impl<'a> LaneQuatLaggedModel<'a> {
    pub(crate) fn new(system: &'a System) -> Self {
        Self(LaneModel::new(system))
    }
}

impl LaneProblem<Lanes, N_QUAT_LAGGED> for LaneQuatLaggedModel<'_> {
    #[inline]
    fn rhs(
        &mut self,
        t: Lanes,
        y: &State<Lanes, N_QUAT_LAGGED>,
        dy: &mut State<Lanes, N_QUAT_LAGGED>,
    ) -> Lanes {
        let (at, lags) = (&QUAT_RIGID.at, [qat::LAG1, qat::LAG3]);
        let d = self
            .0
            .evaluate_form::<Quaternion, N_QUAT_LAGGED, true>(at, lags, t, y);
        *dy = d.dy;
        d.riser_force
    }

    fn project(&mut self, _t: Lanes, y: &mut State<Lanes, N_QUAT_LAGGED>) {
        let k = &self.0.constants;
        model::project_form::<Lanes, Quaternion, N_QUAT_LAGGED>(k, &QUAT_RIGID.at, y);
    }
}

impl<'a> BatchModel<'a, Lanes, N_QUAT_LAGGED> for LaneQuatLaggedModel<'a> {
    fn load(&mut self, lane: usize, system: &'a System) {
        BatchModel::<'a, Lanes, N_STATES>::load(&mut self.0, lane, system);
    }

    fn riser_force(&mut self, lane: usize, t: f64, y: &State<f64, N_QUAT_LAGGED>) -> f64 {
        QuatLaggedModel::new(self.0.systems[lane])
            .rhs(t, y)
            .riser_force
    }
}

/// Summaries of `runs`, in order, four at a time in SIMD lanes, with each run's states at
/// `t_eval` up to where it stops. `options` and `t_eval` must be valid.
pub fn summarise_lanes(
    runs: &[(&System, State<f64>)],
    options: &BatchOptions,
    t_eval: &[f64],
) -> Vec<Sampled> {
    summarise_lanes_model(Wolf, runs, options, t_eval)
}

/// [`summarise_lanes`] for any model `kind`.
pub fn summarise_lanes_model<K: RunModel<N>, const N: usize>(
    kind: K,
    runs: &[(&System, State<f64, N>)],
    options: &BatchOptions,
    t_eval: &[f64],
) -> Vec<Sampled<N>> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    run_batch::<K, Lanes, _, N>(kind, &mut kind.lanes(first.0), runs, options, t_eval)
}

/// Integrate `runs` (system, initial state) over `t_span`, four at a time in SIMD lanes,
/// with any integrator `options` and each run's own events (`events(i)` builds run i's), as
/// [`crate::integrate::solve`] integrates one: the same outputs, dense output, events and
/// errors. Results come back in order; they differ from the scalar path's by rounding.
pub fn solve_lanes<'e>(
    runs: &[(&System, State<f64>)],
    t_span: (f64, f64),
    options: &Options,
    events: impl FnMut(usize) -> Vec<Event<'e, N_STATES>>,
) -> Vec<Result<Solution<N_STATES>, IntegrateError>> {
    solve_lanes_model(Wolf, runs, t_span, options, events)
}

/// [`solve_lanes`] for any model `kind`.
pub fn solve_lanes_model<'e, K: RunModel<N>, const N: usize>(
    kind: K,
    runs: &[(&System, State<f64, N>)],
    t_span: (f64, f64),
    options: &Options,
    mut events: impl FnMut(usize) -> Vec<Event<'e, N>>,
) -> Vec<Result<Solution<N>, IntegrateError>> {
    let Some(first) = runs.first() else {
        return Vec::new();
    };
    let mut model = kind.lanes(first.0);
    let mut out: Vec<Option<Result<Solution<N>, IntegrateError>>> =
        (0..runs.len()).map(|_| None).collect();
    let mut queue = 0;
    drive::<Lanes, _, usize, _, N>(
        &mut model,
        options,
        |model, lane| {
            let (system, y0) = runs.get(queue)?;
            model.load(lane, system);
            let spec = RunSpec {
                tag: queue,
                t_span,
                y0: *y0,
                events: events(queue),
            };
            queue += 1;
            Some(spec)
        },
        |_, _, _, _, _, _| {},
        |_, index, result, _| out[index] = Some(result),
    );
    out.into_iter()
        .map(|r| r.unwrap_or(Err(IntegrateError::Interrupted { t: t_span.0 })))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::{summarise, RunStatus, RunSummary};
    use crate::model::pitched_state;
    use crate::samples::{fig9, paper_sample};

    /// Lanes run in tables of their own, shared by lanes in one field, each freed when no
    /// lane runs in it any more; and they give the system's field bit for bit.
    #[test]
    fn lanes_free_the_tables_they_no_longer_run_in() {
        use crate::model::air::WindSpec;
        use crate::model::turbulence::TurbulenceForm;
        let air = |seed| {
            AirModel::from_parts(&[WindSpec::Turbulence {
                form: TurbulenceForm::Dryden,
                seed,
                lines: 128,
                w20: 0.1,
                foot: 0.3048 / 3.9,
                sigma: None,
                scale_length: None,
                direction: None,
            }])
            .unwrap()
        };
        let (a, b) = (air(1), air(2));
        let mut own = OwnAirs::new(&a);
        assert_eq!(own.made.len(), 1, "one field in every lane: one table");
        let first = Arc::downgrade(own.made.values().next().unwrap());
        for lane in 0..LANES {
            own.load(lane, &b);
            let expected = if lane + 1 < LANES { 2 } else { 1 };
            assert_eq!(own.made.len(), expected, "after lane {lane} moved to b");
        }
        assert!(
            first.upgrade().is_none(),
            "a's table is freed with its last lane"
        );
        own.load(1, &a);
        for k in 0..200 {
            let r = Vector3::new(0.0, 0.0, -(3.1 * k as f64 + 0.5));
            for (system, lane) in [(&a, 1), (&b, 0)] {
                let (w, v) = (system.velocity(0.0, &r), own.airs[lane].velocity(0.0, &r));
                assert_eq!(w.map(f64::to_bits), v.map(f64::to_bits), "{r:?}");
            }
        }
    }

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
        assert_eq!(
            [out[0].status, out[1].status, out[2].status],
            [
                RunStatus::Completed,
                RunStatus::Failed,
                RunStatus::Completed
            ]
        );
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
        assert_eq!(out[0].status, RunStatus::Failed);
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
mod options_and_events {
    use super::*;
    use crate::integrate::{solve, Direction, Output};
    use crate::model::{layout::at, pitched_state};
    use crate::samples::fig9;
    use crate::simulate::Trajectory;

    /// User events, output times, dense output and a step limit in lanes give what the
    /// scalar integrator gives, to rounding: the lanes run the same driver.
    #[test]
    fn lanes_take_the_options_and_events_of_solve() {
        let s = fig9();
        let th3 = at::ATTITUDE[2] + 1;
        let events = |_| {
            vec![
                Event::new(move |_t, y: &State<f64>| y[th3]),
                Event::new(move |_t, y: &State<f64>| y[th3].abs() - 11f64.to_radians())
                    .direction(Direction::Rising)
                    .terminal(),
            ]
        };
        let options = Options {
            output: Output::Times((0..=80).map(|i| 0.5 * f64::from(i)).collect()),
            dense_output: true,
            max_step: 0.7,
            ..Options::with_tolerances(1e-10, 1e-12)
        };
        let pitches = [1.0, 2.0, 5.0, 8.0, 3.5];
        let runs: Vec<_> = pitches
            .iter()
            .map(|&p| (&s, pitched_state(f64::to_radians(p))))
            .collect();
        let lanes = solve_lanes(&runs, (0.0, 40.0), &options, events);
        let mut stopped = 0;
        for ((system, y0), lane) in runs.iter().zip(lanes) {
            let mut problem = Trajectory {
                model: Model::new(system),
            };
            let scalar = solve(&mut problem, (0.0, 40.0), *y0, &options, &mut events(0)).unwrap();
            let lane = lane.unwrap();
            assert_eq!(lane.status, scalar.status);
            stopped += usize::from(lane.status != crate::integrate::Status::Success);
            // wide's sin, cos and atan2 differ from libm's by ulps; at rtol 1e-10 the runs
            // agree to ~1e-9 (see lanes_agree_with_the_scalar_integrator).
            assert!((lane.t_final - scalar.t_final).abs() < 1e-7);
            assert_eq!(lane.y.len(), scalar.y.len());
            for (a, b) in lane.y.iter().zip(&scalar.y) {
                assert!((a - b).amax() < 1e-7, "{}", (a - b).amax());
            }
            for (a, b) in lane.events.iter().zip(&scalar.events) {
                assert_eq!(a.len(), b.len());
                for (ha, hb) in a.iter().zip(b) {
                    assert!((ha.t - hb.t).abs() < 1e-7);
                }
            }
            let (dense_lane, dense_scalar) = (lane.dense.unwrap(), scalar.dense.unwrap());
            let t = 0.5 * lane.t_final;
            let gap = (dense_lane.eval(t).unwrap() - dense_scalar.eval(t).unwrap()).amax();
            assert!(gap < 1e-7, "{gap}");
            // max_step bounds every step: 40 / 0.7 at least, as in the scalar run.
            assert_eq!(lane.stats.n_accepted, scalar.stats.n_accepted);
        }
        assert!(
            stopped > 0 && stopped < pitches.len(),
            "both endings are exercised"
        );
    }
}

#[cfg(test)]
mod parity {
    use super::*;
    use crate::batch::{summarise_sampled, RunStatus};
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
            assert_eq!(summary.status, RunStatus::Completed);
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
            assert_eq!(lane.status, RunStatus::Failed);
            assert_eq!(scalar.status, RunStatus::Failed);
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
