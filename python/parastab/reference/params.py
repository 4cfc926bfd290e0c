"""The dimensionless parameter set, in pure Python (docs/theory.md §1.4, Eqs. 14, 18–25).

Mirrors ``parastab-core``'s ``params`` module, which the public ``System`` uses. The tests
pair the two one to one. Validation of ranges is the Rust core's job; this module checks
only what it needs to compute.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal, cast

from .. import _sample
from .._errors import ParameterError, check_finite
from .._sample import PAPER_SAMPLE_FR, PAPER_SAMPLE_RATIOS
from ..aero import AeroModel, Linear, Polynomial

__all__ = [
    "DIMENSIONLESS_KEYS",
    "LAG_FORMS",
    "ReferenceSystem",
    "dimensionless_from_physical",
    "dimensionless_from_ratios",
    "froude",
    "lags",
    "paper_sample",
    "quasi_steady",
]

DIMENSIONLESS_KEYS = ("k1", "i1", "k3", "i3", "r1", "r2", "r3", "r4", "rA", "r1g", "r3g", "CT0")


def dimensionless_from_ratios(
    *,
    CT1: float,
    CT3: float,
    rA: float,
    Bm: float,
    Bi: float,
    r1g: float,
    rD1: float,
    r21: float,
    CI1: float,
    r4T: float,
    r3T: float,
    rD3: float,
    CI3: float,
    Fr: float | None = None,
    Fr_ratio: float | None = None,
    i1_convention: Literal["paper", "consistent"],
) -> dict[str, float]:
    """Eq. 22 with CT0 = CT1 + rA·CT3 (corrected Eq. 28). Exactly one of Fr, Fr_ratio."""
    r1 = 1.0 / (rD1 * r3T * math.sqrt(rA) / rD3 + r21 + 1.0)
    r2 = r21 * r1
    r3 = 1.0 - r1 - r2
    r4 = r4T * r3 / r3T
    r3g = 1.0 - r1g
    ct0 = CT1 + rA * CT3
    if (Fr is None) == (Fr_ratio is None):
        raise ValueError("give exactly one of Fr and Fr_ratio")
    fr = Fr if Fr is not None else Fr_ratio * math.sqrt(1000.0 * rA * r3 / (r3g * ct0))  # type: ignore[operator]
    fr2 = fr * fr
    n = {"paper": 1, "consistent": 2}[i1_convention]
    return {
        "k1": ct0 * fr2 * r1g / r1 + 4.0 * Bm * rD1 / 3.0,
        "i1": CI1 * ct0 * fr2 * r1g * rD1**n / r1 + 2.0 * Bi * rD1**3 / 15.0,
        "k3": ct0 * fr2 * r3g / (r3 * rA),
        "i3": CI3 * ct0 * fr2 * r3g / (r3T**2 * r3 * rA),
        "r1": r1,
        "r2": r2,
        "r3": r3,
        "r4": r4,
        "rA": rA,
        "r1g": r1g,
        "r3g": r3g,
        "CT0": ct0,
    }


def dimensionless_from_physical(
    *,
    m1: float,
    m3: float,
    I1: float,
    I3: float,
    ma: float,
    Ia: float,
    D1: float,
    D3: float,
    L1: float,
    L2: float,
    L3: float,
    L4: float,
    rho: float,
    g: float,
    CT1: float,
    CT3: float,
) -> tuple[dict[str, float], float]:
    """Eq. 14 directly, with C0 from the vertical equilibrium. Returns (set, C0)."""
    a1 = math.pi * D1**2 / 4.0
    a3 = math.pi * D3**2 / 4.0
    length = L1 + L2 + L3
    c0 = math.sqrt((m1 + m3) * g / (0.5 * rho * (a1 * CT1 + a3 * CT3)))
    q0a1 = 0.5 * rho * c0**2 * a1
    d = {
        "k1": 2.0 * (m1 + ma) / (rho * a1 * L1),
        "i1": 2.0 * (I1 + Ia) / (rho * a1 * L1**3),
        "k3": 2.0 * m3 / (rho * a3 * L3),
        "i3": 2.0 * I3 / (rho * a3 * L3**3),
        "r1": L1 / length,
        "r2": L2 / length,
        "r3": L3 / length,
        "r4": L4 / length,
        "rA": a3 / a1,
        "r1g": m1 / (m1 + m3),
        "r3g": m3 / (m1 + m3),
        "CT0": (m1 + m3) * g / q0a1,
    }
    return d, c0


def froude(d: Mapping[str, float]) -> tuple[float, float]:
    """(Fr, Fr_m) of a dimensionless set: Fr² = k3 r3 rA / (r3g CT0), Eq. 22 inverted; Eq. 25."""
    fr = math.sqrt(d["k3"] * d["r3"] * d["rA"] / (d["r3g"] * d["CT0"]))
    fr_m = math.sqrt(1000.0 * d["rA"] * d["r3"] / (d["r3g"] * d["CT0"]))
    return fr, fr_m


LagForm = Literal["first_order", "delay"]
LAG_FORMS = ("first_order", "delay")


@dataclass(frozen=True)
class ReferenceSystem:
    """A plain system for the reference: the same attributes that ``parastab.System`` has.

    ``tau1`` and ``tau3`` are the equivalent time lags of the parachute's and the payload's
    crossflow, in t* (docs/theory.md §5.2), and ``lag`` their form; 0 is quasi-steady.
    """

    dimensionless: Mapping[str, float]
    aero_parachute: AeroModel
    aero_payload: AeroModel
    tau1: float = 0.0
    tau3: float = 0.0
    lag: LagForm = "first_order"

    @property
    def Fr(self) -> float:
        """The descent Froude number C0/√(gL)."""
        return froude(self.dimensionless)[0]

    @property
    def Fr_m(self) -> float:
        """The minimum Froude number of Eq. 25."""
        return froude(self.dimensionless)[1]


def lags(system: object) -> tuple[float, float, LagForm]:
    """(τ1, τ3, form) of ``system`` (its ``tau1``, ``tau3`` and ``lag``; a system without
    them is quasi-steady), checked: finite, >= 0, form "first_order" or "delay"."""
    taus = []
    for name in ("tau1", "tau3"):
        tau = check_finite(name, getattr(system, name, 0.0))
        if not tau >= 0.0:
            raise ParameterError(f"{name} = {tau!r} is out of range; it must be >= 0 (a time lag)")
        taus.append(tau)
    form = getattr(system, "lag", "first_order")
    if form not in LAG_FORMS:
        raise ParameterError(f"lag = {form!r} is not a lag form; expected one of {LAG_FORMS}")
    return taus[0], taus[1], cast(LagForm, form)


def quasi_steady(system: Any) -> Any:
    """``system`` without its lags: the same parameters and coefficient models, τ1 = τ3 = 0;
    ``system`` itself if it has no lag.

    Its steady states are those of ``system`` with the lag states settled (docs/theory.md
    §5.2). Winds in SI units need a physical system's C0 and lengths, which this drops.
    """
    tau1, tau3, _ = lags(system)
    if tau1 == 0.0 and tau3 == 0.0:
        return system
    return ReferenceSystem(system.dimensionless, system.aero_parachute, system.aero_payload)


def paper_sample(
    aero: Literal["linear", "cubic"] = "linear",
    *,
    tau1: float = 0.0,
    tau3: float = 0.0,
    lag: LagForm = "first_order",
    **overrides: float,
) -> ReferenceSystem:
    """Wolf's sample (Eqs. 32–33), Fr = 19.7, printed i1 formula; pure Python.

    ``aero="cubic"`` uses Eq. 36, whose linear terms are CNa1 = CT1 = CNa3 = 1 and CT3 = 0.5.
    ``tau1``, ``tau3`` and ``lag`` set the equivalent time lags (docs/theory.md §5.2).
    """
    p = dict(PAPER_SAMPLE_RATIOS)
    if aero == "cubic":
        p.update(_sample.CUBIC_LINEAR_TERMS)
    fr = overrides.pop("Fr", PAPER_SAMPLE_FR)
    p.update(overrides)
    if aero == "cubic":
        a1: AeroModel = Polynomial(
            cn=(p["CNa1"], _sample.CUBIC_CN3_PARACHUTE), ct=(p["CT1"], _sample.CUBIC_CT2_PARACHUTE)
        )
        a3: AeroModel = Polynomial(
            cn=(p["CNa3"], _sample.CUBIC_CN3_PAYLOAD), ct=(p["CT3"], _sample.CUBIC_CT2_PAYLOAD)
        )
    else:
        a1 = Linear(p["CNa1"], p["CT1"])
        a3 = Linear(p["CNa3"], p["CT3"])
    ratios = {k: v for k, v in p.items() if k not in ("CNa1", "CNa3")}
    d = dimensionless_from_ratios(Fr=fr, i1_convention="paper", **ratios)
    system = ReferenceSystem(MappingProxyType(d), a1, a3, tau1, tau3, lag)
    lags(system)
    return system
