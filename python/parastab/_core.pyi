"""Type stubs of the compiled core, ``parastab._core``. Use the public API instead.

These are the default build's names. A build with the cargo features ``bench`` and
``testing`` (``pip install . --config-settings=maturin.build-args="--features bench,testing"``)
adds hidden hooks for the benchmarks and the tests: ``_bench_rhs_ns``, ``_bench_floor_ns``,
``_bench_floor_counts`` and ``_SIMD_REGISTER_BITS`` (rust/parastab-py/src/bench.rs), and
``_aero_eval`` (rust/parastab-py/src/testing.rs), whose signatures are documented there.
They are not stubbed here, so that stubtest passes on the default build.
"""

from collections.abc import Mapping, Sequence
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LAGGED_LAYOUT",
    "LAYOUT",
    "QUAT_LAGGED_LAYOUT",
    "QUAT_LAYOUT",
    "SWEEP_SYMBOLS",
    "CoreSystem",
    "DenseOutput",
    "LinearCore",
    "__version__",
    "build_config",
    "constraint_residual",
    "delay_analysis",
    "dimensionless_from_physical",
    "dimensionless_from_ratios",
    "jacobian",
    "lambda_p_batch",
    "linear_analysis",
    "monodromy",
    "payload_position",
    "polynomial_roots",
    "rhs",
    "roots_batch",
    "settled_lags",
    "simulate",
    "simulate_batch",
    "wind_jacobian",
]
__version__: str
LAYOUT: dict[str, Any]
LAGGED_LAYOUT: dict[str, Any]
QUAT_LAYOUT: dict[str, Any]
QUAT_LAGGED_LAYOUT: dict[str, Any]

@final
class CoreSystem:
    def __new__(
        cls,
        dimensionless: Mapping[str, float],
        aero_parachute: Mapping[str, Any],
        aero_payload: Mapping[str, Any],
        check_equilibrium: bool = True,
    ) -> CoreSystem: ...
    def derived(self) -> dict[str, float]: ...
    def with_wind(self, wind: Sequence[Mapping[str, Any]]) -> CoreSystem: ...
    def with_lag(self, tau1: float, tau3: float, lag: str) -> CoreSystem: ...
    def with_attitude(self, attitude: str) -> CoreSystem: ...
    @property
    def attitude(self) -> str: ...
    @property
    def windy(self) -> bool: ...
    @property
    def wind_varies_in_space(self) -> bool: ...
    def wind_velocity(self, t: float, r: Sequence[float]) -> list[float]: ...

def dimensionless_from_ratios(
    params: Mapping[str, float], i1_convention: str
) -> dict[str, float]: ...
def dimensionless_from_physical(params: Mapping[str, float]) -> tuple[dict[str, float], float]: ...
def rhs(
    system: CoreSystem, y: NDArray[np.float64], t: float = 0.0
) -> tuple[NDArray[np.float64], float]: ...
def settled_lags(
    system: CoreSystem, y: NDArray[np.float64], t: float = 0.0
) -> NDArray[np.float64]: ...
def constraint_residual(system: CoreSystem, y: NDArray[np.float64]) -> NDArray[np.float64]: ...
def payload_position(system: CoreSystem, y: NDArray[np.float64]) -> NDArray[np.float64]: ...
def wind_jacobian(
    system: CoreSystem, y: NDArray[np.float64], t: float = 0.0
) -> NDArray[np.float64]: ...

@final
class DenseOutput:
    def __call__(self, t: Sequence[float]) -> NDArray[np.float64]: ...
    @property
    def t_span(self) -> tuple[float, float]: ...
    def to_parts(
        self,
    ) -> tuple[float, float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
    @staticmethod
    def from_parts(
        system: CoreSystem,
        t0: float,
        t_end: float,
        starts: NDArray[np.float64],
        lengths: NDArray[np.float64],
        coefficients: NDArray[np.float64],
    ) -> DenseOutput: ...

def simulate(
    system: CoreSystem,
    t0: float,
    tf: float,
    y0: NDArray[np.float64],
    rtol: float,
    atol: float,
    t_eval: Sequence[float] | None,
    dense_output: bool,
    events: Sequence[Mapping[str, Any]],
    callables: Sequence[tuple[object, bool, int]],
    max_step: float,
    first_step: float | None,
    max_steps: int,
    euler_guard: float,
    history: tuple[Sequence[float], NDArray[np.float64]] | None = None,
) -> dict[str, Any]: ...

SWEEP_SYMBOLS: list[str]

@final
class LinearCore:
    @property
    def g(self) -> NDArray[np.float64]: ...
    @property
    def polynomial(self) -> NDArray[np.float64]: ...
    @property
    def roots(self) -> NDArray[np.complex128]: ...
    @property
    def state_matrix(self) -> NDArray[np.float64]: ...
    @property
    def state_names(self) -> list[str]: ...
    @property
    def axial_root(self) -> float: ...
    @property
    def lambda_p(self) -> float: ...
    def modes(self) -> list[tuple[float, float, float, float, float, float, float]]: ...
    def general_solution(
        self, x0: Sequence[float]
    ) -> tuple[
        NDArray[np.complex128], list[list[tuple[float, float, float, float]]], list[float]
    ]: ...
    def evaluate(self, x0: Sequence[float], t: Sequence[float]) -> NDArray[np.float64]: ...
    def response(self, t: Sequence[float], x0: Sequence[float]) -> NDArray[np.float64]: ...

def linear_analysis(system: CoreSystem) -> LinearCore: ...
def jacobian(
    system: CoreSystem, y: NDArray[np.float64], t: float = 0.0, full: bool = False
) -> NDArray[np.float64]: ...
def build_config() -> dict[str, Any]: ...
def monodromy(
    system: CoreSystem,
    y0: NDArray[np.float64],
    span: float,
    rtol: float,
    atol: float,
    max_steps: int,
) -> tuple[NDArray[np.float64], NDArray[np.float64], int]: ...
def delay_analysis(
    system: CoreSystem,
) -> tuple[NDArray[np.float64], NDArray[np.complex128], float, tuple[float, float], float, int]: ...
def lambda_p_batch(
    columns: Sequence[NDArray[np.float64]],
    froude_is_ratio: bool,
    i1_convention: str,
    n_threads: int | None,
    lag: str = "first_order",
) -> NDArray[np.float64]: ...
def roots_batch(
    columns: Sequence[NDArray[np.float64]],
    froude_is_ratio: bool,
    i1_convention: str,
    n_threads: int | None,
) -> NDArray[np.complex128]: ...
def simulate_batch(
    systems: Sequence[CoreSystem],
    y0: NDArray[np.float64],
    t0: float,
    tf: float,
    rtol: float,
    atol: float,
    max_steps: int,
    divergence: float,
    euler_guard: float,
    n_threads: int | None,
    simd: bool = True,
    t_eval: NDArray[np.float64] | None = None,
    ground: bool = False,
) -> dict[str, Any]: ...
def polynomial_roots(
    coefficients: NDArray[np.float64], n_threads: int | None
) -> NDArray[np.complex128]: ...
