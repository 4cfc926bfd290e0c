"""Runs in continuous turbulence (docs/theory.md §5.1.6): ``ps.wind.Dryden`` and
``ps.wind.VonKarman`` in ``wind=`` of every run, evaluated by the core from its table and
cross-checked against ``parastab.reference``'s direct sum over the lines."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import parastab as ps
from parastab.reference import model as ref_model
from parastab.reference import simulate as ref_simulate

from .test_validation import PHYSICAL
from .test_wind_runs import CUBIC, in_wind, random_states

N = len(ps.STATE_NAMES)
X, Y, Z = (ps.STATE_NAMES.index(n) for n in ("x", "y", "z"))
TH3 = ps.STATE_NAMES.index("th3")

#: One foot in the paper sample's L, for a 3.9 m system (the handbook's formulas are in ft).
FOOT = 0.3048 / 3.9

# Dimensionless parts (the paper's sample is a dimensionless system): the handbook's σ and
# scale lengths, fixed ones, each alone, both forms, a default axis and a set one.
PARTS: dict[str, ps.wind.WindPart] = {
    "dryden": ps.wind.Dryden(0.3, seed=5, foot=FOOT, direction=200.0),
    "von_karman": ps.wind.VonKarman(0.4, seed=11, foot=FOOT),
    "fixed": ps.wind.VonKarman(
        seed=2**64 - 5, sigma=(0.1, 0.08, 0.05), scale_length=(30.0, 30.0, 12.0)
    ),
    "sigma_fixed": ps.wind.Dryden(0.2, seed=14, sigma=0.06, foot=FOOT, lines=40),
    "scale_fixed": ps.wind.VonKarman(0.3, seed=7, scale_length=25.0, direction=30.0, foot=FOOT),
}
#: The mean wind and gust of issue 15's example with turbulence on top.
MIXED = (
    ps.wind.PowerLaw(0.2, h_ref=10.0, exponent=0.3, direction=250.0)
    + ps.wind.CosineGust(0.1, 90.0, onset=2.0, rise=1.0, hold=0.5, fall=1.5)
    + PARTS["dryden"]
)


def sigma_max(part: Any, h: np.ndarray) -> np.ndarray:
    """The largest component σ of a part at altitudes h (its handbook's or fixed ones)."""
    sigma, _ = part.parameters(h)
    return np.asarray(sigma.max(axis=1))


@pytest.mark.parametrize("name", list(PARTS))
def test_the_core_field_is_the_reference_sum(name: str) -> None:
    """The core's table against the reference's direct sum at 600 altitudes from below
    the ground to above 1000 ft, both kinks included. The table's degree-7 Hermite error
    is at most 4.1e-7 σ (docs/theory.md §5.1.6; 2.6e-7 σ measured in the Rust tests), the
    two direct sums agree to ~1e-12 σ (cos of ~1e3 rad by two libraries): 5e-7 σ."""
    part = PARTS[name]
    core = CUBIC._core.with_wind(part._core_spec())
    rng = np.random.default_rng(len(name))
    kinks = [10.0 * FOOT, 1000.0 * FOOT]
    heights = np.concatenate(
        [rng.uniform(-2.0, 120.0, 594), kinks, [k * (1 + 1e-9) for k in kinks], [0.0, 1e-3]]
    )
    sig = sigma_max(part, heights)
    for h, s in zip(heights, sig, strict=True):
        r = [0.7, -1.1, -float(h)]
        ours = np.array(core.wind_velocity(0.0, r))
        theirs = part.velocity(0.0, r)
        assert np.max(np.abs(ours - theirs)) <= 5e-7 * s, (name, h)
    # It is a field of altitude alone, the same at any time and horizontal position.
    r = [0.0, 0.0, -37.0]
    assert core.wind_velocity(0.0, r) == core.wind_velocity(55.0, [9.0, -4.0, -37.0])


@pytest.mark.parametrize("name", [*PARTS, "mixed"])
def test_rhs_and_riser_force_match_the_reference(name: str) -> None:
    wind = MIXED if name == "mixed" else PARTS[name]
    for y in random_states(5, seed=len(name)):
        for t in (0.0, 2.6):
            ours = ps.rhs(CUBIC, y, t=t, wind=wind)
            theirs = ref_model.rhs(CUBIC, y, t=t, wind=wind)
            # The field differs by ≤ 5e-7 σ (σ ≤ 0.1 C0 here) and the loads are O(1) in
            # the relative velocity: ~5e-8 of the largest derivative; 2e-7 leaves room.
            scale = np.max(np.abs(theirs))
            assert np.max(np.abs(ours - theirs)) <= 2e-7 * scale, (name, t)
            assert ps.riser_force(CUBIC, y, t=t, wind=wind) == pytest.approx(
                ref_model.riser_force(CUBIC, y, t=t, wind=wind), rel=2e-7, abs=2e-7
            )
    # The turbulence matters at these states.
    y = random_states(1, seed=0)[0]
    assert np.max(np.abs(ps.rhs(CUBIC, y, wind=wind) - ps.rhs(CUBIC, y))) > 1e-4


def test_a_physical_system_takes_si_turbulence_converted_once() -> None:
    system = ps.System.from_physical(**PHYSICAL)
    scales = ps.wind.Scales.of(system)
    si = ps.wind.Dryden("moderate", seed=3, direction=120.0) + ps.wind.VonKarman(
        "light", seed=4, sigma=(1.0, 0.5, 0.5), scale_length=(40.0, 40.0, 20.0)
    )
    y = ps.pitched_state(system, 3.0)
    for metres in (2.0, 50.0, 400.0):
        y[Z] = -metres / scales.length
        ours = ps.rhs(system, y, wind=si)
        theirs = ref_model.rhs(system, y, wind=si)
        # As in test_rhs_and_riser_force_match_the_reference.
        assert np.max(np.abs(ours - theirs)) <= 1e-9 * np.max(np.abs(theirs)), metres


def start(wind: ps.wind.WindPart, altitude: float = 45.0, pitch: float = 4.0) -> np.ndarray:
    y0 = ps.pitched_state(CUBIC, pitch)
    y0[Z] = -altitude
    return in_wind(y0, wind)


def test_simulate_matches_the_reference_within_the_tolerance() -> None:
    wind = MIXED
    y0 = start(wind)
    times = np.linspace(0.0, 12.0, 25)
    kw: dict[str, Any] = {"rtol": 1e-10, "atol": 1e-12, "t_eval": times, "wind": wind}
    ours = ps.simulate(CUBIC, (0.0, 12.0), y0, **kw)
    theirs = ref_simulate(CUBIC, (0.0, 12.0), y0, **kw)
    assert ours.status == 0 and theirs.status == 0
    # As tests/test_wind_runs.py's: both within ~1e-9 of the exact solution; the table's
    # ≤ 5e-7 σ (σ ≤ 0.1 C0) adds ≤ ~5e-8 (a bounded forcing error over t* = 12); 2e-7
    # bounds the gap.
    assert np.max(np.abs(ours.y - theirs.y)) < 2e-7
    # And the turbulence moved the run: the mean wind's alone differs by far more.
    mean = sum(p for p in wind.parts if not p.turbulent)  # type: ignore[attr-defined]
    calm = ps.simulate(CUBIC, (0.0, 12.0), y0, **{**kw, "wind": mean})
    assert np.max(np.abs(calm.y[:X] - ours.y[:X])) > 1e-3


def test_the_same_seed_repeats_the_run_and_another_changes_it() -> None:
    kw: dict[str, Any] = {"rtol": 1e-9, "atol": 1e-12}
    wind = PARTS["dryden"]
    y0 = start(wind)
    a = ps.simulate(CUBIC, (0.0, 30.0), y0, wind=wind, **kw)
    # A new part with the same parameters: a new table, the same field, the same bits.
    again = ps.wind.Dryden(0.3, seed=5, foot=FOOT, direction=200.0)
    b = ps.simulate(CUBIC, (0.0, 30.0), y0, wind=again, **kw)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)
    assert np.array_equal(a.riser_force, b.riser_force)
    other = ps.wind.Dryden(0.3, seed=6, foot=FOOT, direction=200.0)
    c = ps.simulate(CUBIC, (0.0, 30.0), y0, wind=other, **kw)
    assert np.max(np.abs(c.y[:X, -1] - a.y[:X, -1])) > 1e-3


