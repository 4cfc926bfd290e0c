"""First-order equivalent time lags in the linear analysis (issue 16; docs/theory.md §5.6)."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy.optimize import linear_sum_assignment

import parastab as ps
from parastab.reference import linear as ref
from parastab.reference import params as ref_params

from .strategies import systems

PHYSICAL = {
    "m1": 10.0,
    "m3": 100.0,
    "I1": 5.0,
    "I3": 20.0,
    "ma": 5.0,
    "Ia": 2.0,
    "D1": 8.0,
    "D3": 0.5,
    "L1": 4.0,
    "L2": 10.0,
    "L3": 0.5,
    "L4": 0.2,
    "rho": 1.2,
    "CNa1": 0.5,
    "CT1": 0.8,
    "CNa3": 1.0,
    "CT3": 0.5,
}

# A lag in t*: none, or one from well below to well above the modes' time scales
# (the slowest, 1/0.0026 ≈ 400 t*; the fastest, 1/1.74 ≈ 0.6 t*).
lags = st.one_of(st.just(0.0), st.floats(1e-3, 50.0))


def matched_gap(a: np.ndarray, b: np.ndarray) -> float:
    """The largest |a_i − b_π(i)| / max(1, |b|) over the best one-to-one pairing π."""
    cost = np.abs(a[:, None] - b[None, :]) / np.maximum(1.0, np.abs(b))[None, :]
    rows, cols = linear_sum_assignment(cost)
    return float(cost[rows, cols].max())


def relative_residual(p: np.ndarray, a: np.ndarray, z: complex) -> float:
    """|p(z) − det(zI − A)| over Σ |p_k| |z|^k: the backward error of p as A's polynomial."""
    det = np.linalg.det(z * np.eye(a.shape[0]) - a)
    size = float(np.polyval(np.abs(p), abs(z)))
    return abs(np.polyval(p, z) - det) / size


def backward_error(p: np.ndarray, z: complex) -> float:
    """|p(z)| / (‖p‖₁ max(1, |z|)^deg), the normwise backward error of z as a root of p
    (finite where exact zero coefficients leave Σ |p_k| |z|^k nothing to measure against)."""
    return abs(np.polyval(p, z)) / (np.sum(np.abs(p)) * max(1.0, abs(z)) ** (len(p) - 1))


@settings(max_examples=60, deadline=None)
@given(systems(), lags, lags)
def test_roots_and_polynomial_match_the_reference(
    system: ps.System, tau1: float, tau3: float
) -> None:
    try:
        ps.linear_analysis(system)
    except ps.ParameterError:
        # Out of range already without a lag (a subnormal slope: the polynomial's roots
        # leave double precision's range): then with one too, and for the same reason.
        with pytest.raises(ps.ParameterError, match="out of range for the linear analysis"):
            ps.linear_analysis(system.replace(tau1=tau1, tau3=tau3))
        return
    lin = ps.linear_analysis(system.replace(tau1=tau1, tau3=tau3))
    theirs = ref.lagged_analysis(system, tau1=tau1, tau3=tau3)
    n = 7 + (tau1 > 0) + (tau3 > 0)
    assert lin.roots.shape == (n,) and lin.polynomial.shape == (n + 1,)
    assert lin.state_names == theirs.state_names
    # The reference removes the normal force as a rank-one term: G10 − G9 r4 leaves rounding.
    scale = float(np.max(np.abs(theirs.state_matrix)))
    np.testing.assert_allclose(
        lin.state_matrix, theirs.state_matrix, rtol=1e-14, atol=1e-15 * scale
    )
    # Each side's roots are roots of the other side's polynomial, to a backward error of a
    # few hundred roundings (the core's root contract is 2^-40 ≈ 9e-13).
    for z in lin.roots:
        assert backward_error(theirs.polynomial, complex(z)) < 1e-10
    for z in theirs.roots:
        assert backward_error(lin.polynomial, complex(z)) < 1e-10
    # Roots one to one: a multiple root (the Hypothesis examples find triple zeros) is known
    # only to eps^(1/m) of its neighbourhood, so this pairing is loose; the backward errors
    # above are the tight check.
    assert matched_gap(lin.roots, theirs.roots) < 1e-4
    # The closed-form polynomial against det(zI − A) of the reference's matrix, as a backward
    # error (the coefficients themselves may cancel): rounding of a few dozen operations.
    for z in (0.3 + 0.9j, -1.2 + 0.1j, 2.5 - 3.0j):
        assert relative_residual(lin.polynomial, theirs.state_matrix, z) < 1e-11


