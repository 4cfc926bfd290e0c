"""Distributions of the dispersed inputs of :func:`parastab.monte_carlo`.

Each maps unit samples u in (0, 1) to values by its inverse CDF, so random, Latin
hypercube and Sobol sampling all go through the same ``ppf``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from ._errors import ParameterError, check_finite, check_positive

__all__ = ["Distribution", "Normal", "Uniform"]

#: The most standard deviations from the mean a normal ppf reaches in double precision.
_REACH = 40.0


class Distribution(Protocol):
    """What a dispersion needs: the inverse CDF."""

    def ppf(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Values at the unit samples ``u``."""
        ...


@dataclass(frozen=True)
class Normal:
    """Normal with ``mean`` and standard deviation ``std`` (> 0)."""

    mean: float
    std: float

    def __post_init__(self) -> None:
        mean, std = check_finite("mean", self.mean), check_positive("std", self.std)
        # Every value drawn (|z| < 40 at any u in (0, 1)) must be finite.
        if not math.isfinite(abs(mean) + _REACH * std):
            raise ParameterError(
                f"std = {std!r} is out of range with mean = {mean!r}; mean ± {_REACH:g} std "
                "must be finite"
            )
        object.__setattr__(self, "mean", mean)
        object.__setattr__(self, "std", std)

    def ppf(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Values at the unit samples ``u``."""
        from scipy import stats  # here: scipy.stats takes most of a second to import

        return np.asarray(stats.norm.ppf(u, loc=self.mean, scale=self.std), dtype=np.float64)


@dataclass(frozen=True)
class Uniform:
    """Uniform on [low, high], high > low."""

    low: float
    high: float

    def __post_init__(self) -> None:
        low, high = check_finite("low", self.low), check_finite("high", self.high)
        if not high > low:
            raise ParameterError(f"high = {high!r} is out of range; it must be > low = {low!r}")
        if not math.isfinite(high - low):
            raise ParameterError(
                f"high = {high!r} is out of range with low = {low!r}; high - low must be finite"
            )
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    def ppf(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Values at the unit samples ``u``."""
        return self.low + (self.high - self.low) * np.asarray(u, dtype=np.float64)
