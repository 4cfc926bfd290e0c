"""Runs in moving air (docs/theory.md §5.1): ``wind=`` on rhs, simulate, simulate_batch,
jacobian, linearize and trim, cross-checked against ``parastab.reference``."""

from __future__ import annotations

import math
import pickle
from typing import Any

import numpy as np
import pytest

import parastab as ps
from parastab.reference import model as ref_model
from parastab.reference import simulate as ref_simulate

from .test_validation import PHYSICAL

N = len(ps.STATE_NAMES)
X, Y, Z = (ps.STATE_NAMES.index(n) for n in ("x", "y", "z"))
U1, U3 = ps.STATE_NAMES.index("u1"), ps.STATE_NAMES.index("u3")
TH3 = ps.STATE_NAMES.index("th3")

CUBIC = ps.paper_sample(aero="cubic")

# Dimensionless parts (the paper's sample is a dimensionless system): speeds in C0,
# lengths in L, times in t*.
PARTS: dict[str, ps.wind.WindPart] = {
    "uniform": ps.wind.Uniform(0.2, direction=30.0, vertical=0.05),
    "power_law": ps.wind.PowerLaw(0.2, h_ref=10.0, exponent=0.3, direction=250.0),
    "logarithmic": ps.wind.Logarithmic(0.1, roughness=0.01, direction=100.0, reference_height=0.5),
    "sounding": ps.wind.Sounding(
        [0.0, 20.0, 39.5, 41.0, 60.0],
        [0.0, 0.2, 0.1, 0.3, 0.25],
        [270.0, 250.0, 220.0, 200.0, 210.0],
    ),
    "time_gust": ps.wind.CosineGust(
        0.1, 90.0, onset=2.0, rise=1.0, hold=0.5, fall=1.5, vertical=0.02
    ),
    "altitude_gust": ps.wind.CosineGust(
        0.1, 90.0, onset=41.0, rise=1.0, hold=0.5, fall=1.5, vertical=0.02, trigger="altitude"
    ),
}
PARTS["sum"] = sum(PARTS.values())  # type: ignore[assignment]


def random_states(n: int, seed: int) -> list[np.ndarray]:
    """Pitched, rolling, turning states near 40 L up, where every part acts (the sounding's
    rows and the altitude gust's ramps straddle the bodies)."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        y = ps.pitched_state(CUBIC, float(rng.uniform(-15.0, 15.0)))
        y[: Z - 2] += 0.05 * rng.standard_normal(Z - 2)
        y[X:] = [rng.uniform(-5, 5), rng.uniform(-5, 5), -rng.uniform(39.0, 42.0)]
        out.append(y)
    return out


def in_wind(y: np.ndarray, wind: Any, t: float = 0.0) -> np.ndarray:
    """``y`` with both bodies' velocities over the ground moved by the wind at the
    parachute CG, so that the riser constraint still holds and the motion relative to the
    air starts as ``y``'s (exactly so for a uniform wind)."""
    out = y.copy()
    w = wind.velocity(t, y[[X, Y, Z]])
    for j in "13":
        frame = ps.reference.model.direction_cosines(
            *(float(y[ps.STATE_NAMES.index(a + j)]) for a in ("psi", "th", "phi"))
        )
        k = [ps.STATE_NAMES.index(a + j) for a in "uvw"]
        out[k] += frame.T @ w
    return out


