"""The nonlinear parachute–riser–payload model, in pure Python (docs/theory.md §1, Eqs. 1–17).

This is the oracle for ``parastab-core``'s ``model`` module. It deliberately takes another
route through the algebra: where the core eliminates the riser force with one 3×3 solve,
this module solves for all 13 unknowns at once,

    (u1', v1', w1', p1', q1', u3', v3', w3', p3', q3', q2', p2', f),

from the ten dimensionless dynamic equations of docs/theory.md §1.7 (Eqs. 4, 6, 12) and
the three components of the differentiated velocity constraint (Eq. 8 differentiated,
docs/theory.md §1.8), as one 13×13 linear system (docs/theory.md §1.9).

State order (``STATE_NAMES``), all dimensionless (docs/theory.md §1.4–1.5), angles in
radians::

    u1 v1 w1 u3 v3 w3 p1 q1 p2 q2 p3 q3 psi1 th1 phi1 psi2 th2 phi2 psi3 th3 phi3 x y z

Formulation details a compiled twin must share
----------------------------------------------
*Air loads.* For air velocity (u, v, w) in body axes, s = hypot(u, v), c² = u² + v² + w²,
α = atan2(s, w). The lateral load is −fn·(u, v) with fn = (C_N(α)/α)·(α/s)·c², where

- if w > 0 and s² < 1e-8·w²: α/s = (1 − x² / 3 + x⁴ / 5) / w, x² = s²/w² (the series of
  atan(x)/x; the next term, x⁶/7 < 2e-25, is below rounding);
- else if s = 0: the lateral load is 0 (no lateral velocity, no direction to push);
- else: the lateral load is −C_N(α)·c²·(u/s, v/s), the same quantity written so that it
  cannot overflow when s is tiny and w ≤ 0.

The axial load is −C_T(α)·c².

*Exact equilibrium.* The reference state must give a right-hand side of exactly 0.0. With
the riser force written f = f0 + φ, f0 = C_T1(0) − r1g·CT0 (docs/theory.md §1.10), each force is
grouped into terms that vanish exactly there:

- axial loads as −[C_T(α)c² − C_T(0)], computed as −[(C_T(α) − C_T(0))c² + C_T(0)(c² − 1)];
- gravity along z as r_jg·CT0·(B33 − 1), the riser's as f0·(BR3 − 1) and f0·(BS3 − 1);
- what is left over is the constant imbalance of the payload axial equation,
  ε = (r1g + r3g)·CT0 − (C_T1(0) + rA·C_T3(0)), zero when CT0 was built as
  CT1 + rA·CT3 (the parachute's leftover, −C_T1(0) + r1g·CT0 + f0, is zero by the
  definition of f0).

In exact arithmetic this is the model of docs/theory.md §1.7 unchanged; the 13×13 system is then
solved for φ in place of f.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Final, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError, check_finite
from . import wind as _wind
from .aero import PreparedAero, prepare
from .params import lags

__all__ = [
    "LAGGED_STATE_NAMES",
    "LAG_STATE_NAMES",
    "N_DYNAMIC_STATES",
    "N_LAGGED_STATES",
    "N_STATES",
    "STATE_NAMES",
    "constraint_residual",
    "crossflow",
    "direction_cosines",
    "jacobian",
    "pitched_state",
    "reference_state",
    "rhs",
    "riser_force",
    "settled_state",
]

FloatArray = NDArray[np.float64]

STATE_NAMES: Final = (
    "u1", "v1", "w1", "u3", "v3", "w3",
    "p1", "q1", "p2", "q2", "p3", "q3",
    "psi1", "th1", "phi1", "psi2", "th2", "phi2", "psi3", "th3", "phi3",
    "x", "y", "z",
)  # fmt: skip
"""The 24 state names, in state-vector order."""

N_STATES: Final = 24
"""Length of the state vector: 21 integrated states plus the parachute CG position."""

N_DYNAMIC_STATES: Final = 21
"""The states the right-hand side depends on (all but x, y, z)."""

LAG_STATE_NAMES: Final = ("a1x", "a1y", "a3x", "a3y")
"""The first-order lag states ξ (docs/theory.md §5.2): the parachute's lagged crossflow,
then the payload's (at its centre of pressure)."""

LAGGED_STATE_NAMES: Final = STATE_NAMES + LAG_STATE_NAMES
"""The 28 state names of a run with first-order lags: ``STATE_NAMES``, then the lag states."""

N_LAGGED_STATES: Final = 28
"""Length of the state vector with first-order lags."""

#: A body's lagged crossflow ξ = (ξx, ξy), or None where the body is quasi-steady.
Crossflow = tuple[float, float] | None

# Below this value of (s/w)², α/s comes from its series (see the module docstring).
_SERIES_SWITCH: Final = 1e-8


class SystemLike(Protocol):
    """What the model reads from a system: ``parastab.System`` or ``ReferenceSystem``."""

    @property
    def dimensionless(self) -> Mapping[str, float]:
        """k1 i1 k3 i3 r1 r2 r3 r4 rA r1g r3g CT0 (docs/theory.md §1.4)."""
        ...

    @property
    def aero_parachute(self) -> Any:
        """The parachute's coefficient model."""
        ...

    @property
    def aero_payload(self) -> Any:
        """The payload's coefficient model."""
        ...


