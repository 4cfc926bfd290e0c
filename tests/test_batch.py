"""Batches of nonlinear runs: each summary is what a single simulate reports."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

import parastab as ps

from .test_wind_runs import in_wind

FIG9 = ps.paper_sample("cubic")
TH = [ps.STATE_NAMES.index(n) for n in ("th1", "th2", "th3")]


def test_summaries_match_single_runs() -> None:
    pitches = [1.0, 5.0, 8.0, 10.0, 12.0]
    systems = [FIG9, FIG9.replace(CNa1=1.2), FIG9, FIG9.replace(r1g=0.08), FIG9]
    y0 = np.array([ps.pitched_state(s, d) for s, d in zip(systems, pitches, strict=True)])
    df = ps.simulate_batch(systems, (0.0, 300.0), y0, rtol=1e-8, atol=1e-10, simd=False)
    assert len(df) == 5
    for i, (s, d) in enumerate(zip(systems, pitches, strict=True)):
        one = ps.simulate(
            s,
            (0.0, 300.0),
            ps.pitched_state(s, d),
            rtol=1e-8,
            atol=1e-10,
            events=[ps.events.angle("th3", 60.0)],
        )
        row = df.iloc[i]
        # Same integrator, same steps: the summaries are the single run's, exactly.
        assert row.diverged == (len(one.t_events[0]) > 0)
        if row.diverged:
            assert row.t_divergence == one.t_events[0][0]
            assert row.status == 1
        else:
            assert math.isnan(row.t_divergence) and row.status == one.status
        assert row.max_abs_th3 == np.max(np.abs(one.y[TH[2]]))
        assert row.max_abs_th1 == np.max(np.abs(one.y[TH[0]]))
        np.testing.assert_array_equal([row.final_th1, row.final_th2, row.final_th3], one.y[TH, -1])
        # Except the force: the batch takes it from the step's last stage, at the state
        # before the constraint projection moved it by rounding (~1e-16).
        assert row.min_riser_force == pytest.approx(np.min(one.riser_force), rel=1e-13)
        assert row.slack == (np.min(one.riser_force) < 0)
        assert row.nfev == one.nfev
    # docs/theory.md §2.7 item 6: 5° holds, 10° diverges (rows 1 and 3: the 5° and 10° runs).
    assert pitches[1] == 5.0 and pitches[3] == 10.0
    assert not df.diverged[1] and df.diverged[3]

    # The SIMD lanes integrate the same ODE with the same controller; only the rounding of
    # sin, cos and atan2 differs (~1e-13 in f). At rtol 1e-8 over t* = 300 that moves the
    # summaries by ~1e-9, so 1e-6 relative (with 1e-8 absolute near zero) is a safe bound
    # that still catches any real difference, which would show at the 1e-8 tolerance scale.
    lanes = ps.simulate_batch(systems, (0.0, 300.0), y0, rtol=1e-8, atol=1e-10, simd=True)
    pd.testing.assert_series_equal(lanes.status, df.status)
    pd.testing.assert_series_equal(lanes.diverged, df.diverged)
    for column in df.columns.drop(["status", "diverged", "slack", "nfev"]):
        np.testing.assert_allclose(lanes[column], df[column], rtol=1e-6, atol=1e-8, err_msg=column)
    np.testing.assert_allclose(lanes.nfev, df.nfev, rtol=0.03)


@pytest.mark.parametrize("simd", [True, False])
def test_results_do_not_depend_on_threads_or_companions(simd: bool) -> None:
    y0 = np.array([ps.pitched_state(FIG9, d) for d in np.linspace(0.5, 11.0, 12)])
    one = ps.simulate_batch(FIG9, (0.0, 100.0), y0, n_threads=1, simd=simd)
    two = ps.simulate_batch(FIG9, (0.0, 100.0), y0, n_threads=2, simd=simd)
    pd.testing.assert_frame_equal(one, two)
    # A run's lanes companions change with the batch; its result must not.
    alone = ps.simulate_batch(FIG9, (0.0, 100.0), y0[5], simd=simd)
    pd.testing.assert_series_equal(alone.iloc[0], one.iloc[5], check_names=False)
    assert ps.simulate_batch(FIG9, (0.0, 1.0), np.empty((0, 24))).empty


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"y0": np.zeros((3, 23))}, r"shape \(3, 23\)"),
        ({"y0": np.full(24, math.nan)}, r"y0\[0, 0\] = nan"),
        ({"systems": [FIG9, FIG9], "y0": np.zeros((3, 24))}, "do not match"),
        ({"systems": ["sample"]}, "not a parastab.System"),
        ({"rtol": 0.0}, "rtol = 0.0"),
        ({"divergence_deg": 95.0}, "divergence_deg = 95.0"),
        ({"t_span": (5.0, 1.0)}, "tf > t0"),
        ({"n_threads": 0}, "n_threads = 0"),
        ({"y0": ps.pitched_state(FIG9, 89.5)}, "euler_guard_deg"),
    ],
)
def test_bad_input(kwargs: dict[str, object], message: str) -> None:
    args: dict[str, object] = {
        "systems": FIG9,
        "t_span": (0.0, 10.0),
        "y0": ps.reference_state(FIG9),
    }
    args.update(kwargs)
    with pytest.raises(ps.ParameterError, match=message):
        ps.simulate_batch(**args)  # type: ignore[arg-type]


@pytest.mark.parametrize("simd", [False, True])
def test_trajectories_on_t_eval(simd: bool) -> None:
    pitches = [5.0, 10.0]
    y0 = np.array([ps.pitched_state(FIG9, d) for d in pitches])
    t_eval = np.linspace(0.0, 60.0, 121)
    out = ps.simulate_batch(FIG9, (0.0, 60.0), y0, rtol=1e-9, atol=1e-12, t_eval=t_eval, simd=simd)
    assert isinstance(out, ps.BatchResult)
    assert out.y.shape == (2, 24, 121)
    np.testing.assert_array_equal(out.t, t_eval)
    for i, d in enumerate(pitches):
        one = ps.simulate(
            FIG9,
            (0.0, 60.0),
            ps.pitched_state(FIG9, d),
            rtol=1e-9,
            atol=1e-12,
            t_eval=t_eval,
            events=[ps.events.angle("th3", 60.0)],
        )
        reached = one.t.size
        # Scalar: the same integrator and dense output, so the same numbers. Lanes: the same
        # up to the rounding of sin, cos and atan2, ~1e-10 at rtol 1e-9; 1e-7 bounds it.
        if simd:
            np.testing.assert_allclose(out.y[i, :, :reached], one.y, rtol=0, atol=1e-7)
        else:
            np.testing.assert_array_equal(out.y[i, :, :reached], one.y)
        assert np.isnan(out.y[i, :, reached:]).all()
        pd.testing.assert_series_equal(
            out.summary.iloc[i],
            ps.simulate_batch(FIG9, (0.0, 60.0), y0[i], rtol=1e-9, atol=1e-12, simd=simd).iloc[0],
            check_names=False,
        )
    # docs/theory.md §2.7 item 6: the 10° run diverges near t* = 24, so its trajectory stops there.
    assert out.summary.diverged[1] and 40 < np.isfinite(out.y[1, 0]).sum() < 60


@pytest.mark.parametrize(
    ("t_eval", "message"),
    [
        ([0.0, 2.0, 1.0], r"t_eval\[2\] = 1\.0 is out of range; times must increase"),
        ([0.0, 11.0], r"t_eval\[1\] = 11\.0 is out of range; it must lie within"),
        ([math.nan], r"t_eval\[0\] = nan is not finite"),
        ([], "must be 1-D and not empty"),
    ],
)
def test_bad_t_eval(t_eval: list[float], message: str) -> None:
    with pytest.raises(ps.ParameterError, match=message):
        ps.simulate_batch(FIG9, (0.0, 10.0), ps.pitched_state(FIG9, 1.0), t_eval=t_eval)


PEAK_SCRIPT = """
import resource, numpy as np, parastab as ps
F = ps.paper_sample(aero="cubic", CNa1=1.0)
y0 = np.array([ps.pitched_state(F, d) for d in np.linspace(1, 6, 400)])
t = np.linspace(0, 100, 2000)
ps.simulate_batch(F, (0, 100), y0[:4], t_eval=t)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
r = ps.simulate_batch(F, (0, 100), y0, t_eval=t)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print((peak - base) * 1024 / r.y.nbytes)
"""


def test_trajectories_peak_near_one_copy() -> None:
    # Issue 13 item 9: 400 runs on 2000 output times (146 MiB of states). The result once,
    # plus at most 16 MiB of states in flight in the core, plus allocator slack: under 1.3
    # copies (measured 1.04). Before, the core's states and a transposed copy made it 2.5.
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, "-c", PEAK_SCRIPT], capture_output=True, text=True, check=True
    )
    assert float(done.stdout) < 1.3


def _released(system: ps.System, pitch_deg: float, altitude: float) -> np.ndarray:
    """The pitched state moved up so that z = −altitude at the parachute CG."""
    y = ps.pitched_state(system, pitch_deg)
    y[ps.STATE_NAMES.index("z")] -= altitude
    return y


@pytest.mark.parametrize("simd", [True, False])
def test_ground_lands_where_the_simulate_ground_event_does(simd: bool) -> None:
    y0 = ps.pitched_state(FIG9, 5.0)
    df = ps.simulate_batch(
        FIG9,
        (0.0, 200.0),
        _released(FIG9, 5.0, 60.0),
        rtol=1e-10,
        atol=1e-12,
        ground=True,
        simd=simd,
    )
    one = ps.simulate(
        FIG9, (0.0, 200.0), y0, rtol=1e-10, atol=1e-12, events=[ps.events.ground(60.0)]
    )
    row = df.iloc[0]
    # Still air is the same at every height: landing from 60 L up is simulate's ground
    # event 60 L below z = 0. Same steps, so the event times agree to its location (1e-9).
    assert row.landed and row.status == 0 and not row.diverged
    assert row.t_landing == pytest.approx(one.t_events[0][0], abs=1e-9)
    assert row.final_altitude == pytest.approx(0.0, abs=1e-9)
    names = ps.STATE_NAMES
    # The rates and angles at the landing are the reference run's at its end.
    for name in ("q1", "q3", "th3"):
        assert row[f"final_{name}"] == pytest.approx(one.y[names.index(name), -1], abs=1e-8)
    assert row.final_tilt3 == pytest.approx(abs(one.y[names.index("th3"), -1]), abs=1e-8)


def test_a_run_that_does_not_reach_the_ground_has_not_landed() -> None:
    df = ps.simulate_batch(FIG9, (0.0, 30.0), _released(FIG9, 5.0, 60.0), ground=True)
    assert not df.landed[0] and math.isnan(df.t_landing[0]) and df.status[0] == 0
    assert df.final_altitude[0] == pytest.approx(60.0 - 30.0 - 1.0, abs=0.5)


def test_uniform_wind_drift_is_wind_times_flight_time() -> None:
    wind = ps.wind.Uniform(0.05, direction=90.0)  # from the east: blows towards the west
    y0 = _released(FIG9, 3.0, 40.0)
    calm, windy = (
        ps.simulate_batch(
            FIG9,
            (0.0, 200.0),
            y0 if w is None else in_wind(y0, w),
            ground=True,
            wind=w,
            rtol=1e-10,
            atol=1e-12,
        ).iloc[0]
        for w in (None, wind)
    )
    # Galilean invariance: the same flight, carried by W·t.
    assert windy.t_landing == pytest.approx(calm.t_landing, rel=1e-9)
    assert windy.final_east == pytest.approx(calm.final_east - 0.05 * calm.t_landing, abs=1e-8)
    assert windy.final_north == pytest.approx(calm.final_north, abs=1e-8)
    assert abs(windy.drift - 0.05 * calm.t_landing) <= calm.drift + 1e-8


def test_ground_refuses_a_start_on_the_ground() -> None:
    with pytest.raises(ps.ParameterError, match="starting altitude of run 1"):
        ps.simulate_batch(
            FIG9,
            (0.0, 10.0),
            [_released(FIG9, 0.0, 10.0), ps.pitched_state(FIG9, 0.0)],
            ground=True,
        )


def test_a_tumble_out_of_the_pitch_plane_diverges() -> None:
    # The whole system rolled by φ = 10° instead of pitched by θ = 10°: the same motion
    # turned a quarter about the vertical, so it diverges at the same time, by the
    # payload's angle from the vertical (|θ3| stays 0).
    pitched = ps.pitched_state(FIG9, 10.0)
    rolled = ps.reference_state(FIG9)
    phi = math.radians(10.0)
    names = ps.STATE_NAMES
    for body in "13":
        rolled[names.index("v" + body)] = math.sin(phi)
        rolled[names.index("w" + body)] = math.cos(phi)
    for body in "123":
        rolled[names.index("phi" + body)] = phi
    assert np.max(np.abs(ps.constraint_residual(FIG9, rolled))) < 1e-15
    for simd in (True, False):
        df = ps.simulate_batch(
            FIG9, (0.0, 100.0), [pitched, rolled], rtol=1e-10, atol=1e-12, simd=simd
        )
        assert df.diverged.all() and (df.status == 1).all()
        assert df.t_divergence[1] == pytest.approx(df.t_divergence[0], abs=1e-6)
        assert df.max_abs_th3[1] < 1e-9  # the pitch never moved