@pytest.mark.parametrize("name", list(PARTS))
def test_rhs_matches_the_reference(name: str) -> None:
    wind = PARTS[name]
    for y in random_states(6, seed=len(name)):
        for t in (0.0, 2.6, 3.9):
            ours = ps.rhs(CUBIC, y, t=t, wind=wind)
            theirs = ref_model.rhs(CUBIC, y, t=t, wind=wind)
            # Two eliminations of the same equations (docs/theory.md §1.9) and two
            # evaluations of the field (Rust's PCHIP and pow, numpy's and scipy's): they
            # agree to rounding, ~1e-15 of the largest derivative; 1e-12 leaves room.
            scale = np.max(np.abs(theirs))
            assert np.max(np.abs(ours - theirs)) <= 1e-12 * scale, (name, t)
            assert ps.riser_force(CUBIC, y, t=t, wind=wind) == pytest.approx(
                ref_model.riser_force(CUBIC, y, t=t, wind=wind), rel=1e-12, abs=1e-12
            )  # as above, for f
    # The wind matters at these states: the derivative is not calm's.
    y = random_states(1, seed=0)[0]
    if name != "time_gust":
        assert np.max(np.abs(ps.rhs(CUBIC, y, wind=wind) - ps.rhs(CUBIC, y))) > 1e-4


def test_a_physical_system_takes_si_parts_converted_once() -> None:
    system = ps.System.from_physical(**PHYSICAL)
    scales = ps.wind.Scales.of(system)
    si = ps.wind.PowerLaw(5.0, h_ref=10.0, exponent=1 / 7, direction=200.0) + ps.wind.CosineGust(
        2.0, 90.0, onset=1.0, rise=0.5, hold=0.5, fall=0.5
    )
    y = ps.pitched_state(system, 3.0)
    y[Z] = -50.0 / scales.length  # 50 m up
    t = 1.2 / scales.time  # 1.2 s
    ours = ps.rhs(system, y, t=t, wind=si)
    theirs = ref_model.rhs(system, y, t=t, wind=si)
    # As in test_rhs_matches_the_reference.
    assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs))
    # The same as the dimensionless parts on the dimensionless twin.
    twin = ps.System.from_dimensionless(
        **{k: v for k, v in system.dimensionless.items() if k != "r3g"},
        CNa1=1.0,
        CT1=1.0,
        CNa3=1.0,
        CT3=0.5,
    )
    nd = ps.rhs(twin, y, t=t, wind=si.nondimensional(scales))
    # The twin's set is the physical one's; only the rounding of CT0's identity differs.
    assert np.max(np.abs(nd - ours)) <= 1e-12


def test_simulate_matches_the_reference_within_the_tolerance() -> None:
    wind = PARTS["sum"]
    y0 = ps.pitched_state(CUBIC, 4.0)
    y0[Z] = -45.0
    y0 = in_wind(y0, wind)
    times = np.linspace(0.0, 12.0, 25)
    ours = ps.simulate(CUBIC, (0.0, 12.0), y0, rtol=1e-10, atol=1e-12, t_eval=times, wind=wind)
    theirs = ref_simulate(CUBIC, (0.0, 12.0), y0, rtol=1e-10, atol=1e-12, t_eval=times, wind=wind)
    assert ours.status == 0 and theirs.status == 0
    # Both within ~1e-9 of the exact solution at rtol 1e-10 over t* = 12 (the reference
    # does not project onto the constraint, which drifts ~1e-10); 1e-7 bounds the gap.
    assert np.max(np.abs(ours.y - theirs.y)) < 1e-7
    # And the wind moved the run: the calm one differs by far more.
    calm = ps.simulate(CUBIC, (0.0, 12.0), y0, rtol=1e-10, atol=1e-12, t_eval=times)
    assert np.max(np.abs(calm.y[:X] - ours.y[:X])) > 1e-3