# --------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class _Model:
    """The numbers the right-hand side needs, read and checked once."""

    k1: float
    i1: float
    k3: float
    i3: float
    r1: float
    r2: float
    r3: float
    r4: float
    ra: float  # rA
    r1g: float
    r3g: float
    ct0: float  # CT0
    aero1: PreparedAero
    aero3: PreparedAero
    ct1_0: float
    ct3_0: float
    f0: float
    balance: float


_POSITIVE: Final = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "rA")
_ALL_KEYS: Final = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "r4", "rA", "r1g", "r3g", "CT0")


def _prepare(system: SystemLike) -> _Model:
    """Read the dimensionless set and the coefficient models of ``system``."""
    try:
        d = system.dimensionless
        aero_parachute = system.aero_parachute
        aero_payload = system.aero_payload
    except AttributeError as exc:
        raise ParameterError(
            f"system = {system!r} is not a system: it needs dimensionless, aero_parachute "
            "and aero_payload"
        ) from exc
    values: dict[str, float] = {}
    for key in _ALL_KEYS:
        if key not in d:
            raise ParameterError(f"system.dimensionless lacks {key!r}")
        value = float(d[key])
        if not math.isfinite(value):
            raise ParameterError(
                f"{key} = {value!r} is not finite; it must be a finite real number"
            )
        values[key] = value
    for key in _POSITIVE:
        # These divide or scale the inertia terms; zero makes the 13×13 system singular
        # (r2 = 0 is the degenerate riser of docs/theory.md §4.6).
        if not values[key] > 0.0:
            raise ParameterError(f"{key} = {values[key]!r} is out of range; it must be > 0")
    aero1 = prepare(aero_parachute)
    aero3 = prepare(aero_payload)
    ct1_0 = aero1.ct(0.0)
    ct3_0 = aero3.ct(0.0)
    v = values
    return _Model(
        k1=v["k1"],
        i1=v["i1"],
        k3=v["k3"],
        i3=v["i3"],
        r1=v["r1"],
        r2=v["r2"],
        r3=v["r3"],
        r4=v["r4"],
        ra=v["rA"],
        r1g=v["r1g"],
        r3g=v["r3g"],
        ct0=v["CT0"],
        aero1=aero1,
        aero3=aero3,
        ct1_0=ct1_0,
        ct3_0=ct3_0,
        f0=ct1_0 - v["r1g"] * v["CT0"],
        # The same operation order as CT0 = CT1 + rA·CT3, so ε is 0.0 for such a set.
        balance=(v["r1g"] + v["r3g"]) * v["CT0"] - (ct1_0 + v["rA"] * ct3_0),
    )


# --------------------------------------------------------------------------------------
# Kinematics


def _dcm(psi: float, theta: float, phi: float) -> FloatArray:
    cps, sps = math.cos(psi), math.sin(psi)
    cth, sth = math.cos(theta), math.sin(theta)
    cph, sph = math.cos(phi), math.sin(phi)
    return np.array(
        [
            [cth * cps, sph * sth * cps - cph * sps, cph * sth * cps + sph * sps],
            [cth * sps, sph * sth * sps + cph * cps, cph * sth * sps - sph * cps],
            [-sth, sph * cth, cph * cth],
        ]
    )


def direction_cosines(psi: float, theta: float, phi: float) -> FloatArray:
    """Direction-cosine matrix B, body axes to Earth axes (docs/theory.md §1.3, Eq. 2 corrected).

    Built from the Euler angles ψ (about z), θ (about y), φ (about x), in that order.

    Parameters
    ----------
    psi, theta, phi : float
        Euler angles, radians.

    Returns
    -------
    ndarray, shape (3, 3)
        B, so that a vector with body components v has Earth components B @ v.
    """
    return _dcm(float(psi), float(theta), float(phi))


def _euler_rates(p: float, q: float, theta: float, phi: float) -> tuple[float, float, float]:
    """(ψ', θ', φ') for body rates (p, q, 0), Eq. 3; singular at θ = ±90°."""
    sph, cph = math.sin(phi), math.cos(phi)
    cth = math.cos(theta)
    return q * sph / cth, q * cph, p + q * sph * math.sin(theta) / cth


# --------------------------------------------------------------------------------------
# Aerodynamics (Eqs. 15–17)


def _air_load(
    aero: PreparedAero, ct_0: float, u: float, v: float, w: float
) -> tuple[float, float, float]:
    """Air load per unit dynamic pressure and area: (Fx, Fy, Fz + C_T(0)).

    The axial component is returned shifted by C_T(0), so that it is exactly 0 in steady
    vertical descent; the caller adds the constant back where it cancels.
    """
    s2 = u * u + v * v
    w2 = w * w
    c2 = s2 + w2
    # √(u² + v²), not hypot: where u² + v² underflows (|u| < 1e-154) the lateral direction
    # is taken as undefined and the lateral load as zero, as in the Rust core.
    s = math.sqrt(s2)
    alpha = math.atan2(s, w)
    if w > 0.0 and s2 < _SERIES_SWITCH * w2:
        # α/s from the series of atan(x)/x, x = s/w: no 0/0 at s = 0.
        x2 = s2 / w2
        alpha_over_s = (1.0 - x2 / 3.0 + x2 * x2 / 5.0) / w
        fn = aero.cn_over_alpha(alpha) * alpha_over_s * c2
        fx, fy = -fn * u, -fn * v
    elif s == 0.0:
        fx = fy = 0.0
    else:
        fn_s = aero.cn(alpha) * c2
        fx, fy = -fn_s * (u / s), -fn_s * (v / s)
    # c² − 1 = s² + (w − 1)(w + 1), which is exactly 0 at w = 1, s = 0.
    dct = aero.ct(alpha) - ct_0
    fz_shifted = -(dct * c2 + ct_0 * (s2 + (w - 1.0) * (w + 1.0)))
    return fx, fy, fz_shifted


