"""The wind models of issue 15 (docs/theory.md §5.1): values, sums, units, turbulence
statistics, reproducibility and validation. Everything here is the pure-Python reference
(``parastab.reference.wind``) behind ``ps.wind``; the core's wind is checked against it."""

from __future__ import annotations

import itertools
import math
import pickle
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import integrate, signal
from scipy.interpolate import PchipInterpolator

import parastab as ps
from parastab.reference import wind as ref

from .strategies import PHYSICAL

W = ps.wind
FT = 0.3048


def at(*altitudes: float) -> np.ndarray:
    """Positions straight below the origin's column at these altitudes (z = −h)."""
    r = np.zeros((len(altitudes), 3))
    r[:, 2] = -np.asarray(altitudes)
    return r


# --- mean winds against hand-computed values ---------------------------------------------------
# Tolerances: each value is a handful of correctly rounded operations (cos, sin, log, pow) on
# numbers of order 10, so 1e-12 absolute (or relative) is many ulps of headroom; cos(90°)
# is 6e-17, not 0, which is why absolute tolerances are used where a component is "zero".


def test_uniform_directions_are_meteorological() -> None:
    # From the north: blows south. From the east (90°): blows west. From the south-west:
    # blows north-east. The vertical speed is an updraft, so z (down) gets its negative.
    assert_allclose(W.Uniform(10.0).velocity(0.0, at(5.0)), [[-10.0, 0.0, 0.0]], atol=1e-12)
    assert_allclose(W.Uniform(10.0, 90.0).velocity(0.0, at(5.0)), [[0, -10.0, 0]], atol=1e-12)
    v = W.Uniform(4.0, 225.0, vertical=1.5).velocity(0.0, at(5.0))
    assert_allclose(v, [[4 / math.sqrt(2), 4 / math.sqrt(2), -1.5]], atol=1e-12)
    # The same everywhere and always, broadcast over t and r.
    v = W.Uniform(3.0, 30.0).velocity(np.array([[0.0], [7.0]]), np.zeros((4, 3)))
    assert v.shape == (2, 4, 3)
    assert np.all(v == v[0, 0])


def test_power_law_formula() -> None:
    p = W.PowerLaw(10.0, h_ref=10.0, exponent=1 / 7, direction=0.0)
    h = np.array([80.0, 10.0, 2.5, 0.0, -3.0])
    expected = np.where(h > 0, 10.0 * (np.maximum(h, 1e-300) / 10.0) ** (1 / 7), 0.0)
    assert_allclose(-p.profile(h)[:, 0], expected, rtol=1e-13, atol=0.0)
    assert p.profile([80.0])[0, 0] == pytest.approx(-10.0 * 2 ** (3 / 7), rel=1e-13)  # 8^(1/7)
    # The exponent's edges: 0 is uniform above the ground, 1 is linear.
    assert_allclose(W.PowerLaw(2.0, 5.0, 0.0).profile([0.1, 99.0])[:, 0], [-2.0, -2.0])
    assert_allclose(W.PowerLaw(2.0, 5.0, 1.0).profile([10.0])[:, 0], [-4.0], rtol=1e-14)


def test_logarithmic_formula() -> None:
    z0 = 0.15 * FT
    p = W.Logarithmic(10.0, direction=0.0)
    assert p.roughness == z0 and p.reference_height == 20 * FT
    # 10 m/s at 20 ft by definition; at 100 m, 10 ln(100/z0)/ln(20 ft/z0) = 15.7176...
    assert p.profile([20 * FT])[0, 0] == pytest.approx(-10.0, rel=1e-14)
    expected = 10.0 * math.log(100.0 / z0) / math.log(20 * FT / z0)
    assert p.profile([100.0])[0, 0] == pytest.approx(-expected, rel=1e-14)
    assert expected == pytest.approx(15.7176, abs=1e-4)
    # Zero at and below the roughness length (and underground).
    assert_array_equal(p.profile([z0, z0 / 2, 0.0, -1.0])[:, 0], 0.0)
    # A rougher category, another direction.
    q = W.Logarithmic(5.0, roughness=2 * FT, direction=270.0)
    v = q.profile([50.0])[0]
    assert v[1] == pytest.approx(5.0 * math.log(50.0 / (2 * FT)) / math.log(10.0), rel=1e-13)
    assert abs(v[0]) < 1e-12 and v[2] == 0.0


def _pchip_by_the_book(x: np.ndarray, y: np.ndarray, xi: np.ndarray) -> np.ndarray:
    """PCHIP written from docs/theory.md §5.1.4, to check that the definition there is
    scipy's (the core implements it from that text)."""
    h = np.diff(x)
    m = np.diff(y) / h
    n = x.size
    d = np.zeros(n)
    if n == 2:
        d[:] = m[0]
    else:
        for k in range(1, n - 1):
            if m[k - 1] * m[k] > 0:
                w1, w2 = 2 * h[k] + h[k - 1], h[k] + 2 * h[k - 1]
                d[k] = (w1 + w2) / (w1 / m[k - 1] + w2 / m[k])
        for end, (h0, h1, m0, m1) in (
            (0, (h[0], h[1], m[0], m[1])),
            (-1, (h[-1], h[-2], m[-1], m[-2])),
        ):
            e = ((2 * h0 + h1) * m0 - h0 * m1) / (h0 + h1)
            if np.sign(e) != np.sign(m0):
                e = 0.0
            elif np.sign(m0) != np.sign(m1) and abs(e) > 3 * abs(m0):
                e = 3 * m0
            d[end] = e
    xc = np.clip(xi, x[0], x[-1])
    k = np.clip(np.searchsorted(x, xc, side="right") - 1, 0, n - 2)
    s = (xc - x[k]) / h[k]
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return np.asarray(h00 * y[k] + h10 * h[k] * d[k] + h01 * y[k + 1] + h11 * h[k] * d[k + 1])


