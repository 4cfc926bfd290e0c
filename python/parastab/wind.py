"""Wind models: the air's velocity W(t, r) in Earth axes (docs/theory.md §5.1).

The parts are composable with ``+`` (a :class:`Sum`): the field is the sum of theirs.

- :class:`Uniform`: a steady wind, the same everywhere;
- :class:`PowerLaw`, :class:`Logarithmic` (MIL-HDBK-1797's low-altitude mean wind) and
  :class:`Sounding` (a table of altitude, speed and direction): mean winds that vary with
  altitude;
- :class:`CosineGust`: a discrete 1−cosine gust (JSBSim's shape), started by time or by
  altitude;
- :class:`Dryden` and :class:`VonKarman`: continuous turbulence with MIL-HDBK-1797's
  low-altitude intensities and scale lengths, or fixed ones, frozen in space and
  reproducible from a seed.

Conventions (§5.1.1): NED Earth axes (x north, y east, z down), altitude h = −z above the
ground at z = 0; directions are meteorological (where the wind blows *from*, degrees
clockwise from north) and vertical speeds are positive upward. A part's numbers are in SI
(m/s, m, s) for a physical system; :meth:`WindPart.nondimensional` with :class:`Scales`
turns it into the core's units (speeds over C0, lengths over L, times over t* = L/C0).

Every part validates its parameters (a :class:`~parastab.ParameterError` names the one at
fault). ``velocity`` is evaluated by ``parastab.reference.wind``; the runs (``wind=`` of
:func:`parastab.simulate`, :func:`parastab.simulate_batch`, :func:`parastab.rhs`,
:func:`parastab.jacobian`, :func:`parastab.linearize`, :func:`parastab.trim`,
:func:`parastab.monte_carlo`) evaluate every part, turbulence included, in the Rust core, at
each body's centre of pressure, with the part's numbers in SI for a ``System.from_physical``
and dimensionless for any other system.

>>> import parastab as ps
>>> air = ps.wind.Uniform(5.0, direction=270.0) + ps.wind.CosineGust(
...     2.0, direction=270.0, onset=10.0, rise=1.0, hold=2.0, fall=1.0)
>>> air.velocity(11.5, [0.0, 0.0, -100.0]).round(12)  # from the west: blowing east
array([0., 7., 0.])

A run in it, for a physical system (SI numbers, converted with C0 and L):

>>> s = ps.System.from_physical(m1=10.0, m3=90.0, I1=2.0, I3=15.0, ma=5.0, Ia=1.0,
...     D1=8.0, D3=0.8, L1=4.0, L2=2.0, L3=0.6, L4=0.3, rho=1.2,
...     aero_parachute=ps.aero.Linear(0.1, 0.8), aero_payload=ps.aero.Linear(1.0, 0.5))
>>> y0 = ps.reference_state(s)
>>> y0[ps.STATE_NAMES.index("z")] = -300.0 / ps.wind.Scales.of(s).length  # 300 m up
>>> res = ps.simulate(s, (0.0, 20.0), y0, wind=air)
>>> bool(res.y[ps.STATE_NAMES.index("y"), -1] > 0.0)  # carried east
True
"""

from __future__ import annotations

import copy
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import (
    ParameterError,
    check_choice,
    check_finite,
    check_int,
    check_positive,
    check_real_array,
)

__all__ = [
    "FOOT",
    "INTENSITIES",
    "CosineGust",
    "Dryden",
    "Logarithmic",
    "PowerLaw",
    "Scales",
    "Sounding",
    "Sum",
    "Uniform",
    "VonKarman",
    "WindPart",
]

Array = NDArray[np.float64]


class _Reference:
    """``parastab.reference.wind``, imported at its first use: it brings scipy, which
    ``import parastab`` need not pay for."""

    def __getattr__(self, name: str) -> Any:
        from .reference import wind

        return getattr(wind, name)


if TYPE_CHECKING:
    from .reference import wind as _ref
else:
    _ref = _Reference()

