"""Time integration of the nonlinear model, in pure Python (docs/theory.md §1, §4, §5.2).

The oracle for ``parastab-core``'s ``integrate`` module: the 24-state right-hand side of
``parastab.reference.model`` handed to ``scipy.integrate.solve_ivp``. The result carries
solve_ivp's fields plus the riser force and the velocity-constraint residual at each output
time, the two quantities docs/theory.md §4.4–4.5 monitors (slack riser, constraint drift).

Equivalent time lags (docs/theory.md §5.2), from the system's ``tau1``, ``tau3``, ``lag``:

- first order: the 28 states of ``LAGGED_STATE_NAMES`` in one solve_ivp call;
- pure delay: the method of steps. The breaking points t0 + kτj of both lags, merged, cut
  the span into segments no longer than the shorter lag, so that χ(t − τj) is always in the
  history already computed: before t0 the given one (default the initial state's χ,
  constant), then the dense output of the finished segments. With two different lags the
  low-order combinations t0 + kτ1 + mτ3 are breaking points too. Each segment is one
  solve_ivp call that stops exactly on its end, where the solution's derivatives jump.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Final, Literal, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.integrate import solve_ivp

from .._errors import ParameterError, check_finite
from .model import (
    N_LAGGED_STATES,
    N_STATES,
    STATE_NAMES,
    Crossflow,
    SystemLike,
    WindField,
    _constraint_residual,
    _crossflows,
    _lag_inputs,
    _lag_rhs,
    _Model,
    _prepare,
    _rhs,
    _solve,
    direction_cosines,
    wind_field,
)
from .params import lags

__all__ = [
    "EULER_GUARD_DEG",
    "MAX_DELAY_SEGMENTS",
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

MAX_DELAY_SEGMENTS: Final = 1_000_000
"""The most segments a delayed run may take (the span over the shorter delay, about)."""

# The highest k + m of the breaking points t0 + kτ1 + mτ3 kept besides the multiples: the
# derivative that jumps there, k + m + 1, is then beyond DOP853's order 8.
_JUMP_ORDER: Final = 8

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
    xi : ndarray, shape (4, n), or None
        With a lag: the crossflows (ξ1x, ξ1y, ξ3x, ξ3y) whose angle the coefficients saw at
        ``t`` (docs/theory.md §5.2), the current χ for a body with τj = 0. None without lag.

    With first-order lags ``y`` has 28 rows (``LAGGED_STATE_NAMES``); with delays 24, and
    ``sol`` is a piecewise solution over the segments with the same call.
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
    xi: FloatArray | None = None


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
    sizes: tuple[int, ...] = (N_STATES,),
    lag_run: bool = False,
) -> tuple[tuple[float, float], FloatArray, float, Any, FloatArray | None, list[Any], float]:
    """The checked inputs. ``y0`` may have any length of ``sizes``; the run integrates 28
    states if ``lag_run`` or ``y0`` has 28, and ``atol`` may have that many entries."""
    try:
        span = tuple(t_span)
    except TypeError:
        raise ParameterError(f"t_span = {t_span!r} must be a pair (t0, t1)") from None
    if len(span) != 2:
        raise ParameterError(f"t_span = {t_span!r} must be a pair (t0, t1)")
    t0, t1 = check_finite("t_span[0]", span[0]), check_finite("t_span[1]", span[1])
    if not t1 > t0:
        raise ParameterError(f"t_span = ({t0!r}, {t1!r}) is out of range; it needs t0 < t1")

    expected = " or ".join(f"({n},)" for n in sizes)
    try:
        y = np.array(y0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"y0 must be an array of {N_STATES} real numbers") from None
    if y.ndim != 1 or y.shape[0] not in sizes:
        raise ParameterError(f"y0 has shape {y.shape}; expected {expected}")
    if not np.all(np.isfinite(y)):
        names = (*STATE_NAMES, "a1x", "a1y", "a3x", "a3y")
        bad = [names[i] for i in np.flatnonzero(~np.isfinite(y))]
        raise ParameterError(f"y0 is not finite in {', '.join(bad)}")
    n_run = N_LAGGED_STATES if lag_run or y.shape[0] == N_LAGGED_STATES else N_STATES

    r = check_finite("rtol", rtol)
    if not r >= _RTOL_MIN:
        raise ParameterError(f"rtol = {r!r} is out of range; it must be >= {_RTOL_MIN:.3g}")
    try:
        a = np.array(atol, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError(f"atol = {atol!r} must be a real number or {n_run} of them") from None
    if a.shape not in ((), (n_run,)):
        raise ParameterError(f"atol has shape {a.shape}; expected () or ({n_run},)")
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


def _finish(
    res: Any, event_list: list[Any]
) -> tuple[list[FloatArray] | None, list[FloatArray] | None, int, str, bool]:
    """The user's events (the guard is last) and the status, with the guard's reason."""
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
    return t_events, y_events, status, message, success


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
    history: Callable[[float], ArrayLike] | None = None,
) -> SimulationResult:
    """Integrate the nonlinear model with ``scipy.integrate.solve_ivp``.

    The system's lags (``tau1``, ``tau3``, ``lag``; docs/theory.md §5.2) choose the model:
    none, quasi-steady (24 states, the path of the paper's model bit for bit); first order,
    28 states (``LAGGED_STATE_NAMES``); delay, 24 states by the method of steps (see the
    module docstring).

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    t_span : (float, float)
        Start and end times t*, t0 < t1.
    y0 : array_like, shape (24,) or (28,)
        Initial state, finite: 24 in ``STATE_NAMES`` order, or 28 in
        ``LAGGED_STATE_NAMES`` order (first-order lags, taken as given; a 24-state ``y0`` of a
        first-order lagged system starts settled, ξ = χ(y0)). A delay takes 24.
    rtol : float, default 1e-6
        Relative tolerance, at least 100 machine epsilons.
    atol : float or array_like of shape (24,) or (28,), default 1e-9
        Absolute tolerance, >= 0, one per integrated state.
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
    history : callable, optional
        For a delay: the 24-state ``history(t)`` for t <= t0, whose crossflow the delayed
        forces read before the start. Default: χ(y0), constant.

    Returns
    -------
    SimulationResult
        solve_ivp's fields plus ``riser_force``, ``constraint_residual`` and, with a lag,
        ``xi`` at ``t``.

    Raises
    ------
    ParameterError
        If an input is out of range; the message names it.

    Examples
    --------
    A canopy delayed by 0.6 t*, against its first-order lag, over the first 3 t*:

    >>> from parastab.reference import paper_sample, pitched_state, simulate
    >>> delayed = paper_sample(tau1=0.6, lag="delay")
    >>> lagged = paper_sample(tau1=0.6)
    >>> y0 = pitched_state(delayed, 5.0)
    >>> a = simulate(delayed, (0.0, 3.0), y0, rtol=1e-8, t_eval=[3.0])
    >>> b = simulate(lagged, (0.0, 3.0), y0, rtol=1e-8, t_eval=[3.0])
    >>> a.y.shape, b.y.shape
    ((24, 1), (28, 1))
    >>> bool(abs(a.y[13, 0] - b.y[13, 0]) < 1e-3)
    True
    """
    tau1, tau3, form = lags(system)
    taus = (tau1, tau3)
    lagged = tau1 > 0.0 or tau3 > 0.0
    delay = lagged and form == "delay"
    sizes = (N_STATES,) if delay else (N_STATES, N_LAGGED_STATES)
    span, y_init, r, a, te, event_list, ms = _check_inputs(
        t_span, y0, rtol, atol, t_eval, events, max_step, method, sizes, lagged and not delay
    )
    if history is not None and not delay:
        raise ParameterError(
            f"history = {history!r} is for a delay; the system has tau1 = {tau1!r}, "
            f"tau3 = {tau3!r}, lag = {form!r}"
        )
    if history is not None and not callable(history):
        raise ParameterError(f"history = {history!r} must be a callable history(t) -> y")
    model = _prepare(system)
    air = wind_field(system, wind)
    if delay:
        return _simulate_delay(
            model, air, taus, span, y_init, r, a, te, dense_output, event_list, ms, method, history
        )
    first_order = lagged or y_init.shape[0] == N_LAGGED_STATES
    if first_order and y_init.shape[0] == N_STATES:
        y_init = np.concatenate([y_init, _crossflows(model, y_init, span[0], air)])

    def fun(t: float, y: FloatArray) -> FloatArray:
        return _rhs(model, y, t, air)

    def fun_lagged(t: float, y: FloatArray) -> FloatArray:
        return _lag_rhs(model, y, taus, t, air)

    res = solve_ivp(
        fun_lagged if first_order else fun,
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
    t_events, y_events, status, message, success = _finish(res, event_list)
    t = np.asarray(res.t, dtype=np.float64)
    y = np.asarray(res.y, dtype=np.float64).reshape(y_init.shape[0], t.size)
    xi: FloatArray | None = None
    if first_order:
        sols = [
            _solve(model, y[:, k], float(t[k]), air, *_lag_inputs(y[:, k], taus))
            for k in range(t.size)
        ]
        xi = (
            np.array(
                [_used_crossflow(s.chi, _lag_inputs(y[:, k], taus)) for k, s in enumerate(sols)]
            )
            .reshape(t.size, 4)
            .T
        )
    else:
        sols = [_solve(model, y[:, k], float(t[k]), air) for k in range(t.size)]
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
        riser_force=np.array([s.f for s in sols]),
        constraint_residual=_residuals(model, y),
        xi=xi,
    )


def _residuals(model: _Model, y: FloatArray) -> FloatArray:
    """max-abs of the constraint residual at each column of ``y``."""
    return np.array(
        [np.max(np.abs(_constraint_residual(model, y[:, k]))) for k in range(y.shape[1])]
    )


def _used_crossflow(
    chi: tuple[float, float, float, float], xi: tuple[Crossflow, Crossflow]
) -> tuple[float, float, float, float]:
    """The crossflows the forces saw: a lagged body's ξ, the current χ where None."""
    xi1 = (chi[0], chi[1]) if xi[0] is None else xi[0]
    xi3 = (chi[2], chi[3]) if xi[1] is None else xi[1]
    return (*xi1, *xi3)


# --------------------------------------------------------------------------------------
# Pure delays by the method of steps (docs/theory.md §5.2)


class PiecewiseSolution:
    """The dense output of a delayed run: one ``OdeSolution`` per segment between the
    breaking points, called like an ``OdeSolution`` (a time or an array of times).

    Attributes
    ----------
    starts : list of float
        The start time of each segment, increasing.
    pieces : list of OdeSolution
        Each segment's dense output.
    """

    def __init__(self) -> None:
        self.starts: list[float] = []
        self.pieces: list[Any] = []

    @property
    def t_min(self) -> float:
        """The start of the first segment."""
        return self.starts[0]

    @property
    def t_max(self) -> float:
        """The end of the last segment."""
        return float(self.pieces[-1].t_max)

    def append(self, start: float, piece: Any) -> None:
        """Add the dense output of the segment that starts at ``start``."""
        self.starts.append(start)
        self.pieces.append(piece)

    def _at(self, t: float) -> FloatArray:
        k = max(bisect.bisect_right(self.starts, t) - 1, 0)
        out: FloatArray = self.pieces[k](t)
        return out

    def __call__(self, t: ArrayLike) -> FloatArray:
        """The state at ``t`` (shape (24,)) or at each of the times ``t`` (shape (24, n))."""
        times = np.asarray(t, dtype=np.float64)
        if times.ndim == 0:
            return self._at(float(times))
        return np.stack([self._at(float(tk)) for tk in times], axis=1)


class _DelayedCrossflow:
    """ξj(t) = χj(t − τj): from the history up to t0, then from the finished segments."""

    def __init__(
        self,
        model: _Model,
        air: WindField | None,
        taus: tuple[float, float],
        t0: float,
        y0: FloatArray,
        history: Callable[[float], ArrayLike] | None,
    ) -> None:
        self.model = model
        self.air = air
        self.taus = taus
        self.t0 = t0
        self.history = history
        self.chi0 = _crossflows(model, y0, t0, air)
        self.solution = PiecewiseSolution()

    def chi(self, s: float) -> tuple[float, float, float, float]:
        """χ at time ``s`` <= the end of the finished segments (up to rounding)."""
        if s <= self.t0 or not self.solution.pieces:
            if self.history is None:
                return self.chi0
            # Rounding can put s a hair past t0 in the first segment; the history ends there.
            s = min(s, self.t0)
            y = np.asarray(self.history(s), dtype=np.float64)
            if y.shape != (N_STATES,) or not np.all(np.isfinite(y)):
                raise ParameterError(
                    f"history({s!r}) = {y!r} must be {N_STATES} finite states, shape ({N_STATES},)"
                )
            return _crossflows(self.model, y, s, self.air)
        return _crossflows(self.model, self.solution(s), s, self.air)

    def xi(self, t: float) -> tuple[Crossflow, Crossflow]:
        """The lagged crossflows at ``t`` for the forces (None for a body with τj = 0)."""
        tau1, tau3 = self.taus
        c1 = self.chi(t - tau1) if tau1 > 0.0 else None
        # Equal lags read one history point.
        c3 = c1 if tau3 == tau1 else (self.chi(t - tau3) if tau3 > 0.0 else None)
        xi1 = None if c1 is None else (c1[0], c1[1])
        xi3 = None if c3 is None else (c3[2], c3[3])
        return xi1, xi3


def breaking_points(t_span: Sequence[float], taus: Sequence[float]) -> FloatArray:
    """The ends of the segments of a delayed run, then t1.

    - t0 + kτj < t1 for each τj > 0: segments no longer than the shorter lag, so that each
      delayed value lies in the history already computed;
    - with two different lags, also t0 + kτ1 + mτ3 for k + m <= ``_JUMP_ORDER``: the start's
      jump in χ' reaches the solution's derivative k + m + 1 there, low enough to matter to
      the integrator's error estimate.

    Points closer than 1e-13·max(1, |t|) are one (τ1 = 2τ3 rounds)."""
    t0, t1 = float(t_span[0]), float(t_span[1])
    raw: list[float] = []
    lagged = [tau for tau in taus if tau > 0.0]
    for tau in lagged:
        count = math.ceil((t1 - t0) / tau)
        if count + len(raw) > MAX_DELAY_SEGMENTS:
            raise ParameterError(
                f"tau = {tau!r} over t_span = ({t0!r}, {t1!r}) needs {count} segments; "
                f"a delayed run takes at most {MAX_DELAY_SEGMENTS}"
            )
        # t0 + k·τ, not a running sum, so that each point is stepped onto exactly.
        raw.extend(b for k in range(1, count + 1) if (b := t0 + k * tau) < t1)
    if len(lagged) == 2 and lagged[0] != lagged[1]:
        tau1, tau3 = lagged
        for k in range(1, _JUMP_ORDER):
            for m in range(1, _JUMP_ORDER - k + 1):
                if (b := t0 + (k * tau1 + m * tau3)) < t1:
                    raw.append(b)
    points: list[float] = []
    last = t0
    for b in sorted(raw):
        if b - last > 1e-13 * max(1.0, abs(b)) and t1 - b > 1e-13 * max(1.0, abs(t1)):
            points.append(b)
            last = b
    points.append(t1)
    return np.array(points)


class _CountedEvent:
    """A user event across segments: its terminal count carried from one to the next."""

    def __init__(self, event: Any) -> None:
        self.event = event
        self.direction = getattr(event, "direction", 0.0)
        terminal = getattr(event, "terminal", None)
        self.left: float = math.inf if not terminal else float(int(terminal))

    @property
    def terminal(self) -> int:
        return 0 if math.isinf(self.left) else int(self.left)

    def __call__(self, t: float, y: FloatArray) -> float:
        return float(self.event(t, y))


def _simulate_delay(
    model: _Model,
    air: WindField | None,
    taus: tuple[float, float],
    span: tuple[float, float],
    y_init: FloatArray,
    rtol: float,
    atol: Any,
    te: FloatArray | None,
    dense_output: bool,
    event_list: list[Any],
    max_step: float,
    method: str,
    history: Callable[[float], ArrayLike] | None,
) -> SimulationResult:
    t0, _ = span
    delayed = _DelayedCrossflow(model, air, taus, t0, y_init, history)

    def fun(t: float, y: FloatArray) -> FloatArray:
        return _rhs(model, y, t, air, *delayed.xi(t))

    counted = [_CountedEvent(ev) for ev in event_list]
    all_events: list[Any] = [*counted, _euler_guard]
    ts: list[FloatArray] = []
    ys: list[FloatArray] = []
    t_events: list[list[FloatArray]] = [[] for _ in all_events]
    y_events: list[list[FloatArray]] = [[] for _ in all_events]
    nfev = njev = nlu = 0
    res: Any = None
    start, y_start, step = t0, y_init, math.nan
    for end in breaking_points(span, taus):
        end = float(end)
        res = solve_ivp(
            fun,
            (start, end),
            y_start,
            method=cast(Method, method),
            dense_output=True,
            events=all_events,
            rtol=rtol,
            atol=atol,
            max_step=max_step,
            # Carry the step size over the breaking point instead of guessing it anew.
            first_step=None if math.isnan(step) else min(step, end - start),
        )
        nfev, njev, nlu = nfev + int(res.nfev), njev + int(res.njev), nlu + int(res.nlu)
        delayed.solution.append(start, res.sol)
        seg_t = np.asarray(res.t, dtype=np.float64)
        seg_y = np.asarray(res.y, dtype=np.float64).reshape(N_STATES, seg_t.size)
        if te is None:
            first = 0 if not ts else 1  # the previous segment's end starts this one
            ts.append(seg_t[first:])
            ys.append(seg_y[:, first:])
        else:
            # The output times in this segment (up to a terminal event), from its dense output.
            low = te >= start if start == t0 else te > start
            keep = te[low & (te <= seg_t[-1])]
            if keep.size:
                ts.append(keep)
                ys.append(np.asarray(res.sol(keep), dtype=np.float64).reshape(N_STATES, -1))
        for i in range(len(all_events)):
            found = np.asarray(res.t_events[i], dtype=np.float64)
            t_events[i].append(found)
            y_events[i].append(np.asarray(res.y_events[i], dtype=np.float64).reshape(-1, N_STATES))
            if i < len(counted):
                counted[i].left -= found.size
        if res.status != 0:
            break
        sol_ts = np.asarray(res.sol.ts, dtype=np.float64)
        step = float(np.max(np.diff(sol_ts[-3:])))
        # The next segment starts from the integrator's own end state.
        start, y_start = end, seg_y[:, -1].copy()
    merged = _Merged(
        t_events=[np.concatenate(e) for e in t_events],
        y_events=[np.concatenate(e) for e in y_events],
        status=int(res.status),
        message=str(res.message),
        success=bool(res.success),
    )
    t_ev, y_ev, status, message, success = _finish(merged, event_list)
    t = np.concatenate(ts) if ts else np.zeros(0)
    y = np.concatenate(ys, axis=1) if ys else np.zeros((N_STATES, 0))
    sols = []
    xis = []
    for k in range(t.size):
        inputs = delayed.xi(float(t[k]))
        sol = _solve(model, y[:, k], float(t[k]), air, *inputs)
        sols.append(sol.f)
        xis.append(_used_crossflow(sol.chi, inputs))
    return SimulationResult(
        t=t,
        y=y,
        sol=delayed.solution if dense_output else None,
        t_events=t_ev,
        y_events=y_ev,
        nfev=nfev,
        njev=njev,
        nlu=nlu,
        status=status,
        message=message,
        success=success,
        riser_force=np.array(sols),
        constraint_residual=_residuals(model, y),
        xi=np.array(xis).reshape(t.size, 4).T,
    )


@dataclass(frozen=True)
class _Merged:
    """The fields of the segments' solve_ivp results that ``_finish`` reads."""

    t_events: list[FloatArray]
    y_events: list[FloatArray]
    status: int
    message: str
    success: bool
