"""Case files: a system, its initial state and the runs to make, in TOML.

A case file is what the ``parastab analyze``, ``simulate`` and ``montecarlo`` commands
read. :func:`load_case` turns one into a :class:`Case`; every mistake in the file raises
:class:`CaseFileError`, naming the file and the key. The format is documented in
``docs/case-files.md``; ``examples/`` holds one file of each kind.
"""

from __future__ import annotations

import difflib
import inspect
import math
import os
import stat
import sys
import typing
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core, dist
from . import _layout as layout
from . import events as ev
from . import wind as wind_parts
from ._errors import ParameterError
from .aero import AeroModel, Linear, Polynomial, Table
from .model import STATE_NAMES, _state, constraint_residual, pitched_state, released_state
from .montecarlo import (
    INITIAL_CONDITIONS,
    MonteCarloResult,
    Sampling,
    _wind_parameters,
    monte_carlo,
)
from .simulate import SimulationResult, simulate
from .system import System
from .wind import WindPart, _core_spec

if sys.version_info >= (3, 11):
    import tomllib
else:  # tomli is tomllib's original; a dependency on 3.10 only.
    import tomli as tomllib  # type: ignore[import-not-found, unused-ignore]

__all__ = [
    "AnalysisSettings",
    "Case",
    "CaseFileError",
    "Integration",
    "MonteCarloSettings",
    "OrbitSettings",
    "load_case",
]

#: A supplied initial state must satisfy the riser constraint (Eq. 8) to this residual:
#: pitched_state meets it to rounding, and hand-made states that miss it by more give
#: motions of a riser that changes length.
CONSTRAINT_TOLERANCE = 1e-9

#: The largest case file read, in bytes. Case files are a few kB; this refuses a wrong
#: file (a log, a data dump) before reading it whole.
MAX_FILE_BYTES = 4 * 2**20

#: The most steps ``integration.max_steps`` may allow. Without ``n_output`` every step is
#: kept (26 numbers each), so this bounds the output at about 2 GB.
MAX_STEPS = 10_000_000

#: The most output times ``integration.n_output`` may ask for (26 numbers each: 2 GB).
MAX_OUTPUT = 10_000_000

#: The most samples ``montecarlo.n`` may ask for. Larger studies fit in memory only in
#: pieces: run them from Python, as several studies with different seeds.
MAX_SAMPLES = 1_000_000

#: The longest value shown in a message; longer ones are cut with "...".
_SHOWN_CHARS = 60


class CaseFileError(ParameterError):
    """A case file cannot be read, or says something parastab cannot accept.

    The message begins with the file and, where one is to blame, the dotted key (for
    example ``system.ratios.r1g``), then says what is wrong: an unknown key, a wrong type,
    a value out of range, a missing key, conflicting tables or bad TOML.

    Attributes
    ----------
    path : str
        The case file.
    key : str or None
        The dotted key at fault, or None for the file as a whole.
    detail : str
        What is wrong, without the file and key.
    """

    def __init__(self, path: str | Path, key: str | None, detail: str) -> None:
        self.path = str(path)
        self.key = key
        self.detail = detail
        where = f"{self.path}: {key}" if key else self.path
        # One line whatever the file holds: a key or a path may contain a newline.
        super().__init__(_one_line(f"{where}: {detail}"))

    def __reduce__(self) -> tuple[Any, ...]:
        return (CaseFileError, (self.path, self.key, self.detail))


@dataclass(frozen=True)
class Integration:
    """The ``[integration]`` table: how :func:`parastab.simulate` integrates.

    Attributes
    ----------
    t_span : (float, float)
        Start and end in t* = C0 t / L.
    rtol, atol, max_step, max_steps, euler_guard_deg
        As in :func:`parastab.simulate`.
    n_output : int or None
        Output on this many evenly spaced times; None keeps every accepted step.
    attitude : {"euler", "quaternion"}
        How the runs carry the attitudes (docs/theory.md §5.3); quaternions have no guard.
    """

    t_span: tuple[float, float] = (0.0, 800.0)
    rtol: float = 1e-6
    atol: float = 1e-9
    max_step: float = math.inf
    max_steps: int = 100_000
    n_output: int | None = None
    euler_guard_deg: float = 89.0
    attitude: str = "euler"

    @property
    def t_eval(self) -> NDArray[np.float64] | None:
        """The output times, or None for every accepted step."""
        if self.n_output is None:
            return None
        return np.linspace(*self.t_span, self.n_output)


@dataclass(frozen=True)
class MonteCarloSettings:
    """The ``[montecarlo]`` table: the arguments of :func:`parastab.monte_carlo`.

    Attributes
    ----------
    n, seed : int
        Number of samples and the study's seed.
    sampling : {"random", "lhs", "sobol"}
    divergence_deg : float
        A sample whose payload's angle from the vertical reaches this has diverged.
    dispersions : mapping of str to distribution
        The dispersed inputs, as ``parastab.dist`` distributions.
    """

    n: int
    seed: int
    sampling: Sampling
    divergence_deg: float
    dispersions: Mapping[str, dist.Distribution]