def _crossflow(u: float, v: float, w: float) -> tuple[float, float]:
    """χ = (u, v)/c, c² = u² + v² + w², zero where c = 0 (docs/theory.md §5.2)."""
    c = math.sqrt(u * u + v * v + w * w)
    if c == 0.0:
        return 0.0, 0.0
    return u / c, v / c


def _lagged_air_load(
    aero: PreparedAero, ct_0: float, u: float, v: float, w: float, xi: tuple[float, float]
) -> tuple[float, float, float]:
    """The air load of ``_air_load`` with the coefficients at the lagged angle
    (docs/theory.md §5.2): α_ξ = atan2(|ξ|, w/c), the lagged crossflow against the current
    axial flow; the lateral load −C_N(α_ξ)c² ξ/|ξ| (zero where ξ = 0), the axial −C_T(α_ξ)c².

    c² and the axes are the current ones; only the coefficients and the lateral direction
    are lagged. The same (Fx, Fy, Fz + C_T(0)) as ``_air_load``, exactly 0 in steady vertical
    descent with ξ = 0.
    """
    s2 = u * u + v * v
    c2 = s2 + w * w
    xi_x, xi_y = xi
    r = math.hypot(xi_x, xi_y)
    c = math.sqrt(c2)
    alpha = math.atan2(r, w / c if c > 0.0 else 0.0)
    if r == 0.0:
        fx = fy = 0.0
    elif w >= 0.0:
        # C_N/|ξ| as (C_N/α)(α/|ξ|), finite for r > 0.
        fn = aero.cn_over_alpha(alpha) * (alpha / r) * c2
        fx, fy = -fn * xi_x, -fn * xi_y
    else:
        fn_r = aero.cn(alpha) * c2
        fx, fy = -fn_r * (xi_x / r), -fn_r * (xi_y / r)
    dct = aero.ct(alpha) - ct_0
    fz_shifted = -(dct * c2 + ct_0 * (s2 + (w - 1.0) * (w + 1.0)))
    return fx, fy, fz_shifted


# --------------------------------------------------------------------------------------
# The 13×13 solve


@dataclass(frozen=True)
class _Solution:
    """The unknowns of one right-hand-side evaluation, plus what the caller reuses."""

    x: FloatArray  # u1' v1' w1' p1' q1' u3' v3' w3' p3' q3' q2' p2' φ
    b1: FloatArray
    b3: FloatArray
    f: float
    chi: tuple[float, float, float, float]  # χ1x χ1y χ3x χ3y, the current crossflow


def _state(y: ArrayLike, sizes: tuple[int, ...] = (N_STATES,)) -> FloatArray:
    arr = np.asarray(y, dtype=np.float64)
    if arr.ndim != 1 or arr.shape[0] not in sizes:
        expected = " or ".join(f"({n},)" for n in sizes)
        raise ParameterError(f"y has shape {arr.shape}; expected {expected}")
    return arr


# --------------------------------------------------------------------------------------
# Wind (docs/theory.md §5.1)

#: W(t, r) in Earth axes, dimensionless, at one time and one position (3,).
WindField = Callable[[float, FloatArray], FloatArray]


def _wind_units(system: object) -> tuple[float, float]:
    """(speed, length) of a wind's numbers for ``system``: (C0, L1 + L2 + L3) in SI for a
    system built from physical inputs, (1, 1) for any other (dimensionless numbers)."""
    c0 = getattr(system, "C0", None)
    if c0 is None:
        return 1.0, 1.0
    inputs = system.inputs  # type: ignore[attr-defined]
    return float(c0), float(inputs["L1"]) + float(inputs["L2"]) + float(inputs["L3"])


def _wind_parts(wind: object, speed: float, length: float) -> list[WindField]:
    """The fields of ``wind``'s parts (a ``parastab.wind`` part or sum, read by its class
    name and fields, not imported), each a function of (t*, r) in the core's units."""
    kind = type(wind).__name__
    time = length / speed
    p: Any = wind
    if kind == "Sum":
        return [f for part in p.parts for f in _wind_parts(part, speed, length)]
    if kind == "Uniform":
        return [
            lambda t, r: _wind.uniform(
                t, r, speed=p.speed / speed, direction=p.direction, vertical=p.vertical / speed
            )
        ]
    if kind == "PowerLaw":
        return [
            lambda t, r: _wind.power_law(
                t,
                r,
                speed_ref=p.speed_ref / speed,
                h_ref=p.h_ref / length,
                exponent=p.exponent,
                direction=p.direction,
            )
        ]
    if kind == "Logarithmic":
        return [
            lambda t, r: _wind.logarithmic(
                t,
                r,
                w20=p.w20 / speed,
                roughness=p.roughness / length,
                direction=p.direction,
                reference_height=p.reference_height / length,
            )
        ]
    if kind == "Sounding":
        altitude = tuple(a / length for a in p.altitude)
        speeds = tuple(s / speed for s in p.speed)
        return [
            lambda t, r: _wind.sounding(
                t, r, altitude=altitude, speed=speeds, direction=p.direction
            )
        ]
    if kind == "CosineGust":
        unit = time if p.trigger == "time" else length
        return [
            lambda t, r: _wind.cosine_gust(
                t,
                r,
                magnitude=p.magnitude / speed,
                direction=p.direction,
                onset=p.onset / unit,
                rise=p.rise / unit,
                hold=p.hold / unit,
                fall=p.fall / unit,
                vertical=p.vertical / speed,
                trigger=p.trigger,
            )
        ]
    if kind in ("Dryden", "VonKarman"):
        # The direct sum over the lines (§5.1.6), at full precision: what the core's table
        # approximates.
        return [
            lambda t, r: _wind.turbulence(
                t,
                r,
                form=p.form,
                seed=p.seed,
                lines=p.lines,
                w20=p.w20 / speed,
                foot=p.foot / length,
                sigma=None if p.sigma is None else tuple(s / speed for s in p.sigma),
                scale_length=(
                    None if p.scale_length is None else tuple(x / length for x in p.scale_length)
                ),
                direction=p.direction,
            )
        ]
    raise ParameterError(f"wind = {wind!r} is not a parastab.wind part")


