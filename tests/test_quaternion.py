"""Quaternion attitudes (docs/theory.md §5.3): runs with ``attitude="quaternion"`` agree
with Euler runs where both are valid, go through 90° where the Euler form stops, and keep
each quaternion's norm."""

from __future__ import annotations

import math
import pickle
from typing import Any

import numpy as np
import pytest

import parastab as ps
from parastab import _attitude, _core
from parastab.reference import quaternion as rq

NAMES = ps.STATE_NAMES
ANGLES = [NAMES.index(f"{a}{j}") for j in "123" for a in ("psi", "th", "phi")]
TIGHT = {"rtol": 1e-11, "atol": 1e-13}


def _angle_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest difference of angles, modulo 2π (ψ and φ near ±180° may wrap)."""
    d = np.angle(np.exp(1j * (a - b)))
    return float(np.abs(d).max())


def tumbling_sample() -> ps.System:
    """The paper's sample with a payload whose coefficients are tabulated to 180° and
    vanish there (C_N = ½ C_Nα sin 2α, C_T = C_T3 cos α), so that its motion stays smooth
    through any incidence: the linear and cubic models' C_N(π) ≠ 0 makes the normal force
    jump where a body flies backwards (docs/theory.md §4.1)."""
    alpha = np.linspace(0.0, math.pi, 37)
    table = ps.aero.Table(alpha=alpha, cn=0.5 * np.sin(2 * alpha), ct=0.5 * np.cos(alpha))
    return ps.paper_sample().replace(aero_payload=table)


def released_at(system: ps.System, degrees: float) -> np.ndarray:
    """The payload alone pitched by ``degrees`` (any angle), still descending at C0."""
    y0 = ps.reference_state(system)
    theta = math.radians(degrees)
    y0[NAMES.index("th3")] = theta
    y0[NAMES.index("u3")] = -math.sin(theta)
    y0[NAMES.index("w3")] = math.cos(theta)
    return y0


def tilts(y: np.ndarray, body: str) -> np.ndarray:
    """The body's angle from the vertical, degrees, from its Euler angles."""
    c = np.cos(y[NAMES.index("th" + body)]) * np.cos(y[NAMES.index("phi" + body)])
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


@pytest.mark.parametrize("degrees", [1.0, 3.0, 5.0])
def test_quaternion_and_euler_runs_agree_on_the_fig9_cases(degrees: float) -> None:
    # Both integrate the same equations at tight tolerances; the difference is the two
    # integrations' errors, measured ~1e-11 at 5°. 1e-8 rad is the issue's bound.
    s = ps.paper_sample(aero="cubic")
    t = np.linspace(0.0, 100.0, 201)
    y0 = ps.pitched_state(s, degrees)
    e = ps.simulate(s, (0.0, 100.0), y0, t_eval=t, **TIGHT)
    q = ps.simulate(s, (0.0, 100.0), y0, t_eval=t, attitude="quaternion", **TIGHT)
    assert e.status == q.status == 0
    assert _angle_gap(e.y[ANGLES], q.y[ANGLES]) < 1e-8
    others = [i for i in range(len(NAMES)) if i not in ANGLES]
    assert np.abs(e.y[others] - q.y[others]).max() < 1e-8
    assert np.abs(e.riser_force - q.riser_force).max() < 1e-8
    assert q.y_quaternion is not None and e.y_quaternion is None


def test_the_fig9_divergence_goes_on_past_the_euler_guard() -> None:
    # 10° of the cubic sample: the Euler run stops at the 89° guard; the quaternion run
    # agrees until then and goes past 90°.
    s = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(s, 10.0)
    e = ps.simulate(s, (0.0, 40.0), y0, **TIGHT)
    assert e.status == 1 and "guard" in e.message
    end = float(e.t[-1])
    t = np.linspace(0.0, end - 1.0, 50)
    q = ps.simulate(s, (0.0, end), y0, t_eval=t, attitude="quaternion", **TIGHT)
    e = ps.simulate(s, (0.0, end), y0, t_eval=t, **TIGHT)
    assert _angle_gap(e.y[ANGLES], q.y[ANGLES]) < 1e-8
    past = ps.simulate(s, (0.0, 25.0), y0, attitude="quaternion", **TIGHT)
    assert past.status == 0
    assert tilts(past.y, "3").max() > 120.0


