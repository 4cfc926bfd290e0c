"""The reference's nonlinear equivalent time lag (docs/theory.md §5.2, issue 16).

``parastab.reference`` alone: the first-order lag (28 states) and the pure delay (method of
steps) against the quasi-steady model as τ → 0, against each other, and against the
reference's own linear analyses with lag (§5.6) for small disturbances; the steady states.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy.optimize import newton

import parastab as ps
from parastab._errors import ParameterError
from parastab.reference import linear as rl
from parastab.reference import model as rm
from parastab.reference import steady as rs
from parastab.reference.integrate import SimulationResult, angle_event, breaking_points, simulate
from parastab.reference.params import ReferenceSystem, paper_sample

FloatArray = NDArray[np.float64]
ComplexArray = NDArray[np.complex128]
IDX = {name: i for i, name in enumerate(rm.LAGGED_STATE_NAMES)}
FIG9 = paper_sample(aero="cubic")  # Eq. 36, the Fig. 9 system
SAMPLE1 = paper_sample(CNa1=1.0)  # Eqs. 32-33 with C_Nα1 = 1.0
# The pitch-plane histories the fits read (odd under the mirror, so no quadratic terms).
PITCH_PLANE = [IDX[n] for n in ("th1", "th2", "th3", "q1", "q3", "u1", "u3")]


def lagged(system: ReferenceSystem, **lags: Any) -> ReferenceSystem:
    return dataclasses.replace(system, **lags)


# --------------------------------------------------------------------------------------
# τ → 0


@pytest.fixture(scope="module")
def quasi_5deg() -> SimulationResult:
    t = np.linspace(0.0, 20.0, 201)
    return simulate(
        FIG9, (0.0, 20.0), rm.pitched_state(FIG9, 5.0), rtol=1e-10, atol=1e-12, t_eval=t
    )


@pytest.mark.parametrize("lag", ["first_order", "delay"])
def test_tau_zero_is_the_quasi_steady_run_bit_for_bit(
    quasi_5deg: SimulationResult, lag: str
) -> None:
    run = simulate(
        lagged(FIG9, tau1=0.0, tau3=0.0, lag=lag),
        (0.0, 20.0),
        rm.pitched_state(FIG9, 5.0),
        rtol=1e-10,
        atol=1e-12,
        t_eval=quasi_5deg.t,
    )
    assert run.y.shape == (24, 201) and run.xi is None
    np.testing.assert_array_equal(run.y, quasi_5deg.y)
    np.testing.assert_array_equal(run.riser_force, quasi_5deg.riser_force)


def test_tau_zero_rhs_is_the_quasi_steady_rhs_bit_for_bit() -> None:
    # Any state, lag states far from settled: with τ = 0 they are carried, unread.
    rng = np.random.default_rng(16)
    system = lagged(FIG9, tau1=0.0, tau3=0.0)
    for _ in range(5):
        y = rm.pitched_state(FIG9, 20.0) + np.concatenate([0.1 * rng.standard_normal(21), [0] * 3])
        y28 = np.concatenate([y, rng.uniform(-0.5, 0.5, 4)])
        dy = rm.rhs(system, y28)
        np.testing.assert_array_equal(dy[:24], rm.rhs(FIG9, y))
        np.testing.assert_array_equal(dy[24:], 0.0)
        assert rm.riser_force(system, y28) == rm.riser_force(FIG9, y)
        # A delay with τ = 0 ignores the ξ it is given.
        delayed = lagged(system, lag="delay")
        np.testing.assert_array_equal(rm.rhs(delayed, y, xi=y28[24:]), rm.rhs(FIG9, y))


def test_small_first_order_lag_converges_to_quasi_steady_at_first_order(
    quasi_5deg: SimulationResult,
) -> None:
    """The 5° Fig. 9 run: max |y_τ − y_0| over 20 t* scales like τ (both bodies lagged).

    LSODA, because the lag's own root −1/τ makes the system stiff as τ → 0; its error at
    rtol = 1e-10 is far below the smallest difference measured (1.1e-4)."""
    errors = []
    for tau in (1e-1, 1e-2, 1e-3):
        run = simulate(
            lagged(FIG9, tau1=tau, tau3=tau),
            (0.0, 20.0),
            rm.pitched_state(FIG9, 5.0),
            rtol=1e-10,
            atol=1e-12,
            t_eval=quasi_5deg.t,
            method="LSODA",
        )
        assert run.success and run.y.shape == (28, 201)
        errors.append(float(np.max(np.abs(run.y[:24] - quasi_5deg.y))))
    # Measured 1.061e-2, 1.088e-3, 1.091e-4: ratios 9.75 and 9.97, the O(τ²) rest shrinking.
    assert 9.0 < errors[0] / errors[1] < 11.0
    assert 9.5 < errors[1] / errors[2] < 10.5
    assert errors[2] / 1e-3 == pytest.approx(errors[1] / 1e-2, rel=0.01)


def test_first_order_lag_and_short_delay_agree_to_second_order() -> None:
    """ξ = χ − τχ' + O(τ²) for both forms (and the delay's first τ, where ξ = χ(0), adds
    O(τ²) too), so each run is O(τ) from the quasi-steady one and the two are O(τ²) apart.

    Measured over 6 t* of the 5° Fig. 9 run, max over the states: lag − quasi 2.66e-4,
    1.34e-4 (ratio 1.99) and lag − delay 1.74e-6, 4.35e-7 (ratio 4.01) for τ = 0.04, 0.02."""
    t = np.linspace(0.0, 6.0, 61)
    y0 = rm.pitched_state(FIG9, 5.0)
    tight: dict[str, Any] = {"rtol": 1e-10, "atol": 1e-12, "t_eval": t}
    quasi = simulate(FIG9, (0.0, 6.0), y0, **tight)
    to_quasi, between = [], []
    for tau in (0.04, 0.02):
        first = simulate(lagged(FIG9, tau1=tau, tau3=tau), (0.0, 6.0), y0, method="LSODA", **tight)
        delay = simulate(lagged(FIG9, tau1=tau, tau3=tau, lag="delay"), (0.0, 6.0), y0, **tight)
        assert delay.success and delay.y.shape == (24, 61)
        to_quasi.append(float(np.max(np.abs(first.y[:24] - quasi.y))))
        between.append(float(np.max(np.abs(first.y[:24] - delay.y))))
    assert 1.8 < to_quasi[0] / to_quasi[1] < 2.2
    assert 3.5 < between[0] / between[1] < 4.5
    assert between[1] < 0.01 * to_quasi[1]


# --------------------------------------------------------------------------------------
# Small disturbances against the linear analyses with lag


def matrix_pencil(x: FloatArray, dt: float, order: int) -> ComplexArray:
    """The exponents λ of a sum of ``order`` damped exponentials fitted to the rows of ``x``
    (sampled every ``dt``), by the matrix pencil of their stacked Hankel matrices."""
    n = x.shape[1]
    span = n // 3
    hankel = np.vstack([np.lib.stride_tricks.sliding_window_view(row, span + 1) for row in x])
    # The right singular vectors from the Gram matrix, far cheaper than the SVD of the tall
    # Hankel matrix; the weakest component kept has σ² ≈ 1e-8 σ1², far above rounding.
    _, vecs = np.linalg.eigh(hankel.T @ hankel)
    v = vecs[:, ::-1][:, :order]
    z = np.linalg.eigvals(np.linalg.pinv(v[:-1]) @ v[1:])
    out: ComplexArray = np.asarray(np.log(z.astype(np.complex128)) / dt, dtype=np.complex128)
    return out


def fitted_roots(system: ReferenceSystem, span: float) -> ComplexArray:
    """The exponents of the 0.5° pitch run of ``system``, from t* = 10 (the lag's fast root
    has died out there) to ``span``, sampled every t* (the fastest mode, 1.75 rad/t*, is
    under the Nyquist rate π).

    Order 9: the seven slow roots of the pitch plane and the strongest cubic combination
    tone of the modes, which an order-7 fit folds into the weakly excited real root (1.4%
    off at 0.5°, 0.07% at 0.125°). rtol = 1e-6 puts about 2.5e-3 of the fast mode's decay
    rate into its numerical damping (1.5e-5 at 1e-8), well inside the 2% asked for."""
    t = np.arange(0.0, span + 0.5, 1.0)
    run = simulate(
        system, (0.0, span), rm.pitched_state(system, 0.5), rtol=1e-6, atol=1e-10, t_eval=t
    )
    assert run.success
    return matrix_pencil(run.y[PITCH_PLANE][:, t >= 10.0], 1.0, 9)


def assert_roots_fitted(roots: ComplexArray, fitted: ComplexArray, rel: float) -> None:
    """Each slow root has a fitted exponent within ``rel`` in decay rate and in frequency."""
    for root in roots[roots.real > -0.5]:
        got = fitted[np.argmin(np.abs(fitted - root))]
        assert abs(got.real - root.real) <= rel * abs(root.real), (root, got)
        assert abs(got.imag - root.imag) <= rel * abs(root.imag), (root, got)


def test_small_disturbance_with_first_order_canopy_lag_has_the_lagged_roots() -> None:
    """0.5° pitch, C_Nα1 = 1.0, τ1 = 0.6 first order, 400 t*: every slow root of the
    7 + 1 of ``lagged_analysis`` is fitted within 2% in decay rate and frequency (measured
    at most 0.45%, the weakly excited real root; the fast mode's decay rate 0.29%, the
    frequencies within 0.01%). The lag's
    own root, −1.64, is barely excited from a settled start and gone by t* = 10."""
    roots = rl.lagged_analysis(SAMPLE1, tau1=0.6).roots
    assert_roots_fitted(roots, fitted_roots(lagged(SAMPLE1, tau1=0.6), 400.0), 0.02)


def delay_roots(system: ReferenceSystem, tau1: float) -> ComplexArray:
    """The delayed system's roots near the Padé(2,2) roots: Newton (secant) on the
    reference's det(λI − A(λ)), each checked to be a zero of it."""
    seeds = np.linalg.eigvals(rl.pade_state_matrix(system, tau1=tau1))
    found: list[complex] = []
    for seed in seeds:
        root = complex(
            newton(  # type: ignore[call-overload]  # complex secant steps
                lambda lam: rl.delay_characteristic(system, lam, tau1=tau1),
                complex(seed),
                tol=1e-14,
                maxiter=100,
            )
        )
        scale = abs(rl.delay_characteristic(system, root + 1e-3, tau1=tau1)) / 1e-3
        assert abs(rl.delay_characteristic(system, root, tau1=tau1)) < 1e-8 * scale
        if all(abs(root - r) > 1e-8 for r in found):
            found.append(root)
    return np.array(found)


