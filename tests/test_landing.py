"""Landing-point scatter (issue 15): ellipses, radial quantiles, weights, degenerate samples
and errors. Statistical checks use a fixed seed; their tolerances are four binomial (or
sampling) standard errors, so that a correct implementation fails for fewer than 1 in
10⁴ seeds, and the fixed seed makes each run the same."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import integrate, special

import parastab as ps
from parastab.landing import _normal_quantile

N = 40_000
# A correlated normal: σ 30 m along 30° (clockwise from north), 10 m across.
ANGLE = math.radians(30.0)
AXES = np.array([[math.cos(ANGLE), math.sin(ANGLE)], [-math.sin(ANGLE), math.cos(ANGLE)]])
LAMBDA = np.array([30.0**2, 10.0**2])
COV = AXES.T @ np.diag(LAMBDA) @ AXES
MEAN = np.array([250.0, -120.0])


@pytest.fixture(scope="module")
def sample() -> np.ndarray:
    rng = np.random.default_rng(20240615)
    return np.asarray(rng.multivariate_normal(MEAN, COV, size=N))


def binomial_tolerance(p: float, n: int = N) -> float:
    return 4.0 * math.sqrt(p * (1.0 - p) / n)


def true_radial_cdf(r: float) -> float:
    """P(|X − μ| <= r) for the true normal, by a different quadrature from the module's
    (Cartesian: over the major coordinate, the minor's interval by erf)."""
    a, b = LAMBDA

    def inner(z: float) -> float:
        rest = r * r - a * z * z
        return 0.0 if rest <= 0 else math.erf(math.sqrt(rest / (2.0 * b))) * math.exp(-z * z / 2)

    lim = r / math.sqrt(a)
    return integrate.quad(inner, -lim, lim, epsabs=1e-13)[0] / math.sqrt(2 * math.pi)


def test_mean_covariance_and_axes(sample: np.ndarray) -> None:
    s = ps.landing_scatter(sample)
    assert s.n == N and s.n_effective == pytest.approx(N, rel=1e-12)
    assert_allclose(s.covariance, np.cov(sample.T), rtol=1e-12)  # the unbiased estimate
    # The mean's standard error is σ/√n per axis (≤ 30/200 = 0.15 m): 4 of them.
    assert_allclose(s.mean, MEAN, atol=4 * 30.0 / math.sqrt(N))
    # A semi-axis √λ has relative standard error ≈ 1/√(2n) (0.35 %): 4 of them.
    for e in s.ellipses:
        assert e.semi_major == pytest.approx(e.k * 30.0, rel=4 / math.sqrt(2 * N))
        assert e.semi_minor == pytest.approx(e.k * 10.0, rel=4 / math.sqrt(2 * N))
        # The axis direction's standard error is √(λ1λ2/n)/(λ1 − λ2) rad (0.09°): 4 of them.
        se = math.degrees(math.sqrt(LAMBDA.prod() / N) / (LAMBDA[0] - LAMBDA[1]))
        assert e.orientation == pytest.approx(30.0, abs=4 * se)
        assert e.probability == -math.expm1(-(e.k**2) / 2)
    assert [round(e.probability, 4) for e in s.ellipses] == [0.3935, 0.8647, 0.9889]
    assert s.orientation == s.ellipses[0].orientation


def test_ellipse_probability_contents(sample: np.ndarray) -> None:
    # The fraction inside each fitted k-σ ellipse (Mahalanobis distance <= k) is
    # 1 − exp(−k²/2) within 4 binomial standard errors (fitting the mean and covariance
    # changes it by O(1/n), far less).
    s = ps.landing_scatter(sample)
    d = sample - s.mean
    m2 = np.einsum("ij,jk,ik->i", d, np.linalg.inv(s.covariance), d)
    for e in s.ellipses:
        inside = np.mean(m2 <= e.k**2)
        assert inside == pytest.approx(e.probability, abs=binomial_tolerance(e.probability))


def test_radial_quantiles_match_the_normal(sample: np.ndarray) -> None:
    s = ps.landing_scatter(sample)
    # The true normal's R_p, by the independent quadrature above (brentq to 1e-10).
    from scipy.optimize import brentq

    for p, empirical, normal in (
        (0.5, s.r50, s.r50_normal),
        (0.9, s.r90, s.r90_normal),
        (0.95, s.r95, s.r95_normal),
    ):
        true = brentq(lambda r, p=p: true_radial_cdf(r) - p, 1.0, 200.0, xtol=1e-10)
        # Empirical: the fraction of the sample within the true R_p is p to 4 binomial
        # standard errors; as a quantile, the reported R_p then lies between the true
        # quantiles of p ∓ that tolerance.
        tol = binomial_tolerance(p)
        lo = brentq(lambda r, q=p - tol: true_radial_cdf(r) - q, 1.0, 200.0, xtol=1e-10)
        hi = brentq(lambda r, q=p + tol: true_radial_cdf(r) - q, 1.0, 200.0, xtol=1e-10)
        assert lo <= empirical <= hi
        # Normal theory with the fitted covariance: off the truth only by its sampling
        # error, a fraction ≈ 1/√(2n) of the axes (4 of them).
        assert normal == pytest.approx(true, rel=4 / math.sqrt(2 * N))
        assert s.cep == s.r50


def test_normal_quantile_exact_cases() -> None:
    # Circular: R_p = σ √(−2 ln(1 − p)). Degenerate: R_p = √λ₁ Φ⁻¹((1 + p)/2). Tolerance:
    # brentq to 1e-13 relative and quadrature to 1e-12 give 1e-10 with margin.
    for p in (0.5, 0.9, 0.95):
        assert _normal_quantile(np.array([4.0, 4.0]), p) == pytest.approx(
            2.0 * math.sqrt(-2 * math.log(1 - p)), rel=1e-10
        )
        assert _normal_quantile(np.array([9.0, 0.0]), p) == pytest.approx(
            3.0 * special.ndtri((1 + p) / 2), rel=1e-10
        )
        # Nearly degenerate: continuous with the degenerate value (λ₂/λ₁ = 1e-10 moves R_p
        # by about λ₂/R_p², ≈ 1e-9 relative).
        assert _normal_quantile(np.array([9.0, 9e-10]), p) == pytest.approx(
            3.0 * special.ndtri((1 + p) / 2), rel=1e-6
        )
    assert _normal_quantile(np.zeros(2), 0.5) == 0.0


def test_empirical_quantiles_are_the_inverted_cdf() -> None:
    rng = np.random.default_rng(7)
    pts = rng.normal(size=(101, 2))
    s = ps.landing_scatter(pts)
    r = np.hypot(*(pts - pts.mean(axis=0)).T)
    expected = np.quantile(r, [0.5, 0.9, 0.95], method="inverted_cdf")
    # The mean differs from numpy's by rounding only, so the radii by ~1e-16: 1e-12.
    assert_allclose([s.r50, s.r90, s.r95], expected, rtol=1e-12)


def test_weights() -> None:
    rng = np.random.default_rng(8)
    pts = rng.normal(size=(50, 2)) * [5.0, 2.0]
    counts = rng.integers(1, 4, 50)
    weighted = ps.landing_scatter(pts, weights=counts)
    repeated = ps.landing_scatter(np.repeat(pts, counts, axis=0))
    # Integer weights act as repeats for the mean and the quantiles (rounding: 1e-12).
    assert_allclose(weighted.mean, repeated.mean, rtol=1e-12, atol=1e-12)
    assert_allclose(
        [weighted.r50, weighted.r90, weighted.r95],
        [repeated.r50, repeated.r90, repeated.r95],
        rtol=1e-12,
    )
    assert weighted.n == 50 and weighted.n_effective == pytest.approx(
        counts.sum() ** 2 / (counts**2).sum(), rel=1e-12
    )
    # Reliability weights: equal weights are the unweighted scatter.
    same = ps.landing_scatter(pts, weights=np.full(50, 0.3))
    plain = ps.landing_scatter(pts)
    assert_allclose(same.covariance, plain.covariance, rtol=1e-12)
    # A zero weight drops its point.
    dropped = ps.landing_scatter(np.vstack([pts, [[1e6, 1e6]]]), weights=[*[1.0] * 50, 0.0])
    assert_allclose(dropped.covariance, plain.covariance, rtol=1e-12)
    assert dropped.r95 == plain.r95


def test_collinear_sample_has_a_zero_minor_axis() -> None:
    t = np.linspace(-3.0, 7.0, 25)
    pts = np.column_stack([10.0 + 0.6 * t, -4.0 + 0.8 * t])  # a line at bearing atan2(.8,.6)
    s = ps.landing_scatter(pts)
    assert s.eigenvalues[1] == 0.0
    for e in s.ellipses:
        assert e.semi_minor == 0.0 and math.isfinite(e.semi_major) and e.semi_major > 0
        assert e.orientation == pytest.approx(math.degrees(math.atan2(0.8, 0.6)), abs=1e-9)
    values = s.to_dict()
    assert all(math.isfinite(v) for v in values.values())
    line = s.ellipse_points(2.0, n=9)
    assert np.all(np.isfinite(line))
    # All on the line through the mean.
    d = line - s.mean
    assert_allclose(d[:, 0] * 0.8 - d[:, 1] * 0.6, 0.0, atol=1e-12)
    # A single repeated point: everything is zero, nothing NaN.
    still = ps.landing_scatter(np.ones((5, 2)))
    assert still.r95 == 0.0 and still.r95_normal == 0.0 and still.ellipses[2].semi_major == 0.0


def test_ellipse_points_and_outputs(sample: np.ndarray) -> None:
    s = ps.landing_scatter(sample[:2000])
    for k in (1.0, 2.0, 3.0, 0.5):
        pts = s.ellipse_points(k, n=100)
        assert pts.shape == (100, 2)
        assert_array_equal(pts[0], pts[-1])  # closed
        d = pts - s.mean
        m = np.sqrt(np.einsum("ij,jk,ik->i", d, np.linalg.inv(s.covariance), d))
        # On the contour: Mahalanobis distance k to rounding of the eigen-decomposition.
        assert_allclose(m, k, rtol=1e-9)
    values = s.to_dict()
    assert values["n"] == 2000
    for name in (
        "mean_north",
        "cov_ne",
        "ellipse2_semi_major",
        "ellipse3_probability",
        "r95_normal",
    ):
        assert name in values
    frame = s.to_frame()
    assert frame.shape == (1, len(values)) and list(frame.columns) == list(values)
    assert s.ellipse(2.0) == s.ellipses[1]


@pytest.mark.parametrize(
    ("points", "weights", "message"),
    [
        (np.zeros((2, 2)), None, "points has 2 rows; a scatter needs at least 3"),
        (np.zeros((5, 3)), None, r"points has shape \(5, 3\); it must be \(n, 2\)"),
        (np.zeros(6), None, r"points has shape \(6,\)"),
        ([[0, 0], [1, float("nan")], [2, 2]], None, r"points\[1\] = \[1.0, nan\] is not finite"),
        (np.zeros((4, 2)), [1, 1, 1], r"weights has shape \(3,\); it must be \(4,\)"),
        (np.zeros((4, 2)), [1, -1, 1, 1], r"weights\[1\] = -1.0 is out of range"),
        (np.zeros((4, 2)), [1, 1, float("inf"), 1], r"weights\[2\] = inf"),
        (
            np.zeros((4, 2)),
            [1, 1, 0, 0],
            "weights has 2 positive entries; a scatter needs at least 3",
        ),
        ("north", None, "points must be"),
    ],
)
def test_bad_input_is_named(points: object, weights: object, message: str) -> None:
    with pytest.raises(ps.ParameterError, match=message):
        ps.landing_scatter(points, weights=weights)  # type: ignore[arg-type]


def test_bad_ellipse_arguments() -> None:
    s = ps.landing_scatter(np.random.default_rng(0).normal(size=(10, 2)))
    with pytest.raises(ps.ParameterError, match=r"k = 0\.0"):
        s.ellipse(0.0)
    with pytest.raises(ps.ParameterError, match="n = 1 is out of range"):
        s.ellipse_points(1.0, n=1)
