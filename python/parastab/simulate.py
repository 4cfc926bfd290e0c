"""Nonlinear simulation: the model integrated in Rust by Dormand–Prince 5(4)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _attitude, _core
from ._dense import DenseSolution
from ._errors import (
    ParameterError,
    check_bool,
    check_finite,
    check_int,
    check_positive,
    check_real,
    check_real_array,
)
from .events import Event
from .model import _core_for, _run_state, _state, _system
from .system import System

if TYPE_CHECKING:
    from .wind import WindPart

__all__ = ["SimulationResult", "simulate"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class SimulationResult:
    """What :func:`simulate` returns: scipy ``solve_ivp``'s fields plus the riser force.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Output times t* (every accepted step, or ``t_eval``).
    y : ndarray, shape (len(STATE_NAMES), n)
        States at ``t``, ordered as ``parastab.STATE_NAMES``.
    status : int
        0 reached the end, 1 stopped by a terminal event or the Euler guard, −1 failed.
    message : str
        Why it stopped.
    nfev, naccept, nreject : int
        Right-hand-side evaluations, accepted and rejected steps.
    t_events, y_events : list of ndarray
        Per event, the times (k,) and states (k, len(STATE_NAMES)) of its crossings.
    sol : DenseSolution or None
        The dense output, ``sol(t) -> (len(STATE_NAMES), len(t))``, when ``dense_output=True``.

    Results pickle (the dense output too) and compare by value.
    riser_force : ndarray, shape (n,)
        The riser force f at ``t``; negative means the rigid riser pushes.
    constraint_residual : ndarray, shape (n,)
        The largest component of the velocity-constraint residual (Eq. 8) at ``t``.
    y_quaternion : ndarray or None
        For a run with ``attitude="quaternion"``: the states it integrated, shape
        (27, n) or, with first-order lags, (31, n): u1 … q3 as in ``STATE_NAMES``, each
        body's unit quaternion ``qwj qxj qyj qzj`` (j = 1, 2, 3), x y z, then the lag
        states; ``y`` holds the same states with each body's
        Euler angles derived from its quaternion (docs/theory.md §5.3). None otherwise.
    """

    t: FloatArray
    y: FloatArray
    status: int
    message: str
    nfev: int
    naccept: int
    nreject: int
    t_events: list[FloatArray]
    y_events: list[FloatArray]
    sol: Callable[[ArrayLike], FloatArray] | None
    riser_force: FloatArray
    constraint_residual: FloatArray
    njev: int = field(default=0)
    nlu: int = field(default=0)
    y_quaternion: FloatArray | None = field(default=None)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented
        return _same_result(self, other)

    __hash__ = None  # type: ignore[assignment]

    @property
    def success(self) -> bool:
        """True unless the integration failed (status −1)."""
        return self.status >= 0


def _same_value(a: object, b: object) -> bool:
    """Equality for the fields of results: arrays element by element (NaN equal to NaN),
    lists and tuples item by item, anything else by ``==``."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        x, y = np.asarray(a), np.asarray(b)
        nan_ok = x.dtype.kind in "fc" and y.dtype.kind in "fc"
        return x.shape == y.shape and bool(np.array_equal(x, y, equal_nan=nan_ok))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same_value(x, y) for x, y in zip(a, b, strict=True))
    return bool(a == b)


def _same_result(a: SimulationResult, b: SimulationResult) -> bool:
    return all(_same_value(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))


def _span(t_span: object) -> tuple[float, float]:
    try:
        first, last = cast("tuple[object, object]", t_span)
    except (TypeError, ValueError):
        raise ParameterError(f"t_span = {t_span!r} must be a pair (t0, tf)") from None
    t0, t1 = check_finite("t_span[0]", first), check_finite("t_span[1]", last)
    if not t1 > t0:
        raise ParameterError(f"t_span = ({t0!r}, {t1!r}) is out of range; it must have tf > t0")
    return t0, t1


def _tolerances(rtol: object, atol: object) -> tuple[float, float]:
    """rtol and atol, both finite and > 0.

    atol = 0 is rejected: a state that passes through zero (every angle and lateral
    velocity of a pitched run does) then has no error allowance at all, and the step size
    collapses (the Fig. 9 run fails at t* = 9e-6).
    """
    r = check_positive("rtol", rtol)
    a = check_finite("atol", atol)
    if not a > 0.0:
        raise ParameterError(
            f"atol = {a!r} is out of range; it must be > 0 (states that pass through zero "
            "need an absolute tolerance)"
        )
    return r, a


