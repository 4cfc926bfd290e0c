"""The critical disturbance by plain bisection on ``solve_ivp`` runs (the reference for
:func:`parastab.critical_disturbance`).

Slow and simple: one run per halving, each stopped by a terminal event when the payload's
pitch reaches the divergence angle or any body's the 89° Euler guard. The states of each
kind of disturbance are built here from the definitions (docs/theory.md §2.7 item 6, and
:mod:`parastab.critical`), not taken from the package.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from .integrate import angle_event, simulate
from .model import STATE_NAMES, SystemLike, _prepare

__all__ = ["critical_disturbance", "disturbed_state", "diverges"]

_EULER_GUARD_DEG = 89.0


def disturbed_state(system: SystemLike, kind: str, amount: float) -> NDArray[np.float64]:
    """The initial state of a disturbance: ``"pitch"`` (every body pitched by ``amount``
    degrees, velocity vertical), ``"payload_pitch"`` (the payload alone) or ``"rate"``
    (rigid rotation about the parachute's CG at ``amount`` degrees per t*)."""
    m = _prepare(system)
    y = np.zeros(len(STATE_NAMES))
    at = {name: i for i, name in enumerate(STATE_NAMES)}
    if kind in ("pitch", "payload_pitch"):
        theta = math.radians(amount)
        bodies = ("1", "3") if kind == "pitch" else ("3",)
        y[at["w1"]] = 1.0
        for b in bodies:
            y[at["u" + b]], y[at["w" + b]] = -math.sin(theta), math.cos(theta)
        for b in ("1", "2", "3") if kind == "pitch" else ("3",):
            y[at["th" + b]] = theta
        return y
    if kind == "rate":
        q = math.radians(amount)
        # The payload's hinge moves with the riser's end: u3 − r3 q = (r1 + r2) q.
        y[at["q1"]] = y[at["q2"]] = y[at["q3"]] = q
        y[at["u3"]] = (m.r1 + m.r2 + m.r3) * q
        y[at["w1"]] = y[at["w3"]] = 1.0
        return y
    raise ParameterError(f"kind must be 'pitch', 'payload_pitch' or 'rate', got {kind!r}")


def diverges(
    system: SystemLike,
    kind: str,
    amount: float,
    *,
    t_span: tuple[float, float],
    rtol: float,
    divergence_deg: float = 60.0,
) -> bool:
    """Whether the response to the disturbance reaches ``divergence_deg`` in |θ3|, or the
    Euler guard in any |θj|, within ``t_span``."""
    events = [angle_event("th3", divergence_deg)] + [
        angle_event(f"th{b}", _EULER_GUARD_DEG) for b in ("1", "2", "3")
    ]
    run = simulate(
        system,
        t_span,
        disturbed_state(system, kind, amount),
        rtol=rtol,
        atol=rtol * 1e-3,
        events=events,
    )
    return any(len(t) > 0 for t in run.t_events or ())


def critical_disturbance(
    system: SystemLike,
    kind: str = "pitch",
    *,
    bracket: tuple[float, float],
    t_span: tuple[float, float] = (0.0, 800.0),
    tol: float = 1e-3,
    rtol: float = 1e-6,
    divergence_deg: float = 60.0,
) -> tuple[float, float]:
    """(last bounded, first divergent) within ``tol``, by bisection of ``bracket``, whose
    lower end must stay bounded and upper end diverge."""
    lo, hi = bracket

    def test(x: float) -> bool:
        return diverges(system, kind, x, t_span=t_span, rtol=rtol, divergence_deg=divergence_deg)

    if test(lo) or not test(hi):
        raise ParameterError(
            f"bracket {bracket!r} must have a bounded lower end and a divergent upper end"
        )
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if test(mid):
            hi = mid
        else:
            lo = mid
    return lo, hi