SOUNDING = {
    "altitude": [0.0, 50.0, 120.0, 300.0, 600.0, 1000.0],
    "speed": [2.0, 5.0, 9.0, 8.0, 14.0, 14.0],
    "direction": [200.0, 230.0, 260.0, 280.0, 275.0, 300.0],
}


def test_sounding_is_scipy_pchip_on_the_components() -> None:
    s = W.Sounding(**SOUNDING)
    z = np.array(SOUNDING["altitude"])
    d = np.radians(SOUNDING["direction"])
    north = -np.array(SOUNDING["speed"]) * np.cos(d)
    east = -np.array(SOUNDING["speed"]) * np.sin(d)
    # At the nodes, the table itself (1e-12: the interpolant's value there is y exactly up
    # to the rounding of the Hermite basis, a few ulps of values of order 10).
    at_nodes = s.profile(z)
    assert_allclose(at_nodes[:, 0], north, atol=1e-12)
    assert_allclose(at_nodes[:, 1], east, atol=1e-12)
    assert_array_equal(at_nodes[:, 2], 0.0)
    # Between them, scipy's PchipInterpolator (the same function, so to rounding) and the
    # definition of §5.1.4 written out here (a different evaluation order: 1e-12 again).
    h = np.linspace(-50.0, 1100.0, 2301)
    v = s.profile(h)
    hc = np.clip(h, z[0], z[-1])
    assert_allclose(v[:, 0], PchipInterpolator(z, north)(hc), atol=1e-12)
    assert_allclose(v[:, 1], PchipInterpolator(z, east)(hc), atol=1e-12)
    assert_allclose(v[:, 0], _pchip_by_the_book(z, north, h), atol=1e-12)
    assert_allclose(v[:, 1], _pchip_by_the_book(z, east, h), atol=1e-12)
    # Held constant outside the table.
    assert_array_equal(v[h <= 0.0], np.broadcast_to(v[h == 0.0][0], v[h <= 0.0].shape))
    assert_array_equal(v[h >= 1000.0], np.broadcast_to(at_nodes[-1], v[h >= 1000.0].shape))
    # Two rows: linear.
    two = W.Sounding([0.0, 100.0], [0.0, 10.0], [90.0, 90.0])
    assert two.profile([25.0])[0, 1] == pytest.approx(-2.5, rel=1e-13)


def test_sounding_is_monotone_between_nodes() -> None:
    # PCHIP never leaves [min, max] of an interval's end values (Fritsch–Carlson), whatever
    # the data; 1e-12 allows the rounding of the cubic. Random tables, fixed seed.
    rng = np.random.default_rng(15)
    for _ in range(20):
        z = np.cumsum(rng.uniform(1.0, 100.0, 8))
        s = W.Sounding(z, rng.uniform(0.0, 20.0, 8), rng.uniform(0.0, 360.0, 8))
        nodes = s.profile(z)
        for k in range(7):
            v = s.profile(np.linspace(z[k], z[k + 1], 41))
            for i in range(2):
                lo, hi = sorted((nodes[k, i], nodes[k + 1, i]))
                assert np.all(v[:, i] >= lo - 1e-12) and np.all(v[:, i] <= hi + 1e-12)


def test_two_row_pchip_and_the_book_agree_with_scipy_on_random_tables() -> None:
    rng = np.random.default_rng(3)
    for n in (2, 3, 5, 9):
        x = np.cumsum(rng.uniform(0.5, 3.0, n))
        y = rng.normal(size=n)
        y[rng.integers(n)] = y[0]  # a flat segment or a repeated value now and then
        xi = np.linspace(x[0], x[-1], 301)
        assert_allclose(_pchip_by_the_book(x, y, xi), PchipInterpolator(x, y)(xi), atol=1e-12)


# --- gusts ---------------------------------------------------------------------------------
def test_cosine_gust_shape() -> None:
    g = W.CosineGust(3.0, 90.0, onset=10.0, rise=2.0, hold=4.0, fall=1.0, vertical=1.0)
    t = np.array([0.0, 10.0, 11.0, 12.0, 14.0, 16.0, 16.5, 17.0, 30.0])
    v = g.velocity(t, np.zeros(3))
    s = np.array([0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.5, 0.0, 0.0])
    # Hand values of the shape: half way up and down ½, the hold exactly the magnitude.
    assert_allclose(v[:, 1], -3.0 * s, atol=1e-12)
    assert_allclose(v[:, 2], -1.0 * s, atol=1e-12)
    assert_allclose(v[:, 0], 0.0, atol=1e-12)
    # Peak = magnitude over the whole hold (exactly: the shape is 1 there).
    hold = g.velocity(np.linspace(12.0, 16.0, 50), np.zeros(3))
    assert_allclose(np.hypot(hold[:, 0], hold[:, 1]), 3.0, rtol=1e-15)
    # Zero before the onset, at any position (a time-triggered gust is uniform in space).
    before = g.velocity(np.linspace(-5.0, 10.0, 30)[:, None], at(1.0, 500.0))
    assert_array_equal(before, 0.0)