#: One foot in metres (exact).
FOOT = 0.3048
#: Spectral lines per turbulence component by default (docs/theory.md §5.1.6).
LINES = 128
#: MIL-HDBK-1797's wind speed at 20 ft for each turbulence intensity, in ft/s.
INTENSITIES = {"light": 25.0, "moderate": 50.0, "severe": 75.0}


# --- validation -----------------------------------------------------------------------------
def _nonnegative(name: str, value: object) -> float:
    x = check_finite(name, value)
    if not x >= 0.0:
        raise ParameterError(f"{name} = {x!r} is out of range; it must be >= 0")
    return x


def _vector(name: str, value: object, check: Any) -> tuple[float, float, float]:
    """A scalar (the same for u, v, w) or three values, each passed through ``check``."""
    if np.ndim(value) == 0:  # type: ignore[arg-type]
        x = check(name, value)
        return (x, x, x)
    arr = check_real_array(name, value)
    if arr.shape != (3,):
        raise ParameterError(
            f"{name} has shape {arr.shape}; it must be a number or three numbers (u, v, w)"
        )
    a, b, c = (check(f"{name}[{i}]", arr[i]) for i in range(3))
    return (a, b, c)


def _table(name: str, value: object) -> tuple[float, ...]:
    arr = check_real_array(name, value)
    if arr.ndim != 1:
        raise ParameterError(f"{name} has shape {arr.shape}; it must be a 1-D array")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(
            f"{name}[{i}] = {float(arr[i])!r} is not finite; it must be a finite real number"
        )
    return tuple(float(x) for x in arr)


def _set(obj: object, **values: Any) -> None:
    for name, value in values.items():
        object.__setattr__(obj, name, value)


# --- units ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class Scales:
    """The units of a part's numbers: ``speed`` and ``length`` (time = length/speed).

    ``Scales.of(system)`` gives (C0, L) of a physical system, with L = L1 + L2 + L3 the
    parachute-CG-to-payload-CG length that the dimensionless equations use (§1.4);
    ``Scales(1, 1)`` is the identity.

    >>> import parastab as ps
    >>> s = ps.wind.Scales(speed=10.0, length=5.0)
    >>> s.time
    0.5
    >>> ps.wind.Uniform(5.0).nondimensional(s).speed
    0.5
    """

    speed: float
    length: float

    def __post_init__(self) -> None:
        _set(
            self,
            speed=check_positive("speed", self.speed),
            length=check_positive("length", self.length),
        )

    @property
    def time(self) -> float:
        """The time unit, length/speed (t* = L/C0 for a system)."""
        return self.length / self.speed

    @classmethod
    def of(cls, system: Any) -> Scales:
        """(C0, L) of a system built by ``System.from_physical``; a ParameterError (a
        ValueError) naming ``system.C0`` for one without physical scales."""
        c0 = getattr(system, "C0", None)
        if c0 is None:
            raise ParameterError(
                "system.C0 = None: the system has no physical scales; Scales.of needs one "
                "built with System.from_physical (or give Scales(speed, length) yourself)"
            )
        inputs = system.inputs
        return cls(speed=float(c0), length=float(inputs["L1"] + inputs["L2"] + inputs["L3"]))


def _scales(system: Any) -> Scales:
    """The units of a wind's numbers for ``system``: SI for a physical system (C0, L),
    already dimensionless (the identity) for any other."""
    return Scales.of(system) if getattr(system, "C0", None) is not None else _IDENTITY


def _core_spec(wind: object, system: Any) -> list[dict[str, Any]] | None:
    """What the core takes for ``wind=`` of a run of ``system``: None for no wind, else the
    parts' dicts in the core's units (§5.1.1: SI parts of a physical system converted
    once, with :meth:`Scales.of`; a dimensionless system's taken as they are)."""
    if wind is None:
        return None
    if not isinstance(wind, WindPart):
        raise ParameterError(
            f"wind = {wind!r} is not a wind; it must be a parastab.wind part (Uniform, "
            "PowerLaw, Logarithmic, Sounding, CosineGust, Dryden, VonKarman or a sum of them) "
            "or None"
        )
    scales = _scales(system)
    # In the identity's units a part is its own nondimensional part (x / 1.0 is x): a
    # Monte Carlo's samples then skip a copy each.
    part = wind if scales == _IDENTITY else wind.nondimensional(scales)
    return part._core_spec()


