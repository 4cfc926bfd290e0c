"""Periodic orbits (issue 18, Deliver 2 and 5): Newton shooting on the core's monodromy,
its Floquet multipliers against a finite-difference monodromy of the reference, the
reference's own shooting, and pseudo-arclength continuation from a Hopf point with its
folds and the stability of each orbit."""

from __future__ import annotations

import re

import matplotlib
import numpy as np
import pytest

import parastab as ps
from parastab import _core
from parastab import reference as ref
from parastab.reference import orbits as ref_orbits

matplotlib.use("Agg")

N = int(_core.LAYOUT["n_dynamic"])
EQ36 = ps.paper_sample(aero="cubic")
LAGGED = ps.paper_sample(aero="cubic", tau1=0.6)
#: The Eq. 36 sample with a parachute whose C_T falls steeply with α (1 − 20α²): the
#: orbits born at the Hopf point of C_Nα1 = 1.1859 turn back at a fold near 1.504.
FOLDING = EQ36.replace(aero_parachute=ps.aero.Polynomial(cn=[1.0, 2.5], ct=[1.0, -20.0]))


def match(expected: np.ndarray, got: np.ndarray) -> np.ndarray:
    """``got`` reordered greedily to pair each expected value with its nearest."""
    left = list(got)
    out = []
    for z in expected:
        k = int(np.argmin([abs(w - z) for w in left]))
        out.append(left.pop(k))
    return np.array(out)


@pytest.fixture(scope="module")
def orbit() -> ps.PeriodicOrbit:
    # The second orbit of the Eq. 36 sample's branch (C_Nα1 ≈ 1.24, parachute ±0.63°),
    # polished at the default tolerances.
    start = ps.continuation(EQ36, "CNa1", (1.0, 2.0), n_points=2).orbits[-1]
    return ps.periodic_orbit(start.system, start.y0, start.period)


@pytest.fixture(scope="module")
def folding() -> ps.OrbitBranch:
    return ps.continuation(FOLDING, "CNa1", (1.0, 2.0), n_points=10, step=0.1, max_step=0.3)


def test_a_shooting_solution_integrated_once_around_closes_to_1e9(orbit: ps.PeriodicOrbit) -> None:
    assert orbit.closure < 1e-9 and orbit.constraint < 1e-9
    # Integrated again by the ordinary run (not the variational one) and by the reference's
    # solve_ivp, each to ~1e-12 over one period: both close to 1e-9.
    run = ps.simulate(orbit.system, (0.0, orbit.period), orbit.y0, rtol=1e-12, atol=1e-15)
    assert np.abs(run.y[:N, -1] - orbit.y0[:N]).max() < 1e-9
    end = ref_orbits.flow(orbit.system, orbit.y0, orbit.period, rtol=1e-12)
    assert np.abs(end - orbit.y0[:N]).max() < 1e-9
    # It is an oscillation, not a steady state: the parachute swings by ±0.63°.
    assert orbit.amplitude_deg[0] == pytest.approx(0.628, abs=0.002)


def test_floquet_multipliers_agree_with_a_finite_difference_monodromy_of_the_reference(
    orbit: ps.PeriodicOrbit,
) -> None:
    phi = ref_orbits.monodromy(orbit.system, orbit.y0, orbit.period, h=1e-5)
    # Measured 3e-9. Central differences of flows good to ~1e-13: truncation h^2|phi'''|
    # ~ 1e-10 and rounding 1e-13/h ~ 1e-8, far below 1e-6 and Phi's entries (up to 3.6).
    np.testing.assert_allclose(
        orbit.monodromy, phi, rtol=0, atol=1e-6 * max(1.0, np.abs(phi).max())
    )
    mu = ref_orbits.floquet_multipliers(orbit.system, orbit.y0, phi)
    assert mu.size == orbit.multipliers.size == 13
    # Measured 3.6e-10: each multiplier moves by about its condition times Phi's error;
    # the pitch- and yaw-plane copies of the slow mode are a double multiplier, semisimple.
    np.testing.assert_allclose(match(orbit.multipliers, mu), orbit.multipliers, rtol=0, atol=1e-6)
    # The planar orbit is stable in its plane and unstable out of it (coning), by 1e-4.
    assert orbit.stable_in_plane and not orbit.stable
    assert orbit.planar_multipliers is not None
    assert orbit.planar_multipliers.size == 7
    assert (
        np.abs(orbit.planar_multipliers).max() < 1.0 - 1e-5 < 1.0 + 1e-5 < orbit.largest_multiplier
    )
    # The in-plane multipliers are among all of them.
    np.testing.assert_allclose(
        match(orbit.planar_multipliers, orbit.multipliers), orbit.planar_multipliers, atol=1e-12
    )