def test_cosine_gust_is_c1() -> None:
    # Derivative jumps at the four junctions are O(step): with one-sided differences of
    # step δ, |left − right| <= δ max|s''| (Taylor), and max|s''| = (π/T)²/2 for a ramp of
    # length T. A step in s' (a C0-only shape) would leave a jump of order π/(2T) instead.
    rise, hold, fall = 2.0, 3.0, 0.5
    curv = 0.5 * (math.pi / min(rise, fall)) ** 2
    for delta in (1e-3, 1e-4):
        for j in (0.0, rise, rise + hold, rise + hold + fall):
            s = ref.cosine_gust_shape(
                np.array([j - delta, j, j + delta]), rise=rise, hold=hold, fall=fall
            )
            left, right = (s[1] - s[0]) / delta, (s[2] - s[1]) / delta
            assert abs(left - right) <= 1.01 * delta * curv
    # ...and the ramps do move: the slope mid-rise is π/(2 rise).
    s = ref.cosine_gust_shape(np.array([1.0 - 1e-6, 1.0 + 1e-6]), rise=rise, hold=hold, fall=fall)
    assert (s[1] - s[0]) / 2e-6 == pytest.approx(math.pi / (2 * rise), rel=1e-6)


def test_cosine_gust_by_altitude_is_a_layer() -> None:
    # τ = onset − h: a function of altitude alone, met by each body at its own time.
    g = W.CosineGust(2.0, 0.0, onset=200.0, rise=20.0, hold=10.0, fall=20.0, trigger="altitude")
    h = np.array([250.0, 200.0, 190.0, 180.0, 175.0, 160.0, 150.0, 100.0])
    s = np.array([0.0, 0.0, 0.5, 1.0, 1.0, 0.5, 0.0, 0.0])
    v = g.velocity(np.array([0.0, 99.0])[:, None], at(*h))
    assert_allclose(v[0, :, 0], -2.0 * s, atol=1e-12)
    assert_array_equal(v[0], v[1])  # frozen in time
    # Zero rise and fall are steps; all zero is no gust at all.
    step = W.CosineGust(1.0, 0.0, onset=0.0, rise=0.0, hold=5.0, fall=0.0)
    assert_array_equal(
        step.velocity([-1e-9, 0.0, 1e-9, 5.0, 5.0 + 1e-9], np.zeros(3))[:, 0], [0, 0, -1, -1, 0]
    )
    assert_array_equal(
        W.CosineGust(1.0, 0.0, 0.0, 0.0, 0.0, 0.0).velocity([0.0, 1.0], np.zeros(3)), 0.0
    )


# --- sums and units --------------------------------------------------------------------------
def _every_part() -> list[W.WindPart]:
    return [
        W.Uniform(4.0, 250.0, vertical=-0.5),
        W.PowerLaw(6.0, 10.0, 0.2, 300.0),
        W.Logarithmic(5.0, direction=280.0),
        W.Sounding(**SOUNDING),
        W.CosineGust(2.0, 45.0, onset=3.0, rise=1.0, hold=2.0, fall=1.5, vertical=0.7),
        W.CosineGust(1.0, 100.0, onset=80.0, rise=5.0, hold=5.0, fall=5.0, trigger="altitude"),
        W.Dryden("moderate", seed=11, direction=270.0),
        W.VonKarman(4.0, seed=12),
        W.Dryden(seed=13, sigma=(1.0, 0.8, 0.5), scale_length=(40.0, 40.0, 20.0)),
        W.VonKarman("severe", seed=14, sigma=0.6),
    ]


def test_sum_is_the_sum_of_the_parts() -> None:
    parts = _every_part()
    rng = np.random.default_rng(0)
    t = rng.uniform(0.0, 10.0, 64)
    r = rng.uniform(-1.0, 1.0, (64, 3)) * [50.0, 50.0, 200.0] + [0.0, 0.0, -200.0]
    total = sum(p.velocity(t, r) for p in parts)
    both = parts[0] + parts[1]
    assert isinstance(both, W.Sum) and both.parts == (parts[0], parts[1])
    nested = (parts[0] + parts[1]) + (parts[2] + (parts[3] + parts[4]))
    assert nested.parts == tuple(parts[:5])  # flattened, in order
    air = sum(parts)
    assert isinstance(air, W.Sum) and air.parts == tuple(parts)
    # The same additions in the same order: identical; the tolerance only covers the
    # order of summation of ten parts (a few ulps of values of order 10).
    assert_allclose(air.velocity(t, r), total, rtol=0, atol=1e-12)
    assert_array_equal(W.Sum().velocity(t, r), 0.0)
    # The mean profile leaves the turbulence out; mean=False keeps it.
    h = np.linspace(1.0, 400.0, 9)
    assert_allclose(air.profile(h, t=4.0), sum(p.profile(h, t=4.0) for p in parts[:6]), atol=1e-12)
    assert_allclose(
        air.profile(h, t=4.0, mean=False),
        sum(p.profile(h, t=4.0, mean=False) for p in parts),
        atol=1e-12,
    )
    assert_array_equal(parts[6].profile(h), 0.0)


