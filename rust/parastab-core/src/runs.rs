//! The models that the run paths integrate.
//!
//! [`crate::simulate`], [`crate::batch`] and [`crate::ensemble`] are written once, generic
//! over a [`RunModel`] and its state length N, and monomorphised per model. A model says how
//! to prepare itself for a system, in one lane and in SIMD lanes, and ([`Observe`]) what its
//! events and summaries read of a state: each body's pitch and angle from the vertical, from
//! its attitude part, and where the payload is, from the bodies' axes. So no run path writes a
//! state index. A model chosen at run time is a [`ModelChoice`], dispatched once at the entry
//! by [`with_model!`](crate::with_model).

use nalgebra::Vector3;

use crate::batch::BatchModel;
use crate::ensemble::{LaneLaggedModel, LaneModel, LaneQuatLaggedModel, LaneQuatModel, Lanes};
use crate::error::ParamError;
use crate::model::attitude::{Attitude, Euler, Quaternion, Watch};
use crate::model::{
    self, Dynamics, LaggedModel, Model, QuatLaggedModel, QuatModel, State, N_LAGGED, N_QUAT,
    N_QUAT_LAGGED, N_STATES,
};
use crate::params::{AttitudeForm, LagForm, System};

/// What the runs read of a model's state besides its derivative: the quantities of the
/// built-in events and of the batch summaries. Bodies are numbered 0 (parachute), 1 (riser)
/// and 2 (payload).
pub trait Observe<const N: usize>: Dynamics<N> {
    /// Body `body`'s pitch θ, radians.
    fn pitch(&self, y: &State<f64, N>, body: usize) -> f64;

    /// Body `body`'s angle from the vertical, radians in [0, π].
    fn tilt(&self, y: &State<f64, N>, body: usize) -> f64;

    /// Whether the attitude is singular at a pitch of ±90°, so that runs stop at the Euler
    /// guard.
    fn guarded(&self) -> bool;

    /// The payload CG's position, Earth axes, units of L.
    fn payload_position(&self, y: &State<f64, N>) -> Vector3<f64>;

    /// The largest component of the riser constraint's residual (zero for a riser that is
    /// not a constraint).
    fn constraint_residual(&self, y: &State<f64, N>) -> f64;
}

/// A model the run paths integrate, of N states: a zero-sized tag, cheap to copy into every
/// run and thread, that prepares the model for a system.
pub trait RunModel<const N: usize>: Copy + Send + Sync + 'static {
    /// The model of one system: what the scalar runs integrate, and what every run's events
    /// and summary read.
    type Scalar<'a>: Observe<N> + Copy;

    /// The model of one system per SIMD lane, for the ensembles.
    type Lanes<'a>: BatchModel<'a, Lanes, N>;

    /// The model of `system`.
    fn prepare(self, system: &System) -> Self::Scalar<'_>;

    /// The lanes' model, with `system` in every lane.
    fn lanes(self, system: &System) -> Self::Lanes<'_>;
}

/// Wolf's model: Euler angles, a rigid riser, the system's air, quasi-steady aerodynamics
/// ([`Model`], and [`LaneModel`] in lanes).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Wolf;

impl RunModel<N_STATES> for Wolf {
    type Scalar<'a> = Model<'a>;
    type Lanes<'a> = LaneModel<'a>;

    #[inline]
    fn prepare(self, system: &System) -> Model<'_> {
        Model::new(system)
    }

    fn lanes(self, system: &System) -> LaneModel<'_> {
        LaneModel::new(system)
    }
}

impl Observe<N_STATES> for Model<'_> {
    /// The layout's pitch state: what [`Watch::pitch`] of [`Euler`] reads, one lookup
    /// cheaper (the guard events read it at every step).
    #[inline]
    fn pitch(&self, y: &State<f64>, body: usize) -> f64 {
        y[self.layout().pitch[body]]
    }

    #[inline]
    fn tilt(&self, y: &State<f64>, body: usize) -> f64 {
        Euler::tilt(&y.as_slice()[self.layout().at.attitude[body]..])
    }

    #[inline]
    fn guarded(&self) -> bool {
        Euler::GUARDED
    }

    /// The parachute CG plus r1, r2, r3 along the bodies' axes (Fig. 4).
    fn payload_position(&self, y: &State<f64>) -> Vector3<f64> {
        let d = &self.system().params;
        let at = &self.layout().at;
        let [a1, a2, a3] = at.attitude.map(|k| {
            <Euler as Attitude<f64>>::frame(&y.as_slice()[k..])
                .as_ref()
                .column(2)
                .into_owned()
        });
        y.fixed_rows::<3>(at.position) + a1 * d.r1 + a2 * d.r2 + a3 * d.r3
    }

    fn constraint_residual(&self, y: &State<f64>) -> f64 {
        model::constraint_residual(self.system(), y).amax()
    }
}

/// Wolf's model with first-order lags on each body's crossflow (docs/theory.md §5.2;
/// [`LaggedModel`], and [`LaneLaggedModel`] in lanes), 28 states.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct FirstOrderLag;