#: The kinds of critical disturbance an ``[analysis]`` table can ask for.
CRITICAL_KINDS: tuple[str, ...] = ("pitch", "payload_pitch", "rate")


@dataclass(frozen=True)
class OrbitSettings:
    """The ``[analysis.orbits]`` table: a branch of limit cycles for ``parastab analyze``,
    the arguments of :func:`parastab.continuation`.

    Attributes
    ----------
    parameter : str
        The parameter continued.
    bounds : (float, float)
        Where its Hopf point is sought, and where the branch must stay.
    n_points : int
        The most orbits.
    """

    parameter: str
    bounds: tuple[float, float]
    n_points: int = 40


@dataclass(frozen=True)
class AnalysisSettings:
    """The ``[analysis]`` table: what ``parastab analyze`` reports past the linear analysis.

    Attributes
    ----------
    trims : bool
        List the trims (steady states) with their stability; default true.
    critical : tuple of str
        The kinds of critical disturbance to compute (``CRITICAL_KINDS``); default none.
    orbits : OrbitSettings or None
        The branch of limit cycles to follow from a Hopf point; default none.
    """

    trims: bool = True
    critical: tuple[str, ...] = ()
    orbits: OrbitSettings | None = None


@dataclass(frozen=True)
class Case:
    """A loaded case file. Build one with :func:`load_case`.

    Attributes
    ----------
    path : pathlib.Path
        The file it came from.
    title : str
        Its ``title``, or the file's stem.
    system : System
        The system of its ``[system.*]`` and ``[aero.*]`` tables.
    initial_pitch_deg : float
        ``initial.pitch_deg``: the whole system pitched, velocity vertical.
    initial_state : ndarray, shape (len(STATE_NAMES),)
        The initial state, ordered as ``parastab.STATE_NAMES``.
    integration : Integration
        The ``[integration]`` settings.
    events : tuple of parastab.events.Event
        The events of the ``[events]`` table, in the order of ``event_labels``.
    event_labels : tuple of str
        A readable name for each event, for reports.
    montecarlo : MonteCarloSettings or None
        The ``[montecarlo]`` table, if the file has one.
    wind : parastab.wind part or None
        The sum of the ``[wind]`` table's parts, in the file's order; None for still air.
    altitude : float or None
        ``initial.altitude``: the payload CG's altitude at the start (metres for
        ``[system.physical]``, units of L otherwise), carried by the wind at the
        parachute CG there; the
        release altitude of a Monte Carlo study. None: the start of ``pitch_deg`` (z = 0).
    analysis : AnalysisSettings
        The ``[analysis]`` table (its defaults if the file has none).
    """

    path: Path
    title: str
    system: System
    initial_pitch_deg: float
    initial_state: NDArray[np.float64] = field(repr=False)
    integration: Integration
    events: tuple[ev.Event, ...]
    event_labels: tuple[str, ...]
    montecarlo: MonteCarloSettings | None
    wind: WindPart | None = None
    altitude: float | None = None
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)

    def simulate(self) -> SimulationResult:
        """Run :func:`parastab.simulate` from the initial state with the case's settings.

        Returns
        -------
        SimulationResult
            Its ``t_events`` follow ``events`` and ``event_labels``.
        """
        i = self.integration
        return simulate(
            self.system,
            i.t_span,
            self.initial_state,
            rtol=i.rtol,
            atol=i.atol,
            t_eval=i.t_eval,
            events=self.events,
            max_step=i.max_step,
            max_steps=i.max_steps,
            euler_guard_deg=i.euler_guard_deg,
            wind=self.wind,
            attitude=i.attitude,
        )

    def run_monte_carlo(
        self, *, progress: bool = True, n_threads: int | None = None
    ) -> MonteCarloResult:
        """Run :func:`parastab.monte_carlo` with the case's ``[montecarlo]`` settings.

        The span and tolerances come from ``[integration]``, the nominal pitch from
        ``initial.pitch_deg``, the release altitude from ``initial.altitude`` and the air
        from ``[wind]``.

        Parameters
        ----------
        progress : bool
            Show a tqdm progress bar.
        n_threads : int, optional
            Threads of the local pool; default all cores. The results do not depend on it.

        Returns
        -------
        MonteCarloResult

        Raises
        ------
        CaseFileError
            If the file has no ``[montecarlo]`` table.
        """
        mc = self.montecarlo
        if mc is None:
            raise CaseFileError(self.path, "montecarlo", "the case file has no [montecarlo] table")
        i = self.integration
        return monte_carlo(
            self.system,
            mc.n,
            mc.dispersions,
            seed=mc.seed,
            t_span=i.t_span,
            sampling=mc.sampling,
            divergence_deg=mc.divergence_deg,
            initial_pitch_deg=self.initial_pitch_deg,
            rtol=i.rtol,
            atol=i.atol,
            n_threads=n_threads,
            progress=progress,
            wind=self.wind,
            release_altitude=self.altitude,
            attitude=i.attitude,
        )


