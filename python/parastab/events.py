"""Built-in events for :func:`parastab.simulate`, located on the dense output in Rust.

Each constructor returns an :class:`Event`; pass a sequence of them as ``events=``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from . import _layout as layout
from ._errors import ParameterError, check_bool, check_finite, check_positive
from .model import STATE_NAMES

__all__ = ["Event", "angle", "divergence", "ground", "riser_slack"]

_STATES = STATE_NAMES


@dataclass(frozen=True)
class Event:
    """An event to locate. Build one with the functions of this module.

    Attributes
    ----------
    kind : {"angle", "divergence", "riser_slack", "ground"}
    value : float
        The threshold: radians for angles, units of L for the ground.
    state : int
        The state index watched by an "angle" event, else -1.
    terminal : bool
        Whether the first crossing stops the run.
    direction : {-1, 0, 1}
        Which crossings count: falling, either, rising (solve_ivp's convention).
    """

    kind: str
    value: float
    state: int
    terminal: bool
    direction: int

    def as_core(self) -> dict[str, Any]:
        """The fields the Rust core reads, by name."""
        return {
            "kind": self.kind,
            "value": self.value,
            "state": self.state,
            "terminal": self.terminal,
            "direction": self.direction,
        }


def _degrees(name: str, degrees: float, upper: float) -> float:
    d = check_positive(name, degrees)
    if not d < upper:
        raise ParameterError(f"{name} = {degrees!r} is out of range; it must be in (0, {upper:g})")
    return math.radians(d)


def divergence(degrees: float = 60.0, *, terminal: bool = True) -> Event:
    """Any body's |θj|, or the payload's total angle from the vertical, reaches ``degrees``."""
    return Event(
        "divergence", _degrees("degrees", degrees, 90.0), -1, check_bool("terminal", terminal), 1
    )


def angle(state: str, degrees: float, *, terminal: bool = True) -> Event:
    """|y[state]| reaches ``degrees``; ``state`` is an angle's name, e.g. "th3" or "phi1"."""
    if not isinstance(state, str) or state not in layout.ANGLE_NAMES:
        raise ParameterError(
            f"state = {state!r} is out of range; it must be one of {layout.ANGLE_NAMES}"
        )
    limit = _degrees("degrees", degrees, 360.0)
    return Event("angle", limit, _STATES.index(state), check_bool("terminal", terminal), 1)


def riser_slack(*, terminal: bool = False) -> Event:
    """The riser force falls through zero: the rigid riser would be pushing.

    See docs/theory.md §4.4.
    """
    return Event("riser_slack", 0.0, -1, check_bool("terminal", terminal), -1)


def ground(altitude: float = 0.0, *, terminal: bool = True) -> Event:
    """The payload CG reaches the ground, the plane z = ``altitude`` (units of L, ≥ 0):
    ``altitude`` below the origin, where :func:`parastab.pitched_state` starts a run; the
    default 0 is the ground h = −z = 0 of the wind profiles, for a run started at z = −h0
    (as a release at altitude h0)."""
    altitude = check_finite("altitude", altitude)
    if not altitude >= 0.0:
        raise ParameterError(f"altitude = {altitude!r} is out of range; it must be >= 0")
    return Event("ground", altitude, -1, check_bool("terminal", terminal), 1)