#: The units of a dimensionless system's winds.
_IDENTITY = Scales(1.0, 1.0)


# --- the parts ------------------------------------------------------------------------------
class WindPart(ABC):
    """A wind field W(t, r) in Earth axes, in its own units; add parts with ``+``."""

    #: Whether the part is zero-mean turbulence (left out of a mean ``profile``).
    turbulent: ClassVar[bool] = False

    def velocity(self, t: ArrayLike, r: ArrayLike) -> Array:
        """W at times ``t`` and positions ``r`` (…, 3), broadcast together → (…, 3)."""
        t_arr = check_real_array("t", t)
        r_arr = check_real_array("r", r)
        if r_arr.ndim == 0 or r_arr.shape[-1] != 3:
            raise ParameterError(f"r has shape {r_arr.shape}; it must be (..., 3)")
        try:
            np.broadcast_shapes(t_arr.shape, r_arr.shape[:-1])
        except ValueError:
            raise ParameterError(
                f"t has shape {t_arr.shape}, which does not broadcast with r's points "
                f"{r_arr.shape[:-1]}"
            ) from None
        return self._velocity(t_arr, r_arr)

    @abstractmethod
    def _velocity(self, t: Array, r: Array) -> Array: ...

    @abstractmethod
    def nondimensional(self, scales: Scales) -> WindPart:
        """The same part with its numbers in ``scales``' units (speeds over
        ``scales.speed``, lengths over ``scales.length``, times over ``scales.time``)."""

    @abstractmethod
    def _core_spec(self) -> list[dict[str, Any]]:
        """The part as the core takes it: a list of plain dicts (one per part of a sum),
        each with its ``kind`` and numbers, in the part's own units (call it on the
        :meth:`nondimensional` part)."""

    def profile(self, altitudes: ArrayLike, *, t: float = 0.0, mean: bool = True) -> Array:
        """W at altitudes h (1-D), at north = east = 0 and time ``t`` → (n, 3).

        With ``mean`` (the default) turbulence is left out, so this is the mean wind.
        """
        h = check_real_array("altitudes", altitudes)
        if h.ndim != 1:
            raise ParameterError(f"altitudes has shape {h.shape}; it must be a 1-D array")
        r = np.zeros((h.size, 3))
        r[:, 2] = -h
        if mean and self.turbulent:
            return np.zeros_like(r)
        if isinstance(self, Sum):
            return sum((p.profile(h, t=t, mean=mean) for p in self.parts), start=np.zeros_like(r))
        return self.velocity(check_finite("t", t), r)

    def __add__(self, other: object) -> Sum:
        if not isinstance(other, WindPart):
            return NotImplemented
        return Sum((*_parts(self), *_parts(other)))

    def __radd__(self, other: object) -> WindPart:
        # sum(parts) starts from 0.
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self
        return NotImplemented


def _parts(part: WindPart) -> tuple[WindPart, ...]:
    return part.parts if isinstance(part, Sum) else (part,)


@dataclass(frozen=True)
class Sum(WindPart):
    """The sum of ``parts`` (what ``+`` builds; nested sums are flattened). No parts is
    still air.

    >>> import parastab as ps
    >>> air = sum([ps.wind.Uniform(1.0), ps.wind.Uniform(2.0), ps.wind.Uniform(3.0)])
    >>> len(air.parts), float(air.velocity(0.0, [0.0, 0.0, -10.0])[0])
    (3, -6.0)
    """

    parts: tuple[WindPart, ...] = ()

    def __post_init__(self) -> None:
        parts = tuple(self.parts)
        for i, p in enumerate(parts):
            if not isinstance(p, WindPart):
                raise ParameterError(f"parts[{i}] = {p!r} is not a wind part")
        flat = tuple(q for p in parts for q in _parts(p))
        _set(self, parts=flat)

    def _velocity(self, t: Array, r: Array) -> Array:
        shape = (*np.broadcast_shapes(t.shape, r.shape[:-1]), 3)
        out = np.zeros(shape)
        for p in self.parts:
            out = out + p._velocity(t, r)
        return out

    def nondimensional(self, scales: Scales) -> Sum:
        return Sum(tuple(p.nondimensional(scales) for p in self.parts))

    def _core_spec(self) -> list[dict[str, Any]]:
        return [spec for p in self.parts for spec in p._core_spec()]


