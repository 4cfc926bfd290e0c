"""Every bad input raises ParameterError (a ValueError) naming the parameter, value and range."""

from __future__ import annotations

import math
from typing import Any

import pytest

import parastab as ps
from parastab._sample import PAPER_SAMPLE_RATIOS

from .test_system import physical_twin

RATIOS: dict[str, Any] = {**PAPER_SAMPLE_RATIOS, "Fr": 19.7, "i1_convention": "paper"}
PHYSICAL: dict[str, Any] = {
    **physical_twin({**PAPER_SAMPLE_RATIOS, "Fr": 19.7}, 1.0, 1.2, 9.81),
    "CNa1": 1.0,
    "CT1": 1.0,
    "CNa3": 1.0,
    "CT3": 0.5,
}
DIMENSIONLESS: dict[str, Any] = {
    **{k: v for k, v in ps.paper_sample().dimensionless.items() if k not in ("r3g", "CT0")},
    "CNa1": 1.0,
    "CT1": 1.0,
    "CNa3": 1.0,
    "CT3": 0.5,
}

# (parameter, a bad value, the range the message must state)
RATIO_RANGES = [
    ("rA", 0.0, "> 0"),
    ("Bm", -0.1, ">= 0"),
    ("Bi", -1.0, ">= 0"),
    ("r1g", 0.0, "in (0, 1)"),
    ("r1g", 1.0, "in (0, 1)"),
    ("rD1", -0.5, "> 0"),
    ("r21", 0.0, "> 0"),
    ("CI1", 0.0, "> 0"),
    ("r3T", -1.0, "> 0"),
    ("rD3", 0.0, "> 0"),
    ("CI3", -0.1, "> 0"),
    ("Fr", 0.0, "> 0"),
]
PHYSICAL_RANGES = [
    (k, -1.0, "> 0") for k in ("m1", "m3", "I1", "I3", "D1", "D3", "L1", "L2", "L3", "rho", "g")
] + [("ma", -1.0, ">= 0"), ("Ia", -1.0, ">= 0")]
DIMENSIONLESS_RANGES = [(k, 0.0, "> 0") for k in ("k1", "i1", "k3", "i3", "rA")] + [
    ("r1g", 1.5, "in (0, 1)"),
    ("r2", -0.1, "> 0"),
]


def expect(call: Any, kwargs: dict[str, Any], name: str, value: Any, range_text: str) -> None:
    with pytest.raises(ps.ParameterError) as info:
        call(**{**kwargs, name: value})
    message = str(info.value)
    assert isinstance(info.value, ValueError)
    assert name in message and range_text in message, message
    assert str(value).lower()[:3] in message.lower(), message


@pytest.mark.parametrize(("name", "value", "range_text"), RATIO_RANGES)
def test_ratio_out_of_range(name: str, value: float, range_text: str) -> None:
    expect(ps.System.from_ratios, RATIOS, name, value, range_text)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("name", [*PAPER_SAMPLE_RATIOS, "Fr"])
def test_ratio_not_finite(name: str, value: float) -> None:
    expect(ps.System.from_ratios, RATIOS, name, value, "finite")


@pytest.mark.parametrize(("name", "value", "range_text"), PHYSICAL_RANGES)
def test_physical_out_of_range(name: str, value: float, range_text: str) -> None:
    expect(ps.System.from_physical, PHYSICAL, name, value, range_text)


@pytest.mark.parametrize("name", [k for k in PHYSICAL if k not in ("CNa1", "CNa3")])
def test_physical_not_finite(name: str) -> None:
    expect(ps.System.from_physical, PHYSICAL, name, math.nan, "finite")


@pytest.mark.parametrize(("name", "value", "range_text"), DIMENSIONLESS_RANGES)
def test_dimensionless_out_of_range(name: str, value: float, range_text: str) -> None:
    expect(ps.System.from_dimensionless, DIMENSIONLESS, name, value, range_text)


def test_statically_stable_payload_is_valid() -> None:
    s = ps.paper_sample(r4T=-0.4)
    assert s.dimensionless["r4"] < 0
    assert ps.System.from_physical(**{**PHYSICAL, "L4": -0.2}).dimensionless["r4"] < 0