def _max_step(max_step: object) -> float:
    """max_step: > 0, inf for no limit."""
    h = check_real("max_step", max_step)
    if not h > 0.0:  # NaN too
        raise ParameterError(f"max_step = {h!r} is out of range; it must be > 0 (inf: no limit)")
    return h


def simulate(
    system: System,
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    t_eval: ArrayLike | None = None,
    dense_output: bool = False,
    events: Sequence[Event | Callable[[float, FloatArray], float]] = (),
    max_step: float = math.inf,
    first_step: float | None = None,
    max_steps: int = 100_000,
    euler_guard_deg: float = 89.0,
    wind: WindPart | None = None,
    history: Callable[[float], ArrayLike] | None = None,
    attitude: str = "euler",
) -> SimulationResult:
    """Integrate the nonlinear model (docs/theory.md §1) from ``y0`` over ``t_span``.

    Dormand–Prince 5(4) with Hairer's step control and dense output, in Rust, with the GIL
    released. Arguments follow ``scipy.integrate.solve_ivp``.

    Parameters
    ----------
    system : System
    t_span : (float, float)
        Start and end of dimensionless time t* = C0 t / L; tf > t0.
    y0 : array_like, shape (len(STATE_NAMES),)
        Initial state, e.g. ``parastab.pitched_state(system, 5.0)``.
    rtol, atol : float
        Relative and absolute tolerances, both finite and > 0 (atol = 0 leaves states
        that pass through zero without an error allowance, so it is rejected).
    t_eval : array_like, optional
        Strictly increasing output times within ``t_span``; default: every step.
    dense_output : bool
        Keep the continuous solution as ``result.sol``.
    events : sequence of Event or callable
        Built-in events from ``parastab.events`` (divergence, angle, riser_slack, ground),
        located in Rust, or solve_ivp-style functions ``g(t, y) -> float`` with optional
        ``terminal`` (bool) and ``direction`` attributes, which are called back with the
        GIL held and so cost more.
    max_step, first_step, max_steps
        Step limits: largest step (> 0, inf for none), first step (> 0, default
        automatic), most steps (an int in [1, sys.maxsize]).
    euler_guard_deg : float, default 89
        The run stops with status 1 when any |θj| reaches it, before the Euler angles'
        singularity at 90°. Runs with ``attitude="quaternion"`` have no guard.
    wind : parastab.wind part, optional
        The air the system descends through (docs/theory.md §5.1): a ``ps.wind`` part or
        a sum of them (Uniform, PowerLaw, Logarithmic, Sounding, CosineGust); None is
        still air. Each body's load uses its velocity relative to the air at its own
        centre of pressure; the states stay velocities over the ground, so the position
        drifts with the wind. For a ``System.from_physical`` the part's numbers are SI
        (m/s, m, s), converted once with ``ps.wind.Scales.of(system)``; for any other
        system they are dimensionless (speeds over C0, lengths over L, times in t*).
        Altitudes are h = −z: start ``y0`` at z = −h0 for a release at h0.
    history : callable, optional
        For a system with pure delays (``lag="delay"``, docs/theory.md §5.2): the state
        before t0, ``history(t) -> (len(STATE_NAMES),)``, from which each body's crossflow
        at t − τ is read while t − τ < t0. It is sampled at ``HISTORY_SAMPLES`` times over
        [t0 − max τ, t0] and read linearly between them. Default: the crossflow of ``y0``,
        held. Delayed runs take Wolf's states; each step's interpolant is the history
        after t0 (the method of steps, with the breaking points t0 + kτ1 + mτ3 stepped
        onto). With first-order lags (``lag="first_order"``) the model has the lag states
        instead (``system.state_names``), and a ``y0`` of Wolf's states starts them settled.
    attitude : {"euler", "quaternion"}, default "euler"
        How each body's attitude is integrated (docs/theory.md §5.3): Euler angles, singular
        at θ = ±90° (the guard above), or a unit quaternion per body, with no singularity:
        the run goes through any attitude, its norm kept by a projection after each step.
        A quaternion run takes ``y0`` in the Euler layout (any angles, θ past 90° too) or
        in the quaternion layout (as ``y_quaternion``'s rows), and returns ``y``, the
        events' states and ``sol`` in the Euler layout, with each body's Euler angles
        derived; ``y_quaternion`` holds the quaternion states. Its divergence event
        watches each body's angle from the vertical; callables receive the Euler layout.
        Pure delays take "euler" only.

    Returns
    -------
    SimulationResult

    Raises
    ------
    ParameterError
        For a bad input (non-finite y0, reversed span, rtol <= 0, ...).

    Examples
    --------
    A uniform wind changes nothing but the drift (Galilean invariance):

    >>> import numpy as np, parastab as ps
    >>> s = ps.paper_sample()
    >>> y0 = ps.reference_state(s)
    >>> u1, u3, x = (ps.STATE_NAMES.index(n) for n in ("u1", "u3", "x"))
    >>> y0[[u1, u3]] = 0.2  # both bodies moving north with a 0.2 C0 wind from the south
    >>> res = ps.simulate(s, (0.0, 10.0), y0, wind=ps.wind.Uniform(0.2, direction=180.0))
    >>> bool(np.isclose(res.y[x, -1], 0.2 * 10.0))  # 0.2 C0 north for 10 t*
    True

    Fig. 9's 10° run diverges: Euler angles stop at the 89° guard, quaternions go on
    past 90° (the payload's angle from the vertical, from the derived angles):

    >>> s = ps.paper_sample(aero="cubic")
    >>> y0 = ps.pitched_state(s, 10.0)
    >>> ps.simulate(s, (0.0, 25.0), y0).status  # the guard
    1
    >>> res = ps.simulate(s, (0.0, 25.0), y0, attitude="quaternion")
    >>> th3, phi3 = (ps.STATE_NAMES.index(n) for n in ("th3", "phi3"))
    >>> tilt = np.degrees(np.arccos(np.cos(res.y[th3]) * np.cos(res.y[phi3])))
    >>> res.status, bool(tilt.max() > 120.0)
    (0, True)
    """
    form = _attitude.check_attitude(attitude)
    chosen = _system(system)
    delayed = chosen.lag == "delay" and (chosen.tau1 > 0.0 or chosen.tau3 > 0.0)
    if delayed and form == "quaternion":
        raise ParameterError(
            "attitude = 'quaternion' with pure delays (lag = 'delay'): delayed runs take "
            "attitude = 'euler' only so far"
        )
    core = _core_for(chosen, wind, delays=delayed)
    t0, t1 = _span(t_span)
    quat = _attitude.quaternion_names(chosen.state_names) if form == "quaternion" else None
    if quat is not None and np.shape(y0) == (len(quat),):
        y = check_real_array("y0", y0, contiguous=True)
        if not np.all(np.isfinite(y)):
            raise ParameterError(f"y0 = {y.tolist()!r} is not finite; every state must be")
    else:
        y = _run_state(chosen, core, y0, "y0", t0)
        if quat is not None:
            y = _attitude.quaternion_run_state(y, chosen.state_names, "y0")
    if quat is not None:
        core = core.with_attitude("quaternion")
        events = _quaternion_events(events, quat)
    past = _history(chosen, history, t0) if history is not None else None
    rtol, atol = _tolerances(rtol, atol)
    dense_output = check_bool("dense_output", dense_output)
    max_step = _max_step(max_step)
    first_step = None if first_step is None else check_positive("first_step", first_step)
    times = None
    if t_eval is not None:
        arr = check_real_array("t_eval", t_eval)
        if arr.ndim != 1:
            raise ParameterError(f"t_eval has shape {arr.shape}; it must be 1-D")
        times = arr.tolist()
    if not isinstance(events, Sequence) or isinstance(events, str):
        raise ParameterError(f"events = {events!r} must be a sequence of events")
    builtin: list[int] = []
    custom: list[int] = []
    for i, e in enumerate(events):
        if isinstance(e, Event):
            builtin.append(i)
        elif callable(e):
            custom.append(i)
        else:
            raise ParameterError(
                f"events[{i}] = {e!r} is neither a parastab.events.Event nor a callable"
            )
    max_steps = check_int("max_steps", max_steps, minimum=1)
    out: dict[str, Any] = _core.simulate(
        core,
        t0,
        t1,
        y,
        float(rtol),
        float(atol),
        times,
        bool(dense_output),
        [events[i].as_core() for i in builtin],  # type: ignore[union-attr]
        [_callable_event(events[i]) for i in custom],
        float(max_step),
        None if first_step is None else float(first_step),
        max_steps,
        math.radians(_euler_guard(euler_guard_deg)),
        past,
    )
    # The core lists the built-in events first; put them back in the caller's order.
    order = builtin + custom
    for key in ("t_events", "y_events"):
        found = out[key]
        out[key] = [found[order.index(i)] for i in range(len(events))]
    if quat is not None:
        names = chosen.state_names
        out["y_quaternion"] = out["y"]
        out["y"] = _attitude.to_euler(out["y"], quat)
        out["y_events"] = [
            _attitude.to_euler(np.asarray(ye).T, quat).T.reshape(-1, len(names))
            for ye in out["y_events"]
        ]
    if out["sol"] is not None:
        out["sol"] = DenseSolution(out["sol"], chosen, attitude=form)
    return SimulationResult(**out)