@pytest.mark.parametrize("cn1", [0.1, 1.0])
@pytest.mark.parametrize(("tau1", "tau3"), [(0.074, 0.0), (0.6, 0.0), (0.0, 0.3), (0.6, 0.3)])
def test_sample_against_the_reference_polynomial_by_cofactors(
    cn1: float, tau1: float, tau3: float
) -> None:
    lin = ps.linear_analysis(ps.paper_sample(CNa1=cn1, tau1=tau1, tau3=tau3))
    theirs = ref.lagged_analysis(ref_params.paper_sample(CNa1=cn1), tau1=tau1, tau3=tau3)
    # Two expansions of one determinant, each a few hundred roundings of O(1) numbers.
    np.testing.assert_allclose(lin.polynomial, theirs.polynomial, rtol=1e-12, atol=1e-15)
    assert matched_gap(lin.roots, theirs.roots) < 1e-12
    assert lin.lambda_p == pytest.approx(theirs.lambda_p, rel=1e-10)


@pytest.mark.parametrize("cn1", [0.1, 1.0])
@pytest.mark.parametrize(("tau1", "tau3"), [(1e-12, 0.0), (0.0, 1e-12), (1e-12, 1e-12)])
def test_tau_to_zero_gives_the_quasi_steady_roots(cn1: float, tau1: float, tau3: float) -> None:
    quasi = ps.linear_analysis(ps.paper_sample(CNa1=cn1))
    lagged = ps.linear_analysis(ps.paper_sample(CNa1=cn1, tau1=tau1, tau3=tau3))
    n = (tau1 > 0) + (tau3 > 0)
    assert len(lagged.roots) == 7 + n
    # The extra roots run off to −∞ like −1/τ; the first-order correction is O(τ·G) ≪ 1.
    order = np.argsort(lagged.roots.real)
    extra, kept = lagged.roots[order[:n]], lagged.roots[order[n:]]
    for z in extra:
        assert z.imag == 0.0 and abs(z.real * 1e-12 + 1.0) < 1e-6
    # The others move by O(τ) ≈ 1e-12 from the quasi-steady roots.
    assert matched_gap(kept, quasi.roots) < 1e-10
    assert abs(lagged.lambda_p - quasi.lambda_p) < 1e-10
    assert abs(ps.lambda_p(CNa1=cn1, tau1=tau1, tau3=tau3)[()] - quasi.lambda_p) < 1e-10


def test_tau_zero_is_the_quasi_steady_analysis_exactly() -> None:
    plain = ps.linear_analysis(ps.paper_sample(CNa1=1.0))
    zero = ps.linear_analysis(ps.paper_sample(CNa1=1.0, tau1=0.0, tau3=0.0))
    for name in ("G", "polynomial", "roots", "state_matrix"):
        assert np.array_equal(getattr(plain, name), getattr(zero, name))
    assert zero.state_names == ps.LINEAR_STATE_NAMES
    cn = np.linspace(0.05, 2.0, 300)
    assert np.array_equal(ps.lambda_p(CNa1=cn), ps.lambda_p(CNa1=cn, tau1=0.0, tau3=[0.0]))
    # A system without a lag keeps the inputs (and so the repr and dict) it always had.
    assert "tau1" not in ps.paper_sample(tau1=0.0).inputs


