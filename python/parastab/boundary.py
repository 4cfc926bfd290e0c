"""Stability boundaries and λp maps over the parameters of a system."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._errors import ParameterError, check_finite, check_int, check_positive, check_real_array
from .linear import delay_analysis, lambda_p, linear_analysis
from .model import _system
from .system import System

__all__ = ["lambda_p_map", "stability_boundary"]

_AERO_SYMBOLS = ("CNa1", "CT1", "CNa3", "CT3")
# The lags (in t*; docs/theory.md §5.6) are parameters of every system, given or not.
_LAG_SYMBOLS = ("tau1", "tau3")


#: The most grid points of :func:`stability_boundary`.
MAX_GRID = 10_000_000


def _check_name(label: str, name: object) -> str:
    if not isinstance(name, str):
        raise ParameterError(f"{label} = {name!r} is out of range; it must be a parameter's name")
    return name


def _pair(label: str, value: object) -> tuple[float, float]:
    """A (lo, hi) pair of finite reals."""
    items: list[Any] = [] if isinstance(value, (str, bytes)) else list(_iterable(value))
    if len(items) != 2:
        raise ParameterError(f"{label} = {value!r} is out of range; it must be a pair (lo, hi)")
    return check_finite(f"{label}[0]", items[0]), check_finite(f"{label}[1]", items[1])


def _iterable(value: object) -> Sequence[Any]:
    try:
        return tuple(value)  # type: ignore[arg-type]
    except TypeError:
        return ()


def _check_names(system: System, names: Sequence[str]) -> None:
    allowed = {k for k, v in system.inputs.items() if isinstance(v, float)}
    allowed |= {*_AERO_SYMBOLS, *_LAG_SYMBOLS}
    for name in names:
        if name not in allowed:
            raise ParameterError(
                f"{name!r} is not a parameter of this {system.kind} system; "
                f"it accepts {sorted(allowed)}"
            )


def _evaluator(system: System, names: Sequence[str]) -> Callable[..., NDArray[np.float64]]:
    """λp as a function of arrays of ``names``, the rest of ``system`` held."""
    _check_names(system, names)
    if system.kind == "ratios":
        # The whole system as paper symbols: the Rust sweep evaluates it in parallel.
        held: dict[str, Any] = {
            k: v for k, v in system.inputs.items() if isinstance(v, float) and k not in names
        }
        held.update({k: v for k, v in system.symbols.items() if k not in names})
        if {"Fr", "Fr_ratio"} & set(names):
            held.pop("Fr", None)
            held.pop("Fr_ratio", None)
        convention, form = system.i1_convention, system.lag

        def sweep(**arrays: ArrayLike) -> NDArray[np.float64]:
            symbols: dict[str, Any] = {**held, **arrays}
            return lambda_p(i1_convention=convention, lag=form, **symbols)

        return sweep

    def one_by_one(**arrays: ArrayLike) -> NDArray[np.float64]:
        grids = np.broadcast_arrays(*(np.asarray(arrays[n], dtype=np.float64) for n in names))
        out = np.empty(grids[0].shape)
        for index in np.ndindex(out.shape):
            changed = system.replace(
                **{n: float(g[index]) for n, g in zip(names, grids, strict=True)}
            )
            delayed = changed.lag == "delay" and (changed.tau1, changed.tau3) != (0.0, 0.0)
            analysis = delay_analysis(changed) if delayed else linear_analysis(changed)
            out[index] = analysis.lambda_p
        return out

    return one_by_one


def stability_boundary(
    system: System,
    name: str,
    bounds: tuple[float, float],
    *,
    n_grid: int = 401,
    xtol: float = 1e-9,
) -> NDArray[np.float64]:
    """The values of ``name`` in ``bounds`` where λp crosses zero, in increasing order.

    λp is sampled on ``n_grid`` points to bracket every sign change, and each crossing is
    refined with Brent's method to ``xtol``. Crossings closer together than the grid
    spacing can be missed; raise ``n_grid`` to resolve them.

    Examples
    --------
    The paper's sample is stable for C_Nα1 between these two values (Fig. 5):

    >>> import parastab as ps
    >>> ps.stability_boundary(ps.paper_sample(), "CNa1", (0.05, 2.0)).round(4)
    array([0.2211, 1.1859])

    The lags are parameters too (first order, in t*; docs/theory.md §5.6):

    >>> ps.stability_boundary(ps.paper_sample(tau1=0.6), "CNa1", (0.05, 2.0)).round(4)
    array([0.5762])
    """
    system = _system(system)
    _check_name("name", name)
    lo, hi = _pair("bounds", bounds)
    if not hi > lo:
        raise ParameterError(f"bounds = {bounds!r} is out of range; it must have hi > lo")
    if not math.isfinite(hi - lo):  # the grid's spacing would overflow
        raise ParameterError(f"bounds = {bounds!r} is out of range; hi - lo must be finite")
    n_grid = check_int("n_grid", n_grid, minimum=3, maximum=MAX_GRID)
    xtol = check_positive("xtol", xtol)
    evaluate = _evaluator(system, [name])
    grid = np.linspace(lo, hi, n_grid)
    values = evaluate(**{name: grid})

    def f(x: float) -> float:
        return float(evaluate(**{name: np.array([x])})[0])

    roots = []
    for i in np.flatnonzero(np.sign(values[:-1]) * np.sign(values[1:]) <= 0):
        a, b = grid[i], grid[i + 1]
        if values[i] == 0.0:
            roots.append(a)
        elif values[i + 1] != 0.0:
            roots.append(_refine(f, a, b, xtol))
    return np.unique(np.array(roots, dtype=np.float64))


def _refine(f: Callable[[float], float], a: float, b: float, xtol: float) -> float:
    """Brent's method on a bracket: enough iterations for any bracket (bisection alone
    needs log2((b - a)/xtol), up to ~1,100), and a ParameterError, not scipy's
    RuntimeError, if it still does not converge."""
    from scipy.optimize import brentq  # here: keeps scipy out of ``import parastab``

    try:
        return float(brentq(f, a, b, xtol=xtol, maxiter=10_000))
    except RuntimeError:
        raise ParameterError(
            f"xtol = {xtol!r} is out of range: the crossing in [{a!r}, {b!r}] did not converge "
            "to it; raise xtol or narrow bounds"
        ) from None


def lambda_p_map(
    system: System,
    x: tuple[str, ArrayLike],
    y: tuple[str, ArrayLike],
) -> NDArray[np.float64]:
    """λp on the grid of two parameters: shape (len(y values), len(x values)), for plots.

    Parameters
    ----------
    x, y : (name, values)
        Parameters of the system's entry point or CNa1, CT1, CNa3, CT3, tau1, tau3, and
        their values.
    """
    system = _system(system)
    axes = []
    for label, axis in (("x", x), ("y", y)):
        items = () if isinstance(axis, (str, bytes)) else _iterable(axis)
        if len(items) != 2:
            raise ParameterError(
                f"{label} = {axis!r} is out of range; it must be a pair (name, values)"
            )
        axis_name, values = items
        axes.append((_check_name(f"{label}[0]", axis_name), values))
    (xn, xv), (yn, yv) = axes
    if xn == yn:
        raise ParameterError(f"x and y must be different parameters, both are {xn!r}")
    grids = []
    for label, name, values in (("x", xn, xv), ("y", yn, yv)):
        arr = np.atleast_1d(check_real_array(f"{label}[1] ({name})", values))
        if arr.ndim != 1:
            # A (1, 0) or (2, 3) array would be flattened into an axis it does not describe.
            raise ParameterError(f"{label}[1] ({name}) has shape {arr.shape}; it must be 1-D")
        grids.append(arr)
    xs, ys = grids[0].reshape(1, -1), grids[1].reshape(-1, 1)
    return _evaluator(system, [xn, yn])(**{xn: xs, yn: ys})
