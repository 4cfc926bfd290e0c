"""The exception hierarchy of parastab, and the shared checks of its inputs.

Pure Python (with numpy), so that the reference implementation can raise the same errors
as the Rust-backed API. The Rust extension raises these very classes (one conversion point
in the binding crate).

One rule for every entry point, kept here so that it lives in one place:

- a real number is any real scalar (Python or numpy, int or float) but **not** a bool
  and not a complex number, even one with a zero imaginary part (:func:`check_real`,
  :func:`check_finite`, :func:`check_positive`, :func:`check_real_array`);
- an integer is any :class:`numbers.Integral` (numpy integers included) but not a bool
  (:func:`check_int`);
- a flag is a bool (``True``/``False`` or a numpy bool), nothing else (:func:`check_bool`).
"""

from __future__ import annotations

import math
import numbers
import re
import sys
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MAX_INT",
    "ParameterError",
    "SimulationError",
    "check_bool",
    "check_choice",
    "check_finite",
    "check_int",
    "check_positive",
    "check_real",
    "check_real_array",
]

#: The largest count (steps, samples...) that may be passed to the Rust core: its usize.
MAX_INT = sys.maxsize


class ParameterError(ValueError):
    """An input is outside its allowed range.

    The message names the parameter, the value received and the range accepted, on one
    line: a value whose repr spans lines (a numpy array's) is joined onto it here, so
    that no message built anywhere (in Python or Rust) can break the one-line rule.
    """

    def __init__(self, *args: object) -> None:
        if len(args) == 1 and isinstance(args[0], str):
            args = (_one_line(args[0]),)
        super().__init__(*args)


def _one_line(text: str) -> str:
    return re.sub(r"\s*\n\s*", " ", text)


class SimulationError(RuntimeError):
    """A simulation could not be carried out for a reason other than bad input."""


def _short(value: object) -> str:
    text = _one_line(repr(value))
    return text if len(text) <= 80 else text[:77] + "..."


def _is_bool(value: object) -> bool:
    return isinstance(value, (bool, np.bool_)) or (
        isinstance(value, np.ndarray) and value.dtype.kind == "b"
    )


def _is_complex(value: object) -> bool:
    return isinstance(value, (complex, np.complexfloating)) or (
        isinstance(value, np.ndarray) and value.dtype.kind == "c"
    )


def check_real(name: str, value: object, what: str = "a real number") -> float:
    """Return ``value`` as a float (possibly inf or NaN), or raise ParameterError unless it
    is a real number: not a bool, a complex number, a string or None. ``what`` is the
    range the message states."""
    if _is_bool(value):
        raise ParameterError(f"{name} = {_short(value)} is a bool; it must be {what}")
    if _is_complex(value):
        raise ParameterError(
            f"{name} = {_short(value)} is complex; it must be {what} "
            "(the imaginary part would be lost)"
        )
    if isinstance(value, (str, bytes)) or value is None:
        raise ParameterError(f"{name} must be {what}, got {_short(value)}")
    if isinstance(value, np.ndarray) and value.ndim != 0:
        raise ParameterError(f"{name} has shape {value.shape}; it must be {what}, not an array")
    try:
        return float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be {what}, got {_short(value)}") from None