@dataclass(frozen=True)
class Uniform(WindPart):
    """A steady wind of ``speed`` (>= 0) from ``direction`` (degrees clockwise from north)
    and an updraft ``vertical`` (positive up): W = −speed (cos d, sin d, 0) − vertical e_z.

    >>> import parastab as ps
    >>> ps.wind.Uniform(10.0, direction=0.0, vertical=1.0).velocity(0.0, [0, 0, -50])
    array([-10.,  -0.,  -1.])
    """

    speed: float
    direction: float = 0.0
    vertical: float = 0.0

    def __post_init__(self) -> None:
        _set(
            self,
            speed=_nonnegative("speed", self.speed),
            direction=check_finite("direction", self.direction),
            vertical=check_finite("vertical", self.vertical),
        )

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.uniform(
            t, r, speed=self.speed, direction=self.direction, vertical=self.vertical
        )

    def nondimensional(self, scales: Scales) -> Uniform:
        return Uniform(self.speed / scales.speed, self.direction, self.vertical / scales.speed)

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "uniform",
                "speed": self.speed,
                "direction": self.direction,
                "vertical": self.vertical,
            }
        ]


@dataclass(frozen=True)
class PowerLaw(WindPart):
    """A power-law profile u(h) = speed_ref (h/h_ref)^exponent above the ground (h > 0),
    zero at and below it, from ``direction``.

    ``speed_ref`` >= 0, ``h_ref`` > 0, ``exponent`` in [0, 1] (1/7 is the classic
    neutral-stability value).

    >>> import parastab as ps
    >>> ps.wind.PowerLaw(10.0, h_ref=10.0, exponent=0.5, direction=90.0).profile([40.0]).round(12)
    array([[ -0., -20.,   0.]])
    """

    speed_ref: float
    h_ref: float
    exponent: float
    direction: float = 0.0

    def __post_init__(self) -> None:
        exponent = check_finite("exponent", self.exponent)
        if not 0.0 <= exponent <= 1.0:
            raise ParameterError(f"exponent = {exponent!r} is out of range; it must be in [0, 1]")
        _set(
            self,
            speed_ref=_nonnegative("speed_ref", self.speed_ref),
            h_ref=check_positive("h_ref", self.h_ref),
            exponent=exponent,
            direction=check_finite("direction", self.direction),
        )

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.power_law(
            t,
            r,
            speed_ref=self.speed_ref,
            h_ref=self.h_ref,
            exponent=self.exponent,
            direction=self.direction,
        )

    def nondimensional(self, scales: Scales) -> PowerLaw:
        return PowerLaw(
            self.speed_ref / scales.speed,
            self.h_ref / scales.length,
            self.exponent,
            self.direction,
        )

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "power_law",
                "speed_ref": self.speed_ref,
                "h_ref": self.h_ref,
                "exponent": self.exponent,
                "direction": self.direction,
            }
        ]


