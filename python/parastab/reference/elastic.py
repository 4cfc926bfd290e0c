"""The elastic riser in the reference (docs/theory.md §5.4): two free bodies joined by a
tension-only spring–damper, integrated with scipy's stiff ``Radau``.

Each body keeps its equations of docs/theory.md §1.7 with the riser force ``f`` a known
function of the state instead of the unknown of the constraint solve (§1.9): the riser's
own rates and angles drop out and the payload CG's position becomes a state. The riser's
line runs from the parachute's attachment P1 = x1 + r1 B¹e3 to the payload's
P3 = x3 − r3 B³e3; its length is ℓ = |P3 − P1| and its axis ê = (P3 − P1)/ℓ takes the
place of the riser's z2 axis in the direction products b_R = B¹ᵀê and b_S = B³ᵀê (Eqs. 5,
7). The force (§8 of the model) is

    f = max(0, K (ℓ − ℓ0) + c ℓ̇)  while ℓ > ℓ0,  0 while ℓ ≤ ℓ0 (slack),

with K = κ/ℓ0 for the axial stiffness κ = EA/(½ρC0²A1) and c = 2ζ√(K μ) for the damping
ratio ζ of the axial mode of the two masses, μ = m1 m3/(m1 + m3) (m1 = k1 r1 and
m3 = k3 r3 rA, the masses of §1.7). The unstretched length is ℓ0 = r2/(1 + f0/κ), so the
riser is r2 long under the steady descent's force f0 and steady descent is the same
equilibrium as the rigid model's, for every κ.

This module is its own implementation: it shares only the air loads, the direction
cosines and the Euler rates with ``model``.

State order (``ELASTIC_STATE_NAMES``)::

    u1 v1 w1 u3 v3 w3 p1 q1 p3 q3 psi1 th1 phi1 psi3 th3 phi3 x y z x3 y3 z3
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Final

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._errors import ParameterError, check_finite
from .model import (
    STATE_NAMES,
    SystemLike,
    _air_load,
    _dcm,
    _euler_rates,
    _Model,
    _prepare,
    _solve,
)

__all__ = [
    "ELASTIC_STATE_NAMES",
    "ElasticResult",
    "ElasticRiser",
    "elastic_rhs",
    "elastic_state",
    "riser_length",
    "simulate_elastic",
]

FloatArray = NDArray[np.float64]

ELASTIC_STATE_NAMES: Final = (
    "u1", "v1", "w1", "u3", "v3", "w3",
    "p1", "q1", "p3", "q3",
    "psi1", "th1", "phi1", "psi3", "th3", "phi3",
    "x", "y", "z", "x3", "y3", "z3",
)  # fmt: skip
"""The 22 state names of the elastic riser's model, in state-vector order."""

_AT: Final = {name: i for i, name in enumerate(ELASTIC_STATE_NAMES)}
_RIGID: Final = {name: i for i, name in enumerate(STATE_NAMES)}


@dataclass(frozen=True)
class ElasticRiser:
    """A tension-only spring–damper riser (docs/theory.md §5.4).

    Parameters
    ----------
    stiffness : float
        κ = EA/(½ρC0²A1), the axial stiffness as a force coefficient (the force that would
        double the riser's length); > 0.
    damping_ratio : float
        ζ of the axial mode of the two masses on the spring, >= 0 (0 by default).

    Examples
    --------
    A nylon-like riser on the paper's sample, whose weight is (r1g + r3g) CT0 = 1.5 in
    units of ½ρC0²A1: 5% strain at ten times the weight.

    >>> from parastab.reference import paper_sample
    >>> from parastab.reference.elastic import ElasticRiser
    >>> ElasticRiser.from_strain(paper_sample(), strain=0.05, load=10.0)
    ElasticRiser(stiffness=300.0, damping_ratio=0.0)
    """

    stiffness: float
    damping_ratio: float = 0.0

    def __post_init__(self) -> None:
        kappa = check_finite("stiffness", self.stiffness)
        zeta = check_finite("damping_ratio", self.damping_ratio)
        if not kappa > 0.0:
            raise ParameterError(f"stiffness = {kappa!r} is out of range; it must be > 0")
        if not zeta >= 0.0:
            raise ParameterError(f"damping_ratio = {zeta!r} is out of range; it must be >= 0")

    @classmethod
    def from_strain(cls, system: SystemLike, *, strain: float, load: float) -> ElasticRiser:
        """The riser that stretches by ``strain`` under ``load`` times the system's weight.

        The weight is (r1g + r3g) CT0 in the force unit ½ρC0²A1 (the gravity terms of §1.7),
        so κ = load (r1g + r3g) CT0 / strain; a nylon-like riser has about 5% at 10×.
        """
        eps = check_finite("strain", strain)
        n = check_finite("load", load)
        if not eps > 0.0:
            raise ParameterError(f"strain = {eps!r} is out of range; it must be > 0")
        if not n > 0.0:
            raise ParameterError(f"load = {n!r} is out of range; it must be > 0")
        m = _prepare(system)
        return cls(stiffness=n * (m.r1g + m.r3g) * m.ct0 / eps)