def test_small_disturbance_with_delayed_canopy_has_the_delay_roots() -> None:
    """As above with τ1 = 0.6 a pure delay (667 segments): the slow roots of the
    quasi-polynomial within 2% (measured at most 0.47%, the real root; the fast mode 0.13%)."""
    roots = delay_roots(SAMPLE1, 0.6)
    assert roots.size >= 7
    assert_roots_fitted(roots, fitted_roots(lagged(SAMPLE1, tau1=0.6, lag="delay"), 400.0), 0.02)


@pytest.mark.parametrize(("tau1", "tau3"), [(0.6, 0.0), (0.0, 0.3), (0.6, 0.3)])
def test_jacobian_at_settled_descent_has_the_lagged_roots(tau1: float, tau3: float) -> None:
    """§5.2 linearised about vertical descent is §5.6: every root of ``lagged_analysis`` is
    an eigenvalue of the nonlinear Jacobian over the 25 dynamic states (measured within
    1.1e-13; the Jacobian's own error is about 1e-12 relative)."""
    system = lagged(SAMPLE1, tau1=tau1, tau3=tau3)
    jac = rm.jacobian(system, rm.settled_state(system, rm.reference_state(system)))
    assert jac.shape == (25, 25)
    eigenvalues = np.linalg.eigvals(jac)
    for root in rl.lagged_analysis(SAMPLE1, tau1=tau1, tau3=tau3).roots:
        assert np.min(np.abs(eigenvalues - root)) < 1e-10, root


