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
    "BAND",
    "FOOT",
    "LINES",
    "LOW_ALTITUDE_RANGE_FT",
    "S_UV_1000",
    "S_W_1000",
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
    "stretched",
    "turbulence",
    "turbulence_axes",
    "uniform",
    "uniforms",
    "unit_amplitudes",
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
#: The band of the spectral lines, [Ω̂_min, Ω̂_max], in rad per scale length (§5.1.6).
BAND = (1e-2, 1e2)
#: The default number of lines M (32 per decade of the band).
LINES = 128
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
    """SplitMix64's outputs mapped to [0, 1) as (x >> 11)·2⁻⁵³ (exact in double precision).

    The k-th state is seed + k·γ mod 2^64, so the outputs are computed all at once in
    numpy's uint64 arithmetic, which wraps modulo 2^64 as the definition does: the same
    bits as :func:`splitmix64`, which the tests check.
    """
    k = np.arange(1, count + 1, dtype=np.uint64)
    z = np.uint64(seed) + k * np.uint64(0x9E3779B97F4A7C15)
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return np.asarray((z >> np.uint64(11)).astype(np.float64) * 2.0**-53, dtype=np.float64)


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
    a = :data:`VON_KARMAN_A`. With σ = L = 1 this is the unit-scale spectrum Φ̂_i(Ω̂).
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


# The handbook's u and v scale length in the stretched coordinate: with τ = ln(h/10 ft),
# dh/L_uv = (0.177 + 0.000823 h)^1.2 dτ = g(τ) dτ, g(τ) = (0.177 + 0.00823 e^τ)^1.2.
_G_BASE, _G_SLOPE = 0.177, 0.000823 * LOW_ALTITUDE_RANGE_FT[0]
#: Gauss–Legendre nodes and weights on [-1, 1] for ∫ g dτ. g is analytic except at the
#: branch points 0.177 + 0.00823 e^τ = 0, at Im τ = ±π; over τ in [0, ln 100] (half-length
#: 2.30) that is a Bernstein ellipse of ρ = 1.366 + √(1 + 1.366²) = 3.06, so 32 points
#: err by ~ρ⁻⁶⁴ ≈ 1e-31: the quadrature is exact to rounding (a few ulps of s ≤ 1.37).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(32)


def _g(tau: Array) -> Array:
    return np.asarray((_G_BASE + _G_SLOPE * np.exp(tau)) ** 1.2, dtype=np.float64)


def _s_uv_middle(tau: Array) -> Array:
    """∫₀^τ g dτ' for τ in [0, ln 100] (Gauss–Legendre, 32 points, exact to rounding)."""
    half = 0.5 * tau[..., None]
    return np.asarray(np.sum(_GL_W * _g(half * (_GL_X + 1.0)), axis=-1) * half[..., 0])


#: s_u = s_v at 1000 ft for MIL-HDBK-1797's scale lengths, ∫ dh/L_u from 10 ft (1.37109…).
S_UV_1000 = float(_s_uv_middle(np.array(math.log(100.0))))
#: s_w at 1000 ft, ln(1000 ft/10 ft).
S_W_1000 = math.log(100.0)


def stretched(
    h: ArrayLike, *, foot: float, scale_length: tuple[float, float, float] | None
) -> Array:
    """The stretched coordinate s_i(h) = ∫_{h0}^{h} dh'/L_i(h') of each component, (…, 3),
    in scale lengths (§5.1.6).

    A fixed scale length gives s = h/L (h0 = 0). MIL-HDBK-1797's (h0 = 10 ft, h in feet,
    L clamped with h to [10 ft, 1000 ft]): below 10 ft s = (h − 10)/L(10 ft); from 10 ft to
    1000 ft s_w = ln(h/10) in closed form and s_u = s_v = ∫ g dτ by Gauss–Legendre (exact
    to rounding, see ``_GL_X``); above 1000 ft s = s(1000 ft) + (h − 1000)/1000.
    """
    h_arr = np.asarray(h, dtype=np.float64)
    if scale_length is not None:
        return h_arr[..., None] / np.asarray(scale_length, dtype=np.float64)
    lo, hi = LOW_ALTITUDE_RANGE_FT
    h_ft = h_arr / foot
    mid = np.clip(h_ft, lo, hi)
    tau = np.log(mid / lo)
    l10_uv = lo / (_G_BASE + 0.000823 * lo) ** 1.2
    below, above = np.minimum(h_ft - lo, 0.0), np.maximum(h_ft - hi, 0.0)
    s_uv = below / l10_uv + _s_uv_middle(tau) + above / hi
    s_w = below / lo + tau + above / hi
    return np.stack([s_uv, s_uv, s_w], axis=-1)


