"""Periodic orbits (limit cycles) by shooting, their Floquet multipliers, and their
continuation in a parameter from a Hopf point (docs/theory.md §5.7).

:func:`periodic_orbit` finds a periodic solution y(t + T) = y(t) of the nonlinear model
near a guess, by Newton's method on the return map:

- the flow φ_T(z0) of the integrated states z and its monodromy matrix Φ = ∂φ_T/∂z0 come
  from the variational equations dΦ/dt = J Φ, integrated with the flow in the core
  (``_core.monodromy``, J Φ in dual numbers), so Φ is exact to the integration tolerance;
- the unknowns are z0 and T. The equations are the closure φ_T(z0) − z0 = 0, the riser
  constraint c(z0) = 0 (Eq. 8; the closure cannot fix it, since c is a first integral of
  the flow), a phase condition f(z_g)·(z0 − z_g) = 0 that fixes where on the orbit z0
  lies (z_g the guess, f the right-hand side), and the gauge states held at the guess's
  values (the joint heading and each body's spin leave families of copies of an orbit,
  as for :func:`parastab.trim`). The system is overdetermined and consistent; each
  Newton step is its least-squares solution.

The Floquet multipliers are the eigenvalues of Φ on the quotient of the constraint's
tangent space by the symmetry directions (the reduction of :func:`parastab.linearize`),
with the trivial multiplier 1 along the flow divided out. The orbit is stable when every
one of them lies inside the unit circle.

:func:`continuation` follows a branch of orbits in one parameter of the system by
pseudo-arclength continuation, starting at a Hopf point of steady descent
(:func:`parastab.stability_boundary`) from the critical mode's eigenvector.

The Eq. 36 sample loses stability as C_Nα1 rises through 1.1859, where the parachute's
fast mode (1.74 rad per t*) crosses into the right half-plane. The orbits born there grow
in amplitude as C_Nα1 rises past it: the Hopf point is supercritical in the pitch plane,
but each planar oscillation is unstable to a motion out of its plane:

>>> import parastab as ps
>>> branch = ps.continuation(ps.paper_sample(aero="cubic"), "CNa1", (1.0, 2.0), n_points=2)
>>> round(branch.hopf, 4), bool(branch.parameter[-1] > branch.hopf)
(1.1859, True)
>>> orbit = branch.orbits[-1]
>>> orbit.stable_in_plane, orbit.stable
(True, False)
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._errors import (
    ParameterError,
    SimulationError,
    _short,
    check_finite,
    check_int,
    check_positive,
)
from .boundary import _check_names, _pair, stability_boundary
from .linearization import DYNAMIC_NAMES, _reduction, constraint_jacobian, linearize
from .model import STATE_NAMES, _finite_state, _system
from .simulate import SimulationResult, simulate
from .steady import trim
from .system import System

__all__ = [
    "Fold",
    "OrbitBranch",
    "OrbitGuess",
    "PeriodicOrbit",
    "continuation",
    "orbit_guess",
    "periodic_orbit",
]

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]

_N = int(_core.LAYOUT["n_dynamic"])
_PITCH = [int(k) for k in _core.LAYOUT["pitch"]]
_INDEX = {name: k for k, name in enumerate(STATE_NAMES)}
# The integrated states are the first n_dynamic of STATE_NAMES (the position follows).
assert tuple(STATE_NAMES[:_N]) == DYNAMIC_NAMES

#: The states of the yaw plane: zero throughout a motion in the pitch plane.
_YAW = [
    _INDEX[n]
    for n in ("v1", "v3", "p1", "p2", "p3", "psi1", "phi1", "psi2", "phi2", "psi3", "phi3")
]
#: The integrated states of the pitch plane.
_PLANE = [k for k in range(_N) if k not in _YAW]
#: An orbit whose yaw-plane states are all below this (radians, C0) lies in the pitch plane.
_PLANAR_TOL = 1e-10


@dataclass(frozen=True)
class OrbitGuess:
    """A starting point for :func:`periodic_orbit`: a state and a period estimate (t*)."""

    y0: FloatArray
    period: float


@dataclass(frozen=True, eq=False)
class PeriodicOrbit:
    """A periodic solution and its stability; build it with :func:`periodic_orbit`.

    Attributes
    ----------
    system : System
        The system.
    y0 : ndarray, shape (len(STATE_NAMES),)
        A point of the orbit (where the phase condition put it; the position is the
        guess's).
    period : float
        T, in t*.
    closure : float
        max |φ_T(z0) − z0| over the integrated states: how well it closes.
    constraint : float
        max |c(z0)|, the riser-constraint residual (Eq. 8) at y0.
    monodromy : ndarray, shape (n_dynamic, n_dynamic)
        Φ = ∂φ_T/∂z0 over the integrated states (DYNAMIC_NAMES order).
    multipliers : ndarray of complex
        The nontrivial Floquet multipliers (the symmetry directions and the constraint's
        invariants removed, and the multiplier 1 along the flow divided out), largest
        modulus first.
    stable : bool
        Whether every one of ``multipliers`` lies inside the unit circle.
    planar_multipliers : ndarray of complex or None
        For an orbit in the pitch plane (every yaw-plane state zero), the nontrivial
        multipliers of the motions that stay in that plane (the pitch plane's block of Φ,
        which the plane's reflection symmetry decouples), largest modulus first; None
        otherwise. The rest of ``multipliers`` belong to the yaw plane: one above 1 there
        means the planar oscillation turns into a motion out of its plane (coning).
    stable_in_plane : bool or None
        Whether every one of ``planar_multipliers`` lies inside the unit circle.
    amplitude_deg : ndarray, shape (3,)
        Half the peak-to-peak pitch θj over the orbit of each body (parachute, riser,
        payload), degrees.
    iterations : int
        Newton iterations taken.
    """

    system: System
    y0: FloatArray
    period: float
    closure: float
    constraint: float
    monodromy: FloatArray
    multipliers: ComplexArray
    stable: bool
    planar_multipliers: ComplexArray | None
    stable_in_plane: bool | None
    amplitude_deg: FloatArray
    iterations: int = field(default=0)

    @property
    def largest_multiplier(self) -> float:
        """The largest modulus among ``multipliers``: < 1 means stable."""
        return float(np.abs(self.multipliers).max()) if self.multipliers.size else 0.0

    def simulate(
        self, *, periods: float = 1.0, rtol: float = 1e-11, samples: int = 200
    ) -> SimulationResult:
        """The orbit integrated over ``periods`` periods from y0 (atol = rtol/1000), with
        ``samples`` output points per period."""
        span = check_positive("periods", periods) * self.period
        n = check_int("samples", samples, minimum=2) * max(1, math.ceil(periods))
        return simulate(
            self.system,
            (0.0, span),
            self.y0,
            rtol=rtol,
            atol=rtol * 1e-3,
            t_eval=np.linspace(0.0, span, n + 1),
            max_steps=1_000_000,
        )

    def __repr__(self) -> str:
        kind = "stable" if self.stable else "unstable"
        amp = ", ".join(f"{a:.4g}" for a in self.amplitude_deg)
        return (
            f"PeriodicOrbit({kind}, period={self.period:.6g}, amplitude_deg=({amp}), "
            f"closure={self.closure:.1e}, largest |multiplier|={self.largest_multiplier:.6g})"
        )


def orbit_guess(result: SimulationResult, *, body: int = 3) -> OrbitGuess:
    """A guess for :func:`periodic_orbit` from a run that passes near an orbit: the state
    at the last upward zero crossing of body ``body``'s pitch but one, and the time
    between the last two. Sample the run finely (``t_eval``): a crossing between two
    output points far apart is missed.

    Raises
    ------
    ParameterError
        If the run has fewer than three upward crossings.

    Examples
    --------
    >>> import parastab as ps
    >>> s = ps.paper_sample(aero="cubic")
    >>> orbit = ps.continuation(s, "CNa1", (1.0, 2.0), n_points=2).orbits[-1]
    >>> guess = ps.orbit_guess(orbit.simulate(periods=3.5), body=1)
    >>> round(guess.period, 3)
    3.611
    """
    if not isinstance(result, SimulationResult):
        raise ParameterError(f"result must be a SimulationResult, got {type(result).__name__}")
    body = check_int("body", body, minimum=1, maximum=3)
    theta = result.y[_PITCH[body - 1]]
    up = np.flatnonzero((theta[:-1] < 0.0) & (theta[1:] >= 0.0))
    if up.size < 3:
        raise ParameterError(
            f"result has {up.size} upward zero crossings of th{body}; it needs at least 3 "
            "(run it longer, or from nearer the orbit)"
        )
    times = []
    for i in up[-2:]:
        t0, t1, a, b = result.t[i], result.t[i + 1], theta[i], theta[i + 1]
        times.append(t0 + (t1 - t0) * (-a) / (b - a))
    k = up[-2] + 1
    return OrbitGuess(
        y0=np.array(result.y[:, k], dtype=np.float64), period=float(times[1] - times[0])
    )


# --------------------------------------------------------------------------------------
# The shooting problem


class _Shooting:
    """The flow of one system, or of a family of systems along one parameter."""

    def __init__(self, system: System, name: str | None, rtol: float, max_steps: int) -> None:
        self.base = system
        self.name = name
        self.rtol = rtol
        self.max_steps = max_steps
        self._cache: dict[float, System] = {}

    def at(self, mu: float | None) -> System:
        if self.name is None or mu is None:
            return self.base
        if mu not in self._cache:
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[mu] = self.base.replace(**{self.name: float(mu)})
        return self._cache[mu]

    def monodromy(
        self, y: FloatArray, period: float, mu: float | None
    ) -> tuple[FloatArray, FloatArray]:
        if not period > 0.0:
            raise SimulationError(f"the period went to {period:.6g} <= 0 during the Newton solve")
        y_end, phi, _ = _core.monodromy(
            self.at(mu)._core, y, period, self.rtol, self.rtol * 1e-3, self.max_steps
        )
        return np.asarray(y_end), np.asarray(phi)

    def flow(self, y: FloatArray, period: float, mu: float) -> FloatArray:
        run = simulate(
            self.at(mu),
            (0.0, period),
            y,
            rtol=self.rtol,
            atol=self.rtol * 1e-3,
            max_steps=self.max_steps,
        )
        if run.status != 0:
            raise SimulationError(f"the flow over one period failed: {run.message}")
        return np.asarray(run.y[:_N, -1])

    def d_mu(self, y: FloatArray, period: float, mu: float) -> FloatArray:
        """∂φ_T/∂μ by a central difference; its error (the flows' ~rtol over the step,
        ~1e-6 relative) only slows Newton's convergence, not where it converges to."""
        h = 1e-4 * max(1.0, abs(mu))
        out: FloatArray = (self.flow(y, period, mu + h) - self.flow(y, period, mu - h)) / (2 * h)
        return out


def _rhs(system: System, y: FloatArray) -> FloatArray:
    dy, _ = _core.rhs(system._core, y)
    return np.asarray(dy)[:_N]


@dataclass
class _Solved:
    y: FloatArray
    period: float
    mu: float | None
    closure: float
    constraint: float
    phi: FloatArray
    jacobian: FloatArray  # rows of the orbit's equations (no arclength), columns z, T[, μ]
    iterations: int


def _newton(
    shooting: _Shooting,
    y: FloatArray,
    period: float,
    mu: float | None,
    rows: FloatArray,
    values: FloatArray,
    gauge: Sequence[int],
    *,
    tol: float,
    max_iter: int,
    n_orbit_rows: int,
) -> _Solved:
    """Newton (least squares) on closure, constraint, gauge and the linear rows
    ``rows @ X = values`` (X = z, T and, when μ is free, μ). The first ``n_orbit_rows`` of
    the linear rows belong to the orbit (phase); the rest (arclength, amplitude) are
    dropped from the returned Jacobian."""
    free_mu = mu is not None and shooting.name is not None
    n_x = _N + 1 + int(free_mu)
    y = y.copy()
    gauge_values = y[list(gauge)].copy()
    closure = constraint = math.inf
    for iteration in range(max_iter + 1):
        system = shooting.at(mu)
        y_end, phi = shooting.monodromy(y, period, mu)
        residual = y_end[:_N] - y[:_N]
        c = np.asarray(_core.constraint_residual(system._core, y))
        x = np.concatenate([y[:_N], [period], [mu] if free_mu else []])
        linear = rows @ x - values
        closure = float(np.abs(residual).max())
        constraint = float(np.abs(c).max())
        if not (math.isfinite(closure) and math.isfinite(constraint)):
            break
        lhs = np.zeros((_N + 3 + len(gauge) + rows.shape[0], n_x))
        lhs[:_N, :_N] = phi - np.eye(_N)
        lhs[:_N, _N] = _rhs(system, y_end)
        lhs[_N : _N + 3, :_N] = constraint_jacobian(system, y)
        for k, g in enumerate(gauge):
            lhs[_N + 3 + k, g] = 1.0
        lhs[_N + 3 + len(gauge) :, :] = rows
        done = (
            closure < tol
            and constraint < tol
            and float(np.abs(linear).max(initial=0.0))
            < tol * max(1.0, float(np.abs(values).max(initial=0.0)))
        )
        if done or iteration == max_iter:
            if not done:
                break
            if free_mu:
                assert mu is not None
                lhs[:_N, _N + 1] = shooting.d_mu(y, period, mu)
            keep = _N + 3 + len(gauge) + n_orbit_rows
            return _Solved(y, period, mu, closure, constraint, phi, lhs[:keep], iteration)
        if free_mu:
            assert mu is not None
            lhs[:_N, _N + 1] = shooting.d_mu(y, period, mu)
        b = -np.concatenate([residual, c, y[list(gauge)] - gauge_values, linear])
        step = np.linalg.lstsq(lhs, b, rcond=None)[0]
        y[:_N] += step[:_N]
        period += float(step[_N])
        if free_mu:
            assert mu is not None
            mu += float(step[_N + 1])
        if not (period > 0.0 and np.all(np.isfinite(y))):
            break
    raise SimulationError(
        f"the shooting did not converge in {max_iter} Newton iterations: the closure was "
        f"{closure:.3g} and the constraint residual {constraint:.3g} (tol {tol:g}); start "
        "nearer the orbit (orbit_guess of a run that passes close to it) or with a better "
        "period"
    )


def _multipliers(system: System, y: FloatArray, phi: FloatArray) -> ComplexArray:
    """The nontrivial Floquet multipliers: Φ on the constraint's tangent space modulo the
    symmetry directions (P Φ S, as in linearize), then modulo the flow direction."""
    r = _reduction(system, y)
    reduced = r.reader @ phi @ r.basis
    v = r.reader @ _rhs(system, y)
    # Φ f = f on the orbit, so the line of P f is invariant with multiplier 1; on an
    # orthonormal complement W of it the quotient map is Wᵀ M W.
    q, _ = np.linalg.qr(np.column_stack([v, np.eye(v.size)]))
    w = q[:, 1:]
    mu = np.linalg.eigvals(w.T @ reduced @ w).astype(np.complex128)
    out: ComplexArray = mu[np.argsort(-np.abs(mu), kind="stable")]
    return out


def _planar_multipliers(system: System, y: FloatArray, phi: FloatArray) -> ComplexArray | None:
    """For an orbit in the pitch plane, the nontrivial multipliers of the motions that stay
    in it (None for another orbit). The reflection y → −y of the yaw plane's states is a
    symmetry, so Φ does not couple the two planes there: the pitch plane's block of Φ, on
    the tangent space of the constraint's in-plane rows, modulo the flow."""
    if np.abs(y[_YAW]).max() > _PLANAR_TOL:
        return None
    c = constraint_jacobian(system, y)[:, _PLANE]
    rows = np.linalg.svd(c)[2][: np.linalg.matrix_rank(c, tol=1e-10 * np.abs(c).max())]
    f = _rhs(system, y)[_PLANE]
    # W: an orthonormal basis of the tangent space orthogonal to f (which lies in it).
    w = _null(np.vstack([rows, f[None, :]]))
    block = phi[np.ix_(_PLANE, _PLANE)]
    mu = np.linalg.eigvals(w.T @ block @ w).astype(np.complex128)
    out: ComplexArray = mu[np.argsort(-np.abs(mu), kind="stable")]
    return out


def _null(m: FloatArray) -> FloatArray:
    """An orthonormal basis of the null space of ``m`` (full row rank)."""
    _, _, vh = np.linalg.svd(m)
    out: FloatArray = vh[m.shape[0] :].T
    return out


def _amplitude(system: System, y: FloatArray, period: float, rtol: float) -> FloatArray:
    run = simulate(
        system,
        (0.0, period),
        y,
        rtol=rtol,
        atol=rtol * 1e-3,
        t_eval=np.linspace(0.0, period, 513),
        max_steps=1_000_000,
    )
    theta = run.y[_PITCH]
    out: FloatArray = np.degrees(0.5 * (theta.max(axis=1) - theta.min(axis=1)))
    return out


def _orbit(solved: _Solved, system: System, rtol: float) -> PeriodicOrbit:
    mu = _multipliers(system, solved.y, solved.phi)
    planar = _planar_multipliers(system, solved.y, solved.phi)
    return PeriodicOrbit(
        system=system,
        y0=solved.y,
        period=solved.period,
        closure=solved.closure,
        constraint=solved.constraint,
        monodromy=solved.phi,
        multipliers=mu,
        stable=bool(np.abs(mu).max(initial=0.0) < 1.0),
        planar_multipliers=planar,
        stable_in_plane=None if planar is None else bool(np.abs(planar).max(initial=0.0) < 1.0),
        amplitude_deg=_amplitude(system, solved.y, solved.period, rtol),
        iterations=solved.iterations,
    )


def _unlagged(system: System) -> System:
    """``system``, if it has no lag: the monodromy carries Wolf's states only."""
    system = _system(system)
    if system.tau1 != 0.0 or system.tau3 != 0.0:
        raise ParameterError(
            f"system has tau1 = {system.tau1!r}, tau3 = {system.tau3!r}; periodic orbits need "
            "a quasi-steady system (tau1 = tau3 = 0): the monodromy does not carry the lag "
            "states yet"
        )
    return system


def _gauge(system: System, y: FloatArray) -> list[int]:
    return list(_reduction(system, y).gauge)


def periodic_orbit(
    system: System,
    y0: ArrayLike,
    period: float,
    *,
    tol: float = 1e-9,
    rtol: float = 1e-11,
    max_iter: int = 30,
    max_steps: int = 1_000_000,
) -> PeriodicOrbit:
    """The periodic orbit of ``system`` through (near) ``y0``, by Newton shooting.

    Parameters
    ----------
    system : System
        The system (still or uniform air: the position must not feed back).
    y0 : array_like, shape (len(STATE_NAMES),)
        A state near the orbit (see :func:`orbit_guess`).
    period : float
        An estimate of the period, in t*.
    tol : float, default 1e-9
        Stop when the closure max |φ_T(z0) − z0|, the constraint residual and the phase
        condition are below it.
    rtol : float, default 1e-11
        The integration tolerance of the flow and its variational equations (atol is
        rtol/1000); keep it well below ``tol``.
    max_iter : int, default 30
        Newton iterations at most.
    max_steps : int, default 10⁶
        Integrator steps per shooting at most.

    Returns
    -------
    PeriodicOrbit

    Raises
    ------
    SimulationError
        If Newton's method does not converge (the message gives the last closure).
    ParameterError
        For bad input (a steady state as the guess, or a system with a lag, included).

    Examples
    --------
    An orbit of the Eq. 36 sample just past its Hopf point at C_Nα1 = 1.1859, polished
    from the second point of a continuation (computed to a looser tolerance):

    >>> import parastab as ps
    >>> s = ps.paper_sample(aero="cubic")
    >>> start = ps.continuation(s, "CNa1", (1.0, 2.0), n_points=2).orbits[-1]
    >>> orbit = ps.periodic_orbit(start.system, start.y0, start.period)
    >>> bool(orbit.closure < 1e-9), round(orbit.period, 3)
    (True, 3.611)
    """
    system = _unlagged(system)
    y = _finite_state(y0, "y0").copy()
    t_period = check_positive("period", period)
    tol = check_positive("tol", tol)
    rtol = check_positive("rtol", rtol)
    max_iter = check_int("max_iter", max_iter, minimum=1)
    max_steps = check_int("max_steps", max_steps, minimum=1)
    f = _rhs(system, y)
    if not np.linalg.norm(f) > 0.0:
        raise ParameterError(
            f"y0 = {_short(y.tolist())} is a steady state (f(y0) = 0); an orbit needs motion"
        )
    rows = np.concatenate([f, [0.0]])[None, :]
    values = np.array([f @ y[:_N]])
    shooting = _Shooting(system, None, rtol, max_steps)
    solved = _newton(
        shooting,
        y,
        t_period,
        None,
        rows,
        values,
        _gauge(system, y),
        tol=tol,
        max_iter=max_iter,
        n_orbit_rows=1,
    )
    return _orbit(solved, system, rtol)


# --------------------------------------------------------------------------------------
# Continuation


@dataclass(frozen=True, eq=False)
class Fold:
    """A fold (turning point) of a branch: where the parameter stops growing along it
    and turns back, and two orbits (one stable or less unstable than the other) meet.

    Attributes
    ----------
    parameter : float
        The parameter's value at the fold: the orbit where its rate along the branch
        vanishes, located by regula falsi on that rate between the two points it lies
        between, each trial a corrected orbit.
    amplitude_deg : ndarray, shape (3,)
        Each body's pitch amplitude there, degrees.
    period : float
        The period there, t*.
    index : int
        The fold lies between points ``index`` and ``index + 1`` of the branch.
    orbit : PeriodicOrbit
        The orbit at the fold (one multiplier is 1 there, to the location's accuracy).
    """

    parameter: float
    amplitude_deg: FloatArray
    period: float
    index: int
    orbit: PeriodicOrbit = field(repr=False)


@dataclass(frozen=True, eq=False)
class OrbitBranch:
    """A branch of periodic orbits along one parameter; build it with :func:`continuation`.

    Attributes
    ----------
    system : System
        The system continued (its ``name`` is overridden along the branch).
    name : str
        The parameter continued.
    hopf : float
        The parameter's value at the Hopf point the branch starts from.
    hopf_frequency : float
        The imaginary part of the critical roots there, rad per t*.
    body : int
        The body whose pitch set the first orbit's amplitude.
    orbits : tuple of PeriodicOrbit
        The points of the branch, in order of arclength from the Hopf point.
    parameter, period : ndarray, shape (n,)
        The parameter's value and the period at each point.
    amplitude_deg : ndarray, shape (n, 3)
        Each body's pitch amplitude at each point, degrees.
    stable : ndarray of bool, shape (n,)
        Whether each orbit is stable.
    folds : tuple of Fold
        The folds found along the branch.
    equilibrium : ndarray, shape (m, 2)
        The equilibrium the orbits surround (the trim at the Hopf point, followed): rows of
        (parameter, λp) over the range the branch covers, for the plot.
    stop_reason : str
        Why the continuation stopped.
    """

    system: System
    name: str
    hopf: float
    hopf_frequency: float
    body: int
    orbits: tuple[PeriodicOrbit, ...]
    parameter: FloatArray
    folds: tuple[Fold, ...]
    equilibrium: FloatArray
    stop_reason: str

    @property
    def period(self) -> FloatArray:
        """The period of each orbit, t*."""
        return np.array([o.period for o in self.orbits])

    @property
    def amplitude_deg(self) -> FloatArray:
        """Each body's pitch amplitude at each point, shape (n, 3), degrees."""
        return np.array([o.amplitude_deg for o in self.orbits]).reshape(-1, 3)

    @property
    def stable(self) -> NDArray[np.bool_]:
        """Whether each orbit is stable."""
        return np.array([o.stable for o in self.orbits], dtype=bool)

    @property
    def stable_in_plane(self) -> NDArray[np.bool_]:
        """Whether each orbit is stable to motions in its plane (False where not planar)."""
        return np.array([bool(o.stable_in_plane) for o in self.orbits], dtype=bool)

    def __len__(self) -> int:
        return len(self.orbits)

    def __repr__(self) -> str:
        n_stable = int(self.stable.sum())
        return (
            f"OrbitBranch({self.name}: Hopf at {self.hopf:.6g}, {len(self.orbits)} orbits "
            f"({n_stable} stable), {len(self.folds)} folds, stopped: {self.stop_reason})"
        )


def _hopf(system: System, name: str, bounds: tuple[float, float]) -> float:
    """The first crossing of λp in ``bounds`` where the critical roots are a complex pair."""
    for value in stability_boundary(system, name, bounds):
        lin = _equilibrium(system.replace(**{name: float(value)}), None)[1]
        critical = lin.roots[np.argmin(np.abs(lin.roots.real))]
        if abs(critical.imag) > 1e-6 * max(1.0, abs(critical)):
            return float(value)
    raise ParameterError(
        f"bounds = {bounds!r} hold no Hopf point of {name!r}: no crossing of lambda_p there "
        "is by a complex pair of roots (a real root crossing is a steady bifurcation)"
    )


def _equilibrium(system: System, guess: FloatArray | None) -> tuple[FloatArray, Any]:
    t = trim(system, guess)
    return np.array(t.state), linearize(system, t.state)


def _hopf_mode(lin: Any, body: int | None) -> tuple[complex, ComplexArray, int]:
    """The critical root (Im > 0) and its eigenvector over DYNAMIC_NAMES, in the pitch
    plane where the pitch and yaw planes share the root, scaled so that body's θ is 1."""
    roots = lin.roots
    upper = np.flatnonzero(roots.imag > 0.0)
    k0 = upper[np.argmin(np.abs(roots[upper].real))]
    lam = complex(roots[k0])
    same = upper[np.abs(roots[upper] - lam) < 1e-6 * abs(lam)]
    vectors = lin.basis @ lin.eigenvectors[:, same]
    if vectors.shape[1] > 1:
        # The combination with no yaw-plane part (a motion in the pitch plane).
        _, _, vh = np.linalg.svd(vectors[_YAW])
        vectors = vectors @ vh[-1].conj()[:, None]
    v = vectors[:, 0]
    if body is None:
        body = 1 + int(np.argmax(np.abs(v[_PITCH])))
    th = _PITCH[body - 1]
    if not abs(v[th]) > 1e-9 * np.abs(v).max():
        raise ParameterError(
            f"body = {body} does not pitch in the critical mode at the Hopf point; "
            "choose another body"
        )
    out: ComplexArray = v / v[th]
    return lam, out, body


def continuation(
    system: System,
    name: str,
    bounds: tuple[float, float],
    *,
    hopf: float | None = None,
    n_points: int = 100,
    step: float = 0.02,
    max_step: float = 0.2,
    first_amplitude_deg: float = 0.5,
    max_amplitude_deg: float = 60.0,
    body: int | None = None,
    tol: float = 1e-8,
    rtol: float = 1e-10,
    max_steps: int = 1_000_000,
) -> OrbitBranch:
    """The branch of periodic orbits born at a Hopf point of ``system``'s steady descent,
    followed in the parameter ``name`` by pseudo-arclength continuation.

    The Hopf point is the first crossing of λp in ``bounds``
    (:func:`parastab.stability_boundary`, so of steady vertical descent's λp) by a complex
    pair of roots, or ``hopf``; the equilibrium is the trim :func:`parastab.trim` finds
    there from its default guess. The
    first orbit is the critical mode's eigenvector at ``first_amplitude_deg`` of body
    ``body``'s pitch (in the pitch plane where the two planes share the roots), corrected
    by Newton with the parameter free; each next one is predicted along the branch's
    tangent and corrected on the hyperplane normal to it, the step growing after easy
    corrections and halving after failed ones (docs/theory.md §5.7). Unknowns are the
    integrated states, the period and the parameter; ∂φ_T/∂μ is a central difference.

    Parameters
    ----------
    system : System
        The system; ``name`` is replaced along the branch.
    name : str
        A parameter that ``system.replace`` accepts (C_Nα1 as ``"CNa1"``, ...).
    bounds : (float, float)
        Where to look for the Hopf point; the branch stops when the parameter leaves them.
    hopf : float, optional
        The Hopf point, if known (skips the search).
    n_points : int, default 100
        The most orbits to compute.
    step, max_step : float, default 0.02, 0.2
        The first and the largest arclength step, in the norm of (z, T, μ) (angles in
        radians, speeds in C0, T in t*).
    first_amplitude_deg : float, default 0.5
        The first orbit's pitch amplitude of ``body``, degrees.
    max_amplitude_deg : float, default 60
        Stop when a body's pitch amplitude exceeds it.
    body : int, optional
        The body whose pitch sets the first amplitude (1 parachute, 2 riser, 3 payload);
        by default the one that pitches most in the critical mode.
    tol, rtol, max_steps
        As :func:`periodic_orbit`, for each point.

    Returns
    -------
    OrbitBranch
        Its ``stop_reason`` says why it ended: ``n_points`` orbits, the parameter leaving
        ``bounds``, an amplitude past ``max_amplitude_deg``, or corrections that failed
        down to a step of 1e-6 of the first.

    Raises
    ------
    ParameterError
        For bad input, a system with a lag, or ``bounds`` with no Hopf point (a crossing of
        λp by a real root is a steady bifurcation, not a Hopf point).
    SimulationError
        If the first orbit, from the eigenvector, does not converge (try a smaller
        ``first_amplitude_deg``).

    Examples
    --------
    The Eq. 36 sample loses stability as C_Nα1 rises through 1.1859; the parachute's
    oscillation grows past it (supercritical in the pitch plane):

    >>> import parastab as ps
    >>> b = ps.continuation(ps.paper_sample(aero="cubic"), "CNa1", (1.0, 2.0), n_points=3)
    >>> b.body, bool(b.amplitude_deg[-1, 0] > b.amplitude_deg[0, 0] > 0.49)
    (1, True)
    """
    system = _unlagged(system)
    if not isinstance(name, str):
        raise ParameterError(f"name = {name!r} is out of range; it must be a parameter's name")
    _check_names(system, [name])
    lo, hi = _pair("bounds", bounds)
    if not hi > lo:
        raise ParameterError(f"bounds = {bounds!r} is out of range; it must have hi > lo")
    n_points = check_int("n_points", n_points, minimum=1, maximum=100_000)
    ds = check_positive("step", step)
    max_step = check_positive("max_step", max_step)
    amp0 = math.radians(check_positive("first_amplitude_deg", first_amplitude_deg))
    max_amp = check_positive("max_amplitude_deg", max_amplitude_deg)
    if body is not None:
        body = check_int("body", body, minimum=1, maximum=3)
    tol = check_positive("tol", tol)
    rtol = check_positive("rtol", rtol)
    max_steps = check_int("max_steps", max_steps, minimum=1)
    if hopf is None:
        mu_h = _hopf(system, name, (lo, hi))
    else:
        mu_h = check_finite("hopf", hopf)
        if not lo <= mu_h <= hi:
            raise ParameterError(f"hopf = {mu_h!r} is out of range; it must lie in bounds")
    shooting = _Shooting(system, name, rtol, max_steps)
    y_eq, lin = _equilibrium(shooting.at(mu_h), None)
    lam, v, body = _hopf_mode(lin, body)
    th, q = _PITCH[body - 1], _INDEX["q" + "123"[body - 1]]

    # The first orbit: θ_body at its largest (q_body = 0) and equal to the amplitude.
    y = y_eq.copy()
    y[:_N] += amp0 * v.real
    n_x = _N + 2
    rows = np.zeros((2, n_x))
    rows[0, q] = 1.0
    rows[1, th] = 1.0
    values = np.array([0.0, y_eq[th] + amp0])
    solved = _newton(
        shooting,
        y,
        2 * math.pi / lam.imag,
        mu_h,
        rows,
        values,
        _gauge(system, y),
        tol=tol,
        max_iter=15,
        n_orbit_rows=1,
    )
    direction = np.zeros(n_x)
    direction[th] = 1.0
    points: list[PeriodicOrbit] = []
    solutions: list[_Solved] = []
    tangents: list[FloatArray] = []
    steps: list[float] = []
    stop = f"n_points = {n_points} reached"

    def tangent(j: FloatArray, previous: FloatArray) -> FloatArray:
        # The null vector of the orbit's equations, on the side of the previous tangent.
        lhs = np.vstack([j, previous])
        rhs = np.concatenate([np.zeros(j.shape[0]), [1.0]])
        t = np.linalg.lstsq(lhs, rhs, rcond=None)[0]
        out: FloatArray = t / np.linalg.norm(t)
        return out

    def correct(previous: _Solved, t_prev: FloatArray, ds: float) -> _Solved:
        """The orbit at arclength ds from ``previous`` along ``t_prev``."""
        assert previous.mu is not None
        x_prev = np.concatenate([previous.y[:_N], [previous.period, previous.mu]])
        x = x_prev + ds * t_prev
        y = previous.y.copy()
        y[:_N] = x[:_N]
        f = _rhs(shooting.at(previous.mu), previous.y)
        rows = np.zeros((2, n_x))
        rows[0, :_N] = f
        rows[1] = t_prev
        values = np.array([f @ previous.y[:_N], t_prev @ x_prev + ds])
        return _newton(
            shooting,
            y,
            float(x[_N]),
            float(x[_N + 1]),
            rows,
            values,
            _gauge(system, previous.y),
            tol=tol,
            max_iter=6,
            n_orbit_rows=1,
        )

    def accept(s: _Solved) -> bool:
        assert s.mu is not None
        orbit = _orbit(s, shooting.at(s.mu), rtol)
        points.append(orbit)
        solutions.append(s)
        tangents.append(tangent(s.jacobian, direction if not tangents else tangents[-1]))
        return bool(orbit.amplitude_deg.max() <= max_amp)

    if not accept(solved):
        stop = f"the amplitude passed max_amplitude_deg = {max_amp:g}"
    while len(points) < n_points and stop.startswith("n_points"):
        try:
            solved = correct(solutions[-1], tangents[-1], ds)
        except (SimulationError, ParameterError):
            # A failed correction, or a parameter the system refuses: a shorter step.
            ds /= 2.0
            if ds < 1e-6 * step:
                stop = "the step fell below 1e-6 of the first (the corrector failed)"
            continue
        steps.append(ds)
        if not accept(solved):
            stop = f"the amplitude passed max_amplitude_deg = {max_amp:g}"
            break
        if not lo <= float(solved.mu or 0.0) <= hi:
            stop = f"{name} left bounds"
            break
        if solved.iterations <= 3:
            ds = min(1.3 * ds, max_step)

    def turning(k: int, h: float) -> tuple[float, _Solved, float]:
        """μ's rate along the branch at arclength h from point k along its tangent."""
        s_ = solutions[k] if h == 0.0 else correct(solutions[k], tangents[k], h)
        t = tangent(s_.jacobian, tangents[k])
        return float(t[n_mu]), s_, h

    # A fold is where μ's rate along the branch changes sign: regula falsi (Illinois) on
    # that rate against the arclength from the point before it.
    n_mu = _N + 1
    folds = []
    for k in range(len(points) - 1):
        ga, gb = tangents[k][n_mu], tangents[k + 1][n_mu]
        if not ga * gb < 0.0:
            continue
        lo_h, hi_h, best = 0.0, steps[k], solutions[k + 1]
        try:
            for _ in range(12):
                h = (lo_h * gb - hi_h * ga) / (gb - ga)
                g, best, _h = turning(k, h)
                if abs(g) < 1e-9:
                    break
                if g * ga > 0.0:
                    lo_h, ga, gb = h, g, gb / 2.0
                else:
                    hi_h, gb, ga = h, g, ga / 2.0
        except SimulationError:
            pass
        assert best.mu is not None
        at = _orbit(best, shooting.at(best.mu), rtol)
        folds.append(
            Fold(
                parameter=float(best.mu),
                amplitude_deg=at.amplitude_deg,
                period=at.period,
                index=k,
                orbit=at,
            )
        )
    params = [float(s_.mu or 0.0) for s_ in solutions]

    # The equilibrium over the branch's range and a margin (for the plot's context).
    first, last = min(*params, mu_h), max(*params, mu_h)
    margin = 0.1 * (last - first)
    grid = np.linspace(max(lo, first - margin), min(hi, last + margin), 41)
    eq = []
    guess = y_eq
    for value in grid:
        state, lin_k = _equilibrium(shooting.at(float(value)), guess)
        guess = state
        eq.append((float(value), lin_k.lambda_p))
    return OrbitBranch(
        system=system,
        name=name,
        hopf=mu_h,
        hopf_frequency=float(lam.imag),
        body=body,
        orbits=tuple(points),
        parameter=np.array(params),
        folds=tuple(folds),
        equilibrium=np.array(eq),
        stop_reason=stop,
    )
