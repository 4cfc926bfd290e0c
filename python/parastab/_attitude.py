"""Quaternion attitudes (docs/theory.md §5.3): the run option ``attitude=`` and the maps
between the Euler layout (``STATE_NAMES``, with lags ``system.state_names``) and the
quaternion layout the core integrates, read from the core's layouts by name.

Each body j's Euler angles ψj, θj, φj (``psij thj phij``) become its unit quaternion
``qwj qxj qyj qzj`` = q_z(ψ) ⊗ q_y(θ) ⊗ q_x(φ); every other state keeps its name. Back, the
Euler angles are derived from the direction cosines of q/|q|: θ in [−90°, 90°], ψ and φ
in (−180°, 180°].
"""

from __future__ import annotations

from typing import Final, Literal

import numpy as np
from numpy.typing import NDArray

from . import _core
from . import _layout as layout
from ._errors import ParameterError, check_choice

Attitude = Literal["euler", "quaternion"]

#: The forms a run can carry the attitudes in.
ATTITUDES: Final[tuple[str, ...]] = ("euler", "quaternion")

#: The quaternion layout's state names, and with first-order lags.
QUAT_NAMES: Final[tuple[str, ...]] = tuple(_core.QUAT_LAYOUT["names"])
QUAT_LAGGED_NAMES: Final[tuple[str, ...]] = tuple(_core.QUAT_LAGGED_LAYOUT["names"])

_BODIES: Final[tuple[str, ...]] = ("1", "2", "3")

FloatArray = NDArray[np.float64]


def check_attitude(attitude: object) -> Attitude:
    """``attitude`` if it is "euler" or "quaternion", else a ParameterError naming it."""
    return check_choice("attitude", attitude, ATTITUDES)  # type: ignore[return-value]


def quaternion_names(euler_names: tuple[str, ...]) -> tuple[str, ...]:
    """The quaternion layout of the Euler layout ``euler_names`` (with or without lags)."""
    return QUAT_NAMES if len(euler_names) == layout.N_STATES else QUAT_LAGGED_NAMES


def euler_names(quat_names: tuple[str, ...]) -> tuple[str, ...]:
    """The Euler layout of the quaternion layout ``quat_names``."""
    return layout.NAMES if len(quat_names) == len(QUAT_NAMES) else layout.LAGGED_NAMES


def _carried(
    y: FloatArray, names: tuple[str, ...], out_names: tuple[str, ...]
) -> tuple[FloatArray, dict[str, int]]:
    """``y``'s rows in the layout ``out_names``, those both layouts name copied (the
    attitude rows left for the caller), and the row of each name in ``names``."""
    out = np.empty((len(out_names), *y.shape[1:]))
    where = {n: i for i, n in enumerate(names)}
    for i, n in enumerate(out_names):
        if n in where:
            out[i] = y[where[n]]
    return out, where


def to_quaternion(y: FloatArray, names: tuple[str, ...]) -> FloatArray:
    """The states ``y`` (rows ordered as the Euler layout ``names``; shape (n,) or (n, m))
    in the quaternion layout."""
    y = np.asarray(y, dtype=np.float64)
    out_names = quaternion_names(names)
    out, where = _carried(y, names, out_names)
    for j in _BODIES:
        half = [0.5 * y[where[a + j]] for a in ("psi", "th", "phi")]
        (sp, st, sf), (cp, ct, cf) = (np.sin(half), np.cos(half))
        q = (
            cp * ct * cf + sp * st * sf,
            cp * ct * sf - sp * st * cf,
            cp * st * cf + sp * ct * sf,
            sp * ct * cf - cp * st * sf,
        )
        for c, v in zip("wxyz", q, strict=True):
            out[out_names.index(f"q{c}{j}")] = v
    return out