def test_the_reference_shooting_finds_the_same_orbit(orbit: ps.PeriodicOrbit) -> None:
    # From one guess off the orbit (in its plane, closure ~1e-4), both solve their own
    # equations; the phase condition is the same plane through the guess, and both gauges
    # hold the yaw plane at zero, so they land on the same point. The reference varies the
    # pitch plane's states only (its flows are slow; the yaw plane stays zero).
    guess = orbit.y0.copy()
    guess[ps.STATE_NAMES.index("u1")] += 1e-5
    guess[ps.STATE_NAMES.index("q1")] -= 5e-5
    plane = [k for k, n in enumerate(ps.STATE_NAMES[:N]) if n[:-1] in ("u", "w", "q", "th")]
    theirs = ref_orbits.periodic_orbit(orbit.system, guess, orbit.period * 1.00001, states=plane)
    ours = ps.periodic_orbit(orbit.system, guess, orbit.period * 1.00001, tol=1e-12, rtol=1e-13)
    assert theirs.closure < 1e-12 and ours.closure < 1e-12
    # Near the Hopf point the orbit is ill-conditioned: its radial multiplier is 1 - 1e-4,
    # so a closure error d moves the amplitude by ~d/1e-4 and the period (dT/dA ~ 0.5) by
    # half that. Both close to 1e-12 here; measured 2.4e-12 apart in T and 1.1e-11 in the
    # states; 1e-9 and 1e-8 leave room for the integrators' ~1e-12 over a period.
    assert theirs.period == pytest.approx(ours.period, rel=0, abs=1e-9)
    np.testing.assert_allclose(theirs.y0[:N], ours.y0[:N], rtol=0, atol=1e-8)
    np.testing.assert_allclose(ref.constraint_residual(orbit.system, theirs.y0), 0.0, atol=1e-10)


def test_continuation_starts_at_the_hopf_point_of_stability_boundary() -> None:
    branch = ps.continuation(EQ36, "CNa1", (1.0, 2.0), n_points=3)
    assert branch.hopf == ps.stability_boundary(EQ36, "CNa1", (1.0, 2.0))[-1]
    lin = ps.linear_analysis(EQ36.replace(CNa1=branch.hopf))
    assert branch.hopf_frequency == pytest.approx(np.abs(lin.roots.imag).max(), rel=1e-8)
    # The fast mode is the parachute's: it sets the first amplitude, 0.5°.
    assert branch.body == 1
    # (Half its peak-to-peak, sampled: the first orbit's largest θ1 is 0.5° exactly.)
    assert branch.amplitude_deg[0, 0] == pytest.approx(0.5, abs=1e-6)
    # Supercritical in the plane: the amplitude grows as the parameter passes the Hopf
    # point, as √(μ − μ_H) to leading order, with T → 2π/ω there.
    mu, amp = branch.parameter, branch.amplitude_deg[:, 0]
    assert np.all(np.diff(mu) > 0) and np.all(mu > branch.hopf)
    ratio = amp**2 / (mu - branch.hopf)
    assert ratio.max() / ratio.min() < 1.1
    assert branch.period[0] == pytest.approx(2 * np.pi / branch.hopf_frequency, rel=1e-3)
    for o in branch.orbits:
        assert o.closure < 1e-8
    # Its equilibrium: stable below the Hopf point, unstable above.
    eq = branch.equilibrium
    assert np.all((eq[:, 1] < 0) == (eq[:, 0] < branch.hopf))


def test_continuation_locates_the_fold_where_stability_changes(folding: ps.OrbitBranch) -> None:
    (fold,) = folding.folds
    mu = folding.parameter
    k = fold.index
    # The parameter rises to the fold and falls after it; the fold is the highest value.
    assert np.all(np.diff(mu[: k + 1]) > 0) and np.all(np.diff(mu[k + 1 :]) < 0)
    assert mu.max() < fold.parameter < mu.max() + 0.01
    assert fold.parameter == pytest.approx(1.50428, abs=1e-4)
    # A real multiplier passes through 1 there: in the plane, the orbits before it are
    # stable and those after it unstable; at the fold it is 1 to the location's accuracy.
    assert folding.stable_in_plane[: k + 1].all() and not folding.stable_in_plane[k + 1 :].any()
    assert fold.orbit.planar_multipliers is not None
    assert np.abs(fold.orbit.planar_multipliers - 1.0).min() < 1e-6
    assert fold.amplitude_deg[0] == pytest.approx(3.43, abs=0.02)
    # Out of the plane all are unstable.
    assert not folding.stable.any()