def test_identities_are_checked() -> None:
    with pytest.raises(ps.ParameterError, match=r"r1 \+ r2 \+ r3"):
        ps.System.from_dimensionless(**{**DIMENSIONLESS, "r3": 0.5})
    with pytest.raises(ps.ParameterError, match="CT0 = 2"):
        ps.System.from_dimensionless(**DIMENSIONLESS, CT0=2.0)
    with pytest.raises(ps.ParameterError, match=r"CT1 \+ rA\*CT3"):
        ps.paper_sample(CT1=-1.0)


def test_entry_point_usage_errors() -> None:
    with pytest.raises(ps.ParameterError, match="exactly one of Fr and Fr_ratio"):
        ps.System.from_ratios(**{**RATIOS, "Fr_ratio": 2.0})
    with pytest.raises(ps.ParameterError, match="Fr_ratio = -2"):
        ps.paper_sample(Fr_ratio=-2.0)
    with pytest.raises(ps.ParameterError, match="i1_convention = 'exact'"):
        ps.System.from_ratios(**{**RATIOS, "i1_convention": "exact"})
    with pytest.raises(TypeError, match="i1_convention"):
        ps.System.from_ratios(**{k: v for k, v in RATIOS.items() if k != "i1_convention"})
    with pytest.raises(ps.ParameterError, match="CNa1 and CT1"):
        ps.System.from_ratios(**{k: v for k, v in RATIOS.items() if k != "CT1"})
    with pytest.raises(ps.ParameterError, match="rD1 must be a real number, got 'big'"):
        ps.paper_sample(rD1="big")  # type: ignore[arg-type]
    with pytest.raises(ps.ParameterError, match="unknown paper symbol"):
        ps.paper_sample(CNa2=1.0)
    with pytest.raises(ps.ParameterError, match="aero = 'quartic'"):
        ps.paper_sample("quartic")  # type: ignore[arg-type]
    with pytest.raises(ps.ParameterError, match="not an aerodynamic model"):
        ps.System.from_ratios(**RATIOS, aero_parachute="linear")  # type: ignore[arg-type]
    with pytest.raises(ps.ParameterError, match="kind = 'cubic'"):
        ps.System.from_dict({"kind": "cubic", "inputs": {}})


@pytest.mark.parametrize(
    ("alpha", "cn", "ct", "message"),
    [
        ([0.0, 0.5, 0.5], [0, 1, 1], [1, 1, 1], r"alpha\[2\] = 0.5 .*increase strictly"),
        ([0.0, 0.6, 0.5], [0, 1, 1], [1, 1, 1], r"alpha\[2\] = 0.5 .*increase strictly"),
        ([0.0, 1.0, 3.2], [0, 1, 1], [1, 1, 1], r"alpha\[2\] = 3.2 .*\[0, pi\]"),
        ([-0.1, 1.0, 2.0], [0, 1, 1], [1, 1, 1], r"alpha\[0\] = -0.1 .*start at 0"),
        ([0.0, 1.0, 2.0], [0.2, 1, 1], [1, 1, 1], r"cn\[0\] = 0.2"),
        ([0.0, 1.0, 2.0], [0, math.nan, 1], [1, 1, 1], r"cn\[1\] = nan is not finite"),
        ([0.0, 1.0, 2.0], [0, 1], [1, 1, 1], "same length"),
        ([0.0, 1.0], [0, 1], [1, 1], "at least 3"),
    ],
)
def test_bad_tables(alpha: Any, cn: Any, ct: Any, message: str) -> None:
    with pytest.raises(ps.ParameterError, match=message):
        ps.aero.Table(alpha, cn, ct)


def test_bad_coefficient_models() -> None:
    with pytest.raises(ps.ParameterError, match="cn_alpha = inf is not finite"):
        ps.aero.Linear(math.inf, 1.0)
    with pytest.raises(ps.ParameterError, match="ct must be a finite real number, got 'x'"):
        ps.aero.Linear(1.0, "x")  # type: ignore[arg-type]
    with pytest.raises(ps.ParameterError, match=r"ct\[1\] = nan"):
        ps.aero.Polynomial(cn=[1.0], ct=[1.0, math.nan])
    with pytest.raises(ps.ParameterError, match="non-empty"):
        ps.aero.Polynomial(cn=[], ct=[1.0])
    with pytest.raises(ps.ParameterError, match="kind = 'spline'"):
        ps.aero.aero_from_dict({"kind": "spline"})