class _InEulerLayout:
    """A user's event ``g(t, y)`` on the Euler layout, called with a quaternion state."""

    def __init__(self, function: Callable[[float, FloatArray], float], names: tuple[str, ...]):
        self.function, self.names = function, names
        self.terminal = getattr(function, "terminal", False)
        self.direction = getattr(function, "direction", 0.0)

    def __call__(self, t: float, y: FloatArray) -> float:
        return self.function(t, _attitude.to_euler(y, self.names))


class _DerivedAngle:
    """A built-in "angle" event on a derived Euler angle of a quaternion state."""

    def __init__(self, event: Event, names: tuple[str, ...]) -> None:
        self.state, self.limit, self.names = event.state, event.value, names
        self.terminal, self.direction = event.terminal, event.direction

    def __call__(self, t: float, y: FloatArray) -> float:
        return float(abs(_attitude.to_euler(y, self.names)[self.state])) - self.limit


def _quaternion_events(events: Any, names: tuple[str, ...]) -> Any:
    """``events`` for a quaternion run: callables and "angle" events read the Euler
    layout's states, derived from the quaternions; the other built-ins are the core's."""
    if not isinstance(events, Sequence) or isinstance(events, str):
        return events
    out: list[object] = []
    for e in events:
        if isinstance(e, Event) and e.kind == "angle":
            out.append(_DerivedAngle(e, names))
        elif not isinstance(e, Event) and callable(e):
            out.append(_InEulerLayout(e, names))
        else:
            out.append(e)
    return out


