"""Trims and linearisation in pure Python: the oracle for ``parastab.steady`` and
``parastab.linearization``.

It takes other routes on purpose:

- every derivative is a Richardson-extrapolated central difference of this package's own
  right-hand side and constraint residual (no exact Jacobians, no shift rule);
- the symmetry directions come from the group actions themselves, applied to the
  direction-cosine matrices (B_j → Rz(δ) B_j for the joint heading, B_j → B_j Rz(γ) for the
  spin of body j, with its body-axis components turned by Rz(γ)ᵀ) and converted back to
  Euler angles, then differenced, rather than from the Euler-rate formulas;
- the trim is solved by ``scipy.optimize.least_squares`` (Levenberg–Marquardt), holding
  only the headings ψ_j and leaving any other gauge direction to the damping;
- the reduction is by an orthonormal basis, not named coordinates: W spans the part of the
  constraint's tangent space T = null(C) orthogonal to the symmetry directions, and the
  state matrix is Wᵀ J W, the operator J induces on T / span(G) at a trim (where J maps T
  into itself and the generators to zero).

Its eigenvalues must agree with the core path's; the matrices do not (other bases).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Final

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from .._errors import SimulationError
from .linear import sort_roots
from .model import (
    N_DYNAMIC_STATES,
    STATE_NAMES,
    SystemLike,
    constraint_residual,
    direction_cosines,
    jacobian,
    reference_state,
    rhs,
)
from .params import quasi_steady

__all__ = ["ReferenceLinearization", "ReferenceTrim", "gauge_directions", "linearize", "trim"]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_IX: Final = {name: k for k, name in enumerate(STATE_NAMES)}
_BODIES: Final = ("1", "2", "3")
#: Relative size below which a singular value counts as zero.
_RANK_TOL: Final = 1e-7
_TURN: Final = 2.0 * math.pi


def _richardson(f: Callable[[float], FloatArray], x0: float, h: float) -> FloatArray:
    """d f / dx at x0 by central differences of steps h and h/2, extrapolated."""

    def diff(step: float) -> FloatArray:
        d: FloatArray = (np.asarray(f(x0 + step)) - np.asarray(f(x0 - step))) / (2.0 * step)
        return d

    out: FloatArray = (4.0 * diff(0.5 * h) - diff(h)) / 3.0
    return out


def constraint_jacobian(system: SystemLike, y: ArrayLike) -> FloatArray:
    """∂c/∂z over the 21 integrated states, by Richardson-extrapolated central differences
    of :func:`constraint_residual` (step 2⁻¹²·max(1, |y_j|)), shape (3, 21)."""
    y0 = np.asarray(y, dtype=np.float64)
    out = np.empty((3, N_DYNAMIC_STATES))
    for j in range(N_DYNAMIC_STATES):

        def c(x: float, j: int = j) -> FloatArray:
            yy = y0.copy()
            yy[j] = x
            return constraint_residual(system, yy)

        out[:, j] = _richardson(c, float(y0[j]), 2.0**-12 * max(1.0, abs(float(y0[j]))))
    return out


def _euler(b: FloatArray) -> tuple[float, float, float]:
    """(ψ, θ, φ) of a direction-cosine matrix B = Rz(ψ) Ry(θ) Rx(φ), |θ| < 90°."""
    return (
        math.atan2(b[1, 0], b[0, 0]),
        -math.asin(max(-1.0, min(1.0, b[2, 0]))),
        math.atan2(b[2, 1], b[2, 2]),
    )


def _rz(a: float) -> FloatArray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _act(y: FloatArray, heading: float, spins: tuple[float, float, float]) -> FloatArray:
    """The state turned by ``heading`` about the vertical and each body spun about its axis."""
    out: FloatArray = y.copy()
    for body, gamma in zip(_BODIES, spins, strict=True):
        b = direction_cosines(*(float(y[_IX[a + body]]) for a in ("psi", "th", "phi")))
        psi, th, phi = _euler(_rz(heading) @ b @ _rz(gamma))
        # Keep ψ and φ continuous with the input (atan2 wraps at ±π).
        psi += _TURN * round((float(y[_IX["psi" + body]]) - psi) / _TURN)
        phi += _TURN * round((float(y[_IX["phi" + body]]) - phi) / _TURN)
        out[_IX["psi" + body]], out[_IX["th" + body]], out[_IX["phi" + body]] = psi, th, phi
        turn = _rz(gamma).T[:2, :2]
        for a, b_ in (("u", "v"), ("p", "q")):
            if a + body in _IX:
                i, k = _IX[a + body], _IX[b_ + body]
                out[[i, k]] = turn @ y[[i, k]]
    return out


def gauge_directions(y: ArrayLike) -> FloatArray:
    """The derivatives of the symmetry actions at ``y`` (joint heading, then each body's
    spin), by Richardson differences of :func:`_act` (step 1e-3), shape (21, 4)."""
    y0 = np.asarray(y, dtype=np.float64)

    def heading(a: float) -> FloatArray:
        return _act(y0, a, (0.0, 0.0, 0.0))

    def spin(k: int) -> Callable[[float], FloatArray]:
        def act(a: float) -> FloatArray:
            spins = [0.0, 0.0, 0.0]
            spins[k] = a
            return _act(y0, 0.0, (spins[0], spins[1], spins[2]))

        return act

    cols = [_richardson(heading, 0.0, 1e-3)] + [_richardson(spin(k), 0.0, 1e-3) for k in range(3)]
    out: FloatArray = np.array(cols).T[:N_DYNAMIC_STATES]
    return out


@dataclass(frozen=True)
class ReferenceTrim:
    """A trim by :func:`trim`: the state, the residual max(|dz/dt*|, |c|) and the
    iterations (function evaluations of the solver)."""

    state: FloatArray
    residual_norm: float
    nfev: int


def _residual(system: SystemLike, y: FloatArray) -> FloatArray:
    return np.concatenate([rhs(system, y)[:N_DYNAMIC_STATES], constraint_residual(system, y)])


def trim(
    system: SystemLike, guess: ArrayLike | None = None, *, tol: float = 1e-10
) -> ReferenceTrim:
    """A steady state near ``guess`` (default steady vertical descent) by Levenberg–Marquardt.

    Equations: the 21 derivatives of the integrated states, the 3 constraint residuals and
    ψ_j = guess's ψ_j for the three bodies. A lagged system has the trims of the quasi-steady
    one (docs/theory.md §5.2): the 24 states returned, whose lag states settle to χ
    (:func:`parastab.reference.model.settled_state`).

    Raises
    ------
    SimulationError
        If the residual max(|dz/dt*|, |c|) at the solution exceeds ``tol``.
    """
    # The steady states of a lagged system are the quasi-steady ones (docs/theory.md §5.2).
    system = quasi_steady(system)
    y0 = reference_state(system) if guess is None else np.array(guess, dtype=np.float64)
    headings = [_IX["psi" + b] for b in _BODIES]
    psi0 = y0[headings].copy()

    def full(z: FloatArray) -> FloatArray:
        y: FloatArray = y0.copy()
        y[:N_DYNAMIC_STATES] = z
        return y

    def fun(z: FloatArray) -> FloatArray:
        return np.concatenate([_residual(system, full(z)), z[headings] - psi0])

    def jac(z: FloatArray) -> FloatArray:
        y = full(z)
        pin = np.zeros((3, N_DYNAMIC_STATES))
        pin[range(3), headings] = 1.0
        out: FloatArray = np.vstack([jacobian(system, y), constraint_jacobian(system, y), pin])
        return out

    sol = scipy.optimize.least_squares(
        fun, y0[:N_DYNAMIC_STATES], jac=jac, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15
    )
    y = full(sol.x)
    norm = float(np.max(np.abs(_residual(system, y))))
    if not norm <= tol:
        raise SimulationError(f"the reference trim did not converge (residual {norm:.3g})")
    return ReferenceTrim(state=y, residual_norm=norm, nfev=int(sol.nfev))


@dataclass(frozen=True)
class ReferenceLinearization:
    """The reduced linearisation by :func:`linearize`: ``state_matrix`` = Wᵀ J W over the
    orthonormal columns of ``basis`` (W, 21 × m), and its sorted ``roots``."""

    state_matrix: FloatArray
    roots: ComplexArray
    basis: FloatArray

    @property
    def lambda_p(self) -> float:
        """The largest real part of the roots."""
        return float(np.max(self.roots.real))


def _span(m: FloatArray) -> FloatArray:
    u, s, _ = np.linalg.svd(m, full_matrices=False)
    out: FloatArray = u[:, s > _RANK_TOL * s[0]] if s.size and s[0] > 0 else u[:, :0]
    return out


def linearize(system: SystemLike, y: ArrayLike) -> ReferenceLinearization:
    """The linearisation at ``y`` reduced by orthonormal bases (see the module docstring)."""
    y0 = np.asarray(y, dtype=np.float64)
    j = jacobian(system, y0)
    c = constraint_jacobian(system, y0)
    _, s, vt = np.linalg.svd(c)
    tangent = vt[int(np.sum(s > _RANK_TOL * s[0])) :].T  # null(C), orthonormal
    g = _span(tangent.T @ gauge_directions(y0))  # the generators in T's coordinates
    # W: the orthogonal complement of span(G) within T.
    u, _, _ = np.linalg.svd(np.eye(tangent.shape[1]) - g @ g.T)
    w = tangent @ u[:, : tangent.shape[1] - g.shape[1]]
    a = w.T @ j @ w
    return ReferenceLinearization(state_matrix=a, roots=sort_roots(np.linalg.eigvals(a)), basis=w)
