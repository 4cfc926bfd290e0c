"""The core's flow and monodromy matrix (the building block of periodic orbits) against the
reference's solve_ivp flow and its central differences."""

from __future__ import annotations

import numpy as np
import pytest

import parastab as ps
from parastab import _core
from parastab import reference as ref

FIG9 = ps.paper_sample(aero="cubic")
N_DYNAMIC = int(_core.LAYOUT["n_dynamic"])
SPAN = 4.0


def start() -> np.ndarray:
    y = ps.pitched_state(FIG9, 4.0)
    y[ps.STATE_NAMES.index("q2")] = 0.01
    y[ps.STATE_NAMES.index("p1")] = -0.005
    return y


def reference_flow(y0: np.ndarray) -> np.ndarray:
    run = ref.simulate(FIG9, (0.0, SPAN), y0, rtol=1e-12, atol=1e-14, method="DOP853")
    return np.asarray(run.y[:N_DYNAMIC, -1])


@pytest.fixture(scope="module")
def core_result() -> tuple[np.ndarray, np.ndarray, int]:
    return _core.monodromy(FIG9._core, start(), SPAN, 1e-12, 1e-14, 1_000_000)


def test_the_flow_matches_the_reference(core_result: tuple[np.ndarray, np.ndarray, int]) -> None:
    y, _, nfev = core_result
    # Both integrate to ~1e-12 relative over a few t*: agreement to 1e-9 is far inside.
    np.testing.assert_allclose(y[:N_DYNAMIC], reference_flow(start()), rtol=0, atol=1e-9)
    # The outputs (the position) are not integrated: they keep y0's.
    np.testing.assert_array_equal(y[N_DYNAMIC:], start()[N_DYNAMIC:])
    assert nfev > 0


def test_the_monodromy_matches_central_differences_of_the_reference_flow(
    core_result: tuple[np.ndarray, np.ndarray, int],
) -> None:
    _, phi, _ = core_result
    assert phi.shape == (N_DYNAMIC, N_DYNAMIC)
    y0 = start()
    h = 1e-5
    for j in range(N_DYNAMIC):
        up, down = y0.copy(), y0.copy()
        up[j] += h
        down[j] -= h
        fd = (reference_flow(up) - reference_flow(down)) / (2 * h)
        # Truncation h²|φ'''| ~ 1e-10 and the flows' error 1e-13/h ~ 1e-8: 1e-6 is far above
        # both, and far below Φ's entries of order 1.
        np.testing.assert_allclose(phi[:, j], fd, rtol=0, atol=1e-6, err_msg=f"column {j}")


def test_bad_spans_and_states_are_parameter_errors() -> None:
    for span in (0.0, -1.0, float("nan")):
        with pytest.raises(ps.ParameterError, match="span"):
            _core.monodromy(FIG9._core, start(), span, 1e-9, 1e-12, 1000)
    with pytest.raises(ps.ParameterError, match="length"):
        _core.monodromy(FIG9._core, np.zeros(5), 1.0, 1e-9, 1e-12, 1000)