@dataclass(frozen=True)
class Logarithmic(WindPart):
    """MIL-HDBK-1797's low-altitude mean wind, u(h) = w20 ln(h/z0)/ln(20 ft/z0) for h > z0
    and zero for h <= z0, from ``direction``.

    ``w20`` (>= 0) is the speed at 20 ft (``reference_height``, 6.096 m), ``roughness`` z0
    the roughness length, > 0 and below the reference height; the default 0.15 ft
    (0.04572 m) is MIL-HDBK-1797's for flight phase category C, 2 ft (0.6096 m) its
    value for the others.

    >>> import parastab as ps
    >>> ps.wind.Logarithmic(5.0).profile([6.096]).round(12) + 0.0  # 5 m/s at 20 ft, from north
    array([[-5.,  0.,  0.]])
    """

    w20: float
    roughness: float = 0.15 * FOOT
    direction: float = 0.0
    reference_height: float = 20.0 * FOOT

    def __post_init__(self) -> None:
        roughness = check_positive("roughness", self.roughness)
        height = check_positive("reference_height", self.reference_height)
        if not roughness < height:
            raise ParameterError(
                f"roughness = {roughness!r} is out of range; it must be > 0 and < "
                f"reference_height = {height!r}"
            )
        _set(
            self,
            w20=_nonnegative("w20", self.w20),
            roughness=roughness,
            direction=check_finite("direction", self.direction),
            reference_height=height,
        )

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.logarithmic(
            t,
            r,
            w20=self.w20,
            roughness=self.roughness,
            direction=self.direction,
            reference_height=self.reference_height,
        )

    def nondimensional(self, scales: Scales) -> Logarithmic:
        return Logarithmic(
            self.w20 / scales.speed,
            self.roughness / scales.length,
            self.direction,
            self.reference_height / scales.length,
        )

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "logarithmic",
                "w20": self.w20,
                "roughness": self.roughness,
                "direction": self.direction,
                "reference_height": self.reference_height,
            }
        ]


@dataclass(frozen=True)
class Sounding(WindPart):
    """A table of ``altitude`` (strictly increasing), ``speed`` (>= 0) and ``direction``
    (degrees, where the wind blows from), at least two rows.

    The north and east components are interpolated in altitude with PCHIP (Fritsch–Carlson,
    exactly scipy's ``PchipInterpolator``), so the profile is C1 and never overshoots the
    table between rows; outside the table the end rows' winds hold. No vertical wind.

    >>> import parastab as ps
    >>> s = ps.wind.Sounding([0.0, 100.0, 300.0], [2.0, 6.0, 10.0], [270.0, 270.0, 270.0])
    >>> s.profile([100.0, 500.0]).round(12)
    array([[ 0.,  6.,  0.],
           [ 0., 10.,  0.]])
    """

    altitude: tuple[float, ...]
    speed: tuple[float, ...]
    direction: tuple[float, ...]

    def __post_init__(self) -> None:
        altitude = _table("altitude", self.altitude)
        speed = _table("speed", self.speed)
        direction = _table("direction", self.direction)
        if not len(altitude) == len(speed) == len(direction):
            raise ParameterError(
                f"altitude, speed and direction have lengths {len(altitude)}, {len(speed)} "
                f"and {len(direction)}; they must be equal"
            )
        if len(altitude) < 2:
            raise ParameterError(f"the sounding has {len(altitude)} rows; it must have at least 2")
        for i in range(1, len(altitude)):
            if not altitude[i] > altitude[i - 1]:
                raise ParameterError(
                    f"altitude[{i}] = {altitude[i]!r} is out of range; altitudes must be "
                    f"strictly increasing (> altitude[{i - 1}] = {altitude[i - 1]!r})"
                )
        for i, s in enumerate(speed):
            if not s >= 0.0:
                raise ParameterError(f"speed[{i}] = {s!r} is out of range; it must be >= 0")
        _set(self, altitude=altitude, speed=speed, direction=direction)

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.sounding(
            t, r, altitude=self.altitude, speed=self.speed, direction=self.direction
        )

    def nondimensional(self, scales: Scales) -> Sounding:
        return Sounding(
            tuple(a / scales.length for a in self.altitude),
            tuple(s / scales.speed for s in self.speed),
            self.direction,
        )

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "sounding",
                "altitude": list(self.altitude),
                "speed": list(self.speed),
                "direction": list(self.direction),
            }
        ]