def check_finite(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise ParameterError if it is not a finite real
    (bools and complex numbers are not real numbers here)."""
    x = check_real(name, value, "a finite real number")
    if not math.isfinite(x):
        raise ParameterError(f"{name} = {x!r} is not finite; it must be a finite real number")
    return x


def check_positive(name: str, value: object) -> float:
    """Return ``value`` as a float, or raise ParameterError unless it is finite and > 0."""
    x = check_finite(name, value)
    if not x > 0.0:
        raise ParameterError(f"{name} = {x!r} is out of range; it must be > 0")
    return x


def _int_range(minimum: int | None, maximum: int | None) -> str:
    if minimum is not None and maximum is not None:
        return f"an int in [{minimum}, {maximum}]"
    if minimum is not None:
        return f"an int >= {minimum}"
    if maximum is not None:
        return f"an int <= {maximum}"
    return "an int"


def check_int(
    name: str, value: object, *, minimum: int | None = None, maximum: int | None = MAX_INT
) -> int:
    """Return ``value`` as an int, or raise ParameterError unless it is an integer (any
    :class:`numbers.Integral`, numpy's included, but not a bool) in [minimum, maximum].

    ``maximum`` defaults to :data:`MAX_INT`, the largest count the Rust core takes.
    """
    expected = _int_range(minimum, maximum)
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise ParameterError(f"{name} = {_short(value)} is out of range; it must be {expected}")
    i = int(value)
    if (minimum is not None and i < minimum) or (maximum is not None and i > maximum):
        raise ParameterError(f"{name} = {i!r} is out of range; it must be {expected}")
    return i


def check_bool(name: str, value: object) -> bool:
    """Return ``value`` as a bool, or raise ParameterError unless it is True or False."""
    if not isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"{name} = {_short(value)} is out of range; it must be True or False")
    return bool(value)


def check_choice(name: str, value: object, choices: tuple[str, ...]) -> str:
    """Return ``value`` if it is one of the strings ``choices``, else raise ParameterError.

    Only a str is compared, so that an array (whose ``==`` is elementwise) or an object
    with an odd ``__eq__`` gets the message rather than a numpy or Python error.
    """
    if isinstance(value, str) and value in choices:
        return value
    if len(choices) == 2:
        expected = f"{choices[0]!r} or {choices[1]!r}"
    else:
        expected = ", ".join(repr(c) for c in choices[:-1]) + f" or {choices[-1]!r}"
    raise ParameterError(f"{name} = {_short(value)} is out of range; it must be {expected}")


def check_real_array(
    name: str, value: Any, *, contiguous: bool = False, what: str = "an array of real numbers"
) -> NDArray[np.float64]:
    """``value`` as a float64 array, or ParameterError naming ``name`` unless every element
    is a real number (no bools, no complex numbers, even with a zero imaginary part).

    Finiteness is not checked here. With ``contiguous``, the array is C-contiguous (no copy
    of one that already is).
    """
    if isinstance(value, (str, bytes)) or value is None:
        raise ParameterError(f"{name} must be {what}, got {_short(value)}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be {what}") from None
    kind = arr.dtype.kind
    if kind in "iuf" and not isinstance(value, np.ndarray):
        # numpy turns True into 1 beside numbers: look at the Python objects themselves.
        objects = np.asarray(value, dtype=object)
        if any(isinstance(v, (bool, np.bool_)) for v in objects.flat):
            kind, arr = "O", objects
    if kind == "O":
        # Mixed Python objects: check them one by one, so that a bool or complex is named.
        for index in np.ndindex(arr.shape):
            label = f"{name}{list(index)}" if arr.ndim else name
            check_real(label, arr[index], f"a real number ({name} must be {what})")
        kind = "f"
    if kind == "b":
        raise ParameterError(f"{name} = {_short(value)} holds bools; it must be {what}")
    if kind == "c":
        bad = np.flatnonzero(np.asarray(arr).imag.ravel() != 0)
        where = f" ({name}[{int(bad[0])}] of the flattened array)" if bad.size else ""
        raise ParameterError(
            f"{name} is complex{where}; it must be {what} (the imaginary part would be lost)"
        )
    if kind not in "iuf":
        raise ParameterError(f"{name} must be {what}, got dtype {arr.dtype}")
    try:
        out = np.asarray(arr, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ParameterError(f"{name} must be {what}") from None
    return np.ascontiguousarray(out) if contiguous else out


#: The largest slope C_Nα whose C_N stays finite up to α = π, as the core requires.
MAX_SLOPE = sys.float_info.max / math.pi


def check_slope(name: str, value: object) -> float:
    """A finite slope C_Nα whose linear C_N stays finite up to α = π, as a float."""
    x = check_finite(name, value)
    if not abs(x) <= MAX_SLOPE:
        raise ParameterError(
            f"{name} = {x!r} is out of range; it must be at most {MAX_SLOPE:.4g} in size, "
            "so that C_N(pi) is finite"
        )
    return x