def test_a_uniform_wind_only_drifts_the_motion() -> None:
    w = np.array([0.3, -0.2, 0.05])
    speed = math.hypot(w[0], w[1])
    direction = math.degrees(math.atan2(-w[1], -w[0]))
    wind = ps.wind.Uniform(speed, direction=direction, vertical=-w[2])
    assert np.allclose(wind.velocity(0.0, [0, 0, 0]), w, rtol=0, atol=1e-15)
    w = wind.velocity(0.0, [0, 0, 0])
    y0 = ps.pitched_state(CUBIC, 8.0)
    y0w = in_wind(y0, wind)
    times = np.linspace(0.0, 30.0, 61)
    kw: dict[str, Any] = {"rtol": 1e-12, "atol": 1e-14, "t_eval": times}
    calm = ps.simulate(CUBIC, (0.0, 30.0), y0, **kw)
    windy = ps.simulate(CUBIC, (0.0, 30.0), y0w, wind=wind, **kw)
    for k, t in enumerate(times):
        # Each run is within ~1e-11 of its exact solution at rtol 1e-12, for which the
        # invariance is exact: 1e-10 bounds their difference.
        relative = windy.y[:, k] - (in_wind(windy.y[:, k], wind) - windy.y[:, k])
        assert np.max(np.abs(relative[:X] - calm.y[:X, k])) < 1e-10, t
        drift = windy.y[X:, k] - calm.y[X:, k]
        assert np.max(np.abs(drift - w * t)) < 1e-10, t
    assert np.max(np.abs(calm.y[TH3])) > math.radians(8.0)


def test_a_shear_changes_the_motion() -> None:
    shear = PARTS["power_law"]
    y0 = ps.pitched_state(CUBIC, 3.0)
    y0[Z] = -60.0
    calm = ps.simulate(CUBIC, (0.0, 40.0), y0, rtol=1e-9, atol=1e-12)
    windy = ps.simulate(CUBIC, (0.0, 40.0), in_wind(y0, shear), rtol=1e-9, atol=1e-12, wind=shear)
    # Not only a drift: the payload's swing differs by far more than the tolerance.
    assert abs(windy.y[TH3, -1] - calm.y[TH3, -1]) > 1e-3


def test_a_gust_changes_nothing_before_its_onset() -> None:
    onset = 12.0
    gust = ps.wind.CosineGust(0.1, 90.0, onset=onset, rise=2.0, hold=1.0, fall=3.0)
    y0 = ps.pitched_state(CUBIC, 3.0)
    calm = ps.simulate(CUBIC, (0.0, 30.0), y0, rtol=1e-9, atol=1e-12)
    gusty = ps.simulate(CUBIC, (0.0, 30.0), y0, rtol=1e-9, atol=1e-12, wind=gust)
    before = calm.t <= onset
    n = int(before.sum())
    assert n > 5
    # Every step that ends by the onset is calm's, bit for bit: the wind there is exactly
    # zero (±0 aside, which compare equal), so the steps' values and sizes are the same.
    assert np.array_equal(calm.t[:n], gusty.t[:n])
    assert np.array_equal(calm.y[:, :n], gusty.y[:, :n])
    assert np.array_equal(calm.riser_force[:n], gusty.riser_force[:n])
    assert np.max(np.abs(calm.y[:, -1] - gusty.y[:, -1])) > 1e-3
    # The field is zero before the onset, in the core as in the reference.
    assert np.array_equal(ps.rhs(CUBIC, y0, t=onset, wind=gust), ps.rhs(CUBIC, y0))


@pytest.mark.parametrize("name", ["power_law", "sounding", "altitude_gust", "sum"])
def test_the_jacobian_with_a_wind_that_varies_in_space(name: str) -> None:
    wind = PARTS[name]
    y = random_states(1, seed=11)[0]
    t = 3.1
    jac = ps.jacobian(CUBIC, y, t=t, wind=wind)
    assert jac.shape == (N, N)
    fd = np.empty((N, N))
    for j in range(N):
        h = 1e-6 * max(1.0, abs(y[j]))
        up, down = y.copy(), y.copy()
        up[j] += h
        down[j] -= h
        fd[:, j] = (ps.rhs(CUBIC, up, t=t, wind=wind) - ps.rhs(CUBIC, down, t=t, wind=wind)) / (
            up[j] - down[j]
        )
    # Central differences: truncation h² f''' ~ 1e-12, rounding 1e-16·|f|/h ≲ 1e-9 for
    # |f| ≲ 10 (the altitude's step is 4e-5); 1e-7 leaves room.
    assert np.max(np.abs(jac - fd)) < 1e-7
    assert np.max(np.abs(jac[:, Z])) > 1e-6, "the altitude feeds back"
    small = ps.jacobian(CUBIC, y, t=t, wind=wind, full=False)
    assert np.array_equal(small, jac[: N - 3, : N - 3])
    # Calm and uniform air keep the smaller one.
    assert ps.jacobian(CUBIC, y).shape == (N - 3, N - 3)
    assert ps.jacobian(CUBIC, y, wind=PARTS["uniform"]).shape == (N - 3, N - 3)


