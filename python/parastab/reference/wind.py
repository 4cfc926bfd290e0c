"""The wind fields of ``parastab.wind``, evaluated in pure Python (docs/theory.md §5.1).

This is the independent implementation that the Rust core's wind is checked against: plain
functions of the parameters (numbers, tuples), numpy-vectorised, with scipy's
``PchipInterpolator`` for a sounding and direct sums of cosines for turbulence. It never
imports the extension nor ``parastab.wind``; the parts of ``parastab.wind`` validate their
parameters and call these functions, which check nothing.

Conventions (§5.1.1). Earth axes are NED: x north, y east, z down, so the altitude is
h = −z. Directions are meteorological, in degrees: where the wind blows *from*, clockwise
from north, so a horizontal wind of speed s from d is −s (cos d, sin d, 0). A vertical speed
is positive *upward* (an updraft), so it enters the z component with a minus sign. Every
function works in its parameters' own units: SI, or the dimensionless units of the core
(speeds over C0, lengths over L, times over t* = L/C0).

Each field function takes ``t`` (array-like) and ``r`` (array (…, 3)), broadcast against
each other, and returns the velocity, shape ``broadcast(t.shape, r.shape[:-1]) + (3,)``.

>>> import numpy as np
>>> from parastab.reference import wind
>>> wind.uniform(0.0, np.zeros(3), speed=5.0, direction=90.0, vertical=0.0).round(12) + 0.0
array([ 0., -5.,  0.])
>>> wind.splitmix64(0, 1) == [0xE220A8397B1DCDAF]
True
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import PchipInterpolator

__all__ = [
    "FOOT",
    "LOW_ALTITUDE_RANGE_FT",
    "VON_KARMAN_A",
    "Lines",
    "band",
    "cosine_gust",
    "cosine_gust_shape",
    "horizontal",
    "line_variance",
    "logarithmic",
    "low_altitude_parameters",
    "power_law",
    "sounding",
    "spectral_lines",
    "spectrum",
    "splitmix64",
    "turbulence",
    "turbulence_axes",
    "uniform",
    "uniforms",
]

Array = NDArray[np.float64]
Form = Literal["dryden", "von_karman"]

#: One foot in metres (exact).
FOOT = 0.3048
#: The altitudes (ft) to which MIL-HDBK-1797's low-altitude scale lengths and intensities
#: are clamped.
LOW_ALTITUDE_RANGE_FT = (10.0, 1000.0)
#: The von Kármán constant a = Γ(1/3)/(√π Γ(5/6)) = 1.33898…, MIL-F-8785C's 1.339, the one
#: that makes ∫Φ dΩ = σ² exactly.
VON_KARMAN_A = math.gamma(1.0 / 3.0) / (math.sqrt(math.pi) * math.gamma(5.0 / 6.0))
#: Points evaluated at once by a turbulence sum (bounds the (points × lines) temporaries).
_CHUNK = 2048

_MASK = (1 << 64) - 1


# --- the random numbers ---------------------------------------------------------------------
def splitmix64(seed: int, count: int) -> list[int]:
    """The first ``count`` outputs of SplitMix64 (Steele, Lea & Flood 2014) from ``seed``.

    The state starts at ``seed`` and is advanced by 0x9E3779B97F4A7C15 before each output,
    which is then mixed (Stafford's variant 13), all modulo 2^64.
    """
    state = seed & _MASK
    out = []
    for _ in range(count):
        state = (state + 0x9E3779B97F4A7C15) & _MASK
        z = state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
        out.append(z ^ (z >> 31))
    return out


def uniforms(seed: int, count: int) -> Array:
    """SplitMix64's outputs mapped to [0, 1) as (x >> 11)·2⁻⁵³ (exact in double precision)."""
    return np.array([(x >> 11) * 2.0**-53 for x in splitmix64(seed, count)], dtype=np.float64)


# --- shared helpers -------------------------------------------------------------------------
def _points(t: ArrayLike, r: ArrayLike) -> tuple[Array, Array, tuple[int, ...]]:
    """``t`` and the altitude h = −z, broadcast to one shape, and that shape."""
    t_arr = np.asarray(t, dtype=np.float64)
    r_arr = np.asarray(r, dtype=np.float64)
    if r_arr.ndim == 0 or r_arr.shape[-1] != 3:
        raise ValueError(f"r must have shape (..., 3), got {r_arr.shape}")
    shape = np.broadcast_shapes(t_arr.shape, r_arr.shape[:-1])
    h = np.broadcast_to(-r_arr[..., 2], shape)
    return np.broadcast_to(t_arr, shape), h, shape


def horizontal(speed: ArrayLike, direction: ArrayLike) -> tuple[Array, Array]:
    """North and east components of a wind of ``speed`` from ``direction`` (degrees)."""
    d = np.radians(np.asarray(direction, dtype=np.float64))
    s = np.asarray(speed, dtype=np.float64)
    return -s * np.cos(d), -s * np.sin(d)


def _along(
    u: Array, direction: float, vertical: float | Array = 0.0, shape: tuple[int, ...] = ()
) -> Array:
    """The vector field u·(horizontal unit vector from ``direction``) − vertical·e_z."""
    north, east = horizontal(1.0, direction)
    out = np.empty((*shape, 3))
    out[..., 0] = u * north
    out[..., 1] = u * east
    out[..., 2] = 0.0 - np.asarray(vertical, dtype=np.float64)  # +0.0, not -0.0, for none
    return out


# --- mean winds -----------------------------------------------------------------------------
def uniform(
    t: ArrayLike, r: ArrayLike, *, speed: float, direction: float, vertical: float
) -> Array:
    """W = −speed (cos d, sin d, 0) − vertical e_z, everywhere and always."""
    _, _, shape = _points(t, r)
    return _along(np.full(shape, speed), direction, vertical, shape)


def power_law(
    t: ArrayLike, r: ArrayLike, *, speed_ref: float, h_ref: float, exponent: float, direction: float
) -> Array:
    """u(h) = speed_ref (h/h_ref)^exponent for h > 0, zero at and below the ground."""
    _, h, shape = _points(t, r)
    above = h > 0.0
    u = np.where(above, speed_ref * (np.where(above, h, h_ref) / h_ref) ** exponent, 0.0)
    return _along(u, direction, 0.0, shape)


def logarithmic(
    t: ArrayLike,
    r: ArrayLike,
    *,
    w20: float,
    roughness: float,
    direction: float,
    reference_height: float,
) -> Array:
    """u(h) = w20 ln(h/z0)/ln(h20/z0) for h > z0, zero for h ≤ z0 (MIL-HDBK-1797)."""
    _, h, shape = _points(t, r)
    above = h > roughness
    safe = np.where(above, h, reference_height)
    u = np.where(
        above, w20 * np.log(safe / roughness) / math.log(reference_height / roughness), 0.0
    )
    return _along(u, direction, 0.0, shape)


@lru_cache(maxsize=64)
def _pchips(
    altitude: tuple[float, ...], speed: tuple[float, ...], direction: tuple[float, ...]
) -> tuple[PchipInterpolator, PchipInterpolator]:
    north, east = horizontal(np.array(speed), np.array(direction))
    z = np.array(altitude)
    return PchipInterpolator(z, north, extrapolate=False), PchipInterpolator(
        z, east, extrapolate=False
    )


def sounding(
    t: ArrayLike,
    r: ArrayLike,
    *,
    altitude: Sequence[float],
    speed: Sequence[float],
    direction: Sequence[float],
) -> Array:
    """The north and east components of the table, each interpolated in altitude by scipy's
    PCHIP, held at the end rows' values outside the table; no vertical component."""
    _, h, shape = _points(t, r)
    north, east = _pchips(tuple(altitude), tuple(speed), tuple(direction))
    hc = np.clip(h, altitude[0], altitude[-1])
    out = np.zeros((*shape, 3))
    out[..., 0] = north(hc)
    out[..., 1] = east(hc)
    return out


def cosine_gust_shape(tau: ArrayLike, *, rise: float, hold: float, fall: float) -> Array:
    """JSBSim's cosine-gust shape s(τ) in [0, 1] (τ: time or distance since the onset).

    0 for τ ≤ 0; ½(1 − cos(π τ/rise)) for 0 < τ < rise; 1 for rise ≤ τ ≤ rise + hold;
    ½(1 + cos(π (τ − rise − hold)/fall)) for rise + hold < τ < rise + hold + fall; 0 after.
    A zero rise (fall) is a step up (down).
    """
    tau = np.asarray(tau, dtype=np.float64)
    top = rise + hold
    end = top + fall
    up = 0.5 * (1.0 - np.cos(np.pi * tau / (rise if rise > 0.0 else 1.0)))
    down = 0.5 * (1.0 + np.cos(np.pi * (tau - top) / (fall if fall > 0.0 else 1.0)))
    return np.asarray(
        np.select(
            [tau <= 0.0, tau < rise, tau <= top, tau < end],
            [np.zeros_like(tau), up, np.ones_like(tau), down],
            0.0,
        ),
        dtype=np.float64,
    )


def cosine_gust(
    t: ArrayLike,
    r: ArrayLike,
    *,
    magnitude: float,
    direction: float,
    onset: float,
    rise: float,
    hold: float,
    fall: float,
    vertical: float,
    trigger: Literal["time", "altitude"],
) -> Array:
    """s(τ)·(−magnitude (cos d, sin d, 0) − vertical e_z), with τ = t − onset (trigger
    "time") or τ = onset − h, the distance descended below the onset altitude ("altitude")."""
    tt, h, shape = _points(t, r)
    tau = tt - onset if trigger == "time" else onset - h
    s = cosine_gust_shape(tau, rise=rise, hold=hold, fall=fall)
    return _along(s * magnitude, direction, s * vertical, shape)


# --- turbulence -----------------------------------------------------------------------------
def low_altitude_parameters(h: ArrayLike, *, w20: float, foot: float) -> tuple[Array, Array]:
    """MIL-HDBK-1797's low-altitude σ and scale lengths L at altitude ``h``, each (…, 3)
    for (u, v, w), with h clamped to [10 ft, 1000 ft] and ``foot`` one foot in h's unit.

    σ_w = 0.1 w20, σ_u = σ_v = σ_w/(0.177 + 0.000823 h)^0.4, L_w = h,
    L_u = L_v = h/(0.177 + 0.000823 h)^1.2, h in feet inside the brackets.
    """
    lo, hi = LOW_ALTITUDE_RANGE_FT
    h_ft = np.clip(np.asarray(h, dtype=np.float64) / foot, lo, hi)
    base = 0.177 + 0.000823 * h_ft
    sigma_w = 0.1 * w20
    sigma_uv = sigma_w / base**0.4
    length_w = h_ft * foot
    length_uv = length_w / base**1.2
    sigma = np.stack([sigma_uv, sigma_uv, np.full_like(h_ft, sigma_w)], axis=-1)
    length = np.stack([length_uv, length_uv, length_w], axis=-1)
    return sigma, length


def spectrum(form: Form, component: int, omega: ArrayLike, sigma: ArrayLike, L: ArrayLike) -> Array:
    """The one-sided spatial spectrum Φ_i(Ω) (Ω in rad per unit length, ∫₀^∞ Φ dΩ = σ²).

    Dryden (MIL-F-8785C): Φ_u = σ² (2L/π)/(1 + (LΩ)²) and, for the lateral and vertical
    components (1, 2), Φ = σ² (L/π)(1 + 3(LΩ)²)/(1 + (LΩ)²)². Von Kármán:
    Φ_u = σ² (2L/π)/(1 + (aLΩ)²)^(5/6), Φ = σ² (L/π)(1 + (8/3)(aLΩ)²)/(1 + (aLΩ)²)^(11/6),
    a = :data:`VON_KARMAN_A`.
    """
    omega = np.asarray(omega, dtype=np.float64)
    s2 = np.asarray(sigma, dtype=np.float64) ** 2
    L = np.asarray(L, dtype=np.float64)
    if form == "dryden":
        x2 = (L * omega) ** 2
        if component == 0:
            return np.asarray(s2 * (2.0 * L / np.pi) / (1.0 + x2), dtype=np.float64)
        return np.asarray(s2 * (L / np.pi) * (1.0 + 3.0 * x2) / (1.0 + x2) ** 2, dtype=np.float64)
    x2 = (VON_KARMAN_A * L * omega) ** 2
    if component == 0:
        return np.asarray(s2 * (2.0 * L / np.pi) / (1.0 + x2) ** (5.0 / 6.0), dtype=np.float64)
    return np.asarray(
        s2 * (L / np.pi) * (1.0 + (8.0 / 3.0) * x2) / (1.0 + x2) ** (11.0 / 6.0), dtype=np.float64
    )


def band(scale_length: tuple[float, float, float] | None, foot: float) -> tuple[float, float]:
    """The spectral band [Ω_min, Ω_max] = [10⁻³/L_max, 10³/L_min] (rad per unit length).

    L_min and L_max are the smallest and largest scale lengths the field can use: the fixed
    ones, or MIL-HDBK-1797's over the clamped altitudes, 10 ft and 1000 ft (L_w at 10 ft and
    L_u = L_w at 1000 ft).
    """
    if scale_length is not None:
        lo, hi = min(scale_length), max(scale_length)
    else:
        lo, hi = LOW_ALTITUDE_RANGE_FT[0] * foot, LOW_ALTITUDE_RANGE_FT[1] * foot
    return 1e-3 / hi, 1e3 / lo


class Lines:
    """The M spectral lines of a seed: frequencies Ω_n, bin widths ΔΩ_n and phases φ_i,n.

    Draws 4M uniforms U_1…U_4M from SplitMix64(seed): U_1…U_M are the jitters ξ_n, then
    M phases each for u, v and w, φ = 2π U. With λ = ln Ω_min, Δλ = (ln Ω_max − λ)/M, the
    edges are e_k = exp(λ + k Δλ) (k = 0…M), the lines Ω_n = exp(λ + (n − 1 + ξ_n) Δλ) and
    ΔΩ_n = e_n − e_(n−1) (n = 1…M).
    """

    __slots__ = ("domega", "omega", "phase")

    def __init__(self, seed: int, lines: int, omega_min: float, omega_max: float) -> None:
        u = uniforms(seed, 4 * lines)
        lam = math.log(omega_min)
        dlam = (math.log(omega_max) - lam) / lines
        k = np.arange(lines + 1, dtype=np.float64)
        edges = np.exp(lam + k * dlam)
        self.omega: Array = np.exp(lam + (k[:-1] + u[:lines]) * dlam)
        self.domega: Array = np.diff(edges)
        self.phase: Array = 2.0 * np.pi * u[lines:].reshape(3, lines)
        for a in (self.omega, self.domega, self.phase):
            a.flags.writeable = False


@lru_cache(maxsize=64)
def spectral_lines(seed: int, lines: int, omega_min: float, omega_max: float) -> Lines:
    """The :class:`Lines` of a seed over [omega_min, omega_max] (cached)."""
    return Lines(seed, lines, omega_min, omega_max)


def turbulence_axes(direction: float | None) -> Array:
    """The unit vectors of u, v, w in Earth axes, as rows: u along the mean wind (the way it
    blows, from ``direction``; north when None), v = e_z × u, w = e_z (down)."""
    if direction is None:
        eu = np.array([1.0, 0.0, 0.0])
    else:
        north, east = horizontal(1.0, direction)
        eu = np.array([float(north), float(east), 0.0])
    return np.array([eu, [-eu[1], eu[0], 0.0], [0.0, 0.0, 1.0]])


def _parameters(
    h: Array,
    *,
    w20: float,
    foot: float,
    sigma: tuple[float, float, float] | None,
    scale_length: tuple[float, float, float] | None,
) -> tuple[Array, Array]:
    """σ and L, each (…, 3), at altitudes h: the fixed ones where given, else MIL's."""
    if sigma is None or scale_length is None:
        mil_sigma, mil_length = low_altitude_parameters(h, w20=w20, foot=foot)
    shape = (*h.shape, 3)
    s = np.broadcast_to(np.array(sigma), shape) if sigma is not None else mil_sigma
    L = np.broadcast_to(np.array(scale_length), shape) if scale_length is not None else mil_length
    return s, L


def line_variance(
    h: ArrayLike,
    *,
    form: Form,
    seed: int,
    lines: int,
    w20: float,
    foot: float,
    sigma: tuple[float, float, float] | None,
    scale_length: tuple[float, float, float] | None,
) -> Array:
    """Σ_n a_i,n(h)²/2 = Σ_n Φ_i(Ω_n) ΔΩ_n, the variance the synthesis gives each component
    at altitude h (…, 3), to compare with σ_i(h)²."""
    h_arr = np.asarray(h, dtype=np.float64)
    ln = spectral_lines(seed, lines, *band(scale_length, foot))
    s, L = _parameters(h_arr, w20=w20, foot=foot, sigma=sigma, scale_length=scale_length)
    out = np.empty((*h_arr.shape, 3))
    for i in range(3):
        phi = spectrum(form, i, ln.omega, s[..., i, None], L[..., i, None])
        out[..., i] = np.sum(phi * ln.domega, axis=-1)
    return out


def turbulence(
    t: ArrayLike,
    r: ArrayLike,
    *,
    form: Form,
    seed: int,
    lines: int,
    w20: float,
    foot: float,
    sigma: tuple[float, float, float] | None,
    scale_length: tuple[float, float, float] | None,
    direction: float | None,
) -> Array:
    """Frozen turbulence, a function of altitude h only (Taylor's hypothesis):
    W_i(h) = Σ_n a_i,n(h) cos(Ω_n h + φ_i,n), a_i,n = √(2 Φ_i(Ω_n; σ_i(h), L_i(h)) ΔΩ_n),
    for i = u, v, w along :func:`turbulence_axes`, summed over n = 1…M in order."""
    _, h, shape = _points(t, r)
    ln = spectral_lines(seed, lines, *band(scale_length, foot))
    flat = np.ascontiguousarray(h).reshape(-1)
    local = np.empty((flat.size, 3))
    fixed: list[Array] | None = None
    if sigma is not None and scale_length is not None:
        fixed = [
            np.sqrt(2.0 * spectrum(form, i, ln.omega, sigma[i], scale_length[i]) * ln.domega)
            for i in range(3)
        ]
    for start in range(0, flat.size, _CHUNK):
        hc = flat[start : start + _CHUNK]
        arg = hc[:, None] * ln.omega
        if fixed is None:
            s, L = _parameters(hc, w20=w20, foot=foot, sigma=sigma, scale_length=scale_length)
        for i in range(3):
            if fixed is not None:
                a = fixed[i]
            else:
                a = np.sqrt(
                    2.0 * spectrum(form, i, ln.omega, s[:, i, None], L[:, i, None]) * ln.domega
                )
            local[start : start + _CHUNK, i] = np.sum(a * np.cos(arg + ln.phase[i]), axis=-1)
    axes = turbulence_axes(direction)
    return (local @ axes).reshape((*shape, 3))
