"""Periodic orbits in pure Python: the oracle for ``parastab.orbits``.

It takes other routes on purpose:

- the flow is ``scipy.integrate.solve_ivp`` (DOP853) on this package's own right-hand
  side, and its derivative is a central difference of that flow, one column per state
  (no variational equations, no dual numbers);
- the shooting is ``scipy.optimize.root`` (Levenberg–Marquardt, its own forward-difference
  Jacobian) on the closure, the riser constraint, a phase condition and the gauge fixed
  by orthogonality to the symmetry directions of :func:`.steady.gauge_directions` (the
  core holds named gauge states instead);
- the multipliers are those of Wᵀ Φ W for an orthonormal basis W of the constraint's
  tangent space orthogonal to the symmetry directions and to the flow (the core reads named
  states and divides out the flow on the reduced matrix).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from .._errors import SimulationError
from .integrate import simulate
from .model import N_DYNAMIC_STATES, SystemLike, constraint_residual, rhs
from .steady import constraint_jacobian, gauge_directions

__all__ = ["ReferenceOrbit", "floquet_multipliers", "flow", "monodromy", "periodic_orbit"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_N = N_DYNAMIC_STATES
_RANK_TOL = 1e-7


def flow(system: SystemLike, y0: ArrayLike, period: float, *, rtol: float = 1e-12) -> FloatArray:
    """The integrated states at t* = ``period`` from ``y0`` (DOP853, atol = rtol/100)."""
    run = simulate(system, (0.0, period), y0, rtol=rtol, atol=rtol * 1e-2, method="DOP853")
    if run.status != 0:
        raise SimulationError(f"the reference flow failed: {run.message}")
    out: FloatArray = np.asarray(run.y[:_N, -1])
    return out


def monodromy(
    system: SystemLike, y0: ArrayLike, period: float, *, h: float = 1e-5, rtol: float = 1e-12
) -> FloatArray:
    """∂φ_T/∂z0 by central differences of :func:`flow` (step ``h``), shape (21, 21)."""
    y = np.asarray(y0, dtype=np.float64)
    out = np.empty((_N, _N))
    for j in range(_N):
        up, down = y.copy(), y.copy()
        up[j] += h
        down[j] -= h
        out[:, j] = (
            flow(system, up, period, rtol=rtol) - flow(system, down, period, rtol=rtol)
        ) / (2 * h)
    return out


def _orthonormal_null(m: FloatArray) -> FloatArray:
    _, s, vt = np.linalg.svd(m)
    rank = int(np.sum(s > _RANK_TOL * s[0]))
    out: FloatArray = vt[rank:].T
    return out


def floquet_multipliers(system: SystemLike, y0: ArrayLike, phi: ArrayLike) -> ComplexArray:
    """The nontrivial multipliers of the monodromy ``phi`` of an orbit through ``y0``: the
    eigenvalues of Wᵀ Φ W, W an orthonormal basis of {δz : C δz = 0, δz ⟂ G, δz ⟂ f},
    largest modulus first."""
    y = np.asarray(y0, dtype=np.float64)
    c = constraint_jacobian(system, y)
    g = gauge_directions(y)
    f = rhs(system, y)[:_N]
    w = _orthonormal_null(np.vstack([c, g.T, f[None, :]]))
    mu = np.linalg.eigvals(w.T @ np.asarray(phi) @ w).astype(np.complex128)
    out: ComplexArray = mu[np.argsort(-np.abs(mu), kind="stable")]
    return out


@dataclass(frozen=True)
class ReferenceOrbit:
    """A periodic orbit by :func:`periodic_orbit`: a point, the period and the closure
    max |φ_T(z0) − z0|."""

    y0: FloatArray
    period: float
    closure: float


def periodic_orbit(
    system: SystemLike,
    y0: ArrayLike,
    period: float,
    *,
    rtol: float = 1e-12,
    xtol: float = 1e-13,
    states: Sequence[int] | None = None,
) -> ReferenceOrbit:
    """The orbit through (near) ``y0`` by ``scipy.optimize.root`` on the shooting equations
    (see the module docstring). The phase and gauge conditions are taken at the guess.

    ``states`` (indices of integrated states) are the unknowns with the period, the others
    held at the guess's values: the states of the pitch plane for a planar orbit, whose
    yaw-plane states stay zero (half the flows per Jacobian). Default: all 21."""
    guess = np.asarray(y0, dtype=np.float64).copy()
    free = np.arange(_N) if states is None else np.asarray(states, dtype=np.intp)
    z_g = guess[:_N].copy()
    f_g = rhs(system, guess)[:_N]
    g_g = gauge_directions(guess)
    g_g = np.linalg.svd(g_g, full_matrices=False)[0][:, : np.linalg.matrix_rank(g_g, 1e-7)]
    if states is not None:
        # Only the gauge directions that move the free states constrain them.
        g_g = g_g[:, np.abs(g_g[free]).max(axis=0) > 1e-12] if g_g.size else g_g

    def full(x: FloatArray) -> FloatArray:
        y: FloatArray = guess.copy()
        y[free] = x[:-1]
        return y

    def residual(x: FloatArray) -> FloatArray:
        y = full(x)
        z = y[:_N]
        return np.concatenate(
            [
                flow(system, y, float(x[-1]), rtol=rtol) - z,
                constraint_residual(system, y),
                [f_g @ (z - z_g)],
                g_g.T @ (z - z_g),
            ]
        )

    sol = scipy.optimize.root(
        residual,
        np.concatenate([z_g[free], [period]]),
        method="lm",
        options={"xtol": xtol, "ftol": 1e-15, "eps": 1e-7},
    )
    x = np.asarray(sol.x)
    y = full(x)
    closure = float(np.abs(flow(system, y, float(x[-1]), rtol=rtol) - y[:_N]).max())
    return ReferenceOrbit(y0=y, period=float(x[-1]), closure=closure)