# --------------------------------------------------------------------------------------
# Steady states


@pytest.mark.parametrize("lag", ["first_order", "delay"])
def test_settled_vertical_descent_is_an_exact_equilibrium(lag: str) -> None:
    wind = ps.wind.Uniform(0.2, direction=30.0, vertical=0.05)
    for system in (lagged(FIG9, tau1=0.6, tau3=0.3, lag=lag), lagged(SAMPLE1, tau1=0.6, lag=lag)):
        for air in (None, wind):
            y = rm.reference_state(system)
            w = np.zeros(3)
            if air is not None:
                # Moving with the air: the relative velocity is (0, 0, 1) exactly.
                w = rm.wind_field(system, air)(0.0, np.zeros(3))  # type: ignore[misc]
                y[[IDX["u1"], IDX["v1"], IDX["w1"]]] += w
                y[[IDX["u3"], IDX["v3"], IDX["w3"]]] += w
            xi = rm.crossflow(system, y, wind=air)
            np.testing.assert_array_equal(xi, 0.0)
            if lag == "first_order":
                dy = rm.rhs(system, rm.settled_state(system, y, wind=air), wind=air)
                np.testing.assert_array_equal(dy[24:], 0.0)
            else:
                dy = rm.rhs(system, y, xi=xi, wind=air)
            np.testing.assert_array_equal(dy[:21], 0.0)
            np.testing.assert_array_equal(dy[21:24], np.array([0.0, 0.0, 1.0]) + w)


