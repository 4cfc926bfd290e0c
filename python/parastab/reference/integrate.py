"""Time integration of the nonlinear model, in pure Python (docs/theory.md §1, §4).

The oracle for ``parastab-core``'s ``integrate`` module: the 24-state right-hand side of
``parastab.reference.model`` handed to ``scipy.integrate.solve_ivp``. The result carries
solve_ivp's fields plus the riser force and the velocity-constraint residual at each output
time, the two quantities docs/theory.md §4.4–4.5 monitors (slack riser, constraint drift).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._errors import ParameterError, check_finite
from .model import (
    N_STATES,
    STATE_NAMES,
    SystemLike,
    _constraint_residual,
    _prepare,
    _rhs,
    _solve,
    direction_cosines,
    wind_field,
)

__all__ = [
    "EULER_GUARD_DEG",
    "METHODS",
    "AngleEvent",
    "GroundEvent",
    "SimulationResult",
    "angle_event",
    "simulate",
]

FloatArray = NDArray[np.float64]
EventFunction = Callable[[float, FloatArray], float]
Method = Literal["RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA"]

METHODS: Final = ("RK45", "RK23", "DOP853", "Radau", "BDF", "LSODA")
"""The integrators of ``scipy.integrate.solve_ivp`` that ``simulate`` accepts."""

# solve_ivp silently raises rtol below this (with a warning); refuse instead.
_RTOL_MIN: Final = 100.0 * np.finfo(np.float64).eps

_ANGLE_STATES: Final = tuple(range(STATE_NAMES.index("psi1"), STATE_NAMES.index("phi3") + 1))
_PITCH_STATES: Final = tuple(STATE_NAMES.index(n) for n in ("th1", "th2", "th3"))

EULER_GUARD_DEG: Final = 89.0
"""``simulate`` stops, with status 1, when a pitch angle θj reaches ±this (docs/theory.md §4.3),
as the Rust core does by default."""

_EULER_GUARD_COS: Final = math.cos(math.radians(EULER_GUARD_DEG))


class _EulerGuard:
    """min_j cos θj − cos(EULER_GUARD_DEG): falls through 0 just before the singularity of Eq. 3.

    Signed, not |cos θj|, so that a step that jumps across 90° still changes its sign.
    """

    terminal = True
    direction = -1.0

    def __call__(self, t: float, y: FloatArray) -> float:
        return min(math.cos(float(y[i])) for i in _PITCH_STATES) - _EULER_GUARD_COS


_euler_guard: Final = _EulerGuard()


@dataclass(frozen=True)
class SimulationResult:
    """What ``simulate`` returns: solve_ivp's fields, plus riser force and residual.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times t*.
    y : ndarray, shape (24, n)
        States at ``t``, rows in ``STATE_NAMES`` order.
    sol : OdeSolution or None
        The continuous solution when ``dense_output=True``.
    t_events, y_events : list of ndarray or None
        Event times and states, one entry per event function (None without events).
    nfev, njev, nlu : int
        Right-hand-side evaluations, Jacobian evaluations, LU decompositions.
    status : int
        0 reached the end, 1 a terminal event or a pitch angle at ±``EULER_GUARD_DEG``
        (the Euler singularity, docs/theory.md §4.3), −1 the integrator failed.
    message : str
        solve_ivp's explanation of ``status``.
    success : bool
        ``status >= 0``.
    riser_force : ndarray, shape (n,)
        Dimensionless riser tension f at ``t``; f < 0 means the riser would be slack.
    constraint_residual : ndarray, shape (n,)
        max-abs of the velocity-constraint residual (Eq. 8) at ``t``.
    """

    t: FloatArray
    y: FloatArray
    sol: Any
    t_events: list[FloatArray] | None
    y_events: list[FloatArray] | None
    nfev: int
    njev: int
    nlu: int
    status: int
    message: str
    success: bool
    riser_force: FloatArray
    constraint_residual: FloatArray


class AngleEvent:
    """An event function |y[state]| − limit for ``simulate`` (solve_ivp's protocol).

    Build it with ``angle_event``.

    Attributes
    ----------
    index : int
        Position of the angle in the state vector.
    limit : float
        The limit, radians.
    terminal : bool or int
        Whether (or after how many occurrences) the event stops the integration.
    direction : float
        +1 fires when |angle| grows through the limit, −1 when it falls back, 0 both ways.
    """

    def __init__(self, index: int, limit: float, terminal: bool | int, direction: float) -> None:
        self.index = index
        self.limit = limit
        self.terminal = terminal
        self.direction = direction

    def __call__(self, t: float, y: FloatArray) -> float:
        """|y[index]| − limit; solve_ivp locates its zeros."""
        return abs(float(y[self.index])) - self.limit

    def __repr__(self) -> str:
        return (
            f"AngleEvent({STATE_NAMES[self.index]!r}, {math.degrees(self.limit)!r} deg, "
            f"terminal={self.terminal!r}, direction={self.direction!r})"
        )


class GroundEvent:
    """The payload CG reaches the plane z = ``ground_z`` (units of L; 0 is the ground
    h = 0 of the wind profiles): z of the parachute CG + r1 ẑ1 + r2 ẑ2 + r3 ẑ3 − ground_z,
    rising through 0, terminal (solve_ivp's protocol)."""

    terminal = True
    direction = 1.0

    def __init__(self, system: Any, ground_z: float = 0.0) -> None:
        d = system.dimensionless
        self.lengths = (float(d["r1"]), float(d["r2"]), float(d["r3"]))
        self.ground_z = check_finite("ground_z", ground_z)

    def payload_position(self, y: FloatArray) -> FloatArray:
        """The payload CG's (x, y, z) at state ``y``."""
        r: FloatArray = np.array([float(y[STATE_NAMES.index(n)]) for n in "xyz"])
        for body, length in zip("123", self.lengths, strict=True):
            angles = (float(y[STATE_NAMES.index(a + body)]) for a in ("psi", "th", "phi"))
            r = r + length * direction_cosines(*angles)[:, 2]
        return r

    def payload_z(self, y: FloatArray) -> float:
        """The payload CG's z at state ``y``."""
        return float(self.payload_position(y)[2])

    def __call__(self, t: float, y: FloatArray) -> float:
        return self.payload_z(y) - self.ground_z


def angle_event(
    state: str | int,
    limit_deg: float,
    terminal: bool | int = True,
    *,
    direction: float = 1.0,
) -> AngleEvent:
    """An event that fires when the magnitude of an Euler angle crosses a limit.

    For instance ``angle_event("th3", 85.0)`` stops a divergent run (docs/theory.md §2.7
    item 6) before the Euler singularity at 90° (docs/theory.md §4.3).

    Parameters
    ----------
    state : str or int
        An angle state: its name (``"psi1"`` … ``"phi3"``) or its index (12–20).
    limit_deg : float
        The limit in degrees, 0 < limit_deg < 180.
    terminal : bool or int, default True
        Whether the event stops the integration (an int: after that many occurrences).
    direction : float, default 1.0
        +1 fires when |angle| grows through the limit, −1 when it falls back, 0 both ways.

    Returns
    -------
    AngleEvent
        A callable ``(t, y) -> float`` with ``terminal`` and ``direction`` attributes.

    Raises
    ------
    ParameterError
        If ``state`` is not an angle state or ``limit_deg`` is out of range.
    """
    if isinstance(state, str):
        if state not in STATE_NAMES:
            raise ParameterError(
                f"state = {state!r} is not a state name; expected one of {STATE_NAMES}"
            )
        index = STATE_NAMES.index(state)
    elif isinstance(state, (int, np.integer)) and not isinstance(state, bool):
        index = int(state)
    else:
        raise ParameterError(f"state = {state!r} must be a state name or an index")
    if index not in _ANGLE_STATES:
        names = ", ".join(STATE_NAMES[i] for i in _ANGLE_STATES)
        raise ParameterError(f"state = {state!r} is not an angle; expected one of {names}")
    limit = check_finite("limit_deg", limit_deg)
    if not 0.0 < limit < 180.0:
        raise ParameterError(f"limit_deg = {limit!r} is out of range; it must be in (0, 180)")
    if not isinstance(terminal, (bool, int)) or (not isinstance(terminal, bool) and terminal < 1):
        raise ParameterError(f"terminal = {terminal!r} must be a bool or a positive int")
    d = check_finite("direction", direction)
    return AngleEvent(index, math.radians(limit), terminal, d)


def _check_inputs(
    t_span: Sequence[float],
    y0: ArrayLike,
    rtol: float,
    atol: float | ArrayLike,
    t_eval: ArrayLike | None,
    events: EventFunction | Sequence[EventFunction],
    max_step: float,
    method: str,
) -> tuple[tuple[float, float], FloatArray, float, Any, FloatArray | None, list[Any], float]:
    try:
        span = tuple(t_span)
    except TypeError:
        raise ParameterError(f"t_span = {t_span!r} must be a pair (t0, t1)") from None
    if len(span) != 2:
        raise ParameterError(f"t_span = {t_span!r} must be a pair (t0, t1)")
    t0, t1 = check_finite("t_span[0]", span[0]), check_finite("t_span[1]", span[1])
    if not t1 > t0:
        raise ParameterError(f"t_span = ({t0!r}, {t1!r}) is out of range; it needs t0 < t1")

    try:
        y = np.array(y0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"y0 must be an array of {N_STATES} real numbers") from None
    if y.shape != (N_STATES,):
        raise ParameterError(f"y0 has shape {y.shape}; expected ({N_STATES},)")
    if not np.all(np.isfinite(y)):
        bad = [STATE_NAMES[i] for i in np.flatnonzero(~np.isfinite(y))]
        raise ParameterError(f"y0 is not finite in {', '.join(bad)}")

    r = check_finite("rtol", rtol)
    if not r >= _RTOL_MIN:
        raise ParameterError(f"rtol = {r!r} is out of range; it must be >= {_RTOL_MIN:.3g}")
    try:
        a = np.array(atol, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(
            f"atol = {atol!r} must be a real number or {N_STATES} of them"
        ) from None
    if a.shape not in ((), (N_STATES,)):
        raise ParameterError(f"atol has shape {a.shape}; expected () or ({N_STATES},)")
    if not (np.all(np.isfinite(a)) and np.all(a >= 0.0)):
        raise ParameterError(f"atol = {atol!r} is out of range; it must be finite and >= 0")
    atol_value: Any = float(a) if a.shape == () else a

    te: FloatArray | None = None
    if t_eval is not None:
        try:
            te = np.array(t_eval, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError("t_eval must be a 1-D array of times") from None
        if te.ndim != 1:
            raise ParameterError(f"t_eval has shape {te.shape}; expected a 1-D array of times")
        if not np.all(np.isfinite(te)):
            raise ParameterError("t_eval is not finite")
        if te.size and (te[0] < t0 or te[-1] > t1):
            raise ParameterError(
                f"t_eval spans [{te[0]!r}, {te[-1]!r}]; it must lie within t_span = "
                f"({t0!r}, {t1!r})"
            )
        if np.any(np.diff(te) <= 0.0):
            raise ParameterError("t_eval is out of order; its times must increase strictly")

    try:
        ms = float(max_step)
    except (TypeError, ValueError):
        ms = math.nan
    if not ms > 0.0:  # inf is allowed, NaN is not
        raise ParameterError(f"max_step = {max_step!r} is out of range; it must be > 0")

    if method not in METHODS:
        raise ParameterError(f"method = {method!r} is not an integrator; expected one of {METHODS}")

    event_list: list[Any] = [events] if callable(events) else list(events)
    for i, ev in enumerate(event_list):
        if not callable(ev):
            raise ParameterError(f"events[{i}] = {ev!r} is not callable")
    return (t0, t1), y, r, atol_value, te, event_list, ms


def simulate(
    system: SystemLike,
    t_span: Sequence[float],
    y0: ArrayLike,
    *,
    rtol: float = 1e-6,
    atol: float | ArrayLike = 1e-9,
    t_eval: ArrayLike | None = None,
    dense_output: bool = False,
    events: EventFunction | Sequence[EventFunction] = (),
    max_step: float = math.inf,
    method: str = "RK45",
    wind: object = None,
) -> SimulationResult:
    """Integrate the 24-state nonlinear model with ``scipy.integrate.solve_ivp``.

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    t_span : (float, float)
        Start and end times t*, t0 < t1.
    y0 : array_like, shape (24,)
        Initial state, in ``STATE_NAMES`` order, finite.
    rtol : float, default 1e-6
        Relative tolerance, at least 100 machine epsilons.
    atol : float or array_like of shape (24,), default 1e-9
        Absolute tolerance, >= 0.
    t_eval : array_like, optional
        Output times, strictly increasing, within ``t_span``; default: the integrator's steps.
    dense_output : bool, default False
        Whether to return the continuous solution in ``sol``.
    events : callable or sequence of callables, default ()
        solve_ivp event functions ``(t, y) -> float``, e.g. from ``angle_event``.
    max_step : float, default inf
        Largest step, > 0.
    method : str, default "RK45"
        One of ``METHODS``.
    wind : parastab.wind part, optional
        The air, as :func:`parastab.reference.model.rhs` takes it. None: still air.

    Returns
    -------
    SimulationResult
        solve_ivp's fields plus ``riser_force`` and ``constraint_residual`` at ``t``.

    Raises
    ------
    ParameterError
        If an input is out of range; the message names it.
    """
    span, y_init, r, a, te, event_list, ms = _check_inputs(
        t_span, y0, rtol, atol, t_eval, events, max_step, method
    )
    model = _prepare(system)
    air = wind_field(system, wind)

    def fun(t: float, y: FloatArray) -> FloatArray:
        return _rhs(model, y, t, air)

    res = solve_ivp(
        fun,
        span,
        y_init,
        method=cast(Method, method),
        t_eval=te,
        dense_output=dense_output,
        events=[*event_list, _euler_guard],
        rtol=r,
        atol=a,
        max_step=ms,
    )
    # Hand back the user's events only; report the guard as a failure with its reason.
    all_t_events: list[FloatArray] = list(res.t_events or [])
    all_y_events: list[FloatArray] = list(res.y_events or [])
    t_events = all_t_events[:-1] if event_list else None
    y_events = all_y_events[:-1] if event_list else None
    status, message, success = int(res.status), str(res.message), bool(res.success)
    if status == 1 and all_t_events[-1].size:
        message = (
            f"a pitch angle reached ±{EULER_GUARD_DEG}° at t* = {float(all_t_events[-1][0])!r}; "
            "the Euler-angle states are singular at 90° (docs/theory.md §4.3)"
        )
    t = np.asarray(res.t, dtype=np.float64)
    y = np.asarray(res.y, dtype=np.float64).reshape(N_STATES, t.size)
    force = np.array([_solve(model, y[:, k], float(t[k]), air).f for k in range(t.size)])
    residual = np.array(
        [np.max(np.abs(_constraint_residual(model, y[:, k]))) for k in range(t.size)]
    )
    return SimulationResult(
        t=t,
        y=y,
        sol=res.sol,
        t_events=t_events,
        y_events=y_events,
        nfev=int(res.nfev),
        njev=int(res.njev),
        nlu=int(res.nlu),
        status=status,
        message=message,
        success=success,
        riser_force=force,
        constraint_residual=residual,
    )