@pytest.mark.parametrize(
    ("tau1", "tau3", "names"),
    [(0.5, 0.0, ("a1",)), (0.0, 0.5, ("a3",)), (0.5, 2.0, ("a1", "a3"))],
)
def test_degree_and_states(tau1: float, tau3: float, names: tuple[str, ...]) -> None:
    lin = ps.linear_analysis(ps.paper_sample(tau1=tau1, tau3=tau3))
    n = len(names)
    assert lin.state_names == (*ps.LINEAR_STATE_NAMES, *names)
    assert lin.polynomial.shape == (8 + n,) and lin.polynomial[0] == 1.0
    assert lin.roots.shape == (7 + n,) and lin.state_matrix.shape == (7 + n, 7 + n)
    assert len(lin.modes) == 7 + n and lin.damp()[0].shape == (7 + n,)
    # Conjugate pairs first and adjacent, then real roots by decreasing real part.
    complex_part = lin.roots[lin.roots.imag != 0.0]
    assert np.array_equal(complex_part[1::2], np.conj(complex_part[0::2]))
    real = lin.roots[lin.roots.imag == 0.0].real
    assert np.all(np.diff(real) <= 0.0)
    assert lin.G.shape == (15,) and lin.axial_root == -lin.G[14]


def test_general_solution_and_response_with_lags() -> None:
    system = ps.paper_sample(CNa1=1.0, tau1=0.6, tau3=0.3)
    lin = ps.linear_analysis(system)
    x0 = np.array([-1.0, 1.0, 0.0, -1.0, 1.0, 0.0, 1.0])  # 1° everywhere, as Eq. 35
    sol = lin.general_solution(x0)
    r4 = system.dimensionless["r4"]
    # The lag states start settled: a1 = u1, a3 = u3 + r4 q3.
    np.testing.assert_array_equal(sol.x0, [*x0, x0[0], x0[3] + r4 * x0[5]])
    t = np.array([0.0, 1.0, 10.0, 100.0])
    theirs = ref.lagged_analysis(ref_params.paper_sample(CNa1=1.0), tau1=0.6, tau3=0.3)
    want = theirs.response(t, sol.x0)
    # Modal sums against scipy's expm: the eigenvector matrix's conditioning times eps.
    np.testing.assert_allclose(sol.evaluate(t), want, rtol=0, atol=1e-9)
    np.testing.assert_allclose(lin.response(t, x0), want, rtol=0, atol=1e-10)
    # One term per pair and per real root, by state name, lag states included.
    terms = int(np.count_nonzero(lin.roots.imag >= 0.0))  # one per pair, one per real root
    assert len(sol.terms("th3")) == len(sol.terms("a3")) == terms == 6
    assert sum(t.A for t in sol.terms("a1")) == pytest.approx(x0[0], abs=1e-10)
    pickle.loads(pickle.dumps(sol))


@pytest.mark.parametrize("lag_kw", ["tau1", "tau3"])
def test_lambda_p_sweeps_over_lags_agree_with_analyses(lag_kw: str) -> None:
    taus = np.array([0.0, 1e-3, 0.074, 0.3, 0.6, 2.0, 10.0])
    cn = np.array([[0.1], [0.5], [1.0]])
    lp = ps.lambda_p(CNa1=cn, **{lag_kw: taus})
    assert lp.shape == (3, len(taus))
    for i, c in enumerate(cn[:, 0]):
        for j, tau in enumerate(taus):
            want = ps.linear_analysis(ps.paper_sample(CNa1=c, **{lag_kw: tau})).lambda_p
            # The sweep's fast path settles λp to 1e-10 of itself (roots module).
            assert lp[i, j] == pytest.approx(want, rel=1e-9, abs=1e-15)
    both = ps.lambda_p(tau1=taus[:, None], tau3=taus[None, :], n_threads=2)
    one = np.array(
        [[ps.linear_analysis(ps.paper_sample(tau1=a, tau3=b)).lambda_p for b in taus] for a in taus]
    )
    np.testing.assert_allclose(both, one, rtol=1e-9, atol=1e-15)