@dataclass(frozen=True)
class _Spring:
    """The riser's constants in the model's units."""

    length0: float  # ℓ0
    k: float  # K = κ/ℓ0, per unit extension
    c: float  # c, per unit extension rate


def _spring(m: _Model, riser: ElasticRiser) -> _Spring:
    length0 = m.r2 / (1.0 + m.f0 / riser.stiffness)
    k = riser.stiffness / length0
    mass1, mass3 = m.k1 * m.r1, m.k3 * m.r3 * m.ra
    reduced = mass1 * mass3 / (mass1 + mass3)
    return _Spring(length0=length0, k=k, c=2.0 * riser.damping_ratio * math.sqrt(k * reduced))


@dataclass(frozen=True)
class _Line:
    """The riser's line at a state: attachments, length, axis and rate of stretch."""

    b1: FloatArray
    b3: FloatArray
    length: float
    axis: FloatArray
    rate: float  # ℓ̇


def _line(m: _Model, y: FloatArray) -> _Line:
    b1 = _dcm(*(float(y[_AT[n]]) for n in ("psi1", "th1", "phi1")))
    b3 = _dcm(*(float(y[_AT[n]]) for n in ("psi3", "th3", "phi3")))
    x1 = np.array([y[_AT["x"]], y[_AT["y"]], y[_AT["z"]]], dtype=np.float64)
    x3 = np.array([y[_AT["x3"]], y[_AT["y3"]], y[_AT["z3"]]], dtype=np.float64)
    u1, v1, w1, u3, v3, w3 = (float(y[_AT[n]]) for n in ("u1", "v1", "w1", "u3", "v3", "w3"))
    p1, q1, p3, q3 = (float(y[_AT[n]]) for n in ("p1", "q1", "p3", "q3"))
    d = (x3 - m.r3 * b3[:, 2]) - (x1 + m.r1 * b1[:, 2])
    length = float(np.linalg.norm(d))
    if not length > 0.0:
        raise ParameterError("the riser's attachment points coincide: its axis is undefined")
    axis = d / length
    # The attachments' velocities (§1.8's h1, h3), in Earth axes.
    h1 = b1 @ np.array([u1 + m.r1 * q1, v1 - m.r1 * p1, w1])
    h3 = b3 @ np.array([u3 - m.r3 * q3, v3 + m.r3 * p3, w3])
    return _Line(b1=b1, b3=b3, length=length, axis=axis, rate=float(axis @ (h3 - h1)))


def _switch(spring: _Spring, line: _Line) -> float:
    """Positive exactly where the riser pulls: min(K(ℓ − ℓ0) + cℓ̇, K(ℓ − ℓ0))."""
    stretch = spring.k * (line.length - spring.length0)
    return min(stretch + spring.c * line.rate, stretch)


def _tension(spring: _Spring, line: _Line) -> float:
    if line.length <= spring.length0:
        return 0.0
    return max(0.0, spring.k * (line.length - spring.length0) + spring.c * line.rate)


