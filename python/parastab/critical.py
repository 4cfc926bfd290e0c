"""The largest disturbance a design survives: the critical initial disturbance.

A system that is stable to small disturbances (λp < 0) can still diverge after a large one:
with the cubic aerodynamics of the paper's Eq. 36 a 5° pitch recovers and a 10° pitch
diverges. :func:`critical_disturbance` finds the smallest disturbance of a given kind for
which the response diverges (the payload's pitch reaches ``divergence_deg``, or any body's
reaches the Euler guard, within ``t_span``), to a tolerance in the disturbance:

1. a coarse scan of ``points`` disturbances over ``bracket`` finds the first one that
   diverges, and so a bracket (the last bounded one, the first divergent one);
2. multisection: each round integrates ``points`` disturbances inside the bracket in one
   batch (in parallel, SIMD lanes and threads) and keeps the sub-interval where the
   outcome changes, so the bracket shrinks by ``points + 1`` a round until it is no wider
   than ``tol``;
3. the integration tolerance is tightened tenfold and the bracket found again (re-checked
   and, if it moved, re-scanned about the last answer) until two answers agree to ``tol``.

The kinds of disturbance (docs/theory.md §2.7 item 6 for the pitched state):

- ``"pitch"``: all three bodies pitched by the angle, the velocity still vertical
  (:func:`parastab.pitched_state`);
- ``"payload_pitch"``: the payload alone pitched, its velocity still vertical, the
  parachute and the riser vertical;
- ``"rate"``: the whole system rotating rigidly about the parachute's CG at pitch rate q
  (degrees per unit t*), from vertical: q1 = q2 = q3 = q, u3 = (r1 + r2 + r3) q, which
  satisfies the riser constraint.

A system, or a sequence of systems to compute a curve along a parameter: every system's
search then runs in the same batches.

>>> import parastab as ps
>>> c = ps.critical_disturbance(ps.paper_sample(aero="cubic"), tol=0.05)
>>> 5.0 < c.value < 10.0, c.interval[1] - c.interval[0] <= 0.05
(True, True)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, overload

import numpy as np
from numpy.typing import NDArray

from ._errors import ParameterError, SimulationError, check_choice, check_int, check_positive
from .batch import simulate_batch
from .model import STATE_NAMES, pitched_state
from .system import System

__all__ = ["KINDS", "CriticalDisturbance", "critical_disturbance", "disturbed_state"]

Kind = Literal["pitch", "payload_pitch", "rate"]
#: The kinds of initial disturbance.
KINDS: tuple[str, ...] = ("pitch", "payload_pitch", "rate")
_UNITS = {"pitch": "deg", "payload_pitch": "deg", "rate": "deg per t*"}
#: The most tightenings of the integration tolerance.
_MAX_TIGHTENINGS = 4


def disturbed_state(system: System, kind: Kind, amount: float) -> NDArray[np.float64]:
    """The initial state of a disturbance of ``kind`` and size ``amount`` (degrees, or
    degrees per t* for ``"rate"``) from steady vertical descent; see the module's docstring.

    >>> import numpy as np
    >>> import parastab as ps
    >>> s = ps.paper_sample()
    >>> y = ps.critical.disturbed_state(s, "rate", 2.0)
    >>> bool(np.abs(ps.constraint_residual(s, y)).max() < 1e-15)
    True
    """
    kind = check_choice("kind", kind, KINDS)  # type: ignore[assignment]
    if not math.isfinite(amount):
        raise ParameterError(f"amount must be finite, got {amount!r}")
    if kind == "pitch":
        return pitched_state(system, amount)
    names = STATE_NAMES
    y = np.zeros(len(names))
    y[names.index("w1")] = 1.0
    if kind == "payload_pitch":
        theta = math.radians(amount)
        y[names.index("u3")] = -math.sin(theta)
        y[names.index("w3")] = math.cos(theta)
        y[names.index("th3")] = theta
        return y
    q = math.radians(amount)
    d = system.dimensionless
    for body in ("1", "2", "3"):
        y[names.index("q" + body)] = q
    y[names.index("u3")] = (d["r1"] + d["r2"] + d["r3"]) * q
    y[names.index("w3")] = 1.0
    return y


@dataclass(frozen=True)
class CriticalDisturbance:
    """The smallest disturbance that diverges, within ``interval``.

    Attributes
    ----------
    value : float
        The middle of ``interval``; ``inf`` if nothing in the bracket diverged, and ``lo``
        of the bracket if everything did.
    interval : (float, float)
        The largest disturbance found bounded and the smallest found divergent, at the
        final tolerance: the critical value lies between them.
    kind : str
        The kind of disturbance.
    units : str
        ``"deg"``, or ``"deg per t*"`` for a rate.
    rtol : float
        The integration tolerance of the final answer.
    history : tuple of (rtol, value)
        The answer at each integration tolerance tried.
    converged : bool
        Whether the last two tolerances agreed to ``tol``.
    runs : int
        The number of runs integrated.
    """

    value: float
    interval: tuple[float, float]
    kind: str
    units: str
    rtol: float
    history: tuple[tuple[float, float], ...] = field(default=())
    converged: bool = True
    runs: int = 0


@overload
def critical_disturbance(
    system: System,
    kind: Kind = ...,
    *,
    t_span: tuple[float, float] = ...,
    bracket: tuple[float, float] = ...,
    tol: float = ...,
    rtol: float = ...,
    tighten: bool = ...,
    points: int = ...,
    divergence_deg: float = ...,
    n_threads: int | None = ...,
) -> CriticalDisturbance: ...


@overload
def critical_disturbance(
    system: Sequence[System],
    kind: Kind = ...,
    *,
    t_span: tuple[float, float] = ...,
    bracket: tuple[float, float] = ...,
    tol: float = ...,
    rtol: float = ...,
    tighten: bool = ...,
    points: int = ...,
    divergence_deg: float = ...,
    n_threads: int | None = ...,
) -> list[CriticalDisturbance]: ...


def critical_disturbance(
    system: System | Sequence[System],
    kind: Kind = "pitch",
    *,
    t_span: tuple[float, float] = (0.0, 800.0),
    bracket: tuple[float, float] = (0.0, 60.0),
    tol: float = 1e-3,
    rtol: float = 1e-6,
    tighten: bool = True,
    points: int = 8,
    divergence_deg: float = 60.0,
    n_threads: int | None = None,
) -> CriticalDisturbance | list[CriticalDisturbance]:
    """The smallest initial disturbance of ``kind`` whose response diverges.

    Parameters
    ----------
    system : System or sequence of System
        One system, or several (a curve along a parameter; their searches share batches).
    kind : {"pitch", "payload_pitch", "rate"}
        The disturbance (see the module's docstring).
    t_span : (float, float), default (0, 800)
        The span a response must stay bounded over, in t*.
    bracket : (float, float), default (0, 60)
        The range searched, in degrees (degrees per t* for a rate), 0 <= lo < hi.
    tol : float, default 1e-3
        The width of the final interval.
    rtol : float, default 1e-6
        The first integration tolerance (atol is rtol/1000).
    tighten : bool, default True
        Tighten the integration tolerance tenfold until the answer stops moving (two answers
        within ``tol``, at most four times).
    points : int, default 8
        Runs per round (a multiple of 4 fills the SIMD lanes).
    divergence_deg : float, default 60
        The payload pitch that counts as divergence (below 90°).
    n_threads : int, optional
        Threads of the batch pool; default all cores.

    Returns
    -------
    CriticalDisturbance, or a list of them for a sequence of systems

    Raises
    ------
    ParameterError
        For a bracket that is not 0 <= lo < hi, a tolerance that is not positive, an unknown
        kind, or fewer than 1 point.
    SimulationError
        If a run of the search fails to integrate.
    KeyboardInterrupt
        On Ctrl-C, within a step of the runs in progress (the batch engine stops them).
    """
    single = isinstance(system, System)
    systems: list[System] = [system] if isinstance(system, System) else list(system)
    if not systems or not all(isinstance(s, System) for s in systems):
        raise ParameterError("system must be a System or a non-empty sequence of System")
    kind = check_choice("kind", kind, KINDS)  # type: ignore[assignment]
    lo, hi = (float(b) for b in bracket)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
        raise ParameterError(f"bracket must satisfy 0 <= lo < hi (finite), got {bracket!r}")
    tol = check_positive("tol", tol)
    rtol = check_positive("rtol", rtol)
    points = check_int("points", points, minimum=1)
    search = _Search(systems, kind, t_span, points, divergence_deg, n_threads)

    n = len(systems)
    brackets = search.scan([(lo, hi)] * n, rtol)
    brackets = search.refine(brackets, tol, rtol)
    history: list[list[tuple[float, float]]] = [[(rtol, _middle(b))] for b in brackets]
    converged = [not tighten] * n
    for _ in range(_MAX_TIGHTENINGS if tighten else 0):
        todo = [i for i in range(n) if not converged[i] and math.isfinite(brackets[i][1])]
        if not todo:
            break
        rtol /= 10.0
        # Search again about the last answer: a bracket ten tolerances wide each way,
        # widened by scanning if the answer moved out of it.
        around = [
            (max(lo, brackets[i][0] - 10 * tol), min(hi, brackets[i][1] + 10 * tol)) for i in todo
        ]
        redone = search.refine(search.scan(around, rtol, full=(lo, hi)), tol, rtol, index=todo)
        for i, b in zip(todo, redone, strict=True):
            converged[i] = abs(_middle(b) - _middle(brackets[i])) <= tol
            brackets[i] = b
            history[i].append((rtol, _middle(b)))
    for i in range(n):
        if not math.isfinite(brackets[i][1]):
            converged[i] = True
    out = [
        CriticalDisturbance(
            value=_middle(brackets[i]),
            interval=brackets[i],
            kind=kind,
            units=_UNITS[kind],
            rtol=history[i][-1][0],
            history=tuple(history[i]),
            converged=converged[i],
            runs=search.runs[i],
        )
        for i in range(n)
    ]
    return out[0] if single else out


def _middle(b: tuple[float, float]) -> float:
    lo, hi = b
    if math.isinf(hi):
        return math.inf
    return lo if lo == hi else 0.5 * (lo + hi)


class _Search:
    """The batches of a search: every system's disturbances of one round in one batch."""

    def __init__(
        self,
        systems: list[System],
        kind: Kind,
        t_span: tuple[float, float],
        points: int,
        divergence_deg: float,
        n_threads: int | None,
    ) -> None:
        self.systems = systems
        self.kind = kind
        self.t_span = t_span
        self.points = points
        self.divergence_deg = divergence_deg
        self.n_threads = n_threads
        self.runs = [0] * len(systems)

    def diverges(
        self, which: list[int], amounts: list[NDArray[np.float64]], rtol: float
    ) -> list[NDArray[np.bool_]]:
        """For each system in ``which``, whether each of its ``amounts`` diverges."""
        systems = [self.systems[i] for i, a in zip(which, amounts, strict=True) for _ in a]
        y0 = [
            disturbed_state(self.systems[i], self.kind, float(x))
            for i, a in zip(which, amounts, strict=True)
            for x in a
        ]
        if not systems:
            return [np.zeros(0, dtype=bool) for _ in which]
        with warnings.catch_warnings():
            # An interrupted batch warns; the search stops instead (below).
            warnings.simplefilter("ignore", RuntimeWarning)
            summary = simulate_batch(
                systems,
                self.t_span,
                np.array(y0),
                rtol=rtol,
                atol=rtol * 1e-3,
                divergence_deg=self.divergence_deg,
                n_threads=self.n_threads,
            )
        if summary.attrs.get("interrupted"):
            raise KeyboardInterrupt("critical_disturbance was interrupted")
        status = summary["status"].to_numpy()
        if (status < 0).any():
            bad = int(np.flatnonzero(status < 0)[0])
            raise SimulationError(
                f"a run of the search failed to integrate (status {status[bad]}); "
                "try a looser rtol or a shorter t_span"
            )
        # Divergence: the payload pitch reached divergence_deg, or the Euler guard stopped it.
        diverged = summary["diverged"].to_numpy() | (status == 1)
        out, k = [], 0
        for i, a in zip(which, amounts, strict=True):
            out.append(diverged[k : k + len(a)])
            self.runs[i] += len(a)
            k += len(a)
        return out

    def scan(
        self,
        brackets: list[tuple[float, float]],
        rtol: float,
        *,
        full: tuple[float, float] | None = None,
    ) -> list[tuple[float, float]]:
        """Brackets (last bounded, first divergent) from a scan of each of ``brackets``;
        where the scan's first point diverges, or none does, the scan widens to ``full``
        (if given) and tries again; (lo, inf) where nothing diverged."""
        n = len(brackets)
        result: list[tuple[float, float] | None] = [None] * n
        current = list(brackets)
        for attempt in range(2):
            todo = [i for i in range(n) if result[i] is None]
            grids = [np.linspace(*current[i], self.points + 1) for i in todo]
            outcome = self.diverges(todo, grids, rtol)
            for i, grid, div in zip(todo, grids, outcome, strict=True):
                first = int(np.argmax(div)) if div.any() else -1
                widen = full is not None and attempt == 0 and (first <= 0)
                if widen:
                    assert full is not None
                    current[i] = (full[0], current[i][1]) if first == 0 else (grid[-1], full[1])
                    if current[i][0] >= current[i][1]:
                        widen = False
                if widen:
                    continue
                if first < 0:
                    result[i] = (float(grid[-1]), math.inf)
                elif first == 0:
                    result[i] = (float(grid[0]), float(grid[0]))
                else:
                    result[i] = (float(grid[first - 1]), float(grid[first]))
            if all(r is not None for r in result):
                break
        return [r if r is not None else (brackets[i][0], math.inf) for i, r in enumerate(result)]

    def refine(
        self,
        brackets: list[tuple[float, float]],
        tol: float,
        rtol: float,
        *,
        index: list[int] | None = None,
    ) -> list[tuple[float, float]]:
        """Multisection of every finite bracket wider than ``tol``."""
        index = list(range(len(brackets))) if index is None else index
        out = list(brackets)
        while True:
            todo = [k for k, (a, b) in enumerate(out) if math.isfinite(b) and b - a > tol]
            if not todo:
                return out
            grids = [np.linspace(*out[k], self.points + 2)[1:-1] for k in todo]
            outcome = self.diverges([index[k] for k in todo], grids, rtol)
            for k, grid, div in zip(todo, grids, outcome, strict=True):
                a, b = out[k]
                first = int(np.argmax(div)) if div.any() else len(grid)
                out[k] = (
                    float(grid[first - 1]) if first > 0 else a,
                    float(grid[first]) if first < len(grid) else b,
                )
