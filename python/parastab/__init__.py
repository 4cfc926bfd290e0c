"""parastab: dynamic stability of a nonrigid parachute and payload system.

An implementation of D. F. Wolf, "Dynamic Stability of a Nonrigid Parachute and Payload
System", J. Aircraft 8(8), 1971, with a Rust core. Start with :func:`paper_sample` or one
of the ``System.from_*`` entry points.

``parastab.reference`` is the pure-Python reference implementation that every Rust
result is checked against.
"""

from __future__ import annotations

from . import aero, critical, dist, events, plot, wind
from ._config import show_config
from ._core import __version__
from ._errors import ParameterError, SimulationError
from .batch import INTERRUPTED, BatchResult, simulate_batch
from .boundary import lambda_p_map, stability_boundary
from .case import Case, CaseFileError, load_case
from .critical import CriticalDisturbance, critical_disturbance
from .landing import LandingScatter, landing_scatter
from .linear import (
    LINEAR_STATE_NAMES,
    DelayAnalysis,
    GeneralSolution,
    LinearAnalysis,
    ModeTerm,
    delay_analysis,
    jacobian,
    lambda_p,
    linear_analysis,
    polynomial_roots,
    roots_batch,
)
from .linear_wind import (
    PITCH_INPUT_NAMES,
    WIND_INPUT_NAMES,
    linear_response,
    pitch_input_matrix,
    wind_jacobian,
)
from .linearization import Linearization, linearize
from .model import (
    STATE_NAMES,
    constraint_residual,
    payload_position,
    pitched_state,
    reference_state,
    released_state,
    rhs,
    riser_force,
    winds_seen,
)
from .montecarlo import MonteCarloResult, monte_carlo
from .orbits import (
    Fold,
    OrbitBranch,
    OrbitGuess,
    PeriodicOrbit,
    continuation,
    orbit_guess,
    periodic_orbit,
)
from .simulate import SimulationResult, simulate
from .steady import Trim, TrimError, trim, trims
from .system import I1Convention, System, lag_in_tstar, paper_sample

__all__ = [
    "INTERRUPTED",
    "LINEAR_STATE_NAMES",
    "PITCH_INPUT_NAMES",
    "STATE_NAMES",
    "WIND_INPUT_NAMES",
    "BatchResult",
    "Case",
    "CaseFileError",
    "CriticalDisturbance",
    "DelayAnalysis",
    "Fold",
    "GeneralSolution",
    "I1Convention",
    "LandingScatter",
    "LinearAnalysis",
    "Linearization",
    "ModeTerm",
    "MonteCarloResult",
    "OrbitBranch",
    "OrbitGuess",
    "ParameterError",
    "PeriodicOrbit",
    "SimulationError",
    "SimulationResult",
    "System",
    "Trim",
    "TrimError",
    "__version__",
    "aero",
    "constraint_residual",
    "continuation",
    "critical",
    "critical_disturbance",
    "delay_analysis",
    "dist",
    "events",
    "jacobian",
    "lag_in_tstar",
    "lambda_p",
    "lambda_p_map",
    "landing_scatter",
    "linear_analysis",
    "linear_response",
    "linearize",
    "load_case",
    "monte_carlo",
    "orbit_guess",
    "paper_sample",
    "payload_position",
    "periodic_orbit",
    "pitch_input_matrix",
    "pitched_state",
    "plot",
    "polynomial_roots",
    "reference_state",
    "released_state",
    "rhs",
    "riser_force",
    "roots_batch",
    "show_config",
    "simulate",
    "simulate_batch",
    "stability_boundary",
    "trim",
    "trims",
    "wind",
    "wind_jacobian",
    "winds_seen",
]