def _derivative(
    m: _Model, y: FloatArray, t: float, wind: object, f: float, line: _Line
) -> FloatArray:
    """dy/dt* for the riser force ``f`` (the rows of §1.7, written with φ = f − f0 so that
    steady descent gives zero as in the rigid model)."""
    u1, v1, w1, u3, v3, w3 = (float(y[_AT[n]]) for n in ("u1", "v1", "w1", "u3", "v3", "w3"))
    p1, q1, p3, q3 = (float(y[_AT[n]]) for n in ("p1", "q1", "p3", "q3"))
    b1, b3 = line.b1, line.b3
    br, bs = b1.T @ line.axis, b3.T @ line.axis  # Eqs. 5, 7 with the line's axis
    rel1 = np.array([u1, v1, w1])
    rel3 = np.array([u3 + m.r4 * q3, v3 - m.r4 * p3, w3])
    if wind is not None:
        x1 = np.array([y[_AT["x"]], y[_AT["y"]], y[_AT["z"]]], dtype=np.float64)
        x3 = np.array([y[_AT["x3"]], y[_AT["y3"]], y[_AT["z3"]]], dtype=np.float64)
        rel1 = rel1 - b1.T @ np.asarray(wind(t, x1), dtype=np.float64)  # type: ignore[operator]
        cp3 = x3 + m.r4 * b3[:, 2]
        rel3 = rel3 - b3.T @ np.asarray(wind(t, cp3), dtype=np.float64)  # type: ignore[operator]
    fa1x, fa1y, fa1z = _air_load(m.aero1, m.ct1_0, *(float(c) for c in rel1))
    fa3x, fa3y, fa3z = _air_load(m.aero3, m.ct3_0, *(float(c) for c in rel3))
    mass1, inertia1 = m.k1 * m.r1, m.i1 * m.r1 * m.r1
    mass3, inertia3 = m.k3 * m.r3 * m.ra, m.i3 * m.r3**3 * m.ra
    g1, g3, f0 = m.r1g * m.ct0, m.r3g * m.ct0, m.f0
    phi = f - f0
    out = np.empty(len(ELASTIC_STATE_NAMES))
    out[_AT["u1"]] = (fa1x + g1 * b1[2, 0] + f0 * br[0] + phi * br[0]) / mass1 - q1 * w1
    out[_AT["v1"]] = (fa1y + g1 * b1[2, 1] + f0 * br[1] + phi * br[1]) / mass1 + p1 * w1
    out[_AT["w1"]] = (fa1z + g1 * (b1[2, 2] - 1.0) + f0 * (br[2] - 1.0) + phi * br[2]) / mass1 - (
        p1 * v1 - q1 * u1
    )
    out[_AT["p1"]] = -f * br[1] / inertia1
    out[_AT["q1"]] = f * br[0] / inertia1
    out[_AT["u3"]] = (m.ra * fa3x + g3 * b3[2, 0] - f0 * bs[0] - phi * bs[0]) / mass3 - q3 * w3
    out[_AT["v3"]] = (m.ra * fa3y + g3 * b3[2, 1] - f0 * bs[1] - phi * bs[1]) / mass3 + p3 * w3
    out[_AT["w3"]] = (
        m.ra * fa3z + g3 * (b3[2, 2] - 1.0) - f0 * (bs[2] - 1.0) + m.balance - phi * bs[2]
    ) / mass3 - (p3 * v3 - q3 * u3)
    out[_AT["p3"]] = (-m.r3 * f * bs[1] - m.r4 * m.ra * fa3y) / inertia3
    out[_AT["q3"]] = (m.r3 * f * bs[0] + m.r4 * m.ra * fa3x) / inertia3
    th1, phi1 = float(y[_AT["th1"]]), float(y[_AT["phi1"]])
    th3, phi3 = float(y[_AT["th3"]]), float(y[_AT["phi3"]])
    out[_AT["psi1"] : _AT["phi1"] + 1] = _euler_rates(p1, q1, th1, phi1)
    out[_AT["psi3"] : _AT["phi3"] + 1] = _euler_rates(p3, q3, th3, phi3)
    out[_AT["x"] : _AT["z"] + 1] = b1 @ np.array([u1, v1, w1])  # Eq. 1
    out[_AT["x3"] : _AT["z3"] + 1] = b3 @ np.array([u3, v3, w3])
    return out