def test_trims_are_unchanged_by_a_lag_and_settled_glides_are_equilibria() -> None:
    """§5.2: a steady state has ξ = χ, so the trims are the quasi-steady ones. At a glide
    (α1 ≈ 15.75°) the lagged rhs of the settled state is the quasi-steady one up to rounding
    (arcsin|χ| for atan2), and its lag rows are exactly 0."""
    a0 = math.radians(15.0)
    chute = ps.aero.Polynomial(cn=(-0.5, 0.5 / a0**2), ct=(1.0,))
    quasi = ReferenceSystem(SAMPLE1.dimensionless, chute, SAMPLE1.aero_payload)
    core_system = ps.paper_sample(CNa1=1.0).replace(aero_parachute=chute)
    glide = max(ps.trims(core_system), key=lambda t: t.alpha1).state
    for lag in ("first_order", "delay"):
        system = lagged(quasi, tau1=0.6, tau3=0.3, lag=lag)
        np.testing.assert_array_equal(rs.trim(system, glide).state, rs.trim(quasi, glide).state)
    trim = rs.trim(quasi, glide).state
    assert math.degrees(math.asin(math.hypot(*rm.crossflow(quasi, trim)[:2]))) > 15.0
    settled = rm.settled_state(quasi, trim)
    dy = rm.rhs(lagged(quasi, tau1=0.6, tau3=0.3), settled)
    np.testing.assert_array_equal(dy[24:], 0.0)
    np.testing.assert_allclose(dy[:24], rm.rhs(quasi, trim), rtol=0.0, atol=1e-13)
    assert np.max(np.abs(dy[:21])) < 1e-10  # the trim's own residual


# --------------------------------------------------------------------------------------
# The method of steps


def test_breaking_points_merge_both_lags_onto_exact_multiples() -> None:
    points = breaking_points((1.0, 3.0), (0.6, 0.3))
    # 1 + 0.6k and 1 + 0.3k coincide at 1.6 and 2.2 (rounding apart): kept once.
    np.testing.assert_allclose(points, [1.3, 1.6, 1.9, 2.2, 2.5, 2.8, 3.0], rtol=0, atol=1e-15)
    assert 1.0 + 0.6 in points and 1.0 + 3 * 0.3 in points
    # Incommensurate lags: the multiples, and the combinations where low derivatives jump.
    points = breaking_points((0.0, 3.0), (0.6, 0.25))
    multiples = {0.6 * k for k in range(1, 5)} | {0.25 * k for k in range(1, 12)}
    combinations = {0.6 + 0.25, 0.6 + 2 * 0.25, 2 * 0.6 + 0.25, 0.6 + 7 * 0.25}
    assert (multiples | combinations) <= set(points) and points[-1] == 3.0
    assert 0.6 + 8 * 0.25 not in set(points)  # k + m = 9: the 10th derivative jumps
    assert np.all(np.diff(points) <= 0.25 + 1e-15) and np.all(np.diff(points) > 0.0)
    np.testing.assert_array_equal(breaking_points((0.0, 1.0), (0.0, 0.0)), [1.0])
    with pytest.raises(ParameterError, match="segments"):
        breaking_points((0.0, 1e3), (1e-4, 0.0))


