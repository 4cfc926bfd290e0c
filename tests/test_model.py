"""The Rust right-hand side against the pure-Python reference, and its public wrappers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings

import parastab as ps
from parastab.reference import model as ref

from .strategies import states, systems

# The Rust core solves a triangular 3×3 system in riser axes; the reference solves all 13
# unknowns with LU. Components that cancel (e.g. a near-zero q1') carry the rounding of the
# largest terms, so the comparison is relative to the vector's largest component. The
# fuzz of issue 13 found p1' apart by 1.1e-12 of it at a roll of 84° (the example below):
# 4e-12 allows that rounding, and a modelling error still shows at 1e-3 and more.
RTOL = 4e-12


def assert_rhs_match(system: ps.System, y: np.ndarray) -> None:
    got, want = ps.rhs(system, y), ref.rhs(system, y)
    scale = np.max(np.abs(want))
    assert np.all(np.isfinite(got))
    np.testing.assert_allclose(got, want, rtol=0, atol=RTOL * scale)
    f_ref = ref.riser_force(system, y)
    assert ps.riser_force(system, y) == pytest.approx(f_ref, rel=RTOL, abs=RTOL * scale)


@settings(max_examples=1000)
@given(systems(), states())
@example(
    system=ps.System.from_ratios(
        rA=0.5,
        Bm=0.0,
        Bi=0.34375,
        r1g=0.01,
        rD1=0.2,
        r21=1.9375,
        CI1=0.05078125,
        r4T=0.5,
        r3T=0.5,
        rD3=0.25,
        CI3=0.25,
        Fr=5.0,
        i1_convention="paper",
        aero_parachute=ps.aero.Linear(cn_alpha=0.0, ct=0.4166291849996293),
        aero_payload=ps.aero.Linear(cn_alpha=0.0, ct=0.203125),
    ),
    y=np.array(
        [
            0,
            0,
            0.3125,
            0,
            0,
            1,
            0,
            0,
            0,
            0,
            0,
            0.15,
            1.57079633,
            0.81685048,
            1.47262156,
            0,
            0,
            0,
            0,
            0.325,
            0,
            0,
            0,
            0,
        ]
    ),
)
def test_rhs_matches_reference(system: ps.System, y: np.ndarray) -> None:
    assert_rhs_match(system, y)


@given(systems())
def test_reference_state_is_exact_equilibrium(system: ps.System) -> None:
    y = ps.reference_state(system)
    dy = ps.rhs(system, y)
    assert np.all(dy[:21] == 0.0), dy
    assert dy[23] == 1.0  # descends at C0
    assert ps.riser_force(system, y) == pytest.approx(system.reference_riser_force, rel=1e-15)


@pytest.mark.parametrize("degrees", [0.5, 5.0, 10.0, 45.0])
def test_pitched_state(degrees: float) -> None:
    s = ps.paper_sample("cubic")
    y = ps.pitched_state(s, degrees)
    np.testing.assert_array_equal(y, ref.pitched_state(s, degrees))
    assert np.max(np.abs(ps.constraint_residual(s, y))) < 1e-15
    np.testing.assert_allclose(
        ps.constraint_residual(s, y), ref.constraint_residual(s, y), atol=1e-15
    )
    assert_rhs_match(s, y)


def test_states_and_names() -> None:
    assert ps.STATE_NAMES == ref.STATE_NAMES
    assert len(ps.STATE_NAMES) == 24 and ps.STATE_NAMES[-3:] == ("x", "y", "z")


@pytest.mark.parametrize(
    ("y", "message"),
    [
        (np.zeros(23), r"shape \(23,\)"),
        (np.zeros((24, 1)), r"shape \(24, 1\)"),
        (np.full(24, math.nan), r"y\[0\] \(u1\) = NaN is not finite"),
        (np.r_[np.zeros(13), math.inf, np.zeros(10)], r"y\[13\] \(th1\) = inf"),
        (["a"] * 24, "24 real numbers"),
    ],
)
def test_bad_states(y: object, message: str) -> None:
    s = ps.paper_sample()
    for f in (ps.rhs, ps.riser_force, ps.constraint_residual):
        with pytest.raises(ps.ParameterError, match=message):
            f(s, y)  # type: ignore[operator]
    with pytest.raises(ps.ParameterError, match=r"parastab\.System"):
        ps.rhs("sample", np.zeros(24))  # type: ignore[arg-type]
    with pytest.raises(ps.ParameterError, match="degrees = 90"):
        ps.pitched_state(s, 90)
