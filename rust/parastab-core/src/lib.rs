//! Pure-Rust core of parastab.
//!
//! parastab implements D. F. Wolf, "Dynamic Stability of a Nonrigid Parachute and Payload
//! System", J. Aircraft 8(8), 1971: two rigid axisymmetric bodies, a parachute with apparent
//! mass and inertia and a payload, joined by a fixed-length riser. This crate knows nothing
//! of Python; the `parastab-py` crate binds it.
//!
//! - [`params`]: the paper's convenient ratios, physical inputs, and the dimensionless set
//!   of Eq. 14 that the equations of motion use.
//! - [`aero`]: the aerodynamic coefficient models C_N(α), C_T(α).
//! - [`error`]: the error type every fallible function returns.
//!
//! # Features
//!
//! Both are off by default, so the library that the extension links has neither. The
//! crate's own tests and benches turn both on, through its dev-dependency on itself.
//!
//! - `bench`: `floor`, the floor of the right-hand side and its timers, for the benchmarks
//!   (`benches/core.rs`, and the extension's `bench` feature, which enables it).
//! - `testing`: `samples`, the sample problems and systems that the tests and benches
//!   share, and the functions only they call (the batch collectors of `linear`,
//!   `linear::state_index`, `Mode::is_oscillatory`, `roots::companion_eigenvalues`).
//!
//! # References
//!
//! D. F. Wolf, "Dynamic Stability of a Nonrigid Parachute and Payload System",
//! Journal of Aircraft 8(8), 603–609, 1971.

pub mod aero;
pub mod batch;
#[cfg(test)]
mod bits;
pub mod delay;
pub mod ensemble;
pub mod error;
#[cfg(feature = "bench")]
pub mod floor;
pub mod integrate;
pub mod interrupt;
pub mod linear;
pub mod model;
pub mod orbit;
pub mod params;
pub mod roots;
pub mod runs;
#[cfg(any(test, feature = "testing"))]
pub mod samples;
pub mod simulate;

pub use aero::AeroModel;
pub use error::{Error, ParamError};
pub use params::{
    AttitudeForm, Dimensionless, Froude, I1Convention, Lag, LagForm, Physical, Ratios, System,
};