def test_delay_reads_the_dense_output_and_the_wind_tau_earlier() -> None:
    """ξ3(t) is χ3 of the solution at t − τ3, with the wind of that time (a gust in time),
    and the parachute (τ1 = 0) uses its current χ; the dense output matches the output."""
    gust = ps.wind.CosineGust(0.1, 90.0, onset=2.0, rise=1.0, hold=0.5, fall=1.5, vertical=0.02)
    system = lagged(FIG9, tau3=0.7, lag="delay")
    t = np.linspace(0.0, 8.0, 33)
    run = simulate(
        system,
        (0.0, 8.0),
        rm.pitched_state(FIG9, 5.0),
        rtol=1e-9,
        atol=1e-12,
        t_eval=t,
        dense_output=True,
        wind=gust,
    )
    assert run.xi is not None and run.sol is not None
    np.testing.assert_allclose(run.sol(t), run.y, rtol=0, atol=1e-12)
    for k, tk in enumerate(t):
        now = rm.crossflow(system, run.y[:, k], t=tk, wind=gust)
        past = tk - 0.7
        before = rm.pitched_state(FIG9, 5.0) if past <= 0.0 else run.sol(past)
        then = rm.crossflow(system, before, t=max(past, 0.0), wind=gust)
        np.testing.assert_array_equal(run.xi[:2, k], now[:2])
        np.testing.assert_allclose(run.xi[2:, k], then[2:], rtol=0, atol=1e-14)
        force = rm.riser_force(system, run.y[:, k], t=tk, wind=gust, xi=run.xi[:, k])
        assert run.riser_force[k] == force
    # The gust blows across the payload: its lagged crossflow differs from its current one.
    current = np.array(
        [rm.crossflow(system, run.y[:, k], t=tk, wind=gust) for k, tk in enumerate(t)]
    ).T
    assert np.max(np.abs(current[2:] - run.xi[2:])) > 1e-3


def test_delay_history_before_the_start() -> None:
    """Only the history on [t0 − τ, t0] matters; the default is y0's χ, constant."""
    system = lagged(FIG9, tau1=0.5, lag="delay")
    y0 = rm.pitched_state(FIG9, 5.0)
    far = rm.pitched_state(FIG9, 30.0)
    t = np.linspace(2.0, 6.0, 9)
    kw: dict[str, Any] = {"rtol": 1e-9, "atol": 1e-12, "t_eval": t}
    default = simulate(system, (2.0, 6.0), y0, **kw)
    same = simulate(system, (2.0, 6.0), y0, history=lambda s: y0 if s >= 1.5 else far, **kw)
    np.testing.assert_array_equal(same.y, default.y)
    other = simulate(system, (2.0, 6.0), y0, history=lambda s: far, **kw)
    assert np.max(np.abs(other.y - default.y)) > 1e-3
    with pytest.raises(ParameterError, match="history"):
        simulate(system, (2.0, 6.0), y0, history=lambda s: y0[:5], **kw)


def test_delay_events_stop_where_the_dense_output_crosses() -> None:
    system = lagged(FIG9, tau1=0.6, tau3=0.3, lag="delay")
    run = simulate(
        system,
        (0.0, 30.0),
        rm.pitched_state(FIG9, 5.0),
        rtol=1e-9,
        atol=1e-12,
        events=angle_event("th3", 10.0),
        dense_output=True,
    )
    assert run.status == 1 and run.t_events is not None and run.y_events is not None
    (hit,) = run.t_events[0]
    assert run.t[-1] == hit and 5.0 < hit < 30.0
    assert math.degrees(run.sol(hit)[IDX["th3"]]) == pytest.approx(10.0, abs=1e-9)
    np.testing.assert_array_equal(run.y_events[0][0], run.y[:, -1])
    # Counted across segments: the second crossing (falling back) is after the first.
    twice = simulate(
        system,
        (0.0, 60.0),
        rm.pitched_state(FIG9, 5.0),
        rtol=1e-9,
        atol=1e-12,
        events=angle_event("th3", 10.0, terminal=2, direction=0.0),
    )
    assert twice.status == 1 and twice.t_events is not None
    assert twice.t_events[0].size == 2 and twice.t_events[0][0] == pytest.approx(hit, abs=1e-9)