def test_trim_and_linearize_in_a_uniform_wind_are_the_calm_ones() -> None:
    system = ps.paper_sample(CNa1=1.0)
    wind = ps.wind.Uniform(0.3, direction=40.0)
    calm = ps.trim(system)
    windy = ps.trim(system, wind=wind)
    assert windy.iterations == 0 and windy.residual_norm == 0.0
    w = wind.velocity(0.0, [0.0, 0.0, 0.0])
    # The same relative equilibrium, drifting with the wind (exact: B = I there).
    assert np.array_equal(windy.velocity, calm.velocity + w)
    assert windy.alpha1 == calm.alpha1 == 0.0
    a, b = calm.linearize(), windy.linearize()
    assert a.state_names == b.state_names
    # The Jacobians are similar matrices (a change of coordinates that depends on the
    # attitudes), so the roots agree to rounding, ~1e-15 of the largest, |λ| ≈ 1.7.
    assert np.max(np.abs(np.sort_complex(a.roots) - np.sort_complex(b.roots))) < 1e-12
    assert pickle.loads(pickle.dumps(b)) == b
    assert pickle.loads(pickle.dumps(windy)) == windy


def test_a_shear_changes_the_trim() -> None:
    system = ps.paper_sample(CNa1=1.0)
    shear = ps.wind.PowerLaw(0.3, h_ref=50.0, exponent=0.2, direction=40.0)
    guess = ps.reference_state(system)
    guess[Z] = -50.0
    t = ps.trim(system, guess, wind=shear)
    assert t.residual_norm < 1e-10  # trim's default tol
    # The payload, an L lower, meets a slower wind than the parachute: the bodies lean.
    assert t.alpha1 > 1e-5
    lin = t.linearize()
    assert "z" in lin.state_names and lin.gauge_states[:2] == ("x", "y")
    calm = ps.linearize(system, ps.reference_state(system))
    # A weak shear (dW/dh ~ 1e-3 per L) moves the roots a little, and the altitude adds
    # a slow root near zero.
    assert len(lin.roots) == len(calm.roots) + 1
    assert abs(lin.lambda_p - calm.lambda_p) < 1e-3