def test_an_unstable_multiplier_is_the_growth_of_a_perturbation_of_the_nonlinear_run(
    folding: ps.OrbitBranch,
) -> None:
    orbit = folding.orbits[-1]  # past the fold, unstable in its plane
    assert orbit.planar_multipliers is not None
    m = float(orbit.planar_multipliers[0].real)
    assert m > 1.05
    w, v = np.linalg.eig(orbit.monodromy)
    e = np.real(v[:, np.argmin(np.abs(w - m))])
    eps, periods = 1e-7, 4
    y = orbit.y0.copy()
    y[:N] += eps * e
    span = (0.0, periods * orbit.period)
    run = ps.simulate(orbit.system, span, y, rtol=1e-12, atol=1e-15)
    unperturbed = ps.simulate(orbit.system, span, orbit.y0, rtol=1e-12, atol=1e-15)
    growth = (run.y[:N, -1] - unperturbed.y[:N, -1]) / eps
    # After k periods the perturbation is m^k e, to O(eps) ~ 1e-7 relative and the runs'
    # errors over eps (1e-12·k/1e-7 ~ 1e-5) relative.
    np.testing.assert_allclose(growth, m**periods * e, rtol=0, atol=1e-4 * m**periods)


def test_bifurcation_plot_draws_stable_solid_and_unstable_dashed(folding: ps.OrbitBranch) -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ps.plot.bifurcation(folding, ax, in_plane=True, label="branch")
    styles = [line.get_linestyle() for line in ax.lines]
    # The branch: one stable run, one unstable; the equilibrium: stable then unstable;
    # then the Hopf point and the fold as markers.
    assert styles[:4] == ["-", "--", "-", "--"]
    markers = [line.get_marker() for line in ax.lines[4:]]
    assert markers == ["o", "x"]
    assert ax.lines[5].get_xdata()[0] == folding.folds[0].parameter
    assert "parachute" in ax.get_ylabel()
    with pytest.raises(ps.ParameterError, match=r"^branch"):
        ps.plot.bifurcation("not a branch", ax)
    plt.close(fig)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: ps.periodic_orbit(EQ36, ps.reference_state(EQ36), 3.6), "y0"),
        (lambda: ps.periodic_orbit(EQ36, ps.pitched_state(EQ36, 1.0), 0.0), "period"),
        (lambda: ps.periodic_orbit(EQ36, np.zeros(3), 3.6), "y0"),
        (lambda: ps.periodic_orbit(EQ36, ps.pitched_state(EQ36, 1.0), 3.6, tol=-1.0), "tol"),
        (lambda: ps.continuation(EQ36, "nope", (1.0, 2.0)), "'nope'"),
        (lambda: ps.continuation(EQ36, "CNa1", (2.0, 1.0)), "bounds"),
        (lambda: ps.continuation(EQ36, "CNa1", (0.15, 0.3)), "bounds"),
        (lambda: ps.continuation(EQ36, "CNa1", (1.0, 2.0), n_points=0), "n_points"),
        (lambda: ps.continuation(EQ36, "CNa1", (1.0, 2.0), hopf=3.0), "hopf"),
        (lambda: ps.continuation(EQ36, "CNa1", (1.0, 2.0), body=4), "body"),
        (lambda: ps.orbit_guess("run"), "result"),
        (lambda: ps.continuation(LAGGED, "CNa1", (1.0, 2.0)), "system"),
        (lambda: ps.periodic_orbit(LAGGED, ps.pitched_state(LAGGED, 1.0), 3.6), "system"),
    ],
)
def test_bad_input_names_the_parameter(call: object, name: str) -> None:
    with pytest.raises(ps.ParameterError, match=rf"^{re.escape(name)}(?!\w)"):
        call()  # type: ignore[operator]


def test_the_eq36_basin_is_bounded_by_the_saddle_glide_trim() -> None:
    # issue 18, Deliver 3's note: what bounds the basin of vertical descent at the critical
    # pitch is the gliding trim, a saddle with one real unstable root, not a cycle.
    critical = ps.critical_disturbance(EQ36, kind="pitch")
    (glide,) = [t for t in ps.trims(EQ36, (0.0, 1.2), n_starts=5) if t.alpha1 > 0.0]
    roots = glide.linearize().roots
    unstable = roots[roots.real > 0.0]
    assert unstable.size == 1 and unstable[0].imag == 0.0
    rate = float(unstable[0].real)
    assert rate == pytest.approx(0.0782, abs=1e-4)
    # The two runs that bracket the critical pitch leave each other at the saddle's rate,
    # while they linger near it (before either diverges, t* < 130).
    t = np.arange(0.0, 130.0, 0.5)
    lo, hi = (
        ps.simulate(EQ36, (0.0, 130.0), ps.pitched_state(EQ36, a), rtol=1e-12, atol=1e-15, t_eval=t)
        for a in critical.interval
    )
    gap = np.abs(lo.y[:N] - hi.y[:N]).max(axis=0)
    window = (t >= 40.0) & (t <= 120.0)
    fitted = np.polyfit(t[window], np.log(gap[window]), 1)[0]
    # Measured 0.0773: 1% from the root; the transients of the other modes (the slowest
    # decays at 0.0027) and the fast parachute pair's wobble on the gap account for it.
    assert fitted == pytest.approx(rate, rel=0.03)
    # No small cycle surrounds vertical descent below the Hopf point in C_Nα1 (1.1859):
    # its orbits exist only above it (test_continuation_starts_at_the_hopf_point...).