@dataclass(frozen=True)
class CosineGust(WindPart):
    """A discrete gust of JSBSim's cosine shape: a 1−cosine ramp up over ``rise``, constant
    over ``hold``, a 1−cosine ramp down over ``fall``.

    At its peak the gust is ``magnitude`` (>= 0) from ``direction``, plus an updraft
    ``vertical``: W = s(τ)(−magnitude (cos d, sin d, 0) − vertical e_z), s in [0, 1].

    With ``trigger="time"`` τ = t − ``onset`` (seconds, or t*), and the gust is uniform in
    space. With ``trigger="altitude"`` τ = ``onset`` − h, the distance descended below the
    onset altitude (metres, or L), and ``rise``, ``hold`` and ``fall`` are distances too
    (at the steady descent speed C0 a distance d takes d/C0): the gust is a layer in
    altitude, frozen in time, which each body meets as it descends through it.

    >>> import parastab as ps
    >>> g = ps.wind.CosineGust(3.0, 0.0, onset=100.0, rise=10.0, hold=5.0, fall=10.0,
    ...                        trigger="altitude")
    >>> g.profile([101.0, 95.0, 88.0, 50.0])[:, 0].round(12) + 0.0  # τ = -1, 5, 12, 50 m
    array([ 0. , -1.5, -3. ,  0. ])
    """

    magnitude: float
    direction: float
    onset: float
    rise: float
    hold: float
    fall: float
    vertical: float = 0.0
    trigger: Literal["time", "altitude"] = "time"

    def __post_init__(self) -> None:
        _set(
            self,
            magnitude=_nonnegative("magnitude", self.magnitude),
            direction=check_finite("direction", self.direction),
            onset=check_finite("onset", self.onset),
            rise=_nonnegative("rise", self.rise),
            hold=_nonnegative("hold", self.hold),
            fall=_nonnegative("fall", self.fall),
            vertical=check_finite("vertical", self.vertical),
            trigger=check_choice("trigger", self.trigger, ("time", "altitude")),
        )

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.cosine_gust(
            t,
            r,
            magnitude=self.magnitude,
            direction=self.direction,
            onset=self.onset,
            rise=self.rise,
            hold=self.hold,
            fall=self.fall,
            vertical=self.vertical,
            trigger=self.trigger,
        )

    def nondimensional(self, scales: Scales) -> CosineGust:
        unit = scales.time if self.trigger == "time" else scales.length
        return CosineGust(
            self.magnitude / scales.speed,
            self.direction,
            self.onset / unit,
            self.rise / unit,
            self.hold / unit,
            self.fall / unit,
            self.vertical / scales.speed,
            self.trigger,
        )

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": "cosine_gust",
                "magnitude": self.magnitude,
                "direction": self.direction,
                "onset": self.onset,
                "rise": self.rise,
                "hold": self.hold,
                "fall": self.fall,
                "vertical": self.vertical,
                "trigger": self.trigger,
            }
        ]


def _w20(value: object) -> float:
    if isinstance(value, str):
        name = check_choice("intensity", value, tuple(INTENSITIES))
        return INTENSITIES[name] * FOOT
    try:
        return _nonnegative("intensity", value)
    except ParameterError as error:
        raise ParameterError(
            f"{error}; or one of 'light', 'moderate', 'severe' (w20 = 25, 50, 75 ft/s)"
        ) from None