def wind_field(system: object, wind: object) -> WindField | None:
    """``wind`` (a ``parastab.wind`` part or sum, or None) as a function W(t*, r) of the
    core's units for ``system``: SI numbers converted with C0 and L for a physical system,
    taken as dimensionless otherwise (docs/theory.md §5.1.1). None for no wind."""
    if wind is None:
        return None
    parts = _wind_parts(wind, *_wind_units(system))

    def field(t: float, r: FloatArray) -> FloatArray:
        out = np.zeros(3)
        for f in parts:
            out = out + f(t, r)
        return out

    return field


def _relative_velocities(
    m: _Model,
    y: FloatArray,
    t: float,
    wind: WindField | None,
    b1: FloatArray,
    b2: FloatArray,
    b3: FloatArray,
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """The velocities relative to the air, in body axes: the parachute's at its CG (where
    its force acts), the payload's at its centre of pressure, +r4 along z3 (§5.1)."""
    u1, v1, w1, u3, v3, w3 = (float(c) for c in y[:6])
    p3, q3 = float(y[10]), float(y[11])
    a1 = np.array([u1, v1, w1])
    a3 = np.array([u3 + m.r4 * q3, v3 - m.r4 * p3, w3])
    if wind is not None:
        x1 = np.array(y[21:24], dtype=np.float64)
        x3 = x1 + m.r1 * b1[:, 2] + m.r2 * b2[:, 2] + m.r3 * b3[:, 2]  # payload CG
        cp3 = x3 + m.r4 * b3[:, 2]
        a1 = a1 - b1.T @ wind(t, x1)
        a3 = a3 - b3.T @ wind(t, cp3)
    rel1 = (float(a1[0]), float(a1[1]), float(a1[2]))
    rel3 = (float(a3[0]), float(a3[1]), float(a3[2]))
    return rel1, rel3


_NO_ATTITUDE: Final = np.eye(3)


def _crossflows(
    m: _Model, y: FloatArray, t: float = 0.0, wind: WindField | None = None
) -> tuple[float, float, float, float]:
    """(χ1x, χ1y, χ3x, χ3y) at state ``y`` and time ``t`` (docs/theory.md §5.2)."""
    if wind is None:
        # Still air: the attitudes do not enter (the delay reads this at every step).
        b1 = b2 = b3 = _NO_ATTITUDE
    else:
        b1 = _dcm(float(y[12]), float(y[13]), float(y[14]))
        b2 = _dcm(float(y[15]), float(y[16]), float(y[17]))
        b3 = _dcm(float(y[18]), float(y[19]), float(y[20]))
    rel1, rel3 = _relative_velocities(m, y, t, wind, b1, b2, b3)
    return (*_crossflow(*rel1), *_crossflow(*rel3))


def _solve(
    m: _Model,
    y: FloatArray,
    t: float = 0.0,
    wind: WindField | None = None,
    xi1: Crossflow = None,
    xi3: Crossflow = None,
    frames: tuple[FloatArray, FloatArray, FloatArray] | None = None,
) -> _Solution:
    """The 13×13 solve at ``y``; ``xi1``/``xi3``, where given, are the lagged crossflows
    whose angle the coefficients of that body see (docs/theory.md §5.2); None: quasi-steady.
    ``frames``: the bodies' B1, B2, B3 (from quaternions, ``parastab.reference.quaternion``)
    instead of those of ``y``'s Euler angles."""
    (u1, v1, w1, u3, v3, w3, p1, q1, p2, q2, p3, q3) = (float(c) for c in y[:12])
    if frames is None:
        psi1, th1, phi1, psi2, th2, phi2, psi3, th3, phi3 = (float(c) for c in y[12:21])
        b1 = _dcm(psi1, th1, phi1)
        b2 = _dcm(psi2, th2, phi2)
        b3 = _dcm(psi3, th3, phi3)
    else:
        b1, b2, b3 = frames
    riser_axis = b2[:, 2]
    br = b1.T @ riser_axis  # Eq. 5
    bs = b3.T @ riser_axis  # Eq. 7

    rel1, rel3 = _relative_velocities(m, y, t, wind, b1, b2, b3)
    if xi1 is None:
        fa1x, fa1y, fa1z = _air_load(m.aero1, m.ct1_0, *rel1)
    else:
        fa1x, fa1y, fa1z = _lagged_air_load(m.aero1, m.ct1_0, *rel1, xi1)
    if xi3 is None:
        fa3x, fa3y, fa3z = _air_load(m.aero3, m.ct3_0, *rel3)
    else:
        fa3x, fa3y, fa3z = _lagged_air_load(m.aero3, m.ct3_0, *rel3, xi3)

    mass1 = m.k1 * m.r1
    inertia1 = m.i1 * m.r1 * m.r1
    mass3 = m.k3 * m.r3 * m.ra
    inertia3 = m.i3 * m.r3**3 * m.ra
    g1 = m.r1g * m.ct0
    g3 = m.r3g * m.ct0
    f0 = m.f0

    a = np.zeros((13, 13))
    rhs = np.zeros(13)
    # Unknown columns: 0 u1' 1 v1' 2 w1' 3 p1' 4 q1' 5 u3' 6 v3' 7 w3' 8 p3' 9 q3'
    # 10 q2' 11 p2' 12 φ = f − f0.
    # Parachute, Eqs. 12a, 12b, 4c, 12c, 12d (docs/theory.md §1.7).
    a[0, 0] = mass1
    a[0, 12] = -br[0]
    rhs[0] = fa1x + g1 * b1[2, 0] + f0 * br[0] - mass1 * q1 * w1
    a[1, 1] = mass1
    a[1, 12] = -br[1]
    rhs[1] = fa1y + g1 * b1[2, 1] + f0 * br[1] + mass1 * p1 * w1
    a[2, 2] = mass1
    a[2, 12] = -br[2]
    rhs[2] = fa1z + g1 * (b1[2, 2] - 1.0) + f0 * (br[2] - 1.0) - mass1 * (p1 * v1 - q1 * u1)
    a[3, 3] = inertia1
    a[3, 12] = br[1]
    rhs[3] = -f0 * br[1]
    a[4, 4] = inertia1
    a[4, 12] = -br[0]
    rhs[4] = f0 * br[0]
    # Payload, Eqs. 12e–i (12f with +p3 w3 and 12g with B_S3: docs/theory.md §3.3, §3.4).
    a[5, 5] = mass3
    a[5, 12] = bs[0]
    rhs[5] = m.ra * fa3x + g3 * b3[2, 0] - f0 * bs[0] - mass3 * q3 * w3
    a[6, 6] = mass3
    a[6, 12] = bs[1]
    rhs[6] = m.ra * fa3y + g3 * b3[2, 1] - f0 * bs[1] + mass3 * p3 * w3
    a[7, 7] = mass3
    a[7, 12] = bs[2]
    rhs[7] = (
        m.ra * fa3z
        + g3 * (b3[2, 2] - 1.0)
        - f0 * (bs[2] - 1.0)
        + m.balance
        - mass3 * (p3 * v3 - q3 * u3)
    )
    a[8, 8] = inertia3
    a[8, 12] = m.r3 * bs[1]
    rhs[8] = -m.r3 * f0 * bs[1] - m.r4 * m.ra * fa3y
    a[9, 9] = inertia3
    a[9, 12] = -m.r3 * bs[0]
    rhs[9] = m.r3 * f0 * bs[0] + m.r4 * m.ra * fa3x
    # Differentiated riser constraint (docs/theory.md §1.8), Earth axes:
    #   B³(u3' − r3 q3', v3' + r3 p3', w3') − B¹(u1' + r1 q1', v1' − r1 p1', w1')
    #   − B²(r2 q2', −r2 p2', 0) = B²(0, 0, −r2(p2² + q2²)) − B³(ω3×a3) + B¹(ω1×a1).
    c = slice(10, 13)
    a[c, 0] = -b1[:, 0]
    a[c, 1] = -b1[:, 1]
    a[c, 2] = -b1[:, 2]
    a[c, 3] = m.r1 * b1[:, 1]
    a[c, 4] = -m.r1 * b1[:, 0]
    a[c, 5] = b3[:, 0]
    a[c, 6] = b3[:, 1]
    a[c, 7] = b3[:, 2]
    a[c, 8] = m.r3 * b3[:, 1]
    a[c, 9] = -m.r3 * b3[:, 0]
    a[c, 10] = -m.r2 * b2[:, 0]
    a[c, 11] = m.r2 * b2[:, 1]
    a1x, a1y, a1z = u1 + m.r1 * q1, v1 - m.r1 * p1, w1
    a3x, a3y, a3z = u3 - m.r3 * q3, v3 + m.r3 * p3, w3
    # ω × a for ω = (p, q, 0).
    w1a1 = np.array([q1 * a1z, -p1 * a1z, p1 * a1y - q1 * a1x])
    w3a3 = np.array([q3 * a3z, -p3 * a3z, p3 * a3y - q3 * a3x])
    rhs[c] = b2[:, 2] * (-m.r2 * (p2 * p2 + q2 * q2)) - b3 @ w3a3 + b1 @ w1a1

    try:
        x: FloatArray = np.linalg.solve(a, rhs).astype(np.float64, copy=False)
    except np.linalg.LinAlgError as exc:
        raise ParameterError(
            "the 13×13 system of the right-hand side is singular at this state"
        ) from exc
    chi = (*_crossflow(*rel1), *_crossflow(*rel3))
    return _Solution(x=x, b1=b1, b3=b3, f=f0 + float(x[12]), chi=chi)


def _rhs(
    m: _Model,
    y: FloatArray,
    t: float = 0.0,
    wind: WindField | None = None,
    xi1: Crossflow = None,
    xi3: Crossflow = None,
) -> FloatArray:
    """dy/dt* of the 24 states; ``xi1``/``xi3`` as for ``_solve``."""
    return _derivative(y, _solve(m, y, t, wind, xi1, xi3))


def _derivative(y: FloatArray, sol: _Solution) -> FloatArray:
    """dy/dt* of the 24 states from the solve at ``y``."""
    x = sol.x
    u1, v1, w1 = float(y[0]), float(y[1]), float(y[2])
    p1, q1, p2, q2, p3, q3 = (float(c) for c in y[6:12])
    out = np.empty(N_STATES)
    out[0:3] = x[0:3]
    out[3:6] = x[5:8]
    out[6] = x[3]  # p1'
    out[7] = x[4]  # q1'
    out[8] = x[11]  # p2'
    out[9] = x[10]  # q2'
    out[10] = x[8]  # p3'
    out[11] = x[9]  # q3'
    out[12:15] = _euler_rates(p1, q1, float(y[13]), float(y[14]))
    out[15:18] = _euler_rates(p2, q2, float(y[16]), float(y[17]))
    out[18:21] = _euler_rates(p3, q3, float(y[19]), float(y[20]))
    out[21:24] = sol.b1 @ np.array([u1, v1, w1])  # Eq. 1
    return out


def _constraint_residual(m: _Model, y: FloatArray) -> FloatArray:
    u1, v1, w1, u3, v3, w3, p1, q1, p2, q2, p3, q3 = (float(c) for c in y[:12])
    b1 = _dcm(float(y[12]), float(y[13]), float(y[14]))
    b2 = _dcm(float(y[15]), float(y[16]), float(y[17]))
    b3 = _dcm(float(y[18]), float(y[19]), float(y[20]))
    riser = b2 @ np.array([m.r2 * q2, -m.r2 * p2, 0.0])
    a3 = b3 @ np.array([u3 - m.r3 * q3, v3 + m.r3 * p3, w3])
    a1 = b1 @ np.array([u1 + m.r1 * q1, v1 - m.r1 * p1, w1])
    out: FloatArray = riser - (a3 - a1)
    return out


# --------------------------------------------------------------------------------------
# Equivalent time lag (docs/theory.md §5.2)


def _lag_inputs(y: FloatArray, taus: tuple[float, float]) -> tuple[Crossflow, Crossflow]:
    """The lagged crossflows a 28-state ``y`` feeds to the forces: its lag states for a
    lagged body, None (the current χ, bit for bit the quasi-steady path) where τj = 0."""
    xi1 = (float(y[24]), float(y[25])) if taus[0] > 0.0 else None
    xi3 = (float(y[26]), float(y[27])) if taus[1] > 0.0 else None
    return xi1, xi3


def _lag_derivative(y: FloatArray, sol: _Solution, taus: tuple[float, float]) -> FloatArray:
    """dy/dt* of a 28-state ``y``: the 24 states', then τj ξj' = χj − ξj, or 0 where τj = 0."""
    out = np.zeros(N_LAGGED_STATES)
    out[:N_STATES] = _derivative(y, sol)
    for k, tau in enumerate(taus):
        if tau > 0.0:
            for i in (2 * k, 2 * k + 1):
                out[N_STATES + i] = (sol.chi[i] - float(y[N_STATES + i])) / tau
    return out


def _lag_rhs(
    m: _Model,
    y: FloatArray,
    taus: tuple[float, float],
    t: float = 0.0,
    wind: WindField | None = None,
) -> FloatArray:
    """dy/dt* of the 28-state model with first-order lags τ = (τ1, τ3)."""
    return _lag_derivative(y, _solve(m, y, t, wind, *_lag_inputs(y, taus)), taus)


def _delay_inputs(xi: ArrayLike, taus: tuple[float, float]) -> tuple[Crossflow, Crossflow]:
    """The lagged crossflows a given ξ = (ξ1x, ξ1y, ξ3x, ξ3y) feeds to the forces (delay)."""
    arr = np.asarray(xi, dtype=np.float64)
    if arr.shape != (4,) or not np.all(np.isfinite(arr)):
        raise ParameterError(
            f"xi = {xi!r} must be 4 finite numbers (ξ1x, ξ1y, ξ3x, ξ3y), shape (4,)"
        )
    xi1 = (float(arr[0]), float(arr[1])) if taus[0] > 0.0 else None
    xi3 = (float(arr[2]), float(arr[3])) if taus[1] > 0.0 else None
    return xi1, xi3


def _lagged_solve(
    system: SystemLike,
    m: _Model,
    y: ArrayLike,
    t: float,
    wind: WindField | None,
    xi: ArrayLike | None,
) -> tuple[FloatArray, _Solution, tuple[float, float], bool]:
    """The solve at ``y`` as the public functions read it: (y, solution, τ, first order).

    - 24 states, no ``xi``: quasi-steady; a system with a lag is refused, so that no path
      ignores it silently.
    - 28 states: first-order lags from the system (its lag form must be "first_order").
    - 24 states and ``xi``: the lagged crossflows of a delay, ξj(t) = χj(t − τj), given.
    """
    tau1, tau3, form = lags(system)
    taus = (tau1, tau3)
    lagged = tau1 > 0.0 or tau3 > 0.0
    arr = _state(y, (N_STATES, N_LAGGED_STATES))
    if arr.shape[0] == N_LAGGED_STATES:
        if xi is not None:
            raise ParameterError("xi is for a 24-state y (a delay); a 28-state y carries its lags")
        if lagged and form != "first_order":
            raise ParameterError(
                f"y has 28 states (first-order lag states) but the system's lag = {form!r}; "
                "a delay takes a 24-state y and xi"
            )
        return arr, _solve(m, arr, t, wind, *_lag_inputs(arr, taus)), taus, True
    if xi is not None:
        return arr, _solve(m, arr, t, wind, *_delay_inputs(xi, taus)), taus, False
    if lagged:
        raise ParameterError(
            f"tau1 = {tau1!r}, tau3 = {tau3!r} (lag = {form!r}): a lagged system needs a "
            "28-state y (first order) or xi (delay)"
        )
    return arr, _solve(m, arr, t, wind), taus, False


# --------------------------------------------------------------------------------------
# Public functions


def reference_state(system: SystemLike) -> FloatArray:
    """Steady vertical descent: w1 = w3 = 1, every other state 0 (docs/theory.md §1.10).

    Parameters
    ----------
    system : System or ReferenceSystem
        The system; its parameters do not enter the state, but are checked.

    Returns
    -------
    ndarray, shape (24,)
        The state vector, in ``STATE_NAMES`` order.
    """
    _prepare(system)
    y = np.zeros(N_STATES)
    y[STATE_NAMES.index("w1")] = 1.0
    y[STATE_NAMES.index("w3")] = 1.0
    return y


def pitched_state(system: SystemLike, degrees: float) -> FloatArray:
    """All three bodies pitched by θ0, velocity still vertical (docs/theory.md §2.7 item 6).

    θ1 = θ2 = θ3 = θ0, u1 = u3 = −sin θ0, w1 = w3 = cos θ0, every other state 0, so that
    the Earth velocity is (0, 0, 1) and the riser constraint holds exactly.

    Parameters
    ----------
    system : System or ReferenceSystem
        The system; its parameters do not enter the state, but are checked.
    degrees : float
        The pitch θ0, in degrees, with |θ0| < 90.

    Returns
    -------
    ndarray, shape (24,)
        The state vector, in ``STATE_NAMES`` order.

    Raises
    ------
    ParameterError
        If ``degrees`` is not finite or |degrees| >= 90.
    """
    deg = check_finite("degrees", degrees)
    if not abs(deg) < 90.0:
        raise ParameterError(
            f"degrees = {deg!r} is out of range; the pitch must satisfy |degrees| < 90"
        )
    y = reference_state(system)
    theta = math.radians(deg)
    for body in ("1", "3"):
        y[STATE_NAMES.index("u" + body)] = -math.sin(theta)
        y[STATE_NAMES.index("w" + body)] = math.cos(theta)
    for body in ("1", "2", "3"):
        y[STATE_NAMES.index("th" + body)] = theta
    return y


def rhs(
    system: SystemLike,
    y: ArrayLike,
    *,
    t: float = 0.0,
    wind: object = None,
    xi: ArrayLike | None = None,
) -> FloatArray:
    """The right-hand side dy/dt* of the model (docs/theory.md §1.7, lags §5.2).

    The ten dynamic equations (Eqs. 11–12) and the differentiated riser constraint
    (Eq. 8, docs/theory.md §1.8) are solved together for the accelerations and the riser force;
    the Euler rates follow Eq. 3 and the parachute position Eq. 1.

    With lags (the system's ``tau1``, ``tau3`` and ``lag``), the coefficients of a lagged body
    are taken at the angle of its lagged crossflow ξ, the force's lateral direction is ξ's,
    and c² and the axes are the current ones (docs/theory.md §5.2). A body with τj = 0 is
    quasi-steady, bit for bit the path without lag.

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,) or (28,)
        The state: 24 in ``STATE_NAMES`` order (quasi-steady, or a delay with ``xi``), or 28
        in ``LAGGED_STATE_NAMES`` order for first-order lags.
    t : float, default 0
        The time t* (a gust triggered by time depends on it).
    wind : parastab.wind part, optional
        The air (docs/theory.md §5.1), evaluated by :mod:`parastab.reference.wind` at the
        parachute CG and the payload's centre of pressure; SI numbers for a system with
        C0 (``System.from_physical``), dimensionless for any other. None: still air.
    xi : array_like, shape (4,), optional
        For a delay: the lagged crossflows (ξ1x, ξ1y, ξ3x, ξ3y) = χ(t − τ), of which a body
        with τj = 0 ignores its pair (it uses the current χ).

    Returns
    -------
    ndarray, shape (24,) or (28,)
        dy/dt*, as long as ``y``; the lag states' τj ξj' = χj − ξj (0 where τj = 0). At
        ``reference_state(system)`` (settled, for 28 states) the first 21 entries and the
        lag entries are exactly 0.0 and (x, y, z)' = (0, 0, 1), provided
        CT0 = CT1(0) + rA·CT3(0) holds in floating point as computed (otherwise they are of
        the order of the rounding of CT0).

    Raises
    ------
    ParameterError
        If ``y`` has the wrong shape, the system is degenerate, or a lagged system is given
        a 24-state ``y`` without ``xi``.

    Examples
    --------
    >>> from parastab.reference import paper_sample, reference_state, rhs, settled_state
    >>> s = paper_sample(tau1=0.6)
    >>> dy = rhs(s, settled_state(s, reference_state(s)))
    >>> dy.shape, float(abs(dy[:21]).max()), float(abs(dy[24:]).max())
    ((28,), 0.0, 0.0)
    """
    m = _prepare(system)
    arr, sol, taus, first_order = _lagged_solve(
        system, m, y, check_finite("t", t), wind_field(system, wind), xi
    )
    return _lag_derivative(arr, sol, taus) if first_order else _derivative(arr, sol)


def riser_force(
    system: SystemLike,
    y: ArrayLike,
    *,
    t: float = 0.0,
    wind: object = None,
    xi: ArrayLike | None = None,
) -> float:
    """The dimensionless riser tension f = F2 / (½ρC0²A1) (docs/theory.md §1.4).

    Negative f means the rigid connector is pushing; a real riser would be slack.

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,) or (28,)
        The state, as :func:`rhs` takes it.
    t, wind, xi
        As for :func:`rhs`.

    Returns
    -------
    float
        f; C_T1(0) − r1g·CT0 in steady vertical descent.
    """
    m = _prepare(system)
    return _lagged_solve(system, m, y, check_finite("t", t), wind_field(system, wind), xi)[1].f


def crossflow(
    system: SystemLike, y: ArrayLike, *, t: float = 0.0, wind: object = None
) -> FloatArray:
    """The crossflows χ = (u, v)/c of both bodies (docs/theory.md §5.2).

    (u, v, w) is the body's velocity relative to the air at its centre of pressure (the
    parachute's CG, the payload's +r4 along z3), in its own axes, c its length; χ = 0 where
    c = 0, and |χ| = sin α.

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,) or (28,)
        The state (lag states, if any, are not read).
    t, wind
        As for :func:`rhs`.

    Returns
    -------
    ndarray, shape (4,)
        (χ1x, χ1y, χ3x, χ3y).

    Examples
    --------
    >>> from parastab.reference import crossflow, paper_sample, pitched_state
    >>> s = paper_sample()
    >>> [round(float(c), 12) for c in crossflow(s, pitched_state(s, 30.0))]
    [-0.5, 0.0, -0.5, 0.0]
    """
    m = _prepare(system)
    arr = _state(y, (N_STATES, N_LAGGED_STATES))
    return np.array(_crossflows(m, arr, check_finite("t", t), wind_field(system, wind)))


def settled_state(
    system: SystemLike, y: ArrayLike, *, t: float = 0.0, wind: object = None
) -> FloatArray:
    """A 24-state ``y`` with its four lag states settled, ξ = χ(y) (docs/theory.md §5.2).

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,)
        The state, in ``STATE_NAMES`` order.
    t, wind
        As for :func:`rhs`.

    Returns
    -------
    ndarray, shape (28,)
        ``y`` followed by :func:`crossflow`, in ``LAGGED_STATE_NAMES`` order.
    """
    arr = _state(y)
    return np.concatenate([arr, crossflow(system, arr, t=t, wind=wind)])


def constraint_residual(system: SystemLike, y: ArrayLike) -> FloatArray:
    """Residual of the velocity-form riser constraint (Eq. 8, dimensionless, docs/theory.md §1.8).

    B²(r2 q2, −r2 p2, 0) − [B³(u3 − r3 q3, v3 + r3 p3, w3) − B¹(u1 + r1 q1, v1 − r1 p1, w1)].

    The right-hand side enforces only its time derivative, so this stays constant up to
    integration error (docs/theory.md §4.5).

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,) or (28,)
        The state (lag states, if any, are not read).

    Returns
    -------
    ndarray, shape (3,)
        The residual, in Earth axes.
    """
    return _constraint_residual(_prepare(system), _state(y, (N_STATES, N_LAGGED_STATES)))


def jacobian(system: SystemLike, y: ArrayLike) -> FloatArray:
    """∂(rhs)/∂y for the dynamic states, by finite differences.

    Central differences with step h_j = 2⁻¹²·max(1, |y_j|), Richardson-extrapolated from h
    and h/2: the truncation error is O(h⁴) ≈ 4e-15 times the fifth derivative and the
    rounding error about 1e-16·|rhs terms|/h ≈ 5e-13·|rhs terms|, so entries are good to
    about 1e-12 relative (at the paper's sample the eigenvalues agree with the linear
    analysis to 1e-13).

    Parameters
    ----------
    system : System or ReferenceSystem
        The system.
    y : array_like, shape (24,) or (28,)
        The state: 24 for a quasi-steady system, 28 (``LAGGED_STATE_NAMES``) for
        first-order lags.

    Returns
    -------
    ndarray, shape (21, 21) or (25, 25)
        J[i, j] = ∂ rhs_i / ∂ y_j over the dynamic states: the first 21, then for 28 states
        the four lag states (x, y, z do not enter the right-hand side).
    """
    m = _prepare(system)
    y0 = _state(y, (N_STATES, N_LAGGED_STATES)).copy()
    if y0.shape[0] == N_STATES:
        _lagged_solve(system, m, y0, 0.0, None, None)  # refuses a lagged system

        def f(z: FloatArray) -> FloatArray:
            return _rhs(m, z)

        dynamic = list(range(N_DYNAMIC_STATES))
    else:
        taus = _lagged_solve(system, m, y0, 0.0, None, None)[2]

        def f(z: FloatArray) -> FloatArray:
            return _lag_rhs(m, z, taus)

        dynamic = [*range(N_DYNAMIC_STATES), *range(N_STATES, N_LAGGED_STATES)]
    n = len(dynamic)
    jac = np.empty((n, n))
    for col, j in enumerate(dynamic):
        h = 2.0**-12 * max(1.0, abs(float(y0[j])))

        def diff(step: float, j: int = j) -> FloatArray:
            yp = y0.copy()
            ym = y0.copy()
            yp[j] += step
            ym[j] -= step
            # Divide by the step actually taken, which rounding may have changed.
            d: FloatArray = (f(yp)[dynamic] - f(ym)[dynamic]) / (yp[j] - ym[j])
            return d

        jac[:, col] = (4.0 * diff(0.5 * h) - diff(h)) / 3.0
    return jac