@pytest.mark.parametrize(
    "calm",
    [
        ps.wind.Dryden(0.0, seed=5, foot=FOOT),
        ps.wind.VonKarman(0.3, seed=9, sigma=0.0, foot=FOOT),
        ps.wind.Dryden(seed=1, sigma=0.0, scale_length=(3.0, 2.0, 1.0)),
    ],
)
def test_zero_intensity_is_still_air_bit_for_bit(calm: ps.wind.WindPart) -> None:
    y0 = start(ps.wind.Uniform(0.0))
    kw: dict[str, Any] = {"rtol": 1e-9, "atol": 1e-12}
    still = ps.simulate(CUBIC, (0.0, 40.0), y0, **kw)
    zero = ps.simulate(CUBIC, (0.0, 40.0), y0, wind=calm, **kw)
    # Every σ is zero, so the wind is 0·ξ = ±0 and V − Bᵀ·0 = V exactly.
    assert np.array_equal(still.t, zero.t) and np.array_equal(still.y, zero.y)
    assert np.array_equal(still.riser_force, zero.riser_force)
    assert np.array_equal(ps.rhs(CUBIC, y0, wind=calm), ps.rhs(CUBIC, y0))


def test_lanes_match_scalar_runs_and_ignore_their_companions() -> None:
    dryden = PARTS["dryden"]
    winds: list[ps.wind.WindPart | None] = [
        None,
        dryden,
        PARTS["fixed"],
        MIXED,
        ps.wind.Dryden(0.3, seed=77, foot=FOOT, direction=200.0),
        dryden,
    ]
    states = np.array([start(w) if w is not None else start(ps.wind.Uniform(0.0)) for w in winds])
    kw: dict[str, Any] = {"rtol": 1e-10, "atol": 1e-13}
    lanes = ps.simulate_batch(CUBIC, (0.0, 30.0), states, simd=True, wind=winds, **kw)
    scalar = ps.simulate_batch(CUBIC, (0.0, 30.0), states, simd=False, wind=winds, **kw)
    # As tests/test_wind_runs.py's: the lanes evaluate the turbulence lane by lane in f64
    # (the same bits), but wide's sin, cos, atan2, ln and exp differ from libm's by ulps;
    # at rtol 1e-10 over t* = 30 the runs agree to ~1e-9.
    for col in ("max_abs_th3", "final_th1", "final_th3"):
        assert np.allclose(lanes[col], scalar[col], rtol=1e-7, atol=1e-9), col
    # Those ulps can flip a step's acceptance (nfev then differs by a few steps), and the
    # least riser force is a minimum over the steps' ends: it moves by ~f'' Δt²/8 ≲ 1e-5
    # for steps Δt ~ 0.03 in a force that turbulence makes wiggle.
    assert np.allclose(lanes["min_riser_force"], scalar["min_riser_force"], rtol=1e-5)
    assert (lanes["status"] == scalar["status"]).all()
    for i, w in enumerate(winds):
        one = ps.simulate(CUBIC, (0.0, 30.0), states[i], wind=w, **kw)
        if scalar["status"][i] != 0:
            continue
        assert scalar["final_th3"][i] == pytest.approx(one.y[TH3, -1], rel=1e-9, abs=1e-12)
    # A run's bits do not depend on its lane companions: alone, with one wind for all,
    # with others.
    for i in (1, 3, 4):
        alone = ps.simulate_batch(CUBIC, (0.0, 30.0), states[i], wind=winds[i], **kw)
        assert alone.iloc[0].equals(lanes.iloc[i]), i
    four = ps.simulate_batch(CUBIC, (0.0, 30.0), states[[1] * 4], wind=dryden, **kw)
    for k in range(4):
        assert four.iloc[k].equals(lanes.iloc[1])
    assert lanes.iloc[5].equals(lanes.iloc[1])


