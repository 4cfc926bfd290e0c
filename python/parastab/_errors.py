"""The exception hierarchy of parastab.

Pure Python, so that the reference implementation can raise the same errors as the
Rust-backed API. The Rust extension raises these very classes (one conversion point in
the binding crate).
"""

from __future__ import annotations

import math

__all__ = ["ParameterError", "SimulationError"]


class ParameterError(ValueError):
    """An input is outside its allowed range.

    The message names the parameter, the value received and the range accepted.
    """


class SimulationError(RuntimeError):
    """A simulation could not be carried out for a reason other than bad input."""


def check_finite(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise ParameterError if it is not a finite real."""
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a finite real number, got {value!r}") from None
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {x!r} is not finite; it must be a finite real number")
    return x


def check_positive(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise ParameterError unless it is finite and > 0."""
    x = check_finite(name, value)
    if not x > 0.0:
        raise ParameterError(f"{name} = {x!r} is out of range; it must be > 0")
    return x