def test_stability_boundary_in_a_lag() -> None:
    system = ps.paper_sample(CNa1=0.23)  # just inside the stable band of Fig. 5
    lp = ps.lambda_p(CNa1=0.23, tau1=np.linspace(0.0, 5.0, 51))
    assert lp[0] < 0.0  # the lag destabilises this margin
    crossings = ps.stability_boundary(system, "tau1", (0.0, 5.0))
    assert len(crossings) == int(np.count_nonzero(np.diff(np.sign(lp))))
    for tau in crossings:
        below = ps.linear_analysis(system.replace(tau1=tau - 1e-6)).lambda_p
        above = ps.linear_analysis(system.replace(tau1=tau + 1e-6)).lambda_p
        assert below * above < 0.0
    # A lagged system sweeps another parameter with its lag held.
    lagged = ps.paper_sample(tau1=0.6)
    for c in ps.stability_boundary(lagged, "CNa1", (0.05, 2.0)):
        assert abs(ps.lambda_p(CNa1=c, tau1=0.6)[()]) < 1e-9
    # So does a delayed system of another entry point, point by point.
    sample = ps.paper_sample()
    direct = ps.System.from_dimensionless(
        **{k: sample.dimensionless[k] for k in ("k1", "i1", "k3", "i3", "r1", "r2", "r3")},
        **{k: sample.dimensionless[k] for k in ("r4", "rA", "r1g")},
        **sample.symbols,
        tau1=0.6,
        lag="delay",
    )
    crossings = ps.stability_boundary(direct, "CNa1", (0.05, 2.0), n_grid=41)
    assert len(crossings) >= 1
    for c in crossings:
        assert abs(ps.delay_analysis(direct.replace(CNa1=c)).lambda_p) < 1e-9


@pytest.mark.parametrize("bad", [-1.0, -1e-300, math.nan, math.inf, -math.inf])
@pytest.mark.parametrize("name", ["tau1", "tau3"])
def test_bad_tau_is_a_parameter_error_naming_it(name: str, bad: float) -> None:
    for build in (
        lambda: ps.paper_sample(**{name: bad}),
        lambda: ps.System.from_physical(**PHYSICAL, **{name: bad}),
        lambda: ps.System.from_physical(**PHYSICAL, tau_unit="seconds", **{name: bad}),
        lambda: ps.paper_sample().replace(**{name: bad}),
        lambda: ps.lambda_p(**{name: [0.1, bad]}),
    ):
        with pytest.raises(ps.ParameterError, match=rf"{name}.*{bad!r}|{name}.*not finite"):
            build()
    with pytest.raises(ps.ParameterError, match="lag"):
        ps.paper_sample(tau1=0.1, lag="second_order")


def test_delay_has_no_polynomial_but_a_delay_analysis() -> None:
    system = ps.paper_sample(tau1=0.1, lag="delay")
    assert system.lag == "delay"
    with pytest.raises(ps.ParameterError, match="delay_analysis"):
        ps.linear_analysis(system)
    # Without a lag the form does not matter.
    plain = ps.linear_analysis(ps.paper_sample())
    assert ps.linear_analysis(ps.paper_sample(lag="delay")).lambda_p == plain.lambda_p


def pade_lambda_p(cn1: float, tau1: float, tau3: float) -> float:
    m = ref.pade_state_matrix(ref_params.paper_sample(CNa1=cn1), tau1=tau1, tau3=tau3)
    return float(np.max(np.linalg.eigvals(m).real))


@pytest.mark.parametrize("cn1", [0.1, 1.0])
@pytest.mark.parametrize(("tau1", "tau3"), [(0.074, 0.0), (0.6, 0.0), (0.0, 0.3), (0.6, 0.3)])
def test_delay_roots_are_certified_roots(cn1: float, tau1: float, tau3: float) -> None:
    d = ps.delay_analysis(ps.paper_sample(CNa1=cn1, tau1=tau1, tau3=tau3, lag="delay"))
    assert d.lambda_p == d.roots[0].real == np.max(d.roots.real)
    # The certificate: as many zeros in the box as roots found there (the box holds every
    # zero with Re >= its left edge, which lies just left of λp).
    assert d.box_re[0] < d.lambda_p < d.box_re[1]
    assert d.zeros_in_box == int(np.count_nonzero(d.roots.real > d.box_re[0])) >= 1
    # Each root is a zero of the reference's det(λI − A(λ)), computed with numpy: relative
    # to the size of the matrix's terms, rounding.
    a = ref.state_matrix(ref.g_coefficients(ref_params.paper_sample(CNa1=cn1)))
    for z in d.roots:
        f = ref.delay_characteristic(ref_params.paper_sample(CNa1=cn1), z, tau1=tau1, tau3=tau3)
        size = (abs(z) + np.linalg.norm(a, 2) + 1.0) ** 7
        assert abs(f) < 1e-13 * size
    # Conjugate-closed, pairs adjacent.
    upper = d.roots[d.roots.imag > 0]
    assert np.all(np.isin(np.conj(upper), d.roots))
    # The sweep gives the same certified λp, bit for bit (the same routine).
    sweep = ps.lambda_p(CNa1=cn1, tau1=tau1, tau3=tau3, lag="delay")[()]
    assert sweep == d.lambda_p
    assert len(d.modes) == len(d.roots)