def test_first_order_start_settles_a_24_state_and_keeps_a_28_state() -> None:
    system = lagged(FIG9, tau1=0.6, tau3=0.3)
    y0 = rm.pitched_state(FIG9, 5.0)
    run = simulate(system, (0.0, 1.0), y0, t_eval=[0.0, 1.0])
    np.testing.assert_array_equal(run.y[:, 0], rm.settled_state(FIG9, y0))
    given = np.concatenate([y0, [0.0, 0.0, 0.0, 0.0]])
    kept = simulate(system, (0.0, 1.0), given, t_eval=[0.0, 1.0])
    np.testing.assert_array_equal(kept.y[:, 0], given)
    assert kept.xi is not None
    np.testing.assert_array_equal(kept.xi[:, 0], 0.0)  # the forces saw the given ξ
    # The unsettled start lags: the lag states relax towards χ at rate 1/τ.
    chi = rm.crossflow(FIG9, kept.y[:, 1])
    assert abs(kept.y[IDX["a1x"], 1] - chi[0]) < abs(chi[0])


def test_uniform_wind_moves_a_lagged_run_with_the_air() -> None:
    """The lag acts on the velocity relative to the air: in a uniform wind, a start moving
    with the air gives the still-air attitudes (to the integration tolerance)."""
    wind = ps.wind.Uniform(0.2, direction=30.0, vertical=0.05)
    t = np.linspace(0.0, 5.0, 11)
    y0 = rm.pitched_state(FIG9, 5.0)
    for lag in ("first_order", "delay"):
        system = lagged(FIG9, tau1=0.6, tau3=0.3, lag=lag)
        still = simulate(system, (0.0, 5.0), y0, rtol=1e-10, atol=1e-12, t_eval=t)
        w = rm.wind_field(system, wind)(0.0, np.zeros(3))  # type: ignore[misc]
        moving = y0.copy()
        for body, euler in (("1", slice(12, 15)), ("3", slice(18, 21))):
            b = rm.direction_cosines(*y0[euler])
            moving[[IDX["u" + body], IDX["v" + body], IDX["w" + body]]] += b.T @ w
        windy = simulate(system, (0.0, 5.0), moving, rtol=1e-10, atol=1e-12, t_eval=t, wind=wind)
        angles = [IDX[n] for n in ("th1", "th2", "th3", "phi1", "phi3")]
        np.testing.assert_allclose(windy.y[angles], still.y[angles], rtol=0, atol=1e-8)


# --------------------------------------------------------------------------------------
# Bad input


def test_lag_inputs_are_checked() -> None:
    system = lagged(FIG9, tau1=0.6)
    y = rm.reference_state(FIG9)
    with pytest.raises(ParameterError, match="tau1"):
        rm.rhs(system, y)  # a lagged system needs its lag states or xi
    with pytest.raises(ParameterError, match="xi"):
        rm.rhs(lagged(system, lag="delay"), y, xi=[0.0, 0.0])
    with pytest.raises(ParameterError, match="28 states"):
        rm.rhs(lagged(system, lag="delay"), rm.settled_state(FIG9, y))
    with pytest.raises(ParameterError, match="tau3"):
        rm.rhs(lagged(FIG9, tau3=-0.1), rm.settled_state(FIG9, y))
    with pytest.raises(ParameterError, match="lag"):
        paper_sample(tau1=0.1, lag="second_order")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="history"):
        simulate(system, (0.0, 1.0), y, history=lambda s: y)
    with pytest.raises(ParameterError, match="y0"):
        simulate(lagged(system, lag="delay"), (0.0, 1.0), rm.settled_state(FIG9, y))
    with pytest.raises(ParameterError, match="atol"):
        simulate(system, (0.0, 1.0), y, atol=np.full(24, 1e-9))
    with pytest.raises(ParameterError, match="tau1"):
        rm.jacobian(system, y)


def test_the_lags_of_a_parastab_system_are_read() -> None:
    """The reference reads ``tau1``, ``tau3`` and ``lag`` of a ``ps.System`` as its own."""
    for lag in ("first_order", "delay"):
        core_system = ps.paper_sample(CNa1=1.0, tau1=0.6, tau3=0.3, lag=lag)
        mine = paper_sample(CNa1=1.0, tau1=0.6, tau3=0.3, lag=lag)
        y = rm.pitched_state(mine, 5.0)
        ours = simulate(core_system, (0.0, 2.0), y, t_eval=[2.0])
        np.testing.assert_array_equal(ours.y, simulate(mine, (0.0, 2.0), y, t_eval=[2.0]).y)
        assert ours.y.shape == ((28, 1) if lag == "first_order" else (24, 1))
