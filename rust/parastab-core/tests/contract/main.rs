//! The core's contract tests, one binary: each module was a test binary of its own, and
//! every binary links the crate and instantiates its generics again.

mod generic;
mod integrator;
mod jacobian;
mod linear;
mod params_contract;
mod roots_contract;
mod wind;
mod wind_field;