def test_lanes_match_scalar_runs_with_a_wind_per_run() -> None:
    winds = [None, PARTS["uniform"], PARTS["power_law"], PARTS["time_gust"], PARTS["sum"]]
    y0 = ps.pitched_state(CUBIC, 4.0)
    y0[Z] = -45.0
    states = np.array([in_wind(y0, w) if w is not None else y0 for w in winds])
    kw: dict[str, Any] = {"rtol": 1e-10, "atol": 1e-13, "wind": winds}
    lanes = ps.simulate_batch(CUBIC, (0.0, 30.0), states, simd=True, **kw)
    scalar = ps.simulate_batch(CUBIC, (0.0, 30.0), states, simd=False, **kw)
    # wide's sin, cos, atan2, ln and exp differ from libm's by ulps; at rtol 1e-10 over
    # t* = 30 the runs agree to ~1e-9.
    for col in ("max_abs_th3", "final_th1", "final_th3", "min_riser_force"):
        assert np.allclose(lanes[col], scalar[col], rtol=1e-7, atol=1e-9), col
    assert (lanes["status"] == scalar["status"]).all()
    # Each run is its own scalar run, with its own wind.
    for i, w in enumerate(winds):
        one = ps.simulate(CUBIC, (0.0, 30.0), states[i], rtol=1e-10, atol=1e-13, wind=w)
        if scalar["status"][i] != 0:  # stopped at the divergence threshold
            continue
        assert scalar["final_th3"][i] == pytest.approx(one.y[TH3, -1], rel=1e-9, abs=1e-12)
    # A run alone gives the bits it gives among others.
    alone = ps.simulate_batch(CUBIC, (0.0, 30.0), states[4], rtol=1e-10, atol=1e-13, wind=winds[4])
    assert alone.iloc[0].equals(lanes.iloc[4])
    # One wind for every run.
    every = ps.simulate_batch(CUBIC, (0.0, 30.0), states[2], rtol=1e-10, atol=1e-13, wind=winds[2])
    assert every.iloc[0].equals(lanes.iloc[2])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda w: ps.simulate(CUBIC, (0.0, 1.0), ps.reference_state(CUBIC), wind=w), "wind"),
        (lambda w: ps.rhs(CUBIC, ps.reference_state(CUBIC), wind=w), "wind"),
        (lambda w: ps.jacobian(CUBIC, ps.reference_state(CUBIC), wind=w), "wind"),
        (lambda w: ps.simulate_batch(CUBIC, (0.0, 1.0), ps.reference_state(CUBIC), wind=w), "wind"),
        (lambda w: ps.trim(CUBIC, wind=w), "wind"),
        (lambda w: ps.linearize(CUBIC, ps.reference_state(CUBIC), wind=w), "wind"),
    ],
)
def test_bad_winds_are_parameter_errors(call: Any, match: str) -> None:
    for bad in ("west", 3.0, ps.wind.Uniform):
        with pytest.raises(ps.ParameterError, match=match):
            call(bad)


def test_bad_inputs_name_the_parameter() -> None:
    y = ps.reference_state(CUBIC)
    with pytest.raises(ps.ParameterError, match=r"t = nan is not finite"):
        ps.rhs(CUBIC, y, t=math.nan, wind=PARTS["time_gust"])
    with pytest.raises(ps.ParameterError, match="wind has 2 entries for 3 runs"):
        ps.simulate_batch(CUBIC, (0.0, 1.0), np.array([y, y, y]), wind=[None, None])
    with pytest.raises(ps.ParameterError, match=r"wind\[1\]"):
        ps.simulate_batch(CUBIC, (0.0, 1.0), y, wind=[None, "west"])
    with pytest.raises(ps.ParameterError, match="full"):
        ps.jacobian(CUBIC, y, full="yes")  # type: ignore[arg-type]
    # The core validates on its own too, naming the part and the field.
    core = CUBIC._core
    bad = [
        ({"kind": "power_law", "speed_ref": 1.0, "h_ref": 1.0, "exponent": 2.0, "direction": 0.0},
         r"wind\[0\]\.exponent = 2\.0 is out of range; it must be in \[0, 1\]"),
        ({"kind": "sounding", "altitude": [0.0, 2.0, 1.0], "speed": [1.0] * 3,
          "direction": [0.0] * 3},
         r"wind\[0\]\.altitude\[2\] = 1\.0 is out of range; it must be strictly increasing"),
        ({"kind": "uniform", "speed": math.nan, "direction": 0.0, "vertical": 0.0},
         r"wind\[0\]\.speed = NaN is not finite"),
        ({"kind": "cosine_gust", "magnitude": 1.0, "direction": 0.0, "onset": 0.0, "rise": -1.0,
          "hold": 0.0, "fall": 0.0, "vertical": 0.0, "trigger": "time"},
         r"wind\[0\]\.rise = -1\.0 is out of range; it must be >= 0"),
        ({"kind": "cosine_gust", "magnitude": 1.0, "direction": 0.0, "onset": 0.0, "rise": 1.0,
          "hold": 0.0, "fall": 0.0, "vertical": 0.0, "trigger": "distance"},
         r"wind\[0\]\.trigger = \"distance\""),
        ({"kind": "logarithmic", "w20": 1.0, "roughness": 2.0, "direction": 0.0,
          "reference_height": 1.0}, r"wind\[0\]\.roughness = 2\.0 is out of range"),
        ({"kind": "gale"}, r"wind\[0\]\.kind = \"gale\""),
        ({"kind": "dryden"}, "wind part 0 \\(dryden\\) is malformed"),
        ({"kind": "power_law", "speed_ref": 1.0}, "wind part 0 \\(power_law\\) is malformed"),
    ]  # fmt: skip
    for spec, message in bad:
        with pytest.raises(ps.ParameterError, match=message):
            core.with_wind([spec])


