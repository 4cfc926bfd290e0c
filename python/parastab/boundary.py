"""Stability boundaries and λp maps over the parameters of a system."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq

from ._errors import ParameterError, check_finite
from .linear import lambda_p, linear_analysis
from .system import System

__all__ = ["lambda_p_map", "stability_boundary"]

_AERO_SYMBOLS = ("CNa1", "CT1", "CNa3", "CT3")


def _check_names(system: System, names: Sequence[str]) -> None:
    allowed = {k for k, v in system.inputs.items() if isinstance(v, float)} | set(_AERO_SYMBOLS)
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
        convention = system.i1_convention

        def sweep(**arrays: ArrayLike) -> NDArray[np.float64]:
            symbols: dict[str, Any] = {**held, **arrays}
            return lambda_p(i1_convention=convention, **symbols)

        return sweep

    def one_by_one(**arrays: ArrayLike) -> NDArray[np.float64]:
        grids = np.broadcast_arrays(*(np.asarray(arrays[n], dtype=np.float64) for n in names))
        out = np.empty(grids[0].shape)
        for index in np.ndindex(out.shape):
            changed = system.replace(
                **{n: float(g[index]) for n, g in zip(names, grids, strict=True)}
            )
            out[index] = linear_analysis(changed).lambda_p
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
    >>> import parastab as ps
    >>> ps.stability_boundary(ps.paper_sample(), "CNa1", (0.05, 2.0))  # doctest: +SKIP
    array([0.287..., 1.13...])
    """
    lo, hi = check_finite("bounds[0]", bounds[0]), check_finite("bounds[1]", bounds[1])
    if not hi > lo:
        raise ParameterError(f"bounds = {bounds!r} is out of range; it must have hi > lo")
    if isinstance(n_grid, bool) or not isinstance(n_grid, int) or n_grid < 3:
        raise ParameterError(f"n_grid = {n_grid!r} is out of range; it must be an int >= 3")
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
            roots.append(brentq(f, a, b, xtol=xtol))
    return np.unique(np.array(roots, dtype=np.float64))


def lambda_p_map(
    system: System,
    x: tuple[str, ArrayLike],
    y: tuple[str, ArrayLike],
) -> NDArray[np.float64]:
    """λp on the grid of two parameters: shape (len(y values), len(x values)), for plots.

    Parameters
    ----------
    x, y : (name, values)
        Parameters of the system's entry point or CNa1, CT1, CNa3, CT3, and their values.
    """
    (xn, xv), (yn, yv) = x, y
    if xn == yn:
        raise ParameterError(f"x and y must be different parameters, both are {xn!r}")
    xs = np.asarray(xv, dtype=np.float64).reshape(1, -1)
    ys = np.asarray(yv, dtype=np.float64).reshape(-1, 1)
    return _evaluator(system, [xn, yn])(**{xn: xs, yn: ys})