impl RunModel<N_LAGGED> for FirstOrderLag {
    type Scalar<'a> = LaggedModel<'a>;
    type Lanes<'a> = LaneLaggedModel<'a>;

    #[inline]
    fn prepare(self, system: &System) -> LaggedModel<'_> {
        LaggedModel::new(system)
    }

    fn lanes(self, system: &System) -> LaneLaggedModel<'_> {
        LaneLaggedModel::new(system)
    }
}

/// Wolf's 24 states of a lagged state: what its observations read.
#[inline]
fn wolfs(y: &State<f64, N_LAGGED>) -> State<f64> {
    y.fixed_rows::<N_STATES>(0).into_owned()
}

/// The lag states change no observation: each reads Wolf's states as [`Model`] does.
impl Observe<N_LAGGED> for LaggedModel<'_> {
    #[inline]
    fn pitch(&self, y: &State<f64, N_LAGGED>, body: usize) -> f64 {
        y[self.layout().pitch[body]]
    }

    #[inline]
    fn tilt(&self, y: &State<f64, N_LAGGED>, body: usize) -> f64 {
        Euler::tilt(&y.as_slice()[self.layout().at.attitude[body]..])
    }

    #[inline]
    fn guarded(&self) -> bool {
        Euler::GUARDED
    }

    fn payload_position(&self, y: &State<f64, N_LAGGED>) -> Vector3<f64> {
        self.quasi_steady().payload_position(&wolfs(y))
    }

    fn constraint_residual(&self, y: &State<f64, N_LAGGED>) -> f64 {
        self.quasi_steady().constraint_residual(&wolfs(y))
    }
}

/// Wolf's model with a unit quaternion per body ([`QuatModel`], and [`LaneQuatModel`] in
/// lanes), 27 states: no Euler guard, the events on each body's angle from the vertical.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QuatWolf;

impl RunModel<N_QUAT> for QuatWolf {
    type Scalar<'a> = QuatModel<'a>;
    type Lanes<'a> = LaneQuatModel<'a>;

    #[inline]
    fn prepare(self, system: &System) -> QuatModel<'_> {
        QuatModel::new(system)
    }

    fn lanes(self, system: &System) -> LaneQuatModel<'_> {
        LaneQuatModel::new(system)
    }
}

/// [`QuatWolf`] with first-order lags ([`QuatLaggedModel`], [`LaneQuatLaggedModel`]), 31
/// states.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct QuatFirstOrderLag;

impl RunModel<N_QUAT_LAGGED> for QuatFirstOrderLag {
    type Scalar<'a> = QuatLaggedModel<'a>;
    type Lanes<'a> = LaneQuatLaggedModel<'a>;

    #[inline]
    fn prepare(self, system: &System) -> QuatLaggedModel<'_> {
        QuatLaggedModel::new(system)
    }

    fn lanes(self, system: &System) -> LaneQuatLaggedModel<'_> {
        LaneQuatLaggedModel::new(system)
    }
}

/// The observations of a quaternion state of N states, from its layout's blocks.
fn quat_pitch<const N: usize>(layout: &model::Layout, y: &State<f64, N>, body: usize) -> f64 {
    Quaternion::pitch(&y.as_slice()[layout.at.attitude[body]..])
}

fn quat_tilt<const N: usize>(layout: &model::Layout, y: &State<f64, N>, body: usize) -> f64 {
    Quaternion::tilt(&y.as_slice()[layout.at.attitude[body]..])
}

/// The payload's position and the constraint residual of a quaternion state: those of its
/// Euler state, which has the same direction cosines (to rounding).
fn as_euler<const N: usize>(y: &State<f64, N>) -> State<f64> {
    let mut head = State::<f64, N_QUAT>::zeros();
    head.copy_from(&y.fixed_rows::<N_QUAT>(0));
    model::euler_state::<N_QUAT, N_STATES>(&head)
}

impl Observe<N_QUAT> for QuatModel<'_> {
    #[inline]
    fn pitch(&self, y: &State<f64, N_QUAT>, body: usize) -> f64 {
        quat_pitch(self.layout(), y, body)
    }

    #[inline]
    fn tilt(&self, y: &State<f64, N_QUAT>, body: usize) -> f64 {
        quat_tilt(self.layout(), y, body)
    }

    #[inline]
    fn guarded(&self) -> bool {
        Quaternion::GUARDED
    }

    /// The parachute CG plus r1, r2, r3 along the bodies' axes (Fig. 4).
    fn payload_position(&self, y: &State<f64, N_QUAT>) -> Vector3<f64> {
        let d = &self.system().params;
        let at = &self.layout().at;
        let [a1, a2, a3] = at.attitude.map(|k| {
            <Quaternion as Attitude<f64>>::frame(&y.as_slice()[k..])
                .as_ref()
                .column(2)
                .into_owned()
        });
        y.fixed_rows::<3>(at.position) + a1 * d.r1 + a2 * d.r2 + a3 * d.r3
    }

    fn constraint_residual(&self, y: &State<f64, N_QUAT>) -> f64 {
        model::constraint_residual(self.system(), &as_euler(y)).amax()
    }
}

