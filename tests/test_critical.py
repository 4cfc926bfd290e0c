"""ps.critical_disturbance: the smallest disturbance that diverges, checked by direct runs
on both sides and against the reference's plain bisection."""

from __future__ import annotations

import math

import numpy as np
import pytest

import parastab as ps
from parastab import reference as ref
from parastab.critical import disturbed_state
from parastab.reference import critical as ref_critical

EQ36 = ps.paper_sample(aero="cubic")


@pytest.fixture(scope="module")
def pitch() -> ps.CriticalDisturbance:
    return ps.critical_disturbance(EQ36)


def max_theta3_deg(run: ps.SimulationResult) -> float:
    return float(np.degrees(np.abs(run.y[ps.STATE_NAMES.index("th3")]).max()))


def test_the_critical_pitch_of_the_eq36_sample_is_bracketed_to_a_thousandth(
    pitch: ps.CriticalDisturbance,
) -> None:
    lo, hi = pitch.interval
    assert 0.0 < hi - lo <= 1e-3
    assert lo < pitch.value < hi
    # The paper's sample: 5° recovers and 10° diverges.
    assert 5.0 < pitch.value < 10.0
    assert pitch.converged and pitch.units == "deg" and pitch.kind == "pitch"
    assert len(pitch.history) >= 2
    # Two tolerances tenfold apart agree to the interval's tolerance.
    assert abs(pitch.history[-1][1] - pitch.history[-2][1]) <= 1e-3


def test_just_below_stays_bounded_and_just_above_diverges(
    pitch: ps.CriticalDisturbance,
) -> None:
    lo, hi = pitch.interval
    opts = {"rtol": pitch.rtol, "atol": pitch.rtol * 1e-3}
    below = ps.simulate(EQ36, (0.0, 800.0), ps.pitched_state(EQ36, lo), **opts)
    above = ps.simulate(EQ36, (0.0, 800.0), ps.pitched_state(EQ36, hi), **opts)
    # Bounded: the run completes the whole span, well short of the 60° divergence.
    assert below.status == 0 and below.t[-1] == 800.0
    assert max_theta3_deg(below) < 60.0
    # Divergent: it reaches 60° (then the Euler guard stops it before t* = 800).
    assert max_theta3_deg(above) >= 60.0


def test_it_agrees_with_the_reference_bisection() -> None:
    # A shorter span keeps the reference's solve_ivp runs to a few seconds in all; the
    # critical pitch depends on the span, so both use the same one.
    span, tol = (0.0, 100.0), 0.01
    ours = ps.critical_disturbance(EQ36, t_span=span, tol=tol, tighten=False)
    theirs = ref_critical.critical_disturbance(
        EQ36, bracket=(6.0, 7.0), t_span=span, tol=tol, rtol=1e-6
    )
    # Two brackets of width <= tol around the same boundary, computed with different
    # integrators at rtol 1e-6, whose trajectories differ by ~1e-6 relative: the boundary
    # moves by far less than tol, so the intervals must overlap.
    assert ours.interval[0] <= theirs[1] and theirs[0] <= ours.interval[1]


@pytest.mark.parametrize("kind", ["payload_pitch", "rate"])
def test_the_other_kinds_are_bracketed_and_confirmed_by_the_reference(kind: str) -> None:
    span = (0.0, 100.0)
    c = ps.critical_disturbance(EQ36, kind, t_span=span, bracket=(0.0, 30.0), tol=1e-3)
    lo, hi = c.interval
    assert hi - lo <= 1e-3 and 0.0 < lo
    assert c.units == ("deg per t*" if kind == "rate" else "deg")
    # The reference's own runs agree on both sides. The ends are within a tolerance of the
    # boundary, so a run's outcome could flip by integration error; widen by 5 tol.
    assert not ref_critical.diverges(EQ36, kind, lo - 5e-3, t_span=span, rtol=c.rtol)
    assert ref_critical.diverges(EQ36, kind, hi + 5e-3, t_span=span, rtol=c.rtol)


@pytest.mark.parametrize("kind", ["pitch", "payload_pitch", "rate"])
def test_disturbed_states_keep_the_constraint_and_match_the_reference(kind: str) -> None:
    y = disturbed_state(EQ36, kind, 7.5)  # type: ignore[arg-type]
    np.testing.assert_array_equal(y, ref_critical.disturbed_state(EQ36, kind, 7.5))
    # Exactly on the riser constraint, to rounding of sin, cos and the products.
    assert np.abs(ref.constraint_residual(EQ36, y)).max() < 1e-15
    if kind == "pitch":
        np.testing.assert_array_equal(y, ps.pitched_state(EQ36, 7.5))


def test_a_curve_along_a_parameter_is_each_systems_own_answer() -> None:
    systems = [EQ36.replace(CNa1=c) for c in (1.0, 1.2)]
    curve = ps.critical_disturbance(systems, t_span=(0.0, 100.0), tol=0.01, tighten=False)
    assert isinstance(curve, list) and len(curve) == 2
    for s, c in zip(systems, curve, strict=True):
        alone = ps.critical_disturbance(s, t_span=(0.0, 100.0), tol=0.01, tighten=False)
        # A run's result does not depend on its batch companions, so the same searches
        # take the same steps.
        assert c.interval == alone.interval


def test_nothing_diverging_in_the_bracket_gives_infinity() -> None:
    c = ps.critical_disturbance(EQ36, bracket=(0.0, 4.0), t_span=(0.0, 100.0))
    assert math.isinf(c.value) and c.interval[0] == 4.0 and c.converged


def test_an_unstable_system_diverges_from_the_smallest_disturbance() -> None:
    # The linear sample with a large normal-force slope on the payload... the canopy's
    # slope made negative makes the vertical descent statically unstable (λp > 0).
    unstable = ps.paper_sample(CNa1=-0.5)
    assert ps.linear_analysis(unstable).lambda_p > 0
    c = ps.critical_disturbance(unstable, bracket=(0.5, 10.0), t_span=(0.0, 400.0), tol=0.1)
    assert c.interval == (0.5, 0.5) and c.value == 0.5


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"bracket": (5.0, 1.0)}, "bracket"),
        ({"bracket": (-1.0, 1.0)}, "bracket"),
        ({"tol": 0.0}, "tol"),
        ({"kind": "roll"}, "kind"),
        ({"points": 0}, "points"),
    ],
)
def test_bad_input_names_the_parameter(kwargs: dict[str, object], match: str) -> None:
    with pytest.raises(ps.ParameterError, match=match):
        ps.critical_disturbance(EQ36, **kwargs)  # type: ignore[arg-type]