def _elastic(y: ArrayLike) -> FloatArray:
    out = np.asarray(y, dtype=np.float64)
    n = len(ELASTIC_STATE_NAMES)
    if out.shape != (n,):
        raise ParameterError(f"y has shape {out.shape}; the elastic model has ({n},) states")
    if not np.isfinite(out).all():
        raise ParameterError("y has non-finite entries; every state must be finite")
    return out


def elastic_rhs(
    system: SystemLike,
    riser: ElasticRiser,
    y: ArrayLike,
    *,
    t: float = 0.0,
    wind: object = None,
) -> tuple[FloatArray, float]:
    """dy/dt* and the riser force f of the elastic riser's model at ``y``.

    Parameters
    ----------
    system : System or ReferenceSystem
    riser : ElasticRiser
    y : array_like, shape (22,)
        The state, in ``ELASTIC_STATE_NAMES`` order.
    t : float
        Time t*, for a wind that changes with time.
    wind : callable (t, r) -> (3,), optional
        The wind field in Earth axes (``parastab.reference.wind_field``).

    Returns
    -------
    (ndarray of shape (22,), float)
        The derivative and the force f (tension, zero while slack).
    """
    m = _prepare(system)
    y = _elastic(y)
    line = _line(m, y)
    f = _tension(_spring(m, riser), line)
    return _derivative(m, y, float(t), wind, f, line), f


def riser_length(system: SystemLike, y: ArrayLike) -> float:
    """The distance ℓ between the riser's attachment points at ``y``, units of L."""
    return _line(_prepare(system), _elastic(y)).length


def elastic_state(
    system: SystemLike, y: ArrayLike, riser: ElasticRiser, *, settled: bool = True
) -> FloatArray:
    """The elastic model's state for the rigid model's state ``y`` (24 states).

    The bodies keep their velocities, rates, attitudes and the parachute's position; the
    payload sits on the riser's line (the rigid riser's axis). With ``settled`` the riser is
    stretched to carry the rigid model's force at ``y`` (ℓ = ℓ0 + f/K; the rigid length r2
    otherwise), so the spring starts where the rigid riser's force is and no axial
    oscillation of that size is set off.
    """
    m = _prepare(system)
    rigid = np.asarray(y, dtype=np.float64)
    if rigid.shape != (len(STATE_NAMES),):
        raise ParameterError(
            f"y has shape {rigid.shape}; a rigid riser's state has ({len(STATE_NAMES)},)"
        )
    out = np.zeros(len(ELASTIC_STATE_NAMES))
    for name in ELASTIC_STATE_NAMES:
        if name in _RIGID:
            out[_AT[name]] = rigid[_RIGID[name]]
    angles = {j: tuple(float(rigid[_RIGID[n + j]]) for n in ("psi", "th", "phi")) for j in "123"}
    b1, b2, b3 = (_dcm(*angles[j]) for j in "123")
    length = m.r2
    if settled:
        spring = _spring(m, riser)
        f = _solve(m, rigid).f
        length = spring.length0 + max(f, 0.0) / spring.k
    x1 = rigid[[_RIGID["x"], _RIGID["y"], _RIGID["z"]]]
    x3 = x1 + m.r1 * b1[:, 2] + length * b2[:, 2] + m.r3 * b3[:, 2]
    out[[_AT["x3"], _AT["y3"], _AT["z3"]]] = x3
    return out


@dataclass
class ElasticResult:
    """What ``simulate_elastic`` returns.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Times t*: each accepted step's end, the switches included.
    y : ndarray, shape (22, n)
        States at ``t``, rows in ``ELASTIC_STATE_NAMES`` order.
    tension : ndarray, shape (n,)
        The riser force f at ``t`` (zero while slack).
    strain : ndarray, shape (n,)
        (ℓ − ℓ0)/ℓ0 at ``t``.
    slack : list of (float, float)
        The intervals in which the riser is slack (an interval still open at the end closes
        at the last time).
    snatches : list of (float, float)
        For each re-tensioning after a slack interval, the time and value of the largest
        tension until the riser next goes slack (or the end).
    nfev, njev, nlu : int
        Radau's right-hand-side evaluations, Jacobians and LU decompositions.
    """

    t: FloatArray
    y: FloatArray
    tension: FloatArray
    strain: FloatArray
    slack: list[tuple[float, float]]
    snatches: list[tuple[float, float]]
    nfev: int
    njev: int
    nlu: int