@dataclass(frozen=True, init=False)
class _Turbulence(WindPart):
    """Continuous turbulence, frozen in space, a function of altitude only (§5.1.6)."""

    turbulent: ClassVar[bool] = True
    form: ClassVar[_ref.Form]

    w20: float
    seed: int
    direction: float | None
    sigma: tuple[float, float, float] | None
    scale_length: tuple[float, float, float] | None
    lines: int
    foot: float

    def __init__(
        self,
        intensity: str | float = "moderate",
        *,
        seed: int = 0,
        direction: float | None = None,
        sigma: float | Sequence[float] | None = None,
        scale_length: float | Sequence[float] | None = None,
        lines: int = LINES,
        foot: float = FOOT,
    ) -> None:
        _set(
            self,
            w20=_w20(intensity),
            seed=check_int("seed", seed, minimum=0, maximum=2**64 - 1),
            direction=None if direction is None else check_finite("direction", direction),
            sigma=None if sigma is None else _vector("sigma", sigma, _nonnegative),
            scale_length=(
                None
                if scale_length is None
                else _vector("scale_length", scale_length, check_positive)
            ),
            lines=check_int("lines", lines, minimum=1, maximum=65536),
            foot=check_positive("foot", foot),
        )

    def _reseeded(self, seed: int) -> _Turbulence:
        """The same part with another ``seed`` (checked as the constructor checks it): a
        Monte Carlo sample's, without building the part anew."""
        part = copy.copy(self)
        _set(part, seed=check_int("seed", seed, minimum=0, maximum=2**64 - 1))
        return part

    @property
    def stationary(self) -> bool:
        """Whether σ and the scale lengths are fixed (the field is then statistically the
        same at every altitude)."""
        return self.sigma is not None and self.scale_length is not None

    @property
    def band(self) -> tuple[float, float]:
        """[Ω̂_min, Ω̂_max] = [1e-2, 1e2], the unit-scale frequencies of the lines (rad per
        scale length: a line Ω̂ has the wavelength 2π L_i(h)/Ω̂ at altitude h)."""
        return _ref.band()

    def _args(self) -> dict[str, Any]:
        return {
            "form": self.form,
            "seed": self.seed,
            "lines": self.lines,
            "w20": self.w20,
            "foot": self.foot,
            "sigma": self.sigma,
            "scale_length": self.scale_length,
        }

    def _velocity(self, t: Array, r: Array) -> Array:
        return _ref.turbulence(t, r, direction=self.direction, **self._args())

    def _altitudes(self, altitudes: ArrayLike) -> Array:
        h = check_real_array("altitudes", altitudes)
        if h.ndim != 1:
            raise ParameterError(f"altitudes has shape {h.shape}; it must be a 1-D array")
        return h

    def parameters(self, altitudes: ArrayLike) -> tuple[Array, Array]:
        """σ and the scale lengths L at each altitude, each (n, 3) for (u, v, w)."""
        h = self._altitudes(altitudes)
        sigma, length = _ref.low_altitude_parameters(h, w20=self.w20, foot=self.foot)
        if self.sigma is not None:
            sigma = np.broadcast_to(np.array(self.sigma), sigma.shape).copy()
        if self.scale_length is not None:
            length = np.broadcast_to(np.array(self.scale_length), length.shape).copy()
        return sigma, length

    def spectrum(self, omega: ArrayLike, *, altitude: float = 0.0) -> Array:
        """The target one-sided spectra Φ_u, Φ_v, Φ_w at spatial frequencies ``omega``
        (rad per length unit) and ``altitude`` → (…, 3); ∫₀^∞ Φ_i dΩ = σ_i²."""
        w = check_real_array("omega", omega)
        sigma, length = self.parameters([check_finite("altitude", altitude)])
        return np.stack(
            [_ref.spectrum(self.form, i, w, sigma[0, i], length[0, i]) for i in range(3)],
            axis=-1,
        )

    def line_variance(self, altitudes: ArrayLike) -> Array:
        """The variance the synthesis gives each component at each altitude,
        σ_i(h)² Σ_n â_i,n²/2 over the lines → (n, 3): σ² to rounding, since the unit
        amplitudes are normalised to Σ â²/2 = 1."""
        return _ref.line_variance(self._altitudes(altitudes), **self._args())

    def stretched(self, altitudes: ArrayLike) -> Array:
        """The stretched coordinate s_i(h) = ∫ dh/L_i of each component (in scale lengths,
        from 0 at h = 0 for a fixed scale length, at 10 ft for MIL-HDBK-1797's) → (n, 3);
        the field is W_i(h) = σ_i(h) ξ_i(s_i(h)) with ξ_i stationary in s_i."""
        return _ref.stretched(
            self._altitudes(altitudes), foot=self.foot, scale_length=self.scale_length
        )

    def nondimensional(self, scales: Scales) -> _Turbulence:
        return type(self)(
            self.w20 / scales.speed,
            seed=self.seed,
            direction=self.direction,
            sigma=None if self.sigma is None else tuple(s / scales.speed for s in self.sigma),
            scale_length=(
                None
                if self.scale_length is None
                else tuple(x / scales.length for x in self.scale_length)
            ),
            lines=self.lines,
            foot=self.foot / scales.length,
        )

    def _core_spec(self) -> list[dict[str, Any]]:
        return [
            {
                "kind": self.form,
                "seed": self.seed,
                "lines": self.lines,
                "w20": self.w20,
                "foot": self.foot,
                "sigma": None if self.sigma is None else list(self.sigma),
                "scale_length": None if self.scale_length is None else list(self.scale_length),
                "direction": self.direction,
            }
        ]


