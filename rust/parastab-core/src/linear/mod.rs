//! Linear stability of steady vertical descent (model.md §5; Eqs. 26–31, 34, 35).
//!
//! Small disturbances of the reference state (u = v = p = q = angles = 0, w1 = w3 = 1) obey
//! the pitch-plane equations of Eq. 29, written here in first-order form x' = A x for
//! x = (u1, θ1, q1, u3, θ3, q3, θ2) ([`LINEAR_STATE_NAMES`]). The yaw plane gives the same
//! polynomial, and the axial set (Eq. 30) has the single root −G15. Times are
//! dimensionless, t* = C0 t / L.
//!
//! - [`g_coefficients`]: G1..G15 of Eq. 31 (the table of model.md §5).
//! - [`state_matrix`]: A, the first-order form of Eq. 29.
//! - [`characteristic_polynomial`]: det(λI − A), by closed-form expansion of the Eq. 29
//!   determinant, exactly from the G's; its roots come from [`crate::roots`].
//! - [`lambda_p`]: the largest real part of the roots, > 0 meaning unstable.
//! - [`LinearAnalysis`]: everything for one system — roots, modes, eigenvectors, the
//!   general solution of Eq. 35 and the time response.
//! - [`lambda_p_batch`] and [`roots_batch`] (into a compact [`Batch`]), [`batch`] and
//!   [`batch_into`] (any closure): parameter sweeps on a local rayon pool, with per-point
//!   errors that name the index.
//!
//! The module mirrors `parastab.reference.linear` in Python: the same names
//! ([`LINEAR_STATE_NAMES`], [`g_coefficients`], [`state_matrix`],
//! [`characteristic_polynomial`], [`linear_analysis`], [`GeneralSolution`], [`ModeTerm`]),
//! the same G ordering, state matrix and root order.

use std::f64::consts::{LN_2, PI};

use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;
use thiserror::Error;

use crate::aero::AeroModel;
use crate::error::{finite, ParamError};
use crate::params::{Dimensionless, Ratios, System};
use crate::roots::{self, RootError, C64};

mod analysis;
mod batches;
mod coefficients;
mod delay;
mod eigen;
mod lag;
mod modes;
mod solution;
mod sweep;

pub use analysis::*;
pub use batches::*;
pub use coefficients::*;
pub use delay::*;
use eigen::*;
pub use lag::*;
pub use modes::*;
pub use solution::*;
pub use sweep::*;

/// Number of states of the pitch-plane linear system.
pub const N_STATES: usize = 7;

/// Number of G coefficients (Eq. 31).
pub const N_G: usize = 15;

/// The states of the pitch-plane linear system, in the order of the state matrix.
pub const LINEAR_STATE_NAMES: [&str; N_STATES] = ["u1", "th1", "q1", "u3", "th3", "q3", "th2"];

/// The 7×7 state matrix A of x' = A x (Eq. 29 in first-order form).
pub type StateMatrix = SMatrix<f64, N_STATES, N_STATES>;

/// A complex 7×7 matrix (eigenvectors, modal amplitudes).
pub type ComplexMatrix = SMatrix<C64, N_STATES, N_STATES>;

/// The G coefficients G1..G15 (Eq. 31); element 0 is G1.
pub type GCoefficients = [f64; N_G];

/// The characteristic polynomial's 8 coefficients, highest power first, monic.
pub type Polynomial = [f64; N_STATES + 1];

/// Above this eigenvector condition number the modal form (Eq. 35) is numerically
/// meaningless (as in the Python reference).
pub const MAX_EIGENVECTOR_CONDITION: f64 = 1e10;

/// Points computed per task in the batch functions.
const BATCH_CHUNK: usize = 256;

/// The largest |t*|·‖A‖₁ that [`LinearAnalysis::response`] accepts. Beyond it nalgebra's
/// scaling-and-squaring exponential overflows its norm estimates (they use ‖A t‖^27).
pub const MAX_RESPONSE_SCALE: f64 = 1e8;

/// An error of the linear analysis.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LinearError {
    /// An input parameter is invalid.
    #[error(transparent)]
    Param(#[from] ParamError),
    /// The characteristic polynomial's roots could not be computed.
    #[error(transparent)]
    Roots(#[from] RootError),
    /// The state matrix is (nearly) defective, so it has no well-conditioned modal form.
    #[error(
        "the state matrix is nearly defective (eigenvector condition number {condition:.3e} > \
         {max:.0e}), so the modal form of Eq. 35 is unreliable; use response() instead"
    )]
    Defective {
        /// The 2-norm condition number of the eigenvector matrix.
        condition: f64,
        /// The largest accepted, [`MAX_EIGENVECTOR_CONDITION`].
        max: f64,
    },
    /// The roots of a delayed characteristic function could not be certified: the
    /// argument principle's count of zeros right of λp's neighbourhood disagrees with the
    /// roots found, or could not be made.
    #[error("the delayed analysis's λp is not certified: {0}")]
    DelayUncertified(String),
    /// A batch point failed; `source` says why.
    #[error("point {index}: {source}")]
    AtPoint {
        /// The index of the point in the batch.
        index: usize,
        /// What went wrong there.
        source: Box<LinearError>,
    },
    /// The local thread pool could not be built.
    #[error("could not build a thread pool of {n_threads} threads: {message}")]
    ThreadPool {
        /// The number of threads asked for.
        n_threads: usize,
        /// rayon's message.
        message: String,
    },
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's sample (Eqs. 32–33) with C_Nα1 = `cn1` and Fr = 19.7.
    fn sample(cn1: f64) -> SweepPoint {
        SweepPoint {
            ratios: crate::samples::paper_ratios(),
            cn_alpha1: cn1,
            cn_alpha3: 1.0,
        }
    }

    fn sample_system(cn1: f64) -> System {
        let p = sample(cn1);
        System::new(
            p.ratios.dimensionless().unwrap(),
            AeroModel::linear(cn1, 1.0).unwrap(),
            AeroModel::linear(1.0, 0.5).unwrap(),
        )
        .unwrap()
    }

    #[test]
    fn system_and_sweep_point_agree() {
        let s = sample_system(1.0);
        let g = g_coefficients(&s);
        let h = sample(1.0).g_coefficients().unwrap();
        assert!(g.iter().zip(&h).all(|(a, b)| a.to_bits() == b.to_bits()));
        // G12 = 1/r2 and G13 + G14 = (r1 + r3)/r2 = (1 − r2)/r2.
        assert!((g[12] + g[13] - (g[11] - 1.0)).abs() < 1e-14 * g[11]);
        let lp = lambda_p(&s).unwrap();
        assert!((lp - sample(1.0).lambda_p().unwrap()).abs() < 1e-300);
    }

    #[test]
    fn invalid_points_name_the_parameter() {
        let mut p = sample(1.0);
        p.ratios.r1g = 1.5;
        let e = p.lambda_p().unwrap_err().to_string();
        assert!(e.contains("r1g = 1.5"), "{e}");
        p = sample(f64::INFINITY);
        let e = p.lambda_p().unwrap_err().to_string();
        assert!(e.contains("cn_alpha1 = inf"), "{e}");
        let mut g = sample(1.0).g_coefficients().unwrap();
        g[6] = f64::NAN;
        let e = lambda_p_of_g(&g).unwrap_err().to_string();
        assert!(e.contains("G7 = NaN"), "{e}");
        let e = LinearAnalysis::from_g(g).unwrap_err().to_string();
        assert!(e.contains("G7 = NaN"), "{e}");
    }
}
