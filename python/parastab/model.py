"""The nonlinear two-body model: states, the right-hand side and the riser force.

Backed by the Rust core (``parastab-core``'s ``model``); ``parastab.reference.model`` is
its pure-Python twin.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from . import _layout as layout
from ._errors import ParameterError, _short, check_finite, check_real_array
from .system import System

if TYPE_CHECKING:
    from .wind import WindPart

__all__ = [
    "STATE_NAMES",
    "constraint_residual",
    "payload_position",
    "pitched_state",
    "reference_state",
    "released_state",
    "rhs",
    "riser_force",
    "winds_seen",
]

#: The states, in order, as the core's layout lists them (docs/theory.md §1.5): body
#: velocities u, v, w of the parachute (1) and payload (3); angular velocities p, q of
#: parachute, riser (2) and payload; Euler angles ψ, θ, φ of each; and the parachute CG
#: position x, y, z (z down), in units of L.
STATE_NAMES: tuple[str, ...] = layout.NAMES


def _state(y: ArrayLike, name: str = "y") -> NDArray[np.float64]:
    arr = check_real_array(
        name, y, contiguous=True, what=f"an array of {layout.N_STATES} real numbers"
    )
    if arr.shape != (len(STATE_NAMES),):
        raise ParameterError(
            f"{name} has shape {arr.shape}; it must have shape ({layout.N_STATES},), "
            "ordered as STATE_NAMES"
        )
    return arr


def _finite_state(y: ArrayLike, name: str = "y") -> NDArray[np.float64]:
    """:func:`_state`, every value finite."""
    arr = _state(y, name)
    if not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"{name} = {_short(arr.tolist())} is not finite; every state must be a finite real"
        )
    return arr


def _run_state(
    system: System,
    core: _core.CoreSystem,
    y: ArrayLike,
    name: str = "y0",
    t: float = 0.0,
    *,
    finite: bool = False,
) -> NDArray[np.float64]:
    """``y`` as a state of ``system``'s model: ``system.state_names``, or, for a system
    with first-order lags, Wolf's states (``STATE_NAMES``) with each lag settled on its
    crossflow at time ``t`` in ``core``'s air (docs/theory.md §5.2). ``finite`` checks
    every value (a lag's settling always does)."""
    names = system.state_names
    if len(names) == layout.N_STATES:
        return _finite_state(y, name) if finite else _state(y, name)
    arr = check_real_array(
        name, y, contiguous=True, what=f"an array of {layout.N_STATES} or {len(names)} reals"
    )
    if arr.shape == (layout.N_STATES,):
        return np.asarray(_core.settled_lags(core, _finite_state(arr, name), t))
    if arr.shape != (len(names),):
        raise ParameterError(
            f"{name} has shape {arr.shape}; it must have shape ({len(names)},), ordered as "
            f"the system's state_names, or ({layout.N_STATES},) (STATE_NAMES, each lag "
            "settled)"
        )
    if finite and not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"{name} = {_short(arr.tolist())} is not finite; every state must be a finite real"
        )
    return arr


def _wolfs_state(system: System, y: ArrayLike, name: str = "y") -> NDArray[np.float64]:
    """Wolf's states (``STATE_NAMES``) of ``y``: a state of ``system``'s model
    (``system.state_names``) or Wolf's states alone."""
    n = len(system.state_names)
    if n != layout.N_STATES:
        arr = check_real_array(name, y, contiguous=True, what=f"an array of {n} real numbers")
        if arr.shape == (n,):
            return np.ascontiguousarray(arr[: layout.N_STATES])
    return _state(y, name)


def _system(system: object) -> System:
    if not isinstance(system, System):
        raise ParameterError(f"system must be a parastab.System, got {type(system).__name__}")
    return system


def _core_for(system: System, wind: WindPart | None) -> _core.CoreSystem:
    """``system``'s core in the air of ``wind`` (a ``parastab.wind`` part or None).

    Units (docs/theory.md §5.1.1): for a system built by ``System.from_physical`` the
    part's numbers are SI (m/s, m, s), converted once with ``Scales.of(system)``; for any
    other system they are taken as already dimensionless (speeds over C0, lengths over L,
    times in t*). Turbulence parts raise a ParameterError: runs do not take them yet.
    """
    from .wind import _core_spec

    spec = _core_spec(wind, system)
    core = system._core
    return core if spec is None else core.with_wind(spec)


def _time(t: object) -> float:
    return check_finite("t", t)