def test_scales_of_a_physical_system() -> None:
    system = ps.System.from_physical(**PHYSICAL)
    s = W.Scales.of(system)
    assert s.speed == system.C0 and s.length == pytest.approx(3.9, rel=1e-15)
    assert s.time == s.length / s.speed
    # The part's reference length is the one of the dimensionless equations (r1 = L1/L).
    assert system.dimensionless["r1"] == pytest.approx(0.6 / s.length, rel=1e-14)
    with pytest.raises(ValueError, match=r"system\.C0"):
        W.Scales.of(ps.paper_sample())
    with pytest.raises(ps.ParameterError, match=r"speed = 0\.0"):
        W.Scales(0.0, 1.0)


def test_nondimensional_round_trip() -> None:
    """SI field at (t, r) = C0 × dimensionless field at (t/t*, r/L), for every part."""
    scales = W.Scales.of(ps.System.from_physical(**PHYSICAL))
    rng = np.random.default_rng(1)
    t = rng.uniform(0.0, 12.0, 200)
    r = rng.uniform(-1.0, 1.0, (200, 3)) * [30.0, 30.0, 150.0] + [0.0, 0.0, -150.0]
    for part in _every_part():
        si = part.velocity(t, r)
        nd = part.nondimensional(scales)
        assert type(nd) is type(part)
        back = scales.speed * nd.velocity(t / scales.time, r / scales.length)
        # Mean parts: a few roundings in each unit conversion (1e-12 relative to the wind's
        # size, ~10 m/s). Turbulence: the phase Ω̂ s is up to 100 × 15 rad here (s in scale
        # lengths, ≤ 15 over these 300 m), whose rounding under the rescaled h and L is
        # ~1500·2e-16 rad per line, ~1e-13 σ over 128 lines; 1e-11 m/s is ample.
        tol = 1e-11 if part.turbulent else 1e-12 * max(1.0, np.abs(si).max())
        assert_allclose(back, si, rtol=0, atol=tol, err_msg=repr(part))
        # Scales(1, 1) is the identity.
        assert part.nondimensional(W.Scales(1.0, 1.0)) == part
    air = sum(_every_part())
    assert isinstance(air.nondimensional(scales), W.Sum)


# --- turbulence ------------------------------------------------------------------------------
def test_splitmix64_known_answers() -> None:
    # Vigna's reference splitmix64.c from state 0, and the published sequence for 1234567.
    assert ref.splitmix64(0, 3) == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    assert ref.splitmix64(1234567, 5) == [
        6457827717110365317,
        3203168211198807973,
        9817491932198370423,
        4593380528125082431,
        16408922859458223821,
    ]
    u = ref.uniforms(0, 1)
    assert u[0] == (0xE220A8397B1DCDAF >> 11) * 2.0**-53
    assert ref.uniforms(2**64 - 1, 10).max() < 1.0
    # The vectorised uniforms are the definition's, bit for bit (wrapping uint64 arithmetic).
    for seed in (0, 1, 99, 2**63, 2**64 - 1):
        scalar = [(x >> 11) * 2.0**-53 for x in ref.splitmix64(seed, 700)]
        assert_array_equal(ref.uniforms(seed, 700), scalar)


def test_lines_follow_the_documented_draw_order() -> None:
    M, lo, hi = 24, 1e-2, 1e2
    ln = ref.Lines(99, M, lo, hi)
    u = ref.uniforms(99, 4 * M)
    dlam = (math.log(hi) - math.log(lo)) / M
    # The same formula as §5.1.6, so to an ulp or two of exp (2e-15 relative).
    n = np.arange(M)
    assert_allclose(ln.omega, np.exp(math.log(lo) + (n + u[:M]) * dlam), rtol=2e-15)
    edges = np.exp(math.log(lo) + np.arange(M + 1) * dlam)
    assert_allclose(ln.domega, np.diff(edges), rtol=2e-15)
    assert np.all((ln.omega > edges[:-1]) & (ln.omega < edges[1:]))
    assert_array_equal(ln.phase, 2 * np.pi * u[M:].reshape(3, M))
    # The band is in units of the local scale length, the same for every part.
    assert ref.band() == ref.BAND == (1e-2, 1e2)
    assert W.Dryden("moderate").band == W.VonKarman(sigma=1.0, scale_length=7.0).band == ref.BAND
    assert W.Dryden().lines == ref.LINES == 128


@pytest.mark.parametrize("form", ["dryden", "von_karman"])
def test_unit_amplitudes_are_normalised(form: ref.Form) -> None:
    # Σ â²/2 = 1 exactly (to the rounding of 128 terms, 1e-14): ξ has unit variance, so σ is
    # the specification's whatever the jitter and the band's truncation. The band [1e-2,
    # 1e2] leaves out 1.27 % of the variance for Dryden (all components), 3.4 % (u) and
    # 4.0 % (v, w) for von Kármán's Ω^-5/3 tail: the normalisation gives it to the band.
    ln = ref.spectral_lines(5, ref.LINES, *ref.BAND)
    a = ref.unit_amplitudes(form, ln)
    assert_allclose(0.5 * np.sum(a**2, axis=-1), 1.0, rtol=1e-14)
    left_out = (0.0127, 0.0127, 0.0127) if form == "dryden" else (0.034, 0.040, 0.040)
    for i, missing in enumerate(left_out):
        inside = integrate.quad(
            lambda w, i=i: float(ref.spectrum(form, i, w, 1.0, 1.0)), *ref.BAND, limit=200
        )[0]
        assert 1.0 - inside == pytest.approx(missing, abs=0.001)