def random_3d_states(system: ps.System, n: int, seed: int) -> list[np.ndarray]:
    """3-D disturbances of steady descent: the bodies yawed to any heading (each within
    10° of a common one), pitched and rolled by up to 6°, moving and turning."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        y = ps.reference_state(system)
        heading = rng.uniform(-math.pi, math.pi)
        for j in "123":
            y[NAMES.index("psi" + j)] = heading + math.radians(rng.uniform(-10.0, 10.0))
            y[NAMES.index("th" + j)] = math.radians(rng.uniform(-6.0, 6.0))
            y[NAMES.index("phi" + j)] = math.radians(rng.uniform(-6.0, 6.0))
        for n_ in ("u1", "v1", "u3", "v3"):
            y[NAMES.index(n_)] = rng.uniform(-0.05, 0.05)
        for n_ in ("p1", "q1", "p3", "q3"):
            y[NAMES.index(n_)] = rng.uniform(-0.05, 0.05)
        out.append(y)
    return out


def test_random_3d_runs_below_80_degrees_agree() -> None:
    # Over t* = 20 at rtol 1e-11 the two integrations differ by their errors, measured
    # below 4e-9 rad in the angles.
    s = ps.paper_sample(aero="cubic")
    t = np.linspace(0.0, 20.0, 41)
    checked = 0
    for y0 in random_3d_states(s, 8, seed=17):
        e = ps.simulate(s, (0.0, 20.0), y0, t_eval=t, **TIGHT)
        q = ps.simulate(s, (0.0, 20.0), y0, t_eval=t, attitude="quaternion", **TIGHT)
        if e.status != 0 or max(tilts(e.y, j).max() for j in "123") >= 80.0:
            continue
        checked += 1
        assert _angle_gap(e.y[ANGLES], q.y[ANGLES]) < 1e-8
    assert checked >= 6


def test_a_payload_released_at_120_degrees_tumbles_through_90_and_keeps_its_norm() -> None:
    # t* = 1e4: the payload swings from 120° through 90° and settles on its limit cycle
    # (≈ 30°). The projection after each step holds |q| − 1 at rounding: measured 2.2e-16.
    s = tumbling_sample()
    res = ps.simulate(
        s, (0.0, 1e4), released_at(s, 120.0), attitude="quaternion", max_steps=1_000_000
    )
    assert res.status == 0 and res.t[-1] == 1e4
    assert res.y_quaternion is not None
    drift = _attitude.norm_drift(res.y_quaternion, _attitude.QUAT_NAMES)
    assert drift.max() < 1e-12
    tilt = tilts(res.y, "3")
    assert tilt[0] == pytest.approx(120.0)
    assert tilt[-1] < 60.0
    assert np.any(np.abs(tilt - 90.0) < 1.0)  # a step within 1° of 90°
    assert res.constraint_residual.max() < 1e-12


def test_the_plot_shows_the_tumble(tmp_path: Any) -> None:
    # ps.plot.time_history draws a quaternion run's pitch as atan2(−B31, B33): 120° at the
    # release, through 90° continuously, where the derived θ3 would turn back at 90°.
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = tumbling_sample()
    t = np.linspace(0.0, 60.0, 601)
    res = ps.simulate(s, (0.0, 60.0), released_at(s, 120.0), t_eval=t, attitude="quaternion")
    fig, ax = plt.subplots()
    ps.plot.time_history(res, ax, states=("th3",))
    path = tmp_path / "tumble.png"
    fig.savefig(path)
    plt.close(fig)
    assert path.stat().st_size > 0
    pitch = np.asarray(ax.get_lines()[0].get_ydata())  # degrees
    assert pitch[0] == pytest.approx(120.0)
    assert pitch.min() < -90.0  # the first swing carries it past −90° (measured −103°)
    assert np.abs(np.diff(pitch)).max() < 5.0  # continuous: outputs 0.1 t* apart
    assert np.degrees(np.abs(res.y[NAMES.index("th3")])).max() <= 90.0 + 1e-9


def test_a_case_file_and_the_cli_take_the_attitude(tmp_path: Any) -> None:
    from pathlib import Path

    from parastab.__main__ import main

    root = Path(__file__).resolve().parents[1]
    case = ps.load_case(root / "examples" / "tumble.toml")
    assert case.integration.attitude == "quaternion"
    res = case.simulate()
    assert res.status == 0 and res.y_quaternion is not None
    text = (root / "examples" / "tumble.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace('attitude = "quaternion"', 'attitude = "foo"'))
    with pytest.raises(ps.CaseFileError, match=r"integration\.attitude.*euler, quaternion"):
        ps.load_case(bad)
    euler = tmp_path / "euler.toml"
    euler.write_text(text.replace('attitude = "quaternion"', 'attitude = "euler"'))
    with pytest.raises(ps.CaseFileError, match="euler_guard_deg"):
        ps.load_case(euler)  # its payload starts past the Euler guard
    five = root / "examples" / "paper_sample.toml"
    out = tmp_path / "q.csv"
    assert main(["simulate", str(five), "--attitude", "quaternion", "--out", str(out)]) == 0
    import pandas as pd

    q = pd.read_csv(out)
    e = ps.load_case(five).simulate()
    assert list(q.columns[1 : len(NAMES) + 1]) == list(NAMES)
    assert abs(float(q["th3"].iloc[-1]) - float(e.y[NAMES.index("th3"), -1])) < 1e-6


def test_the_reference_quaternion_rhs_matches_the_core() -> None:
    # At any attitude, past 90° too: two implementations (Hamilton products and the 13×13
    # solve against the core's B from q and triangular solve) agree to rounding.
    s = ps.paper_sample(aero="cubic")
    core = s._core.with_attitude("quaternion")
    rng = np.random.default_rng(3)
    for _ in range(50):
        y = ps.reference_state(s) + rng.uniform(-0.3, 0.3, len(NAMES))
        y[ANGLES] = rng.uniform(-math.pi, math.pi, len(ANGLES))
        yq = rq.quaternion_state(y)
        assert np.abs(_attitude.to_quaternion(y, NAMES) - yq).max() < 1e-15
        mine = rq.rhs(s, yq)
        dy, _ = _core.rhs(core, yq, 0.0)
        assert np.abs(mine - dy).max() < 1e-13 * max(1.0, np.abs(mine).max())
        back = rq.euler_state(yq)
        assert np.abs(_attitude.to_euler(yq, _attitude.QUAT_NAMES) - back).max() < 1e-13


def test_the_reference_quaternion_run_agrees_through_90_degrees() -> None:
    # solve_ivp's DOP853 on the reference's rhs against the core's run, from 120°:
    # both at rtol 1e-10; measured agreement ~1e-9.
    s = tumbling_sample()
    t = np.linspace(0.0, 20.0, 41)
    y0 = released_at(s, 120.0)
    _, ref = rq.simulate(s, (0.0, 20.0), y0, t_eval=t)
    core = ps.simulate(s, (0.0, 20.0), y0, t_eval=t, attitude="quaternion", **TIGHT)
    assert core.y_quaternion is not None
    assert np.abs(core.y_quaternion - ref).max() < 1e-7
    assert tilts(core.y, "3").min() < 90.0


def test_events_dense_output_and_pickle_of_a_quaternion_run() -> None:
    s = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(s, 10.0)
    kw: dict[str, Any] = {"attitude": "quaternion", "dense_output": True, **TIGHT}
    res = ps.simulate(s, (0.0, 40.0), y0, events=[ps.events.angle("th3", 60.0)], **kw)
    euler = ps.simulate(s, (0.0, 40.0), y0, events=[ps.events.angle("th3", 60.0)], **TIGHT)
    assert res.status == euler.status == 1
    assert res.t_events[0][0] == pytest.approx(euler.t_events[0][0], abs=1e-8)
    assert abs(res.y_events[0][0, NAMES.index("th3")]) == pytest.approx(math.radians(60.0))
    assert res.sol is not None
    mid = float(res.t[len(res.t) // 2])
    assert np.abs(res.sol([mid])[:, 0] - res.y[:, len(res.t) // 2]).max() < 1e-12
    again = pickle.loads(pickle.dumps(res))
    assert again == res
    # A callable sees the Euler layout.
    seen: list[int] = []

    def g(t: float, y: np.ndarray) -> float:
        seen.append(len(y))
        return 1.0

    ps.simulate(s, (0.0, 1.0), y0, events=[g], attitude="quaternion")
    assert set(seen) == {len(NAMES)}


def test_a_lagged_quaternion_run_agrees_with_the_euler_one() -> None:
    s = ps.paper_sample(aero="cubic", tau1=0.3, tau3=0.1)
    t = np.linspace(0.0, 40.0, 81)
    y0 = ps.pitched_state(s, 5.0)
    e = ps.simulate(s, (0.0, 40.0), y0, t_eval=t, **TIGHT)
    q = ps.simulate(s, (0.0, 40.0), y0, t_eval=t, attitude="quaternion", **TIGHT)
    assert e.y.shape == q.y.shape == (len(s.state_names), t.size)
    assert np.abs(e.y - q.y).max() < 1e-8


@pytest.mark.parametrize("bad", ["foo", "Euler", 3, None])
def test_a_bad_attitude_is_a_parameter_error(bad: object) -> None:
    s = ps.paper_sample()
    with pytest.raises(ps.ParameterError, match=r"attitude = .* 'euler' or 'quaternion'"):
        ps.simulate(s, (0.0, 1.0), ps.reference_state(s), attitude=bad)  # type: ignore[arg-type]


def test_pure_delays_refuse_quaternions() -> None:
    s = ps.paper_sample(tau1=0.1, lag="delay")
    with pytest.raises(ps.ParameterError, match="attitude = 'quaternion'"):
        ps.simulate(s, (0.0, 1.0), ps.reference_state(s), attitude="quaternion")


@pytest.mark.parametrize("simd", [False, True])
def test_batches_take_the_attitude_in_lanes_and_one_by_one(simd: bool) -> None:
    # Five Fig. 9 runs, the 10° one diverging: the same outcomes, and the sampled states
    # (Euler layout) agree to the integrations' errors (measured 1.6e-11).
    s = ps.paper_sample(aero="cubic")
    y0 = np.array([ps.pitched_state(s, d) for d in (1.0, 3.0, 5.0, 10.0, 2.0)])
    t = np.linspace(0.0, 50.0, 11)
    kw: dict[str, Any] = {"t_eval": t, "simd": simd, "rtol": 1e-10, "atol": 1e-12}
    e = ps.simulate_batch(s, (0.0, 50.0), y0, **kw)
    q = ps.simulate_batch(s, (0.0, 50.0), y0, attitude="quaternion", **kw)
    assert list(e.summary["status"]) == list(q.summary["status"])
    assert list(e.summary["diverged"]) == list(q.summary["diverged"])
    assert np.allclose(e.summary["t_final"], q.summary["t_final"], atol=1e-7)
    assert e.y.shape == q.y.shape
    assert np.nanmax(np.abs(e.y - q.y)) < 1e-8
    with pytest.raises(ps.ParameterError, match="attitude"):
        ps.simulate_batch(s, (0.0, 1.0), y0, attitude="euler angles")


def test_a_batch_of_tumbles_passes_the_guard_that_stops_the_euler_batch() -> None:
    # Released at 100°-150°, each payload swings down through 90°; from 120° and 150° it
    # swings back up through 89° at t* ≈ 18 (the divergence event), from 100° it settles.
    # The batch agrees with simulate's runs; the Euler form cannot start there.
    s = tumbling_sample()
    starts = (100.0, 120.0, 150.0)
    y0 = np.array([released_at(s, d) for d in starts])
    with pytest.raises(ps.ParameterError, match="euler_guard_deg"):
        ps.simulate_batch(s, (0.0, 200.0), y0)
    q = ps.simulate_batch(s, (0.0, 200.0), y0, attitude="quaternion", divergence_deg=89.0)
    for i, d in enumerate(starts):
        one = ps.simulate(
            s,
            (0.0, 200.0),
            released_at(s, d),
            attitude="quaternion",
            events=[ps.events.divergence(89.0)],
        )
        assert int(q["status"][i]) == one.status
        assert float(q["t_final"][i]) == pytest.approx(float(one.t[-1]), abs=1e-6)
    assert list(q["status"]) == [0, 1, 1]


def test_monte_carlo_takes_the_attitude() -> None:
    s = ps.paper_sample(aero="cubic")
    kw: dict[str, Any] = {
        "seed": 5,
        "t_span": (0.0, 100.0),
        "initial_pitch_deg": 5.0,
        "progress": False,
        "rtol": 1e-10,
        "atol": 1e-12,
    }
    spread = {"CNa1": ps.dist.Normal(0.1, 0.02)}
    e = ps.monte_carlo(s, 16, spread, **kw)
    q = ps.monte_carlo(s, 16, spread, attitude="quaternion", **kw)
    assert list(e.summary["diverged"]) == list(q.summary["diverged"])
    # The largest |θ3| over the steps: the steps differ by the integrations' errors.
    assert np.allclose(e.summary["max_abs_th3"], q.summary["max_abs_th3"], atol=1e-5)
    assert np.allclose(e.summary["final_th3"], q.summary["final_th3"], atol=1e-8)


def test_the_tangent_jacobian_is_the_euler_one_at_steady_descent() -> None:
    # At zero attitude the rotation vector's components are δφ, δθ, δψ: the same matrix,
    # to rounding; with lags too.
    for s in (ps.paper_sample(aero="cubic"), ps.paper_sample(aero="cubic", tau1=0.3)):
        y = ps.reference_state(s)
        euler = ps.jacobian(s, y)
        tangent = ps.jacobian(s, y, attitude="quaternion")
        assert tangent.shape == euler.shape
        assert np.abs(tangent - euler).max() < 1e-14 * max(1.0, np.abs(euler).max())
    with pytest.raises(ps.ParameterError, match="attitude"):
        ps.jacobian(s, y, attitude="foo")


def test_the_tangent_jacobian_past_90_degrees_matches_differences() -> None:
    # At a tumbled state (θ3 = 120°, every rate and angle non-zero), where no Euler
    # Jacobian exists near θ = 90°: P f(q̂ + E x) differenced centrally (h = 1e-6:
    # truncation ~1e-12, rounding ~1e-10) against P J E.
    s = ps.paper_sample(aero="cubic")
    rng = np.random.default_rng(8)
    y = released_at(s, 120.0) + rng.uniform(-0.05, 0.05, len(NAMES))
    tangent = ps.jacobian(s, y, attitude="quaternion", full=True)
    core = s._core.with_attitude("quaternion")
    yq = _attitude.to_quaternion(y, NAMES)
    e, p = _attitude.tangent_maps(yq, _attitude.QUAT_NAMES)
    assert np.abs(p @ e - np.eye(len(NAMES))).max() < 1e-15
    h = 1e-6
    for k in range(len(NAMES)):
        up, _ = _core.rhs(core, np.ascontiguousarray(yq + h * e[:, k]), 0.0)
        down, _ = _core.rhs(core, np.ascontiguousarray(yq - h * e[:, k]), 0.0)
        column = p @ (up - down) / (2 * h)
        assert np.abs(column - tangent[:, k]).max() < 1e-8, NAMES[k]


def test_winds_that_vary_in_space_read_the_quaternion_layouts_position() -> None:
    # A shear and a gust by altitude: the wind is looked up where each body is, which the
    # quaternion layout keeps at other indices; in lanes too.
    s = ps.paper_sample(aero="cubic")
    y0 = ps.released_state(s, 60.0, pitch_deg=5.0)
    wind = ps.wind.PowerLaw(0.1, h_ref=10.0, exponent=1 / 7) + ps.wind.CosineGust(
        0.05, 90.0, onset=40.0, rise=5.0, hold=0.0, fall=5.0, trigger="altitude"
    )
    t = np.linspace(0.0, 40.0, 21)
    kw: dict[str, Any] = {"t_eval": t, "wind": wind, **TIGHT}
    e = ps.simulate(s, (0.0, 40.0), y0, **kw)
    q = ps.simulate(s, (0.0, 40.0), y0, attitude="quaternion", **kw)
    assert e.status == q.status == 0
    assert np.abs(e.y - q.y).max() < 1e-8
    lanes = ps.simulate_batch(s, (0.0, 40.0), y0, attitude="quaternion", **kw)
    assert np.nanmax(np.abs(lanes.y[0] - e.y)) < 1e-8


def test_a_quaternion_run_takes_y0_in_its_own_layout() -> None:
    s = ps.paper_sample(aero="cubic")
    y0 = ps.pitched_state(s, 5.0)
    yq = _attitude.to_quaternion(y0, NAMES)
    a = ps.simulate(s, (0.0, 20.0), y0, attitude="quaternion")
    b = ps.simulate(s, (0.0, 20.0), yq, attitude="quaternion")
    assert a == b
    with pytest.raises(ps.ParameterError, match="y0"):
        ps.simulate(s, (0.0, 1.0), yq[:-1], attitude="quaternion")


def test_quaternion_trims_are_the_euler_ones() -> None:
    # The Newton solve in the tangent space finds the same trims (gauge-invariant
    # quantities to rounding): the table canopy's glide from a disturbed guess, and the
    # cubic sample's trim from a payload at 100°, whose iterates cross 90°.
    from .test_table_trim import SYSTEM

    cubic = ps.paper_sample(aero="cubic")
    glide = ps.trims(SYSTEM, (0.0, 1.2), n_starts=7)[1]
    for system, guess in ((SYSTEM, glide.state + 0.01), (cubic, released_at(cubic, 100.0))):
        e = ps.trim(system, guess)
        q = ps.trim(system, guess, attitude="quaternion")
        assert q.residual_norm < 1e-12
        for name in ("alpha1", "alpha3", "glide_angle", "descent_speed", "tilt1", "tilt3"):
            assert getattr(q, name) == pytest.approx(getattr(e, name), abs=1e-12), name
    assert ps.trim(cubic, attitude="quaternion").iterations == 0
    with pytest.raises(ps.ParameterError, match="attitude"):
        ps.trim(cubic, attitude="quat")