def hadamard_residual(system: ps.System, z: complex, tau1: float, tau3: float) -> float:
    """|det M| over Hadamard's bound Π ‖row‖ for M = zI − A(z) of the reference's delayed
    state matrix: 0 at a root, and at most 1."""
    a = ref.state_matrix(ref.g_coefficients(system)).astype(np.complex128)
    # The normal forces b cᵀ, each read τ late: A(z) = A − Σ b cᵀ (1 − e^{−zτ}).
    one = ref.delay_characteristic(system, z, tau1=tau1, tau3=tau3)
    m = z * np.eye(7) - a
    for name, tau in (("tau1", tau1), ("tau3", tau3)):
        if tau > 0.0:
            lagged = ref.lagged_state_matrix(system, **{name: 1.0})
            b, c = lagged[:7, 7], lagged[7, :7]
            m += np.outer(b, c) * (1.0 - np.exp(-z * tau))
    assert abs(np.linalg.det(m) - one) <= 1e-9 * np.prod(np.linalg.norm(m, axis=1))
    return abs(one) / float(np.prod(np.linalg.norm(m, axis=1)))


@settings(max_examples=60, deadline=None)
@given(systems(), st.floats(1e-3, 20.0), st.sampled_from([0.0, 0.3, 5.0]))
@example(  # the lag's polynomial leaves double precision (found by hypothesis)
    ps.System.from_ratios(
        rA=1.0,
        Bm=0.0,
        Bi=0.0,
        r1g=0.375,
        rD1=0.5,
        r21=1.0,
        CI1=0.375,
        r4T=0.0,
        r3T=0.5,
        rD3=1.0,
        CI3=0.25,
        Fr=14.0,
        i1_convention="paper",
        aero_parachute=ps.aero.Linear(cn_alpha=0.0, ct=1.0),
        aero_payload=ps.aero.Linear(cn_alpha=6.2974793239710655e-298, ct=1.0),
    ),
    1.0,
    0.0,
)
def test_delay_roots_of_random_systems_are_certified_or_refused(
    system: ps.System, tau1: float, tau3: float
) -> None:
    try:
        ps.linear_analysis(system)
    except ps.ParameterError:
        return  # out of range without the delay already
    delayed = system.replace(tau1=tau1, tau3=tau3, lag="delay")
    try:
        d = ps.delay_analysis(delayed)
    except ps.ParameterError:
        # Out of range with the lag, as the first-order analysis that seeds it says.
        with pytest.raises(ps.ParameterError, match="out of range"):
            ps.linear_analysis(delayed.replace(lag="first_order"))
        return
    except ps.SimulationError as exc:
        # A long delay brings roots the seeds do not reach, and roots on the imaginary axis
        # (zero slopes) defeat the contour: refused, never a wrong λp.
        assert "not certified" in str(exc)
        return
    assert d.zeros_in_box == int(np.count_nonzero(d.roots.real > d.box_re[0]))
    # The core accepts a root at |F| ≤ 1e-12 of its own terms' size; measured against the
    # reference's matrix rows instead (Hadamard's bound) the same root can read a few times
    # more (2.7e-12 for a long delay, τ1 = 5.2, that hypothesis found): still rounding.
    for z in d.roots:
        assert hadamard_residual(system, complex(z), tau1, tau3) < 1e-11


def test_delay_and_first_order_agree_to_first_order_in_tau() -> None:
    # e^{−sτ} − 1/(1 + sτ) = O((sτ)²), so λp differs by O(τ²): halving τ quarters the gap.
    def gap(tau: float) -> float:
        d = ps.delay_analysis(ps.paper_sample(CNa1=0.1, tau3=tau, lag="delay")).lambda_p
        f = ps.linear_analysis(ps.paper_sample(CNa1=0.1, tau3=tau)).lambda_p
        return abs(d - f)

    assert 3.0 < gap(0.3) / gap(0.15) < 5.0
    assert 3.0 < gap(0.15) / gap(0.075) < 5.0


