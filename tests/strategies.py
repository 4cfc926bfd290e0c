"""Hypothesis strategies shared by the tests: systems, coefficient models and states."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from hypothesis import strategies as st

import parastab as ps

finite = {"allow_nan": False, "allow_infinity": False}


@st.composite
def tables(draw: Any, ct0: float) -> ps.aero.Table:
    """A tabulated model with C_T(0) = ct0, to π or short of it."""
    n = draw(st.integers(3, 12))
    end = draw(st.sampled_from([math.pi, draw(st.floats(0.5, 3.0))]))
    alpha = np.linspace(0.0, end, n)
    cn = np.concatenate(
        [[0.0], draw(st.lists(st.floats(-1.0, 2.0), min_size=n - 1, max_size=n - 1))]
    )
    ct = np.concatenate(
        [[ct0], draw(st.lists(st.floats(-1.0, 1.5), min_size=n - 1, max_size=n - 1))]
    )
    return ps.aero.Table(alpha, cn, ct)


@st.composite
def aero_models(draw: Any) -> ps.aero.AeroModel:
    ct0 = draw(st.floats(0.2, 1.5))
    kind = draw(st.sampled_from(["linear", "polynomial", "table"]))
    if kind == "linear":
        return ps.aero.Linear(draw(st.floats(-0.5, 2.0)), ct0)
    if kind == "polynomial":
        cn = draw(st.lists(st.floats(-3.0, 3.0), min_size=1, max_size=4))
        ct = [ct0, *draw(st.lists(st.floats(-2.0, 2.0), max_size=3))]
        return ps.aero.Polynomial(cn=cn, ct=ct)
    return draw(tables(ct0))


@st.composite
def systems(draw: Any) -> ps.System:
    """Valid systems over the ranges a designer sweeps, with any coefficient model."""
    return ps.paper_sample().replace(
        aero_parachute=draw(aero_models()),
        aero_payload=draw(aero_models()),
        rA=draw(st.floats(0.2, 3.0)),
        Bm=draw(st.floats(0.0, 1.5)),
        Bi=draw(st.floats(0.0, 0.5)),
        r1g=draw(st.floats(0.01, 0.4)),
        rD1=draw(st.floats(0.2, 1.5)),
        r21=draw(st.floats(0.5, 10.0)),
        CI1=draw(st.floats(0.05, 0.5)),
        r4T=draw(st.floats(-0.6, 0.6)),
        r3T=draw(st.floats(0.2, 0.9)),
        rD3=draw(st.floats(0.15, 1.0)),
        CI3=draw(st.floats(0.03, 0.3)),
        Fr=draw(st.floats(5.0, 40.0)),
    )


@st.composite
def states(draw: Any) -> np.ndarray:
    """States of every kind: generic, near α = 0 on either body, and tumbling (w < 0)."""
    kind = draw(st.sampled_from(["generic", "near_axis", "on_axis", "tumbling"]))
    y = np.array(draw(st.lists(st.floats(-1.0, 1.0), min_size=24, max_size=24)))
    y[[2, 5]] = draw(st.lists(st.floats(0.3, 1.5), min_size=2, max_size=2))
    y[6:12] *= 0.3  # angular rates
    for k in (12, 15, 18):
        y[k] *= math.pi
        y[k + 1] *= 1.3  # θ short of the Euler singularity
        y[k + 2] *= math.pi
    if kind == "near_axis":
        y[[0, 1, 3, 4]] *= draw(st.sampled_from([1e-3, 1e-5, 1e-8, 1e-12]))
        y[[10, 11]] *= 1e-6
    elif kind == "on_axis":
        y[[0, 1, 3, 4, 10, 11]] = 0.0
    elif kind == "tumbling":
        y[[2, 5]] *= -1.0
    return y


#: A physical system's inputs (SI), for the entry point and the unit conversions: C0 follows
#: from its equilibrium, and its length unit is L = L1 + L2 + L3 = 3.9 m.
PHYSICAL: dict[str, float] = {
    "m1": 2.0,
    "m3": 40.0,
    "I1": 0.1,
    "I3": 1.2,
    "ma": 1.5,
    "Ia": 0.05,
    "D1": 1.2,
    "D3": 0.4,
    "L1": 0.6,
    "L2": 3.0,
    "L3": 0.3,
    "L4": 0.1,
    "rho": 1.225,
    "g": 9.80665,
    "CNa1": 0.8,
    "CT1": 0.9,
    "CNa3": 1.0,
    "CT3": 0.5,
}