def reference_state(system: System) -> NDArray[np.float64]:
    """Steady vertical descent (Eq. 26): w1 = w3 = 1 and every other state 0."""
    _system(system)
    y = np.zeros(len(STATE_NAMES))
    y[STATE_NAMES.index("w1")] = y[STATE_NAMES.index("w3")] = 1.0
    return y


def pitched_state(system: System, degrees: float) -> NDArray[np.float64]:
    """The whole system pitched by ``degrees`` with its velocity still vertical.

    Every body has θ = θ0, u = −sin θ0 and w = cos θ0 (docs/theory.md §2.7 item 6): the initial
    condition of Eq. 35 and Fig. 9. It satisfies the riser constraint exactly.
    """
    theta = math.radians(check_finite("degrees", degrees))
    if not abs(theta) < math.pi / 2:
        raise ParameterError(f"degrees = {degrees!r} is out of range; it must be in (-90, 90)")
    y = reference_state(system)
    for body in ("1", "3"):
        y[STATE_NAMES.index("u" + body)] = -math.sin(theta)
        y[STATE_NAMES.index("w" + body)] = math.cos(theta)
    for body in ("1", "2", "3"):
        y[STATE_NAMES.index("th" + body)] = theta
    return y


def released_state(
    system: System,
    altitude: float,
    *,
    pitch_deg: float = 0.0,
    wind: WindPart | None = None,
) -> NDArray[np.float64]:
    """:func:`pitched_state` released at ``altitude``: its payload CG there (metres for a
    ``System.from_physical``, units of L otherwise; altitude h = −z, the ground at 0), and
    carried by the wind at its parachute CG there.

    The wind's velocity W(0, r1) is added to both bodies' velocities over the ground
    (through each body's axes): a rigid translation, so the riser constraint still holds
    exactly, and in a uniform wind the motion relative to the air is the calm one. Land it
    with ``events=[parastab.events.ground()]`` (docs/theory.md §5.1.9).

    Examples
    --------
    >>> import parastab as ps
    >>> s = ps.paper_sample("cubic")
    >>> y0 = ps.released_state(s, 40.0, pitch_deg=5.0)
    >>> round(float(-ps.payload_position(s, y0)[2]), 12)
    40.0
    >>> res = ps.simulate(s, (0.0, 100.0), y0, events=[ps.events.ground()])
    >>> round(float(res.t_events[0][0]))  # 40 L at the descent speed C0
    40
    """
    from .linearization import _moved_by_wind
    from .wind import _scales

    system = _system(system)
    height = check_finite("altitude", altitude)
    if not height > 0.0:
        raise ParameterError(f"altitude = {altitude!r} is out of range; it must be > 0")
    y = pitched_state(system, pitch_deg)
    scales = _scales(system)
    y[layout.POSITION[2]] -= height / scales.length + payload_position(system, y)[2]
    if wind is None:
        return y
    w = wind.nondimensional(scales).velocity(0.0, y[list(layout.POSITION)])
    return _moved_by_wind(y, {"1": w, "3": w})


def rhs(
    system: System, y: ArrayLike, *, t: float = 0.0, wind: WindPart | None = None
) -> NDArray[np.float64]:
    """dy/dt* at time ``t`` and state ``y`` (one value per state, ordered as STATE_NAMES),
    docs/theory.md §1.7. For a system with first-order lags ``y`` and dy/dt* are ordered as
    ``system.state_names`` (§5.2); Wolf's states alone (``STATE_NAMES``) are taken with each
    lag settled on its crossflow.

    ``wind`` is a ``parastab.wind`` part (or a sum of parts) or None for still air
    (docs/theory.md §5.1). The states stay velocities over the ground; each body's
    aerodynamic load uses its velocity relative to the air at its own centre of pressure
    (the parachute's CG, the payload's r4 along z3 from its CG), where the field is
    evaluated. For a ``System.from_physical`` the part's numbers are SI and converted once
    (``ps.wind.Scales.of``); for a dimensionless system they are taken as dimensionless.
    ``t`` (t*) matters for a gust triggered by time.

    Raises ParameterError naming ``y`` where the derivative is not finite (a state so
    far out, 1e300 say, that the model overflows double precision).

    >>> import parastab as ps
    >>> s = ps.paper_sample()
    >>> y = ps.reference_state(s)
    >>> calm = ps.rhs(s, y)
    >>> windy = ps.rhs(s, y, wind=ps.wind.Uniform(0.1, direction=270.0))  # from the west
    >>> v1 = ps.STATE_NAMES.index("v1")
    >>> bool(calm[v1] == 0.0 < windy[v1])  # it pushes the parachute east
    True
    """
    dy, _ = _finite_model(system, y, t, wind)
    return dy