impl Observe<N_QUAT_LAGGED> for QuatLaggedModel<'_> {
    #[inline]
    fn pitch(&self, y: &State<f64, N_QUAT_LAGGED>, body: usize) -> f64 {
        quat_pitch(self.layout(), y, body)
    }

    #[inline]
    fn tilt(&self, y: &State<f64, N_QUAT_LAGGED>, body: usize) -> f64 {
        quat_tilt(self.layout(), y, body)
    }

    #[inline]
    fn guarded(&self) -> bool {
        Quaternion::GUARDED
    }

    fn payload_position(&self, y: &State<f64, N_QUAT_LAGGED>) -> Vector3<f64> {
        let head = y.fixed_rows::<N_QUAT>(0).into_owned();
        QuatModel::new(self.system()).payload_position(&head)
    }

    fn constraint_residual(&self, y: &State<f64, N_QUAT_LAGGED>) -> f64 {
        model::constraint_residual(self.system(), &as_euler(y)).amax()
    }
}

/// The models a run can ask for at run time. Each is a [`RunModel`] of its own state length;
/// [`with_model!`](crate::with_model) dispatches a choice once, at the entry, to code
/// monomorphised for it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum ModelChoice {
    /// [`Wolf`]: Euler angles and a rigid riser.
    #[default]
    Wolf,
    /// [`FirstOrderLag`]: Wolf's with first-order lags.
    FirstOrderLag,
    /// [`QuatWolf`]: quaternion attitudes and a rigid riser.
    Quaternion,
    /// [`QuatFirstOrderLag`]: quaternion attitudes with first-order lags.
    QuaternionLag,
}

impl ModelChoice {
    /// The model that integrates `system`: Wolf's, or Wolf's with first-order lags where
    /// it has any.
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming `lag` for pure delays, which no run path integrates yet.
    pub fn of(system: &System) -> Result<Self, ParamError> {
        let lag = &system.lag;
        let quaternion = system.attitude == AttitudeForm::Quaternion;
        if lag.is_none() {
            return Ok(if quaternion {
                Self::Quaternion
            } else {
                Self::Wolf
            });
        }
        match lag.form {
            LagForm::FirstOrder if quaternion => Ok(Self::QuaternionLag),
            LagForm::FirstOrder => Ok(Self::FirstOrderLag),
            LagForm::Delay => Err(ParamError::Inconsistent(
                "lag = \"delay\" (a pure delay) is in the linear analysis only so far; \
                 runs take lag = \"first_order\" or no lag (tau1 = tau3 = 0)"
                    .into(),
            )),
        }
    }
}

/// Evaluate `$body` with `$kind` bound to the [`RunModel`] that `$choice`, a
/// [`ModelChoice`], names: one arm per model, each compiled for its own model and state
/// length, so the choice costs one match per entry.
#[macro_export]
macro_rules! with_model {
    ($choice:expr, $kind:ident => $body:expr) => {
        match $choice {
            $crate::runs::ModelChoice::Wolf => {
                let $kind = $crate::runs::Wolf;
                $body
            }
            $crate::runs::ModelChoice::FirstOrderLag => {
                let $kind = $crate::runs::FirstOrderLag;
                $body
            }
            $crate::runs::ModelChoice::Quaternion => {
                let $kind = $crate::runs::QuatWolf;
                $body
            }
            $crate::runs::ModelChoice::QuaternionLag => {
                let $kind = $crate::runs::QuatFirstOrderLag;
                $body
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{direction_cosines, layout::EULER_RIGID, pitched_state};

    /// Wolf's observations read the layout and the Euler part as the equations do.
    #[test]
    fn wolfs_observations_are_its_angles_and_geometry() {
        let s = crate::samples::fig9();
        let mut y = pitched_state(0.3);
        for (k, v) in y.iter_mut().enumerate() {
            *v += 0.05 * (k as f64 + 1.0).sin();
        }
        let m = Wolf.prepare(&s);
        let mut position = y.fixed_rows::<3>(EULER_RIGID.at.position).into_owned();
        for (j, r) in [s.params.r1, s.params.r2, s.params.r3]
            .into_iter()
            .enumerate()
        {
            let k = EULER_RIGID.at.attitude[j];
            let b = direction_cosines(y[k], y[k + 1], y[k + 2]);
            let pitch = m.pitch(&y, j).to_bits();
            assert_eq!(pitch, Euler::pitch(&y.as_slice()[k..]).to_bits());
            assert_eq!(pitch, y[EULER_RIGID.pitch[j]].to_bits());
            assert!((m.tilt(&y, j) - b[(2, 2)].acos()).abs() < 1e-15);
            position += b.column(2) * r;
        }
        assert!((m.payload_position(&y) - position).amax() < 1e-15);
        assert!(m.guarded());
    }
}
