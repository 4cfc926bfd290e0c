"""The elastic riser in the reference (docs/theory.md §5.4): its equilibrium, its rows against
the rigid model's, its convergence to the rigid riser as the stiffness grows, and a riser
that goes slack and snatches taut again. The core's elastic riser will be checked against it."""

from __future__ import annotations

import numpy as np
import pytest

from parastab import ParameterError
from parastab import reference as ref
from parastab.reference import elastic as el
from parastab.reference.model import _prepare, _solve

SAMPLE = ref.paper_sample()
MODEL = _prepare(SAMPLE)
AT = {name: i for i, name in enumerate(el.ELASTIC_STATE_NAMES)}
DYNAMIC = [AT[n] for n in el.ELASTIC_STATE_NAMES if n not in ("x", "y", "z", "x3", "y3", "z3")]


@pytest.mark.parametrize("stiffness", [10.0, 1e3, 1e6])
def test_steady_descent_is_an_equilibrium_for_any_stiffness(stiffness: float) -> None:
    riser = el.ElasticRiser(stiffness, damping_ratio=0.1)
    y = el.elastic_state(SAMPLE, ref.reference_state(SAMPLE), riser)
    dy, f = el.elastic_rhs(SAMPLE, riser, y)
    # The natural length is r2/(1 + f0/κ): the force is f0 up to the rounding of
    # K (r2 − ℓ0), a difference of two lengths ~f0/κ apart (relative error ~κ·1e-16).
    assert f == pytest.approx(MODEL.f0, abs=1e-15 * stiffness + 1e-15)
    assert np.abs(dy[DYNAMIC]).max() <= 1e-15 * stiffness + 1e-15
    # Both bodies descend at the steady speed.
    assert dy[AT["z"]] == pytest.approx(1.0) and dy[AT["z3"]] == pytest.approx(1.0)
    assert el.riser_length(SAMPLE, y) == pytest.approx(MODEL.r2, rel=1e-14)


def test_with_the_rigid_riser_force_the_bodies_move_as_in_the_rigid_model() -> None:
    # The rows are the rigid model's (§1.7) with f given: at a rigid state (ℓ = r2, the
    # riser's axis) and the rigid model's force, every derivative they share agrees.
    y24 = ref.pitched_state(SAMPLE, 7.0)
    for name, value in (("q3", 0.03), ("p1", -0.02), ("v3", 0.01), ("psi3", 0.2)):
        y24[ref.STATE_NAMES.index(name)] = value
    riser = el.ElasticRiser(1e4)
    y = el.elastic_state(SAMPLE, y24, riser, settled=False)
    line = el._line(MODEL, y)
    rigid_force = _solve(MODEL, y24).f
    dy = el._derivative(MODEL, y, 0.0, None, rigid_force, line)
    rigid = ref.rhs(SAMPLE, y24)
    for name in el.ELASTIC_STATE_NAMES:
        if name in ref.STATE_NAMES:
            assert dy[AT[name]] == pytest.approx(rigid[ref.STATE_NAMES.index(name)], abs=1e-15)
    # The payload CG moves with the rigid model's payload: d/dt of §1.2's position.
    b3 = line.b3
    assert np.allclose(dy[[AT["x3"], AT["y3"], AT["z3"]]], b3 @ y24[3:6], atol=1e-15)


