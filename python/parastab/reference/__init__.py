"""The pure-Python reference implementation of parastab (numpy and scipy only).

It never imports the Rust extension. Its elimination of the riser constraint differs
from the core's (all 13 unknowns at once), so the tests can pair the two one to one:
``params`` ↔ ``params.rs``, ``aero`` ↔ ``aero.rs``, ``model`` ↔ ``model/``,
``integrate`` ↔ ``simulate.rs`` (through ``scipy.integrate.solve_ivp``), ``linear`` ↔
``linear/``, ``steady`` ↔ ``parastab.steady`` with ``parastab.linearization``, ``critical`` ↔
``parastab.critical`` (plain bisection), ``orbits`` ↔ ``parastab.orbits`` (scipy root on
solve_ivp flows), ``wind`` ↔ the core's wind field (``parastab.wind``'s parts evaluate
through it for now), and ``elastic``, the elastic riser (docs/theory.md §5.4), ahead of
the core's.
Correctness beats speed here; the benchmarks use it as their baseline.
"""

from __future__ import annotations

from . import critical, elastic, orbits, quaternion, wind
from .integrate import GroundEvent, SimulationResult, angle_event, simulate
from .linear import LINEAR_STATE_NAMES, LinearAnalysis, linear_analysis
from .model import (
    LAG_STATE_NAMES,
    LAGGED_STATE_NAMES,
    STATE_NAMES,
    constraint_residual,
    crossflow,
    jacobian,
    pitched_state,
    reference_state,
    rhs,
    riser_force,
    settled_state,
)
from .params import ReferenceSystem, paper_sample, quasi_steady
from .steady import ReferenceLinearization, ReferenceTrim, linearize, trim

__all__ = [
    "LAGGED_STATE_NAMES",
    "LAG_STATE_NAMES",
    "LINEAR_STATE_NAMES",
    "STATE_NAMES",
    "GroundEvent",
    "LinearAnalysis",
    "ReferenceLinearization",
    "ReferenceSystem",
    "ReferenceTrim",
    "SimulationResult",
    "angle_event",
    "constraint_residual",
    "critical",
    "crossflow",
    "elastic",
    "jacobian",
    "linear_analysis",
    "linearize",
    "orbits",
    "paper_sample",
    "pitched_state",
    "quasi_steady",
    "quaternion",
    "reference_state",
    "rhs",
    "riser_force",
    "settled_state",
    "simulate",
    "trim",
    "wind",
]