def simulate_elastic(
    system: SystemLike,
    riser: ElasticRiser,
    t_span: Sequence[float],
    y0: ArrayLike,
    *,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    wind: object = None,
    max_switches: int = 1000,
) -> ElasticResult:
    """Integrate the elastic riser's model with scipy's ``Radau``, from switch to switch.

    The force is not smooth where the riser goes slack or taut, so each run stops at that
    switch (the zero of ``min(K(ℓ − ℓ0) + cℓ̇, K(ℓ − ℓ0))``, positive exactly while it
    pulls) and restarts there: no step straddles it.

    Parameters
    ----------
    system, riser
        The system and its riser.
    t_span : (float, float)
        t*0 < t*f.
    y0 : array_like, shape (22,)
        The start (``elastic_state`` builds one from a rigid state).
    rtol, atol : float
        Radau's tolerances.
    wind : callable, optional
        As for ``elastic_rhs``.
    max_switches : int
        The most switches before it stops with an error.
    """
    m = _prepare(system)
    spring = _spring(m, riser)
    t0, tf = (check_finite(name, v) for name, v in zip(("t0", "tf"), t_span, strict=True))
    if not tf > t0:
        raise ParameterError(f"t_span = {tuple(t_span)!r}; it must have t0 < tf")
    y = _elastic(y0).copy()

    def fun(t: float, state: FloatArray) -> FloatArray:
        line = _line(m, state)
        return _derivative(m, state, t, wind, _tension(spring, line), line)

    def switch(t: float, state: FloatArray) -> float:
        return _switch(spring, _line(m, state))

    switch.terminal = True  # type: ignore[attr-defined]
    ts, ys = [np.array([t0])], [y[:, None]]
    counts = [0, 0, 0]
    t = t0
    for _ in range(max_switches):
        sol = solve_ivp(fun, (t, tf), y, method="Radau", rtol=rtol, atol=atol, events=switch)
        if sol.status < 0:
            raise RuntimeError(f"Radau failed at t* = {sol.t[-1]:.6g}: {sol.message}")
        counts = [counts[0] + sol.nfev, counts[1] + sol.njev, counts[2] + sol.nlu]
        ts.append(sol.t[1:])
        ys.append(sol.y[:, 1:])
        t, y = float(sol.t[-1]), sol.y[:, -1].copy()
        if sol.status == 0:
            break
        # A terminal event: step over the switch by a hair along the flow.
        nudge = 1e-9 * max(1.0, abs(t))
        y = y + nudge * fun(t, y)
        t = t + nudge
    else:
        raise RuntimeError(f"more than max_switches = {max_switches} slack/taut switches")
    t_all = np.concatenate(ts)
    y_all = np.concatenate(ys, axis=1)
    lines = [_line(m, y_all[:, i]) for i in range(t_all.size)]
    tension = np.array([_tension(spring, line) for line in lines])
    strain = np.array([(line.length - spring.length0) / spring.length0 for line in lines])
    pulls = np.array([_switch(spring, line) > 0.0 for line in lines])
    slack, snatches = _intervals(t_all, pulls, tension)
    return ElasticResult(
        t=t_all,
        y=y_all,
        tension=tension,
        strain=strain,
        slack=slack,
        snatches=snatches,
        nfev=counts[0],
        njev=counts[1],
        nlu=counts[2],
    )


def _intervals(
    t: FloatArray, pulls: NDArray[np.bool_], tension: FloatArray
) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """The slack intervals, and the peak tension of each taut interval that follows one."""
    slack: list[tuple[float, float]] = []
    snatches: list[tuple[float, float]] = []
    start: float | None = None
    for i in range(t.size):
        if not pulls[i] and start is None:
            start = float(t[i])
        elif pulls[i] and start is not None:
            slack.append((start, float(t[i])))
            start = None
            # The taut stretch from here to the next slack sample (or the end).
            end = i
            while end < t.size and pulls[end]:
                end += 1
            k = i + int(np.argmax(tension[i:end]))
            snatches.append((float(t[k]), float(tension[k])))
    if start is not None:
        slack.append((start, float(t[-1])))
    return slack, snatches