@pytest.mark.parametrize("name", ["dryden", "von_karman", "fixed", "mixed"])
def test_the_jacobian_with_turbulence(name: str) -> None:
    wind = MIXED if name == "mixed" else PARTS[name]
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
    # The dual numbers differentiate the table's polynomial, which the right-hand side
    # evaluates: central differences of it agree to truncation h² f''' (f''' ≲ σ/L³ for
    # scale lengths of 10–40 L at 40 L up: ≪ 1e-9) and rounding 1e-16·|f|/h ≲ 1e-9; as
    # tests/test_wind_runs.py's, 1e-7.
    assert np.max(np.abs(jac - fd)) < 1e-7
    assert np.max(np.abs(jac[:, Z])) > 1e-6, "the altitude feeds back"
    assert np.array_equal(ps.jacobian(CUBIC, y, t=t, wind=wind, full=False), jac[: Z - 2, : Z - 2])


def test_trim_and_linearize_take_the_field_as_it_is() -> None:
    system = ps.paper_sample(CNa1=1.0)
    wind = PARTS["dryden"]
    guess = ps.reference_state(system)
    guess[Z] = -50.0
    t = ps.trim(system, guess, wind=wind)
    # The relative equilibrium in the air at that altitude, as in a shear: a steady state
    # only for an instant, converged to trim's tol.
    assert t.residual_norm < 1e-10
    y = np.asarray(t.state)
    assert y[Z] == -50.0
    f = ps.rhs(system, y, wind=wind)
    assert np.max(np.abs(f[: Z - 2])) < 1e-9
    # The turbulence there leans the bodies (the calm trim hangs straight down).
    assert t.alpha1 > 1e-5
    lin = t.linearize()
    assert "z" in lin.state_names and lin.gauge_states[:2] == ("x", "y")
    assert np.all(np.isfinite(lin.roots))