def riser_force(
    system: System, y: ArrayLike, *, t: float = 0.0, wind: WindPart | None = None
) -> float:
    """The riser force f = F2/(½ ρ C0² A1) at state ``y``; negative means the riser pushes.

    ``t`` and ``wind`` as in :func:`rhs`."""
    _, f = _finite_model(system, y, t, wind)
    return f


def _finite_model(
    system: object, y: ArrayLike, t: object = 0.0, wind: WindPart | None = None
) -> tuple[NDArray[np.float64], float]:
    """The core's (dy, f) at ``y``, or ParameterError naming y where either is not finite."""
    chosen = _system(system)
    core = _core_for(chosen, wind)
    time = _time(t)
    state = _run_state(chosen, core, y, "y", time)
    dy, f = _core.rhs(core, state, time)
    if not (np.all(np.isfinite(dy)) and math.isfinite(f)):
        names = chosen.state_names
        bad = [names[i] + "'" for i in np.flatnonzero(~np.isfinite(dy))[:3]]
        if not math.isfinite(f):
            bad.append("f")
        raise ParameterError(
            f"y = {_short(state.tolist())} is out of range: the model is not finite there "
            f"({', '.join(bad)}); the state (or the system) is too large or too small for "
            "double precision"
        )
    return dy, f


def payload_position(system: System, y: ArrayLike) -> NDArray[np.float64]:
    """The payload CG's position (north, east, down) at state ``y``, Earth axes, units
    of L: the parachute CG's (the states x, y, z) plus r1, r2, r3 along the bodies' axes.

    >>> import parastab as ps
    >>> s = ps.paper_sample("cubic")
    >>> r = ps.payload_position(s, ps.pitched_state(s, 0.0))
    >>> [round(float(v), 6) for v in r]  # r1 + r2 + r3 straight below
    [0.0, 0.0, 1.0]
    """
    chosen = _system(system)
    return _core.payload_position(chosen._core, _wolfs_state(chosen, y))


def winds_seen(
    system: System, t: ArrayLike, y: ArrayLike, wind: WindPart | None
) -> dict[str, NDArray[np.float64]]:
    """The wind each body met along a run: W(t, r) (Earth axes: north, east, down) where
    the core takes it, the parachute at its CG and the payload at its centre of
    pressure (docs/theory.md §5.1).

    Parameters
    ----------
    system : System
    t : array_like, shape (m,)
        The times, t*.
    y : array_like, shape (len(STATE_NAMES), m)
        The states at ``t``, as :func:`parastab.simulate` returns them.
    wind : parastab.wind part or None
        The run's wind, as :func:`parastab.simulate` took it.

    Returns
    -------
    dict
        ``"parachute"`` and ``"payload"``, each of shape (m, 3): m/s for a
        ``System.from_physical``, fractions of C0 otherwise. Zero in still air.

    Examples
    --------
    >>> import numpy as np
    >>> import parastab as ps
    >>> s = ps.paper_sample("cubic")
    >>> gust = ps.wind.CosineGust(0.1, 0.0, onset=1.0, rise=2.0, hold=0.0, fall=2.0)
    >>> res = ps.simulate(s, (0.0, 6.0), ps.pitched_state(s, 0.0), wind=gust)
    >>> seen = ps.winds_seen(s, res.t, res.y, gust)
    >>> round(float(np.abs(seen["payload"][:, 0]).max()), 3)  # the gust's peak, from north
    0.1
    """
    from .linearization import _winds_at
    from .wind import _scales

    system = _system(system)
    times = check_real_array("t", t)
    states = check_real_array("y", y)
    if times.ndim != 1 or states.shape != (len(STATE_NAMES), times.size):
        raise ParameterError(
            f"t has shape {times.shape} and y {states.shape}; they must be (m,) and "
            f"({len(STATE_NAMES)}, m)"
        )
    core = _core_for(system, wind)
    out = {"parachute": np.zeros((times.size, 3)), "payload": np.zeros((times.size, 3))}
    speed = _scales(system).speed if wind is not None else 1.0
    for i, ti in enumerate(times.tolist()):
        winds = _winds_at(core, system, states[:, i], ti)
        if winds is None:
            break
        out["parachute"][i] = winds["1"] * speed
        out["payload"][i] = winds["3"] * speed
    return out


def constraint_residual(system: System, y: ArrayLike) -> NDArray[np.float64]:
    """The velocity-form riser constraint's residual (Eq. 8) at ``y``, in Earth axes."""
    chosen = _system(system)
    return _core.constraint_residual(chosen._core, _wolfs_state(chosen, y))
