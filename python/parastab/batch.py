"""Batches of nonlinear runs, summarised in Rust: the engine of dispersion studies."""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, NamedTuple, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _attitude, _core
from . import _layout as layout
from ._errors import ParameterError, check_bool, check_finite, check_int, check_real_array
from .linear import _threads
from .model import _core_for
from .simulate import _span, _tolerances
from .system import System

if TYPE_CHECKING:
    import pandas as pd

    from ._core import CoreSystem
    from .wind import WindPart

__all__ = ["INTERRUPTED", "BatchResult", "simulate_batch"]

#: The ``status`` of a run that Ctrl-C stopped before it finished.
INTERRUPTED = -2


class BatchResult(NamedTuple):
    """Summaries and trajectories of a batch run with ``t_eval``.

    Attributes
    ----------
    summary : pandas.DataFrame
        As :func:`simulate_batch` returns without ``t_eval``.
    t : ndarray, shape (m,)
        The output times.
    y : ndarray, shape (n, len(STATE_NAMES), m)
        Each run's states at ``t``, laid out as :func:`parastab.simulate`'s ``y`` (with
        first-order lags in any system, its ``state_names``: 28 states); NaN
        after the time where a run stopped (divergence, the guard), and all NaN for a run
        that failed (status −1) or was interrupted (−2).
    """

    summary: pd.DataFrame
    t: NDArray[np.float64]
    y: NDArray[np.float64]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, BatchResult):
            return NotImplemented
        return (
            _same_frame(self.summary, other.summary)
            and np.array_equal(self.t, other.t)
            and self.y.shape == other.y.shape
            and bool(np.array_equal(self.y, other.y, equal_nan=True))
        )

    def __ne__(self, other: object) -> bool:
        equal = self.__eq__(other)
        return equal if equal is NotImplemented else not equal

    def __hash__(self) -> int:
        raise TypeError("unhashable type: 'BatchResult' (it holds arrays)")


def _same_frame(a: pd.DataFrame, b: pd.DataFrame) -> bool:
    """Same columns, dtypes and values (NaN equal to NaN)."""
    return bool(a.equals(b)) and list(a.columns) == list(b.columns)


@overload
def simulate_batch(
    systems: System | Sequence[System],
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = ...,
    atol: float = ...,
    max_steps: int = ...,
    divergence_deg: float = ...,
    euler_guard_deg: float = ...,
    n_threads: int | None = ...,
    simd: bool = ...,
    t_eval: None = ...,
    wind: WindPart | Sequence[WindPart | None] | None = ...,
    attitude: str = ...,
    ground: bool = ...,
) -> pd.DataFrame: ...


@overload
def simulate_batch(
    systems: System | Sequence[System],
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = ...,
    atol: float = ...,
    max_steps: int = ...,
    divergence_deg: float = ...,
    euler_guard_deg: float = ...,
    n_threads: int | None = ...,
    simd: bool = ...,
    t_eval: ArrayLike,
    wind: WindPart | Sequence[WindPart | None] | None = ...,
    attitude: str = ...,
    ground: bool = ...,
) -> BatchResult: ...


@overload
def simulate_batch(
    systems: System | Sequence[System],
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = ...,
    atol: float = ...,
    max_steps: int = ...,
    divergence_deg: float = ...,
    euler_guard_deg: float = ...,
    n_threads: int | None = ...,
    simd: bool = ...,
    t_eval: ArrayLike | None = ...,
    wind: WindPart | Sequence[WindPart | None] | None = ...,
    attitude: str = ...,
    ground: bool = ...,
) -> pd.DataFrame | BatchResult: ...