def to_euler(y: FloatArray, names: tuple[str, ...]) -> FloatArray:
    """The quaternion states ``y`` (rows ordered as ``names``; shape (n,) or (n, m)) in the
    Euler layout, each body's angles derived from its quaternion (any norm)."""
    y = np.asarray(y, dtype=np.float64)
    out_names = euler_names(names)
    out, where = _carried(y, names, out_names)
    for j in _BODIES:
        w, x, yy, z = (y[where[f"q{c}{j}"]] for c in "wxyz")
        s = 2.0 / (w * w + x * x + yy * yy + z * z)
        b11, b21 = 1.0 - s * (yy * yy + z * z), s * (x * yy + w * z)
        b31, b32, b33 = s * (x * z - w * yy), s * (yy * z + w * x), 1.0 - s * (x * x + yy * yy)
        out[out_names.index("psi" + j)] = np.arctan2(b21, b11)
        out[out_names.index("th" + j)] = np.arctan2(-b31, np.hypot(b32, b33))
        out[out_names.index("phi" + j)] = np.arctan2(b32, b33)
    return out


def norm_drift(y: FloatArray, names: tuple[str, ...]) -> FloatArray:
    """max_j ||q_j| − 1| of the quaternion states ``y`` (shape (n,) or (n, m))."""
    y = np.asarray(y, dtype=np.float64)
    where = {n: i for i, n in enumerate(names)}
    drift = [np.abs(np.sqrt(sum(y[where[f"q{c}{j}"]] ** 2 for c in "wxyz")) - 1.0) for j in _BODIES]
    return np.asarray(np.max(drift, axis=0), dtype=np.float64)


def _left(q: FloatArray) -> FloatArray:
    """L(q), the matrix of q ⊗ ·: q ⊗ b = L(q) b for quaternions (w, x, y, z)."""
    w, x, y, z = (float(v) for v in q)
    return np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])


#: Each body's rotation vector (δx, δy, δz, body axes) in the Euler layout's slots: δψ ↔ δz,
#: δθ ↔ δy, δφ ↔ δx, so that at zero attitude the tangent coordinates are the Euler ones.
_SLOTS: Final[tuple[tuple[str, int], ...]] = (("psi", 2), ("th", 1), ("phi", 0))


def tangent_maps(yq: FloatArray, names: tuple[str, ...]) -> tuple[FloatArray, FloatArray]:
    """(E, P) at the quaternion state ``yq`` (ordered as ``names``): E maps the tangent
    coordinates (the Euler layout, each body's angles replaced by its rotation vector
    δθ in body axes, δq = ½ q ⊗ (0, δθ)) to the quaternion states, P maps a quaternion
    state's change back (δθ = 2 vec(q̄ ⊗ δq) / |q|²); P E = I."""
    tangent = euler_names(names)
    e = np.zeros((len(names), len(tangent)))
    p = np.zeros((len(tangent), len(names)))
    where = {n: i for i, n in enumerate(names)}
    for i, n in enumerate(tangent):
        if n in where:
            e[where[n], i] = p[i, where[n]] = 1.0
    for j in _BODIES:
        rows = [where[f"q{c}{j}"] for c in "wxyz"]
        q = np.asarray(yq, dtype=np.float64)[rows]
        left = _left(q)
        conj = _left(q * np.array([1.0, -1.0, -1.0, -1.0])) / float(q @ q)
        for angle, k in _SLOTS:
            col = tangent.index(angle + j)
            e[rows, col] = 0.5 * left[:, 1 + k]
            p[col, rows] = 2.0 * conj[1 + k, :]
    return e, p


def quaternion_run_state(y: FloatArray, names: tuple[str, ...], name: str) -> FloatArray:
    """A run's initial state in the quaternion layout: ``y`` in the Euler layout ``names``
    is converted; one already in the quaternion layout is taken as it is."""
    arr = np.asarray(y, dtype=np.float64)
    if arr.shape == (len(names),):
        return np.ascontiguousarray(to_quaternion(arr, names))
    raise ParameterError(
        f"{name} has shape {arr.shape}; with attitude = 'quaternion' it must have shape "
        f"({len(names)},) (the system's state_names, angles as Euler angles) or "
        f"({len(quaternion_names(names))},) (the quaternion layout)"
    )