def test_stretched_coordinate() -> None:
    # Fixed scale lengths: s = h/L from h0 = 0 (exact: one division).
    p = W.Dryden(seed=0, sigma=1.0, scale_length=(2.0, 4.0, 8.0))
    assert_array_equal(p.stretched([0.0, 8.0]), [[0.0, 0.0, 0.0], [4.0, 2.0, 1.0]])
    # The handbook's, h0 = 10 ft: s_w = ln(h/10 ft) in closed form; s_u = s_v the 32-point
    # Gauss–Legendre rule, exact to rounding; against scipy's adaptive quad of 1/L_u to its
    # own 1e-13 (its tolerance here). Linear outside [10 ft, 1000 ft] with the end values'
    # scale lengths.
    q = W.Dryden("moderate")
    h = np.array([0.0, 1.0, 10 * FT, 12.0, 100.0, 1000 * FT, 500.0, 2000.0])
    s = q.stretched(h)
    assert_array_equal(s[:, 0], s[:, 1])
    assert s[2, 0] == 0.0 and s[2, 2] == 0.0
    _, length = q.parameters(h)
    for k in range(h.size):
        exact = integrate.quad(
            lambda x: 1.0 / float(q.parameters([x])[1][0, 0]),
            10 * FT,
            h[k],
            epsabs=1e-13,
            epsrel=1e-13,
            limit=200,
            points=[1000 * FT] if h[k] > 1000 * FT else None,
        )[0]
        assert s[k, 0] == pytest.approx(exact, abs=1e-12), h[k]
        hc = min(max(h[k], 10 * FT), 1000 * FT)
        s_w = math.log(hc / (10 * FT)) + (h[k] - hc) / float(length[k, 2])
        assert s[k, 2] == pytest.approx(s_w, abs=1e-14), h[k]
    assert ref.S_UV_1000 == pytest.approx(1.3710887991139866, abs=1e-15)
    assert ref.S_W_1000 == math.log(100.0)
    # In units of length only through h/foot: a dimensionless part has the same s.
    nd = q.nondimensional(W.Scales(4.0, 3.9))
    assert_allclose(nd.stretched(h / 3.9), s, rtol=1e-13, atol=1e-15)


def test_turbulence_is_reproducible_from_its_seed() -> None:
    r = at(*np.linspace(1.0, 300.0, 500))
    a = W.Dryden("moderate", seed=42).velocity(0.0, r)
    ref.spectral_lines.cache_clear()  # recompute the lines from scratch
    b = W.Dryden("moderate", seed=42).velocity(0.0, r)
    assert_array_equal(a, b)  # bit for bit
    # A point alone and inside a batch: the same bits (each point's sum is its own).
    assert_array_equal(W.Dryden("moderate", seed=42).velocity(0.0, r[137]), a[137])
    for other in (W.Dryden("moderate", seed=43), W.Dryden("moderate", seed=2**64 - 1)):
        c = other.velocity(0.0, r)
        # Independent fields: they differ everywhere, by about σ (order 1 m/s), not rounding.
        assert np.all(np.abs(c - a).max(axis=0) > 0.5)
    # Frozen and horizontally uniform: depends on altitude only.
    d = W.VonKarman("light", seed=5)
    rr = r.copy()
    rr[:, :2] = np.random.default_rng(0).uniform(-500, 500, (500, 2))
    assert_array_equal(d.velocity(123.0, rr), d.velocity(0.0, r))


def test_turbulence_is_smooth_in_altitude() -> None:
    # The field is a smooth function of h: σ_i(h) ξ_i(s_i(h)) with ξ_i a sum of cosines in
    # the stretched coordinate, whose top line has the wavelength 2π L/100. Central
    # differences over δ = 1e-4 m (L/100 ≥ 0.03 m at 10 ft) agree with one-sided ones to
    # O(δ |W''|) ≤ δ σ (100/L)² ~ 1e-4 × 3 × 1e3: no jumps (a discontinuity of the old
    # per-altitude amplitudes would leave σ-sized gaps at nothing like this rate).
    p = W.VonKarman("moderate", seed=9)
    h = np.linspace(1.0, 600.0, 997)
    delta = 1e-4
    v = [p.velocity(0.0, at(*(h + k * delta))) for k in (-1, 0, 1)]
    left, right = (v[1] - v[0]) / delta, (v[2] - v[1]) / delta
    sigma, length = p.parameters(h)
    bound = 2.0 * delta * sigma * (100.0 / length) ** 2
    assert np.all(np.abs(left - right) <= bound)