def soundings() -> list[ps.wind.Sounding]:
    """Two rows, three, flat stretches, a veer through calm, extrema, uneven spacing."""
    rng = np.random.default_rng(5)
    out = [
        ps.wind.Sounding([0.0, 10.0], [1.0, 3.0], [0.0, 90.0]),
        ps.wind.Sounding([0.0, 1.0, 5.0], [2.0, 2.0, 1.0], [180.0, 180.0, 180.0]),
        ps.wind.Sounding([0.0, 2.0, 4.0, 6.0], [1.0, 0.0, 1.0, 1.0], [90.0, 0.0, 270.0, 270.0]),
    ]
    for n in (5, 9):
        altitude = np.cumsum(rng.uniform(0.2, 5.0, n))
        out.append(ps.wind.Sounding(altitude, rng.uniform(0.0, 1.0, n), rng.uniform(0, 360, n)))
    return out


def test_the_core_evaluates_each_part_as_the_reference_does() -> None:
    """The core's field (its own PCHIP slopes, its gust shape) against
    ``parastab.reference.wind`` (scipy's PchipInterpolator), at the rows, between them,
    outside the table and on every edge of a gust's shape."""
    parts: list[ps.wind.WindPart] = [*soundings(), *PARTS.values()]
    parts.append(ps.wind.CosineGust(1.0, 45.0, onset=1.0, rise=0.0, hold=1.0, fall=0.0))
    for part in parts:
        core = CUBIC._core.with_wind(part._core_spec())
        spans = [getattr(part, "altitude", (0.0, 60.0))]
        lo, hi = float(spans[0][0]), float(spans[0][-1])
        heights = [*np.linspace(lo - 2.0, hi + 2.0, 97), *(getattr(part, "altitude", ()))]
        times = [0.0, 1.0, 2.0, 2.5, 3.0, 4.5, 5.0, 2.0 + 1e-9, 3.5]
        for h in heights:
            for t in times:
                r = [0.3, -0.2, -float(h)]
                ours = np.array(core.wind_velocity(t, r))
                theirs = part.velocity(t, r)
                # PCHIP in monomial (scipy) and Hermite (core) form, pow and cos by two
                # libraries: rounding of the wind's size, ~1e-16; 1e-13 leaves room.
                assert np.max(np.abs(ours - theirs)) <= 1e-13 * max(1.0, np.max(np.abs(theirs)))


def test_monte_carlo_takes_a_wind() -> None:
    wind = ps.wind.Uniform(0.1, direction=180.0)
    kw: dict[str, Any] = {"seed": 3, "t_span": (0.0, 20.0), "progress": False}
    dispersions = {"initial_pitch_deg": ps.dist.Uniform(1.0, 3.0)}
    windy = ps.monte_carlo(CUBIC, 8, dispersions, wind=wind, **kw)
    calm = ps.monte_carlo(CUBIC, 8, dispersions, **kw)
    assert not windy.summary["max_abs_th3"].equals(calm.summary["max_abs_th3"])