def simulate_batch(
    systems: System | Sequence[System],
    t_span: tuple[float, float],
    y0: ArrayLike,
    *,
    rtol: float = 1e-6,
    atol: float = 1e-9,
    max_steps: int = 100_000,
    divergence_deg: float = 60.0,
    euler_guard_deg: float = 89.0,
    n_threads: int | None = None,
    simd: bool = True,
    t_eval: ArrayLike | None = None,
    wind: WindPart | Sequence[WindPart | None] | None = None,
    attitude: str = "euler",
    ground: bool = False,
) -> pd.DataFrame | BatchResult:
    """Integrate many runs in parallel and keep one summary row per run.

    Parameters
    ----------
    systems : System or sequence of System
        One system for every run, or one per run.
    t_span : (float, float)
        The span of every run, t* = C0 t / L.
    y0 : array_like, shape (len(STATE_NAMES),) or (n, len(STATE_NAMES))
        One initial state for every run, or one per run.
    rtol, atol, max_steps
        Integrator settings, as in :func:`parastab.simulate` (rtol and atol > 0).
    divergence_deg : float, default 60
        A run whose payload's angle from the vertical (|θ3| in the pitch plane) reaches
        this has diverged, and stops there.
    euler_guard_deg : float, default 89
        Any |θj| reaching this stops the run before the Euler singularity.
    n_threads : int, optional
        Threads of the local pool; default all cores. Results do not depend on it.
    simd : bool, default True
        Integrate four runs at a time in SIMD lanes, each with its own step size, error
        test and events; about 2.5 times the throughput of one run at a time. A run's
        result does not depend on its companions. ``False`` uses the scalar integrator of
        :func:`parastab.simulate`; the two differ by rounding only (the lanes' sine,
        cosine, atan2 and powers are vectorised polynomials, and their multiply-adds fuse),
        far inside the tolerance.
    t_eval : array_like, optional
        Keep every run's states at these times (strictly increasing, within ``t_span``),
        from the integrator's dense output. Without it only the summaries are kept.
    wind : parastab.wind part, or a sequence of them (or None), optional
        One wind for every run, or one per run (None for still air), as
        :func:`parastab.simulate` takes it: SI parts for a ``System.from_physical``,
        dimensionless ones otherwise, each converted for its run's system. In SIMD lanes
        each run keeps its own wind; a run's result does not depend on its companions'.
    ground : bool, default False
        Stop each run where its payload CG reaches the ground, the altitude h = −z = 0 at
        which the wind profiles have their ground: the run has then landed (``landed``,
        status 0). Start a run released at altitude h0 at z = −h0 (units of L); a run whose
        payload CG does not start above the ground is a ParameterError.
    attitude : {"euler", "quaternion"}, default "euler"
        How every run carries the attitudes (docs/theory.md §5.3), as in
        :func:`parastab.simulate`: with "quaternion" no run stops at the Euler guard, the
        summaries' angles (``max_abs_th1``, ``final_th1``, ...) are the derived Euler
        angles, and ``y0`` and the sampled states are in the Euler layout.

    Returns
    -------
    pandas.DataFrame or BatchResult
        Without ``t_eval``, a DataFrame with one row per run: ``status`` (0 completed,
        1 stopped by divergence or the guard, −1 failed, −2 interrupted), ``diverged``,
        ``t_divergence`` (NaN if not), ``max_abs_th1`` and ``max_abs_th3`` (radians, over
        the accepted steps), ``final_th1..3``, ``t_final``, ``min_riser_force``,
        ``slack`` (the riser force went negative), ``landed`` (reached the ground),
        ``t_landing`` (its time, NaN if not), the payload CG at the end ``final_north``,
        ``final_east``, ``final_altitude`` (units of L; its landing point when landed),
        ``drift`` (its horizontal distance from where it started), ``final_tilt3`` (the
        payload's angle from the vertical at the end, radians), the body rates at the end
        ``final_p1``, ``final_q1``, ``final_p2``, ``final_q2``, ``final_p3``, ``final_q3``,
        and ``nfev``.
        With ``t_eval``, a :class:`BatchResult` of that DataFrame, the times and the states.

    Notes
    -----
    Without ``t_eval`` only summaries are kept, so memory does not grow with the length of
    the runs. Ctrl-C stops the batch within a step of every run in progress and returns it,
    with a RuntimeWarning: the runs finished by then keep their rows, the others have
    ``status`` −2 (:data:`INTERRUPTED`) and NaN values, and ``summary.attrs["interrupted"]``
    is True.
    """
    import pandas as pd

    form = _attitude.check_attitude(attitude)
    try:
        chosen: list[System] = [systems] if isinstance(systems, System) else list(systems)
    except TypeError:
        raise ParameterError(
            f"systems is a {type(systems).__name__}; it must be a parastab.System or a "
            "sequence of them"
        ) from None
    for i, s in enumerate(chosen):
        if not isinstance(s, System):
            raise ParameterError(f"systems[{i}] is a {type(s).__name__}, not a parastab.System")
    # With first-order lags in any system the batch runs the lagged model (28 states; a
    # system without lags is quasi-steady in it); Wolf's states alone then start settled.
    width = max(len(s.state_names) for s in chosen) if chosen else layout.N_STATES
    widths = sorted({layout.N_STATES, width})
    shapes = " or ".join(f"({w},) or (n, {w})" for w in widths)
    states = np.array(check_real_array("y0", y0, what=f"an array of shape {shapes}"), ndmin=2)
    if states.ndim != 2 or states.shape[1] not in widths:
        raise ParameterError(f"y0 has shape {np.shape(y0)}; it must be {shapes}")
    n = states.shape[0] if len(chosen) == 1 else len(chosen)
    if states.shape[0] not in (1, n):
        raise ParameterError(
            f"{len(chosen)} systems and {states.shape[0]} initial states do not match; "
            "give one of either, or the same number of both"
        )
    winds = _winds(wind)
    if winds is not None and n == 1:
        n = len(winds)  # one system and one state for every wind
    bad = np.argwhere(~np.isfinite(states))
    if bad.size:
        i, k = (int(v) for v in bad[0])
        raise ParameterError(f"y0[{i}, {k}] = {float(states[i, k])!r} is not finite")
    rtol, atol = _tolerances(rtol, atol)
    max_steps = check_int("max_steps", max_steps, minimum=1)
    simd = check_bool("simd", simd)
    divergence = check_finite("divergence_deg", divergence_deg)
    guard = check_finite("euler_guard_deg", euler_guard_deg)
    # In degrees, and still > 0 in radians (5e-324° is 0 rad, which the core refuses).
    if not all(0 < d < 90 and math.radians(d) > 0 for d in (divergence, guard)):
        raise ParameterError(
            f"divergence_deg = {divergence_deg!r} and euler_guard_deg = {euler_guard_deg!r} "
            "must lie in (0, 90)"
        )
    guarded = np.abs(states[:, list(layout.PITCH)]) >= math.radians(guard)
    if form == "euler" and guarded.any():
        i = int(np.argwhere(guarded)[0][0])
        raise ParameterError(f"y0[{i}] starts with a pitch at or past euler_guard_deg = {guard}")
    t0, t1 = _span(t_span)
    times = None if t_eval is None else _times(t_eval, t0, t1)
    cores = _cores(chosen, n, [wind] * n if winds is None else winds)
    y = np.ascontiguousarray(np.broadcast_to(states, (n, states.shape[1])))
    if y.shape[1] != width:
        y = np.array([_core.settled_lags(c, row, t0) for c, row in zip(cores, y, strict=True)])
    names = layout.NAMES if width == layout.N_STATES else layout.LAGGED_NAMES
    if form == "quaternion":
        made = {id(c): c.with_attitude("quaternion") for c in cores}
        cores = [made[id(c)] for c in cores]
        y = np.ascontiguousarray(_attitude.to_quaternion(y.T, names).T)
    out = _core.simulate_batch(
        cores,
        y,
        t0,
        t1,
        float(rtol),
        float(atol),
        max_steps,
        math.radians(divergence),
        math.radians(guard),
        _threads(n_threads),
        bool(simd),
        times,
        check_bool("ground", ground),
    )
    final = out.pop("final_theta")
    payload = out.pop("final_payload")
    rates = out.pop("final_rates")
    states = out.pop("y", None)
    if states is not None and form == "quaternion":
        quat = _attitude.quaternion_names(names)
        states = np.moveaxis(_attitude.to_euler(np.moveaxis(states, 1, 0), quat), 0, 1)
    frame: pd.DataFrame = pd.DataFrame(
        {
            "status": out["status"],
            "diverged": out["diverged"],
            "t_divergence": out["t_divergence"],
            "max_abs_th1": out["max_theta1"],
            "max_abs_th3": out["max_theta3"],
            "final_th1": final[:, 0],
            "final_th2": final[:, 1],
            "final_th3": final[:, 2],
            "t_final": out["t_final"],
            "min_riser_force": out["min_riser_force"],
            "slack": out["slack"],
            "landed": out["landed"],
            "t_landing": np.where(out["landed"], out["t_final"], np.nan),
            "final_north": payload[:, 0],
            "final_east": payload[:, 1],
            "final_altitude": -payload[:, 2],
            "drift": out["drift"],
            "final_tilt3": out["final_tilt3"],
            **{f"final_{name}": rates[:, k] for k, name in enumerate(layout.RATE_NAMES)},
            "nfev": out["nfev"],
        }
    )
    if out["interrupted"]:
        finished = int(np.count_nonzero(frame["status"] != INTERRUPTED))
        frame.attrs["interrupted"] = True
        warnings.warn(
            f"interrupted: keeping the {finished} of {n} runs finished; the others have "
            f"status {INTERRUPTED} and NaN values",
            RuntimeWarning,
            stacklevel=2,
        )
    if times is None:
        return frame
    return BatchResult(frame, times, states)


