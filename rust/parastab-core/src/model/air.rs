//! The air the bodies move through (docs/theory.md §5.1): its velocity W(t, r) in Earth
//! axes, dimensionless (in units of the descent speed C0). Each body's aerodynamic load uses
//! its velocity relative to the air, V − Bᵀ W; the density is constant.

use nalgebra::{RealField, Vector3};

use super::constants::constants;
use super::ModelScalar;
use crate::error::{finite, ParamError};

constants! {
    /// A uniform wind's velocity in Earth axes over C0, zero for still air.
    pub(crate) struct WindConstants { x, y, z }
}

impl WindConstants<f64> {
    pub(crate) fn new(air: &AirModel) -> Self {
        let [x, y, z] = air.wind();
        Self { x, y, z }
    }
}

impl<T: Copy> WindConstants<T> {
    /// The uniform wind these constants describe.
    pub(crate) fn uniform(&self) -> UniformWind<T> {
        UniformWind(Vector3::new(self.x, self.y, self.z))
    }
}

/// A field of air velocity, in the scalar of evaluation.
pub trait Air<T> {
    /// Whether the air is still everywhere: the model then leaves the relative-velocity
    /// terms out, at no cost.
    const STILL: bool;

    /// The air's velocity in Earth axes at time `t` and position `r` (in L, z down).
    fn velocity(&self, t: T, r: &Vector3<T>) -> Vector3<T>;
}

/// Air at rest: Wolf's model.
pub struct StillAir;

impl<T: ModelScalar> Air<T> for StillAir
where
    T::Element: RealField + Copy,
{
    const STILL: bool = true;

    #[inline(always)]
    fn velocity(&self, _t: T, _r: &Vector3<T>) -> Vector3<T> {
        Vector3::zeros()
    }
}

/// The same wind everywhere and always.
pub struct UniformWind<T>(pub Vector3<T>);

impl<T: ModelScalar> Air<T> for UniformWind<T>
where
    T::Element: RealField + Copy,
{
    const STILL: bool = false;

    #[inline(always)]
    fn velocity(&self, _t: T, _r: &Vector3<T>) -> Vector3<T> {
        self.0
    }
}

/// The air of a system.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum AirModel {
    /// At rest.
    #[default]
    Still,
    /// A steady wind, the same everywhere: its velocity in Earth axes over C0 (z down).
    Uniform([f64; 3]),
}

impl AirModel {
    /// A uniform wind of velocity `w` (Earth axes, over C0).
    ///
    /// # Errors
    ///
    /// [`ParamError`] naming the component that is not finite.
    pub fn uniform(w: [f64; 3]) -> Result<Self, ParamError> {
        for (name, v) in ["wind[0]", "wind[1]", "wind[2]"].into_iter().zip(w) {
            finite(name, v)?;
        }
        // Exactly zero: still air, and the model leaves the wind terms out.
        Ok(if w.iter().all(|&x| x == 0.0) {
            Self::Still
        } else {
            Self::Uniform(w)
        })
    }

    /// The wind velocity, zero for still air.
    pub fn wind(&self) -> [f64; 3] {
        match self {
            Self::Still => [0.0; 3],
            Self::Uniform(w) => *w,
        }
    }
}
