"""The state layout, read from the core: every index in the package comes from here.

The core's model owns its layout (which states are what, where each block starts); this
module only gives it Python names. ``parastab.reference`` keeps its own, independent copy.
"""

from __future__ import annotations

from typing import Final

from . import _core

_LAYOUT = _core.LAYOUT

#: The state names, in order.
NAMES: Final[tuple[str, ...]] = tuple(_LAYOUT["names"])
#: The number of states.
N_STATES: Final[int] = len(NAMES)
#: The motion depends on the states before this index; the rest (the position) are outputs.
N_DYNAMIC: Final[int] = int(_LAYOUT["n_dynamic"])
#: Blocks of states: name → (start, length).
BLOCKS: Final[dict[str, tuple[int, int]]] = {
    name: (int(start), int(length)) for name, (start, length) in _LAYOUT["blocks"].items()
}
#: Indices of the states that are angles (radians).
ANGLES: Final[tuple[int, ...]] = tuple(int(i) for i in _LAYOUT["angles"])
#: Names of the angle states.
ANGLE_NAMES: Final[tuple[str, ...]] = tuple(NAMES[i] for i in ANGLES)
#: Indices of θ1, θ2, θ3: each body's pitch, which the divergence and guard events watch.
PITCH: Final[tuple[int, int, int]] = tuple(int(i) for i in _LAYOUT["pitch"])  # type: ignore[assignment]
#: Index of the payload pitch θ3.
PAYLOAD_PITCH: Final[int] = PITCH[2]
#: Indices of the position states (x, y, z of the parachute CG, in L, z down).
POSITION: Final[tuple[int, ...]] = tuple(
    range(BLOCKS["position"][0], BLOCKS["position"][0] + BLOCKS["position"][1])
)


#: The layout with first-order lags (docs/theory.md §5.2): these states, then each body's
#: lagged crossflow.
LAGGED_NAMES: Final[tuple[str, ...]] = tuple(_core.LAGGED_LAYOUT["names"])
#: Indices of the lag states (a1x, a1y, a3x, a3y).
LAG_STATES: Final[tuple[int, ...]] = tuple(range(N_STATES, len(LAGGED_NAMES)))
assert LAGGED_NAMES[:N_STATES] == NAMES, "the lag states come after Wolf's"


def index(name: str) -> int:
    """The index of the state called ``name``."""
    return NAMES.index(name)


#: Names of the body-rate states (p, q of the parachute, the riser and the payload), in
#: the order the core's batch summaries report them.
RATE_NAMES: Final[tuple[str, ...]] = tuple(
    NAMES[i]
    for block in ("rates1", "rates2", "rates3")
    for i in range(BLOCKS[block][0], BLOCKS[block][0] + BLOCKS[block][1])
)