def test_turbulence_axes_follow_the_mean_wind() -> None:
    r = at(*np.linspace(1.0, 100.0, 50))
    d = 300.0  # from the west-north-west: blows toward 120°
    along = -np.array([math.cos(math.radians(d)), math.sin(math.radians(d)), 0.0])
    across = np.array([-along[1], along[0], 0.0])  # e_z × u: to the right looking downwind
    for sigma, axis in (
        ((1.0, 0.0, 0.0), along),
        ((0.0, 1.0, 0.0), across),
        ((0.0, 0.0, 1.0), [0, 0, 1]),
    ):
        v = W.Dryden(seed=1, direction=d, sigma=sigma, scale_length=10.0).velocity(0.0, r)
        # Each component lies along its axis: the rest is rounding (1e-12 of σ = 1).
        assert_allclose(v - np.outer(v @ axis, axis), 0.0, atol=1e-12)
        assert np.abs(v @ np.asarray(axis)).max() > 0.5
    # No direction: u is north.
    v = W.Dryden(seed=1, sigma=(1.0, 0.0, 0.0), scale_length=10.0).velocity(0.0, r)
    assert_array_equal(v[:, 1:], 0.0)


def test_mil_hdbk_1797_low_altitude_parameters() -> None:
    p = W.Dryden("moderate")
    assert p.w20 == 50 * FT
    assert W.Dryden("light").w20 == 25 * FT and W.Dryden("severe").w20 == 75 * FT
    sigma, length = p.parameters([100 * FT, 5 * FT, 10 * FT, 1000 * FT, 3000 * FT])
    base = 0.177 + 0.000823 * 100.0  # at 100 ft, by hand
    assert_allclose(sigma[0], [5 * FT / base**0.4] * 2 + [5 * FT], rtol=1e-14)
    assert_allclose(length[0], [100 * FT / base**1.2] * 2 + [100 * FT], rtol=1e-14)
    assert sigma[0, 0] == pytest.approx(2.61495, rel=1e-5)
    # Clamped to [10 ft, 1000 ft]; at 1000 ft the bracket is 1, so L_u = L_w = h, σ_u = σ_w.
    assert_array_equal(sigma[1], sigma[2])
    assert_array_equal(length[1], length[2])
    assert_array_equal(sigma[3], sigma[4])
    assert_allclose(length[3], 1000 * FT, rtol=1e-14)
    assert_allclose(sigma[3], 5 * FT, rtol=1e-14)
    # Fixed values replace either.
    q = W.Dryden("moderate", sigma=2.0)
    assert_array_equal(q.parameters([50.0])[0], [[2.0, 2.0, 2.0]])
    assert_array_equal(q.parameters([50.0])[1], p.parameters([50.0])[1])


@pytest.mark.parametrize("form", [W.Dryden, W.VonKarman])
def test_spectra_integrate_to_sigma_squared(form: type) -> None:
    # ∫₀^∞ Φ dΩ = σ² for each component (quad, to its own 1e-9 relative accuracy).
    p = form(seed=0, sigma=(1.5, 0.7, 0.3), scale_length=(30.0, 20.0, 10.0))
    for i, s in enumerate((1.5, 0.7, 0.3)):
        value = integrate.quad(
            lambda w, i=i: p.spectrum(np.array([w]))[0, i], 0, np.inf, epsrel=1e-11, limit=500
        )[0]
        assert value == pytest.approx(s**2, rel=1e-9)


@pytest.mark.parametrize("form", [W.Dryden, W.VonKarman])
def test_line_variance_is_sigma_squared_at_every_altitude(form: type) -> None:
    # σ_i(h)² Σ â²/2 with Σ â²/2 = 1: the specification's σ(h)² to rounding (1e-14).
    h = np.geomspace(0.5, 600.0, 40)
    for seed in (0, 1):
        p = form("moderate", seed=seed)
        sigma, _ = p.parameters(h)
        assert_allclose(p.line_variance(h), sigma**2, rtol=1e-14)


@pytest.mark.parametrize("form", [W.Dryden, W.VonKarman])
def test_sigma_follows_the_handbook_with_altitude(form: type) -> None:
    # The ensemble σ of each component at fixed altitudes, over 4000 seeds, against
    # MIL-HDBK-1797's σ_i(h) from 1 m to 600 m (σ_u/σ_w from 1.96 at 10 ft to 1 at 1000 ft).
    # Each W_i(h) is a sum of 128 cosines of independent uniform phases, so the estimate
    # of σ has a relative s.d. of 1/√(2N) = 1.1 %: the target's 5 % is 4.5 s.d. (measured:
    # ≤ 2.5 % over the 21 estimates). The same seeds each time, so the test is deterministic.
    h = np.array([1.0, 3.048, 10.0, 40.0, 120.0, 304.8, 600.0])
    r = at(*h)
    samples = np.stack(
        [form("moderate", seed=seed, direction=0.0).velocity(0.0, r) for seed in range(4000)]
    )
    sigma, _ = form("moderate").parameters(h)
    measured = np.sqrt(np.mean(samples**2, axis=0))  # zero mean by construction
    assert_allclose(measured, sigma, rtol=0.05)


