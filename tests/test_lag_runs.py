"""The nonlinear model with first-order lags (issue 16; docs/theory.md §5.2): its runs
reduce to the quasi-steady model as τ → 0, linearise to the lagged Eq. 29, and run the
same in every path."""

from __future__ import annotations

import numpy as np
import pytest

import parastab as ps

#: Wolf's pitch-plane states and each lagged body's x component of ξ: the lagged Eq. 29's
#: states (docs/theory.md §5.6).
PITCH_PLANE = ("u1", "th1", "q1", "u3", "th3", "q3", "th2")


def lagged(tau1: float, tau3: float, **overrides: float) -> ps.System:
    return ps.paper_sample(CNa1=1.0, tau1=tau1, tau3=tau3, **overrides)


def test_the_lag_states_follow_wolfs_and_start_settled() -> None:
    s = lagged(0.6, 0.3)
    assert s.state_names[: len(ps.STATE_NAMES)] == ps.STATE_NAMES
    assert s.state_names[len(ps.STATE_NAMES) :] == ("a1x", "a1y", "a3x", "a3y")
    assert ps.paper_sample().state_names == ps.STATE_NAMES
    y = ps.pitched_state(s, 5.0)
    res = ps.simulate(s, (0.0, 1.0), y, t_eval=[0.0])
    # Settled: ξ = χ = (u, v)/c of each body's air velocity at its centre of pressure.
    u1, w1 = y[ps.STATE_NAMES.index("u1")], y[ps.STATE_NAMES.index("w1")]
    a1x = res.y[s.state_names.index("a1x"), 0]
    assert a1x == pytest.approx(u1 / np.hypot(u1, w1), rel=1e-15)
    # A settled lag does not move at the start.
    dy = ps.rhs(s, y)
    assert dy.shape == (len(s.state_names),)
    assert np.all(dy[len(ps.STATE_NAMES) :] == 0.0)
    np.testing.assert_allclose(
        dy[: len(ps.STATE_NAMES)], ps.rhs(ps.paper_sample(CNa1=1.0), y), rtol=1e-13, atol=1e-16
    )


def test_tau_zero_is_the_quasi_steady_model_and_small_tau_converges_to_it_at_first_order() -> None:
    plain = ps.paper_sample(CNa1=1.0, aero="cubic")
    y0 = ps.pitched_state(plain, 5.0)
    times = np.linspace(0.0, 20.0, 9)
    opts = {"t_eval": times, "rtol": 1e-10, "atol": 1e-12}
    quasi = ps.simulate(plain, (0.0, 20.0), y0, **opts)
    zero = ps.paper_sample(CNa1=1.0, aero="cubic", tau1=0.0, tau3=0.0)
    assert zero.state_names == ps.STATE_NAMES
    np.testing.assert_array_equal(ps.simulate(zero, (0.0, 20.0), y0, **opts).y, quasi.y)
    errors = []
    for tau in (1e-2, 1e-3):
        s = ps.paper_sample(CNa1=1.0, aero="cubic", tau1=tau, tau3=tau)
        run = ps.simulate(s, (0.0, 20.0), y0, **opts)
        errors.append(np.max(np.abs(run.y[: len(ps.STATE_NAMES)] - quasi.y)))
    # First order in τ: a tenth of τ, a tenth of the difference (the O(τ²) rest and the
    # integration error, 1e-9, move the ratio by under 2%).
    assert 9.0 < errors[0] / errors[1] < 11.0
    assert errors[1] < 1e-3 * 5.0  # of a 5° (0.087 rad) motion, about τ times its rates


@pytest.mark.parametrize(("tau1", "tau3"), [(0.6, 0.0), (0.0, 0.3), (0.074, 0.3)])
def test_the_linearisation_about_steady_descent_is_the_lagged_eq29(
    tau1: float, tau3: float
) -> None:
    s = lagged(tau1, tau3)
    lin = ps.linearize(s, ps.reference_state(s))
    analysis = ps.linear_analysis(s)
    # Both planes and the axial root, as without a lag (linearize's docstring), and each
    # lagged body's two lag states: the exact Jacobian of §5.2's force against the
    # polynomial of §5.6, two independent derivations.
    expected = np.concatenate([analysis.roots, analysis.roots, [analysis.axial_root]])
    assert len(lin.roots) == len(expected)
    for z in expected:
        assert np.min(np.abs(lin.roots - z)) < 1e-10 * abs(z)
    assert lin.lambda_p == pytest.approx(analysis.lambda_p, rel=1e-10)
    lags = {n for n in lin.state_names if n.startswith("a")}
    assert lags == {f"a{j}{c}" for j, tau in (("1", tau1), ("3", tau3)) if tau > 0 for c in "xy"}


def test_trims_are_the_quasi_steady_ones_with_the_lags_settled() -> None:
    s = lagged(0.6, 0.3, aero="cubic")
    t = ps.trim(s, ps.pitched_state(s, 2.0))
    plain = ps.trim(ps.paper_sample(CNa1=1.0, aero="cubic"), ps.pitched_state(s, 2.0))
    np.testing.assert_array_equal(t.state, plain.state)
    assert t.system is s
    assert t.linearize().lambda_p == pytest.approx(ps.linear_analysis(s).lambda_p, rel=1e-9)