def test_the_elastic_riser_converges_to_the_rigid_one_like_one_over_stiffness() -> None:
    # Fig. 9's 5° case over t* 0–10 (two pendulum swings), κ over two decades, the riser
    # stretched at the start to carry the rigid model's force. Both the payload's pitch and
    # the riser force differ from the rigid model's by O(1/κ) (the axial mode, damped, is
    # driven quasi-statically): a fitted slope of −1 in log–log. The integration errors
    # (rtol 1e-10) are far below the smallest difference (~1e-10 in θ3 at κ = 1e5).
    y24 = ref.pitched_state(SAMPLE, 5.0)
    rigid = ref.simulate(SAMPLE, (0.0, 10.0), y24, rtol=1e-11, atol=1e-12, dense_output=True)
    th3 = ref.STATE_NAMES.index("th3")
    stiffness = np.array([1e3, 1e4, 1e5])
    pitch, force = [], []
    for kappa in stiffness:
        riser = el.ElasticRiser(float(kappa), damping_ratio=0.2)
        y0 = el.elastic_state(SAMPLE, y24, riser)
        run = el.simulate_elastic(SAMPLE, riser, (0.0, 10.0), y0, rtol=1e-10, atol=1e-12)
        assert run.slack == []
        twin = rigid.sol(run.t)
        pitch.append(np.abs(run.y[AT["th3"]] - twin[th3]).max())
        f_rigid = np.array([_solve(MODEL, twin[:, k]).f for k in range(run.t.size)])
        # After the start: the spring starts with the rigid force but not its rate, a
        # transient of O(κ^-1/2) that the damper takes out at ζω ≥ 1.4 per t* (ω = 7 per
        # t* at κ = 1e3), so it is gone well inside the first t*.
        late = run.t > 1.0
        force.append(np.abs(run.tension - f_rigid)[late].max())
    slope_pitch = np.polyfit(np.log(stiffness), np.log(pitch), 1)[0]
    slope_force = np.polyfit(np.log(stiffness), np.log(force), 1)[0]
    assert -1.1 < slope_pitch < -0.9, (pitch, slope_pitch)
    assert -1.1 < slope_force < -0.9, (force, slope_force)
    assert max(force) < 1e-4 * MODEL.f0  # at κ = 1e3, 0.01% of f0


def test_a_fast_payload_swing_goes_slack_and_snatches_taut() -> None:
    # A nylon-like riser (5% strain at 10× the weight), lightly damped; the payload starts
    # pitched 5° and swinging at q3 = 1 rad per t*. It throws the riser slack for a few t*,
    # then the payload's fall pulls it taut with a load many times the steady one.
    riser = el.ElasticRiser(
        el.ElasticRiser.from_strain(SAMPLE, strain=0.05, load=10.0).stiffness, 0.05
    )
    y24 = ref.pitched_state(SAMPLE, 5.0)
    y24[ref.STATE_NAMES.index("q3")] = 1.0
    y0 = el.elastic_state(SAMPLE, y24, riser, settled=False)
    run = el.simulate_elastic(SAMPLE, riser, (0.0, 10.0), y0)
    assert len(run.slack) >= 1 and len(run.snatches) >= 1
    start, end = run.slack[0]
    assert 0.5 < start < end and end - start > 1.0
    inside = (run.t > start) & (run.t < end)
    assert inside.sum() > 3
    assert np.all(run.tension[inside] == 0.0)
    # Slack means no pull: the line is no longer than ℓ0 or closing fast enough that the
    # damper would push.
    assert np.all(run.tension >= 0.0)
    assert np.all(run.tension[run.t < start] > 0.0)
    t_peak, peak = run.snatches[0]
    assert end <= t_peak and peak > 10.0 * MODEL.f0
    # The strain at the peak is the tension's: f = κ·strain + c·ℓ̇ with the damper's share
    # small at ζ = 0.05 (under a third here).
    k = int(np.argmin(np.abs(run.t - t_peak)))
    assert run.strain[k] * riser.stiffness == pytest.approx(peak, rel=0.35)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"stiffness": 0.0}, "stiffness"),
        ({"stiffness": float("nan")}, "stiffness"),
        ({"stiffness": 1e3, "damping_ratio": -0.1}, "damping_ratio"),
    ],
)
def test_bad_riser_parameters_are_named(kwargs: dict[str, float], name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        el.ElasticRiser(**kwargs)


def test_bad_states_and_spans_are_named() -> None:
    riser = el.ElasticRiser(1e3)
    with pytest.raises(ParameterError, match="shape"):
        el.elastic_rhs(SAMPLE, riser, np.zeros(24))
    with pytest.raises(ParameterError, match="t_span"):
        el.simulate_elastic(SAMPLE, riser, (1.0, 0.0), np.zeros(22))
    with pytest.raises(ParameterError, match="strain"):
        el.ElasticRiser.from_strain(SAMPLE, strain=0.0, load=10.0)