def test_delay_agrees_with_pade_to_its_order() -> None:
    # Padé(2,2) is e^{−sτ} to O((sτ)⁵): halving τ divides the gap by about 32. The
    # payload's delay moves the sample's (C_Nα1 = 1) rightmost pair.
    def gap(tau: float) -> float:
        d = ps.delay_analysis(ps.paper_sample(CNa1=1.0, tau3=tau, lag="delay")).lambda_p
        return abs(d - pade_lambda_p(1.0, 0.0, tau))

    assert gap(0.6) < 1e-8
    assert 16.0 < gap(0.3) / gap(0.15) < 64.0


def test_nonlinear_paths_but_simulate_refuse_a_delay() -> None:
    # First-order lags run everywhere, and pure delays in simulate (tests/test_lag_runs.py).
    system = ps.paper_sample(CNa1=1.0, tau3=0.3, lag="delay")
    y = ps.reference_state(system)
    calls = {
        "rhs": lambda: ps.rhs(system, y),
        "jacobian": lambda: ps.jacobian(system, y),
        "simulate_batch": lambda: ps.simulate_batch([system], (0.0, 1.0), y),
        "trim": lambda: ps.trim(system),
        "linearize": lambda: ps.linearize(system, y),
        "monte_carlo": lambda: ps.monte_carlo(
            system, 4, {"CNa1": ps.dist.Uniform(0.9, 1.1)}, seed=1, t_span=(0.0, 1.0)
        ),
    }
    for name, call in calls.items():
        with pytest.raises(ps.ParameterError, match=r"tau3 = 0\.3 with lag = 'delay'.*first_order"):
            call()
        assert name  # each path checked


def test_lags_from_physical_units() -> None:
    plain = ps.System.from_physical(**PHYSICAL)
    length = PHYSICAL["L1"] + PHYSICAL["L2"] + PHYSICAL["L3"]
    assert plain.C0 is not None
    tstar = ps.System.from_physical(**PHYSICAL, tau1=0.4, tau3=0.2)
    assert (tstar.tau1, tstar.tau3) == (0.4, 0.2)
    seconds = ps.System.from_physical(**PHYSICAL, tau1=0.4, tau3=0.2, tau_unit="seconds")
    assert seconds.tau1 == pytest.approx(0.4 * plain.C0 / length, rel=1e-15)
    assert seconds.tau3 == pytest.approx(0.2 * plain.C0 / length, rel=1e-15)
    # k diameters travelled: τ = k D / C0 seconds, so τ* = k D / L whatever C0 is.
    diam = ps.System.from_physical(**PHYSICAL, tau1=1.5, tau3=2.0, tau_unit="diameters")
    assert diam.tau1 == pytest.approx(1.5 * PHYSICAL["D1"] / length, rel=1e-15)
    assert diam.tau3 == pytest.approx(2.0 * PHYSICAL["D3"] / length, rel=1e-15)
    # The inputs keep the unit; copies, dicts and pickles round-trip.
    assert diam.inputs["tau_unit"] == "diameters" and diam.inputs["tau1"] == 1.5
    for copy in (ps.System.from_dict(diam.to_dict()), pickle.loads(pickle.dumps(diam))):
        assert copy == diam and copy.tau1 == diam.tau1
    assert diam.replace(tau1=3.0).tau1 == pytest.approx(2 * diam.tau1, rel=1e-15)
    # The same lag in t*, however it was given, gives the same analysis.
    again = ps.System.from_physical(**PHYSICAL, tau1=diam.tau1, tau3=diam.tau3)
    np.testing.assert_allclose(
        ps.linear_analysis(again).roots, ps.linear_analysis(diam).roots, rtol=1e-13
    )
    with pytest.raises(ps.ParameterError, match="tau_unit"):
        ps.System.from_physical(**PHYSICAL, tau1=1.0, tau_unit="ms")


def test_roots_batch_refuses_lags() -> None:
    with pytest.raises(ps.ParameterError, match="tau1 and tau3 must be 0"):
        ps.roots_batch(tau1=[0.0, 0.1])
    assert ps.roots_batch(tau1=[0.0, 0.0]).shape == (2, 7)