_TURBULENCE_DOC = """Continuous {title} turbulence (docs/theory.md §5.1.6).

    A field frozen in space that depends on altitude only (Taylor's hypothesis: the body
    drifts with the mean wind, so it moves through the air mass mostly vertically): per
    component u (along the mean wind, which blows from ``direction``; north when None), v
    (across it, to the right looking downwind) and w (down), W_i(h) = σ_i(h) ξ_i(s_i(h)):
    ξ_i is a unit-variance sum of ``lines`` random-phase cosines whose amplitudes follow the
    unit-scale {title} spectrum over [1e-2, 1e2] rad per scale length, and s_i(h) = ∫ dh/L_i
    counts scale lengths, so the local σ and scale length are σ_i(h) and L_i(h). The same
    ``seed`` gives the same field, bit for bit.

    Runs (``wind=`` of :func:`parastab.simulate`, :func:`parastab.simulate_batch`,
    :func:`parastab.monte_carlo`, :func:`parastab.rhs`, :func:`parastab.jacobian`,
    :func:`parastab.trim`, :func:`parastab.linearize`) evaluate it in the Rust core from a
    table within 5e-7 σ of this sum (``velocity``), the same in every path, at each body's
    own altitude. ``trim`` and ``linearize`` take the field as it is at the state's altitude
    (the relative equilibrium in the air there, as in a shear); for the mean-wind trim,
    pass the mean parts alone.

    Parameters
    ----------
    intensity : {{"light", "moderate", "severe"}} or float, default "moderate"
        MIL-HDBK-1797's low-altitude intensity: w20 = 25, 50 or 75 ft/s at 20 ft, or w20
        itself (>= 0, m/s). Then σ_w = 0.1 w20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4,
        L_w = h and L_u = L_v = h/(0.177 + 0.000823 h)^1.2 (h in ft, clamped to
        [10 ft, 1000 ft]).
    seed : int, default 0
        SplitMix64 seed, 0 <= seed < 2**64.
    direction : float or None
        Where the mean wind blows from (degrees): sets the u axis.
    sigma, scale_length : float or three floats (u, v, w), optional
        Fixed intensities (>= 0) and scale lengths (> 0) in place of MIL-HDBK-1797's; with
        both, the field is stationary.
    lines : int, default 128
        M, the number of spectral lines (1 to 65536), log-spaced over the band.
    foot : float, default 0.3048
        One foot in the part's length unit, for the MIL-HDBK-1797 formulas; set by
        :meth:`nondimensional`, leave it alone in SI.

    Examples
    --------
    >>> import parastab as ps
    >>> turb = ps.wind.{name}("moderate", seed=7)
    >>> turb.parameters([100 * 0.3048])[0].round(3)  # σ_u, σ_v, σ_w at 100 ft, m/s
    array([[2.615, 2.615, 1.524]])
    >>> w = turb.velocity(0.0, [[0.0, 0.0, -30.0], [5.0, 5.0, -30.0]])
    >>> bool((w[0] == w[1]).all())  # a function of altitude only
    True
    """


@dataclass(frozen=True, init=False)
class Dryden(_Turbulence):
    __doc__ = _TURBULENCE_DOC.format(title="Dryden", name="Dryden")
    form: ClassVar[_ref.Form] = "dryden"


@dataclass(frozen=True, init=False)
class VonKarman(_Turbulence):
    __doc__ = _TURBULENCE_DOC.format(title="von Kármán", name="VonKarman")
    form: ClassVar[_ref.Form] = "von_karman"
