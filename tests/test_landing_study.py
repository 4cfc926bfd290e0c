"""Landing studies: Monte Carlo runs released at an altitude, and where they land."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

import parastab as ps
from parastab import _layout as layout

from .strategies import PHYSICAL
from .test_wind_runs import in_wind

FIG9 = ps.paper_sample("cubic")
SYSTEM = ps.System.from_physical(**PHYSICAL)
SCALES = ps.wind.Scales.of(SYSTEM)
Z = layout.POSITION[2]


def released(system: ps.System, pitch_deg: float, altitude: float) -> np.ndarray:
    """The pitched state with the payload CG at ``altitude`` (units of L)."""
    y = ps.pitched_state(system, pitch_deg)
    y[Z] -= altitude + ps.payload_position(system, y)[2]
    return y


def study(n: int = 12, **kwargs: object) -> ps.MonteCarloResult:
    args: dict[str, object] = {
        "seed": 11,
        "t_span": (0.0, 120.0),
        "progress": False,
        "chunk_size": 5,
        "release_altitude": 60.0,
    }
    args.update(kwargs)
    dispersions = args.pop("dispersions", {"initial_pitch_deg": ps.dist.Uniform(0.0, 4.0)})
    return ps.monte_carlo(FIG9, n, dispersions, **args)  # type: ignore[arg-type]


def test_each_landing_is_its_own_batch_run() -> None:
    # Uniform: the wind at each body is the wind at the parachute CG, as in_wind moves it.
    wind = ps.wind.Uniform(0.05, direction=45.0)
    mc = study(wind=wind)
    assert mc.landing_units == "L" and mc.summary["landed"].all()
    for i in (0, 7):
        row = mc.summary.iloc[i]
        y0 = in_wind(released(FIG9, float(row.initial_pitch_deg), 60.0), wind)
        one = ps.simulate_batch(FIG9, (0.0, 120.0), y0, wind=wind, ground=True).iloc[0]
        pd.testing.assert_series_equal(one, row[one.index], check_names=False)
        # The landing columns are the batch's own, in units of L and t*.
        assert row.landing_north_L == one.final_north and row.landing_east_L == one.final_east
        assert row.drift_L == one.drift and row.time_of_flight_tstar == one.t_landing


def test_landing_is_reproducible_for_any_chunking() -> None:
    wind = ps.wind.Uniform(0.02, direction=200.0)
    a = study(wind=wind, n_threads=1)
    b = study(wind=wind, n_threads=2, chunk_size=3)
    pd.testing.assert_frame_equal(a.summary, b.summary)
    assert a == b


def test_physical_landing_columns_are_metres_and_seconds() -> None:
    mc = ps.monte_carlo(
        SYSTEM,
        6,
        {"initial_pitch_deg": ps.dist.Uniform(0.0, 6.0)},
        seed=2,
        t_span=(0.0, 80.0),
        progress=False,
        release_altitude=150.0,  # metres
        wind=ps.wind.Uniform(3.0, direction=270.0),  # 3 m/s from the west
    )
    s = mc.summary
    assert mc.landing_units == "m" and s["landed"].all()
    # Released 150 m up: the payload CG starts at 150/L and lands where h = 0.
    assert np.allclose(s.landing_north_m, s.final_north * SCALES.length, rtol=1e-15)
    assert np.allclose(s.time_of_flight_s, s.t_landing * SCALES.time, rtol=1e-15)
    # Carried east by the wind for the whole fall, at about C0 down: ~3 m/s × 150/C0.
    expected = 3.0 * 150.0 / SCALES.speed
    assert np.allclose(s.landing_east_m, expected, rtol=0.05)
    assert np.allclose(s.time_of_flight_s, 150.0 / SCALES.speed, rtol=0.05)


def test_a_uniform_wind_only_drifts_the_landing() -> None:
    # Galilean invariance: each sample lands W·t from where it lands in calm air.
    calm = study()
    w = 0.03
    windy = study(wind=ps.wind.Uniform(w, direction=180.0))  # from the south: north-going
    a, b = calm.summary, windy.summary
    assert np.allclose(b.time_of_flight_tstar, a.time_of_flight_tstar, rtol=1e-7)
    assert np.allclose(b.landing_east_L, a.landing_east_L, atol=1e-6)
    assert np.allclose(b.landing_north_L - a.landing_north_L, w * a.time_of_flight_tstar, atol=1e-6)


def test_wind_numbers_can_be_dispersed() -> None:
    wind = ps.wind.Uniform(0.0, direction=180.0) + ps.wind.Uniform(0.01, direction=90.0)
    mc = study(
        wind=wind,
        dispersions={"wind.0.speed": ps.dist.Uniform(0.0, 0.05)},
    )
    s = mc.summary
    assert list(s.columns[:2]) == ["sample", "wind.0.speed"]
    # Each sample flies in its own wind: drift north is its speed × the flight time.
    calm = study(wind=ps.wind.Uniform(0.01, direction=90.0), dispersions={})
    calm_north = calm.summary.landing_north_L
    gained = s.landing_north_L - calm_north
    assert np.allclose(gained, s["wind.0.speed"] * s.time_of_flight_tstar, atol=1e-6)


def test_scatter_and_report() -> None:
    mc = study(n=40, wind=ps.wind.Uniform(0.02), dispersions={"CNa1": ps.dist.Normal(1.0, 0.2)})
    points = mc.landing_points()
    assert points.shape == (40, 2)
    scatter = mc.landing_scatter()
    assert np.allclose(scatter.mean, points.mean(axis=0), rtol=1e-12)
    report = mc.report()
    assert report["landed"] == 40 and report["landing_units"] == "L"
    assert report["landing_scatter"]["r50"] == scatter.r50
    json.dumps(report)  # JSON-ready


def test_unlanded_samples_have_no_landing_point() -> None:
    mc = study(t_span=(0.0, 20.0))
    assert not mc.summary["landed"].any()
    assert mc.summary["landing_north_L"].isna().all()
    assert mc.landing_points().shape == (0, 2)
    with pytest.raises(ps.ParameterError, match="0 samples landed"):
        mc.landing_scatter()


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"release_altitude": -1.0}, "release_altitude"),
        ({"release_altitude": float("nan")}, "release_altitude"),
        ({"dispersions": {"wind.0.speed": ps.dist.Uniform(0.0, 1.0)}}, "cannot disperse"),
        (
            {
                "wind": ps.wind.Uniform(0.1),
                "dispersions": {"wind.0.sped": ps.dist.Uniform(0.0, 1.0)},
            },
            "wind.0.speed",
        ),
        (
            {
                "wind": ps.wind.Uniform(0.1),
                "dispersions": {"wind.0.speed": ps.dist.Uniform(-2.0, -1.0)},
            },
            "sample 0: speed",
        ),
    ],
)
def test_bad_input(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ps.ParameterError, match=message):
        study(n=2, **kwargs)


def test_a_study_without_release_has_no_landing() -> None:
    mc = ps.monte_carlo(FIG9, 2, {}, seed=1, t_span=(0.0, 5.0), progress=False)
    assert mc.landing_units is None
    with pytest.raises(ps.ParameterError, match="release_altitude"):
        mc.landing_points()


@pytest.mark.parametrize(
    "wind",
    [None, ps.wind.PowerLaw(0.08, 10.0, 0.2, direction=300.0)],
    ids=["calm", "shear"],
)
def test_the_landing_matches_the_reference(wind: ps.wind.WindPart | None) -> None:
    # The reference's own ground event on solve_ivp, from the same release: the landing
    # time and point within what the two integrators' tolerances allow.
    y0 = released(FIG9, 4.0, 40.0)
    if wind is not None:
        y0 = in_wind(y0, wind)
    ours = ps.simulate_batch(
        FIG9, (0.0, 100.0), y0, ground=True, wind=wind, rtol=1e-10, atol=1e-12
    ).iloc[0]
    event = ps.reference.GroundEvent(FIG9)
    ref = ps.reference.simulate(
        FIG9,
        (0.0, 100.0),
        y0,
        rtol=1e-11,
        atol=1e-13,
        events=[event],
        wind=wind,
        method="DOP853",
    )
    assert ours.landed and ref.t_events is not None and ref.y_events is not None
    (t_ref,), (y_ref,) = ref.t_events[0], ref.y_events[0]
    assert ours.t_landing == pytest.approx(t_ref, abs=1e-7)
    assert abs(event.payload_z(y_ref)) < 1e-9
    landing = event.payload_position(y_ref)
    assert ours.final_north == pytest.approx(landing[0], abs=1e-7)
    assert ours.final_east == pytest.approx(landing[1], abs=1e-7)
    assert ours.final_q3 == pytest.approx(y_ref[ps.STATE_NAMES.index("q3")], abs=1e-7)


def test_each_sample_meets_its_own_reproducible_turbulence() -> None:
    turbulence = ps.wind.Dryden(0.05, seed=9, sigma=0.02, scale_length=20.0)
    mc = study(n=6, wind=turbulence, dispersions={})
    s = mc.summary
    # Identical inputs, different turbulence: every sample lands somewhere else.
    assert s["landed"].all() and s["landing_east_L"].nunique() == 6
    # Sample 4 is a batch run in the turbulence seeded from (study seed, 4, part seed).
    seed = int(np.random.SeedSequence([11, 4, 9]).generate_state(1, np.uint64)[0])
    own = ps.wind.Dryden(0.05, seed=seed, sigma=0.02, scale_length=20.0)
    y0 = ps.released_state(FIG9, 60.0, wind=own)
    one = ps.simulate_batch(FIG9, (0.0, 120.0), y0, wind=own, ground=True).iloc[0]
    pd.testing.assert_series_equal(one, s.iloc[4][one.index], check_names=False)
    # And the study repeats itself.
    assert study(n=6, wind=turbulence, dispersions={}, chunk_size=4) == mc