# The statistics of issue 15's Targets, on a stationary field in units of L = 1, where the
# stretched coordinate is the altitude (s = h/L):
# - lines: M = 128 over Ω L in [1e-2, 1e2], 32 per decade, bin edges on the decades;
# - sample: h = 0, L/32, ... over 2^19 points (16384 L), so Nyquist is 32π/L ≈ 100.5/L,
#   above the top line (100/L): no aliasing;
# - Welch: one Hann segment over the whole record, resolution 2π/16384 = 0.00038/L, 1/19 of
#   the smallest line spacing in the test band (0.1/L × ln10/32 = 0.0072/L). The field is
#   a sum of cosines, so averaging shorter segments would only blur the lines: the
#   estimate's error is leakage, and a long segment keeps it small;
# - two decades, Ω L in [0.1, 10], in four half-decade bands whose edges are bin edges of
#   the lines, 16 lines each: the band power is then the lines' own, up to the leakage of
#   the lines next to the band edges.
# Errors of the estimate against the Dryden/von Kármán band integral: (i) the
# normalisation Σ â²/2 = 1 lifts the whole band by 1/(1 − missing), +1.3 % (Dryden) to
# +4.1 % (von Kármán v, w), a bias; (ii) the jitter moves each line's share of its bin by
# ±Δλ|dlnΦ/dlnΩ|/2 <= ±7.2 % (slope <= 2, Δλ = ln10/32), a uniform error of s.d. 4.2 %,
# 1.0 % over 16 lines; (iii) a line within the Hann main lobe (±2 bins) of a band edge, 10 %
# of the edge lines at 0.1/L and fewer above, leaks part of its 1/16 share across it: ≤ 3 %
# and usually far less. So the estimate is the bias plus a scatter of ~1 % (measured over
# 12 seeds, the worst band: ≤ 2.1 % for Dryden, ≤ 4.8 % for von Kármán), within the 10 %
# target with room.
STAT_N, STAT_DH, STAT_SEG = 2**19, 1.0 / 32.0, 2**19
SIGMAS = (1.0, 0.8, 0.5)


@pytest.fixture(scope="module", params=[W.Dryden, W.VonKarman], ids=["dryden", "von_karman"])
def record(request: pytest.FixtureRequest) -> tuple[Any, np.ndarray]:
    part = request.param(seed=2024, sigma=SIGMAS, scale_length=1.0)
    h = np.arange(STAT_N) * STAT_DH
    return part, part.velocity(0.0, at(*h))


def test_turbulence_sigma_within_5_percent(record: tuple[Any, np.ndarray]) -> None:
    # The issue's target. The lines' variance is σ² exactly (normalised amplitudes); over
    # 16384 L the sample σ of a sum of cosines is that to O(1/(Ω T)) for the lines below
    # 10/T, the bottom decade's ≈ 6 % of the variance at most, each off by ≤ 0.6 %: so
    # ~0.1 % (measured over 12 seeds: ≤ 0.15 %).
    _, v = record
    measured = v.std(axis=0)
    assert_allclose(measured, SIGMAS, rtol=0.05)


def test_turbulence_spectrum_within_10_percent(record: tuple[Any, np.ndarray]) -> None:
    part, v = record
    f, P = signal.welch(v.T, fs=1.0 / STAT_DH, nperseg=STAT_SEG, axis=-1)
    omega, phi = 2 * np.pi * f, P / (2 * np.pi)  # cycles per L → rad per L, one-sided
    domega = omega[1] - omega[0]
    lam = np.log(part.band[0])
    dlam = (np.log(part.band[1]) - lam) / part.lines
    edges = np.exp(lam + dlam * np.arange(32, 97, 16))  # Ω L = 0.1, 10^-0.5, 1, 10^0.5, 10
    assert_allclose(edges[[0, -1]], [0.1, 10.0], rtol=1e-12)
    for i in range(3):
        for a, b in itertools.pairwise(edges):
            inside = (omega >= a) & (omega < b)
            estimate = phi[i, inside].sum() * domega
            target = integrate.quad(
                lambda w, i=i: part.spectrum(np.array([w]))[0, i], a, b, epsrel=1e-10
            )[0]
            assert estimate == pytest.approx(target, rel=0.10), (part.form, i, a, b)


