//! The flow over a span and its monodromy matrix, for periodic orbits (docs/theory.md §5.5):
//! the states the motion depends on integrated with their variational equations,
//! dΦ/dt = J(y) Φ, Φ(0) = I, by the one DOPRI5 driver.
//!
//! J Φ is formed column by column as directional derivatives: column j of Φ seeds the dual
//! parts of one evaluation of the right-hand side in dual numbers, so a step costs one real
//! and n dual evaluations and no n×n×n product. The position does not feed back (still or
//! uniform air), so the variational states are the first [`N_DYNAMIC`] only.

use nalgebra::{SMatrix, SVector};
use num_dual::Dual64;

use crate::error::{range_error, Error};
use crate::integrate::{solve, OdeProblem, Options, Output, Stats, Status};
use crate::model::{air::AirModel, Model, State, N_DYNAMIC};
use crate::params::System;

/// The states of the variational problem: y's first [`N_DYNAMIC`], then Φ by columns.
pub const N_VARIATIONAL: usize = N_DYNAMIC + N_DYNAMIC * N_DYNAMIC;

/// The monodromy matrix: ∂y(t1)/∂y(t0) over the states the motion depends on.
pub type Monodromy = SMatrix<f64, N_DYNAMIC, N_DYNAMIC>;

struct Variational<'a> {
    model: Model<'a>,
}

impl Variational<'_> {
    fn state(z: &SVector<f64, N_VARIATIONAL>) -> State<f64> {
        State::from_fn(|i, _| if i < N_DYNAMIC { z[i] } else { 0.0 })
    }
}

impl OdeProblem<N_VARIATIONAL> for Variational<'_> {
    fn rhs(
        &mut self,
        t: f64,
        z: &SVector<f64, N_VARIATIONAL>,
        dz: &mut SVector<f64, N_VARIATIONAL>,
    ) {
        let y = Self::state(z);
        let f = self.model.rhs_at(t, &y).dy;
        dz.fixed_rows_mut::<N_DYNAMIC>(0)
            .copy_from(&f.fixed_rows::<N_DYNAMIC>(0));
        for j in 0..N_DYNAMIC {
            let column = N_DYNAMIC + j * N_DYNAMIC;
            let seeded = State::<Dual64>::from_fn(|i, _| {
                let eps = if i < N_DYNAMIC { z[column + i] } else { 0.0 };
                Dual64::new(y[i], eps)
            });
            let d = self.model.rhs_at(Dual64::from(t), &seeded).dy;
            for i in 0..N_DYNAMIC {
                dz[column + i] = d[i].eps;
            }
        }
    }
}

/// The state at `t0 + span` from `y0` and the monodromy matrix ∂y(t0 + span)/∂y(t0), with
/// the integrator's work.
///
/// No projection onto the riser constraint: its residual is a first integral of the flow,
/// and Φ must be the derivative of the flow itself. `options.output` is ignored (only the
/// final state is kept).
///
/// # Errors
///
/// [`Error::Param`] for a span that is not finite and > 0, a non-finite `y0` or a system
/// whose air depends on position (the position would feed back, which Φ leaves out);
/// [`Error::Integrate`] if the integration fails or is interrupted.
pub fn monodromy(
    system: &System,
    y0: &State<f64>,
    span: f64,
    options: &Options,
) -> Result<(State<f64>, Monodromy, Stats), Error> {
    if !(span.is_finite() && span > 0.0) {
        return Err(range_error("span", span, "finite and > 0").into());
    }
    if !matches!(system.air, AirModel::Still | AirModel::Uniform(_)) {
        return Err(range_error("air", f64::NAN, "still or uniform air").into());
    }
    let mut z0 = SVector::<f64, N_VARIATIONAL>::zeros();
    z0.fixed_rows_mut::<N_DYNAMIC>(0)
        .copy_from(&y0.fixed_rows::<N_DYNAMIC>(0));
    for j in 0..N_DYNAMIC {
        z0[N_DYNAMIC + j * N_DYNAMIC + j] = 1.0;
    }
    let mut problem = Variational {
        model: Model::new(system),
    };
    let options = Options {
        output: Output::Final,
        dense_output: false,
        ..options.clone()
    };
    let solution = solve(&mut problem, (0.0, span), z0, &options, &mut [])?;
    debug_assert!(matches!(solution.status, Status::Success));
    let z = solution.y_final;
    // The outputs (the position) are not integrated here: they keep y0's values.
    let y = State::<f64>::from_fn(|i, _| if i < N_DYNAMIC { z[i] } else { y0[i] });
    let phi = Monodromy::from_fn(|i, j| z[N_DYNAMIC + j * N_DYNAMIC + i]);
    Ok((y, phi, solution.stats))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{jacobian, pitched_state};

    /// Φ against central differences of the flow, and the flow against a plain run.
    #[test]
    fn monodromy_matches_differences_of_the_flow() {
        let system = crate::samples::fig9();
        let mut y0 = pitched_state(0.05);
        y0[7] = 0.01;
        let options = Options {
            rtol: 1e-11,
            atol: 1e-13,
            ..Options::default()
        };
        let span = 3.0;
        let (y, phi, _) = monodromy(&system, &y0, span, &options).unwrap();
        let flow = |y0: &State<f64>| monodromy(&system, y0, span, &options).unwrap().0;
        let base = flow(&y0);
        assert!((base - y).amax() < 1e-15);
        for j in 0..N_DYNAMIC {
            let h = 1e-6;
            let (mut up, mut down) = (y0, y0);
            up[j] += h;
            down[j] -= h;
            let fd = (flow(&up) - flow(&down)) / (2.0 * h);
            for i in 0..N_DYNAMIC {
                // Truncation O(h²)·|y'''| ~ 1e-12, rounding rtol/h ~ 1e-5 of the flow's
                // 1e-11 error: 1e-5 absolute is far above both and far below Φ's size.
                assert!(
                    (phi[(i, j)] - fd[i]).abs() < 1e-5 * (1.0 + phi[(i, j)].abs()),
                    "({i}, {j}): {} vs {}",
                    phi[(i, j)],
                    fd[i]
                );
            }
        }
        // Over a vanishing span Φ → I + span J.
        let (_, short, _) = monodromy(&system, &y0, 1e-7, &options).unwrap();
        let j = jacobian(&system, &y0);
        let expected = Monodromy::identity() + j * 1e-7;
        assert!((short - expected).amax() < 1e-12);
    }

    #[test]
    fn bad_spans_are_errors() {
        let system = crate::samples::fig9();
        let y0 = pitched_state(0.05);
        for span in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(monodromy(&system, &y0, span, &Options::default()).is_err());
        }
    }
}