# --- reading TOML values with their key in every message ---------------------------------


class _Reader:
    """Takes values out of one table, checking names and types, naming every key."""

    def __init__(self, path: Path, key: str, table: Mapping[str, Any]) -> None:
        self.path, self.key, self.table = path, key, table

    def error(self, name: str | None, detail: str) -> CaseFileError:
        key = f"{self.key}.{name}" if name and self.key else (name or self.key or None)
        return CaseFileError(self.path, key, detail)

    def only(self, allowed: typing.Iterable[str]) -> None:
        """Reject keys outside ``allowed``, suggesting the nearest."""
        allowed = list(allowed)
        for name in self.table:
            if name not in allowed:
                # A wrong case is the likeliest slip with symbols like r1g and CNa1.
                folded = {a.lower(): a for a in allowed}
                close = [folded[name.lower()]] if name.lower() in folded else []
                close = close or difflib.get_close_matches(name, allowed, n=1)
                hint = f" (did you mean {close[0]!r}?)" if close else ""
                where = f"[{self.key}]" if self.key else "the top level"
                raise self.error(name, f"unknown key{hint}; {where} accepts {', '.join(allowed)}")

    def _get(self, name: str, required: bool) -> Any:
        if name not in self.table:
            if required:
                raise self.error(name, "is required but missing")
            return None
        return self.table[name]

    def number(self, name: str, default: float | None = None, required: bool = False) -> Any:
        value = self._get(name, required)
        if value is None:
            return default
        return self._float(name, value)

    def _float(self, name: str, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(name, f"must be a number, got {_shown(value)}")
        try:
            return float(value)
        except OverflowError:  # an integer past float's range (about 1.8e308)
            assert isinstance(value, int)
            raise self.error(
                name, f"= {_shown_int(value)} is too large; a number must be within ±1.8e308"
            ) from None

    def integer(
        self,
        name: str,
        default: int | None = None,
        required: bool = False,
        *,
        low: int = 0,
        high: int | None = None,
    ) -> Any:
        """An integer in [low, high]; the range is checked here, before anything is sized."""
        value = self._get(name, required)
        if value is None:
            return default
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.error(name, f"must be an integer, got {_shown(value)}")
        if value < low or (high is not None and value > high):
            allowed = f"an integer in [{low}, {high:_}]" if high is not None else f">= {low}"
            raise self.error(name, f"= {_shown_int(value)} is out of range; it must be {allowed}")
        return value

    def string(self, name: str, choices: typing.Sequence[str], default: str | None = None) -> Any:
        value = self._get(name, default is None)
        if value is None:
            return default
        if not isinstance(value, str):
            raise self.error(name, f"must be a string, got {_shown(value)}")
        if value not in choices:
            raise self.error(
                name, f"= {value!r} is out of range; it must be one of {', '.join(choices)}"
            )
        return value

    def boolean(self, name: str, default: bool) -> bool:
        value = self._get(name, False)
        if value is None:
            return default
        if not isinstance(value, bool):
            raise self.error(name, f"must be true or false, got {_shown(value)}")
        return value

    def numbers(self, name: str, required: bool = True) -> Any:
        value = self._get(name, required)
        if value is None:
            return None
        if not isinstance(value, list) or not value:
            raise self.error(name, f"must be a non-empty array of numbers, got {_shown(value)}")
        return [self._float(f"{name}[{i}]", v) for i, v in enumerate(value)]

    def sub(self, name: str, required: bool = False) -> _Reader | None:
        value = self._get(name, required)
        if value is None:
            return None
        if not isinstance(value, dict):
            raise self.error(name, f"must be a table, got {_shown(value)}")
        return _Reader(self.path, f"{self.key}.{name}" if self.key else name, value)

    def build(self, make: Callable[[], Any], name: str | None = None) -> Any:
        """Call the library; its ParameterError becomes a CaseFileError at the key it names.

        The library's messages start with the parameter's name, so the key is that name when
        it belongs to this table, else ``name``, else the table.
        """
        try:
            return make()
        except CaseFileError:
            raise
        except ParameterError as exc:
            message = str(exc)
            first = message.split(" ", 1)[0].split("[", 1)[0]
            key = first if first in self.table else name
            raise self.error(key, message) from None
        except (ValueError, ArithmeticError) as exc:
            # Values the library's checks let through but its arithmetic cannot use (scipy's
            # spline of a table with huge values, say) are still the file's mistake.
            raise self.error(name, f"these values cannot be used: {exc}") from None


def _shown(value: object) -> str:
    """A value of the file as a message shows it: its repr, cut short, and its TOML type."""
    kinds = {bool: "a boolean", str: "a string", int: "an integer", float: "a number"}
    kinds.update({list: "an array", dict: "a table"})
    kind = kinds.get(type(value), type(value).__name__)
    if isinstance(value, int) and not isinstance(value, bool):
        return f"{_shown_int(value)} ({kind})"
    # Arrays and tables are cut as they are written: the repr of a deep one would recurse.
    text = _short_repr(value, _SHOWN_CHARS + 3) if isinstance(value, (list, dict)) else repr(value)
    if len(text) > _SHOWN_CHARS:
        text = text[: _SHOWN_CHARS - 3] + "..."
    return f"{text} ({kind})"


def _shown_int(value: int) -> str:
    """An integer's digits, or its size when it has too many to show (or to convert)."""
    if value.bit_length() <= 200:
        return str(value)
    sign = "-" if value < 0 else ""
    return f"{sign}2**{value.bit_length() - 1} or more"


def _short_repr(value: object, limit: int) -> str:
    """repr of nested lists and dicts, stopping once ``limit`` characters are written."""
    out: list[str] = []
    size = 0
    stack: list[object] = [value]
    while stack and size <= limit:
        item = stack.pop()
        if isinstance(item, _Literal):
            piece = item.text
        elif isinstance(item, list):
            piece = "["
            stack.append(_Literal("]"))
            for i, v in enumerate(reversed(item)):
                stack.append(v)
                if i < len(item) - 1:
                    stack.append(_Literal(", "))
        elif isinstance(item, dict):
            piece = "{"
            stack.append(_Literal("}"))
            entries = list(item.items())
            for i, (k, v) in enumerate(reversed(entries)):
                stack.extend((v, _Literal(f"{k!r}: ")))
                if i < len(entries) - 1:
                    stack.append(_Literal(", "))
        elif isinstance(item, int) and not isinstance(item, bool):
            piece = _shown_int(item)
        else:
            piece = repr(item)
        out.append(piece)
        size += len(piece)
    return "".join(out)


@dataclass(frozen=True)
class _Literal:
    text: str


def _one_line(text: str) -> str:
    """``text`` with every character that would break the line (or the terminal) escaped."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


# --- the tables -------------------------------------------------------------------------

_SYSTEM_ENTRIES: dict[str, Callable[..., System]] = {
    "ratios": System.from_ratios,
    "physical": System.from_physical,
    "dimensionless": System.from_dimensionless,
}
#: The aerodynamic models come from [aero.*], not from the system's table.
_AERO_ARGUMENTS = ("aero_parachute", "aero_payload")
_STRING_ARGUMENTS = {
    "i1_convention": ("paper", "consistent"),
    "lag": ("first_order", "delay"),
    "tau_unit": ("tstar", "seconds", "diameters"),
}
_BOOLEAN_ARGUMENTS = {"equilibrium"}
_SAMPLINGS: tuple[str, ...] = typing.get_args(Sampling)
_DISTRIBUTIONS = {"normal": ("mean", "std"), "uniform": ("low", "high")}


def _system(root: _Reader) -> System:
    tables = root.sub("system", required=True)
    assert tables is not None
    tables.only(_SYSTEM_ENTRIES)
    given = [kind for kind in _SYSTEM_ENTRIES if kind in tables.table]
    if len(given) != 1:
        detail = (
            f"gives {' and '.join(f'system.{k}' for k in given)}; give exactly one"
            if given
            else "needs one of [system.ratios], [system.physical], [system.dimensionless]"
        )
        raise CaseFileError(root.path, "system", detail)
    kind = given[0]
    table = tables.sub(kind)
    assert table is not None
    entry = _SYSTEM_ENTRIES[kind]
    # The entry point's own signature says which keys exist and which are required.
    parameters = {
        name: p
        for name, p in inspect.signature(entry).parameters.items()
        if name not in _AERO_ARGUMENTS
    }
    table.only(parameters)
    arguments: dict[str, Any] = {}
    for name, p in parameters.items():
        required = p.default is inspect.Parameter.empty
        if name in _STRING_ARGUMENTS:
            value = table.string(name, _STRING_ARGUMENTS[name], None if required else p.default)
        elif name in _BOOLEAN_ARGUMENTS:
            value = table.boolean(name, p.default)
        else:
            value = table.number(name, required=required)
        if name in table.table:
            arguments[name] = value
    aero = root.sub("aero")
    if aero is not None:
        aero.only(("parachute", "payload"))
        for body in ("parachute", "payload"):
            model = aero.sub(body)
            if model is not None:
                arguments[f"aero_{body}"] = _aero_model(model)
    return table.build(lambda: entry(**arguments))  # type: ignore[no-any-return]


def _aero_model(table: _Reader) -> AeroModel:
    kind = table.string("model", ("linear", "polynomial", "table"))
    if kind == "linear":
        table.only(("model", "cn_alpha", "ct"))
        cn_alpha, ct = table.number("cn_alpha", required=True), table.number("ct", required=True)
        return table.build(lambda: Linear(cn_alpha, ct))  # type: ignore[no-any-return]
    if kind == "polynomial":
        table.only(("model", "cn", "ct"))
        cn, ct = table.numbers("cn"), table.numbers("ct")
        return table.build(lambda: Polynomial(cn=cn, ct=ct))  # type: ignore[no-any-return]
    table.only(("model", "alpha", "alpha_deg", "cn", "ct"))
    if ("alpha" in table.table) == ("alpha_deg" in table.table):
        raise table.error(None, "give exactly one of alpha (radians) and alpha_deg (degrees)")
    if "alpha" in table.table:
        alpha = table.numbers("alpha")
    else:
        # 180° must land on π exactly for the table's end conditions; np.radians does.
        alpha = [float(a) for a in np.radians(table.numbers("alpha_deg"))]
    cn, ct = table.numbers("cn"), table.numbers("ct")
    try:
        # Huge values overflow in the spline's arithmetic: reported below, not warned.
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            model = Table(alpha=alpha, cn=cn, ct=ct)
    except ParameterError as exc:
        # The library names the angles "alpha", in radians.
        name = str(exc).split("[", 1)[0].split(" ", 1)[0]
        if name == "alpha" and "alpha_deg" in table.table:
            raise table.error("alpha_deg", f"{exc} (alpha in radians, from alpha_deg)") from None
        raise table.error(name if name in table.table else None, str(exc)) from None
    except (ValueError, ArithmeticError) as exc:  # e.g. scipy's spline of huge values
        raise table.error(None, f"the table cannot be splined: {exc}") from None
    # The splines of finite values can still overflow; the model then evaluates to NaN.
    slope = model.cn_alpha0
    if not math.isfinite(slope):
        raise table.error("cn", f"the spline's slope at alpha = 0 is {slope}; it must be finite")
    return model


#: The kinds of part a ``[wind]`` table takes, by their keys.
_WIND_PARTS: dict[str, type[WindPart]] = {
    "uniform": wind_parts.Uniform,
    "power_law": wind_parts.PowerLaw,
    "logarithmic": wind_parts.Logarithmic,
    "sounding": wind_parts.Sounding,
    "cosine_gust": wind_parts.CosineGust,
    "dryden": wind_parts.Dryden,
    "von_karman": wind_parts.VonKarman,
}


def _wind(root: _Reader, system: System) -> WindPart | None:
    """The ``[wind]`` table: each key a kind of part, a table or an array of tables of
    its constructor's arguments; the parts summed in the file's order."""
    table = root.sub("wind")
    if table is None:
        return None
    table.only(_WIND_PARTS)
    parts: list[WindPart] = []
    for kind, value in table.table.items():
        entries = value if isinstance(value, list) else [value]
        for i, entry in enumerate(entries):
            key = kind if not isinstance(value, list) else f"{kind}[{i}]"
            if not isinstance(entry, dict):
                raise table.error(key, f"must be a table, got {_shown(entry)}")
            parts.append(_wind_part(_Reader(root.path, f"wind.{key}", entry), kind))
    if not parts:
        raise table.error(None, f"needs at least one part ({', '.join(_WIND_PARTS)})")
    wind = parts[0] if len(parts) == 1 else wind_parts.Sum(tuple(parts))
    # The runs' own check (units, turbulence), named at the table.
    table.build(lambda: _core_spec(wind, system))
    return wind


def _wind_part(table: _Reader, kind: str) -> WindPart:
    make = _WIND_PARTS[kind]
    parameters = inspect.signature(make).parameters
    table.only(parameters)
    for name, p in parameters.items():
        if p.default is inspect.Parameter.empty and name not in table.table:
            raise table.error(name, "is required but missing")
    arguments: dict[str, Any] = {}
    for name, value in table.table.items():
        if isinstance(value, list):
            arguments[name] = table.numbers(name)
        elif isinstance(value, (str, int, float)) and not isinstance(value, bool):
            arguments[name] = value
        else:
            raise table.error(name, f"must be a number, a string or an array, got {_shown(value)}")
    return table.build(lambda: make(**arguments))  # type: ignore[no-any-return]


def _initial(
    root: _Reader, system: System, wind: WindPart | None
) -> tuple[float, NDArray[np.float64], float | None]:
    table = root.sub("initial") or _Reader(root.path, "initial", {})
    table.only(("pitch_deg", "altitude", "state"))
    pitch = table.number("pitch_deg", 0.0)
    y = table.build(lambda: pitched_state(system, pitch), "pitch_deg")
    altitude = table.number("altitude")
    if altitude is not None:
        _in_range(table, "altitude", altitude, math.isfinite(altitude) and altitude > 0, "> 0")
        y = table.build(
            lambda: released_state(system, altitude, pitch_deg=pitch, wind=wind), "altitude"
        )
    state = table.sub("state")
    if state is not None:
        state.only(STATE_NAMES)
        for name in state.table:
            y[STATE_NAMES.index(name)] = state.number(name)
        residual = float(np.max(np.abs(constraint_residual(system, y))))
        if not residual <= CONSTRAINT_TOLERANCE:
            raise state.error(
                None,
                f"the initial state breaks the riser constraint (Eq. 8) by {residual:.3g}, "
                f"more than {CONSTRAINT_TOLERANCE:g}; the velocities must match the angles "
                "(initial.pitch_deg alone always does)",
            )
    return pitch, y, altitude


def _in_range(table: _Reader, name: str, value: float, ok: bool, allowed: str) -> None:
    if not ok:
        raise table.error(name, f"= {value!r} is out of range; it must be {allowed}")


def _integration(root: _Reader) -> Integration:
    table = root.sub("integration") or _Reader(root.path, "integration", {})
    names = ("t_start", "t_end", "rtol", "atol", "max_step", "max_steps", "n_output")
    table.only((*names, "euler_guard_deg", "attitude"))
    d = Integration()
    t0 = table.number("t_start", d.t_span[0])
    t1 = table.number("t_end", d.t_span[1])
    rtol, atol = table.number("rtol", d.rtol), table.number("atol", d.atol)
    max_step = table.number("max_step", d.max_step)
    max_steps = table.integer("max_steps", d.max_steps, low=1, high=MAX_STEPS)
    n_output = table.integer("n_output", low=2, high=MAX_OUTPUT)
    guard = table.number("euler_guard_deg", d.euler_guard_deg)
    attitude = table.string("attitude", ("euler", "quaternion"), d.attitude)
    _in_range(table, "t_start", t0, math.isfinite(t0), "finite")
    _in_range(table, "t_end", t1, math.isfinite(t1) and t1 > t0, f"finite and > t_start = {t0}")
    _in_range(table, "rtol", rtol, math.isfinite(rtol) and rtol > 0, "finite and > 0")
    _in_range(table, "atol", atol, math.isfinite(atol) and atol >= 0, "finite and >= 0")
    _in_range(table, "max_step", max_step, max_step > 0, "> 0")
    _in_range(table, "euler_guard_deg", guard, 0 < guard < 90, "in (0, 90)")
    return Integration((t0, t1), rtol, atol, max_step, max_steps, n_output, guard, attitude)


def _check_guard(root: _Reader, pitch: float, y: NDArray[np.float64], guard: float) -> None:
    """Every pitch of the initial state must be inside the Euler guard, as simulate asks."""
    state = (root.table.get("initial") or {}).get("state") or {}
    for name in ("th1", "th2", "th3"):
        value = float(y[STATE_NAMES.index(name)])
        if abs(value) < math.radians(guard):
            continue
        allowed = f"smaller in magnitude than integration.euler_guard_deg = {guard:g}"
        if name in state:
            key = f"initial.state.{name}"
            detail = f"= {value!r} rad is out of range; it must be {allowed} degrees"
        else:
            key = "initial.pitch_deg"
            detail = f"= {pitch!r} is out of range; it must be {allowed}"
        raise CaseFileError(root.path, key, detail)


def _check_finite_motion(root: _Reader, system: System, y: NDArray[np.float64]) -> None:
    """The model must evaluate to finite numbers at the initial state.

    Extreme values the system's own checks let through (a diameter of 5e-324, say) can
    give derived quantities that overflow, and then a right-hand side of NaN: the file's
    mistake, named here rather than as an integration that fails at t = 0.
    """
    # The core's rhs itself: ps.rhs raises where it is not finite, and here the states
    # at fault are listed. Wolf's model of it (a lag does not change the finiteness: the
    # lags start settled) also checks a case whose delays the runs refuse.
    derivative, _ = _core.rhs(system._quasi_steady()._lagged, _state(y))
    bad = [STATE_NAMES[i] for i in np.flatnonzero(~np.isfinite(derivative))]
    if bad:
        shown = ", ".join(bad[:4]) + (", ..." if len(bad) > 4 else "")
        raise CaseFileError(
            root.path,
            f"system.{system.kind}",
            f"the model is not finite at the initial state (d/dt of {shown}); "
            "some value of the system is too large or too small",
        )


def _events(root: _Reader) -> tuple[tuple[ev.Event, ...], tuple[str, ...]]:
    table = root.sub("events") or _Reader(root.path, "events", {})
    table.only(("divergence_deg", "riser_slack", "ground", "ground_altitude", "angle_deg"))
    found: list[tuple[ev.Event, str]] = []
    divergence = table.number("divergence_deg")
    if divergence is not None:
        event = table.build(lambda: ev.divergence(divergence), "divergence_deg")
        found.append((event, f"divergence: a pitch reaches {divergence:g} deg (stops the run)"))
    if table.boolean("riser_slack", True):
        found.append((ev.riser_slack(), "riser slack: the riser force falls through zero"))
    if table.boolean("ground", False):
        if "ground_altitude" in table.table:
            raise table.error("ground", "give ground or ground_altitude, not both")
        found.append((ev.ground(), "ground: the payload reaches h = 0 (stops the run)"))
    ground = table.number("ground_altitude")
    if ground is not None:
        event = table.build(lambda: ev.ground(ground), "ground_altitude")
        found.append((event, f"ground: the payload falls {ground:g} L (stops the run)"))
    angles = table.sub("angle_deg")
    if angles is not None:
        angles.only(layout.ANGLE_NAMES)
        for name in angles.table:
            degrees = angles.number(name)
            event = angles.build(partial(ev.angle, name, degrees, terminal=False), name)
            found.append((event, f"angle: {name} reaches ±{degrees:g} deg"))
    return tuple(e for e, _ in found), tuple(label for _, label in found)


def _montecarlo(root: _Reader, system: System, wind: WindPart | None) -> MonteCarloSettings | None:
    table = root.sub("montecarlo")
    if table is None:
        return None
    table.only(("n", "seed", "sampling", "divergence_deg", "dispersions"))
    n = table.integer("n", required=True, low=1, high=MAX_SAMPLES)
    seed = table.integer("seed", required=True, low=0)
    sampling = table.string("sampling", _SAMPLINGS, "random")
    divergence = table.number("divergence_deg", 60.0)
    _in_range(table, "divergence_deg", divergence, 0 < divergence < 90, "in (0, 90)")
    if "state" in (root.table.get("initial") or {}):
        raise CaseFileError(
            root.path,
            "initial.state",
            "monte_carlo starts every sample from initial.pitch_deg; remove initial.state "
            "or the [montecarlo] table",
        )
    tables = table.sub("dispersions", required=True)
    assert tables is not None
    # What monte_carlo can disperse: the system's numeric inputs, the aerodynamic symbols
    # and the initial pitch. Checked here so that a typo is named as a key of this file.
    dispersible = [k for k, v in system.inputs.items() if isinstance(v, float)]
    dispersible += [*system.symbols, *INITIAL_CONDITIONS, *sorted(_wind_parameters(wind))]
    tables.only(dict.fromkeys(dispersible))
    dispersions: dict[str, dist.Distribution] = {}
    for name in tables.table:
        spec = tables.sub(name)
        assert spec is not None
        law = spec.string("dist", tuple(_DISTRIBUTIONS))
        a, b = _DISTRIBUTIONS[law]
        spec.only(("dist", a, b))
        first, second = spec.number(a, required=True), spec.number(b, required=True)
        make = dist.Normal if law == "normal" else dist.Uniform
        dispersions[name] = spec.build(partial(make, first, second))
        if name == "initial_pitch_deg" and law == "uniform":
            # Every sample of this law is a pitch, which must be in (-90, 90): a file
            # whose bounds are not would fail sample by sample, mid-study.
            for bound, value in ((a, first), (b, second)):
                _in_range(spec, bound, value, -90 < value < 90, "in (-90, 90), a pitch")
    if not dispersions:
        raise tables.error(None, "needs at least one dispersed input")
    return MonteCarloSettings(n, seed, sampling, divergence, dispersions)


def _analysis(root: _Reader, system: System) -> AnalysisSettings:
    table = root.sub("analysis")
    if table is None:
        return AnalysisSettings()
    table.only(("trims", "critical", "orbits"))
    trims = table.boolean("trims", True)
    kinds = table.table.get("critical", [])
    if not isinstance(kinds, list) or not all(isinstance(k, str) for k in kinds):
        raise table.error("critical", f"must be an array of strings, got {_shown(kinds)}")
    for i, kind in enumerate(kinds):
        if kind not in CRITICAL_KINDS:
            raise table.error(
                f"critical[{i}]",
                f"= {kind!r} is out of range; it must be one of {', '.join(CRITICAL_KINDS)}",
            )
    orbits = None
    spec = table.sub("orbits")
    if spec is not None:
        from .boundary import _check_names

        spec.only(("parameter", "bounds", "n_points"))
        value = spec.table.get("parameter")
        if not isinstance(value, str):
            raise spec.error("parameter", f"must be a parameter's name, got {_shown(value)}")
        spec.build(partial(_check_names, system, [value]), "parameter")
        bounds = spec.numbers("bounds")
        if len(bounds) != 2 or not bounds[0] < bounds[1]:
            raise spec.error("bounds", f"= {bounds} must be a pair [low, high] with low < high")
        n_points = spec.integer("n_points", 40, low=1, high=10_000)
        orbits = OrbitSettings(value, (bounds[0], bounds[1]), n_points)
    return AnalysisSettings(trims=trims, critical=tuple(dict.fromkeys(kinds)), orbits=orbits)


def _read(file: Path) -> bytes:
    """The file's bytes: a regular file of at most MAX_FILE_BYTES, read without blocking.

    A FIFO, a terminal or a device such as /dev/zero is refused before it is read (a FIFO
    before it is even opened, which would wait for a writer), and so is a file too large.
    """

    def cannot(reason: object) -> CaseFileError:
        return CaseFileError(file, None, f"cannot read the case file: {reason}")

    def check(info: os.stat_result) -> None:
        if stat.S_ISDIR(info.st_mode):
            raise cannot("it is a directory")
        if not stat.S_ISREG(info.st_mode):
            raise cannot("it is not a regular file (a pipe, socket or device)")
        if info.st_size > MAX_FILE_BYTES:
            raise cannot(f"it has {info.st_size} bytes, more than a case file's {MAX_FILE_BYTES}")

    try:
        check(os.stat(file))
        # O_NONBLOCK: should the path become a FIFO between the check and the open, the
        # open returns at once instead of waiting for a writer; fstat then refuses it.
        fd = os.open(file, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
        with os.fdopen(fd, "rb") as handle:
            check(os.fstat(handle.fileno()))
            data = handle.read(MAX_FILE_BYTES + 1)
    except CaseFileError:
        raise
    except OSError as exc:
        raise cannot(exc.strerror or exc) from None
    except ValueError as exc:  # a path with a NUL byte
        raise cannot(exc) from None
    if len(data) > MAX_FILE_BYTES:  # it grew after the check
        raise cannot(f"it has more than a case file's {MAX_FILE_BYTES} bytes")
    return data


def _parse(file: Path, data: bytes) -> dict[str, Any]:
    """The TOML of a case file's bytes; every way it can fail is a CaseFileError."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise CaseFileError(file, None, f"is not UTF-8 text: {exc}") from None
    try:
        tables: dict[str, Any] = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise CaseFileError(file, None, f"is not valid TOML: {exc}") from None
    except RecursionError:  # the parser recurses into nested arrays and inline tables
        detail = "nests arrays or inline tables too deeply to read (a case needs 3 levels)"
        raise CaseFileError(file, None, detail) from None
    except ValueError as exc:  # int() refuses more than sys.get_int_max_str_digits() digits
        if "digits" not in str(exc):
            raise CaseFileError(file, None, f"is not valid TOML: {exc}") from None
        limit = getattr(sys, "get_int_max_str_digits", lambda: 4300)()
        raise CaseFileError(file, None, f"has an integer of more than {limit} digits") from None
    return tables


def load_case(path: str | Path) -> Case:
    """Read a case file (TOML) and build its system, initial state and settings.

    Parameters
    ----------
    path : str or pathlib.Path
        The case file. Its format is in ``docs/case-files.md``.

    Returns
    -------
    Case

    Raises
    ------
    CaseFileError
        If the file is missing or unreadable, is not valid TOML, has an unknown key, a
        value of the wrong type, a value out of range (the library's ParameterError,
        with the file and key added), lacks a required key, or gives more than one system
        table. The message names the file and the key.

    Examples
    --------
    >>> import parastab as ps
    >>> case = ps.load_case("examples/paper_sample.toml")
    >>> f"{ps.linear_analysis(case.system).lambda_p:.3g}"
    '-4.16e-05'
    """
    file = Path(path)
    data = _parse(file, _read(file))
    root = _Reader(file, "", data)
    root.only(
        (
            "title",
            "system",
            "aero",
            "wind",
            "initial",
            "integration",
            "events",
            "montecarlo",
            "analysis",
        )
    )
    title = data.get("title", file.stem)
    if not isinstance(title, str):
        raise root.error("title", f"must be a string, got {_shown(title)}")
    system = _system(root)
    wind = _wind(root, system)
    pitch, y0, altitude = _initial(root, system, wind)
    integration = _integration(root)
    if integration.attitude == "euler":  # quaternions go through any attitude
        _check_guard(root, pitch, y0, integration.euler_guard_deg)
    _check_finite_motion(root, system, y0)
    events, labels = _events(root)
    return Case(
        path=file,
        title=title,
        system=system,
        initial_pitch_deg=pitch,
        initial_state=y0,
        integration=integration,
        events=events,
        event_labels=labels,
        montecarlo=_montecarlo(root, system, wind),
        wind=wind,
        altitude=altitude,
        analysis=_analysis(root, system),
    )