# --- validation ------------------------------------------------------------------------------
BAD = [
    (lambda: W.Uniform(-1.0), "speed = -1.0 is out of range; it must be >= 0"),
    (lambda: W.Uniform(float("nan")), "speed = nan is not finite"),
    (lambda: W.Uniform(1.0, direction=float("inf")), "direction = inf is not finite"),
    (lambda: W.Uniform(1.0, vertical=float("nan")), "vertical = nan"),
    (lambda: W.PowerLaw(-2.0, 10.0, 0.2), "speed_ref = -2.0"),
    (lambda: W.PowerLaw(2.0, 0.0, 0.2), "h_ref = 0.0 is out of range; it must be > 0"),
    (lambda: W.PowerLaw(2.0, 10.0, 1.5), r"exponent = 1.5 is out of range; it must be in \[0, 1\]"),
    (lambda: W.PowerLaw(2.0, 10.0, -0.1), "exponent = -0.1"),
    (lambda: W.Logarithmic(5.0, roughness=0.0), "roughness = 0.0 is out of range; it must be > 0"),
    (lambda: W.Logarithmic(5.0, roughness=-1.0), "roughness = -1.0"),
    (
        lambda: W.Logarithmic(5.0, roughness=10.0),
        "roughness = 10.0 is out of range; it must be > 0 and < reference_height",
    ),
    (lambda: W.Logarithmic(-5.0), "w20 = -5.0"),
    (
        lambda: W.Sounding([0.0, 10.0, 10.0], [1, 2, 3], [0, 0, 0]),
        r"altitude\[2\] = 10.0 is out of range; altitudes must be strictly increasing",
    ),
    (lambda: W.Sounding([0.0, 10.0, 5.0], [1, 2, 3], [0, 0, 0]), r"altitude\[2\] = 5.0"),
    (
        lambda: W.Sounding([0.0, 10.0], [1, 2, 3], [0, 0]),
        "altitude, speed and direction have lengths 2, 3 and 2",
    ),
    (lambda: W.Sounding([0.0], [1], [0]), "the sounding has 1 rows; it must have at least 2"),
    (
        lambda: W.Sounding([0.0, 1.0], [1, -2], [0, 0]),
        r"speed\[1\] = -2.0 is out of range; it must be >= 0",
    ),
    (lambda: W.Sounding([0.0, float("nan")], [1, 2], [0, 0]), r"altitude\[1\] = nan is not finite"),
    (
        lambda: W.Sounding([0.0, 1.0], [1, 2], [0, float("inf")]),
        r"direction\[1\] = inf is not finite",
    ),
    (lambda: W.Sounding([[0.0, 1.0]], [1, 2], [0, 0]), "altitude has shape"),
    (lambda: W.CosineGust(-1.0, 0, 0, 1, 1, 1), "magnitude = -1.0"),
    (lambda: W.CosineGust(1.0, 0, 0, -1, 1, 1), "rise = -1.0 is out of range; it must be >= 0"),
    (lambda: W.CosineGust(1.0, 0, 0, 1, -1, 1), "hold = -1.0"),
    (lambda: W.CosineGust(1.0, 0, 0, 1, 1, -1), "fall = -1.0"),
    (lambda: W.CosineGust(1.0, 0, float("nan"), 1, 1, 1), "onset = nan"),
    (
        lambda: W.CosineGust(1.0, 0, 0, 1, 1, 1, trigger="height"),
        "trigger = 'height' is out of range; it must be 'time' or 'altitude'",
    ),
    (
        lambda: W.Dryden("strong"),
        "intensity = 'strong' is out of range; it must be 'light', 'moderate' or 'severe'",
    ),
    (lambda: W.Dryden(-3.0), "intensity = -3.0 is out of range; it must be >= 0"),
    (lambda: W.VonKarman(float("nan")), "intensity = nan is not finite"),
    (
        lambda: W.Dryden(seed=-1),
        r"seed = -1 is out of range; it must be an int in \[0, 18446744073709551615\]",
    ),
    (lambda: W.Dryden(seed=2**64), "seed = 18446744073709551616 is out of range"),
    (lambda: W.Dryden(seed=1.5), "seed = 1.5 is out of range"),  # type: ignore[arg-type]
    (lambda: W.Dryden(seed=True), "seed = True is out of range"),
    (lambda: W.Dryden(sigma=-1.0), "sigma = -1.0 is out of range; it must be >= 0"),
    (lambda: W.Dryden(sigma=(1.0, float("nan"), 1.0)), r"sigma\[1\] = nan is not finite"),
    (lambda: W.Dryden(sigma=(1.0, 1.0)), r"sigma has shape \(2,\)"),
    (lambda: W.VonKarman(scale_length=0.0), "scale_length = 0.0 is out of range; it must be > 0"),
    (lambda: W.VonKarman(scale_length=(1.0, 1.0, -1.0)), r"scale_length\[2\] = -1.0"),
    (lambda: W.Dryden(lines=0), r"lines = 0 is out of range; it must be an int in \[1, 65536\]"),
    (lambda: W.Dryden(direction=float("nan")), "direction = nan"),
    (lambda: W.Scales(1.0, float("inf")), "length = inf is not finite"),
    (
        lambda: W.Uniform(1.0).velocity(0.0, [1.0, 2.0]),
        r"r has shape \(2,\); it must be \(\.\.\., 3\)",
    ),
    (lambda: W.Uniform(1.0).velocity([0.0, 1.0], np.zeros((3, 3))), "t has shape"),
    (lambda: W.Uniform(1.0).profile([[1.0]]), "altitudes has shape"),
    (lambda: W.Sum((W.Uniform(1.0), 3.0)), r"parts\[1\] = 3.0 is not a wind part"),  # type: ignore[arg-type]
]


@pytest.mark.parametrize(("build", "message"), BAD, ids=[m[:40] for _, m in BAD])
def test_bad_parameters_are_named(build: Any, message: str) -> None:
    with pytest.raises(ps.ParameterError, match=message):
        build()


def test_parts_are_immutable_values() -> None:
    for part in _every_part():
        assert part == part.nondimensional(W.Scales(1.0, 1.0))
        assert hash(part) == hash(part.nondimensional(W.Scales(1.0, 1.0)))
        with pytest.raises(AttributeError):
            part.seed = 3  # type: ignore[attr-defined]
    for part in _every_part():  # values: they pickle (for Monte Carlo workers)
        assert pickle.loads(pickle.dumps(part)) == part
    assert pickle.loads(pickle.dumps(sum(_every_part()))) == sum(_every_part())
    assert W.Dryden(seed=1) != W.VonKarman(seed=1)
    with pytest.raises(TypeError):
        W.Uniform(1.0) + 2.0  # type: ignore[operator]