def test_monte_carlo_takes_turbulence() -> None:
    kw: dict[str, Any] = {"seed": 3, "t_span": (0.0, 20.0), "progress": False}
    dispersions = {"initial_pitch_deg": ps.dist.Uniform(1.0, 3.0)}
    wind = ps.wind.VonKarman(0.4, seed=11, foot=FOOT)
    a = ps.monte_carlo(CUBIC, 8, dispersions, wind=wind, **kw)
    b = ps.monte_carlo(CUBIC, 8, dispersions, wind=wind, **kw)
    calm = ps.monte_carlo(CUBIC, 8, dispersions, **kw)
    assert a.summary["max_abs_th3"].equals(b.summary["max_abs_th3"])
    assert not a.summary["max_abs_th3"].equals(calm.summary["max_abs_th3"])
    assert (a.summary["status"] == 0).all()
    assert math.isfinite(float(a.summary["final_th3"].abs().max()))


def test_bad_turbulence_is_named_by_the_core() -> None:
    core = CUBIC._core
    good = PARTS["dryden"]._core_spec()[0]
    bad = [
        ({**good, "w20": -1.0}, r"wind\[0\]\.w20 = -1\.0 is out of range; it must be >= 0"),
        ({**good, "lines": 0}, r"wind\[0\]\.lines = 0\.0 is out of range"),
        ({**good, "foot": 0.0}, r"wind\[0\]\.foot = 0\.0 is out of range"),
        ({**good, "sigma": [1.0, math.nan, 1.0]}, r"wind\[0\]\.sigma\[1\] = NaN is not finite"),
        ({**good, "scale_length": [1.0, 1.0, 0.0]}, r"wind\[0\]\.scale_length\[2\] = 0\.0"),
        ({**good, "direction": math.inf}, r"wind\[0\]\.direction = inf"),
        ({**good, "seed": -1}, r"wind part 0 \(dryden\) is malformed"),
        ({"kind": "von_karman"}, r"wind part 0 \(von_karman\) is malformed"),
    ]  # fmt: skip
    for spec, message in bad:
        with pytest.raises(ps.ParameterError, match=message):
            core.with_wind([spec])


def test_a_reseeded_part_is_the_part_built_with_that_seed() -> None:
    """A Monte Carlo sample's turbulence (``_reseeded``, a copy with the sample's seed) is
    the part its constructor builds with that seed, and the seed is checked as there."""
    part = ps.wind.VonKarman("severe", seed=3, direction=40.0, sigma=(1.0, 2.0, 0.5), lines=64)
    built = ps.wind.VonKarman(
        "severe", seed=2**64 - 1, direction=40.0, sigma=(1.0, 2.0, 0.5), lines=64
    )
    assert part._reseeded(2**64 - 1) == built
    assert part.seed == 3
    with pytest.raises(ps.ParameterError, match="seed"):
        part._reseeded(-1)


def test_a_dimensionless_systems_spec_skips_the_copy() -> None:
    """In a dimensionless system's units (the identity) the core takes a part's numbers as
    they are: the same spec as through ``nondimensional``."""
    from parastab.wind import Scales, _core_spec

    air = ps.wind.PowerLaw(0.3, 10.0, 0.2, direction=70.0) + ps.wind.Dryden(0.1, seed=4)
    assert _core_spec(air, CUBIC) == air.nondimensional(Scales(1.0, 1.0))._core_spec()
