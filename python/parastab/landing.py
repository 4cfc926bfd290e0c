"""Landing-point scatter: mean, covariance, k-σ ellipses and radial quantiles.

:func:`landing_scatter` summarises where a set of runs landed, from their (north, east)
points, in metres or in units of L (whatever the points are in).

- The **k-σ ellipse** is the contour of the bivariate normal fitted by the mean and the
  covariance at Mahalanobis distance k: semi-axes k√λ₁ and k√λ₂ (λ the covariance's
  eigenvalues), the major axis at ``orientation`` degrees clockwise from north (in
  [0, 180)). A normal sample falls inside it with probability 1 − exp(−k²/2): 39.35 %,
  86.47 % and 98.89 % for k = 1, 2, 3.
- **R50 (the CEP), R90 and R95** are the empirical quantiles of the radial distance from
  the mean: the smallest distance within which at least that fraction of the points (of
  the weight) lies, the inverted empirical CDF (Hyndman and Fan's type 1, numpy's
  ``method="inverted_cdf"``). The ``*_normal`` values are the same quantiles for the
  fitted normal, P(λ₁Z₁² + λ₂Z₂² <= R²) = p, computed by quadrature.

>>> import numpy as np
>>> import parastab as ps
>>> rng = np.random.default_rng(1)
>>> points = rng.normal(size=(2000, 2)) * [30.0, 10.0] + [100.0, -50.0]
>>> s = ps.landing_scatter(points)
>>> s.mean.round(0), round(s.ellipses[0].semi_major), round(s.ellipses[0].semi_minor)
(array([100., -50.]), 30, 10)
>>> round(s.r50_normal), round(s.ellipses[1].probability, 4)
(23, 0.8647)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import ParameterError, check_int, check_positive, check_real_array

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["Ellipse", "LandingScatter", "landing_scatter"]

Array = NDArray[np.float64]

#: The radial quantiles reported, as fractions.
QUANTILES = (0.5, 0.9, 0.95)
#: An eigenvalue smaller than this fraction of the larger one is rounding (the covariance of
#: collinear points), taken as 0.
_DEGENERATE = 1e-12


@dataclass(frozen=True)
class Ellipse:
    """A k-σ ellipse: ``k``, its semi-axes, the major axis's ``orientation`` (degrees
    clockwise from north, in [0, 180)) and the normal ``probability`` 1 − exp(−k²/2)."""

    k: float
    semi_major: float
    semi_minor: float
    orientation: float
    probability: float


@dataclass(frozen=True, eq=False)
class LandingScatter:
    """The scatter of landing points (see the module's docstring for the definitions).

    Attributes
    ----------
    n : int
        The number of points.
    n_effective : float
        (Σw)²/Σw², n for equal weights.
    mean : ndarray (2,)
        The (weighted) mean, north and east.
    covariance : ndarray (2, 2)
        The unbiased (weighted) covariance: divided by n − 1, or with weights w normalised
        to Σw = 1, by 1 − Σw² (reliability weights).
    eigenvalues : ndarray (2,)
        λ₁ >= λ₂ >= 0 of the covariance.
    ellipses : tuple of Ellipse
        The 1σ, 2σ and 3σ ellipses.
    r50, r90, r95 : float
        Empirical radial quantiles about the mean (R50 is the CEP).
    r50_normal, r90_normal, r95_normal : float
        The same quantiles of the fitted normal.
    """

    n: int
    n_effective: float
    mean: Array
    covariance: Array
    eigenvalues: Array
    ellipses: tuple[Ellipse, Ellipse, Ellipse]
    r50: float
    r90: float
    r95: float
    r50_normal: float
    r90_normal: float
    r95_normal: float

    @property
    def cep(self) -> float:
        """The circular error probable, R50."""
        return self.r50

    @property
    def orientation(self) -> float:
        """The major axis's direction, degrees clockwise from north in [0, 180)."""
        return self.ellipses[0].orientation

    def ellipse(self, k: float) -> Ellipse:
        """The k-σ ellipse for any k > 0."""
        k = check_positive("k", k)
        major, minor = np.sqrt(self.eigenvalues)
        return Ellipse(
            k=k,
            semi_major=float(k * major),
            semi_minor=float(k * minor),
            orientation=self.ellipses[0].orientation,
            probability=-math.expm1(-0.5 * k * k),
        )

    def ellipse_points(self, k: float, n: int = 100) -> Array:
        """``n`` points (n, 2) around the k-σ ellipse, the first repeated as the last so a
        plot closes it."""
        e = self.ellipse(k)
        n = check_int("n", n, minimum=2)
        theta = np.linspace(0.0, 2.0 * np.pi, n)
        a = math.radians(e.orientation)
        major = np.array([math.cos(a), math.sin(a)])
        minor = np.array([-math.sin(a), math.cos(a)])
        out = np.asarray(
            self.mean
            + np.outer(e.semi_major * np.cos(theta), major)
            + np.outer(e.semi_minor * np.sin(theta), minor),
            dtype=np.float64,
        )
        out[-1] = out[0]
        return out

    def to_dict(self) -> dict[str, float]:
        """The summary's columns, one number each."""
        out: dict[str, float] = {
            "n": self.n,
            "n_effective": self.n_effective,
            "mean_north": float(self.mean[0]),
            "mean_east": float(self.mean[1]),
            "cov_nn": float(self.covariance[0, 0]),
            "cov_ne": float(self.covariance[0, 1]),
            "cov_ee": float(self.covariance[1, 1]),
        }
        for e in self.ellipses:
            k = f"ellipse{e.k:g}"
            out[f"{k}_semi_major"] = e.semi_major
            out[f"{k}_semi_minor"] = e.semi_minor
            out[f"{k}_orientation"] = e.orientation
            out[f"{k}_probability"] = e.probability
        for name in ("r50", "r90", "r95", "r50_normal", "r90_normal", "r95_normal"):
            out[name] = getattr(self, name)
        return out

    def to_frame(self) -> pd.DataFrame:
        """:meth:`to_dict` as a one-row pandas DataFrame."""
        import pandas as pd

        frame: pd.DataFrame = pd.DataFrame([self.to_dict()])
        return frame


def _points(points: ArrayLike) -> Array:
    p = check_real_array("points", points)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ParameterError(
            f"points has shape {p.shape}; it must be (n, 2), north and east of each point"
        )
    bad = np.flatnonzero(~np.isfinite(p).all(axis=1))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(f"points[{i}] = {p[i].tolist()!r} is not finite")
    if p.shape[0] < 3:
        raise ParameterError(f"points has {p.shape[0]} rows; a scatter needs at least 3")
    return p


def _weights(weights: ArrayLike | None, n: int) -> Array:
    if weights is None:
        return np.ones(n)
    w = check_real_array("weights", weights)
    if w.shape != (n,):
        raise ParameterError(f"weights has shape {w.shape}; it must be ({n},), one per point")
    bad = np.flatnonzero(~(np.isfinite(w) & (w >= 0.0)))
    if bad.size:
        i = int(bad[0])
        raise ParameterError(
            f"weights[{i}] = {float(w[i])!r} is out of range; it must be finite and >= 0"
        )
    if np.count_nonzero(w) < 3:
        raise ParameterError(
            f"weights has {np.count_nonzero(w)} positive entries; a scatter needs at least 3"
        )
    return w


def _eigen(c: Array) -> tuple[Array, float]:
    """λ₁ >= λ₂ >= 0 and the major axis's bearing (degrees in [0, 180))."""
    a, b, d = float(c[0, 0]), float(c[0, 1]), float(c[1, 1])
    mid, half = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    big = mid + half
    small = (a * d - b * b) / big if big > 0.0 else 0.0
    if small < _DEGENERATE * big:
        small = 0.0
    angle = 0.5 * math.degrees(math.atan2(2.0 * b, a - d)) % 180.0
    return np.array([big, small]), angle


def _empirical(r: Array, w: Array, p: float) -> float:
    order = np.argsort(r, kind="stable")
    cw = np.cumsum(w[order]) / np.sum(w)
    return float(r[order][min(int(np.searchsorted(cw, p, side="left")), r.size - 1)])


def _normal_quantile(lam: Array, p: float) -> float:
    from scipy import integrate, optimize  # here: keeps scipy out of ``import parastab``

    big, small = float(lam[0]), float(lam[1])
    circle = math.sqrt(-2.0 * math.log1p(-p))  # the quantile of |Z| for a unit circle
    if big == 0.0:
        return 0.0
    if small == 0.0:

        def cdf(r: float) -> float:
            return math.erf(r / math.sqrt(2.0 * big))
    else:

        def cdf(r: float) -> float:
            # R² = ρ²q(θ), ρ² ~ exponential with mean 2 and θ uniform: average over θ.
            def survive(theta: float) -> float:
                q = big * math.cos(theta) ** 2 + small * math.sin(theta) ** 2
                return math.exp(-r * r / (2.0 * q))

            value = integrate.quad(survive, 0.0, 0.5 * math.pi, epsabs=1e-14, epsrel=1e-12)
            return 1.0 - value[0] / (0.5 * math.pi)

    lo, hi = math.sqrt(small) * circle, math.sqrt(big) * circle
    if hi - lo <= 1e-12 * hi:
        return hi
    # λ₂|Z|² <= R² <= λ₁|Z|², so cdf(lo) <= p <= cdf(hi).
    root: Any = optimize.brentq(lambda r: cdf(r) - p, lo, hi, xtol=1e-13 * hi, rtol=1e-13)
    return float(root)


def landing_scatter(points: ArrayLike, *, weights: ArrayLike | None = None) -> LandingScatter:
    """The scatter of landing ``points`` (n, 2) north and east, n >= 3, finite.

    ``weights`` (n,), finite and >= 0 with at least three positive, weight the mean, the
    covariance (as reliability weights) and the radial quantiles.
    """
    p = _points(points)
    w = _weights(weights, p.shape[0])
    wn = w / np.sum(w)
    mean = wn @ p
    d = p - mean
    v2 = float(np.sum(wn * wn))
    cov = (d * wn[:, None]).T @ d / (1.0 - v2)
    cov = 0.5 * (cov + cov.T)
    lam, angle = _eigen(cov)
    r = np.hypot(d[:, 0], d[:, 1])
    major, minor = np.sqrt(lam)
    ellipses = tuple(
        Ellipse(
            k=float(k),
            semi_major=float(k * major),
            semi_minor=float(k * minor),
            orientation=angle,
            probability=-math.expm1(-0.5 * k * k),
        )
        for k in (1, 2, 3)
    )
    empirical = [_empirical(r, w, q) for q in QUANTILES]
    normal = [_normal_quantile(lam, q) for q in QUANTILES]
    for a in (mean, cov, lam):
        a.flags.writeable = False
    return LandingScatter(
        n=int(p.shape[0]),
        n_effective=1.0 / v2,
        mean=mean,
        covariance=cov,
        eigenvalues=lam,
        ellipses=ellipses,  # type: ignore[arg-type]
        r50=empirical[0],
        r90=empirical[1],
        r95=empirical[2],
        r50_normal=normal[0],
        r90_normal=normal[1],
        r95_normal=normal[2],
    )