def band() -> tuple[float, float]:
    """The band of the lines, [Ω̂_min, Ω̂_max] = [1e-2, 1e2] (rad per scale length): two
    decades either side of the spectra's knee at Ω̂ ≈ 1."""
    return BAND


class Lines:
    """The M spectral lines of a seed: unit-scale frequencies Ω̂_n, bin widths ΔΩ̂_n and
    phases φ_i,n.

    Draws 4M uniforms U_1…U_4M from SplitMix64(seed): U_1…U_M are the jitters ξ_n, then
    M phases each for u, v and w, φ = 2π U. With λ = ln Ω̂_min, Δλ = (ln Ω̂_max − λ)/M, the
    edges are e_k = exp(λ + k Δλ) (k = 0…M), the lines Ω̂_n = exp(λ + (n − 1 + ξ_n) Δλ) and
    ΔΩ̂_n = e_n − e_(n−1) (n = 1…M).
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


@lru_cache(maxsize=256)
def spectral_lines(seed: int, lines: int, omega_min: float, omega_max: float) -> Lines:
    """The :class:`Lines` of a seed over [omega_min, omega_max] (cached)."""
    return Lines(seed, lines, omega_min, omega_max)


def unit_amplitudes(form: Form, ln: Lines) -> Array:
    """â_i,n = √(2 Φ̂_i(Ω̂_n) ΔΩ̂_n / V_i), V_i = Σ_n Φ̂_i(Ω̂_n) ΔΩ̂_n, (3, M): normalised so
    that Σ_n â_i,n²/2 = 1 exactly, the unit variance of ξ_i."""
    out = np.empty((3, ln.omega.size))
    for i in range(3):
        power = spectrum(form, i, ln.omega, 1.0, 1.0) * ln.domega
        out[i] = np.sqrt(2.0 * power / power.sum())
    return out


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
    """σ_i(h)² Σ_n â_i,n²/2, the variance the synthesis gives each component at altitude h
    (…, 3), to compare with σ_i(h)² (equal to rounding: the amplitudes are normalised)."""
    h_arr = np.asarray(h, dtype=np.float64)
    a = unit_amplitudes(form, spectral_lines(seed, lines, *BAND))
    s, _ = _parameters(h_arr, w20=w20, foot=foot, sigma=sigma, scale_length=scale_length)
    return np.asarray(s**2 * (0.5 * np.sum(a**2, axis=-1)), dtype=np.float64)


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
    W_i(h) = σ_i(h) Σ_n â_i,n cos(Ω̂_n s_i(h) + φ_i,n), for i = u, v, w along
    :func:`turbulence_axes`, with s_i the :func:`stretched` coordinate and â the
    :func:`unit_amplitudes`, summed over n = 1…M in order."""
    _, h, shape = _points(t, r)
    ln = spectral_lines(seed, lines, *BAND)
    amp = unit_amplitudes(form, ln)
    flat = np.ascontiguousarray(h).reshape(-1)
    local = np.empty((flat.size, 3))
    for start in range(0, flat.size, _CHUNK):
        hc = flat[start : start + _CHUNK]
        s = stretched(hc, foot=foot, scale_length=scale_length)
        sig, _ = _parameters(hc, w20=w20, foot=foot, sigma=sigma, scale_length=scale_length)
        for i in range(3):
            arg = s[:, i, None] * ln.omega + ln.phase[i]
            local[start : start + _CHUNK, i] = sig[:, i] * np.sum(amp[i] * np.cos(arg), axis=-1)
    axes = turbulence_axes(direction)
    return (local @ axes).reshape((*shape, 3))