#: How many times a delay's ``history`` callable is sampled, over [t0 − max τ, t0].
HISTORY_SAMPLES = 1001


def _history(system: System, history: object, t0: float) -> tuple[list[float], NDArray[np.float64]]:
    """``history`` sampled for the core: (times, states (HISTORY_SAMPLES, n))."""
    if system.lag != "delay" or not (system.tau1 > 0.0 or system.tau3 > 0.0):
        raise ParameterError(
            "history is for a system with pure delays (lag = 'delay' and tau1 or tau3 > 0); "
            f"this one has tau1 = {system.tau1!r}, tau3 = {system.tau3!r}, lag = {system.lag!r}"
        )
    if not callable(history):
        raise ParameterError(f"history = {history!r} must be a callable history(t) -> state")
    times = np.linspace(t0 - max(system.tau1, system.tau3), t0, HISTORY_SAMPLES)
    states = []
    for t in times.tolist():
        try:
            states.append(_state(history(t), f"history({t!r})"))
        except ParameterError:
            raise
        except Exception as exc:
            raise ParameterError(f"history({t!r}) raised {type(exc).__name__}: {exc}") from exc
    return times.tolist(), np.ascontiguousarray(np.array(states))


def _euler_guard(euler_guard_deg: object) -> float:
    """The guard in degrees, in (0, 90), named as the caller gave it (the core would name
    its value in radians)."""
    guard = check_finite("euler_guard_deg", euler_guard_deg)
    if not (0.0 < guard < 90.0 and math.radians(guard) > 0.0):  # 5e-324° is 0 rad
        raise ParameterError(
            f"euler_guard_deg = {guard!r} is out of range; it must be in (0, 90), short of "
            "the Euler angles' singularity at 90 degrees"
        )
    return guard


def _callable_event(function: object) -> tuple[object, bool, int]:
    """solve_ivp's convention: optional ``terminal`` and ``direction`` attributes."""
    terminal = getattr(function, "terminal", False)
    direction = getattr(function, "direction", 0.0)
    sign = int(np.sign(check_finite("event direction", direction)))
    return function, bool(terminal), sign