def _fitted_roots(system: ps.System, window: tuple[float, float], dt: float) -> np.ndarray:
    """The continuous-time roots of the least-squares linear map that carries the 0.5°
    run's pitch-plane states one sample on, over ``window`` (exact DMD)."""
    names = system.state_names
    keep = [
        *PITCH_PLANE,
        *(f"a{j}x" for j, tau in (("1", system.tau1), ("3", system.tau3)) if tau > 0),
    ]
    times = np.arange(0.0, window[1] + 0.5 * dt, dt)
    run = ps.simulate(
        system,
        (0.0, window[1]),
        ps.pitched_state(system, 0.5),
        t_eval=times,
        rtol=1e-11,
        atol=1e-13,
    )
    x = run.y[[names.index(n) for n in keep]][:, times >= window[0]]
    step = x[:, 1:] @ np.linalg.pinv(x[:, :-1])
    return np.log(np.linalg.eigvals(step).astype(complex)) / dt


@pytest.mark.parametrize(("tau1", "tau3"), [(0.6, 0.0), (0.074, 0.0), (0.0, 0.3), (0.6, 0.3)])
def test_a_small_disturbance_decays_at_the_lagged_roots(tau1: float, tau3: float) -> None:
    """Issue 16's check: the decay rate and frequency of each mode, fitted from a 0.5° run
    of the nonlinear model, within 2% of the lagged roots.

    The lag's own real root (|λ| ≥ 1.6 here) is gone after a few t*, so it is fitted over
    t* 0–20; the slow modes over t* 200–800, after it has died out, where the motion is
    smallest and the fit least biased by the cubic terms of a 0.5° motion (which shift the
    weakest decay rates, ~1e-3, by about 1% at t* 0–200, and by 1e-5 at 0.05°)."""
    s = lagged(tau1, tau3)
    roots = ps.linear_analysis(s).roots
    slow, fast = _fitted_roots(s, (200.0, 800.0), 0.1), _fitted_roots(s, (0.0, 20.0), 0.01)
    for z in roots:
        fitted = fast if z.imag == 0 and abs(z) > 1.0 else slow
        w = fitted[np.argmin(np.abs(fitted - z))]
        assert abs(w.real - z.real) < 0.02 * abs(z.real), (z, w)
        assert abs(w.imag - z.imag) <= 0.02 * abs(z.imag), (z, w)


def test_lanes_scalar_and_single_runs_agree_for_lagged_batches() -> None:
    # Lagged and unlagged systems in one batch: the batch runs the lagged model, in which
    # a system without lags is quasi-steady (its lag states stay put).
    systems = [
        ps.paper_sample(CNa1=c, tau1=t)
        for c, t in [(1.0, 0.6), (0.9, 0.0), (1.1, 0.074), (0.95, 0.3), (1.0, 0.2)]
    ]
    y0 = ps.pitched_state(systems[0], 5.0)
    times = np.linspace(0.0, 100.0, 11)
    lanes = ps.simulate_batch(systems, (0.0, 100.0), y0, t_eval=times, simd=True)
    scalar = ps.simulate_batch(systems, (0.0, 100.0), y0, t_eval=times, simd=False)
    assert lanes.y.shape == (5, len(ps.paper_sample(tau1=0.1).state_names), 11)
    # Lanes differ from the scalar path by rounding (wide's sin, cos, atan2).
    np.testing.assert_allclose(lanes.y, scalar.y, rtol=0.0, atol=1e-10)
    for i, system in enumerate(systems):
        single = ps.simulate(system, (0.0, 100.0), y0, t_eval=times)
        n = single.y.shape[0]
        if n == scalar.y.shape[1]:
            np.testing.assert_array_equal(single.y, scalar.y[i])
        else:
            # The unlagged system ran in the lagged model: the same equations, whose four
            # still states change the error norm's average, so the steps: within rtol.
            np.testing.assert_allclose(single.y, scalar.y[i, :n], rtol=0.0, atol=1e-6)


def test_a_monte_carlo_disperses_the_lag() -> None:
    s = lagged(0.6, 0.0)
    study = ps.monte_carlo(
        s,
        16,
        {"tau1": ps.dist.Uniform(0.3, 0.9), "CNa1": ps.dist.Uniform(0.9, 1.1)},
        seed=3,
        t_span=(0.0, 50.0),
        initial_pitch_deg=5.0,
    )
    assert len(study.summary) == 16
    assert np.all(study.summary["status"] == 0)
    # Sample 5 is its own reproducible run.
    row = study.summary.iloc[5]
    one = ps.paper_sample(CNa1=float(row["CNa1"]), tau1=float(row["tau1"]))
    again = ps.simulate_batch([one], (0.0, 50.0), ps.pitched_state(one, 5.0))
    assert float(again["max_abs_th3"].iloc[0]) == pytest.approx(
        float(study.summary["max_abs_th3"].iloc[5]), rel=1e-12
    )


def test_lagged_inputs_are_checked() -> None:
    s = lagged(0.6, 0.3)
    with pytest.raises(ps.ParameterError, match=r"y0 has shape \(5,\); it must have shape \(28,\)"):
        ps.simulate(s, (0.0, 1.0), np.zeros(5))
    y = np.concatenate([ps.reference_state(s), [0.0, np.nan, 0.0, 0.0]])
    with pytest.raises(ps.ParameterError, match=r"not finite"):
        ps.linearize(s, y)
    with pytest.raises(ps.ParameterError, match=r"\(2, 27\); it must be \(24,\) .* \(n, 28\)"):
        ps.simulate_batch([s], (0.0, 1.0), np.zeros((2, 27)))