def _winds(wind: object) -> list[WindPart | None] | None:
    """One wind per run (a sequence), or None for one wind (or still air) for all."""
    from .wind import WindPart

    if wind is None or isinstance(wind, WindPart):
        return None
    if isinstance(wind, Sequence) and not isinstance(wind, str):
        winds = list(wind)
        if not winds:
            raise ParameterError("wind is an empty sequence; give one wind per run, or one")
        return winds
    raise ParameterError(
        f"wind = {wind!r} is not a wind; it must be a parastab.wind part, a sequence of them "
        "(one per run) or None"
    )


def _cores(systems: list[System], n: int, winds: Sequence[object]) -> list[CoreSystem]:
    """The n runs' cores: each run's system in its wind. Runs that share a system and a
    wind share one core."""
    if len(winds) != n:
        raise ParameterError(
            f"wind has {len(winds)} entries for {n} runs; give one wind for all, or one per run"
        )
    runs = systems * n if len(systems) == 1 else systems
    made: dict[tuple[int, int], CoreSystem] = {}
    out = []
    for i, (system, w) in enumerate(zip(runs, winds, strict=True)):
        key = (id(system), id(w))
        if key not in made:
            # The system's own errors (a lag the runs do not take) are not the wind's.
            core = system._core
            try:
                made[key] = core if w is None else _core_for(system, w)  # type: ignore[arg-type]
            except ParameterError as error:
                raise ParameterError(f"wind[{i}]: {error}") from None
        out.append(made[key])
    return out


def _times(t_eval: ArrayLike, t0: float, t1: float) -> NDArray[np.float64]:
    # The shared check: no bools, no complex numbers, no ints past a float's range.
    times = np.atleast_1d(check_real_array("t_eval", t_eval, what="a 1-D array of times"))
    if times.ndim != 1 or times.size == 0:
        raise ParameterError(f"t_eval has shape {times.shape}; it must be 1-D and not empty")
    for i, te in enumerate(times.tolist()):
        if not math.isfinite(te):
            raise ParameterError(f"t_eval[{i}] = {te!r} is not finite")
        if not t0 <= te <= t1:
            raise ParameterError(
                f"t_eval[{i}] = {te!r} is out of range; it must lie within t_span = [{t0}, {t1}]"
            )
        if i and te <= times[i - 1]:
            raise ParameterError(
                f"t_eval[{i}] = {te!r} is out of range; times must increase strictly"
            )
    return times
